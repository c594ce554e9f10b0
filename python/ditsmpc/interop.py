"""Interop with python-control: ``Controller.to_control(q=None)`` and
``Plant.to_control(s, tau, Ts)`` (methods of the compiled classes that call these functions).

python-control is an optional dependency (``pip install control``, or ``pip install
"ditsmpc[control]"``); without it these raise ``ImportError`` naming the package.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ditsmpc import _core


def _control() -> Any:
    try:
        import control
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError("to_control needs python-control: pip install control") from err
    return control


def controller_to_control(controller: _core.Controller, q: Optional[Any] = None) -> Any:
    """The discrete model the controller's law uses at link position ``q``, as
    ``control.StateSpace(A, B, C, 0, dt=Ts)``.

    ``A`` (n_states, n_states) and ``B`` (n_states, n_joints) are the zero-order hold of the
    plant's linearization at the equilibrium at ``q`` (eq. 6; ``from_model``: the user's
    ``(A, B)``), ``C`` (n_joints, n_states) the controlled output (``y = q + kappa q'`` or
    ``output_matrix``). ``q`` defaults to ``q0`` (or zero), as for ``diagnostics``.
    """
    control = _control()
    d = controller.diagnostics(q)
    n, ns = controller.n_joints, controller.n_states
    names = [f"s{i + 1}" for i in range(ns)]
    return control.ss(d["A"], d["B"], d["C"], np.zeros((n, n)), controller.config["Ts"],
                      inputs=[f"tau{i + 1}" for i in range(n)], outputs=[f"y{i + 1}" for i in range(n)],
                      states=names, name=f"{controller.method} model")


def plant_to_control(plant: _core.Plant, s: Any, tau: Any, Ts: Any) -> Any:
    """``plant.discretize(s, tau, Ts)`` as ``control.StateSpace(A, B, I, 0, dt=Ts)``: the
    zero-order hold of the linearization at the state ``s`` (n_states,) and torque ``tau``
    (n_joints,), over ``Ts`` seconds; the outputs are the full state."""
    control = _control()
    Ts = _core._check_real("Ts", Ts)
    A, B = plant.discretize(s, tau, Ts)
    ns, n = B.shape
    return control.ss(A, B, np.eye(ns), np.zeros((ns, n)), Ts,
                      inputs=[f"tau{i + 1}" for i in range(n)], outputs=[f"s{i + 1}" for i in range(ns)],
                      states=[f"s{i + 1}" for i in range(ns)], name=f"{plant.kind} ZOH")
