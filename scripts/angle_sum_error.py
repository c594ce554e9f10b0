"""The error of `cos(q1 + q2)` by the angle sum against the direct form (docs/SIMD.md).

    python scripts/angle_sum_error.py [n]      (n = 20,000 by default; needs mpmath and numpy)

`Kernel` (rust/lanes/trig.rs) forms the arm's `cos(q1 + q2)` as `cos q1 cos q2 - sin q1 sin q2`
from the two `sin_cos` it needs anyway; today's scalar code takes `cos` of the rounded sum.
Both are compared here, with NumPy's `sin` and `cos` (the platform's libm),
against `cos(q1 + q2)` of the exact sum in mpmath at 40 digits, for `q1`, `q2` uniform over
`[-pi, pi]`. Prints the largest and the mean absolute error in units of `2^-53`.
"""

from __future__ import annotations

import sys

import mpmath
import numpy as np


def main(n: int) -> None:
    mpmath.mp.dps = 40
    rng = np.random.default_rng(3)
    q1 = rng.uniform(-np.pi, np.pi, n)
    q2 = rng.uniform(-np.pi, np.pi, n)
    unit = 2.0**-53
    formula = np.cos(q1) * np.cos(q2) - np.sin(q1) * np.sin(q2)
    direct = np.cos(q1 + q2)
    exact = [mpmath.cos(mpmath.mpf(a) + mpmath.mpf(b)) for a, b in zip(q1, q2)]
    for name, values in [("angle sum", formula), ("cos of the rounded sum", direct)]:
        err = np.array([abs(float(mpmath.mpf(v) - t)) for v, t in zip(values, exact)]) / unit
        print(f"{name}: max {err.max():.2f}, mean {err.mean():.3f} (units of 2^-53, absolute)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20_000)
