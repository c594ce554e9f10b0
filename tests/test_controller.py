"""Controller: presets, keywords, diagnostics (P1, P3), memory, pickling, errors."""

import copy
import math
import pickle

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller

METHODS = ["ditsmc", "aditsmc", "ditsmpc"]


def test_defaults_are_table_1():
    c = ditsmpc.default_config()
    assert c["method"] == "ditsmpc"
    assert c["lambda1"] == 0.975 and c["lambda2"] == 1.247 and c["alpha"] == 15 / 21
    assert c["Ts"] == 0.01 and c["Y"] == 4500 and c["N"] == 10
    assert ditsmpc.preset_config("paper", "aditsmc")["varsigma"] == 98
    assert ditsmpc.preset_config("paper", "ditsmc")["beta"] == 0.04
    # Every preset shows exactly the law's keywords (ditsmpc.METHODS), plus the method.
    for m, keywords in ditsmpc.METHODS.items():
        for preset in ("paper", "stable"):
            assert set(ditsmpc.preset_config(preset, m)) == {"method", *keywords}


def test_methods_registry_lists_the_papers_laws_first_and_the_baseline():
    assert list(ditsmpc.METHODS)[:3] == ["ditsmc", "aditsmc", "ditsmpc"]
    assert "ctc" in ditsmpc.METHODS and set(ditsmpc.METHODS["ctc"]) == {"Ts", "tau_max", "dtau_max", "kp", "kd"}
    assert ditsmpc.ESTIMATORS == ("delay", "ndob", "eso", "kalman", "kalman_state")


def test_presets_differ_only_by_the_documented_deviations():
    for m in METHODS:
        paper = Controller.paper(m).config
        stable = Controller.stable(m).config
        diff = {k for k in paper if paper[k] != stable[k]}
        assert diff == {"model", "kappa", "integral_scale"}
        assert paper["kappa"] == 0 and paper["integral_scale"] == 1 and paper["model"] == "fixed"
        assert stable["integral_scale"] == stable["Ts"] and stable["model"] == "reference"
        assert 0.01 <= stable["kappa"] <= 0.05


def test_stable_preset_integral_follows_its_period():
    assert Controller.stable("ditsmpc", Ts=0.005).config["integral_scale"] == 0.005
    assert Controller.stable("ditsmpc", Ts=0.005, integral_scale=0.5).config["integral_scale"] == 0.5
    assert Controller.paper("ditsmpc", Ts=0.005).config["integral_scale"] == 1.0


def test_keywords_and_overrides_reach_the_core():
    c = Controller("ditsmpc", lambda1=1.5, N=np.int64(3), q0=[0.1, 0.2], tau_max=np.array([50.0, 60.0]))
    assert c.config["lambda1"] == 1.5 and c.config["N"] == 3 and c.config["q0"] == [0.1, 0.2]
    assert Controller.stable("ditsmpc", Y=1.0).config["Y"] == 1.0
    assert Controller("aditsmc", varsigma=5.0).config["varsigma"] == 5.0


@pytest.mark.parametrize(
    "method, keyword, value",
    [("aditsmc", "N", 3), ("ditsmpc", "beta", 0.1), ("ditsmc", "varsigma", 1.0), ("ctc", "lambda1", 1.0),
     ("ctc", "model", "reference"), ("ditsmpc", "kp", 1.0)],
)
def test_keywords_of_another_law_are_refused_by_name(method, keyword, value):
    for build in (Controller, Controller.paper, Controller.stable):
        with pytest.raises(ditsmpc.ParameterError, match=f"^{keyword}: does not apply to law"):
            build(method, **{keyword: value})
    with pytest.raises(ditsmpc.ParameterError, match=f"^{keyword}: does not apply"):
        Controller.stable(method).replace(**{keyword: value})


@pytest.mark.parametrize(
    "kwargs",
    [
        {"lambda1": 0.0}, {"lambda2": -1.0}, {"alpha": 1.0}, {"alpha": 0.0}, {"Y": -1.0}, {"N": 0},
        {"Ts": 0.0}, {"varsigma": -1.0}, {"beta": -0.1}, {"relinearize_every": 0}, {"kappa": -0.01},
        {"lambda1": math.nan}, {"model": "sometimes"}, {"q0": [0.0, 0.0, 0.0]}, {"tau_max": [-1.0, 1.0]},
        {"lambda1": "large"}, {"N": 2.5},
    ],
)
def test_bad_parameters_raise_parameter_or_shape_error(kwargs):
    with pytest.raises((ditsmpc.ParameterError, ditsmpc.ShapeError)) as info:
        Controller("ditsmpc", **kwargs)
    assert isinstance(info.value, ValueError)
    assert list(kwargs)[0] in str(info.value)


def test_unknown_override_and_method_are_named():
    with pytest.raises(ditsmpc.ParameterError, match="lambda3"):
        Controller.paper("ditsmpc", lambda3=1.0)
    with pytest.raises(ditsmpc.ParameterError, match="method"):
        Controller("mpc")


def test_diagnostics_show_p1_and_p3():
    d = Controller.paper("ditsmpc").diagnostics()
    # P1: y = q gives zero dynamics with both eigenvalues at -1, and CB ~ Ts^2/2 M^-1.
    np.testing.assert_allclose(sorted(z.real for z in d["zero_dynamics"]), [-1.0, -1.0], atol=1e-9)
    m_inv = np.linalg.inv(ditsmpc.Arm2().mass_matrix([0.0, 0.0]))
    np.testing.assert_allclose(d["CB"], 0.01**2 / 2 * m_inv, rtol=0.05)
    # P3: with Y = 4500 the predictive gains are negligible.
    assert d["K_h_norm"] < 1e-6 and d["K_g_norm"] < 1e-5
    # The lead output moves the zeros to (2 kappa - Ts) / (2 kappa + Ts).
    for kappa in (0.01, 0.02, 0.05):
        z = Controller.stable("ditsmpc", kappa=kappa).diagnostics(q=[0.0, 0.0])["zero_dynamics"]
        np.testing.assert_allclose([x.real for x in z], [(2 * kappa - 0.01) / (2 * kappa + 0.01)] * 2, atol=1e-3)


def test_step_keeps_memory_and_reset_clears_it():
    c = Controller.stable("ditsmpc")
    s = np.array([0.0, 1.0, 0.05, 0.0])
    r0 = np.array([0.0, 1.0, 0.05, 0.0])
    r1 = np.array([0.0005, 0.99999, 0.05, -0.0005])
    tau_first = c.step(s, r0, r1)
    tau_second = c.step(s, r0, r1)
    assert c.steps == 2
    assert not np.array_equal(tau_first, tau_second)  # the delay estimate now acts
    c.reset()
    assert c.steps == 0
    np.testing.assert_array_equal(c.step(s, r0, r1), tau_first)


def test_step_errors_leave_memory_unchanged():
    c = Controller.stable("aditsmc")
    s = np.array([0.0, 1.0, 0.05, 0.0])
    c.step(s, s, s)
    state = c._to_json()
    for bad in ([np.nan, 0, 0, 0], [0.0, 1.0], np.zeros((2, 2))):
        with pytest.raises((ditsmpc.ParameterError, ditsmpc.ShapeError)):
            c.step(bad, s, s)
    assert c._to_json() == state


@pytest.mark.parametrize("kwargs", [{}, {"tau_max": [500.0, 500.0]}, {"model": "measured"}])
def test_pickle_and_copy_keep_configuration_and_memory(kwargs):
    c = Controller.stable("ditsmpc", **kwargs)
    s = np.array([0.1, 0.9, 0.0, 0.0])
    c.step(s, s, s)
    for other in (pickle.loads(pickle.dumps(c)), copy.copy(c), copy.deepcopy(c)):
        assert other.config == c.config and other.steps == 1
        np.testing.assert_array_equal(other.step(s, s, s), copy.deepcopy(c).step(s, s, s))


def test_torque_limit_clips_and_freezes_the_integral():
    import json

    def integral(c):
        return np.array(json.loads(c._to_json())["memory"]["f_prev"])

    s = np.array([0.0, 1.0, 0.0, 0.0])
    r = np.array([0.1, 1.1, 0.0, 0.0])
    free = Controller.stable("ditsmc")
    free.step(s, r, r)
    assert np.all(integral(free) != 0.0)  # without a limit F integrates the error
    # Joint 1 saturates, joint 2 does not: only joint 2's integral moves (conditional integration).
    limited = Controller.stable("ditsmc", tau_max=[1.0, 1e9])
    tau = limited.step(s, r, r)
    assert abs(tau[0]) == 1.0 and abs(tau[1]) < 1e9
    f = integral(limited)
    assert f[0] == 0.0 and f[1] == integral(free)[1]


def test_from_model_uses_the_users_model():
    A, B = ditsmpc.Arm2().discretize([0.2, 0.3, 0, 0], ditsmpc.Arm2().gravity([0.2, 0.3]), 0.01)
    user = Controller.from_model(A, B, "ditsmpc", kappa=0.02, integral_scale=0.01)
    builtin = Controller("ditsmpc", kappa=0.02, integral_scale=0.01, q0=[0.2, 0.3])
    s = np.array([0.21, 0.29, 0.0, 0.0])
    r = np.array([0.2, 0.3, 0.0, 0.0])
    np.testing.assert_allclose(user.step(s, r, r), builtin.step(s, r, r), rtol=1e-12)
    with pytest.raises(ditsmpc.ShapeError):
        Controller.from_model(A[:3], B, "ditsmpc")
    with pytest.raises(ditsmpc.ModelError):
        Controller.from_model(A, np.zeros((4, 2)), "ditsmpc")
