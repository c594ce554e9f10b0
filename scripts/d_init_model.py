"""d_init="model" against the paper's zero first estimate (docs/MULTI_DOF.md): the stable ADITSMC and
DITSMPC on the geared PUMA 560 and the Panda (the serial study's point-to-point scenario) and on
the 2-DOF arm (20 s of paper_main), 1000 seeds each. Prints one Markdown table.

Usage: python scripts/d_init_model.py
"""
import numpy as np

from ditsmpc import Arm2, Controller, monte_carlo, scenarios, simulate
from ditsmpc import study_serial as S

print("| arm | law | d_init | diverged | MSE median | max abs e median | peak abs tau first 0.1 s (N m) |")
print("|---|---|---|---|---|---|---|")
for name in ("puma560", "panda", "arm2"):
    if name == "arm2":
        arm, sc = Arm2(), scenarios.paper_main.replace(duration=20.0)
    else:
        arm = S.robot(name); sc = S.scenario(S.references(name)["point-to-point"])
    for law in ("aditsmc", "ditsmpc"):
        for d in (None, "model"):
            c = Controller.stable(law, plant=arm, d_init=d)
            mc = monte_carlo(c, sc, 1000, progress=False); ok = mc.success
            r = simulate(c, sc, 0); k = int(round(0.1 / sc.Ts))
            print(f"| {name} | {law} | {d} | {100*(1-ok.mean()):.1f} % | {np.median(mc.mse[ok]):.3g} | {np.median(mc.max_abs_error[ok]):.3g} | {np.abs(r.tau[:k]).max():.3g} |", flush=True)
