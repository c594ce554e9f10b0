"""The two-link arm ``ditsmpc.Arm2`` (paper eqs. 1, 83-85; /work/shared/paper/EQUATIONS.md).

    M(q) q'' + C(q, q') q' + G(q) = tau,   s = [q1, q2, q1', q2']

    M = [[v + q01 + 2 q02 cos q2, q01 + q02 cos q2], [q01 + q02 cos q2, q01]]
    P = g1 g sin q1 + g2 g sin(q1 + q2),   G = dP/dq,   E = 1/2 q'^T M q' + P

Independent references used here (never the package checked against itself):
* the closed-form formulas above, written again in NumPy in this file;
* sympy: Christoffel symbols of M for C, d/dt M for the skew-symmetry property, grad P for G;
* scipy.integrate.solve_ivp(DOP853, rtol = atol = 1e-12) on the NumPy dynamics for `step`;
* a classical RK4 written here;
* central differences for the Jacobians.
"""

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import ditsmpc

DEFAULTS = dict(v=13.33, q01=8.98, q02=8.75, g=9.8, g1=15.0, g2=8.75)
# Every parameter distinct (g2 == q02 in the defaults only by coincidence: a mix-up would hide).
CUSTOM = dict(v=20.0, q01=5.0, q02=3.0, g=9.81, g1=10.0, g2=4.0)
PARAM_SETS = [pytest.param(DEFAULTS, id="defaults"), pytest.param(CUSTOM, id="custom")]
PARAM_NAMES = tuple(DEFAULTS)


def make_arm(p):
    return ditsmpc.Arm2(**p)


# ----------------------------------------------------------------------------------------------
# independent NumPy plant
# ----------------------------------------------------------------------------------------------


def M_ref(q, p):
    c2 = math.cos(q[1])
    m11 = p["v"] + p["q01"] + 2.0 * p["q02"] * c2
    m12 = p["q01"] + p["q02"] * c2
    return np.array([[m11, m12], [m12, p["q01"]]])


def C_ref(q, dq, p):
    s2 = math.sin(q[1])
    b = p["q02"]
    return np.array([[-b * dq[1] * s2, -b * (dq[0] + dq[1]) * s2], [b * dq[0] * s2, 0.0]])


def G_ref(q, p):
    c12 = math.cos(q[0] + q[1])
    return np.array(
        [p["g1"] * p["g"] * math.cos(q[0]) + p["g2"] * p["g"] * c12, p["g2"] * p["g"] * c12]
    )


def P_ref(q, p):
    return p["g1"] * p["g"] * math.sin(q[0]) + p["g2"] * p["g"] * math.sin(q[0] + q[1])


def E_ref(s, p):
    q, dq = s[:2], s[2:]
    return 0.5 * dq @ M_ref(q, p) @ dq + P_ref(q, p)


def f_ref(s, tau, p):
    q, dq = s[:2], s[2:]
    ddq = np.linalg.solve(M_ref(q, p), tau - C_ref(q, dq, p) @ dq - G_ref(q, p))
    return np.concatenate([dq, ddq])


def rk4_ref(s, tau, dt, p, substeps=1):
    """Classical RK4 (Kutta 1901), torque held over the step."""
    h = dt / substeps
    s = np.array(s, dtype=float)
    for _ in range(substeps):
        k1 = f_ref(s, tau, p)
        k2 = f_ref(s + 0.5 * h * k1, tau, p)
        k3 = f_ref(s + 0.5 * h * k2, tau, p)
        k4 = f_ref(s + h * k3, tau, p)
        s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return s


def solve_ref(s0, tau, T, p):
    sol = solve_ivp(
        lambda t, x: f_ref(x, tau, p), (0.0, T), np.asarray(s0, float),
        method="DOP853", rtol=1e-12, atol=1e-12, t_eval=[T],
    )
    assert sol.success, sol.message
    return sol.y[:, -1]


# ----------------------------------------------------------------------------------------------
# sympy references (built once)
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sym():
    q1, q2, dq1, dq2 = sp.symbols("q1 q2 dq1 dq2", real=True)
    v, q01, q02, g, g1, g2 = sp.symbols("v q01 q02 g g1 g2", positive=True)
    q = [q1, q2]
    dq = [dq1, dq2]
    M = sp.Matrix(
        [[v + q01 + 2 * q02 * sp.cos(q2), q01 + q02 * sp.cos(q2)],
         [q01 + q02 * sp.cos(q2), q01]]
    )
    # Christoffel construction: c_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i
    C = sp.zeros(2, 2)
    for k in range(2):
        for j in range(2):
            C[k, j] = sp.simplify(
                sum(
                    sp.Rational(1, 2)
                    * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                    * dq[i]
                    for i in range(2)
                )
            )
    Mdot = sp.zeros(2, 2)
    for i in range(2):
        Mdot += sp.diff(M, q[i]) * dq[i]
    P = g1 * g * sp.sin(q1) + g2 * g * sp.sin(q1 + q2)
    Gvec = sp.Matrix([sp.diff(P, qi) for qi in q])
    args = (q1, q2, dq1, dq2, v, q01, q02, g, g1, g2)
    fns = {
        name: sp.lambdify(args, expr, modules="numpy")
        for name, expr in dict(M=M, C=C, Mdot=Mdot, G=Gvec, P=P).items()
    }

    def ev(name, s, p):
        out = fns[name](*[float(x) for x in s], *[p[k] for k in PARAM_NAMES])
        return np.array(out, dtype=float).squeeze() if name != "P" else float(out)

    return ev


def random_states(seed, n, dq_max=3.0):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, 2))
    q[: n // 4] *= 3.0  # a few angles beyond one turn
    dq = rng.uniform(-dq_max, dq_max, (n, 2))
    return np.hstack([q, dq])


# ----------------------------------------------------------------------------------------------
# module
# ----------------------------------------------------------------------------------------------


def test_version_is_nonempty_string():
    assert isinstance(ditsmpc.__version__, str)
    assert ditsmpc.__version__.strip() != ""


def test_default_parameters_are_table_values():
    a, b = ditsmpc.Arm2(), ditsmpc.Arm2(**DEFAULTS)
    for s in random_states(1, 5):
        q, dq = s[:2], s[2:]
        np.testing.assert_array_equal(a.mass_matrix(q), b.mass_matrix(q))
        np.testing.assert_array_equal(a.gravity(q), b.gravity(q))
        np.testing.assert_array_equal(a.coriolis(q, dq), b.coriolis(q, dq))
    np.testing.assert_allclose(a.mass_matrix(np.zeros(2)), M_ref(np.zeros(2), DEFAULTS), rtol=1e-15)


# ----------------------------------------------------------------------------------------------
# mass matrix, Coriolis, gravity, energy
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("p", PARAM_SETS)
def test_mass_matrix_formula(p, sym):
    arm = make_arm(p)
    for s in random_states(2, 40):
        q = s[:2]
        M = np.asarray(arm.mass_matrix(q))
        assert M.shape == (2, 2) and M.dtype == np.float64
        np.testing.assert_allclose(M, M_ref(q, p), rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(M, sym("M", s, p), rtol=1e-14, atol=1e-14)


def test_mass_matrix_symmetric_positive_definite_det_range():
    arm = ditsmpc.Arm2()
    p = DEFAULTS
    dets = []
    for q2 in np.linspace(-2 * np.pi, 2 * np.pi, 721):
        for q1 in (-2.0, 0.0, 1.3):
            M = np.asarray(arm.mass_matrix(np.array([q1, q2])))
            assert M[0, 1] == M[1, 0]
            assert np.linalg.eigvalsh(M).min() > 0
            d = np.linalg.det(M)
            # closed form det = v q01 - q02^2 cos^2 q2 (needs the factor 2 in M11)
            assert d == pytest.approx(p["v"] * p["q01"] - p["q02"] ** 2 * np.cos(q2) ** 2, rel=1e-12)
            dets.append(d)
    # EQUATIONS.md quotes [43.14, 119.70]; the exact ends are 43.1409 (q2 = 0) and
    # 119.7034 (q2 = pi/2), so 119.70 is rounded down: the upper check uses 119.71.
    assert 43.14 <= min(dets) <= 43.15
    assert 119.70 <= max(dets) <= 119.71


@pytest.mark.parametrize("p", PARAM_SETS)
def test_coriolis_equals_christoffel_construction(p, sym):
    arm = make_arm(p)
    for s in random_states(3, 40):
        q, dq = s[:2], s[2:]
        C = np.asarray(arm.coriolis(q, dq))
        assert C.shape == (2, 2)
        Csym = sym("C", s, p)
        np.testing.assert_allclose(C, Csym, rtol=1e-13, atol=1e-13 * p["q02"] * np.abs(dq).max())
        # the closed form printed in the paper, too
        np.testing.assert_allclose(C, C_ref(q, dq, p), rtol=1e-13, atol=1e-13 * p["q02"] * np.abs(dq).max())


@pytest.mark.parametrize("p", PARAM_SETS)
def test_mdot_minus_2c_is_skew_symmetric(p, sym):
    arm = make_arm(p)
    for s in random_states(4, 40):
        q, dq = s[:2], s[2:]
        N = sym("Mdot", s, p) - 2.0 * np.asarray(arm.coriolis(q, dq))
        scale = p["q02"] * np.abs(dq).max()
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-13 * scale)
        # not vacuous: Mdot itself is far from skew here (C = 0 would fail)
        Md = sym("Mdot", s, p)
        assert np.abs(Md + Md.T).max() > 1e-6 or abs(math.sin(q[1]) * dq[1]) < 1e-6


@pytest.mark.parametrize("p", PARAM_SETS)
def test_gravity_is_gradient_of_potential(p, sym):
    arm = make_arm(p)
    for s in random_states(5, 40):
        q = s[:2]
        Gp = np.asarray(arm.gravity(q))
        assert Gp.shape == (2,) and Gp.dtype == np.float64
        np.testing.assert_allclose(Gp, sym("G", s, p), rtol=1e-13, atol=1e-12)
        # and numerically: central differences of P
        h = 1e-6
        grad = np.array([(P_ref(q + h * e, p) - P_ref(q - h * e, p)) / (2 * h) for e in np.eye(2)])
        np.testing.assert_allclose(Gp, grad, rtol=1e-7, atol=1e-6)


@pytest.mark.parametrize("p", PARAM_SETS)
def test_energy_formula(p, sym):
    arm = make_arm(p)
    for s in random_states(6, 40):
        q, dq = s[:2], s[2:]
        E = arm.energy(s)
        assert isinstance(E, float)
        Eref = 0.5 * dq @ sym("M", s, p) @ dq + sym("P", s, p)
        assert E == pytest.approx(Eref, rel=1e-13, abs=1e-11)
        assert E == pytest.approx(E_ref(s, p), rel=1e-13, abs=1e-11)


@pytest.mark.parametrize("p", PARAM_SETS)
def test_dynamics_equals_reference(p):
    arm = make_arm(p)
    rng = np.random.default_rng(7)
    for s in random_states(7, 40):
        tau = G_ref(s[:2], p) + rng.uniform(-50, 50, 2)
        ds = np.asarray(arm.dynamics(s, tau))
        assert ds.shape == (4,) and ds.dtype == np.float64
        ref = f_ref(s, tau, p)
        np.testing.assert_allclose(ds, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_inputs_not_modified():
    arm = ditsmpc.Arm2()
    s = np.array([0.3, -0.4, 0.5, 0.6])
    tau = np.array([10.0, -3.0])
    s0, tau0 = s.copy(), tau.copy()
    arm.dynamics(s, tau)
    out = arm.step(s, tau, 0.01)
    arm.jacobians(s, tau)
    np.testing.assert_array_equal(s, s0)
    np.testing.assert_array_equal(tau, tau0)
    assert not np.shares_memory(out, s)


# ----------------------------------------------------------------------------------------------
# integration
# ----------------------------------------------------------------------------------------------

# Measured with ditsmpc.Arm2.step (and identically with rk4_ref of this file), dt = 0.01,
# 10,000 steps: max |E(t) - E(0)| = 2.869e-5 J against |E(0) - E_rest| = 17.06 J, i.e. a
# relative drift of 1.682e-6.  RK4 is not symplectic: the drift is a slow, steady loss.
ENERGY_DRIFT_BOUND = 2.0e-6


def test_energy_conservation_unforced_100s():
    arm = ditsmpc.Arm2()
    p = DEFAULTS
    s = np.array([-np.pi / 2 + 0.3, 0.2, 0.0, 0.0])
    tau = np.zeros(2)
    E0 = arm.energy(s)
    E_rest = P_ref(np.array([-np.pi / 2, 0.0]), p)  # hanging at rest: the minimum of E
    scale = abs(E0 - E_rest)
    assert scale > 1.0
    max_dev = 0.0
    max_swing = 0.0
    for _ in range(10_000):
        s = np.asarray(arm.step(s, tau, 0.01))
        max_dev = max(max_dev, abs(arm.energy(s) - E0))
        max_swing = max(max_swing, abs(s[0] + np.pi / 2))
    drift = max_dev / scale
    print(f"energy: E0 - E_rest = {scale:.6g} J, max |E - E0| = {max_dev:.3e} J, relative {drift:.3e}")
    assert np.all(np.isfinite(s))
    assert max_swing > 0.1, "the arm did not move: a step that returns s conserves energy trivially"
    assert drift <= ENERGY_DRIFT_BOUND


# States and torque offsets near gravity compensation (tau = G(q) + dtau), dt = 0.01.
# For each: the measured RK4-vs-DOP853 one-step error constant C5 = err / dt^5 and the 1 s
# global error constant C4 = err / dt^4 (max-norm over the state, from rk4_ref).
STEP_CASES = [
    # q,                       dq,            dtau,          C5,   C4
    ([-np.pi / 2 + 0.3, 0.2], [0.5, -0.3], [0.3, -0.2], 7.6, 10.2),
    ([0.4, -0.7], [-0.8, 1.0], [-1.0, 0.5], 0.70, 1.56),
    ([1.0, 0.5], [0.2, 0.2], [0.5, 0.5], 1.23, 18.2),
    ([-2.5, 1.2], [1.5, -1.0], [0.0, -0.8], 7.9, 11.0),
    ([np.pi / 2 - 0.1, 0.1], [0.0, 0.0], [0.2, 0.1], 0.17, 85.3),  # near upright (unstable)
    ([3.0, -2.8], [-1.2, -1.5], [1.0, 1.0], 7.0, 194.0),
]
STEP_IDS = [f"case{i}" for i in range(len(STEP_CASES))]


@pytest.mark.parametrize("q,dq,dtau,C5,C4", STEP_CASES, ids=STEP_IDS)
def test_step_local_error_vs_dop853(q, dq, dtau, C5, C4):
    # RK4's local error is C5 dt^5 + O(dt^6).  Measured C5 <= 7.9 over these cases, so at
    # dt = 0.01 the error is <= 8e-10; the DOP853 reference (rtol = atol = 1e-12) agrees with a
    # 1e-13/1e-14 run to <= 1e-15 over one step, so it is 3+ orders more accurate.  Bound: 2 x the
    # measured constant.  Order: err(0.02)/err(0.01) measured 2^4.99 .. 2^5.02.
    arm = ditsmpc.Arm2()
    p = DEFAULTS
    q = np.array(q)
    s0 = np.concatenate([q, dq])
    tau = G_ref(q, p) + np.array(dtau)
    errs = {}
    for dt in (0.01, 0.02):
        s1 = np.asarray(arm.step(s0, tau, dt))
        assert s1.shape == (4,) and s1.dtype == np.float64
        errs[dt] = np.abs(s1 - solve_ref(s0, tau, dt, p)).max()
    order = math.log2(errs[0.02] / errs[0.01])
    print(f"local error {errs[0.01]:.3e} (C5 = {errs[0.01] / 0.01**5:.3g}), observed order {order:.3f}")
    assert errs[0.01] <= 2.0 * C5 * 0.01**5
    assert 4.7 <= order <= 5.3


@pytest.mark.parametrize("q,dq,dtau,C5,C4", STEP_CASES, ids=STEP_IDS)
def test_step_global_error_1s_vs_dop853(q, dq, dtau, C5, C4):
    # Over 1 s (100 steps of 0.01) the error is C4 dt^4; C4 depends on how much the state
    # amplifies errors (the near-upright and fast cases have C4 ~ 85 and 194).  Bound: 2 x the
    # measured constant.  The DOP853 reference differs from a 1e-13/1e-14 run by <= 4.5e-10 (the
    # upright case), <= 3e-12 elsewhere, far below the RK4 error (>= 1.5e-8).
    # Order: err(0.02)/err(0.01) measured 2^3.92 .. 2^4.25.
    arm = ditsmpc.Arm2()
    p = DEFAULTS
    q = np.array(q)
    s0 = np.concatenate([q, dq])
    tau = G_ref(q, p) + np.array(dtau)
    ref = solve_ref(s0, tau, 1.0, p)
    errs = {}
    for dt in (0.01, 0.02):
        s = s0.copy()
        for _ in range(int(round(1.0 / dt))):
            s = np.asarray(arm.step(s, tau, dt))
        errs[dt] = np.abs(s - ref).max()
    order = math.log2(errs[0.02] / errs[0.01])
    print(f"global error {errs[0.01]:.3e} (C4 = {errs[0.01] / 0.01**4:.3g}), observed order {order:.3f}")
    assert errs[0.01] <= 2.0 * C4 * 0.01**4
    assert 3.6 <= order <= 4.5


@pytest.mark.parametrize("substeps", [1, 2, 5])
@pytest.mark.parametrize("p", PARAM_SETS)
def test_step_is_classical_rk4_with_substeps(p, substeps):
    # Same scheme as rk4_ref: agreement to rounding (states O(1), one step).
    arm = make_arm(p)
    rng = np.random.default_rng(8)
    for s in random_states(8, 10):
        tau = G_ref(s[:2], p) + rng.uniform(-20, 20, 2)
        dt = 0.01 * rng.uniform(0.5, 3.0)
        out = np.asarray(arm.step(s, tau, dt, substeps=substeps))
        np.testing.assert_allclose(out, rk4_ref(s, tau, dt, p, substeps), rtol=1e-13, atol=1e-13)
    # substeps really subdivides: with 4 substeps the step is more accurate than with 1
    s0 = np.array([0.4, -0.7, -0.8, 1.0])
    tau = G_ref(s0[:2], p)
    ref = solve_ref(s0, tau, 0.05, p)
    e1 = np.abs(np.asarray(arm.step(s0, tau, 0.05, substeps=1)) - ref).max()
    e4 = np.abs(np.asarray(arm.step(s0, tau, 0.05, substeps=4)) - ref).max()
    assert e4 < e1 / 50  # ideal 4^4 = 256


# ----------------------------------------------------------------------------------------------
# Jacobians and linearization
# ----------------------------------------------------------------------------------------------


def central_jacobians(fun, s, tau, rel_step=1e-6):
    s = np.asarray(s, float)
    tau = np.asarray(tau, float)
    Al = np.zeros((4, 4))
    Bl = np.zeros((4, 2))
    for i in range(4):
        h = rel_step * max(1.0, abs(s[i]))
        e = np.zeros(4)
        e[i] = h
        Al[:, i] = (np.asarray(fun(s + e, tau)) - np.asarray(fun(s - e, tau))) / (2 * h)
    for i in range(2):
        h = rel_step * max(1.0, abs(tau[i]))
        e = np.zeros(2)
        e[i] = h
        Bl[:, i] = (np.asarray(fun(s, tau + e)) - np.asarray(fun(s, tau - e))) / (2 * h)
    return Al, Bl


@pytest.mark.parametrize("p", PARAM_SETS)
def test_jacobians_equal_central_differences(p):
    # FD error: truncation ~ h^2 |f'''| ~ 1e-12 * 100, rounding ~ eps |f| / h ~ 1e-16 * 300 / 1e-6
    # = 3e-8; tolerance 1e-6 (relative and absolute).
    arm = make_arm(p)
    rng = np.random.default_rng(9)
    for s in random_states(9, 30):
        tau = G_ref(s[:2], p) + rng.uniform(-50, 50, 2)
        Al, Bl = arm.jacobians(s, tau)
        Al, Bl = np.asarray(Al), np.asarray(Bl)
        assert Al.shape == (4, 4) and Bl.shape == (4, 2)
        assert Al.dtype == np.float64 and Bl.dtype == np.float64
        A_pkg, B_pkg = central_jacobians(arm.dynamics, s, tau)
        A_ref, B_ref = central_jacobians(lambda x, u: f_ref(x, u, p), s, tau)
        for A_fd, B_fd in ((A_pkg, B_pkg), (A_ref, B_ref)):
            np.testing.assert_allclose(Al, A_fd, rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(Bl, B_fd, rtol=1e-6, atol=1e-6)
        # structure: dq' = dq, and Bl's lower block is exactly M^-1
        np.testing.assert_allclose(Al[:2], np.hstack([np.zeros((2, 2)), np.eye(2)]), atol=1e-12)
        np.testing.assert_allclose(Bl[:2], 0.0, atol=1e-12)
        np.testing.assert_allclose(Bl[2:], np.linalg.inv(M_ref(s[:2], p)), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("p", PARAM_SETS)
def test_linearize_is_jacobians_at_equilibrium(p):
    arm = make_arm(p)
    for q0 in ([0.0, 0.0], [-np.pi / 2, 0.0], [1.0, -2.0], [3.0, 1.0], [np.pi / 2, 0.0], [-0.7, 2.2]):
        q0 = np.array(q0)
        s0 = np.concatenate([q0, np.zeros(2)])
        u0 = np.asarray(arm.gravity(q0))
        # it is an equilibrium
        np.testing.assert_allclose(np.asarray(arm.dynamics(s0, u0)), 0.0, atol=1e-12)
        Al, Bl = arm.linearize(q0)
        Aj, Bj = arm.jacobians(s0, u0)
        np.testing.assert_allclose(Al, Aj, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(Bl, Bj, rtol=1e-13, atol=1e-13)
        # independent check: at rest, Al's lower-left block is -M^-1 dG/dq
        dG = np.array(
            [(G_ref(q0 + 1e-6 * e, p) - G_ref(q0 - 1e-6 * e, p)) / 2e-6 for e in np.eye(2)]
        ).T
        Minv = np.linalg.inv(M_ref(q0, p))
        np.testing.assert_allclose(Al[2:, :2], -Minv @ dG, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(Al[2:, 2:], 0.0, atol=1e-12)  # no velocity terms at rest


# ----------------------------------------------------------------------------------------------
# errors
# ----------------------------------------------------------------------------------------------

S = np.array([0.1, 0.2, 0.3, 0.4])
Q = S[:2]
DQ = S[2:]
TAU = np.array([1.0, 2.0])


def call_cases(s_bad=None, q_bad=None, dq_bad=None, tau_bad=None):
    """(name, callable) for every method, with the given bad argument substituted."""
    arm = ditsmpc.Arm2()
    cases = []
    if q_bad is not None:
        cases += [
            ("mass_matrix(q)", lambda: arm.mass_matrix(q_bad)),
            ("coriolis(q)", lambda: arm.coriolis(q_bad, DQ)),
            ("gravity(q)", lambda: arm.gravity(q_bad)),
            ("linearize(q0)", lambda: arm.linearize(q_bad)),
        ]
    if dq_bad is not None:
        cases += [("coriolis(dq)", lambda: arm.coriolis(Q, dq_bad))]
    if s_bad is not None:
        cases += [
            ("dynamics(s)", lambda: arm.dynamics(s_bad, TAU)),
            ("energy(s)", lambda: arm.energy(s_bad)),
            ("jacobians(s)", lambda: arm.jacobians(s_bad, TAU)),
            ("step(s)", lambda: arm.step(s_bad, TAU, 0.01)),
        ]
    if tau_bad is not None:
        cases += [
            ("dynamics(tau)", lambda: arm.dynamics(S, tau_bad)),
            ("jacobians(tau)", lambda: arm.jacobians(S, tau_bad)),
            ("step(tau)", lambda: arm.step(S, tau_bad, 0.01)),
        ]
    return cases


def assert_all_raise(cases, exc):
    missed = []
    for name, fn in cases:
        try:
            fn()
        except exc:
            continue
        except BaseException as e:  # noqa: BLE001 - report a wrong type (or a panic) by name
            missed.append(f"{name}: {type(e).__name__}: {e}")
        else:
            missed.append(f"{name}: no error")
    assert not missed, f"expected {exc.__name__}:\n" + "\n".join(missed)


@pytest.mark.parametrize(
    "bad2,bad4",
    [
        (np.zeros(3), np.zeros(3)),
        (np.zeros(1), np.zeros(5)),
        (np.zeros((2, 1)), np.zeros((4, 1))),
        (np.zeros((1, 2)), np.zeros((2, 2))),
        (np.zeros(0), np.zeros(0)),
    ],
    ids=["len3", "len1-len5", "column", "row-2d", "empty"],
)
def test_wrong_shapes_raise_shape_error(bad2, bad4):
    cases = call_cases(s_bad=bad4, q_bad=bad2, dq_bad=bad2, tau_bad=bad2)
    assert_all_raise(cases, ditsmpc.ShapeError)
    assert_all_raise(cases, ValueError)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs_raise_parameter_error(bad):
    q = Q.copy()
    q[1] = bad
    dq = DQ.copy()
    dq[0] = bad
    s = S.copy()
    s[3] = bad
    tau = TAU.copy()
    tau[0] = bad
    cases = call_cases(s_bad=s, q_bad=q, dq_bad=dq, tau_bad=tau)
    assert_all_raise(cases, ditsmpc.ParameterError)
    assert_all_raise(cases, ValueError)


@pytest.mark.parametrize("dt", [0.0, -0.01, np.nan, np.inf])
def test_bad_dt_raises_parameter_error(dt):
    arm = ditsmpc.Arm2()
    with pytest.raises(ditsmpc.ParameterError):
        arm.step(S, TAU, dt)
    with pytest.raises(ValueError):
        arm.step(S, TAU, dt, substeps=3)


@pytest.mark.parametrize("substeps", [0, -1])
def test_bad_substeps_raise_parameter_error(substeps):
    arm = ditsmpc.Arm2()
    with pytest.raises(ditsmpc.ParameterError):
        arm.step(S, TAU, 0.01, substeps=substeps)


@pytest.mark.parametrize("name", PARAM_NAMES)
@pytest.mark.parametrize("value", [0.0, -1.0, np.nan, np.inf])
def test_bad_plant_parameters_raise_parameter_error(name, value):
    # Every non-positive inertial or gravity coefficient is refused; g itself may be 0 (an arm
    # moving in a horizontal plane, no gravity), so g = 0 is accepted and tested below.
    if name == "g" and value == 0.0:
        arm = ditsmpc.Arm2(g=0.0)
        np.testing.assert_array_equal(arm.gravity([0.3, -0.2]), [0.0, 0.0])
        return
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.Arm2(**{name: value})


def test_parameters_giving_indefinite_mass_matrix_raise_parameter_error():
    # Beyond the brief: all positive, but v q01 - q02^2 < 0, so det M(q2 = 0) < 0 (no mass
    # matrix).  EQUATIONS.md makes positive definiteness the reason for the factor 2.
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.Arm2(v=1.0, q01=1.0, q02=5.0)


def test_exceptions_subclass_value_error():
    for exc in (ditsmpc.ShapeError, ditsmpc.ParameterError):
        assert issubclass(exc, ValueError)
