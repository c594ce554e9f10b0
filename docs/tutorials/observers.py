"""Disturbance observers beside the delay estimate: a step torque on the paper's arm, every
estimator with the stable DITSMPC, their poles and their estimates (docs/tutorials/observers.md)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# --8<-- [start:run]
import ditsmpc
from ditsmpc import Controller, StepDisturbance, monte_carlo, scenarios, simulate

# 20 s of the paper's main reference, its torque noise, and a 10 N m step on joint 1 at 10 s.
sc = scenarios.paper_main.replace(
    duration=20.0,
    settling_time=5.0,
    step_disturbances=[StepDisturbance(joint=0, amplitude=10.0, time=10.0)],
)
print(f"{'estimator':10} {'MSE median':>12} {'IAFV median':>12} {'max|e| median':>14}  poles")
results = {}
for estimator in ditsmpc.ESTIMATORS:
    ctrl = Controller.stable("ditsmpc", estimator=estimator)
    mc = monte_carlo(ctrl, sc, 50, progress=False)  # 50 noise seeds
    poles = np.round(np.asarray(ctrl.diagnostics()["observer_poles"]), 3)
    print(f"{estimator:10} {np.median(mc.mse):12.3g} {np.median(mc.iafv):12.3g} "
          f"{np.median(mc.max_abs_error):14.3g}  {poles[:1]}")
    results[estimator] = simulate(ctrl, sc, seed=0)
# --8<-- [end:run]

# --8<-- [start:loop]
# In your own loop, `disturbance_estimate` is the estimate of C D the last step used.
from ditsmpc import Arm2

arm = Arm2()
for estimator in ("delay", "eso"):
    ctrl = Controller.stable("ditsmpc", estimator=estimator, observer_bandwidth=30.0)
    s = np.array([0.0, 1.0, 0.0, 0.0])  # at rest on the reference's first sample
    for _ in range(50):
        tau = ctrl.step(s, s, s)
        s = arm.step(s, tau, ctrl.config["Ts"])
    print(f"{estimator:6} estimate after 50 steps: {np.round(ctrl.disturbance_estimate, 6)}")
# --8<-- [end:loop]

fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for estimator, res in results.items():
    k = slice(900, 1300)
    axes[0].plot(res.t[k], res.e[k, 0], lw=0.8, label=estimator)
    axes[1].plot(res.t[k], res.tau[k, 0], lw=0.8, label=estimator)
axes[0].set_ylabel("e1 (rad)")
axes[1].set_ylabel("tau1 (N m)")
axes[1].set_xlabel("t (s)")
axes[0].legend(ncol=4, fontsize=8)
axes[0].set_title("A 10 N m step on joint 1 at t = 10 s: stable DITSMPC with each estimator")
fig.tight_layout()
fig.savefig(OUT / "observers.png", dpi=100)
