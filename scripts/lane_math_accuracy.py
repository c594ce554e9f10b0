"""A larger accuracy study of the lane kernels than the test's (tests/test_lane_math.py).

    python scripts/lane_math_accuracy.py [n]      (n = 1,000,000 by default; needs mpmath)

Measures the largest error in ulps of `sin`, `cos` (the installed package's `_core._lane_math`,
scalar twin; the AVX2 path gives the same bits, tested) against mpmath at 40 digits on `n`
inputs: half uniform over `|x| <= 10` (the closed loop's range), half with the reduced argument
within `2^-10` of `+-pi/4` (where the kernel's roundings of `z = r^2` and of the tails weigh
most, the worst region of the test's samples), and of `pow_positive` for the stable preset's
`y = 5/7` and for `y = 1.5` on `n / 4` inputs log-uniform over `[1e-12, 1e6]`. Prints one line
per function; docs/SIMD.md quotes them.
"""

from __future__ import annotations

import math
import sys

import mpmath
import numpy as np

from ditsmpc import _core

mpmath.mp.dps = 40


def ulp_errors(computed, exact):
    out = np.empty(len(computed))
    for i, (c, t) in enumerate(zip(computed, exact)):
        _, e = mpmath.frexp(t)
        out[i] = float(abs(mpmath.mpf(float(c)) - t) / mpmath.ldexp(1, max(int(e) - 53, -1074)))
    return out


def main(n: int) -> None:
    rng = np.random.default_rng(2026)
    dense = rng.uniform(-10.0, 10.0, n // 2)
    k = rng.integers(-8, 8, n - n // 2)
    edge = k * (math.pi / 2) + rng.choice([-1.0, 1.0], len(k)) * (
        math.pi / 4 - rng.uniform(0.0, 2.0**-10, len(k))
    )
    x = np.concatenate([dense, edge])
    xs = [mpmath.mpf(float(v)) for v in x]
    for name, f in (("sin", mpmath.sin), ("cos", mpmath.cos)):
        got = _core._lane_math(name, x, path="scalar")
        err = ulp_errors(got, [f(v) for v in xs])
        i = int(np.argmax(err))
        print(f"{name}: max {err.max():.4f} ulp at x = {x[i]!r} over {len(x)} inputs", flush=True)
    xp = 10.0 ** rng.uniform(-12.0, 6.0, n // 4)
    for y in (5.0 / 7.0, 1.5):
        got = _core._lane_math("pow", xp, y=y, path="scalar")
        my = mpmath.mpf(y)
        err = ulp_errors(got, [mpmath.power(mpmath.mpf(float(v)), my) for v in xp])
        i = int(np.argmax(err))
        print(f"pow y={y:.6g}: max {err.max():.4f} ulp at x = {xp[i]!r} over {len(xp)} inputs",
              flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)
