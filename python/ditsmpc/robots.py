"""Robots that ship, as :class:`ditsmpc.SerialArm` (the parameters live in the Rust core,
``rust/serial/robots.rs``, which cites every source):

- :func:`puma560`: Armstrong, Khatib and Burdick (ICRA 1986) parameters, modified DH (6 joints);
  ``puma560(geared=True)`` with the motors' reflected rotor inertias.
- :func:`panda`: Franka Emika Panda, the 7 arm joints (hand and fingers merged into link 7).
- :func:`ur5`: Universal Robots UR5 (6 joints).
- :func:`planar`: an n-link planar arm in the vertical plane (uniform 1 m, 1 kg links).
- :func:`arm2`: the paper's 2-DOF arm as a serial arm (``M``, ``C``, ``G`` equal ``Arm2``'s).

The Panda and UR5 URDFs are vendored from ``example-robot-data`` (BSD-2-Clause) without
geometry in ``ditsmpc/data/robots``; :data:`DATA` is that folder.
"""

from __future__ import annotations

from pathlib import Path

from ditsmpc._core import SerialArm

DATA = Path(__file__).resolve().parent / "data" / "robots"

__all__ = ["DATA", "arm2", "panda", "planar", "puma560", "ur5"]


def puma560(geared: bool = False) -> SerialArm:
    """PUMA 560 (Armstrong, Khatib and Burdick 1986), 6 joints, gravity ``[0, 0, -9.81]``.

    ``geared=True`` adds each motor's rotor inertia reflected through its gear (armature
    ``Jm G^2`` on the diagonal of ``M``: 1.14, 4.75, 0.862, 0.202, 0.181, 0.206 kg m^2, the
    motor inertias and gear ratios of the same paper). Without it the wrist is unphysically
    light for a geared arm (link 6: 4e-5 kg m^2), so a torque disturbance of 0.1 N m shakes it
    by 2500 rad/s^2.

    Examples
    --------
    >>> arm = ditsmpc.robots.puma560()
    >>> arm.n_joints, arm.n_states
    (6, 12)
    >>> geared = ditsmpc.robots.puma560(geared=True)
    >>> round(float(geared.mass_matrix(np.zeros(6))[5, 5] - arm.mass_matrix(np.zeros(6))[5, 5]), 3)
    0.206
    """
    return SerialArm.builtin("puma560_geared" if geared else "puma560")


def panda() -> SerialArm:
    """Franka Emika Panda, 7 joints, from the vendored URDF (tip ``panda_hand``).

    Examples
    --------
    >>> ditsmpc.robots.panda().joint_names[:2]
    ['panda_joint1', 'panda_joint2']
    """
    return SerialArm.builtin("panda")


def ur5() -> SerialArm:
    """Universal Robots UR5, 6 joints, from the vendored URDF.

    Examples
    --------
    >>> ditsmpc.robots.ur5().n_joints
    6
    """
    return SerialArm.builtin("ur5")


def planar(n: int) -> SerialArm:
    """An ``n``-link planar arm (1 <= n <= 7) in the vertical x-y plane (1 m, 1 kg links).

    Raises
    ------
    ParameterError
        ``n`` outside 1..7.

    Examples
    --------
    >>> ditsmpc.robots.planar(4).n_joints
    4
    """
    return SerialArm.builtin("planar", n)


def arm2() -> SerialArm:
    """The paper's 2-DOF arm with physical links (l1 = 1 m, m1 = m2 = 10 kg, g = 9.8), whose
    ``M``, ``C``, ``G`` equal ``Arm2``'s.

    Examples
    --------
    >>> q = [0.3, -0.2]
    >>> bool(np.allclose(ditsmpc.robots.arm2().mass_matrix(q), Arm2().mass_matrix(q)))
    True
    """
    return SerialArm.builtin("arm2")
