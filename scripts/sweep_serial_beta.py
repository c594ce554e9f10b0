"""The DITSMC switching gain on the serial arms (docs/MULTI_DOF.md, "Tuning"): Table 1's
`beta` (0.04, the gain of the constant switching term `-(CB)^-1 beta sign(h)`) swept down on
the geared PUMA 560 and the Panda, point-to-point motion with the exact model, the study's
scenario (python/ditsmpc/study_serial.py), 1000 seeds each. Prints one Markdown table.

Usage: python scripts/sweep_serial_beta.py [--seeds 1000]
"""

from __future__ import annotations

import argparse

import numpy as np

from ditsmpc import Controller, monte_carlo, simulate
from ditsmpc import study_serial as S


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, default=1000)
    a = p.parse_args()
    print("| robot | beta | diverged | MSE median (rad^2) | max abs e after 1 s, median (rad) "
          "| chattering median | peak abs tau, first 20 seeds (N m) |")
    print("|---|---|---|---|---|---|---|")
    for name in ("puma560", "panda"):
        arm = S.robot(name)
        sc = S.scenario(S.references(name)["point-to-point"])
        for beta in (0.04, 4e-3, 4e-4, 4e-5, 0.0):
            c = Controller.stable("ditsmc", plant=arm, beta=beta)
            mc = monte_carlo(c, sc, a.seeds, progress=False)
            ok = mc.success
            peak = max(float(np.abs(simulate(c, sc, k).tau).max()) for k in range(20))
            print(f"| {name} | {beta:g} | {100 * (1 - ok.mean()):.1f} % | {np.median(mc.mse[ok]):.3g} | "
                  f"{np.median(mc.max_abs_error[ok]):.3g} | {np.median(mc.chattering[ok]):.3g} | {peak:.3g} |",
                  flush=True)


if __name__ == "__main__":
    main()
