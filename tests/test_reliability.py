"""Reliability: faults during a run, the controller's state after an error, a Controller shared
between threads, and determinism across runs, processes and thread counts."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys
import threading

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, monte_carlo, scenarios, simulate

SHORT = scenarios.paper_main.replace(name="short", duration=2.0, settling_time=0.5)
R0 = np.array([0.0, 1.0, 0.05, 0.0])
R1 = np.array([0.0005, 0.99999, 0.05, -0.0005])

# ---------------------------------------------------------------------------------------------
# Faults during a run


@pytest.mark.parametrize("method", ["ditsmc", "aditsmc", "ditsmpc"])
def test_diverging_run_ends_with_success_false_the_step_and_a_message(method):
    res = simulate(Controller.paper(method), SHORT.replace(duration=10.0), seed=0)
    assert not res.success
    k = res.failed_step
    assert isinstance(k, int) and 0 <= k < SHORT.replace(duration=10.0).n_steps
    assert f"step {k}" in res.message and "diverged" in res.message
    # The rows before the failure are kept, all finite.
    assert res.tau.shape == (k, 2) and res.q.shape == (k + 1, 2) and res.t.shape == (k + 1,)
    for name in ("q", "dq", "tau", "d", "e", "h"):
        assert np.all(np.isfinite(getattr(res, name)))


def test_controller_failure_mid_run_is_reported_not_raised():
    # Re-linearising at a state that has run away: the zero-order hold of that model would
    # overflow, so the controller refuses the step and the run stops there.
    res = simulate(Controller.paper("ditsmpc", model="measured"), SHORT.replace(duration=10.0, divergence_bound=1e100), seed=0)
    assert not res.success and res.failed_step is not None
    assert res.message.startswith(f"controller failed at step {res.failed_step}")
    assert np.all(np.isfinite(res.tau)) and res.tau.shape == (res.failed_step, 2)


def test_a_batch_keeps_every_other_seed():
    # Strong torque noise against a tight bound: some seeds leave it, the others finish.
    sc = SHORT.replace(torque_noise_sigma=100.0, divergence_bound=1.2)
    c = Controller.stable("ditsmpc")
    res = monte_carlo(c, sc, 16, n_threads=2, progress=False)
    assert 0 < res.success.sum() < 16, res.success
    for k, seed in enumerate(res.seed):
        one = simulate(c, sc, seed=int(seed))
        assert one.success == res.success[k]
        assert res.failed_step[k] == (-1 if one.success else one.failed_step)
        if one.success:
            assert (one.mse, one.iafv, one.max_abs_error) == (res.mse[k], res.iafv[k], res.max_abs_error[k])
            assert res.steps[k] == sc.n_steps
    assert 0.0 < res.divergence_rate < 1.0


# ---------------------------------------------------------------------------------------------
# The controller's state after an error


@pytest.mark.parametrize("model", ["fixed", "reference", "measured"])
def test_a_failed_step_leaves_the_memory_unchanged(model):
    c = Controller.stable("ditsmpc", model=model)
    twin = copy.deepcopy(c)
    c.step(R0, R0, R1)
    twin.step(R0, R0, R1)
    state = c._to_json()
    failing = [
        ([np.nan, 1.0, 0.0, 0.0], R0, R1, ditsmpc.ParameterError),  # not finite
        ([0.0, 1.0], R0, R1, ditsmpc.ShapeError),  # wrong shape
        ("abcd", R0, R1, ditsmpc.ParameterError),  # not numbers
        (np.array([1 + 1j, 0, 0, 0]), R0, R1, ditsmpc.ParameterError),  # complex
        ([1e306, 1e306, 1e306, 1e306], R0, R1, ditsmpc.ParameterError),  # no finite torque (or model) here
    ]
    if model == "reference":
        failing.append((R0, [1e308, 1e308, 0.0, 0.0], R1, ditsmpc.ParameterError))  # no model at r
    for s, r, rn, err in failing:
        with pytest.raises(err):
            c.step(s, r, rn)
        assert c._to_json() == state
        assert c.steps == 1
    # The next good step is the one of a controller that never saw the failures.
    np.testing.assert_array_equal(c.step(R1, R1, R0), twin.step(R1, R1, R0))


def test_errors_name_the_argument():
    c = Controller.stable("ditsmpc", model="reference")
    with pytest.raises(ditsmpc.ParameterError, match=r"^r: no usable linear model"):
        c.step(R0, [1e308, 1e308, 0.0, 0.0], R1)
    with pytest.raises(ditsmpc.ParameterError, match=r"^q0: no usable linear model"):
        Controller("ditsmpc", q0=[1e308, 1e308])
    with pytest.raises(ditsmpc.ModelError, match=r"^CB: .*singular \(condition number infinite\)"):
        Controller.from_model(np.eye(4), np.zeros((4, 2)), "ditsmpc")
    with pytest.raises(ditsmpc.ModelError, match=r"condition number .* > max_condition"):
        Controller.from_model(np.eye(4), np.array([[1.0, 0.0], [0.0, 1e-12], [0.0, 0.0], [0.0, 0.0]]), "ditsmpc")


def test_well_conditioned_extreme_cb_is_inverted_exactly():
    # CB = 1e300 I and 1e-300 I are perfectly conditioned; their determinants are not
    # representable, which once gave a zero "inverse" (condition 0) or a false "singular".
    for scale in (1e300, 1e-300):
        b = np.vstack([np.eye(2), np.zeros((2, 2))]) * scale
        d = Controller.from_model(np.eye(4), b, "ditsmc").diagnostics()
        assert d["condition"] == pytest.approx(1.0, rel=1e-15)
        np.testing.assert_array_equal(d["CB"], np.eye(2) * scale)


# ---------------------------------------------------------------------------------------------
# A Controller shared between threads


class SlowArray:
    """An array-like whose conversion runs Python code, so the interpreter may switch threads
    while a step converts its arguments."""

    def __init__(self, values):
        self.values = np.asarray(values, dtype=float)

    def __array__(self, dtype=None, copy=None):
        sum(range(200))  # bytecode: a chance for a thread switch
        return self.values if dtype is None else self.values.astype(dtype)


def test_controller_shared_between_threads_never_fails():
    c = Controller.stable("ditsmpc")
    n_threads, n_steps = 4, 150
    errors: list = []
    barrier = threading.Barrier(n_threads + 2)

    def stepper():
        barrier.wait()
        for k in range(n_steps):
            try:
                args = (R0, R0, R1) if k % 2 else (SlowArray(R0), SlowArray(R0), SlowArray(R1))
                tau = c.step(*args)
                assert tau.shape == (2,)
            except BaseException as err:  # RuntimeError("Already borrowed") would land here
                errors.append(err)

    def reader():
        barrier.wait()
        for _ in range(20):
            try:
                c.config, c.diagnostics(), copy.copy(c), pickle.loads(pickle.dumps(c)), c.steps
                simulate(c, SHORT.replace(duration=0.2))
            except BaseException as err:
                errors.append(err)

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=stepper) for _ in range(n_threads)] + [threading.Thread(target=reader)]
        for t in threads:
            t.start()
        barrier.wait()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert not errors, errors[:3]
    # Every call ran, one at a time, on the one memory.
    assert c.steps == n_threads * n_steps


# ---------------------------------------------------------------------------------------------
# Determinism

PROBE = """
import hashlib, numpy as np
from ditsmpc import Controller, monte_carlo, scenarios, simulate
sc = scenarios.paper_main.replace(duration=1.0, torque_noise_sigma=1.0, sensor_noise_q=1e-4)
h = hashlib.sha256()
for m in ("ditsmc", "aditsmc", "ditsmpc"):
    c = Controller.stable(m)
    r = simulate(c, sc, seed=12345)
    for a in (r.q, r.dq, r.tau, r.d, r.e, r.h):
        h.update(np.ascontiguousarray(a).tobytes())
    b = monte_carlo(c, sc, [0, 1, 2**63], n_threads=THREADS, progress=False)
    for a in (b.mse, b.iafv, b.max_abs_error, b.rms_torque, b.chattering):
        h.update(np.ascontiguousarray(a).tobytes())
print(h.hexdigest())
"""


def digest(threads):
    ns: dict = {}
    code = PROBE.replace("THREADS", str(threads))
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(code, ns)
    return out.getvalue().strip()


def test_bit_identical_across_repeats_thread_counts_and_processes():
    here = {digest(t) for t in (1, 2, 3)}
    assert len(here) == 1, here
    assert digest(1) in here
    other = subprocess.run([sys.executable, "-c", PROBE.replace("THREADS", "2")], capture_output=True, text=True, check=True)
    assert other.stdout.strip() in here


def test_noise_stream_is_pinned_from_python():
    # With torque noise only, d holds sigma times the stream's standard normals in draw order;
    # these are the pinned normals of stream 0 (rust/tests/determinism.rs).
    sc = scenarios.paper_main.replace(duration=0.03, torque_noise_sigma=1.0)
    d = simulate(Controller.stable("ditsmpc"), sc, seed=0).d
    pinned = [[-0.4929664027828153, -0.16928617439177981], [0.07407733414806128, -0.21426887065795092], [-1.0022553032773422, -0.6427981563764343]]
    np.testing.assert_array_equal(d, pinned)


def test_wrong_signatures_are_type_errors_as_documented():
    # README, Guarantees: a wrong call signature is Python's TypeError; free keywords of the
    # presets and of Scenario.replace are checked by name (ParameterError).
    with pytest.raises(TypeError):
        Controller("ditsmpc", lamda1=1.0)
    with pytest.raises(TypeError):
        Controller()
    with pytest.raises(TypeError):
        Controller.paper("ditsmpc", method="ditsmc")
    with pytest.raises(ditsmpc.ParameterError):
        Controller.paper("ditsmpc", lamda1=1.0)
    with pytest.raises(ditsmpc.ParameterError):
        SHORT.replace(durations=1.0)
    # Wrong value types are ParameterErrors, not TypeErrors.
    with pytest.raises(ditsmpc.ParameterError):
        Controller(3)
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.Arm2().step(R0, [0.0, 0.0], "0.01")
    with pytest.raises(ditsmpc.ParameterError):
        ditsmpc.Arm2(v=10**400)
