"""Constrained DITSMPC (docs/CONSTRAINTS.md): the keywords, the QP against DAQP on problems built
here from the paper's matrices (eq. 66), the limits along closed-loop runs, diagnostics and
``SimulationResult.active_constraints``."""

import math

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, Scenario, Sinusoids, simulate
from ditsmpc import _core

daqp = pytest.importorskip("daqp")


def fast(omega=2.0, duration=4.0, sigma=0.025):
    return Scenario(reference=Sinusoids([[(1.0, omega, 0.0)], [(1.0, omega, math.pi / 2)]]),
                    duration=duration, Ts=0.01, torque_noise_sigma=sigma)


LIMITS = {"tau_max": [250.0, 95.0], "dtau_max": [2.0, 2.0]}


def test_keywords_are_validated_by_name():
    for kw, match in [
        ({"Nc": 0}, "^Nc"), ({"Nc": 11}, "^Nc"), ({"dtau_max": [-1.0, 1.0]}, "^dtau_max"),
        ({"solver": "clarabel"}, "^solver"), ({"solver": "osqp", "constrained": True}, "solver"),
        ({"constrained": "yes"}, "constrained"), ({"constrained": True, "N": 200}, "^N"),
        ({"constrained": True, "N": 200, "Nc": 150}, "^Nc"),
    ]:
        with pytest.raises(ditsmpc.ParameterError, match=match):
            Controller.stable("ditsmpc", **kw)
    with pytest.raises(ditsmpc.ShapeError, match="^dtau_max"):
        Controller.stable("ditsmpc", dtau_max=[1.0, 2.0, 3.0])
    # dtau_max is shared with the clipping laws; the QP keywords are DITSMPC's own.
    assert "dtau_max" in ditsmpc.METHODS["ctc"] and "dtau_max" in ditsmpc.METHODS["ditsmc"]
    assert {"constrained", "Nc", "solver"} <= set(ditsmpc.METHODS["ditsmpc"])
    with pytest.raises(ditsmpc.ParameterError, match="constrained"):
        Controller.stable("ditsmc", constrained=True)
    c = Controller.stable("ditsmpc", constrained=True, Nc=4, solver="clarabel", **LIMITS)
    assert c.config["constrained"] is True and c.config["Nc"] == 4 and c.config["solver"] == "clarabel"


def dense(cb, lam1, y, nh, nc, h, g):
    """H and g of eq. 67 (halved) from dense Phi = (L E) kron P, Psi, Gamma, Xi."""
    n = 2
    p = lam1 * np.asarray(cb).reshape(2, 2)
    lower = np.tril(np.ones((nh, nh)))
    e = np.zeros((nh, nc))
    for k in range(nh):
        e[k, min(k, nc - 1)] = 1.0
    phi = np.kron(lower @ e, p)
    psi = np.kron(np.ones((nh, 1)), np.eye(n))
    gamma = np.kron(lower, lam1 * np.eye(n))
    xi = np.tile(g, nh)
    hess = phi.T @ phi + y * np.eye(n * nc)
    grad = phi.T @ (psi @ h + gamma @ xi)
    return hess, grad


def rows(nc, u_eq, tau_max, dtau_max, tau_prev):
    """A z in [lo, hi]: the torque box of u_eq + z_k and the rate boxes (docs/CONSTRAINTS.md)."""
    n, m = 2, 2 * nc
    a, lo, hi = [], [], []
    tp = np.clip(tau_prev, -tau_max, tau_max)
    for k in range(nc):
        for i in range(n):
            j = k * n + i
            row = np.zeros(m)
            row[j] = 1.0
            a.append(row), lo.append(-tau_max[i] - u_eq[i]), hi.append(tau_max[i] - u_eq[i])
            if tau_max[i] == 0 and dtau_max[i] == 0:
                continue
            row = np.zeros(m)
            row[j] = 1.0
            if k == 0:
                a.append(row), lo.append(tp[i] - dtau_max[i] - u_eq[i]), hi.append(tp[i] + dtau_max[i] - u_eq[i])
            else:
                row[j - n] = -1.0
                a.append(row), lo.append(-dtau_max[i]), hi.append(dtau_max[i])
    return np.array(a), np.array(lo), np.array(hi)


def random_problem(rng):
    nh = int(rng.integers(1, 13))
    nc = int(rng.integers(1, nh + 1))
    lam1 = float(np.exp(rng.uniform(np.log(0.2), np.log(5.0))))
    cb = (rng.normal(size=(2, 2)) * 0.3 + np.diag(1.0 + rng.uniform(0, 2, 2))) * np.exp(rng.uniform(np.log(1e-6), 0.0))
    p2 = np.linalg.norm(lam1 * cb) ** 2
    y = 0.0 if rng.uniform() < 0.15 else p2 * float(np.exp(rng.uniform(np.log(1e-3), np.log(1e6))))
    s = float(np.exp(rng.uniform(np.log(0.1), np.log(100.0))))
    u_eq = rng.normal(size=2) * 2 * s
    tau_max = rng.uniform(0.2, 3.0, 2) * s
    # A rate limit far above every torque in place of none (the helper takes finite limits).
    dtau_max = np.where(rng.uniform(size=2) < 0.15, 1e12 * s, rng.uniform(0.05, 2.0, 2) * s)
    tau_prev = rng.uniform(-1, 1, 2) * tau_max
    hs = s * float(np.exp(rng.uniform(np.log(1e-3), np.log(10.0)))) * (p2 + y) / math.sqrt(p2)
    h, g = rng.normal(size=2) * hs, rng.normal(size=2) * hs * 0.3
    return dict(cb=cb.ravel(), u_eq=u_eq, h=h, innovation=g, tau_prev=tau_prev, tau_max=tau_max,
                dtau_max=dtau_max, N=nh, Nc=nc, lambda1=lam1, Y=y)


def test_the_shipped_solver_matches_daqp_on_random_problems():
    rng = np.random.default_rng(13)
    worst = 0.0
    active = 0
    for k in range(1500):
        pr = random_problem(rng)
        hess, grad = dense(pr["cb"], pr["lambda1"], pr["Y"], pr["N"], pr["Nc"], pr["h"], pr["innovation"])
        a, lo, hi = rows(pr["Nc"], pr["u_eq"], pr["tau_max"], pr["dtau_max"], pr["tau_prev"])
        scale = max(np.max(np.abs(hess)), 1e-300)
        big = 1e30
        x, _, flag, _ = daqp.solve(hess / scale, grad / scale, a, np.minimum(hi, big), np.maximum(lo, -big))
        assert flag == 1, f"problem {k}: daqp exit flag {flag}"
        got = _core._constrained_qp(**pr)
        z = got["moves"]
        size = max(np.max(np.abs(pr["u_eq"])), np.max(pr["tau_max"]), np.max(np.abs(z)))
        err = np.max(np.abs(z - x)) / size
        worst = max(worst, err)
        assert err <= 1e-8, f"problem {k}: {err:.3g} relative to daqp, {got['status']}"
        viol = np.max(np.maximum(a @ z - hi, lo - a @ z)) / size
        assert viol <= 1e-12, f"problem {k}: violation {viol:.3g}"
        assert np.all(np.abs(got["tau"]) <= pr["tau_max"])
        active += len(got["active"])
    assert active > 0
    print(f"worst difference to DAQP: {worst:.3g}")


def test_the_limits_hold_along_a_run_and_diagnostics_report_the_qp():
    sc = fast()
    for solver in ("active_set", "clarabel"):
        c = Controller.stable("ditsmpc", constrained=True, solver=solver, **LIMITS)
        res = simulate(c, sc, 0)
        assert res.success, res.message
        assert res.active_constraints.shape == (res.tau.shape[0],)
        assert res.active_constraints.max() > 0
        assert np.all(np.abs(res.tau) <= np.array(LIMITS["tau_max"]))
        rate = np.abs(np.diff(res.tau, axis=0))
        assert np.all(rate <= np.array(LIMITS["dtau_max"]) * (1 + 1e-12))
    c = Controller.stable("ditsmpc", constrained=True, **LIMITS)
    d = c.diagnostics()
    assert d["solver_status"] == "not_run"
    ref = sc.reference
    s0 = np.array([0.0, 1.0, 2.0, 0.0])
    c.step(s0, [0.0, 1.0, 2.0, 0.0], [0.02, 0.9998, 1.9996, -0.04])
    d = c.diagnostics()
    assert d["solver_status"] in ("unconstrained", "optimal")
    assert d["active_constraints"] == len(d["active"]) and d["solver_iterations"] >= 0
    assert ref is not None


def test_rate_clipping_without_the_qp_keeps_both_limits():
    res = simulate(Controller.stable("ditsmpc", **LIMITS), fast(), 0)
    assert res.success, res.message
    assert np.all(np.abs(res.tau) <= np.array(LIMITS["tau_max"]))
    assert np.all(np.abs(np.diff(res.tau, axis=0)) <= np.array(LIMITS["dtau_max"]) * (1 + 1e-12))
    assert res.active_constraints.max() > 0
    # ctc (no surface) clips the rate too.
    res = simulate(Controller.stable("ctc", **LIMITS), fast(), 0)
    assert np.all(np.abs(np.diff(res.tau, axis=0)) <= np.array(LIMITS["dtau_max"]) * (1 + 1e-12))


def test_inactive_limits_change_nothing_and_the_state_survives_pickling():
    import pickle

    sc = fast(omega=0.5, duration=3.0)
    a = simulate(Controller.stable("ditsmpc"), sc, 1)
    b = simulate(Controller.stable("ditsmpc", constrained=True, tau_max=[1e6, 1e6], dtau_max=[1e6, 1e6]), sc, 1)
    np.testing.assert_array_equal(a.tau, b.tau)
    c = Controller.stable("ditsmpc", constrained=True, **LIMITS)
    res = simulate(c, fast(duration=2.0, sigma=0.0), 0)
    for k in range(100):
        s = np.concatenate([res.q[k], res.dq[k]])
        c.step(s, [math.sin(2 * k * 0.01), math.cos(2 * k * 0.01), 2 * math.cos(2 * k * 0.01), -2 * math.sin(2 * k * 0.01)],
               [math.sin(2 * (k + 1) * 0.01), math.cos(2 * (k + 1) * 0.01), 2 * math.cos(2 * (k + 1) * 0.01), -2 * math.sin(2 * (k + 1) * 0.01)])
    copy = pickle.loads(pickle.dumps(c))
    for k in range(100, 200):
        s = np.concatenate([res.q[k], res.dq[k]])
        r = [math.sin(2 * k * 0.01), math.cos(2 * k * 0.01), 2 * math.cos(2 * k * 0.01), -2 * math.sin(2 * k * 0.01)]
        rn = [math.sin(2 * (k + 1) * 0.01), math.cos(2 * (k + 1) * 0.01), 2 * math.cos(2 * (k + 1) * 0.01), -2 * math.sin(2 * (k + 1) * 0.01)]
        np.testing.assert_array_equal(c.step(s, r, rn), copy.step(s, r, rn))


def _sig(x, a):
    return np.sign(x) * np.abs(x) ** a


def numpy_rolled_nominal(c, s0, r, rn, f_prev, cd):
    """Eq. 16 rolled forward with u_mp = 0 on the controller's fixed model (written here from
    docs/CONSTRAINTS.md, not from the core): the estimate held as the input disturbance
    B (CB)^-1 cd, the reference extrapolated with its last increment."""
    d = c.diagnostics()
    A, B, C = (np.asarray(d[k]) for k in ("A", "B", "C"))
    cfg = c.config
    l1, l2, alpha, scale = cfg["lambda1"], cfg["lambda2"], cfg["alpha"], cfg["integral_scale"]
    nc = cfg["Nc"] or cfg["N"]
    CB, CA = C @ B, C @ A
    CBi = np.linalg.inv(CB)
    yr0, yr1 = C @ np.asarray(r, float), C @ np.asarray(rn, float)
    step = yr1 - yr0
    x = np.asarray(s0, float)
    e = C @ x - yr0
    h = l1 * e + l2 * f_prev
    f = f_prev + scale * _sig(e, alpha)
    u = CBi @ (h / l1 - (l2 / l1) * f + yr1 - CA @ x - cd)
    out = [u]
    for k in range(1, nc):
        x = A @ x + B @ (u + CBi @ cd)
        e = C @ x - (yr1 + (k - 1) * step)
        h = l1 * e + l2 * f
        f = f + scale * _sig(e, alpha)
        u = CBi @ (h / l1 - (l2 / l1) * f + (yr1 + k * step) - CA @ x - cd)
        out.append(u)
    return np.array(out)


def test_nominal_keyword_is_validated_and_listed_by_the_core():
    assert _core.NOMINAL_SEQUENCES == ("frozen", "rolled")
    assert "nominal" in ditsmpc.METHODS["ditsmpc"] and "nominal" not in ditsmpc.METHODS["ctc"]
    assert Controller.stable("ditsmpc").config["nominal"] == "frozen"
    with pytest.raises(ditsmpc.ParameterError, match="^nominal"):
        Controller.stable("ditsmpc", nominal="rolled", **LIMITS)
    with pytest.raises(ditsmpc.ParameterError, match="nominal"):
        Controller.stable("ditsmpc", constrained=True, nominal="extrapolated", **LIMITS)
    with pytest.raises(ditsmpc.ParameterError, match="nominal"):
        Controller.stable("ctc", nominal="rolled")
    c = Controller.stable("ditsmpc", constrained=True, nominal="rolled", **LIMITS)
    assert c.config["nominal"] == "rolled"


@pytest.mark.parametrize("nc", [10, 4])
def test_the_rolled_nominal_sequence_equals_a_numpy_roll_forward(nc):
    f_prev, cd = np.array([0.01, -0.02]), np.array([0.003, -0.002])
    c = Controller.stable("ditsmpc", constrained=True, nominal="rolled", model="fixed", q0=[0.3, 0.8], Nc=nc,
                          d_init=cd.tolist(), f_init=f_prev.tolist(), Y=1e-7, **LIMITS)
    s0 = np.array([0.31, 0.79, 0.4, -0.3])
    r, rn = [0.3, 0.8, 0.5, -0.2], [0.305, 0.798, 0.49, -0.21]
    tau = c.step(s0, r, rn)
    got = c.diagnostics()["nominal_u_eq"]
    want = numpy_rolled_nominal(c, s0, r, rn, f_prev, cd)
    assert got.shape == (nc, 2)
    err = np.max(np.abs(got - want)) / np.max(np.abs(want))
    assert err <= 1e-12, err
    # The sequence moves (else the test would not tell rolled from frozen), and the applied torque
    # keeps both limits around tau(-1) = G(q(0)).
    assert np.max(np.abs(got - got[0])) > 1.0
    g0 = c.plant.gravity(s0[:2])
    assert np.all(np.abs(tau) <= np.array(LIMITS["tau_max"]) + 1e-9)
    assert np.all(np.abs(tau - g0) <= np.array(LIMITS["dtau_max"]) * (1 + 1e-12))
    # The frozen sequence is u_eq(t) repeated, the same u_eq(t) as the rolled one's first entry.
    fz = Controller.stable("ditsmpc", constrained=True, model="fixed", q0=[0.3, 0.8], Nc=nc,
                           d_init=cd.tolist(), f_init=f_prev.tolist(), Y=1e-7, **LIMITS)
    fz.step(s0, r, rn)
    np.testing.assert_array_equal(fz.diagnostics()["nominal_u_eq"], np.tile(got[0], (nc, 1)))


def test_rolled_nominal_keeps_the_limits_and_equals_the_unconstrained_law_when_inactive():
    sc = fast()
    for y in (4500.0, 1e-7):
        res = simulate(Controller.stable("ditsmpc", constrained=True, nominal="rolled", Y=y, **LIMITS), sc, 0)
        assert res.success, res.message
        assert res.active_constraints.max() > 0
        assert np.max(np.abs(res.tau) - np.array(LIMITS["tau_max"])) <= 1e-9
        assert np.all(np.abs(np.diff(res.tau, axis=0)) <= np.array(LIMITS["dtau_max"]) * (1 + 1e-12))
    slow = fast(omega=0.5, duration=3.0)
    a = simulate(Controller.stable("ditsmpc", Y=1e-7), slow, 1)
    b = simulate(Controller.stable("ditsmpc", Y=1e-7, constrained=True, nominal="rolled",
                                   tau_max=[1e6, 1e6], dtau_max=[1e6, 1e6]), slow, 1)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert b.active_constraints.max() == 0
