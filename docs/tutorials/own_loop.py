"""A controller in your own loop: your plant code, your noise, your timing; then the
controller's linear model as a python-control system (docs/tutorials/own_loop.md)."""

import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# --8<-- [start:loop]
from ditsmpc import Arm2, Controller

ctrl = Controller.stable("ditsmpc", model="measured", relinearize_every=10)
Ts = ctrl.config["Ts"]
true_arm = Arm2(q01=8.98 * 1.3)  # the real arm carries 30 % more inertia
rng = np.random.default_rng(1)


def reference(t):
    """A smooth point-to-point move of both joints and back (rad, rad/s)."""
    a, w = 0.6, 0.8
    return np.array(
        [
            a * np.sin(w * t),
            -a * np.sin(w * t),
            a * w * np.cos(w * t),
            -a * w * np.cos(w * t),
        ]
    )


s = reference(0.0)
rows, step_times = [], []
for k in range(800):
    measured = s + np.concatenate(
        [rng.normal(0, 1e-4, 2), rng.normal(0, 1e-3, 2)]
    )  # your sensors
    t0 = time.perf_counter()
    tau = ctrl.step(measured, reference(k * Ts), reference((k + 1) * Ts))
    step_times.append(time.perf_counter() - t0)
    if k == 400:
        tau = tau + np.array([20.0, 0.0])  # a 20 N m kick on joint 1 at t = 4 s
    rows.append((k * Ts, *(s[:2] - reference(k * Ts)[:2]), *tau))
    s = true_arm.step(s, tau, Ts, substeps=4)
rows = np.array(rows)
print(f"max |e| after the kick: {np.abs(rows[450:, 1:3]).max():.2e} rad")
print(
    f"controller step: median {1e6 * np.median(step_times):.1f} us"
    " (Python call included)"
)
# --8<-- [end:loop]

fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 4.5), constrained_layout=True)
ax[0].plot(rows[:, 0], rows[:, 1:3], label=["joint 1", "joint 2"])
ax[0].axvline(4.0, color="k", lw=0.6, ls=":")
ax[0].set_ylabel("e = q - q_r (rad)")
ax[0].legend()
ax[1].plot(rows[:, 0], rows[:, 3:5])
ax[1].set_ylabel("torque (N m)")
ax[1].set_xlabel("t (s)")
fig.savefig(OUT / "own_loop.png", dpi=110)

# --8<-- [start:memory]
import copy

twin = copy.copy(ctrl)  # the same memory, stepped independently
tau_a = ctrl.step(s, reference(8.0), reference(8.0 + Ts))
tau_b = twin.step(s, reference(8.0), reference(8.0 + Ts))
assert np.array_equal(tau_a, tau_b)
ctrl.reset()  # integral, estimates and step counter cleared
print("steps after reset:", ctrl.steps, "; twin:", twin.steps)
# --8<-- [end:memory]

# --8<-- [start:control]
import control  # pip install control (optional)

sys_d = Controller.stable("ditsmpc").to_control(
    q=[0.3, -0.2]
)  # the model the law uses there
print(
    sys_d.dt, sys_d.nstates, sys_d.ninputs, sys_d.noutputs
)  # outputs: y = q + kappa q'

arm = Arm2()
s0, tau0 = arm.equilibrium([0.3, -0.2])
plant_d = arm.to_control(s0, tau0, Ts)  # ZOH of the linearization
plant_c = control.ss(*arm.jacobians(s0, tau0), np.eye(4), np.zeros((4, 2)))
ref = control.c2d(plant_c, Ts, method="zoh")
print(
    "max |A - A_c2d| =",
    np.abs(plant_d.A - ref.A).max(),
    " max |B - B_c2d| =",
    np.abs(plant_d.B - ref.B).max(),
)
print("poles of the discrete plant:", np.round(np.sort_complex(plant_d.poles()), 6))
# --8<-- [end:control]
