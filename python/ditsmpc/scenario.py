"""The Python mirror of the core's ``Scenario`` (JSON is the exchange format; the core validates).

Units: s, rad, rad/s, N m.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ditsmpc import _core
from ditsmpc import _validate as check

Term = Tuple[float, float, float]


@dataclass(frozen=True)
class Sinusoids:
    """A reference of sums of sinusoids: per joint ``q_r,i(t) = offset_i + sum_k a_k
    sin(w_k t + phi_k)``, with the exact derivative ``q_r,i'(t)``.

    Parameters
    ----------
    terms
        One list per joint of terms ``(amplitude, omega)`` or ``(amplitude, omega, phase)``
        (rad, rad/s, rad; phase default 0); at most 1000 terms in all.
    offset
        One constant per joint (rad); default none (zero).

    Raises
    ------
    ShapeError
        A term that is not 2 or 3 numbers.
    ParameterError
        A value that is not a finite real number.

    Examples
    --------
    >>> ref = Sinusoids([[(1.0, 0.05)], [(1.0, 0.05, np.pi / 2)]])   # sin 0.05t, cos 0.05t
    >>> q_r, dq_r = Scenario(ref, duration=1.0).reference_samples()
    >>> q_r.shape, bool(q_r[100, 1] == np.cos(0.05 * 1.0))
    ((101, 2), True)
    """

    terms: Tuple[Tuple[Term, ...], ...]
    offset: Tuple[float, ...] = ()

    def __init__(self, terms: Sequence[Sequence[Sequence[float]]], offset: Sequence[float] = ()) -> None:
        name = "reference.terms"
        joints = []
        for joint in check.not_text_sequence(name, terms):
            out = []
            for t in check.not_text_sequence(name, joint):
                t = tuple(check.real(name, x) for x in check.not_text_sequence(name, t))
                if len(t) not in (2, 3):
                    raise _core.ShapeError(f"{name}: each term is (amplitude, omega[, phase]), got {t}")
                # Stored with its phase, so that equal references compare equal.
                out.append(t if len(t) == 3 else (*t, 0.0))
            joints.append(tuple(out))
        object.__setattr__(self, "terms", tuple(joints))
        object.__setattr__(self, "offset", tuple(check.real("reference.offset", x) for x in check.not_text_sequence("reference.offset", offset)))

    def to_dict(self) -> Dict[str, Any]:
        return {
            "kind": "sinusoids",
            "offset": list(self.offset),
            "terms": [
                [{"amplitude": t[0], "omega": t[1], "phase": t[2] if len(t) > 2 else 0.0} for t in joint]
                for joint in self.terms
            ],
        }


@dataclass(frozen=True)
class Sampled:
    """A reference given by its samples at ``t = k Ts``: the positions ``q`` and velocities
    ``dq``, each shape ``(n_steps + 1, n_joints)`` at least (rad, rad/s; time first). The
    arrays are copied and kept read-only.

    Raises
    ------
    ShapeError
        ``q`` and ``dq`` not two-dimensional of the same shape.
    ParameterError
        Entries not finite numbers.

    Examples
    --------
    >>> t = np.arange(101) * 0.01
    >>> ref = Sampled(np.c_[np.sin(t), np.cos(t)], np.c_[np.cos(t), -np.sin(t)])
    >>> Scenario(ref, duration=1.0).n_steps
    100
    """

    q: np.ndarray
    dq: np.ndarray

    def __init__(self, q: Any, dq: Any) -> None:
        # Own, read-only copies: changing the caller's arrays (or these) cannot change a run.
        for name, value in (("q", q), ("dq", dq)):
            a = check.array(f"reference.{name}", value).copy()
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.q.ndim != 2 or self.q.shape != self.dq.shape:
            raise _core.ShapeError(f"reference: q and dq must both be (n_steps + 1, n), got {self.q.shape} and {self.dq.shape}")

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "sampled", "q": self.q.tolist(), "dq": self.dq.tolist()}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sampled) and np.array_equal(self.q, other.q) and np.array_equal(self.dq, other.dq)

    def __hash__(self) -> int:
        return hash((self.q.tobytes(), self.dq.tobytes()))


@dataclass(frozen=True)
class ViaPoints:
    """Point-to-point motion through via points ``q[j]`` (rows of joint positions, rad) at
    strictly increasing times ``t[j] >= 0`` (s).

    Between two via points the minimum-jerk quintic
    ``q_j + (q_{j+1} - q_j) (10 u^3 - 15 u^4 + 6 u^5)``, ``u = (t - t_j) / (t_{j+1} - t_j)``:
    zero velocity and acceleration at every via point, exact derivative. Before ``t[0]`` the
    reference rests at ``q[0]``, after the last time at the last point. Evaluated in the core.

    Parameters
    ----------
    q
        Via points, shape ``(n_points, n_joints)`` (rad).
    t
        Their times, shape ``(n_points,)``, strictly increasing, ``>= 0`` (s).

    Raises
    ------
    ShapeError
        ``q`` not ``(n_points, n)`` or ``t`` not ``(n_points,)``.
    ParameterError
        Times not strictly increasing (checked when a ``Scenario`` is built), or entries not
        finite.

    Examples
    --------
    >>> sc = Scenario(ViaPoints([[0.0, 0.0], [1.0, -0.5]], [0.0, 1.0]), duration=1.5)
    >>> q_r, dq_r = sc.reference_samples()
    >>> q_r[50].round(3), dq_r[-1]            # half-way at t = 0.5 s; at rest at the end
    (array([ 0.5 , -0.25]), array([0., 0.]))
    """

    q: np.ndarray
    t: np.ndarray

    def __init__(self, q: Any, t: Any) -> None:
        object.__setattr__(self, "q", check.array("reference.q", q).copy())
        object.__setattr__(self, "t", check.array("reference.t", t).copy())
        if self.q.ndim != 2 or self.t.ndim != 1 or self.q.shape[0] != self.t.shape[0]:
            raise _core.ShapeError(f"reference: q must be (n_points, n) and t (n_points,), got {self.q.shape} and {self.t.shape}")
        # Read-only copies, as Sampled's: a Scenario cannot change after it is built.
        self.q.setflags(write=False)
        self.t.setflags(write=False)

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "via_points", "q": self.q.tolist(), "t": self.t.tolist()}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ViaPoints) and np.array_equal(self.q, other.q) and np.array_equal(self.t, other.t)

    def __hash__(self) -> int:
        return hash((self.q.tobytes(), self.t.tobytes()))


Reference = Union[Sinusoids, Sampled, ViaPoints]

#: Largest integer the core's counts and indices (usize) can hold.
_MAX_INDEX = 2**64 - 1

#: Keys of the JSON form of a reference and of a sinusoid term (the core refuses any other).
_REFERENCE_KEYS = {"sinusoids": {"kind", "offset", "terms"}, "sampled": {"kind", "q", "dq"}, "via_points": {"kind", "q", "t"}}
_TERM_KEYS = {"amplitude", "omega", "phase"}

_REALS = ("duration", "Ts", "torque_noise_sigma", "sensor_noise_q", "sensor_noise_dq", "settling_time", "divergence_bound")


def _pairs(name: str, value: Any, convert: Any) -> Tuple[Tuple[str, Any], ...]:
    """A mapping or a sequence of ``(str, value)`` pairs as a tuple of pairs (sorted for
    ``plant_scale``, whose order does not matter)."""
    items = value.items() if isinstance(value, dict) else check.not_text_sequence(name, value)
    out = []
    for item in items:
        if isinstance(item, (str, bytes)) or not isinstance(item, (tuple, list)) or len(item) != 2:
            raise _core.ParameterError(f"{name}: expected (name, value) pairs, got {item!r}")
        key, v = item
        out.append((check.string(f"{name} key", key), convert(f"{name}[{key}]", v)))
    return tuple(sorted(out)) if name == "plant_scale" else tuple(out)


def _disturbance(d: Dict[str, Any]) -> "Disturbance":
    try:
        return Disturbance(**d)
    except TypeError as err:
        raise _core.ParameterError(f"sinusoidal_disturbances: {err}") from None


@dataclass(frozen=True)
class Disturbance:
    """A deterministic torque ``amplitude sin(omega t + phase)`` on one joint.

    Parameters
    ----------
    joint
        The joint's index, from 0.
    amplitude
        N m.
    omega
        rad/s.
    phase
        rad; default 0.

    Raises
    ------
    ParameterError
        ``joint`` not a non-negative integer (checked against the plant in ``Scenario``), or
        a value not finite.

    Examples
    --------
    >>> sc = scenarios.paper_noiseless.replace(duration=2.0,
    ...     sinusoidal_disturbances=[Disturbance(joint=0, amplitude=5.0, omega=3.0)])
    >>> res = simulate(Controller.stable("ditsmpc"), sc)
    >>> bool(res.d[100, 0] == 5.0 * np.sin(3.0 * 1.0))
    True
    """

    joint: int
    amplitude: float
    omega: float
    phase: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint", check.integer("sinusoidal_disturbances.joint", self.joint, 0, _MAX_INDEX))
        for name in ("amplitude", "omega", "phase"):
            object.__setattr__(self, name, check.real(f"sinusoidal_disturbances.{name}", getattr(self, name)))


def _step(d: Dict[str, Any]) -> "StepDisturbance":
    try:
        return StepDisturbance(**d)
    except TypeError as err:
        raise _core.ParameterError(f"step_disturbances: {err}") from None


@dataclass(frozen=True)
class StepDisturbance:
    """A torque ``amplitude`` (N m) on ``joint`` (0-based) from ``time`` (s) on, added to the
    true plant's input (``Scenario(step_disturbances=[...])``).

    Examples
    --------
    >>> step = StepDisturbance(joint=1, amplitude=20.0, time=5.0)
    >>> sc = Scenario(scenarios.paper_main.reference, duration=10.0, step_disturbances=[step])
    >>> sc.step_disturbances[0].amplitude
    20.0
    """

    joint: int
    amplitude: float
    time: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint", check.integer("step_disturbances.joint", self.joint, 0, _MAX_INDEX))
        for name in ("amplitude", "time"):
            object.__setattr__(self, name, check.real(f"step_disturbances.{name}", getattr(self, name)))


def _plant_document(name: str, plant: Any) -> str:
    """A plant (or its JSON text or dict) as one canonical JSON text."""
    if isinstance(plant, _core.Plant):
        plant = plant.to_json()
    elif isinstance(plant, dict):
        plant = json.dumps(plant, allow_nan=False)
    elif isinstance(plant, str):
        _core._plant_from_json(plant)  # checked: a plant document
    else:
        raise _core.ParameterError(f"{name}: expected a Plant (or its to_json() text), got {type(plant).__name__}")
    return json.dumps(json.loads(plant), sort_keys=True, separators=(",", ":"), allow_nan=False)


#: The default of every optional field, read from the core (one source of truth).
_DEFAULTS: Dict[str, Any] = _core.scenario_defaults()


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment: the reference, the duration and period, noise,
    disturbances, the true plant against the controller's model, and how the run is judged.
    It mirrors the core's ``Scenario`` (JSON is the exchange format; the core checks every
    field). Frozen: ``replace`` makes a changed copy. The defaults are the core's
    (``_core.scenario_defaults()``).

    Parameters
    ----------
    reference : Sinusoids | Sampled | ViaPoints
        The reference ``q_r(t)`` with its derivative; its joint count must be the plant's.
    duration : float
        Simulated time (s); ``n_steps = round(duration / Ts)``.
    Ts : float, default 0.01
        Sample period (s); must equal the controller's ``Ts``.
    name : str, default ""
        A label carried into results.
    initial_state : array of shape (n_states,), default None
        The plant's state at ``t = 0``; None: on the reference.
    torque_noise_sigma : float, default 0.0
        White torque noise ``N(0, sigma^2)`` per joint, held over ``Ts`` (N m).
    sensor_noise_q : float, default 0.0
        White noise on the measured positions (rad).
    sensor_noise_dq : float, default 0.0
        White noise on the measured velocities (rad/s).
    constant_disturbance : array of shape (n_joints,), default None
        A constant torque (N m).
    sinusoidal_disturbances : sequence of Disturbance, default ()
        Deterministic sinusoidal torques (at most 1000).
    plant_scale : mapping of str to float, default {}
        Factors on the true plant's parameters against the controller's model (``{"q01":
        1.2}``: 20 % more inertia); for a ``SerialArm`` ``"mass"``, ``"mass[i]"``, ...
    settling_time : float, default 0.0
        Seconds before ``max_abs_error`` counts (s).
    substeps : int, default 1
        RK4 steps per period (1 to 10000).
    divergence_bound : float, default 10000.0
        A run whose ``|state|`` exceeds it stops with ``success=False``.
    true_plant : Plant, optional
        The plant the loop runs on, of the controller's kind and joint count (e.g.
        ``arm.with_payload(2.0, com)``); kept as its JSON text. None: the controller's plant.
    sources : mapping of str to str, default ()
        Where each value comes from (a paper equation, table or figure, or
        ``"assumption: ..."``); documentation only, it does not reach the core.

    Raises
    ------
    ParameterError
        A field of the wrong type or out of range (naming it), or a run beyond the work
        budget (naming ``scenario``, with the estimated cost).
    ShapeError
        A vector field of the wrong length.

    Examples
    --------
    >>> sc = Scenario(Sinusoids([[(0.5, 1.0)], [(0.2, 2.0)]]), duration=5.0, torque_noise_sigma=0.01)
    >>> sc.n_steps, float(sc.times()[-1])
    (500, 5.0)
    >>> Scenario.from_json(sc.to_json()) == sc
    True
    """

    reference: Reference
    duration: float
    Ts: float = _DEFAULTS["Ts"]
    name: str = _DEFAULTS["name"]
    initial_state: Optional[Tuple[float, ...]] = _DEFAULTS["initial_state"]
    torque_noise_sigma: float = _DEFAULTS["torque_noise_sigma"]
    sensor_noise_q: float = _DEFAULTS["sensor_noise_q"]
    sensor_noise_dq: float = _DEFAULTS["sensor_noise_dq"]
    constant_disturbance: Optional[Tuple[float, ...]] = _DEFAULTS["constant_disturbance"]
    sinusoidal_disturbances: Tuple[Disturbance, ...] = tuple(_DEFAULTS["sinusoidal_disturbances"])
    #: Torque steps ``StepDisturbance(joint, amplitude, time)`` (N m from ``time`` s on).
    step_disturbances: Tuple[StepDisturbance, ...] = tuple(_DEFAULTS["step_disturbances"])
    #: Joint friction in the true plant: ``-b q'`` (N m s/rad) and ``-c sign(q')`` (N m) per
    #: joint, evaluated at the start of each period and held over it.
    friction_viscous: Optional[Tuple[float, ...]] = _DEFAULTS["friction_viscous"]
    friction_coulomb: Optional[Tuple[float, ...]] = _DEFAULTS["friction_coulomb"]
    plant_scale: Tuple[Tuple[str, float], ...] = tuple(_DEFAULTS["plant_scale"].items())
    settling_time: float = _DEFAULTS["settling_time"]
    substeps: int = _DEFAULTS["substeps"]
    divergence_bound: float = _DEFAULTS["divergence_bound"]
    #: The plant the loop runs on when it differs from the controller's model (a ``Plant`` of
    #: the same kind and joint count, e.g. ``arm.with_payload(2.0, com)``); kept as its JSON
    #: document. ``None``: the controller's own plant. ``plant_scale`` then scales it.
    true_plant: Optional[str] = None
    #: ``(time, plant)``: the true plant switches to ``plant`` (same kind and joint count, e.g.
    #: with a payload) for every step with ``k Ts >= time``; ``plant_scale`` scales it too.
    plant_change: Optional[Tuple[float, str]] = None
    sources: Tuple[Tuple[str, str], ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        # Types here (every wrong one a ParameterError naming the field), ranges in the core.
        if not isinstance(self.reference, (Sinusoids, Sampled, ViaPoints)):
            raise _core.ParameterError(f"reference: expected Sinusoids, Sampled or ViaPoints, got {type(self.reference).__name__}")
        if self.true_plant is not None:
            # One canonical text, so that equal plants compare equal.
            object.__setattr__(self, "true_plant", _plant_document("true_plant", self.true_plant))
        if self.plant_change is not None:
            change = check.not_text_sequence("plant_change", self.plant_change)
            if len(change) != 2:
                raise _core.ParameterError(f"plant_change: expected (time, plant), got {len(change)} items")
            object.__setattr__(self, "plant_change", (check.real("plant_change.time", change[0]), _plant_document("plant_change.plant", change[1])))
        object.__setattr__(self, "name", check.string("name", self.name))
        for name in _REALS:
            object.__setattr__(self, name, check.real(name, getattr(self, name)))
        # Representable in the core (usize); the core checks the range [1, 10000].
        object.__setattr__(self, "substeps", check.integer("substeps", self.substeps, 0, _MAX_INDEX))
        for name in ("initial_state", "constant_disturbance", "friction_viscous", "friction_coulomb"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, check.vector(name, value))
        object.__setattr__(self, "plant_scale", _pairs("plant_scale", self.plant_scale, check.real))
        object.__setattr__(self, "sources", _pairs("sources", self.sources, check.string))
        disturbances = []
        for d in check.not_text_sequence("sinusoidal_disturbances", self.sinusoidal_disturbances):
            if isinstance(d, dict):
                d = _disturbance(d)
            if not isinstance(d, Disturbance):
                raise _core.ParameterError(f"sinusoidal_disturbances: expected Disturbance items, got {type(d).__name__}")
            disturbances.append(d)
        object.__setattr__(self, "sinusoidal_disturbances", tuple(disturbances))
        steps = []
        for d in check.not_text_sequence("step_disturbances", self.step_disturbances):
            if isinstance(d, dict):
                d = _step(d)
            if not isinstance(d, StepDisturbance):
                raise _core.ParameterError(f"step_disturbances: expected StepDisturbance items, got {type(d).__name__}")
            steps.append(d)
        object.__setattr__(self, "step_disturbances", tuple(steps))
        self.n_steps  # validates through the core

    @property
    def n_steps(self) -> int:
        """Number of control steps, ``round(duration / Ts)`` (validates the scenario)."""
        return int(_core.validate_scenario(self.to_json()))

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with some fields changed (and checked).

        Raises
        ------
        ParameterError
            An unknown field name, or a value out of range.

        Examples
        --------
        >>> scenarios.paper_main.replace(duration=10.0).n_steps
        1000
        """
        unknown = sorted(set(changes) - set(self.__dataclass_fields__))
        if unknown:
            raise _core.ParameterError(f"{', '.join(unknown)}: unknown Scenario field; expected one of {sorted(self.__dataclass_fields__)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> Dict[str, Any]:
        """The core's JSON layout (without ``sources``)."""

        def number(name: str) -> Any:
            x = float(getattr(self, name))
            if not math.isfinite(x):
                raise _core.ParameterError(f"{name}: must be finite, got {x}")
            return x

        return {
            "name": self.name,
            "reference": self.reference.to_dict(),
            "Ts": number("Ts"),
            "duration": number("duration"),
            "initial_state": None if self.initial_state is None else list(self.initial_state),
            "torque_noise_sigma": number("torque_noise_sigma"),
            "sensor_noise_q": number("sensor_noise_q"),
            "sensor_noise_dq": number("sensor_noise_dq"),
            "constant_disturbance": None if self.constant_disturbance is None else list(self.constant_disturbance),
            "sinusoidal_disturbances": [dataclasses.asdict(d) for d in self.sinusoidal_disturbances],
            "step_disturbances": [dataclasses.asdict(d) for d in self.step_disturbances],
            "friction_viscous": None if self.friction_viscous is None else list(self.friction_viscous),
            "friction_coulomb": None if self.friction_coulomb is None else list(self.friction_coulomb),
            "plant_scale": dict(self.plant_scale),
            "settling_time": number("settling_time"),
            "substeps": int(self.substeps),
            "divergence_bound": number("divergence_bound"),
            **({} if self.true_plant is None else {"true_plant": json.loads(self.true_plant)}),
            **({} if self.plant_change is None else {"plant_change": {"time": float(self.plant_change[0]), "plant": json.loads(self.plant_change[1])}}),
        }

    def to_json(self) -> str:
        d = self.to_dict()
        try:
            return json.dumps(d, allow_nan=False)
        except ValueError as err:
            raise _core.ParameterError(f"scenario: {err}") from None

    @classmethod
    def from_json(cls, text: str) -> "Scenario":
        """The inverse of ``to_json``. Malformed text is a ``ParameterError``."""
        check.string("text", text)
        try:
            d = json.loads(text)
        except ValueError as err:
            raise _core.ParameterError(f"scenario: not valid JSON ({err})") from None
        except RecursionError:
            raise _core.ParameterError("scenario: not valid JSON (nested too deeply)") from None
        try:
            if not isinstance(d, dict) or not isinstance(d.get("reference"), dict):
                raise _core.ParameterError("scenario: expected a JSON object with a 'reference' object")
            ref = d.pop("reference")
            kind = ref.get("kind", "sinusoids")
            extra = sorted(set(ref) - _REFERENCE_KEYS.get(kind, set(ref)))
            if extra:
                raise _core.ParameterError(f"reference: unknown key(s) {', '.join(map(repr, extra))}; expected {sorted(_REFERENCE_KEYS[kind])}")
            if kind == "sinusoids":
                for joint in check.not_text_sequence("reference.terms", ref["terms"]):
                    for t in check.not_text_sequence("reference.terms", joint):
                        extra = sorted(set(t) - _TERM_KEYS) if isinstance(t, dict) else []
                        if extra:
                            raise _core.ParameterError(f"reference.terms: unknown key(s) {', '.join(map(repr, extra))}; expected {sorted(_TERM_KEYS)}")
            if kind == "sampled":
                reference: Reference = Sampled(ref["q"], ref["dq"])
            elif kind == "via_points":
                reference = ViaPoints(ref["q"], ref["t"])
            elif kind == "sinusoids":
                terms = check.not_text_sequence("reference.terms", ref["terms"])
                reference = Sinusoids(
                    [[(t["amplitude"], t["omega"], t.get("phase", 0.0)) for t in joint] for joint in terms],
                    ref.get("offset", ()),
                )
            else:
                raise _core.ParameterError(f"reference.kind: expected 'sinusoids', 'sampled' or 'via_points', got {kind!r}")
            if isinstance(d.get("true_plant"), dict):
                d["true_plant"] = json.dumps(d["true_plant"])
            if isinstance(d.get("plant_change"), dict):
                change = d["plant_change"]
                extra = sorted(set(change) - {"time", "plant"})
                if extra:
                    raise _core.ParameterError(f"plant_change: unknown key(s) {', '.join(map(repr, extra))}; expected ['plant', 'time']")
                d["plant_change"] = (change["time"], json.dumps(change["plant"]))
            unknown = sorted(set(d) - set(cls.__dataclass_fields__))
            if unknown:
                raise _core.ParameterError(f"{', '.join(unknown)}: unknown Scenario field")
            d["sinusoidal_disturbances"] = tuple(check.not_text_sequence("sinusoidal_disturbances", d.get("sinusoidal_disturbances", [])))
            d["step_disturbances"] = tuple(check.not_text_sequence("step_disturbances", d.get("step_disturbances", [])))
            plant_scale = d.get("plant_scale", {})
            d["plant_scale"] = tuple(sorted(plant_scale.items())) if isinstance(plant_scale, dict) else plant_scale
            return cls(reference=reference, **d)
        except (KeyError, TypeError, AttributeError) as err:
            raise _core.ParameterError(f"scenario: malformed ({type(err).__name__}: {err})") from None

    def times(self) -> np.ndarray:
        """``t = k Ts`` for ``k = 0..n_steps``, shape ``(n_steps + 1,)`` (s)."""
        return np.arange(self.n_steps + 1) * self.Ts

    def reference_samples(self) -> Tuple[np.ndarray, np.ndarray]:
        """``(q_r, q_r')`` at every step ``k = 0..n_steps``, shape (n_steps + 1, n), exactly as the
        core computes them."""
        q, dq = _core.reference_samples(self.to_json())
        return q, dq


