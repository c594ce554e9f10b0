"""The disturbance observers (issue 12): the Kalman filter against an independent NumPy filter,
``estimator="delay"`` bit-identical to the default, bad input, ``d_init="model"``, the new
disturbances of ``Scenario``. (The closed-form error sequences on the linear model are in
rust/tests/observers.rs.)"""

import json
import math
import pickle

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, Scenario, Sinusoids, StepDisturbance, simulate
from ditsmpc.scenarios import paper_main

LAWS = ("ditsmc", "aditsmc", "ditsmpc")
SHORT = paper_main.replace(duration=3.0)


def closed_loop(c, steps=1000, seed=0, sensor=1e-4):
    """Steps ``c`` on the nonlinear arm along paper_main's reference with torque noise and
    sensor noise; returns per step the measured output, the prediction and the estimate."""
    rng = np.random.default_rng(seed)
    arm = ditsmpc.Arm2()
    kappa = c.config["kappa"]
    sc = paper_main.replace(duration=steps * 0.01)
    q_r, dq_r = sc.reference_samples()
    s = np.r_[q_r[0], dq_r[0]]
    ys, preds, ests = [], [], []
    for k in range(steps):
        m = s + np.r_[sensor * rng.standard_normal(2), 10 * sensor * rng.standard_normal(2)]
        tau = c.step(m, np.r_[q_r[k], dq_r[k]], np.r_[q_r[k + 1], dq_r[k + 1]])
        ys.append(m[:2] + kappa * m[2:])
        preds.append(c.predicted_output)
        ests.append(c.disturbance_estimate)
        s = arm.step(s, tau + 0.025 * rng.standard_normal(2), 0.01)
    return np.array(ys), np.array(preds), np.array(ests)


@pytest.mark.parametrize("p0", [None, 1e-5])
@pytest.mark.parametrize("law", LAWS)
def test_kalman_equals_an_independent_numpy_filter(law, p0):
    q, r = 3e-9, 2e-8
    kw = dict(estimator="kalman", kalman_q=q, kalman_r=r, d_init=[1e-4, -2e-4])
    if p0 is not None:
        kw["kalman_p0"] = p0
    y, pred, est = closed_loop(Controller.stable(law, **kw))
    # The filter of the random walk w(t) = w(t-1) + xi, measured through the residual
    # z(t) = y(t) - pred(t-1) = w(t-1) + nu: the textbook scalar recursion per output.
    if p0 is None:
        # Steady state: the positive root of P^2 - q P - q r = 0 (prior variance).
        P = (q + math.sqrt(q * q + 4 * q * r)) / 2
    else:
        P = p0
    m = np.array([1e-4, -2e-4])
    assert np.array_equal(est[0], m)
    for t in range(1, len(y)):
        z = y[t] - pred[t - 1]
        gain = P / (P + r)
        m = m + gain * (z - m)
        if p0 is not None:
            P = (1 - gain) * P + q
        assert np.max(np.abs(est[t] - m)) <= 1e-12 * max(1.0, np.max(np.abs(m))), t


@pytest.mark.parametrize("model", ["fixed", "reference", "measured"])
@pytest.mark.parametrize("law", LAWS)
def test_delay_is_bit_identical_to_the_default(law, model):
    sc = SHORT.replace(sensor_noise_q=1e-5)
    for preset in (Controller.paper, Controller.stable):
        a = simulate(preset(law, model=model), sc, seed=3)
        b = simulate(preset(law, model=model, estimator="delay"), sc, seed=3)
        for name in ("q", "dq", "tau", "e", "h"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("estimator", ditsmpc.ESTIMATORS)
def test_every_estimator_round_trips_and_a_restored_controller_continues_bit_identically(estimator):
    kw = {"estimator": estimator, "observer_bandwidth": 30.0, "kalman_p0": 1e-6, "d_init": "model"}
    c = Controller.stable("ditsmpc", **kw)
    assert Controller.from_json(c.to_json()).config == c.config
    y, pred, est = closed_loop(c, steps=50)
    d = pickle.loads(pickle.dumps(c))
    assert np.array_equal(d.disturbance_estimate, c.disturbance_estimate)
    s, r = np.array([0.5, 0.8, 0.05, -0.04]), np.array([0.51, 0.79, 0.05, -0.04])
    for _ in range(20):
        assert np.array_equal(c.step(s, r, r), d.step(s, r, r))
        s = s + 0.001


def test_estimator_keywords_come_from_the_core():
    for law in LAWS:
        for k in ("estimator", "observer_bandwidth", "kalman_q", "kalman_r", "kalman_p0"):
            assert k in ditsmpc.METHODS[law]
    assert "observer_bandwidth" not in ditsmpc.METHODS["ctc"]
    cfg = ditsmpc.default_config()
    assert cfg["observer_bandwidth"] is None and cfg["kalman_q"] > 0 and cfg["kalman_r"] > 0 and cfg["kalman_p0"] is None
    assert set(ditsmpc.ESTIMATORS) == {"delay", "ndob", "eso", "kalman", "kalman_state"}


@pytest.mark.parametrize("Ts", [0.01, 0.001])
@pytest.mark.parametrize("estimator", ["ndob", "eso"])
def test_a_bandwidth_beyond_the_stability_limit_names_the_keyword_and_the_limit(estimator, Ts):
    limit = 2 / Ts
    with pytest.raises(ditsmpc.ParameterError, match=rf"observer_bandwidth.*{limit:g}"):
        Controller.stable("ditsmpc", estimator=estimator, Ts=Ts, observer_bandwidth=limit)
    with pytest.raises(ditsmpc.ParameterError, match="observer_bandwidth"):
        Controller.stable("ditsmpc", estimator=estimator, Ts=Ts, observer_bandwidth=-1.0)
    Controller.stable("ditsmpc", estimator=estimator, Ts=Ts, observer_bandwidth=0.999 * limit)


@pytest.mark.parametrize("name, value", [("kalman_q", 0.0), ("kalman_q", -1.0), ("kalman_r", 0.0), ("kalman_p0", 0.0),
                                         ("kalman_r", math.nan), ("observer_bandwidth", math.inf)])
def test_non_positive_or_non_finite_observer_keywords_are_refused(name, value):
    with pytest.raises(ditsmpc.ParameterError, match=name):
        Controller.stable("ditsmpc", estimator="kalman", **{name: value})


@pytest.mark.parametrize("bad", ["modle", 3.0, [1.0], {"a": 1}])
def test_d_init_refuses_anything_but_a_vector_or_model(bad):
    with pytest.raises((ditsmpc.ParameterError, ditsmpc.ShapeError), match="d_init"):
        Controller.stable("ditsmpc", d_init=bad)


def _first_torque_at_rest(plant, law, estimator, q0, d_init):
    n = len(q0)
    c = Controller.stable(law, plant=plant, estimator=estimator, d_init=d_init)
    s = np.r_[q0, np.zeros(n)]
    return c.step(s, s[: 2 * n], s[: 2 * n])


@pytest.mark.parametrize("estimator", ditsmpc.ESTIMATORS)
@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("robot", ["arm2", "puma560"])
def test_d_init_model_makes_the_first_torque_the_gravity_torque(robot, law, estimator):
    plant = ditsmpc.Arm2() if robot == "arm2" else ditsmpc.robots.puma560()
    n = plant.n_joints
    q0 = np.linspace(0.3, -0.4, n)
    g = plant.gravity(q0)
    tau = _first_torque_at_rest(plant, law, estimator, q0, "model")
    # At rest on a stationary reference h = 0 and F = 0, so u = (CB)^-1 (y - CA s - C D(-1))
    # = (CB)^-1 CB G(q0): exact up to rounding, which (CB)^-1 (about 2 M / Ts^2) amplifies.
    assert np.max(np.abs(tau - g)) <= 1e-7 * (1 + np.max(np.abs(g))), (tau, g)
    # With the default (zero) it is far from G: the test can fail.
    zero = _first_torque_at_rest(plant, law, estimator, q0, None)
    assert np.max(np.abs(zero - g)) > 1e-3 * (1 + np.max(np.abs(g)))


def test_d_init_model_is_kept_by_the_paper_preset_default():
    assert ditsmpc.preset_config("paper", "ditsmpc")["d_init"] is None
    assert ditsmpc.preset_config("stable", "ditsmpc")["d_init"] is None
    assert Controller.stable("ditsmpc", d_init="model").config["d_init"] == "model"


def test_a_step_disturbance_starts_at_its_time():
    sc = SHORT.replace(torque_noise_sigma=0.0, step_disturbances=(StepDisturbance(1, 4.0, 1.0),))
    res = simulate(Controller.stable("ditsmpc"), sc)
    t = np.arange(len(res.d)) * sc.Ts
    assert np.all(res.d[t < 1.0 - 1e-9] == 0.0) and np.all(res.d[t >= 1.0 - 1e-12, 1] == 4.0)
    assert np.all(res.d[:, 0] == 0.0)
    assert Scenario.from_json(sc.to_json()) == sc


def test_friction_is_minus_b_dq_minus_c_sign_dq_at_the_true_state():
    b, c = (2.0, 1.0), (0.5, 3.0)
    sc = SHORT.replace(torque_noise_sigma=0.0, friction_viscous=b, friction_coulomb=c)
    res = simulate(Controller.stable("ditsmpc"), sc)
    dq = res.dq[:-1]
    assert np.allclose(res.d, -np.asarray(b) * dq - np.asarray(c) * np.sign(dq), rtol=0, atol=1e-12)
    assert Scenario.from_json(sc.to_json()) == sc
    with pytest.raises(ditsmpc.ParameterError, match="friction_viscous"):
        SHORT.replace(friction_viscous=(-1.0, 0.0))


def test_a_plant_change_switches_the_true_plant_at_its_time():
    heavy = json.loads(ditsmpc.Arm2().to_json())
    heavy.update(q01=1.3 * heavy["q01"], q02=1.3 * heavy["q02"], g2=1.3 * heavy["g2"])
    heavy_plant = ditsmpc.Plant.from_json(json.dumps(heavy))
    c = Controller.stable("ditsmpc")
    at_zero = simulate(c, SHORT.replace(plant_change=(0.0, heavy_plant)), seed=1)
    throughout = simulate(c, SHORT.replace(true_plant=heavy_plant), seed=1)
    assert np.array_equal(at_zero.q, throughout.q)
    never = simulate(c, SHORT.replace(plant_change=(100.0, heavy_plant)), seed=1)
    base = simulate(c, SHORT, seed=1)
    assert np.array_equal(never.q, base.q)
    mid = simulate(c, SHORT.replace(plant_change=(1.5, heavy_plant)), seed=1)
    k = 150
    assert np.array_equal(mid.q[: k + 1], base.q[: k + 1]) and not np.array_equal(mid.q[k + 2], base.q[k + 2])
    sc = SHORT.replace(plant_change=(1.5, heavy_plant))
    assert Scenario.from_json(sc.to_json()) == sc
    with pytest.raises(ditsmpc.ShapeError, match="plant_change"):
        SHORT.replace(plant_change=(1.0, ditsmpc.robots.puma560()))


def test_diagnostics_report_the_observer_poles():
    d = Controller.stable("ditsmpc", estimator="eso", observer_bandwidth=30.0).diagnostics()
    assert d["observer_poles"] == [complex(1 - 30.0 * 0.01, 0)] * 4
    d = Controller.stable("ditsmpc", estimator="kalman", kalman_q=1e-8, kalman_r=1e-8).diagnostics()
    gain = (1 + math.sqrt(5)) / 2 / ((1 + math.sqrt(5)) / 2 + 1)
    assert all(abs(z - (1 - gain)) < 1e-12 for z in d["observer_poles"])


# --- kalman_state: the Kalman filter of the plant's state augmented with a disturbance torque ---


def state_loop(c, steps=1000, seed=0, sensor=(1e-4, 1e-3), arm=None):
    """Steps ``c`` on the nonlinear arm along paper_main's reference with torque and sensor
    noise; returns per step the true state, the measured state, the torque, the estimate of
    ``C D`` and the filtered state."""
    rng = np.random.default_rng(seed)
    arm = arm or ditsmpc.Arm2()
    sc = paper_main.replace(duration=steps * 0.01)
    q_r, dq_r = sc.reference_samples()
    s = np.r_[q_r[0], dq_r[0]]
    true, meas, taus, ests, filt = [], [], [], [], []
    for k in range(steps):
        m = s + np.r_[sensor[0] * rng.standard_normal(2), sensor[1] * rng.standard_normal(2)]
        tau = c.step(m, np.r_[q_r[k], dq_r[k]], np.r_[q_r[k + 1], dq_r[k + 1]])
        true.append(s)
        meas.append(m)
        taus.append(tau)
        ests.append(c.disturbance_estimate)
        filt.append(c.filtered_state)
        s = arm.step(s, tau + 0.025 * rng.standard_normal(2), 0.01)
    return tuple(np.array(x) for x in (true, meas, taus, ests, filt))


@pytest.mark.parametrize("p0", [None, 1e-3])
@pytest.mark.parametrize("law", LAWS)
def test_kalman_state_equals_an_independent_numpy_filter(law, p0):
    from scipy.linalg import solve_discrete_are

    qs, qd, r = 2e-12, 3e-3, 1e-8
    d_init = np.array([1e-4, -2e-4])
    kw = dict(estimator="kalman_state", model="fixed", q0=[0.0, 1.0], kalman_state_q=qs, kalman_state_qd=qd,
              kalman_state_r=r, d_init=list(d_init))
    if p0 is not None:
        kw["kalman_p0"] = p0
    c = Controller.stable(law, **kw)
    diag = c.diagnostics()
    A, B, C = diag["A"], diag["B"], diag["C"]
    true, meas, taus, est, filt = state_loop(c)
    # The augmented model x = [s; D]: s(t+1) = A s + B u + B D, D(t+1) = D, z = s + v.
    n, m = B.shape
    F = np.block([[A, B], [np.zeros((m, n)), np.eye(m)]])
    G = np.r_[B, np.zeros((m, m))]
    H = np.c_[np.eye(n), np.zeros((n, m))]
    Q = np.diag(np.r_[np.full(n, qs), np.full(m, qd)])
    R = r * np.eye(n)

    def gain(Pp):
        return Pp @ H.T @ np.linalg.inv(H @ Pp @ H.T + R)

    def blocks(P):
        # The filter keeps the diagonal blocks symmetric and P_ds = P_sd' (rust/control/
        # estimator/kalman_state.rs): the same here.
        P = P.copy()
        P[:n, :n] = (P[:n, :n] + P[:n, :n].T) / 2
        P[n:, n:] = (P[n:, n:] + P[n:, n:].T) / 2
        P[n:, :n] = P[:n, n:].T
        return P

    if p0 is None:
        # Steady state: the fixed point of the Riccati recursion (iterated here until no entry
        # moves by more than 8 eps of itself), which must solve the filter's DARE as scipy's
        # solver does. scipy's own solution is less accurate than that (its residual under the
        # recursion is ~1e-9 of its smallest entries, ~4e-13 of its largest; it differs from
        # the fixed point by ~1.5e-11 of the largest entry here), hence the tolerance of that
        # comparison, relative to the largest entry.
        Pp = np.diag(np.r_[np.full(n, qs), np.full(m, qd)])
        for _ in range(100_000):
            K = gain(Pp)
            nxt = blocks(F @ blocks((np.eye(n + m) - K @ H) @ Pp) @ F.T + Q)
            done = np.all(np.abs(nxt - Pp) <= 8 * np.finfo(float).eps * np.abs(nxt))
            Pp = nxt
            if done:
                break
        assert done
        X = solve_discrete_are(F.T, H.T, Q, R)
        assert np.max(np.abs(Pp - X)) <= 1e-10 * np.max(np.abs(X))
        K = gain(Pp)
    else:
        P = np.diag(np.r_[np.full(n, r), np.full(m, p0)])
    x = np.r_[meas[0], np.linalg.solve(C @ B, d_init)]
    assert np.array_equal(est[0], d_init) and np.array_equal(filt[0], meas[0])
    for t in range(1, len(meas)):
        x_prior = F @ x + G @ taus[t - 1]
        if p0 is not None:
            Pp = blocks(F @ P @ F.T + Q)
            K = gain(Pp)
            P = blocks((np.eye(n + m) - K @ H) @ Pp)
        x = x_prior + K @ (meas[t] - H @ x_prior)
        cd = C @ B @ x[n:]
        assert np.max(np.abs(est[t] - cd)) <= 1e-12 * max(1.0, np.max(np.abs(cd))), t
        assert np.max(np.abs(filt[t] - x[:n])) <= 1e-12 * max(1.0, np.max(np.abs(x[:n]))), t


@pytest.mark.parametrize("model", ["fixed", "reference", "measured"])
def test_kalman_state_filters_sensor_noise(model):
    # Sensor noise sigma 1e-3 rad on q (and rad/s on q'), the filter told so: the filtered q
    # is closer to the true q than the measured q is.
    sigma = 1e-3
    c = Controller.stable("ditsmpc", model=model, estimator="kalman_state", kalman_state_r=sigma**2)
    true, meas, taus, est, filt = state_loop(c, sensor=(sigma, sigma))
    raw = np.var(meas[100:, :2] - true[100:, :2], axis=0)
    filtered = np.var(filt[100:, :2] - true[100:, :2], axis=0)
    assert np.all(filtered < 0.5 * raw), (filtered, raw)
    assert np.all(np.isfinite(taus))


def test_kalman_state_without_sensor_noise_tracks_like_the_delay_estimate():
    # The lumped D as a torque keeps the gravity compensation: without sensor noise the
    # tracking error stays of the order of the delay estimate's.
    sc = paper_main.replace(duration=5.0)
    a = simulate(Controller.stable("ditsmpc"), sc, seed=1)
    b = simulate(Controller.stable("ditsmpc", estimator="kalman_state"), sc, seed=1)
    assert np.max(np.abs(b.e[100:])) < 10 * np.max(np.abs(a.e[100:])) + 1e-6


@pytest.mark.parametrize("name, value", [("kalman_state_q", 0.0), ("kalman_state_qd", -1.0), ("kalman_state_r", 0.0),
                                         ("kalman_state_r", math.nan), ("kalman_state_qd", math.inf)])
def test_non_positive_kalman_state_covariances_are_refused(name, value):
    with pytest.raises(ditsmpc.ParameterError, match=name):
        Controller.stable("ditsmpc", estimator="kalman_state", **{name: value})


def test_only_kalman_state_filters_the_state():
    for est in ditsmpc.ESTIMATORS:
        c = Controller.stable("ditsmpc", estimator=est)
        assert c.filtered_state is None
        state_loop(c, steps=3)
        assert (c.filtered_state is not None) == (est == "kalman_state"), est
        c.reset()
        assert c.filtered_state is None
