"""The compiled core, ``ditsmpc._core`` (Rust, through pyo3): plants, the controller, ``zoh``
and the registries. Its public names are re-exported by ``ditsmpc``.

This stub is the API reference's source for the compiled names (the documentation site reads
its docstrings) and is checked against the binary by ``python -m mypy.stubtest ditsmpc._core``.
Units are SI: rad, rad/s, N m, s. Vectors are flat float64 arrays; a rigid arm's state is
``s = [q, q']`` of shape ``(n_states,) = (2 n_joints,)``.
"""

from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Union, final

import numpy as np
from typing_extensions import disjoint_base
import numpy.typing as npt

__all__ = [
    "_check_array",
    "_check_boolean",
    "_check_integer",
    "_check_real",
    "_check_string",
    "_constrained_qp",
    "_lane_math",
    "_lane_path",
    "_lane_width",
    "_plant_from_json",
    "Arm2",
    "Controller",
    "FlexibleJointArm",
    "HydraulicArm",
    "ESTIMATORS",
    "NOMINAL_SEQUENCES",
    "SerialArm",
    "MASTER_SEED",
    "MAX_THREADS",
    "METHODS",
    "METRICS",
    "Pendulums",
    "Plant",
    "ModelError",
    "ParameterError",
    "ShapeError",
    "__version__",
    "default_config",
    "metrics",
    "monte_carlo",
    "plant_from_json",
    "preset_config",
    "reference_samples",
    "scenario_defaults",
    "simulate",
    "validate_scenario",
    "check_batch_work",
    "MAX_WORK",
    "MAX_BATCH_WORK",
    "STRUCTURED_ZOH_RANGE",
    "zoh",
]
__version__: str
"""The package version (the crate's, from ``Cargo.toml``)."""
MASTER_SEED: int
"""The master seed of the noise streams: seed ``k`` of a batch draws from the stream
``(MASTER_SEED, k)``, so ``monte_carlo``'s row ``k`` equals ``simulate(..., seed=k)``."""
METHODS: Dict[str, Tuple[str, ...]]
"""The registered control laws: law name -> the tuple of the keywords it reads, the paper's
three first (``"ditsmc"``, ``"aditsmc"``, ``"ditsmpc"``), then ``"ctc"``.

Examples
--------
>>> list(ditsmpc.METHODS)
['ditsmc', 'aditsmc', 'ditsmpc', 'ctc']
>>> ditsmpc.METHODS["ctc"]
('Ts', 'tau_max', 'dtau_max', 'kd', 'kp')
"""
METRICS: Dict[str, str]
"""The metrics of a run, name -> unit, in the core's order (``mse`` and ``iafv`` as the paper
defines them, ``max_abs_error`` after the settling time, ``rms_torque``, ``chattering``).

Examples
--------
>>> ditsmpc.METRICS
{'mse': 'rad^2', 'iafv': 'N m', 'max_abs_error': 'rad', 'rms_torque': 'N m', 'chattering': '1'}
"""
ESTIMATORS: Tuple[str, ...]
"""The registered disturbance estimators (``Controller(..., estimator=...)``): ``"delay"`` is
the one-step delay estimate of eq. 15; ``"ndob"``, ``"eso"`` and ``"kalman"`` are the observers
of the one-period residual, ``"kalman_state"`` the Kalman filter of the plant's state augmented
with a disturbance torque (it also filters the state the law uses), docs/OBSERVERS.md.

Examples
--------
>>> ditsmpc.ESTIMATORS
('delay', 'ndob', 'eso', 'kalman', 'kalman_state')
"""
MAX_THREADS: int
"""The largest ``n_threads`` of a batch (rows never depend on the thread count)."""
MAX_WORK: float
"""The work budget of one run, in work units (steps x substeps x (reference terms +
disturbances + 1)); a scenario beyond it is refused with ``ParameterError``."""
MAX_BATCH_WORK: float
"""The work budget of one batch: seeds x the run's work."""
STRUCTURED_ZOH_RANGE: float
"""The largest ``||Al Ts||_1`` on which a rigid arm's zero-order hold takes the structured
route (Taylor blocks with scaling and squaring); beyond it, the general exponential."""
NOMINAL_SEQUENCES: Tuple[str, ...]
"""The values of DITSMPC's ``nominal`` keyword (the constrained QP's nominal ``u_eq``
sequence, docs/CONSTRAINTS.md), in the core's order.

Examples
--------
>>> from ditsmpc import _core
>>> _core.NOMINAL_SEQUENCES
('frozen', 'rolled')
"""

_ArrayLike = npt.ArrayLike
_Array = npt.NDArray[np.float64]

class ParameterError(ValueError):
    """A value the package cannot use: out of range, not finite, or of the wrong type (a
    string, ``None``, a bool or a complex number where a real number is expected, a float
    where an integer is). The message starts with the argument's name.

    Examples
    --------
    >>> try:
    ...     Controller.stable("ditsmpc", Ts=-1.0)
    ... except ditsmpc.ParameterError as err:
    ...     print(err)
    Ts: must be finite and > 0, got -1
    """

class ShapeError(ValueError):
    """A vector or matrix of the wrong length or shape (never flattened or broadcast). The
    message starts with the argument's name.

    Examples
    --------
    >>> try:
    ...     Arm2().mass_matrix([0.0, 0.0, 0.0])
    ... except ditsmpc.ShapeError as err:
    ...     print(err)
    q: expected shape (2,), got [3]
    """

class ModelError(ValueError):
    """A linear model the laws cannot use: ``C B`` singular or with a condition number above
    ``max_condition`` (the message gives it), or gains or zero dynamics that overflow.

    Examples
    --------
    >>> try:
    ...     Controller.from_model(np.eye(4), np.zeros((4, 2)), "ditsmc")
    ... except ditsmpc.ModelError as err:
    ...     print(str(err).split(":")[0])
    CB
    """

@disjoint_base
class Plant:
    """A plant: ``n_joints`` joints (one torque each), a state of ``n_states`` entries (for a
    rigid arm ``s = [q, q']``, ``n_states = 2 n_joints``). The base class of ``Arm2``,
    ``Pendulums`` and ``SerialArm``: every method below works on each of them.

    Plants are immutable, compare equal when their parameters are equal, pickle, and
    round-trip through ``to_json``/``from_json``.

    Examples
    --------
    >>> arm = Arm2()
    >>> arm.n_joints, arm.n_states, arm.kind
    (2, 4, 'arm2')
    >>> Plant.from_json(arm.to_json()) == arm
    True
    """
    @property
    def n_joints(self) -> int:
        """Number of joints, and of torques."""
    @property
    def n_states(self) -> int:
        """Length of the state vector ``s``."""
    @property
    def kind(self) -> str:
        """The plant's kind in JSON documents: ``"arm2"``, ``"pendulums"`` or ``"serial"``."""
    def mass_matrix(self, q: _ArrayLike) -> _Array:
        """The mass matrix ``M(q)``.

        Parameters
        ----------
        q
            Link positions, shape ``(n_joints,)`` (rad).

        Returns
        -------
        numpy.ndarray
            ``M(q)``, shape ``(n_joints, n_joints)`` (kg m^2), symmetric positive definite.

        Raises
        ------
        ShapeError
            ``q`` of another length.
        ParameterError
            ``q`` not finite, or not an array of numbers.

        Examples
        --------
        >>> Arm2().mass_matrix([0.0, 0.0]).round(2)
        array([[39.81, 17.73],
               [17.73,  8.98]])
        """
    def coriolis(self, q: _ArrayLike, dq: _ArrayLike) -> _Array:
        """The Coriolis and centrifugal matrix ``C(q, q')`` (the term ``C q'`` of the dynamics).

        Parameters
        ----------
        q, dq
            Link positions (rad) and velocities (rad/s), each shape ``(n_joints,)``.

        Returns
        -------
        numpy.ndarray
            ``C(q, q')``, shape ``(n_joints, n_joints)`` (kg m^2/s).

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, or not finite.

        Examples
        --------
        >>> Arm2().coriolis([0.0, 0.5], [0.1, 0.2]).round(4)      # q02 sin(q2) = 4.1949
        array([[-0.839 , -1.2585],
               [ 0.4195,  0.    ]])
        """
    def gravity(self, q: _ArrayLike) -> _Array:
        """The gravity torque ``G(q)``.

        Parameters
        ----------
        q
            Link positions, shape ``(n_joints,)`` (rad).

        Returns
        -------
        numpy.ndarray
            ``G(q)``, shape ``(n_joints,)`` (N m).

        Raises
        ------
        ShapeError, ParameterError
            ``q`` of another length, or not finite.

        Examples
        --------
        >>> Arm2().gravity([0.0, 0.0]).round(3)
        array([232.75,  85.75])
        """
    def dynamics(self, s: _ArrayLike, tau: _ArrayLike) -> _Array:
        """The state derivative ``s' = f(s, tau)`` (for a rigid arm
        ``[q', M^-1 (tau - C q' - G)]``).

        Parameters
        ----------
        s
            State, shape ``(n_states,)``.
        tau
            Torque, shape ``(n_joints,)`` (N m).

        Returns
        -------
        numpy.ndarray
            ``s'``, shape ``(n_states,)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, not finite, or a result that would overflow.

        Examples
        --------
        >>> arm = Arm2()
        >>> s, tau = arm.equilibrium([0.3, -0.2])
        >>> bool(np.abs(arm.dynamics(s, tau)).max() < 1e-12)
        True
        """
    def energy(self, s: _ArrayLike) -> float:
        """Total (kinetic plus potential) energy at ``s`` (J).

        Parameters
        ----------
        s
            State, shape ``(n_states,)``.

        Raises
        ------
        ShapeError, ParameterError
            ``s`` of another length, or not finite.

        Examples
        --------
        >>> arm = Arm2()
        >>> s0 = np.array([0.1, 0.2, 0.5, -0.3])
        >>> s1 = arm.step(s0, [0.0, 0.0], 0.01, substeps=10)   # no torque: energy is kept
        >>> abs(arm.energy(s1) - arm.energy(s0)) < 1e-9
        True
        """
    def jacobians(self, s: _ArrayLike, tau: _ArrayLike) -> Tuple[_Array, _Array]:
        """The Jacobians of ``f`` at any point ``(s, tau)``: ``Al = df/ds``, ``Bl = df/dtau``
        (analytic for ``Arm2``; for ``SerialArm`` the analytic derivatives of the recursive
        Newton-Euler algorithm).

        Parameters
        ----------
        s
            State, shape ``(n_states,)``.
        tau
            Torque, shape ``(n_joints,)`` (N m).

        Returns
        -------
        tuple of numpy.ndarray
            ``(Al, Bl)`` of shapes ``(n_states, n_states)`` and ``(n_states, n_joints)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, or not finite.

        Examples
        --------
        >>> Al, Bl = Arm2().jacobians([0.0, 0.0, 0.0, 0.0], [0.0, 0.0])
        >>> Al.shape, Bl.shape
        ((4, 4), (4, 2))
        """
    def linearize(self, q0: _ArrayLike) -> Tuple[_Array, _Array]:
        """``(Al, Bl)`` at the equilibrium of link position ``q0`` (for a rigid arm
        ``(q0, 0, G(q0))``): ``jacobians(*equilibrium(q0))``, the continuous model of eqs. 3-5.

        Parameters
        ----------
        q0
            Link positions, shape ``(n_joints,)`` (rad).

        Returns
        -------
        tuple of numpy.ndarray
            ``(Al, Bl)`` of shapes ``(n_states, n_states)`` and ``(n_states, n_joints)``.

        Raises
        ------
        ShapeError, ParameterError
            ``q0`` of another length, or not finite.

        Examples
        --------
        >>> arm = Arm2()
        >>> Al, Bl = arm.linearize([0.3, -0.2])
        >>> bool(np.array_equal(Al, arm.jacobians(*arm.equilibrium([0.3, -0.2]))[0]))
        True
        """
    def equilibrium(self, q: _ArrayLike) -> Tuple[_Array, _Array]:
        """The equilibrium state at link position ``q`` and the torque that holds it.

        Parameters
        ----------
        q
            Link positions, shape ``(n_joints,)`` (rad).

        Returns
        -------
        tuple of numpy.ndarray
            ``(s, tau)``: the state ``(n_states,)`` (for a rigid arm ``[q, 0]``) and the
            holding torque ``(n_joints,)`` (for a rigid arm ``G(q)``, N m).

        Raises
        ------
        ShapeError, ParameterError
            ``q`` of another length, or not finite.

        Examples
        --------
        >>> s, tau = Arm2().equilibrium([0.0, 0.0])
        >>> s, tau.round(2)
        (array([0., 0., 0., 0.]), array([232.75,  85.75]))
        """
    def step(self, s: _ArrayLike, tau: _ArrayLike, dt: float, substeps: int = 1) -> _Array:
        """The state after ``dt`` seconds of classical RK4 in ``substeps`` equal steps, the
        torque held (a zero-order hold, as in the closed loop).

        Parameters
        ----------
        s
            State, shape ``(n_states,)``.
        tau
            Torque held over ``dt``, shape ``(n_joints,)`` (N m).
        dt
            Duration (s), finite and > 0.
        substeps
            RK4 steps in ``dt``, an integer in ``[1, 1e6]``.

        Returns
        -------
        numpy.ndarray
            The state at ``t + dt``, shape ``(n_states,)``.

        Raises
        ------
        ShapeError
            ``s`` or ``tau`` of another length.
        ParameterError
            ``dt`` not > 0, ``substeps`` out of range or not an integer, or a result that is
            not finite.

        Examples
        --------
        >>> arm = Arm2()
        >>> s, tau = arm.equilibrium([0.3, -0.2])
        >>> bool(np.allclose(arm.step(s, tau, 0.01), s, atol=1e-12))    # it stays there
        True
        """
    def discretize(self, s: _ArrayLike, tau: _ArrayLike, ts: float) -> Tuple[_Array, _Array]:
        """The discrete model ``(A, B)``: the zero-order hold over ``ts`` (eq. 6) of the
        linearization at ``(s, tau)``.

        Parameters
        ----------
        s
            State, shape ``(n_states,)``.
        tau
            Torque, shape ``(n_joints,)`` (N m).
        ts
            Sample period (s), finite and > 0.

        Returns
        -------
        tuple of numpy.ndarray
            ``(A, B)`` of shapes ``(n_states, n_states)`` and ``(n_states, n_joints)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, not finite, or ``ts`` not > 0.

        Examples
        --------
        >>> arm = Arm2()
        >>> s, tau = arm.equilibrium([0.3, -0.2])
        >>> A, B = arm.discretize(s, tau, 0.01)
        >>> Ad, Bd = ditsmpc.zoh(*arm.jacobians(s, tau), 0.01)
        >>> bool(np.allclose(A, Ad, rtol=0, atol=1e-14) and np.allclose(B, Bd, rtol=0, atol=1e-14))
        True
        """
    def to_control(self, s: _ArrayLike, tau: _ArrayLike, Ts: float) -> Any:
        """``discretize(s, tau, Ts)`` as a python-control discrete ``StateSpace``
        ``(A, B, I, 0, dt=Ts)`` whose outputs are the full state (needs ``pip install control``).

        Parameters
        ----------
        s
            State of the linearization point, shape ``(n_states,)``.
        tau
            Torque of the linearization point, shape ``(n_joints,)`` (N m).
        Ts
            Sample period (s), finite and > 0.

        Returns
        -------
        control.StateSpace
            ``n_states`` states, ``n_joints`` inputs (``tau1``, ...), ``n_states`` outputs.

        Raises
        ------
        ImportError
            python-control is not installed.
        ShapeError, ParameterError
            As ``discretize``.

        Examples
        --------
        >>> arm = Arm2()
        >>> s, tau = arm.equilibrium([0.3, -0.2])
        >>> sys_d = arm.to_control(s, tau, 0.01)
        >>> sys_d.dt, sys_d.nstates, sys_d.ninputs
        (0.01, 4, 2)
        """
    def to_json(self) -> str:
        """The plant's kind, joint count and parameters as JSON (``Plant.from_json`` reads it).

        Examples
        --------
        >>> Pendulums(2).to_json()
        '{"coupling":0.5,"gravity_torque":9.8,"inertia":2.0,"kind":"pendulums","n_joints":2}'
        """
    @staticmethod
    def from_json(text: str) -> Plant:
        """A plant of the right class from ``to_json``'s document.

        Raises
        ------
        ParameterError
            Not JSON, an unknown kind or key, or a value out of range.

        Examples
        --------
        >>> Plant.from_json(Arm2(q01=9.5).to_json())
        Arm2(g=9.8, g1=15.0, g2=8.75, q01=9.5, q02=8.75, v=13.33)
        """
    def __reduce__(self) -> Any: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class Arm2(Plant):
    """The two-link arm of the paper (eqs. 83-85), ``M(q) q'' + C(q, q') q' + G(q) = tau + d``,
    state ``s = [q1, q2, q1', q2']`` (rad, rad/s), torque (N m).

    ``M = [[v + q01 + 2 q02 cos q2, q01 + q02 cos q2], [q01 + q02 cos q2, q01]]`` and
    ``G = [g1 g cos q1 + g2 g cos(q1 + q2), g2 g cos(q1 + q2)]`` (the factor 2 in ``M11`` and
    the ``g`` in ``G`` are readings of the paper's text, docs/PRESETS.md).

    Parameters
    ----------
    v, q01, q02 : float, optional
        Inertia parameters (kg m^2); defaults 13.33, 8.98, 8.75 (Section 5).
    g : float, optional
        Gravity (m/s^2); default 9.8.
    g1, g2 : float, optional
        Gravity parameters (kg m); defaults 15.0, 8.75.

    Raises
    ------
    ParameterError
        A parameter not finite or not > 0, or one that makes ``M`` indefinite.

    Examples
    --------
    >>> Arm2()
    Arm2(g=9.8, g1=15.0, g2=8.75, q01=8.98, q02=8.75, v=13.33)
    >>> Arm2(q01=8.98 * 1.2).q01    # 20 % more inertia
    10.776
    """
    def __new__(
        cls,
        v: Optional[float] = None,
        q01: Optional[float] = None,
        q02: Optional[float] = None,
        g: Optional[float] = None,
        g1: Optional[float] = None,
        g2: Optional[float] = None,
    ) -> Arm2: ...
    @property
    def v(self) -> float:
        """Inertia parameter ``v`` (kg m^2)."""
    @property
    def q01(self) -> float:
        """Inertia parameter ``q01`` (kg m^2)."""
    @property
    def q02(self) -> float:
        """Inertia parameter ``q02`` (kg m^2)."""
    @property
    def g(self) -> float:
        """Gravity (m/s^2)."""
    @property
    def g1(self) -> float:
        """Gravity parameter ``g1`` (kg m)."""
    @property
    def g2(self) -> float:
        """Gravity parameter ``g2`` (kg m)."""
    def rnea(self, q: Any, dq: Any, ddq: Any) -> npt.NDArray[np.float64]:
        """Inverse dynamics ``M q'' + C q' + G``, shape ``(2,)`` (N m), as ``SerialArm.rnea``.

        Parameters
        ----------
        q, dq, ddq
            Positions, velocities, accelerations, each shape ``(2,)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, an entry not finite, or a result that is not.

        Examples
        --------
        >>> arm = Arm2()
        >>> bool(np.allclose(arm.rnea([0.1, 0.2], [0.0, 0.0], [0.0, 0.0]), arm.gravity([0.1, 0.2])))
        True
        """
    def aba(self, q: Any, dq: Any, tau: Any) -> npt.NDArray[np.float64]:
        """Forward dynamics: the accelerations ``q''``, shape ``(2,)``, for the torques ``tau``
        (eq. 1), as ``SerialArm.aba``.

        Parameters
        ----------
        q, dq, tau
            Positions, velocities, torques, each shape ``(2,)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, an entry not finite, or a result that is not.

        Examples
        --------
        >>> arm = Arm2()
        >>> bool(np.allclose(arm.aba([0.1, 0.2], [0.0, 0.0], arm.gravity([0.1, 0.2])), 0.0, atol=1e-12))
        True
        """

@final
class Pendulums(Plant):
    """``n_joints`` coupled pendulums: ``M = (inertia - coupling) I + coupling 1 1^T``,
    ``C = 0``, ``G_i = gravity_torque cos q_i``; the smallest plant for any joint count.

    Parameters
    ----------
    n_joints : int
        Number of pendulums, 1 to 7.
    inertia : float, optional
        Diagonal of ``M`` (kg m^2); default 2.0.
    coupling : float, optional
        Off-diagonal of ``M`` (kg m^2); default 0.5, with ``M`` positive definite.
    gravity_torque : float, optional
        Amplitude of ``G_i`` (N m); default 9.8.

    Raises
    ------
    ParameterError
        ``n_joints`` out of range, or parameters that are not finite or make ``M`` indefinite.

    Examples
    --------
    >>> p = Pendulums(3)
    >>> p.n_states, p.mass_matrix([0.0, 0.0, 0.0])[0]
    (6, array([2. , 0.5, 0.5]))
    """
    def __new__(
        cls,
        n_joints: int,
        inertia: Optional[float] = None,
        coupling: Optional[float] = None,
        gravity_torque: Optional[float] = None,
    ) -> Pendulums: ...

@final
class FlexibleJointArm(Plant):
    """Spong's flexible-joint arm on a rigid arm: each link is driven by a motor of reflected
    inertia ``B`` through a spring ``K`` and a damper ``D``,

    ``M(q) q'' + C(q, q') q' + G(q) = K (theta - q) + D (theta' - q')``,
    ``B theta'' + K (theta - q) + D (theta' - q') = tau - K_v (theta' - q')``

    (M. W. Spong, ASME J. Dyn. Syst. Meas. Control 109, 1987). State
    ``s = [q, theta, q', theta']`` (``4 n_joints`` entries, rad and rad/s); input the motor
    torque (N m). The equilibrium at link position ``q`` is ``theta = q + K^-1 G(q)`` with
    ``tau = G(q)``; ``energy`` counts links, rotors and springs. ``step`` takes at least the RK4
    substeps that keep ``|lambda| h <= 0.2`` for the fastest joint mode and raises
    ``ParameterError`` (named ``Ts``) for a ``dt`` that needs more than 100000; a run refuses
    such a ``Ts`` the same way. docs/COMPLIANCE.md compares the designs on it.

    Parameters
    ----------
    rigid : Arm2 or Pendulums, optional
        The rigid links: ``Arm2`` (default) or a one-joint ``Pendulums`` (the two compiled in).
    stiffness : float or array_like, optional
        ``K`` per joint (N m/rad), > 0; default 1e4 (an assumption of harmonic-drive order).
    damping : float or array_like, optional
        ``D`` per joint (N m s/rad), >= 0; default 1.0 (assumption: lightly damped).
    rotor_inertia : float or array_like, optional
        ``B`` per joint (kg m^2), > 0; default 0.5 (assumption: 1e-4 kg m^2 rotor, 1:70 gear).
    deflection_damping : float or array_like, optional
        ``K_v`` (N m s/rad), >= 0, the composite design's damping of the deflection rate
        (design (d)); default 0.
    model : str, optional
        The linearization a ``Controller`` on this plant uses: ``"full"`` (default, the
        ``4 n_joints`` model; designs (b), (c)) or ``"rigid"`` (the rigid arm with ``M + B``:
        the laws designed on the rigid model, designs (a), (d)). The plant itself always
        integrates the full model.

    Raises
    ------
    ParameterError
        A non-positive stiffness or rotor inertia, a negative damping (named), an unknown
        ``model``, or a rigid arm that is not compiled in.

    Examples
    --------
    >>> p = FlexibleJointArm(Pendulums(1, inertia=10.0, coupling=0.0, gravity_torque=9.8),
    ...                      stiffness=100.0, rotor_inertia=1.0)
    >>> s, tau = p.equilibrium([0.0])
    >>> s, tau
    (array([0.   , 0.098, 0.   , 0.   ]), array([9.8]))
    """
    def __new__(
        cls,
        rigid: Optional[Plant] = None,
        stiffness: Optional[Union[float, _ArrayLike]] = None,
        damping: Optional[Union[float, _ArrayLike]] = None,
        rotor_inertia: Optional[Union[float, _ArrayLike]] = None,
        deflection_damping: Optional[Union[float, _ArrayLike]] = None,
        model: Optional[str] = None,
    ) -> FlexibleJointArm: ...
    @property
    def rigid(self) -> Plant:
        """The rigid links (a new object)."""
    @property
    def stiffness(self) -> _Array:
        """``K`` per joint (N m/rad)."""
    @property
    def damping(self) -> _Array:
        """``D`` per joint (N m s/rad)."""
    @property
    def rotor_inertia(self) -> _Array:
        """``B`` per joint (kg m^2)."""
    @property
    def deflection_damping(self) -> _Array:
        """``K_v`` per joint (N m s/rad)."""
    @property
    def model(self) -> str:
        """``"full"`` or ``"rigid"``: the linearization a controller uses."""

@final
class HydraulicArm(Plant):
    """A valve-controlled rotary hydraulic actuator on each joint of a rigid arm: Merritt's
    third-order model (H. E. Merritt, *Hydraulic Control Systems*, Wiley 1967, sections 3.2 and
    5.2),

    ``Q_L = C_d w x_v sqrt((P_s - sign(x_v) P_L) / rho)`` (critically lapped four-way valve),
    ``(V_t / (4 beta_e)) P_L' = Q_L - C_tl P_L - D_m q'``,
    ``M(q) q'' + C(q, q') q' + G(q) = D_m P_L - B_v q'``.

    The spool dynamics are ignored (a servo valve is far faster than the load); the input is the
    valve command ``u = x_v / x_max``, saturated at ``|u| <= 1`` by the plant (the spool's
    travel: a physical limit, not an error). State ``s = [q, q', p]`` (``3 n_joints`` entries:
    rad, rad/s and the load pressure ``p = P_L / 1e6`` in MPa). The model holds for both
    chamber pressures in ``[0, P_s]``, i.e. ``|P_L| <= P_s``: the flow law's root is taken of
    ``max(0, P_s - sign(x_v) P_L)`` (never negative); a ``step`` that ends outside the range
    raises ``ModelError``, and a closed-loop run ends with ``success = False`` and a message.
    ``jacobians`` is analytic; at the flow law's kink (``x_v = 0``, ``P_L != 0``) it takes the
    mean of the two one-sided flow gains. ``step`` takes at least the RK4 substeps that keep
    ``|lambda| h <= 0.2`` for a bound of the fastest mode (the hydraulic natural frequency
    ``sqrt(4 beta_e D_m^2 / (V_t J))`` plus the pressure mode's rate). docs/COMPLIANCE.md
    compares the designs on it.

    Parameters
    ----------
    rigid : Arm2 or Pendulums, optional
        The rigid links: ``Arm2`` or a one-joint ``Pendulums`` (the two compiled in; default
        ``Pendulums(1)``).
    displacement : float or array_like, optional
        ``D_m`` (m^3/rad), > 0; default 1e-5 (assumption: 100 N m at 10 MPa).
    total_volume : float or array_like, optional
        ``V_t``, both chambers and lines (m^3), > 0; default 1e-4 (assumption).
    bulk_modulus : float or array_like, optional
        Effective ``beta_e`` (Pa), > 0; default 7e8 (Merritt's design value, 1e5 psi).
    leakage : float or array_like, optional
        ``C_tl`` (m^3/(s Pa)), >= 0; default 1e-13 (assumption).
    supply_pressure : float or array_like, optional
        ``P_s`` (Pa), > 0; default 1e7 (assumption: 100 bar).
    discharge_coefficient : float or array_like, optional
        ``C_d``, > 0; default 0.61 (Merritt's sharp-edged orifice).
    area_gradient : float or array_like, optional
        ``w`` (m), > 0; default 6e-4 (assumption).
    spool_travel : float or array_like, optional
        ``x_max`` (m), > 0; default 5e-4 (assumption; no-load flow 1.2 l/min).
    density : float or array_like, optional
        ``rho`` (kg/m^3), > 0; default 870 (mineral oil).
    friction : float or array_like, optional
        Viscous ``B_v`` on the link (N m s/rad), >= 0; default 0.
    pressure_loop : float or array_like, optional
        Bandwidth ``omega_p`` (1/s), >= 0, of an inner pressure loop (design (d)): when > 0 the
        input is a torque command ``tau`` and the valve command is the flow-law inversion of
        ``Q* = D_m q' + C_tl P_L + (V_t / (4 beta_e)) omega_p (tau / D_m - P_L)``, saturated at
        the travel, so that unsaturated ``P_L' = omega_p (tau / D_m - P_L)`` (idealised as
        continuous). Default 0: no loop, the input is the valve command.
    model : str, optional
        The linearization a ``Controller`` on this plant uses: ``"full"`` (default, the
        ``3 n_joints`` model) or ``"rigid"`` (the rigid arm driven by the torque command;
        needs ``pressure_loop > 0``). The plant itself always integrates the full model.

    Raises
    ------
    ParameterError
        A non-positive displacement, volume, bulk modulus, supply pressure or valve parameter,
        a negative leakage, friction or loop bandwidth (named), an unknown ``model``,
        ``model="rigid"`` without a pressure loop, or a rigid arm that is not compiled in.

    Examples
    --------
    >>> p = HydraulicArm(leakage=0.0)
    >>> s, u = p.equilibrium([0.0])
    >>> s, u
    (array([0.  , 0.  , 0.98]), array([0.]))
    """
    def __new__(
        cls,
        rigid: Optional[Plant] = None,
        displacement: Optional[Union[float, _ArrayLike]] = None,
        total_volume: Optional[Union[float, _ArrayLike]] = None,
        bulk_modulus: Optional[Union[float, _ArrayLike]] = None,
        leakage: Optional[Union[float, _ArrayLike]] = None,
        supply_pressure: Optional[Union[float, _ArrayLike]] = None,
        discharge_coefficient: Optional[Union[float, _ArrayLike]] = None,
        area_gradient: Optional[Union[float, _ArrayLike]] = None,
        spool_travel: Optional[Union[float, _ArrayLike]] = None,
        density: Optional[Union[float, _ArrayLike]] = None,
        friction: Optional[Union[float, _ArrayLike]] = None,
        pressure_loop: Optional[Union[float, _ArrayLike]] = None,
        model: Optional[str] = None,
    ) -> HydraulicArm: ...
    @property
    def rigid(self) -> Plant:
        """The rigid links (a new object)."""
    @property
    def displacement(self) -> _Array:
        """``D_m`` per joint (m^3/rad)."""
    @property
    def total_volume(self) -> _Array:
        """``V_t`` per joint (m^3)."""
    @property
    def bulk_modulus(self) -> _Array:
        """``beta_e`` per joint (Pa)."""
    @property
    def leakage(self) -> _Array:
        """``C_tl`` per joint (m^3/(s Pa))."""
    @property
    def supply_pressure(self) -> _Array:
        """``P_s`` per joint (Pa)."""
    @property
    def discharge_coefficient(self) -> _Array:
        """``C_d`` per joint."""
    @property
    def area_gradient(self) -> _Array:
        """``w`` per joint (m)."""
    @property
    def spool_travel(self) -> _Array:
        """``x_max`` per joint (m)."""
    @property
    def density(self) -> _Array:
        """``rho`` per joint (kg/m^3)."""
    @property
    def friction(self) -> _Array:
        """``B_v`` per joint (N m s/rad)."""
    @property
    def pressure_loop(self) -> _Array:
        """``omega_p`` per joint (1/s); 0: no inner loop."""
    @property
    def model(self) -> str:
        """``"full"`` or ``"rigid"``: the linearization a controller uses."""

@final
class Controller:
    """One of the registered control laws (``ditsmpc.METHODS``) with its own memory, for any
    plant: the paper's DITSMPC (eqs. 54-76), DITSMC (eqs. 16-17), ADITSMC (eqs. 18-19), or the
    computed-torque baseline ``"ctc"``.

    ``Controller(method, plant, **keywords)`` takes the paper preset's value for every keyword
    not given; ``Controller.stable`` and ``Controller.paper`` are the two presets. A keyword
    the chosen law does not read is refused by name (``METHODS[method]`` lists those it
    reads); docs/PRESETS.md gives every keyword's source.

    Parameters
    ----------
    method : str
        ``"ditsmc"``, ``"aditsmc"``, ``"ditsmpc"`` or ``"ctc"``.
    plant : Plant, optional
        The controller's model of the plant; default ``Arm2()``. Every shape follows from it.

    Other Parameters
    ----------------
    model : str
        Default ``"fixed"``. Where eqs. 3-6 are linearized: ``"fixed"`` (once at ``q0``), ``"reference"`` (at each
        reference position), ``"measured"`` (at the measured state every
        ``relinearize_every`` steps). The stable preset uses ``"reference"``.
    q0 : array of shape (n_joints,)
        Default ``None``. Linearization position of ``"fixed"`` (rad); None: the first reference position seen.
    relinearize_every : int
        Default ``1``. Steps between linearizations of ``"measured"``.
    measured_torque : str
        Default ``"gravity"``. Torque of ``"measured"``'s linearization: ``"gravity"`` (``G(q)``) or ``"previous"``.
    lambda1 : float
        Default ``0.975``. Sliding gain of eq. 10 (Table 1).
    lambda2 : float
        Default ``1.247``. Integral gain of eq. 10 (Table 1).
    alpha : float
        Default ``0.7142857142857143``. Exponent of eq. 11, 15/21 (Table 1).
    Ts : float
        Default ``0.01``. Sample period (s) (Table 1).
    kappa : float
        Default ``0.0``. Lead of the output ``y = q + kappa q'`` (s); the stable preset uses 0.02 (P1).
    integral_scale : float
        Default ``1.0``. Factor on each increment of ``F`` (eq. 11) (s); the stable preset uses ``Ts`` (P2).
    tau_max : array of shape (n_joints,)
        Default ``None``. Torque limit per joint (N m) with anti-windup; None: no limit.
    dtau_max : array of shape (n_joints,)
        Default ``None``. Torque-rate limit per joint (N m per step), ``tau(-1)`` the gravity
        torque at the first measured position; without ``constrained`` the rate is clipped after
        the law (then ``tau_max``) with ``F`` frozen on clipped joints.
    d_init : array of shape (n_joints,) or "model"
        Default ``None``. The disturbance estimate ``C D(-1)`` before the first measurement
        (rad); None: zero (the paper's choice); ``"model"``: the estimate that makes the first
        torque the model's gravity torque ``G(q(0))`` at the first measured state.
    f_init : array of shape (n_joints,)
        Default ``None``. ``F(-1)`` (rad^alpha s); None: zero.
    max_condition : float
        Default ``10000000000.0``. Largest 1-norm condition number of ``C B`` accepted (``ModelError`` beyond).
    estimator : str
        Default ``"delay"``. The disturbance estimator (``ditsmpc.ESTIMATORS``): ``"delay"``
        (eq. 15), ``"ndob"``, ``"eso"``, ``"kalman"``, ``"kalman_state"`` (docs/OBSERVERS.md).
    observer_bandwidth : float
        Default ``None``. Bandwidth ``w`` of ``ndob`` and ``eso`` (rad/s); None: ``0.5 / Ts``.
        At least ``2 / Ts`` is refused (the discrete observer would be unstable).
    kalman_q : float
        Default ``1e-08``. ``kalman``'s process noise variance of the random-walk disturbance
        (output units squared per step), positive.
    kalman_r : float
        Default ``1e-08``. ``kalman``'s measurement noise variance of the one-step residual
        (output units squared), positive.
    kalman_p0 : float
        Default ``None``. ``kalman``'s initial error variance; None: the steady-state filter,
        a value: the time-varying filter from it. For ``kalman_state``: the initial variance
        of the disturbance torque ((N m)^2), the time-varying filter from it; None: with
        ``model="fixed"`` the steady-state filter, otherwise the time-varying filter from the
        first model's steady state.
    kalman_state_q : float
        Default ``1e-12``. ``kalman_state``'s process noise variance on each entry of the
        plant's state per step, positive.
    kalman_state_qd : float
        Default ``0.01``. ``kalman_state``'s variance of the disturbance torque's random walk
        per step ((N m)^2), positive.
    kalman_state_r : float
        Default ``1e-08``. ``kalman_state``'s measurement noise variance on each entry of the
        measured state (``q`` in rad^2, ``q'`` in (rad/s)^2), positive.
    output_matrix : array of shape (n_joints, n_states)
        Default ``None``. ``C`` of the output ``y = C s``; None: the link position with the lead ``kappa``.
    N : int
        Default ``10``. DITSMPC's prediction horizon (steps, eq. 66).
    Nc : int
        Default ``None``. DITSMPC's control horizon (move blocking, ``1 <= Nc <= N``); None: ``N``.
    Y : float
        Default ``4500.0``. DITSMPC's input weight (eq. 67).
    constrained : bool
        Default ``False``. DITSMPC with ``tau_max`` and ``dtau_max`` inside its predictive QP
        (docs/CONSTRAINTS.md) instead of clipping after the law.
    solver : str
        Default ``"active_set"``. The constrained QP's solver: ``"active_set"`` (shipped,
        allocation-free) or ``"clarabel"`` (the reference); needs ``constrained=True``.
    nominal : str
        Default ``"frozen"``. The nominal ``u_eq`` sequence of the constrained QP's torque and
        rate rows (``_core.NOMINAL_SEQUENCES``): ``"frozen"`` (``u_eq(t)`` at every predicted
        move) or ``"rolled"`` (eq. 16 rolled forward on the linear model with ``u_mp = 0``,
        the estimate held, the reference extrapolated with its last increment;
        docs/CONSTRAINTS.md); needs ``constrained=True``.
    beta : float
        Default ``0.04``. DITSMC's switching gain (rad, eq. 17).
    switching : str
        Default ``"constant"``. DITSMC's switching term: ``"constant"`` (eq. 17) or ``"reaching"`` (P5).
    reach_rate : float
        Default ``10.0``. DITSMC's reaching-law rate (1/s).
    reach_gain : float
        Default ``0.001``. DITSMC's reaching-law gain (rad/s).
    varsigma : float
        Default ``98.0``. ADITSMC's adaptation gain (eq. 18).
    kp : float or array of shape (n_joints,)
        Default ``100.0``. CTC's proportional gain (1/s^2).
    kd : float or array of shape (n_joints,)
        Default ``20.0``. CTC's derivative gain (1/s).

    Raises
    ------
    ParameterError
        An unknown method, a keyword the law does not read, or a value out of range, naming it.
    ShapeError
        A vector keyword of another length.
    ModelError
        A model the law cannot use (``C B`` singular or badly conditioned).
    TypeError
        A keyword that no law has (a wrong signature, as for any Python function).

    Examples
    --------
    >>> ctrl = Controller.stable("ditsmpc")
    >>> ctrl.method, ctrl.preset, ctrl.config["kappa"], ctrl.config["model"]
    ('ditsmpc', 'stable', 0.02, 'reference')
    >>> s = np.array([0.0, 1.0, 0.0, 0.0])
    >>> r = np.array([0.0, 1.0, 0.05, 0.0])
    >>> tau = ctrl.step(s, r, r + np.array([0.0005, 0.0, 0.0, 0.0]))
    >>> tau.shape, ctrl.steps
    ((2,), 1)
    """
    def __new__(cls, method: str, plant: Optional[Plant] = None, **keywords: Any) -> Controller: ...
    @staticmethod
    def paper(method: str, plant: Optional[Plant] = None, **overrides: Any) -> Controller:
        """The paper preset: Table 1 and EQUATIONS.md as transcribed (it diverges on the
        nonlinear arm: P1, P2, P4), with keyword overrides.

        Parameters
        ----------
        method
            A law of ``ditsmpc.METHODS``.
        plant
            The controller's model; default ``Arm2()``.
        **overrides
            Keywords of the law (see the class); an unknown name is a ``ParameterError``.

        Raises
        ------
        ParameterError, ShapeError, ModelError
            As the constructor.

        Examples
        --------
        >>> Controller.paper("ditsmc").config["kappa"]
        0.0
        """
    @staticmethod
    def stable(method: str, plant: Optional[Plant] = None, **overrides: Any) -> Controller:
        """The stable preset: three documented deviations from Table 1 that work on the arm
        (``model="reference"``, ``kappa=0.02``, ``integral_scale=Ts``), with overrides. The
        integral scale follows ``Ts`` unless ``integral_scale`` is given (also through
        ``replace`` and ``sweep``).

        Parameters
        ----------
        method
            A law of ``ditsmpc.METHODS``.
        plant
            The controller's model; default ``Arm2()``.
        **overrides
            Keywords of the law; an unknown name is a ``ParameterError``.

        Raises
        ------
        ParameterError, ShapeError, ModelError
            As the constructor.

        Examples
        --------
        >>> Controller.stable("ditsmpc", Ts=0.005).config["integral_scale"]
        0.005
        """
    @staticmethod
    def from_model(A: _ArrayLike, B: _ArrayLike, method: str, *, plant: Optional[Plant] = None, **overrides: Any) -> Controller:
        """A controller of the user's own discrete model ``s(t+1) = A s(t) + B u(t) + D(t)``
        (used as a fixed model), under the paper preset with overrides.

        Parameters
        ----------
        A
            Shape ``(n_states, n_states)`` of ``plant``.
        B
            Shape ``(n_states, n_joints)``.
        method
            A law with a model (not ``"ctc"``).
        plant
            The plant whose shapes ``A`` and ``B`` have; default ``Arm2()``.
        **overrides
            Keywords of the law.

        Raises
        ------
        ShapeError
            ``A`` or ``B`` of another shape.
        ModelError
            ``C B`` singular or badly conditioned.
        ParameterError
            Entries not finite, or a bad keyword.

        Examples
        --------
        >>> arm = Arm2()
        >>> A, B = arm.discretize(*arm.equilibrium([0.0, 1.0]), 0.01)
        >>> Controller.from_model(A, B, "ditsmpc", kappa=0.02).diagnostics()["condition"] > 1
        True
        """
    def replace(self, **overrides: Any) -> Controller:
        """A new controller with the same plant, preset (and its rules) and model source, and
        the given keywords changed; its memory is fresh.

        Raises
        ------
        ParameterError
            An unknown keyword or a value out of range.

        Examples
        --------
        >>> Controller.stable("ditsmpc").replace(Ts=0.005).config["integral_scale"]
        0.005
        """
    def to_json(self) -> str:
        """The configuration as JSON (plant and preset included, no memory):
        ``Controller.from_json`` and the C interface's ``ditsmpc_controller_create`` read it.

        Examples
        --------
        >>> c = Controller.stable("ditsmpc")
        >>> Controller.from_json(c.to_json()).config == c.config
        True
        """
    @staticmethod
    def from_json(text: str) -> Controller:
        """A controller from ``to_json``'s document (fresh memory).

        Raises
        ------
        ParameterError
            Not JSON, an unknown key, or a value out of range.

        Examples
        --------
        >>> Controller.from_json(Controller.stable("ctc").to_json()).method
        'ctc'
        """
    @staticmethod
    def _from_json(text: str) -> Controller: ...
    def _to_json(self) -> str: ...
    def __reduce__(self) -> Any: ...
    def __copy__(self) -> Controller: ...
    def __deepcopy__(self, _memo: Any) -> Controller: ...
    @property
    def method(self) -> str:
        """The law's name (a key of ``ditsmpc.METHODS``)."""
    @property
    def config(self) -> Dict[str, Any]:
        """Every keyword the law reads with its value (a new dict each time)."""
    @property
    def preset(self) -> str:
        """``"paper"`` or ``"stable"``: the preset whose rules the configuration follows."""
    @property
    def plant(self) -> Plant:
        """The controller's model of the plant."""
    @property
    def n_joints(self) -> int:
        """The plant's joint count (the torque's length)."""
    @property
    def n_states(self) -> int:
        """The plant's state length (the length of ``s`` in ``step``)."""
    @property
    def steps(self) -> int:
        """Steps taken since construction or ``reset``."""
    @property
    def disturbance_estimate(self) -> _Array:
        """The estimate of the lumped disturbance ``C D`` (output units, shape ``(n_joints,)``)
        the last step used; ``d_init`` (zero by default) before any step."""
    @property
    def predicted_output(self) -> Optional[_Array]:
        """The output ``C A s + C B u(t)`` the last step's model predicted for ``y(t+1)``
        without disturbance, shape ``(n_joints,)``; ``None`` before any step and for a law
        without a linear model (``ctc``)."""
    @property
    def filtered_state(self) -> Optional[_Array]:
        """The filtered state ``s(t|t)`` the last step's law used in place of the measured
        one, shape ``(n_states,)``: ``estimator="kalman_state"`` only; ``None`` for the other
        estimators and before any step."""
    def step(self, s: _ArrayLike, r: _ArrayLike, r_next: _ArrayLike) -> _Array:
        """One control step: the torque for the measured state ``s`` and the reference samples
        at ``t`` and ``t + Ts``. Updates the memory (integral ``F``, estimates, previous state
        and torque, step count) only when it succeeds.

        Parameters
        ----------
        s
            Measured state, shape ``(n_states,)``.
        r
            Reference ``[q_r, q_r']`` at ``t``, shape ``(2 n_joints,)`` (rad, rad/s).
        r_next
            Reference at ``t + Ts``, shape ``(2 n_joints,)``.

        Returns
        -------
        numpy.ndarray
            The torque, shape ``(n_joints,)`` (N m), finite.

        Raises
        ------
        ShapeError
            A vector of another length.
        ParameterError
            A vector not finite.
        ModelError
            No usable model at this point (the memory is left as it was).

        Examples
        --------
        >>> ctrl = Controller.stable("ditsmpc")
        >>> s = np.array([0.0, 1.0, 0.0, 0.0])                 # at rest on the reference
        >>> tau = ctrl.step(s, s, s)
        >>> tau.shape, ctrl.steps
        ((2,), 1)
        """
    def reset(self) -> None:
        """Clears the memory: integral, estimates, the law's memory, the step counter.

        Examples
        --------
        >>> ctrl = Controller.stable("ditsmpc")
        >>> _ = ctrl.step(np.zeros(4), np.zeros(4), np.zeros(4))
        >>> ctrl.reset(); ctrl.steps
        0
        """
    def diagnostics(self, q: Optional[_ArrayLike] = None) -> Dict[str, Any]:
        """What the controller's linear model implies (pitfalls P1 and P3), for the user's model
        (``from_model``) or the equilibrium model at link position ``q``.

        Parameters
        ----------
        q
            Link positions, shape ``(n_joints,)`` (rad); default ``q0``, or zero.

        Returns
        -------
        dict
            ``CB`` (n_joints, n_joints) and its ``condition``; ``zero_dynamics`` (a list of
            ``n_states - n_joints`` complex eigenvalues, inside the unit circle for a stable
            design); the law's matrices with their Frobenius norms (DITSMPC: ``K_h``, ``K_g``,
            ``K_h_norm``, ``K_g_norm``); and the model itself, ``A`` (n_states, n_states),
            ``B`` (n_states, n_joints) and the output ``C`` (n_joints, n_states). With
            ``constrained=True``, the last step's QP: ``active`` (its active rows),
            ``active_constraints``, ``active_first_move``, ``solver_iterations``,
            ``solver_status`` and, after a step, ``nominal_u_eq`` (Nc, n_joints), the
            nominal ``u_eq`` sequence of its rows (``nominal``).

        Raises
        ------
        ParameterError
            A law without a model (``"ctc"``), or ``q`` not finite.
        ShapeError
            ``q`` of another length.
        ModelError
            A model the law cannot use at ``q``.

        Examples
        --------
        >>> d = Controller.paper("ditsmpc").diagnostics()
        >>> [round(abs(z), 6) for z in d["zero_dynamics"]]      # P1: y = q puts them at -1
        [1.0, 1.0]
        >>> d["A"].shape, d["B"].shape, d["C"].shape
        ((4, 4), (4, 2), (2, 4))
        """
    def to_control(self, q: Optional[_ArrayLike] = None) -> Any:
        """The discrete model the law uses at link position ``q`` as a python-control
        ``StateSpace(A, B, C, 0, dt=Ts)`` (``diagnostics(q)``'s ``A``, ``B``, ``C``: the ZOH of
        the linearization at the equilibrium at ``q``, and the controlled output). Needs
        ``pip install control``.

        Parameters
        ----------
        q
            Link positions, shape ``(n_joints,)`` (rad); default ``q0``, or zero.

        Returns
        -------
        control.StateSpace
            ``n_states`` states, ``n_joints`` inputs (``tau1``, ...) and outputs (``y1``, ...).

        Raises
        ------
        ImportError
            python-control is not installed.
        ParameterError, ShapeError, ModelError
            As ``diagnostics``.

        Examples
        --------
        >>> sys_d = Controller.stable("ditsmpc").to_control([0.0, 1.0])
        >>> sys_d.dt, sys_d.nstates, sys_d.noutputs
        (0.01, 4, 2)
        """

def zoh(Al: _ArrayLike, Bl: _ArrayLike, Ts: float) -> Tuple[_Array, _Array]:
    """The zero-order-hold discretisation (eq. 6) of ``s' = Al s + Bl u`` over ``Ts``:
    ``A = exp(Al Ts)``, ``B = integral_0^Ts exp(Al t) dt Bl``.

    Parameters
    ----------
    Al
        Shape ``(n, n)``.
    Bl
        Shape ``(n, m)``, with ``n + m <= 200``.
    Ts
        Sample period (s), finite and > 0.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A, B)`` of shapes ``(n, n)`` and ``(n, m)``.

    Raises
    ------
    ShapeError
        ``Al`` not square, or ``Bl`` with another number of rows.
    ParameterError
        Entries not finite, ``Ts`` not > 0, or ``n + m > 200``.

    Examples
    --------
    >>> A, B = ditsmpc.zoh([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0.1)   # a double integrator
    >>> A, B.round(6)
    (array([[1. , 0.1],
           [0. , 1. ]]), array([[0.005],
           [0.1  ]]))
    """
def simulate(controller: Controller, scenario: str, seed: int = 0, record: bool = True) -> Dict[str, Any]: ...
def metrics(e: _ArrayLike, tau: _ArrayLike, Ts: float = 0.01, settling_time: float = 0.0) -> Dict[str, float]: ...
def default_config() -> Dict[str, Any]:
    """Every shared keyword of ``Controller`` with its default (the paper preset, Table 1),
    read from the Rust core: the one source of truth.

    Examples
    --------
    >>> cfg = ditsmpc.default_config()
    >>> cfg["lambda1"], cfg["Ts"], cfg["model"]
    (0.975, 0.01, 'fixed')
    """
def preset_config(name: str, method: str) -> Dict[str, Any]:
    """Every keyword ``method`` reads with its value under the preset ``name``.

    Parameters
    ----------
    name
        ``"paper"`` or ``"stable"``.
    method
        A law of ``ditsmpc.METHODS``.

    Raises
    ------
    ParameterError
        An unknown preset or law.

    Examples
    --------
    >>> c = ditsmpc.preset_config("stable", "ditsmpc")
    >>> c["kappa"], c["integral_scale"], c["N"], c["Y"]
    (0.02, 0.01, 10, 4500.0)
    """
def scenario_defaults() -> Dict[str, Any]: ...
def plant_from_json(text: str) -> Plant: ...
def _plant_from_json(text: str) -> Plant: ...
def _check_real(name: str, x: Any) -> float: ...
def _check_integer(name: str, x: Any, lo: Optional[int] = None, hi: Optional[int] = None) -> int: ...
def _check_boolean(name: str, x: Any) -> bool: ...
def _check_string(name: str, x: Any) -> str: ...
def _check_array(name: str, x: Any, ndim: Optional[int] = None) -> npt.NDArray[np.float64]: ...
def validate_scenario(scenario: str) -> int: ...
def reference_samples(scenario: str) -> Tuple[_Array, _Array]: ...
def check_batch_work(scenario: str, seeds: int) -> None: ...
def monte_carlo(
    controller: Controller,
    scenario: str,
    seeds: Sequence[int],
    n_threads: Optional[int] = None,
    progress: Optional[Callable[[int], Any]] = None,
    record: bool = False,
    lanes: str = "auto",
) -> Dict[str, Any]: ...
def _lane_path(lanes: str) -> str: ...
def _lane_width(lanes: str) -> int: ...

@final
class SerialArm(Plant):
    """A serial manipulator of 1 to 7 revolute or prismatic joints on a fixed base (rigid-body
    dynamics: RNEA, CRBA, forward dynamics, exact Jacobians), a ``Plant`` for ``Controller``
    and ``Scenario``. State ``s = [q, q']`` (rad or m, rad/s or m/s), torque (N m or N).

    Build one with ``from_dh``, ``from_urdf``, ``builtin`` or ``ditsmpc.robots``; there is no
    constructor. ``dynamics`` and ``step`` include joint friction and armature; ``coriolis``
    and ``gravity`` are the rigid-body terms.

    Examples
    --------
    >>> arm = ditsmpc.robots.planar(3)
    >>> arm.n_joints, arm.joint_names
    (3, ['joint1', 'joint2', 'joint3'])
    >>> q, dq, ddq = np.full(3, 0.2), np.full(3, 0.1), np.full(3, -0.3)
    >>> tau = arm.rnea(q, dq, ddq)
    >>> bool(np.allclose(arm.aba(q, dq, tau), ddq, rtol=0, atol=1e-12))
    True
    """

    @staticmethod
    def from_dh(
        dh: Any,
        masses: Any,
        coms: Any,
        inertias: Any,
        convention: str = "standard",
        prismatic: Optional[Sequence[bool]] = None,
        gravity: Optional[Any] = None,
    ) -> SerialArm:
        """A chain from a Denavit-Hartenberg table.

        Parameters
        ----------
        dh
            Shape ``(n, 4)``: rows ``[a, alpha, d, theta]`` (m, rad, m, rad; ``theta`` is the
            joint offset). With ``convention="modified"`` row ``i`` holds ``a_{i-1}``,
            ``alpha_{i-1}`` (Craig).
        masses
            Shape ``(n,)`` (kg).
        coms
            Shape ``(n, 3)``: centres of mass in DH frame ``i`` (m).
        inertias
            Shape ``(n, 3, 3)``: inertia tensors about the centres of mass (kg m^2).
        convention
            ``"standard"`` or ``"modified"``.
        prismatic
            Shape ``(n,)`` of bools; default all revolute.
        gravity
            Shape ``(3,)`` in the base frame (m/s^2); default ``[0, 0, -9.81]``.

        Raises
        ------
        ShapeError
            An array of another shape.
        ModelError
            ``n`` outside 1..7, a mass not > 0, or an inertia not symmetric positive definite
            (or violating the triangle inequality); the message names the link.
        ParameterError
            An unknown convention, or a DH parameter that is not finite (named by its joint).

        Examples
        --------
        >>> arm = SerialArm.from_dh([[1.0, 0.0, 0.0, 0.0]], [2.0], [[-0.5, 0.0, 0.0]], [np.eye(3) * 0.1])
        >>> arm.n_joints, arm.mass_matrix([0.0]).round(3)
        (1, array([[0.6]]))
        """
    @staticmethod
    def from_urdf(
        path: Any,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        friction: Optional[str] = None,
    ) -> SerialArm:
        """A chain from a URDF file (geometry and meshes are never read).

        Fixed joints, and branches off the chain or below the tip (locked at ``q = 0``), are
        merged into their moving parent body. Gravity is ``[0, 0, -9.81]``.

        Parameters
        ----------
        path
            The URDF file (``str`` or ``os.PathLike``).
        base
            The root link of the chain; default the URDF's root.
        tip
            The last link; default the deepest link reached through movable joints.
        friction
            ``None`` ignores ``<dynamics damping friction>``; ``"urdf"`` applies them
            (viscous and Coulomb friction).

        Raises
        ------
        ParameterError
            An unreadable file (named ``path``), or a ``friction`` other than ``None`` and
            ``"urdf"``.
        ModelError
            XML that is not a URDF, an unknown ``base`` or ``tip`` link, a chain of more than
            7 movable joints, a joint type other than revolute, continuous, prismatic or
            fixed, a moving body without positive mass after merging (a link without
            ``<inertial>``), or inertial values out of range (the message names the link or
            joint).

        Examples
        --------
        >>> arm = SerialArm.from_urdf(ditsmpc.robots.DATA / "ur5.urdf")
        >>> arm.n_joints
        6
        """
    @staticmethod
    def builtin(name: str, n: int = 2) -> SerialArm:
        """A shipped robot: ``"puma560"``, ``"panda"``, ``"ur5"``, ``"arm2"``, or ``"planar"``
        with ``n`` links (``ditsmpc.robots`` has one function per robot).

        Raises
        ------
        ParameterError
            An unknown name, or ``n`` outside 1..7.

        Examples
        --------
        >>> SerialArm.builtin("puma560").n_joints
        6
        """
    def with_payload(self, mass: float, com: Any, inertia: Optional[Any] = None) -> SerialArm:
        """A copy with a payload rigidly attached to the tip body.

        Parameters
        ----------
        mass
            Payload mass (kg), finite and >= 0.
        com
            Shape ``(3,)``: its centre of mass in the tip frame (m).
        inertia
            Shape ``(3, 3)``: its inertia about its own centre of mass (kg m^2); default
            ``1e-6 * mass`` times the identity, nearly a point mass (a body with mass needs a
            positive-definite inertia).

        Raises
        ------
        ShapeError, ParameterError
            Arrays of another shape, or values out of range.

        Examples
        --------
        >>> arm = ditsmpc.robots.planar(2)
        >>> heavy = arm.with_payload(1.0, [0.0, 0.0, 0.0])
        >>> bool(heavy.gravity([0.0, 0.0])[0] > arm.gravity([0.0, 0.0])[0])
        True
        """
    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip."""
    @property
    def gravity_vector(self) -> npt.NDArray[np.float64]:
        """Gravity in the base frame, shape ``(3,)`` (m/s^2)."""
    def mass_matrix_dot(self, q: Any, dq: Any) -> npt.NDArray[np.float64]:
        """``dM/dt = sum_k dM/dq_k q'_k``, shape ``(n, n)``, exact (dual-number CRBA).

        Examples
        --------
        >>> ditsmpc.robots.planar(2).mass_matrix_dot([0.1, 0.2], [0.0, 0.0])
        array([[0., 0.],
               [0., 0.]])
        """
    def rnea(self, q: Any, dq: Any, ddq: Any) -> npt.NDArray[np.float64]:
        """Inverse dynamics ``M q'' + C q' + G + friction(q')``, shape ``(n,)`` (N m).

        Parameters
        ----------
        q, dq, ddq
            Positions, velocities, accelerations, each shape ``(n,)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, or not finite.

        Examples
        --------
        >>> arm = ditsmpc.robots.planar(2)
        >>> bool(np.allclose(arm.rnea([0.1, 0.2], [0.0, 0.0], [0.0, 0.0]), arm.gravity([0.1, 0.2])))
        True
        """
    def aba(self, q: Any, dq: Any, tau: Any) -> npt.NDArray[np.float64]:
        """Forward dynamics: the accelerations ``q''``, shape ``(n,)``, for the torques ``tau``.

        Parameters
        ----------
        q, dq, tau
            Positions, velocities, torques, each shape ``(n,)``.

        Raises
        ------
        ShapeError, ParameterError
            A vector of another length, or not finite.

        Examples
        --------
        >>> arm = ditsmpc.robots.planar(2)
        >>> q = [0.1, 0.2]
        >>> bool(np.allclose(arm.aba(q, [0.0, 0.0], arm.gravity(q)), 0.0, atol=1e-12))
        True
        """
def _lane_math(function: str, x: _ArrayLike, y: Optional[float] = None, path: str = "scalar") -> _Array:
    """The lane math kernels (rust/lanes/: ``"sin"``, ``"cos"``, ``"pow"`` = ``x**y`` for
    ``x >= 0``, ``0 < y <= 4``) on the ``"scalar"``, ``"sse2"``, ``"avx2"``, ``"avx512"`` or ``"best"`` path: the test
    helper of tests/test_lane_math.py (accuracy against mpmath, bit-identity of the paths)."""
def _constrained_qp(cb: _ArrayLike, u_eq: _ArrayLike, h: _ArrayLike, innovation: _ArrayLike, tau_prev: _ArrayLike, tau_max: _ArrayLike, dtau_max: _ArrayLike, N: int, Nc: int, lambda1: float, Y: float, solver: str = "active_set") -> Dict[str, Any]:
    """One constrained DITSMPC QP (docs/CONSTRAINTS.md) for 2 joints, outside a controller:
    the test and study helper (tests/test_constraints.py compares it with DAQP)."""
