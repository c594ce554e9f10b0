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
    """PUMA 560 (Armstrong, Khatib and Burdick 1986), gravity ``[0, 0, -9.81]``.

    ``geared=True`` adds each motor's rotor inertia reflected through its gear (armature
    ``Jm G^2`` on the diagonal of ``M``: 1.14, 4.75, 0.862, 0.202, 0.181, 0.206 kg m^2, the
    motor inertias and gear ratios of the same paper). Without it the wrist is unphysically
    light for a geared arm (link 6: 4e-5 kg m^2), so a torque disturbance of 0.1 N m shakes it
    by 2500 rad/s^2.
    """
    return SerialArm.builtin("puma560_geared" if geared else "puma560")


def panda() -> SerialArm:
    """Franka Emika Panda, 7 joints, from the vendored URDF (tip ``panda_hand``)."""
    return SerialArm.builtin("panda")


def ur5() -> SerialArm:
    """Universal Robots UR5, 6 joints, from the vendored URDF."""
    return SerialArm.builtin("ur5")


def planar(n: int) -> SerialArm:
    """An ``n``-link planar arm (1 <= n <= 7) in the vertical x-y plane."""
    return SerialArm.builtin("planar", n)


def arm2() -> SerialArm:
    """The paper's 2-DOF arm with physical links (l1 = 1 m, m1 = m2 = 10 kg, g = 9.8)."""
    return SerialArm.builtin("arm2")
