"""Hostile inputs at every public entry point of ``ditsmpc``.

Each test draws inputs with hypothesis (NaN, infinities, huge and tiny numbers, wrong shapes
and dtypes, strings, None, empty arrays, negative and huge counts, durations that would take
hours) and asserts that the only exceptions are the documented ones: ``ParameterError``,
``ShapeError``, ``ModelError`` (all ``ValueError``). Anything else fails the test, including
pyo3's ``PanicException`` (a ``BaseException``) and a ``TypeError`` or ``OverflowError`` from
argument parsing. A result that does come back is checked too (finite, right shape). A hang is
a bug as well: a watchdog ends the run if the module takes longer than two minutes.

Calling a function with a wrong *signature* (a missing argument, an unknown keyword of
``Controller(...)``) is a ``TypeError`` as for any Python function, and is not drawn here.

Run with ``-s`` to see how many hostile inputs each entry point received.
"""

from __future__ import annotations

import collections
import faulthandler
import json
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import ditsmpc
from ditsmpc import Arm2, Controller, Disturbance, Sampled, Scenario, Sinusoids

ALLOWED = (ditsmpc.ParameterError, ditsmpc.ShapeError, ditsmpc.ModelError)
COUNTS: "collections.Counter[str]" = collections.Counter()
#: Bounded and derandomized for CI (the whole file runs in well under a minute); set
#: HOSTILE_EXAMPLES=5000 HOSTILE_RANDOM=1 for a longer, random hunt.
EXAMPLES = int(os.environ.get("HOSTILE_EXAMPLES", "300"))
HOSTILE = settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    derandomize=os.environ.get("HOSTILE_RANDOM") != "1",
    suppress_health_check=list(HealthCheck),
)


@pytest.fixture(scope="module", autouse=True)
def watchdog_and_report():
    faulthandler.dump_traceback_later(max(120, EXAMPLES), exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()
    width = max(len(k) for k in COUNTS) if COUNTS else 0
    print("\nhostile inputs per entry point:")
    for name in sorted(COUNTS):
        print(f"  {name:<{width}}  {COUNTS[name]:6d}")
    print(f"  {'total':<{width}}  {sum(COUNTS.values()):6d}")


def call(entry, fn, *args, **kwargs):
    """``(True, result)`` or ``(False, error)`` for a documented error; fails on anything else."""
    COUNTS[entry] += 1
    try:
        return True, fn(*args, **kwargs)
    except ALLOWED as err:
        assert isinstance(err, ValueError) and str(err), f"{entry}: empty message"
        return False, err
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # noqa: B902 - PanicException is a BaseException
        pytest.fail(
            f"{entry} raised {type(err).__module__}.{type(err).__name__}: {err}\n"
            f"  args={args!r}\n  kwargs={kwargs!r}",
            pytrace=False,
        )


def finite_array(x, shape=None):
    a = np.asarray(x)
    assert a.dtype == np.float64, a.dtype
    assert np.all(np.isfinite(a)), a
    if shape is not None:
        assert a.shape == shape, (a.shape, shape)


# ---------------------------------------------------------------------------------------------
# Strategies

SPECIAL = [0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 1e-300, 1e300, 2.0**53]
floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(SPECIAL))
ordinary = st.floats(-3.0, 3.0, allow_nan=False)
ints = st.one_of(st.integers(-3, 40), st.sampled_from([-(2**63), 2**63, 2**64, 10**30, -(10**30), 1001, 10**6, 10**9]))
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=4),
    st.binary(max_size=3),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.just(object()),
    st.just([]),
    st.just({}),
    st.just({"a": 1.0}),
    st.just([[1.0], [2.0, 3.0]]),
    st.just(np.bool_(True)),
    st.just(np.array(["a", "b"])),
    st.just(np.array([1.0, None], dtype=object)),
    st.just(np.array([1 + 2j, 3.0])),
)
#: Every NumPy scalar type a user may hold: each float and integer width, and bool.
NUMPY_REAL_TYPES = [np.float16, np.float32, np.float64, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64]
numpy_scalars = st.one_of(
    st.tuples(st.sampled_from(NUMPY_REAL_TYPES), st.integers(0, 40)).map(lambda t: t[0](t[1])),
    st.tuples(st.sampled_from([np.float16, np.float32, np.float64]), st.floats(-3.0, 3.0)).map(lambda t: t[0](t[1])),
    st.booleans().map(np.bool_),
    # 0-d arrays of each kind (a "scalar" that is an array).
    st.tuples(st.sampled_from([*NUMPY_REAL_TYPES, np.bool_, np.complex128]), st.integers(0, 12)).map(lambda t: np.array(t[1], dtype=t[0])),
)
scalar = st.one_of(floats, ints, junk, numpy_scalars, st.just(np.float32(0.5)), st.just(np.int64(7)), st.just(np.array(0.02)))
dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_, np.complex128, np.float16])
any_array = hnp.arrays(dtypes, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5))
#: An item of a mixed list: ordinary numbers, bools, NumPy scalars and 0-d arrays of any kind.
mixed_item = st.one_of(ordinary, st.integers(-3, 3), st.booleans(), numpy_scalars)


def mixed_list(n):
    """A list or tuple of ``n`` items of mixed types (a bool among floats is a refusal)."""
    items = st.lists(mixed_item, min_size=n, max_size=n)
    return st.one_of(items, items.map(tuple))


def nested_list(n):
    """``n`` numbers nested one level deeper than asked (``[[1.0], [2.0]]``), or ragged."""
    return st.one_of(
        st.lists(st.lists(mixed_item, min_size=1, max_size=1), min_size=n, max_size=n),
        st.lists(st.lists(ordinary, min_size=0, max_size=3), min_size=1, max_size=n),
        st.lists(st.lists(st.lists(ordinary, min_size=1, max_size=1), min_size=1, max_size=2), min_size=1, max_size=2),
    )


def has_bool(x):
    """Whether ``x`` holds a bool anywhere (a Python or NumPy bool, a bool array), looking into
    lists, tuples and dict values: every such input must be refused, none is cast."""
    if isinstance(x, (bool, np.bool_)):
        return True
    if isinstance(x, np.ndarray):
        return x.dtype.kind == "b"
    if isinstance(x, dict):
        return any(has_bool(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return any(has_bool(v) for v in x)
    return False


def float_typed(x):
    """A float where an integer is expected: Python or NumPy float scalar, 0-d float array."""
    return isinstance(x, (float, np.floating)) or (isinstance(x, np.ndarray) and x.dtype.kind == "f")


def not_flat(x):
    """An array-like with more than one dimension (it must not be flattened into a vector)."""
    try:
        return np.asarray(x).ndim > 1
    except (ValueError, TypeError):
        return False


def vector(n, typical=ordinary):
    """Mostly a right-sized vector (of hostile or ordinary numbers), else anything."""
    right = st.one_of(
        hnp.arrays(np.float64, (n,), elements=floats),
        hnp.arrays(np.float64, (n,), elements=typical),
        st.lists(typical, min_size=n, max_size=n),
        st.tuples(*([typical] * n)),
    )
    return st.one_of(right, right, right, mixed_list(n), nested_list(n), any_array, st.lists(floats, max_size=6), junk, scalar)


def matrix(r, c):
    right = st.one_of(hnp.arrays(np.float64, (r, c), elements=floats), hnp.arrays(np.float64, (r, c), elements=ordinary))
    return st.one_of(right, right, any_array, junk)


methods = st.one_of(st.sampled_from(["ditsmpc", "aditsmc", "ditsmc", "DITSMPC", "pid", ""]), junk, ints)
good_methods = st.sampled_from(["ditsmpc", "aditsmc", "ditsmc"])

#: Controller keywords with hostile values (and None, which means "Table 1's default").
KEYWORD_VALUES = {
    "model": st.one_of(st.sampled_from(["fixed", "reference", "measured", "sometimes"]), junk),
    "q0": vector(2),
    "relinearize_every": st.one_of(ints, numpy_scalars, scalar),
    "measured_torque": st.one_of(st.sampled_from(["previous", "gravity", "x"]), junk),
    "lambda1": scalar,
    "lambda2": scalar,
    "alpha": st.one_of(st.floats(-1, 2), scalar),
    "varsigma": scalar,
    "beta": scalar,
    "Ts": st.one_of(st.sampled_from([0.01, 1e-300, 1e300, 0.0, -0.01]), scalar),
    "Y": scalar,
    "N": st.one_of(st.integers(-2, 30), st.sampled_from([0, 1001, 10**4, 10**12, 2**64]), numpy_scalars, scalar),
    "kappa": scalar,
    "integral_scale": scalar,
    "switching": st.one_of(st.sampled_from(["constant", "reaching", "x"]), junk),
    "reach_rate": scalar,
    "reach_gain": scalar,
    "tau_max": st.one_of(vector(2, st.floats(0, 1e3)), st.just([math.inf, 5.0])),
    "d_init": st.one_of(vector(2), st.just("model"), st.just("x")),
    "f_init": vector(2),
    "max_condition": scalar,
    "estimator": st.one_of(st.sampled_from(["delay", "ndob", "eso", "kalman", "x"]), junk),
    "observer_bandwidth": st.one_of(st.none(), scalar),
    "kalman_q": scalar,
    "kalman_r": scalar,
    "kalman_p0": st.one_of(st.none(), scalar),
}
keywords = st.dictionaries(st.sampled_from(sorted(KEYWORD_VALUES)), st.none(), max_size=5).flatmap(
    lambda d: st.fixed_dictionaries({k: KEYWORD_VALUES[k] for k in d})
)
plants = st.one_of(st.none(), st.just(Arm2()), st.just(Arm2(v=20.0, g=0.0)), junk)


def preset(draw_method="ditsmpc", kind="stable", **kw):
    return getattr(Controller, kind)(draw_method, **kw)


# ---------------------------------------------------------------------------------------------
# Arm2 and zoh

ARM_PARAMS = ["v", "q01", "q02", "g", "g1", "g2"]


@HOSTILE
@given(st.dictionaries(st.sampled_from(ARM_PARAMS), st.one_of(scalar, st.floats(0.1, 30)), max_size=6))
def test_arm2_constructor(kwargs):
    ok, arm = call("Arm2()", Arm2, **kwargs)
    assert not (ok and has_bool(kwargs)), "a bool was cast to a number"
    if ok:
        assert all(math.isfinite(getattr(arm, p)) and getattr(arm, p) >= 0 for p in ARM_PARAMS)


@HOSTILE
@given(
    vector(2, st.floats(-10, 10)),
    vector(2, st.floats(-10, 10)),
    vector(4, st.floats(-10, 10)),
    st.one_of(st.sampled_from([0.01, 1e-6, 1.0]), scalar),
    st.one_of(st.integers(1, 4), ints, scalar),
)
def test_arm2_methods(q, tau, s, dt, substeps):
    arm = Arm2()
    cases = {
        "mass_matrix": ((q,), (2, 2)),
        "coriolis": ((q, tau), (2, 2)),
        "gravity": ((q,), (2,)),
        "dynamics": ((s, tau), (4,)),
        "energy": ((s,), ()),
        "jacobians": ((s, tau), None),
        "linearize": ((q,), None),
        "step": ((s, tau, dt, substeps), (4,)),
        "discretize": ((s, tau, dt), None),
    }
    for name, (args, shape) in cases.items():
        ok, out = call(f"Arm2.{name}", getattr(arm, name), *args)
        assert not (ok and has_bool(args)), f"Arm2.{name}: a bool was cast to a number"
        assert not (ok and name == "step" and float_typed(substeps)), "a float was taken as an integer"
        assert not (ok and any(not_flat(a) for a in args[:2])), f"Arm2.{name}: a vector was flattened"
        if ok:
            for part in out if isinstance(out, tuple) else (out,):
                assert np.all(np.isfinite(part))
            if shape is not None:
                assert np.shape(out) == shape


@HOSTILE
@given(st.integers(0, 4), st.integers(0, 3), st.data())
def test_zoh(n, m, data):
    al = data.draw(st.one_of(matrix(n, n), hnp.arrays(np.float64, (n, n), elements=st.floats(-1e3, 1e3))))
    bl = data.draw(st.one_of(matrix(n, m), hnp.arrays(np.float64, (n, m), elements=st.floats(-1e3, 1e3))))
    ts = data.draw(st.one_of(st.sampled_from([0.01, 1.0, 1e-300]), scalar))
    ok, out = call("zoh", ditsmpc.zoh, al, bl, ts)
    if ok:
        a, b = out
        finite_array(a, np.shape(al))
        finite_array(b, np.shape(bl))


# ---------------------------------------------------------------------------------------------
# Controller construction


@HOSTILE
@given(methods, plants, keywords)
def test_controller_constructor(method, plant, kwargs):
    ok, c = call("Controller()", Controller, method, plant, **kwargs)
    assert not (ok and has_bool(kwargs)), "a bool was cast to a number"
    assert not (ok and any(float_typed(kwargs.get(k)) for k in ("N", "relinearize_every"))), "a float was taken as an integer"
    if ok:
        assert c.steps == 0 and c.method in ("ditsmpc", "aditsmc", "ditsmc")
        assert isinstance(c.config, dict)


@HOSTILE
@given(st.sampled_from(["paper", "stable"]), methods, plants, keywords, st.booleans())
def test_presets(kind, method, plant, overrides, unknown):
    if unknown:
        overrides = {**overrides, "lamda1": 1.0}
    ok, c = call(f"Controller.{kind}", getattr(Controller, kind), method, plant, **overrides)
    assert not (ok and unknown), "an unknown keyword was accepted"
    assert not (ok and has_bool(overrides)), "a bool was cast to a number"
    assert not (ok and any(float_typed(overrides.get(k)) for k in ("N", "relinearize_every"))), "a float was taken as an integer"


@HOSTILE
@given(
    st.sampled_from(["N", "relinearize_every"]),
    st.one_of(ints, numpy_scalars, scalar),
    st.sampled_from(["tau_max", "q0", "d_init", "f_init"]),
    vector(2, st.floats(0.1, 10.0)),
)
def test_controller_keyword_types(int_key, int_value, vec_key, vec_value):
    # One keyword at a time (the others at their defaults), so that no other refusal hides a
    # cast: a float (of any type) is not an integer, a bool is not a number, 2-D is not 1-D.
    ok, _ = call("Controller.stable", Controller.stable, "ditsmpc", **{int_key: int_value})
    assert not (ok and (has_bool(int_value) or float_typed(int_value))), f"{int_key}={int_value!r} was accepted"
    ok, _ = call("Controller.stable", Controller.stable, "ditsmpc", **{vec_key: vec_value})
    assert not (ok and (has_bool(vec_value) or not_flat(vec_value))), f"{vec_key}={vec_value!r} was accepted"


@HOSTILE
@given(matrix(4, 4), matrix(4, 2), methods, keywords, st.booleans())
def test_from_model(a, b, method, overrides, near_arm):
    if near_arm:
        a, b = Arm2().discretize([0.2, 0.3, 0.0, 0.0], Arm2().gravity([0.2, 0.3]), 0.01)
    ok, c = call("Controller.from_model", Controller.from_model, a, b, method, **overrides)
    if ok:
        ok, d = call("Controller.diagnostics", c.diagnostics)
        if ok:
            assert np.isfinite(d["condition"]) and d["condition"] >= 1.0 - 1e-9
            # Only DITSMPC has predictive gains (diagnostics report them for it alone).
            if method == "ditsmpc":
                finite_array(d["K_h"], (2, 2))
            else:
                assert "K_h" not in d


@HOSTILE
@given(methods, st.one_of(st.sampled_from(["paper", "stable", "other"]), junk))
def test_config_functions(method, name):
    COUNTS["default_config"] += 1
    assert isinstance(ditsmpc.default_config(), dict)
    call("preset_config", ditsmpc.preset_config, name, method)


# ---------------------------------------------------------------------------------------------
# Controller in a loop: step, diagnostics, reset; state unchanged after an error


@HOSTILE
@given(
    good_methods,
    st.sampled_from(["fixed", "reference", "measured"]),
    st.sampled_from(["paper", "stable"]),
    st.lists(st.tuples(vector(4), vector(4), vector(4)), min_size=1, max_size=6),
    st.one_of(st.none(), vector(2)),
)
def test_step_diagnostics_reset(method, model, kind, steps, q):
    c = preset(method, kind, model=model)
    r0 = np.array([0.0, 1.0, 0.05, 0.0])
    c.step(r0, r0, r0)
    for s, r, r_next in steps:
        before = c._to_json()
        ok, tau = call("Controller.step", c.step, s, r, r_next)
        assert not (ok and has_bool((s, r, r_next))), "a bool was cast to a number"
        assert not (ok and any(not_flat(v) for v in (s, r, r_next))), "a 2-D input was flattened"
        if ok:
            finite_array(tau, (2,))
        else:
            assert c._to_json() == before, "a failing step changed the controller's memory"
    ok, d = call("Controller.diagnostics", c.diagnostics, q)
    if ok:
        assert np.isfinite(d["condition"])
        assert all(np.isfinite(z.real) and np.isfinite(z.imag) for z in d["zero_dynamics"])
    COUNTS["Controller.reset"] += 1
    c.reset()
    assert c.steps == 0


@HOSTILE
@given(st.one_of(st.text(max_size=30), junk), st.integers(0, 400), st.sampled_from(["", "x", "{", "null", "[]", '"N": 0', '"tau_max": [1.0]']))
def test_restore_from_hostile_state(text, cut, insert):
    valid = Controller.stable("ditsmpc", model="measured")._to_json()
    for candidate in (text, valid[:cut] + insert + valid[cut:], valid.replace('"N":10', '"N":0'), valid.replace('"tau_max":null', '"tau_max":[1.0]')):
        ok, c = call("Controller._from_json (pickle)", Controller._from_json, candidate)
        if ok:
            call("Controller.step", c.step, [0.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0])


# ---------------------------------------------------------------------------------------------
# Scenario

BASE = Scenario(
    name="hostile",
    reference=Sinusoids([[(1.0, 0.05, 0.0)], [(1.0, 0.05, math.pi / 2)]]),
    duration=0.2,
    Ts=0.01,
    torque_noise_sigma=1.0,
)
SCENARIO_VALUES = {
    "reference": st.one_of(
        st.just(Sinusoids([[(1e308, 1e308, 1e308)], [(1.0, 0.05)]])),
        st.just(Sinusoids([[(1.0, 0.05)]])),
        st.just(Sampled(np.zeros((3, 2)), np.zeros((3, 2)))),
        st.just(Sampled(np.ones((30, 2)), np.zeros((30, 2)))),
        junk,
    ),
    # Durations that would run for hours are refused (at most 1e7 steps), not started.
    "duration": st.one_of(st.sampled_from([0.05, 0.2, 0.004, 1e5 + 1, 1e6, 1e300, 0.0, -1.0]), scalar),
    "Ts": st.one_of(st.sampled_from([0.01, 1e-300, 1e-9, 1e300]), scalar),
    "name": st.one_of(st.text(max_size=5), junk),
    "initial_state": st.one_of(st.none(), vector(4)),
    "torque_noise_sigma": scalar,
    "sensor_noise_q": scalar,
    "sensor_noise_dq": scalar,
    "constant_disturbance": st.one_of(st.none(), vector(2)),
    "sinusoidal_disturbances": st.one_of(
        st.just(()),
        st.just((Disturbance(0, 1.0, 1.0),)),
        st.just(({"joint": 1, "amplitude": 1e300, "omega": 1e300},)),
        st.just(({"joint": 5, "amplitude": 1.0, "omega": 1.0},)),
        st.just(({"joint": 0, "bogus": 1.0},)),
        junk,
    ),
    "plant_scale": st.one_of(
        st.just({"q01": 1.2}),
        st.dictionaries(st.sampled_from(["v", "q01", "bogus"]), scalar, max_size=2),
        st.just((("v", 2.0), "x")),
        junk,
    ),
    "settling_time": scalar,
    "substeps": st.one_of(st.integers(-1, 4), ints, scalar),
    "divergence_bound": scalar,
    "sources": st.one_of(st.just({"a": "b"}), junk),
}
scenario_changes = st.dictionaries(st.sampled_from(sorted(SCENARIO_VALUES)), st.none(), min_size=1, max_size=3).flatmap(
    lambda d: st.fixed_dictionaries({k: SCENARIO_VALUES[k] for k in d})
)


@HOSTILE
@given(scenario_changes)
def test_scenario_constructor_and_replace(changes):
    fields = {k: getattr(BASE, k) for k in ("name", "reference", "duration", "Ts")}
    ok, sc = call("Scenario()", Scenario, **{**fields, **changes})
    ok2, sc2 = call("Scenario.replace", BASE.replace, **changes)
    assert ok == ok2
    assert not (ok and has_bool(changes)), "a bool was cast to a number"
    assert not (ok and float_typed(changes.get("substeps"))), "a float was taken as an integer"
    assert not (ok and any(not_flat(changes.get(k)) for k in ("initial_state", "constant_disturbance"))), "a 2-D vector was flattened"
    if ok:
        assert 1 <= sc.n_steps <= 10_000_000
        assert Scenario.from_json(sc.to_json()) == sc
    call("Scenario.replace", BASE.replace, bogus_field=1.0)


@HOSTILE
@given(
    st.one_of(st.text(max_size=40), junk),
    st.sampled_from(sorted(json.loads(BASE.to_json()))),
    st.one_of(st.none(), st.booleans(), st.integers(-(10**20), 10**20), st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=4), st.just([]), st.just({}), st.just([[1.0]])),
)
def test_scenario_from_json(text, key, value):
    call("Scenario.from_json", Scenario.from_json, text)
    d = json.loads(BASE.to_json())
    d[key] = value
    call("Scenario.from_json", Scenario.from_json, json.dumps(d))
    d = json.loads(BASE.to_json())
    d["reference"][key if key in ("kind", "terms", "offset") else "terms"] = value
    call("Scenario.from_json", Scenario.from_json, json.dumps(d))


@HOSTILE
@given(st.one_of(st.lists(st.lists(st.tuples(floats, floats), max_size=2), max_size=3), junk, st.just("ab"), st.just([["ab"]])), st.one_of(st.just(()), vector(2)))
def test_reference_types(terms, offset):
    call("Sinusoids()", Sinusoids, terms, offset)
    call("Sampled()", Sampled, terms, offset)


# ---------------------------------------------------------------------------------------------
# simulate, monte_carlo, sweep, metrics

controllers = st.one_of(
    st.builds(preset, good_methods, st.sampled_from(["paper", "stable"]), model=st.sampled_from(["fixed", "reference", "measured"])),
    st.just(Controller.stable("ditsmpc", Ts=0.02)),
    junk,
)
scenarios = st.one_of(st.just(BASE), scenario_changes.map(lambda ch: _try_replace(ch)), junk)
seeds = st.one_of(st.integers(0, 2**64 - 1), st.sampled_from([-1, 2**64, 10**30]), scalar)


def _try_replace(changes):
    try:
        return BASE.replace(**changes)
    except ALLOWED:
        return BASE


@HOSTILE
@given(controllers, scenarios, seeds)
def test_simulate(controller, scenario, seed):
    ok, res = call("simulate", ditsmpc.simulate, controller, scenario, seed)
    if ok:
        k = res.tau.shape[0]
        assert res.q.shape == (k + 1, 2) and res.t.shape == (k + 1,)
        for name in ("q", "dq", "tau", "d", "e", "h"):
            finite_array(getattr(res, name))
        if res.success:
            assert k == scenario.n_steps and res.failed_step is None
        else:
            assert res.failed_step == k and res.message


@settings(HOSTILE, max_examples=max(1, EXAMPLES // 2))
@given(
    controllers,
    scenarios,
    st.one_of(st.integers(0, 3), st.lists(st.integers(0, 2**64 - 1), max_size=3), st.sampled_from([-1, 10**8, 2**70]), st.just([1.5]), st.just(["a"]), st.just([True]), junk),
    st.one_of(st.none(), st.integers(-1, 3), st.sampled_from([10**6, 2**70]), junk),
    st.one_of(st.just(False), junk),
    st.one_of(st.none(), st.integers(-2, 3), junk),
    st.one_of(st.none(), junk),
)
def test_monte_carlo(controller, scenario, seeds_, n_threads, progress, chunk_size, executor):
    ok, res = call(
        "monte_carlo",
        ditsmpc.monte_carlo,
        controller,
        scenario,
        seeds_,
        n_threads=n_threads,
        executor=executor,
        progress=progress,
        chunk_size=chunk_size,
    )
    if ok:
        assert len(res.seed) == len(res.mse) == len(res.success)


@settings(HOSTILE, max_examples=max(1, EXAMPLES // 5))
@given(
    st.one_of(
        st.dictionaries(
            st.sampled_from(["lambda1", "N", "kappa", "torque_noise_sigma", "plant_scale.q01", "plant_scale", "bogus", "reference", "method"]),
            st.one_of(st.lists(scalar, min_size=1, max_size=2), junk, st.just("ab")),
            max_size=2,
        ),
        junk,
    ),
    st.one_of(st.integers(1, 2), junk),
    st.booleans(),
)
def test_sweep(grid, seeds_, user_model):
    if user_model:
        a, b = Arm2().discretize([0.2, 0.3, 0.0, 0.0], Arm2().gravity([0.2, 0.3]), 0.01)
        c = Controller.from_model(a, b, "ditsmpc", kappa=0.02, integral_scale=0.01)
    else:
        c = Controller.stable("ditsmc")
    call("sweep", ditsmpc.sweep, c, BASE.replace(duration=0.05), grid, seeds_, progress=False)


@HOSTILE
@given(
    st.one_of(hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=2, min_side=0, max_side=8), elements=floats), any_array, junk),
    st.one_of(hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=2, min_side=0, max_side=8), elements=floats), any_array, junk),
    st.one_of(st.just(0.01), scalar),
    st.one_of(st.just(0.0), scalar),
)
def test_metrics(e, tau, ts, settling):
    ok, m = call("metrics", ditsmpc.metrics, e, tau, ts, settling)
    if ok:
        assert set(m) >= set(ditsmpc.METRICS)
        want = reference_metrics(e, tau, ts, settling)
        for name, value in want.items():
            got = m[name]
            if math.isnan(value) or math.isinf(value):
                assert got == value or (math.isnan(value) and math.isnan(got)), (name, got, value)
            else:
                assert math.isclose(got, value, rel_tol=1e-9, abs_tol=1e-300), (name, got, value)


def reference_metrics(e, tau, ts, settling):
    """The paper's metrics written here in NumPy (extended precision, so that a sum of squares
    beyond float64's range is known to be infinite): MSE = mean of e^2 over rows and joints,
    IAFV = sum of |tau(t) - tau(t-1)|, max |e| over rows with k Ts >= settling (NaN if none),
    RMS torque, and the share of consecutive increments that change sign."""
    e = np.asarray(e, dtype=np.float64)
    tau = np.asarray(tau, dtype=np.float64)
    if e.ndim == 1:
        e, tau = e[:, None], tau[:, None]
    n, joints = e.shape
    el, tl = e.astype(np.longdouble), tau.astype(np.longdouble)
    with np.errstate(all="ignore"):
        settled = np.arange(n) * float(ts) >= float(settling) - 1e-12
        d = np.diff(tl, axis=0)
        changes = np.count_nonzero(d[1:] * d[:-1] < 0)
        increments = max(n - 2, 0) * joints
        return {
            "mse": float(np.mean(el**2)) if n else math.nan,
            "iafv": float(np.sum(np.abs(d))),
            "max_abs_error": float(np.max(np.abs(e[settled]))) if settled.any() else math.nan,
            "rms_torque": float(np.sqrt(np.mean(tl**2))) if n else math.nan,
            "chattering": changes / increments if increments else 0.0,
        }


# ---------------------------------------------------------------------------------------------
# The reproductions of issue 19, each now a documented error (the generator above covers them
# too: mixed-type lists, NumPy scalar types, 0-d arrays and nested lists are in its strategies).

R = np.array([0.0, 1.0, 0.05, 0.0])


@pytest.mark.parametrize(
    "fn",
    [
        lambda: Controller.stable("ditsmpc").step([0.0, True, 0.05, 0.0], R, R),
        lambda: Controller.stable("ditsmpc").step((0.0, 1.0, np.bool_(False), 0.0), R, R),
        lambda: Controller.stable("ditsmpc").step([0.0, 1.0, np.array(True), 0.0], R, R),
        lambda: Controller.stable("ditsmpc", tau_max=[True, 1.0]),
        lambda: Controller.stable("ditsmpc", q0=[np.bool_(True), 0.5]),
        lambda: Arm2().gravity([0.5, False]),
        lambda: BASE.replace(initial_state=[0.0, 1.0, True, 0.0]),
        lambda: Sampled([[0.0, True]] * 30, np.zeros((30, 2))),
    ],
)
def test_bools_in_mixed_lists_are_refused_not_cast(fn):
    with pytest.raises(ditsmpc.ParameterError, match="bool"):
        fn()


def test_numpy_scalars_and_nested_numbers_of_real_type_still_work():
    c = Controller.stable("ditsmpc")
    plain = c.step(R, R, R)
    c.reset()
    mixed = [np.float32(0.0), 1, np.int8(0), np.array(0.0)]
    mixed[2] = np.float64(0.05)
    assert np.array_equal(c.step(mixed, (0.0, 1.0, 0.05, np.uint8(0)), R), plain)


@pytest.mark.parametrize("value", [np.float32(10.0), np.float16(10), np.float64(10.0), np.array(10.0), 10.0])
@pytest.mark.parametrize("keyword", ["N", "relinearize_every"])
def test_floats_are_refused_where_an_integer_is_expected(keyword, value):
    with pytest.raises(ditsmpc.ParameterError, match=f"^{keyword}: "):
        Controller.stable("ditsmpc", **{keyword: value})


@pytest.mark.parametrize("value", [np.int64(10), np.int8(10), np.uint16(10), np.array(10), 10])
def test_integers_of_any_type_are_accepted_where_an_integer_is_expected(value):
    assert Controller.stable("ditsmpc", N=value).config["N"] == 10


@pytest.mark.parametrize(
    "changes",
    [{"initial_state": np.zeros((2, 2))}, {"constant_disturbance": [[1], [2]]}, {"initial_state": [[0.0, 1.0, 0.0, 0.0]]}],
)
def test_scenario_vectors_of_another_shape_are_a_shape_error(changes):
    name = next(iter(changes))
    with pytest.raises(ditsmpc.ShapeError, match=f"^{name}: "):
        BASE.replace(**changes)
    with pytest.raises(ditsmpc.ShapeError, match="^q0: "):
        Controller(method="ditsmpc", q0=[[0], [1]])


def test_deeply_nested_json_is_a_parameter_error():
    for text in ("[" * 100_000 + "]" * 100_000, '{"a":' * 100_000 + "1" + "}" * 100_000):
        with pytest.raises(ditsmpc.ParameterError, match="^scenario: "):
            Scenario.from_json(text)


def test_messages_name_the_field_for_huge_integers():
    with pytest.raises(ditsmpc.ParameterError, match=r"^substeps: "):
        BASE.replace(substeps=2**70)
    with pytest.raises(ditsmpc.ParameterError, match=r"^substeps: must lie in \[1, 10000\]"):
        BASE.replace(substeps=2**64 - 1)
    with pytest.raises(ditsmpc.ParameterError, match=r"^sinusoidal_disturbances.joint: "):
        Disturbance(joint=2**70, amplitude=1.0, omega=1.0)


def test_unknown_keys_inside_the_reference_are_refused():
    for edit in (
        lambda d: d["reference"].update(bogus=1),
        lambda d: d["reference"]["terms"][0][0].update(ampltude=2.0),
    ):
        d = json.loads(BASE.to_json())
        edit(d)
        text = json.dumps(d)
        with pytest.raises(ditsmpc.ParameterError, match="^reference"):
            Scenario.from_json(text)
        # The core refuses them as well (the JSON it reads directly).
        with pytest.raises(ditsmpc.ParameterError, match="unknown field"):
            ditsmpc._core.validate_scenario(text)
    d = json.loads(BASE.replace(reference=Sampled(np.zeros((30, 2)), np.zeros((30, 2)))).to_json())
    d["reference"]["ddq"] = d["reference"]["dq"]
    with pytest.raises(ditsmpc.ParameterError, match="^reference: unknown key"):
        Scenario.from_json(json.dumps(d))


def test_a_sampled_reference_cannot_change_after_the_scenario_is_built():
    q, dq = np.zeros((30, 2)), np.zeros((30, 2))
    samp = Sampled(q, dq)
    sc = BASE.replace(reference=samp)
    before = ditsmpc.simulate(Controller.stable("ditsmc"), sc).q
    q[:] = 0.5  # the caller's array: copied
    with pytest.raises(ValueError, match="read-only"):
        samp.q[:] = 0.5
    with pytest.raises(ValueError, match="read-only"):
        sc.reference.dq[0, 0] = 1.0
    assert np.array_equal(ditsmpc.simulate(Controller.stable("ditsmc"), sc).q, before)
    assert hash(samp) == hash(Sampled(np.zeros((30, 2)), np.zeros((30, 2))))


def test_a_0d_seed_array_is_a_count_like_a_numpy_integer():
    c, sc = Controller.stable("ditsmc"), BASE.replace(duration=0.05)
    a = ditsmpc.monte_carlo(c, sc, np.array(3), progress=False)
    b = ditsmpc.monte_carlo(c, sc, np.int64(3), progress=False)
    assert list(a.seed) == list(b.seed) == [0, 1, 2]
    with pytest.raises(ditsmpc.ShapeError, match="^seeds: "):
        ditsmpc.monte_carlo(c, sc, np.zeros((2, 2), dtype=np.int64), progress=False)
