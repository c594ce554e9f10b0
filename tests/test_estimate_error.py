"""The disturbance estimate's own error recorded by the Rust closed loop (``SimulationResult.estimate``,
``.lumped_disturbance``, ``.estimate_error``; ``MonteCarloResult.estimate_error``) against a replay of
the run written here: the controller stepped by hand in Python on the true arm, the lumped
disturbance taken as ``y(t+1) - predicted_output`` (docs/OBSERVERS.md, "The study")."""

import math

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, monte_carlo, simulate
from ditsmpc import study_observers as so

LAWS = ("ditsmc", "aditsmc", "ditsmpc")


def replay(c: Controller, sc: ditsmpc.Scenario, rec: ditsmpc.SimulationResult):
    """``(C D(t), C D_hat(t))`` per step of ``rec`` replayed step by step with the disturbance it
    recorded (no sensor noise: the torques must be ``rec``'s exactly)."""
    kappa = c.config["kappa"]
    q_r, dq_r = sc.reference_samples()
    s = np.concatenate([rec.q[0], rec.dq[0]])
    n = len(rec.tau)
    truth, estimate = np.zeros((n, 2)), np.zeros((n, 2))
    before = ditsmpc.Arm2()
    after = before if sc.plant_change is None else ditsmpc.Plant.from_json(sc.plant_change[1])
    switch = math.inf if sc.plant_change is None else sc.plant_change[0]
    for k in range(n):
        plant = after if k * sc.Ts >= switch else before
        tau = c.step(s.copy(), np.r_[q_r[k], dq_r[k]], np.r_[q_r[k + 1], dq_r[k + 1]])
        assert np.array_equal(tau, rec.tau[k]), f"step {k}"
        estimate[k] = c.disturbance_estimate
        predicted = c.predicted_output
        s = plant.step(s, tau + rec.d[k], sc.Ts, sc.substeps)
        truth[k] = s[:2] + kappa * s[2:] - predicted
    return truth, estimate


@pytest.mark.parametrize("kind", ["constant", "payload", "friction"])
@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("estimator", ditsmpc.ESTIMATORS)
def test_the_closed_loop_record_equals_a_python_replay(kind, law, estimator):
    sc = so.scenario(kind, 3).replace(duration=12.0)
    rec = simulate(so.controller(law, estimator), sc, seed=3)
    assert rec.success
    truth, estimate = replay(so.controller(law, estimator), sc, rec)
    np.testing.assert_array_equal(rec.estimate, estimate)
    np.testing.assert_array_equal(rec.lumped_disturbance, truth)
    after = np.arange(len(truth)) * sc.Ts >= so.SETTLING
    rms = np.sqrt(np.mean((truth[after] - estimate[after]) ** 2))
    assert rec.estimate_error == pytest.approx(rms, rel=1e-12, abs=0)


@pytest.mark.parametrize("kind", ["noise", "sensor"])
def test_monte_carlo_rows_carry_the_estimate_error_of_simulate(kind):
    c = so.controller("ditsmpc", "eso")
    sc = so.scenario(kind, 0).replace(duration=7.0)
    mc = monte_carlo(c, sc, [4, 1, 9], progress=False)
    for seed, err in zip(mc.seed, mc.estimate_error):
        one = simulate(c, sc, seed=int(seed))
        assert np.isfinite(err) and err.tobytes() == np.float64(one.estimate_error).tobytes()
    recorded = monte_carlo(c, sc, [1], progress=False, trajectories=True)
    assert recorded.trajectories[0] == simulate(c, sc, seed=1)


def test_a_law_without_an_estimate_records_none_and_the_record_survives_save(tmp_path):
    sc = so.scenario("sinusoid", 0).replace(duration=6.0)
    ctc = simulate(Controller.stable("ctc"), sc)
    assert math.isnan(ctc.estimate_error) and np.isnan(ctc.estimate).all() and np.isnan(ctc.lumped_disturbance).all()
    assert np.isnan(monte_carlo(Controller.stable("ctc"), sc, 2, progress=False).estimate_error).all()
    res = simulate(so.controller("aditsmc", "kalman"), sc)
    assert res.estimate.shape == res.lumped_disturbance.shape == res.tau.shape
    for r in (ctc, res):
        r.save(tmp_path / "run.npz")
        back = ditsmpc.SimulationResult.load(tmp_path / "run.npz")
        assert back == r
        np.testing.assert_array_equal(back.lumped_disturbance, r.lumped_disturbance)
    # Without settled steps there is no error to report.
    short = simulate(so.controller("ditsmpc", "delay"), sc.replace(settling_time=10.0))
    assert math.isnan(short.estimate_error) and np.isfinite(short.estimate).all()
