"""Constrained DITSMPC: torque and torque-rate limits inside the predictive QP against clipping
after the law (docs/tutorials/constraints.md)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# --8<-- [start:run]
from ditsmpc import Controller, simulate
from ditsmpc import study_constraints as study

# The study's reference (both joints at 2 rad/s) and limits: tau_max 1.1 x the largest gravity
# torque along it, the unconstrained peak 25-35 % above tau_max.
sc = study.scenario(2.0, duration=4.0)
limits = {"tau_max": [231.0, 94.3], "dtau_max": [18.7, 8.1]}
y = 1e-7  # a small control weight: the predictive term matters (at Table 1's 4500 it does not)
runs = {
    "unlimited": Controller.stable("ditsmpc", Y=y),
    "clipped": Controller.stable("ditsmpc", Y=y, **limits),
    "constrained": Controller.stable("ditsmpc", Y=y, constrained=True, **limits),
}
print(f"{'':12} {'MSE':>10} {'peak |tau| / tau_max':>22} {'steps on a bound':>17}")
results = {}
for name, ctrl in runs.items():
    res = simulate(ctrl, sc, seed=0)
    peak = np.max(np.abs(res.tau), axis=0) / np.asarray(limits["tau_max"])
    on_bound = int(np.count_nonzero(res.active_constraints)) if res.active_constraints.size else 0
    print(f"{name:12} {res.mse:10.3g} {np.round(peak, 3)!s:>22} {on_bound:17d}")
    results[name] = res
# --8<-- [end:run]

# --8<-- [start:diagnostics]
# `simulate` runs a copy; stepping the controller itself along the recorded run shows the QP.
ctrl = runs["constrained"]
res = results["constrained"]
q_r, dq_r = sc.reference_samples()
for k in range(150):
    s = np.concatenate([res.q[k], res.dq[k]])
    ctrl.step(s, np.concatenate([q_r[k], dq_r[k]]), np.concatenate([q_r[k + 1], dq_r[k + 1]]))
d = ctrl.diagnostics()
print("last QP:", {k: d[k] for k in ("active_constraints", "solver_iterations", "solver_status")})
# --8<-- [end:diagnostics]

fig, ax = plt.subplots(figsize=(8, 3.5))
for name, res in results.items():
    ax.plot(res.t[:-1], res.tau[:, 0], lw=0.8, label=name)
ax.axhline(limits["tau_max"][0], color="k", lw=0.5, ls=":")
ax.axhline(-limits["tau_max"][0], color="k", lw=0.5, ls=":")
ax.set_xlabel("t (s)")
ax.set_ylabel("tau1 (N m)")
ax.legend(fontsize=8)
ax.set_title("Joint 1's torque: unlimited, clipped after the law, limits inside the QP")
fig.tight_layout()
fig.savefig(OUT / "constraints.png", dpi=100)
