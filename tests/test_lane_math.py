"""The lane math kernels (rust/lanes/: sin/cos and pow for issue 18's SIMD lanes) against mpmath.

Reference: mpmath at 40 significant digits (independent of the package and of any libm). The
error of a result is ``|computed - exact| / ulp(exact)``, ``ulp(t) = 2**(floor(log2|t|) - 52)``
(``2**-1074`` for subnormal ``t``). The kernels claim at most 1 ulp on every path (the scalar
twin, AVX2, AVX-512) and the same bits on all. Run with ``-s`` to see the measured maxima.
"""

import math

import mpmath
import numpy as np
import pytest

from ditsmpc import _core
from ditsmpc._core import ParameterError

mpmath.mp.dps = 40
LIMIT = 131072.0  # SIN_COS_LIMIT in rust/lanes/trig.rs
N = 20_000
RNG_SEED = 18
OVERFLOW = mpmath.ldexp(2**53 - 0.5, 1024 - 53)  # the smallest magnitude that rounds to inf


def ulp_error(computed, exact):
    """Errors in ulps of the exact values (mpf), one per entry."""
    out = np.empty(len(computed))
    for i, (c, t) in enumerate(zip(computed, exact)):
        if t == 0:
            out[i] = 0.0 if c == 0 else math.inf
            continue
        if abs(t) >= OVERFLOW:  # rounds to +-inf
            out[i] = 0.0 if abs(c) == math.inf and (c > 0) == (t > 0) else math.inf
            continue
        _, e = mpmath.frexp(t)  # t = m 2^e, 1/2 <= |m| < 1
        u = mpmath.ldexp(1, max(int(e) - 53, -1074))
        out[i] = float(abs(mpmath.mpf(float(c)) - t) / u)
    return out


def paths():
    """The paths this CPU can run (scalar always; sse2 on x86-64, avx2 and avx512 if present)."""
    found = ["scalar"]
    for path in ("sse2", "avx2", "avx512"):
        try:
            _core._lane_math("sin", np.zeros(1), path=path)
            found.append(path)
        except ParameterError:
            print(f"note: this CPU has no {path}, its path is not measured")
    return found


def trig_samples():
    """Dense over |x| <= 10, log-spread to the limit, and doubles next to multiples of pi/2."""
    rng = np.random.default_rng(RNG_SEED)
    dense = rng.uniform(-10.0, 10.0, N // 2)
    spread = 2.0 ** rng.uniform(-30.0, 17.0, N // 2 - 2000) * rng.choice([-1.0, 1.0], N // 2 - 2000)
    k = rng.integers(-int(LIMIT / (math.pi / 2)), int(LIMIT / (math.pi / 2)), 400)
    base = k * (math.pi / 2)
    near = (base[:, None] + np.arange(-2, 3)[None, :] * np.spacing(base)[:, None]).ravel()
    x = np.concatenate([dense, spread, near, [0.0, -0.0, 5e-324, 1e-300]])
    return x[np.abs(x) <= LIMIT]


def pow_samples():
    """x log-uniform in [1e-300, 1e300]; y in {5/7, 1/2, 0.9, 3.7, 4} or random in (0, 2]."""
    rng = np.random.default_rng(RNG_SEED + 1)
    x = 10.0 ** rng.uniform(-300.0, 300.0, N)
    ys = [5.0 / 7.0, 0.5, 0.9, 3.7, 4.0] + list(rng.uniform(0.0, 2.0, 3) + 1e-9)
    return x, ys


@pytest.fixture(scope="module")
def trig_reference():
    x = trig_samples()
    assert len(x) >= N
    xs = [mpmath.mpf(float(v)) for v in x]
    return x, {"sin": [mpmath.sin(v) for v in xs], "cos": [mpmath.cos(v) for v in xs]}


@pytest.mark.parametrize("function", ["sin", "cos"])
def test_trig_within_one_ulp_and_paths_agree(trig_reference, function):
    x, exact = trig_reference
    results = {}
    for path in paths():
        got = _core._lane_math(function, x, path=path)
        err = ulp_error(got, exact[function])
        worst = int(np.argmax(err))
        print(f"\n{function} [{path}]: max {err.max():.4f} ulp at x = {x[worst]!r} over {len(x)} samples")
        assert err.max() <= 1.0
        results[path] = got
    for path, got in results.items():
        assert np.array_equal(got.view(np.uint64), results["scalar"].view(np.uint64)), path


def test_pow_within_one_ulp_and_paths_agree():
    x, ys = pow_samples()
    xs = [mpmath.mpf(float(v)) for v in x]
    for y in ys:
        exact = [mpmath.power(v, mpmath.mpf(y)) for v in xs]
        inside = np.abs(y * np.log(x)) <= 700.0  # the vector kernel's range (rust/lanes/pow.rs)
        results = {}
        for path in paths():
            got = _core._lane_math("pow", x, y=y, path=path)
            err = ulp_error(got, exact)
            print(
                f"\npow y={y:.6g} [{path}]: max {err.max():.4f} ulp over {len(x)} samples, "
                f"{err[inside].max():.4f} on the {inside.sum()} in the vector kernel's range"
            )
            assert err.max() <= 1.0
            results[path] = got
        for path, got in results.items():
            assert np.array_equal(got.view(np.uint64), results["scalar"].view(np.uint64)), path


def test_outside_the_kernel_same_bits_on_both_paths():
    """Beyond the limit, non-finite and out-of-range inputs take the per-lane library path."""
    x = np.array([LIMIT, np.nextafter(LIMIT, np.inf), 1e6, -1e22, 1e300, np.inf, -np.inf, np.nan, 0.5])
    for function in ["sin", "cos"]:
        got = {p: _core._lane_math(function, x, path=p) for p in paths()}
        with np.errstate(invalid="ignore"):
            ref = np.sin(x) if function == "sin" else np.cos(x)
        np.testing.assert_array_equal(got["scalar"][1:-1], ref[1:-1])  # libm beyond the limit
        for g in got.values():
            assert np.array_equal(g.view(np.uint64), got["scalar"].view(np.uint64))
    xp = np.array([0.0, -0.0, 5e-324, -1.0, np.inf, np.nan, 1e300, 2.0])
    for y in [0.5, 3.0, 4.5, 0.0, -1.0]:
        got = {p: _core._lane_math("pow", xp, y=y, path=p) for p in paths()}
        for g in got.values():
            assert np.array_equal(g.view(np.uint64), got["scalar"].view(np.uint64))
    assert _core._lane_math("pow", np.array([0.0]), y=0.5)[0] == 0.0


def test_bad_arguments():
    with pytest.raises(ParameterError, match="function"):
        _core._lane_math("tan", np.zeros(3))
    with pytest.raises(ParameterError, match="y"):
        _core._lane_math("pow", np.zeros(3))
    with pytest.raises(ParameterError, match="y"):
        _core._lane_math("sin", np.zeros(3), y=1.0)
    with pytest.raises(ParameterError, match='path.*"scalar", "sse2", "avx2", "avx512" or "best"'):
        _core._lane_math("sin", np.zeros(3), path="neon")
    with pytest.raises(ValueError, match="x"):
        _core._lane_math("sin", np.zeros((2, 2)))
    with pytest.raises(ParameterError, match="x"):
        _core._lane_math("sin", ["a"])


def test_pow_tables_are_mpmaths():
    """rust/lanes/pow_table.rs is what scripts/pow_tables.py computes with mpmath: every table
    entry and constant of the lane ``pow``, regenerated here at 60 digits and compared as text
    (the literals are Python's shortest round-trip strings, so equal text is equal doubles)."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("pow_tables", root / "scripts" / "pow_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    tables = module.tables()
    assert (root / "rust" / "lanes" / "pow_table.rs").read_text() == module.rust(tables)
    # Independently of the generator: the properties the kernel's exactness rests on.
    q42 = mpmath.mpf(2) ** -42
    for i, (inv_c, hi, lo) in enumerate(tables["LOG_TABLE"]):
        assert mpmath.mpf(hi) / q42 == int(mpmath.mpf(hi) / q42)  # a multiple of 2^-42
        c = 1 + (mpmath.mpf(i) + 0.5) / 128  # the centre the kernel rebuilds from x's bits
        assert abs(mpmath.mpf(inv_c) * c - 1) <= mpmath.mpf(2) ** -53
        assert abs(mpmath.mpf(hi) + mpmath.mpf(lo) - mpmath.log(c)) < mpmath.mpf(2) ** -95
    hi = mpmath.mpf(tables["LN2_128_HI"])
    assert (hi * 2**42) == int(hi * 2**42)  # 35 significant bits at 2^-8: k * hi is exact
    assert abs(hi + tables["LN2_128_LO"] - mpmath.log(2) / 128) < mpmath.mpf(2) ** -96
