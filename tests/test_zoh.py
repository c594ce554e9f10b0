"""Zero-order-hold discretisation ``ditsmpc.zoh(Al, Bl, Ts) -> (A, B)``.

References (both independent of the package):

* ``scipy.signal.cont2discrete(..., method="zoh")`` (double precision, scipy's expm), and
* ``mpmath.expm`` of the augmented matrix [[Al, Bl], [0, 0]] * Ts at 30 significant digits,
  rounded to float64 at the end.  This is the truly independent one (python-control's c2d wraps
  scipy, so it would not add anything).

A = exp(Al Ts), B = int_0^Ts exp(Al t) dt Bl, read off the top block row of
exp([[Al, Bl], [0, 0]] Ts).
"""

import subprocess
import sys
import textwrap

import mpmath
import numpy as np
import pytest
from scipy.signal import cont2discrete

import ditsmpc

EPS = np.finfo(float).eps
TOL_SMALL_NORM = 1e-12  # ||[Al Bl] Ts||_2 <= 1: measured package and scipy vs mpmath <= 3.3e-16
# ||[Al Bl] Ts||_2 in [2, 8], or the arm at Ts = 0.1, 0.5 (up to ~26): measured package-vs-mpmath
# <= 1.3e-15, scipy-vs-mpmath <= 2.2e-13 (scipy is the less accurate one here).
TOL_MODERATE_NORM = 1e-11


# ----------------------------------------------------------------------------------------------
# references
# ----------------------------------------------------------------------------------------------


def zoh_scipy(Al, Bl, Ts):
    m, p = Bl.shape
    Ad, Bd, _, _, _ = cont2discrete((Al, Bl, np.eye(m), np.zeros((m, p))), Ts, method="zoh")
    return np.asarray(Ad), np.asarray(Bd)


def zoh_mpmath(Al, Bl, Ts, dps=30):
    """exp([[Al, Bl], [0, 0]] * Ts) in mpmath with `dps` digits; float inputs are exact in mpf."""
    m, p = Bl.shape
    n = m + p
    with mpmath.workdps(dps):
        ts = mpmath.mpf(float(Ts))
        Z = mpmath.matrix(n, n)
        for i in range(m):
            for j in range(m):
                Z[i, j] = mpmath.mpf(float(Al[i, j])) * ts
            for j in range(p):
                Z[i, m + j] = mpmath.mpf(float(Bl[i, j])) * ts
        E = mpmath.expm(Z)
        Ed = np.array([[float(E[i, j]) for j in range(n)] for i in range(m)])
    return Ed[:, :m], Ed[:, m:]


def rel_fro(X, Xref):
    nref = np.linalg.norm(Xref)
    assert nref > 0
    return np.linalg.norm(np.asarray(X) - Xref) / nref


# ----------------------------------------------------------------------------------------------
# cases
# ----------------------------------------------------------------------------------------------

ARM_Q0 = [(0.0, 0.0), (-np.pi / 2, 0.0), (1.0, -2.0), (3.0, 1.0), (np.pi / 2, 0.0)]


def random_pairs(seed, target_lo, target_hi):
    """Random (Al, Bl, Ts): m in 1..6, p in 1..3, one stable and one unstable Al per size,
    scaled so that ||[Al Bl] Ts||_2 is drawn uniformly from [target_lo, target_hi]."""
    rng = np.random.default_rng(seed)
    cases = []
    for m in range(1, 7):
        for p in range(1, 4):
            for kind in ("stable", "unstable"):
                Al = rng.standard_normal((m, m))
                Bl = rng.standard_normal((m, p))
                max_re = np.linalg.eigvals(Al).real.max()
                shift = rng.uniform(0.1, 1.0)
                if kind == "stable":
                    Al = Al - (max_re + shift) * np.eye(m)
                else:
                    Al = Al - (max_re - shift) * np.eye(m)
                Ts = float(rng.choice([0.01, 0.1, 1.0]))
                target = rng.uniform(target_lo, target_hi)
                scale = target / (np.linalg.norm(np.hstack([Al, Bl]), 2) * Ts)
                Al, Bl = Al * scale, Bl * scale  # a positive scale keeps (un)stability
                eig_re = np.linalg.eigvals(Al).real
                assert (eig_re.max() < 0) if kind == "stable" else (eig_re.max() > 0)
                cases.append(pytest.param(Al, Bl, Ts, id=f"{kind}-m{m}-p{p}-Ts{Ts:g}"))
    return cases


SMALL_RANDOM = random_pairs(20250301, 0.2, 1.0)
MODERATE_RANDOM = random_pairs(777, 2.0, 8.0)


@pytest.fixture(scope="module", params=ARM_Q0, ids=lambda q: f"q0={q[0]:.3g},{q[1]:.3g}")
def arm_lin(request):
    Al, Bl = ditsmpc.Arm2().linearize(np.array(request.param, dtype=float))
    Al, Bl = np.asarray(Al), np.asarray(Bl)
    assert Al.shape == (4, 4) and Bl.shape == (4, 2)
    return Al, Bl


def check_against_refs(Al, Bl, Ts, tol):
    A, B = ditsmpc.zoh(Al, Bl, Ts)
    assert isinstance(A, np.ndarray) and isinstance(B, np.ndarray)
    assert A.dtype == np.float64 and B.dtype == np.float64
    assert A.shape == Al.shape and B.shape == Bl.shape
    As, Bs = zoh_scipy(Al, Bl, Ts)
    Am, Bm = zoh_mpmath(Al, Bl, Ts)
    errs = {
        "A vs scipy": rel_fro(A, As),
        "B vs scipy": rel_fro(B, Bs),
        "A vs mpmath": rel_fro(A, Am),
        "B vs mpmath": rel_fro(B, Bm),
    }
    print({k: f"{v:.2e}" for k, v in errs.items()})
    bad = {k: v for k, v in errs.items() if not v <= tol}
    assert not bad, f"relative Frobenius errors above {tol:g}: {bad}"
    return errs


# ----------------------------------------------------------------------------------------------
# accuracy
# ----------------------------------------------------------------------------------------------


def test_arm_linearization_ts_0_01(arm_lin):
    Al, Bl = arm_lin
    Ts = 0.01
    assert np.linalg.norm(np.hstack([Al, Bl]), 2) * Ts <= 1.0
    check_against_refs(Al, Bl, Ts, TOL_SMALL_NORM)


@pytest.mark.parametrize("Ts", [0.1, 0.5])
def test_arm_linearization_longer_ts(arm_lin, Ts):
    # ||[Al Bl] Ts||_2 reaches ~26 at the hanging position with Ts = 0.5: scaling and squaring
    # must be there; measured scipy-vs-mpmath error <= 2.2e-13 (upright arm, Ts = 0.5).
    Al, Bl = arm_lin
    check_against_refs(Al, Bl, Ts, TOL_MODERATE_NORM)


@pytest.mark.parametrize("Al,Bl,Ts", SMALL_RANDOM)
def test_random_pairs_small_norm(Al, Bl, Ts):
    assert np.linalg.norm(np.hstack([Al, Bl]), 2) * Ts <= 1.0 + 1e-12
    check_against_refs(Al, Bl, Ts, TOL_SMALL_NORM)


@pytest.mark.parametrize("Al,Bl,Ts", MODERATE_RANDOM)
def test_random_pairs_moderate_norm(Al, Bl, Ts):
    # Beyond the brief's norm <= 1: a plain truncated Taylor series without scaling would miss
    # 1e-11 here.
    check_against_refs(Al, Bl, Ts, TOL_MODERATE_NORM)


def test_mpmath_reference_is_sane():
    # The reference itself: scalar case exp(a Ts), (exp(a Ts) - 1)/a b.
    a, b, Ts = -0.7, 1.3, 0.9
    Am, Bm = zoh_mpmath(np.array([[a]]), np.array([[b]]), Ts)
    assert Am[0, 0] == pytest.approx(np.exp(a * Ts), rel=2 * EPS)
    assert Bm[0, 0] == pytest.approx(np.expm1(a * Ts) / a * b, rel=4 * EPS)


def double_integrator(n_joints):
    n = n_joints
    Al = np.zeros((2 * n, 2 * n))
    Al[:n, n:] = np.eye(n)
    Bl = np.zeros((2 * n, n))
    Bl[n:, :] = np.eye(n)
    return Al, Bl


@pytest.mark.parametrize("n_joints", [1, 2])
@pytest.mark.parametrize("h", [0.01, 0.1, 0.37, 1.0, 2.5])
def test_double_integrator_closed_form(n_joints, h):
    Al, Bl = double_integrator(n_joints)
    A, B = ditsmpc.zoh(Al, Bl, h)
    Aref = np.eye(2 * n_joints) + h * Al  # Al nilpotent: the series stops
    Bref = h * Bl + h**2 / 2 * Al @ Bl
    np.testing.assert_allclose(A, Aref, rtol=4 * EPS, atol=4 * EPS * np.abs(Aref).max())
    np.testing.assert_allclose(B, Bref, rtol=4 * EPS, atol=4 * EPS * np.abs(Bref).max())


def test_scalar_closed_form():
    # A = exp(a Ts), B = (exp(a Ts) - 1)/a * b for a 1x1 system, both signs of a.
    for a in (-3.0, -0.2, 0.5, 2.0):
        for b in (1.0, -4.5):
            Ts = 0.3
            A, B = ditsmpc.zoh(np.array([[a]]), np.array([[b]]), Ts)
            assert A[0, 0] == pytest.approx(np.exp(a * Ts), rel=1e-14)
            assert B[0, 0] == pytest.approx(np.expm1(a * Ts) / a * b, rel=1e-14)


def test_zero_matrix():
    Al = np.zeros((3, 3))
    Bl = np.arange(6.0).reshape(3, 2) + 1
    A, B = ditsmpc.zoh(Al, Bl, 0.25)
    np.testing.assert_array_equal(A, np.eye(3))
    np.testing.assert_allclose(B, 0.25 * Bl, rtol=4 * EPS)


def test_memory_layout_and_inputs_untouched():
    # nalgebra is column-major, NumPy row-major: a transposition bug shows on a non-symmetric
    # matrix; Fortran-ordered and strided inputs must give the same answer.
    rng = np.random.default_rng(5)
    Al = rng.standard_normal((5, 5)) * 0.1
    Bl = rng.standard_normal((5, 2)) * 0.1
    Al0, Bl0 = Al.copy(), Bl.copy()
    A, B = ditsmpc.zoh(Al, Bl, 1.0)
    np.testing.assert_array_equal(Al, Al0)
    np.testing.assert_array_equal(Bl, Bl0)
    As, Bs = zoh_scipy(Al, Bl, 1.0)
    assert rel_fro(A, As) <= TOL_SMALL_NORM and rel_fro(B, Bs) <= TOL_SMALL_NORM

    A_f, B_f = ditsmpc.zoh(np.asfortranarray(Al), np.asfortranarray(Bl), 1.0)
    np.testing.assert_allclose(A_f, A, rtol=0, atol=1e-15)
    np.testing.assert_allclose(B_f, B, rtol=0, atol=1e-15)

    big_A = np.zeros((10, 10))
    big_A[::2, ::2] = Al
    big_B = np.zeros((10, 6))
    big_B[::2, ::3] = Bl
    A_s, B_s = ditsmpc.zoh(big_A[::2, ::2], big_B[::2, ::3], 1.0)
    np.testing.assert_allclose(A_s, A, rtol=0, atol=1e-15)
    np.testing.assert_allclose(B_s, B, rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------------------------
# errors
# ----------------------------------------------------------------------------------------------


def test_exceptions_subclass_value_error():
    for name in ("ShapeError", "ParameterError", "ModelError"):
        exc = getattr(ditsmpc, name)
        assert isinstance(exc, type) and issubclass(exc, ValueError), name
    assert not issubclass(ditsmpc.ShapeError, ditsmpc.ParameterError)
    assert not issubclass(ditsmpc.ParameterError, ditsmpc.ShapeError)


GOOD_A = np.array([[0.0, 1.0], [-2.0, -0.5]])
GOOD_B = np.array([[0.0], [1.0]])


@pytest.mark.parametrize(
    "Al,Bl",
    [
        pytest.param(np.zeros((2, 3)), np.zeros((2, 1)), id="Al-not-square"),
        pytest.param(np.zeros((3, 2)), np.zeros((3, 1)), id="Al-tall"),
        pytest.param(GOOD_A, np.zeros((3, 1)), id="Bl-rows-mismatch"),
        pytest.param(GOOD_A, np.zeros((1, 1)), id="Bl-too-few-rows"),
        pytest.param(np.zeros(4), GOOD_B, id="Al-1d"),
        pytest.param(np.zeros((2, 2, 1)), GOOD_B, id="Al-3d"),
        pytest.param(GOOD_A, np.zeros((2, 1, 1)), id="Bl-3d"),
    ],
)
def test_wrong_shapes_raise_shape_error(Al, Bl):
    with pytest.raises(ditsmpc.ShapeError):
        ditsmpc.zoh(Al, Bl, 0.01)
    # and it is catchable as a ValueError
    with pytest.raises(ValueError):
        ditsmpc.zoh(Al, Bl, 0.01)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", ["Al", "Bl"])
def test_non_finite_entries_raise_parameter_error(bad, where):
    Al, Bl = GOOD_A.copy(), GOOD_B.copy()
    if where == "Al":
        Al[1, 0] = bad
    else:
        Bl[1, 0] = bad
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.zoh(Al, Bl, 0.01)


@pytest.mark.parametrize("Ts", [0.0, -0.0, -0.01, -1.0, np.nan, np.inf, -np.inf])
def test_bad_sample_time_raises_parameter_error(Ts):
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.zoh(GOOD_A, GOOD_B, Ts)
    with pytest.raises(ValueError):
        ditsmpc.zoh(GOOD_A, GOOD_B, Ts)


def test_huge_norm_raises_parameter_error_without_hang_or_panic():
    # exp(1e6) overflows: the result is not representable.  Run in a child process so that a
    # hang (scaling-and-squaring loop) or a Rust panic (PanicException is a BaseException)
    # shows as a clean failure instead of taking the test session down.
    code = textwrap.dedent(
        """
        import numpy as np, ditsmpc
        try:
            ditsmpc.zoh(1e6 * np.eye(2), np.ones((2, 1)), 1.0)
        except ditsmpc.ParameterError as e:
            print("PARAMETER_ERROR", e)
        except BaseException as e:
            print("OTHER", type(e).__module__, type(e).__name__, e)
        else:
            print("NO_ERROR")
        """
    )
    try:
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
        )
    except subprocess.TimeoutExpired:
        pytest.fail("ditsmpc.zoh(1e6*I, ., 1.0) did not return within 60 s")
    assert "PARAMETER_ERROR" in out.stdout, (out.stdout, out.stderr)


def test_huge_norm_in_process():
    # Same, in process, and with a huge Bl too (B = int exp(Al t) dt Bl overflows on its own).
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.zoh(1e6 * np.eye(2), np.ones((2, 1)), 1.0)
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.zoh(np.array([[700.0]]), np.array([[1e300]]), 1.0)
