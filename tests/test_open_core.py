"""The open core from Python: plants of any joint count through every entry point, the
computed-torque law, the estimator keyword, the output matrix, the registries, and the rule that
sweeping a keyword equals building the preset with it."""

import copy
import json
import math
import pickle

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, Pendulums, Scenario, Sinusoids, monte_carlo, simulate, sweep


def pendulum_scenario(n, duration=3.0, sigma=0.05):
    terms = [[(0.4, 0.5 + 0.1 * i, 0.3 * i)] for i in range(n)]
    return Scenario(Sinusoids(terms, offset=[0.2 * (i + 1) for i in range(n)]), duration=duration,
                    torque_noise_sigma=sigma, settling_time=1.0, name=f"pendulums{n}")


@pytest.mark.parametrize("n", [1, 3, 7])
def test_a_plant_of_any_joint_count_runs_through_every_entry_point(n):
    plant = Pendulums(n)
    assert plant.n_joints == n and plant.n_states == 2 * n
    sc = pendulum_scenario(n)
    for method in ("ditsmc", "aditsmc", "ditsmpc", "ctc"):
        c = Controller.stable(method, plant)
        assert c.n_joints == n and c.n_states == 2 * n
        res = simulate(c, sc, seed=3)
        assert res.success, (method, res.message)
        assert res.q.shape == (sc.n_steps + 1, n) and res.tau.shape == (sc.n_steps, n)
        bound = 0.05 if method == "ditsmc" else 5e-3
        assert res.max_abs_error < bound, (method, res.max_abs_error)
        # Controller.step by hand reproduces simulate's torques (same disturbance sequence).
        ctrl = copy.copy(c)
        q_r, dq_r = sc.reference_samples()
        s = np.concatenate([res.q[0], res.dq[0]])
        for k in range(20):
            r = np.concatenate([q_r[k], dq_r[k]])
            rn = np.concatenate([q_r[k + 1], dq_r[k + 1]])
            tau = ctrl.step(s, r, rn)
            np.testing.assert_allclose(tau, res.tau[k], rtol=1e-12, atol=1e-12)
            s = plant.step(s, tau + res.d[k], sc.Ts)
        # Rows of a batch equal single runs.
        mc = monte_carlo(c, sc, [3, 4], progress=False)
        assert mc.mse[0] == res.mse and mc.iafv[0] == res.iafv
    table = sweep(Controller.stable("ditsmpc", plant), sc.replace(duration=1.0), {"kappa": [0.01, 0.03]}, seeds=2, progress=False)
    assert len(table) == 2 and (table["divergence_rate"] == 0).all()


def test_shapes_come_from_the_plant():
    c = Controller.stable("ditsmpc", Pendulums(3))
    with pytest.raises(ditsmpc.ShapeError, match=r"^s: expected shape \(6,\)"):
        c.step(np.zeros(4), np.zeros(6), np.zeros(6))
    with pytest.raises(ditsmpc.ShapeError, match=r"^r: expected shape \(6,\)"):
        c.step(np.zeros(6), np.zeros(4), np.zeros(6))
    with pytest.raises(ditsmpc.ShapeError, match=r"^q0"):
        Controller.stable("ditsmpc", Pendulums(3), q0=[0.0, 0.0])
    with pytest.raises(ditsmpc.ShapeError):
        simulate(Controller.stable("ditsmpc", Pendulums(3)), ditsmpc.scenarios.paper_main.replace(duration=0.1))
    a, b = Pendulums(3).discretize(np.zeros(6), Pendulums(3).gravity(np.zeros(3)), 0.01)
    assert a.shape == (6, 6) and b.shape == (6, 3)
    c = Controller.from_model(a, b, "ditsmpc", plant=Pendulums(3), kappa=0.02)
    assert c.diagnostics()["CB"].shape == (3, 3)
    with pytest.raises(ditsmpc.ShapeError, match=r"^A: expected shape \(4, 4\)"):
        Controller.from_model(a, b, "ditsmpc")


def test_plants_and_controllers_pickle_and_move_as_json():
    for plant in (ditsmpc.Arm2(v=14.0), Pendulums(4, inertia=3.0)):
        back = pickle.loads(pickle.dumps(plant))
        assert back == plant and type(back) is type(plant)
        assert ditsmpc.Plant.from_json(plant.to_json()) == plant
    c = Controller.stable("ditsmpc", Pendulums(2), tau_max=[50.0, 60.0])
    doc = json.loads(c.to_json())
    assert doc["plant"]["kind"] == "pendulums" and doc["plant"]["n_joints"] == 2 and doc["memory"] is None
    fresh = Controller.from_json(c.to_json())
    assert fresh.config == c.config and fresh.plant == c.plant and fresh.preset == "stable"
    sc = pendulum_scenario(2, duration=1.0)
    assert simulate(fresh, sc).tau.tolist() == simulate(c, sc).tau.tolist()


def test_computed_torque_tracks_on_an_exact_model():
    # CTC (not in the paper): with the exact plant and no noise, the error decays like
    # e'' + kd e' + kp e = 0 up to the sampling; it tracks the paper's reference closely.
    sc = ditsmpc.scenarios.paper_noiseless.replace(duration=30.0)
    res = simulate(Controller.stable("ctc"), sc)
    assert res.success and res.max_abs_error < 1e-3
    # Gains per joint, and the defaults from the core.
    assert Controller("ctc", kp=[50.0, 80.0]).config["kp"] == [50.0, 80.0]
    assert Controller.paper("ctc").config == Controller.stable("ctc").config
    with pytest.raises(ditsmpc.ShapeError, match="^kp"):
        Controller("ctc", kp=[1.0, 2.0, 3.0])
    with pytest.raises(ditsmpc.ParameterError, match="^kd"):
        Controller("ctc", kd=-1.0)
    with pytest.raises(ditsmpc.ParameterError, match="no linear model"):
        Controller("ctc").diagnostics()


def test_estimator_keyword_delay_is_the_default_bit_for_bit():
    sc = ditsmpc.scenarios.paper_main.replace(duration=5.0)
    a = simulate(Controller.stable("ditsmpc"), sc, seed=2)
    b = simulate(Controller.stable("ditsmpc", estimator="delay"), sc, seed=2)
    assert a.tau.tobytes() == b.tau.tobytes()
    with pytest.raises(ditsmpc.ParameterError, match="^estimator"):
        Controller.stable("ditsmpc", estimator="kalman-ish")


def test_output_matrix_equal_to_the_lead_output_gives_the_same_run():
    k = 0.02
    c_matrix = [[1.0, 0.0, k, 0.0], [0.0, 1.0, 0.0, k]]
    sc = ditsmpc.scenarios.paper_main.replace(duration=20.0)
    a = simulate(Controller.stable("ditsmpc"), sc, seed=1)
    b = simulate(Controller.stable("ditsmpc", output_matrix=c_matrix), sc, seed=1)
    assert b.success
    np.testing.assert_allclose(b.tau, a.tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-12)
    # Diagnostics with a general C: the zero dynamics of the lead output, at -kappa/Ts-ish.
    za = Controller.stable("ditsmpc").diagnostics([0.0, 1.0])["zero_dynamics"]
    zb = Controller.stable("ditsmpc", output_matrix=c_matrix).diagnostics([0.0, 1.0])["zero_dynamics"]
    np.testing.assert_allclose(sorted(np.real(za)), sorted(np.real(zb)), atol=1e-9)
    with pytest.raises(ditsmpc.ShapeError, match="^output_matrix"):
        Controller.stable("ditsmpc", output_matrix=[[1.0, 0.0]])


#: A valid value other than the stable preset's, per keyword (for the rule test below).
ALTERNATIVES = {
    "model": "measured", "q0": [0.1, 0.9], "relinearize_every": 3, "measured_torque": "previous",
    "lambda1": 0.9, "lambda2": 1.1, "alpha": 0.6, "Ts": 0.005, "kappa": 0.03, "integral_scale": 0.02,
    "tau_max": [500.0, 400.0], "d_init": [0.001, -0.001], "f_init": [0.0, 0.001], "max_condition": 1e9,
    "estimator": "eso", "observer_bandwidth": 40.0, "kalman_q": 2e-8, "kalman_r": 3e-8, "kalman_p0": 1e-6,
    "kalman_state_q": 2e-12, "kalman_state_qd": 3e-3, "kalman_state_r": 4e-8,
    "output_matrix": [[1.0, 0.0, 0.03, 0.0], [0.0, 1.0, 0.0, 0.03]],
    "beta": 0.05, "switching": "reaching", "reach_rate": 5.0, "reach_gain": 2e-3, "varsigma": 50.0,
    "Y": 100.0, "N": 5, "kp": 80.0, "kd": 15.0,
    "dtau_max": [50.0, 40.0], "constrained": True, "Nc": 5, "solver": "clarabel", "nominal": "rolled",
}
#: Keywords that apply only together with others (the others set in both controllers).
COMPANIONS = {"solver": {"constrained": True}, "nominal": {"constrained": True}}


@pytest.mark.parametrize("method", list(ditsmpc.METHODS))
def test_sweeping_a_keyword_equals_building_the_preset_with_it(method):
    sc = ditsmpc.scenarios.paper_main.replace(duration=0.5)
    for keyword in ditsmpc.METHODS[method]:
        value = ALTERNATIVES[keyword]
        companions = COMPANIONS.get(keyword, {})
        base = Controller.stable(method, **companions)
        built = Controller.stable(method, **companions, **{keyword: value})
        replaced = base.replace(**{keyword: value})
        assert replaced.config == built.config, keyword
        if keyword == "Ts":
            assert built.config.get("integral_scale", 0.005) == 0.005  # the preset's rule
            continue  # the scenario's period changes too; checked below
        row = sweep(base, sc, {keyword: [value]}, seeds=2, progress=False).iloc[0]
        want = monte_carlo(built, sc, 2, progress=False).summary()
        for metric in ditsmpc.METRICS:
            got, exp = row[f"{metric}_median"], want[f"{metric}_median"]
            assert (math.isnan(got) and math.isnan(exp)) or got == exp, (keyword, metric)


def test_sweeping_the_period_moves_the_stable_integral_scale():
    # The example: a sweep over Ts of a stable controller used integral_scale = 0.01.
    sc = ditsmpc.scenarios.paper_main.replace(duration=0.5)
    row = sweep(Controller.stable("ditsmpc"), sc, {"Ts": [0.002]}, seeds=2, progress=False).iloc[0]
    want = monte_carlo(Controller.stable("ditsmpc", Ts=0.002), sc.replace(Ts=0.002), 2, progress=False).summary()
    assert row["iafv_median"] == want["iafv_median"] and row["mse_median"] == want["mse_median"]
    assert Controller.stable("ditsmpc").replace(Ts=0.002).config["integral_scale"] == 0.002
    assert Controller.stable("ditsmpc", integral_scale=0.5).replace(Ts=0.002).config["integral_scale"] == 0.5


def test_result_metric_fields_are_the_cores_metrics():
    # The dataclasses name the metrics as attributes; their list is the core's.
    from ditsmpc.batch import MonteCarloResult
    from ditsmpc.simulate import SimulationResult

    for cls in (MonteCarloResult, SimulationResult):
        assert set(ditsmpc.METRICS) <= set(cls.__dataclass_fields__)
    assert list(ditsmpc.METRICS) == ["mse", "iafv", "max_abs_error", "rms_torque", "chattering"]
    assert ditsmpc.METRICS["mse"] == "rad^2" and ditsmpc.METRICS["iafv"] == "N m"
