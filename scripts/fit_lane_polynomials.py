"""Fit the minimax polynomials of the lane trig kernel (rust/lanes/trig.rs). The lane `pow`
(rust/lanes/pow.rs) needs none since session 15: its tables come from scripts/pow_tables.py
and its short tails are Taylor's.

    python scripts/fit_lane_polynomials.py    (needs mpmath; prints the Rust constants)

Trig, on `z = r^2`, `r` in `[0, pi/4]` (the reduced argument, plus a margin for its rounding):

- `sin r = r + r z S(z)`, `S` of degree 5 approximating `(sin r - r) / r^3`;
- `cos r = 1 - z/2 + z^2 C(z)`, `C` of degree 5 approximating `(cos r - 1 + z/2) / r^4`.

Each polynomial minimizes the largest weighted error of the tail it produces (`z S(z)` against
`sin r / r - 1` for the sine, `z^2 C(z)` against `cos r - 1 + z/2` weighted by `1 / cos r` for
the cosine), by Remez's exchange at 60 digits. The coefficients are then
rounded to doubles, either all at once or one at a time, lowest first, each rounding followed
by a refit of the higher ones (so the later coefficients absorb the earlier roundings),
whichever errs less. The degrees were chosen by trying the neighbours (`fit(name, degree)`),
as the smallest whose rounded tails stay below `2^-56`: S 5 (2^-57.9), C 4 gives 2^-53.3 so 5
(2^-63.9). The script prints the constants and the largest relative error of each rounded
tail, measured at 60 digits on a grid of 20,000 points: the
approximation part of the kernel's error budget. An exchange that does not converge is an
error (the one-at-a-time rounding is then abandoned, and said so). The kernel's
whole error (reduction, roundings) is measured against mpmath by tests/test_lane_math.py.
"""

from __future__ import annotations

import mpmath as mp

mp.mp.dps = 60

#: The reduced arguments' excess over their nominal ranges (at `|x|` near `2^17`, the rounding
#: of `x 2/pi` can push `|r|` past `pi/4` by about `2^-35` relative).
MARGIN = 1 + mp.mpf(2) ** -30
#: Upper end of `r`: pi/4 and a little (the reduced argument can exceed pi/4 by its rounding).
Z_MAX = (mp.pi / 4 * MARGIN) ** 2


def _sin_target(z):
    r = mp.sqrt(z)
    return (mp.sin(r) - r) / (r * z) if z else mp.mpf(-1) / 6


def _cos_target(z):
    r = mp.sqrt(z)
    return (mp.cos(r) - 1 + z / 2) / (z * z) if z else mp.mpf(1) / 24


#: `name: (target, weight, interval, degree)`: the tail's error is `weight * (P - target)`,
#: relative to the function.
FUNCTIONS = {
    "S": (
        _sin_target,
        lambda z: z / (mp.sin(mp.sqrt(z)) / mp.sqrt(z)) if z else mp.mpf(0),
        (mp.mpf(0), Z_MAX),
        5,
    ),
    "C": (_cos_target, lambda z: z * z / mp.cos(mp.sqrt(z)), (mp.mpf(0), Z_MAX), 5),
}


def _poly(c, z):
    return mp.fsum(ck * z**k for k, ck in enumerate(c))


def _grid(interval, n):
    a, b = interval
    return [a + (b - a) * mp.mpf(i) / n for i in range(n + 1) if a + (b - a) * mp.mpf(i) / n]


def _remez(target, weight, interval, fixed, degree, iterations=40):
    """Minimax `P` of `degree` on `interval` with the first coefficients `fixed`, for the
    error `weight(z) (P(z) - target(z))`. Returns all coefficients."""
    a, b = interval
    free = degree + 1 - len(fixed)
    n = free + 1
    # Initial reference: Chebyshev nodes mapped to the interval (inside it: some weights
    # vanish at 0).
    pts = [a + (b - a) * (1 - mp.cos(mp.pi * (i + 0.5) / n)) / 2 for i in range(n)]
    coeffs = list(fixed) + [mp.mpf(0)] * free
    for _ in range(iterations):
        # Solve weight(z_i) (P(z_i) - f(z_i)) = (-1)^i E for the free coefficients and E.
        rows, rhs = [], []
        for i, z in enumerate(pts):
            w = weight(z)
            known = mp.fsum(c * z**k for k, c in enumerate(fixed))
            rows.append([w * z ** (len(fixed) + j) for j in range(free)] + [(-1) ** i])
            rhs.append(w * (target(z) - known))
        sol = mp.lu_solve(mp.matrix(rows), mp.matrix(rhs))
        coeffs = list(fixed) + [sol[j] for j in range(free)]
        err = lambda z: weight(z) * (_poly(coeffs, z) - target(z))  # noqa: E731
        # New reference: the extrema of the error between sign changes on a dense grid.
        grid = _grid(interval, 4000)
        vals = [err(z) for z in grid]
        groups, cur = [], [0]
        for i in range(1, len(grid)):
            if mp.sign(vals[i]) == mp.sign(vals[cur[-1]]):
                cur.append(i)
            else:
                groups.append(cur)
                cur = [i]
        groups.append(cur)
        ext = [max(g, key=lambda i: abs(vals[i])) for g in groups]
        if len(ext) < n:
            raise RuntimeError(f"no alternation of {n} points (found {len(ext)})")
        # Keep the n largest alternating extrema (drop the smallest from the ends).
        while len(ext) > n:
            if abs(vals[ext[0]]) < abs(vals[ext[-1]]):
                ext.pop(0)
            else:
                ext.pop()
        new = [grid[i] for i in ext]
        if max(abs(p - q) for p, q in zip(new, pts)) < (b - a) * mp.mpf(10) ** -12:
            return coeffs
        pts = new
    raise RuntimeError(f"no convergence in {iterations} exchanges")


def _max_error(coeffs, target, weight, interval):
    return max(abs(weight(z) * (_poly(coeffs, z) - target(z))) for z in _grid(interval, 20000))


def fit(name, degree=None):
    """The rounded coefficients of `name` (lowest first) and their largest weighted error."""
    target, weight, interval, default = FUNCTIONS[name]
    degree = default if degree is None else degree
    # Two roundings, the better kept: all coefficients at once, and one at a time, lowest
    # first, with a refit of the higher ones after each (better for S and C; for E the refits
    # do not converge, module doc, and the first rounding stands).
    at_once = [mp.mpf(float(c)) for c in _remez(target, weight, interval, [], degree)]
    candidates = [at_once]
    fixed: list = []
    try:
        while len(fixed) <= degree:
            c = _remez(target, weight, interval, fixed, degree)
            fixed.append(mp.mpf(float(c[len(fixed)])))
        candidates.append(fixed)
    except RuntimeError as e:
        print(f"// {name}: one-at-a-time rounding abandoned ({e})")
    best = min(candidates, key=lambda cs: _max_error(cs, target, weight, interval))
    return [float(c) for c in best], _max_error(best, target, weight, interval)


def main():
    for name in FUNCTIONS:
        coeffs, err = fit(name)
        print(f"// {name}: largest relative error of the tail {mp.nstr(err, 3)} "
              f"(2^{mp.nstr(mp.log(err, 2), 4)})")
        print(f"const {name}: [f64; {len(coeffs)}] = [")
        for c in coeffs:
            print(f"    {c!r},")
        print("];")


if __name__ == "__main__":
    main()
