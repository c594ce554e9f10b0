"""The paper's metrics for users' own arrays, computed by the same core code as ``simulate``.

``MSE = 1/(n Tt) sum_i sum_t e_i(t)^2`` and ``IAFV = sum_i sum_{t>=2} |u_i(t) - u_i(t-1)|``
(Section 5 of the paper), plus ``max_abs_error`` after a settling time (rad), ``rms_torque``
(N m) and ``chattering``, the share of consecutive torque increments that change sign
(0 for a smooth torque, 1 for a period-2 alternation).
"""

from __future__ import annotations

from typing import Any, Dict

import numpy as np

from ditsmpc import _core
from ditsmpc import _validate as check


def metrics(e: Any, tau: Any, Ts: float = 0.01, settling_time: float = 0.0) -> Dict[str, float]:
    """The paper's metrics of your own arrays, computed by the core code ``simulate`` uses.

    Parameters
    ----------
    e
        Position errors, shape ``(n_steps, n)`` or ``(n_steps,)`` for one joint (rad).
    tau
        Torques, the same shape (N m).
    Ts
        Sample period (s); default 0.01.
    settling_time
        Seconds before ``max_abs_error`` counts (s); default 0.

    Returns
    -------
    dict
        ``mse`` (rad^2), ``iafv`` (N m), ``max_abs_error`` (rad), ``rms_torque`` (N m),
        ``chattering`` (1): the keys and units of ``ditsmpc.METRICS``.

    Raises
    ------
    ShapeError
        ``e`` and ``tau`` of different shapes.
    ParameterError
        Entries not finite, or ``Ts`` not > 0.

    Examples
    --------
    >>> m = ditsmpc.metrics([[0.1], [-0.1]], [[1.0], [3.0]], Ts=0.01)
    >>> round(m["mse"], 12), m["iafv"]
    (0.01, 2.0)
    """
    e = check.array("e", e)
    tau = check.array("tau", tau)
    Ts = check.real("Ts", Ts)
    settling_time = check.real("settling_time", settling_time)
    if e.ndim == 1:
        e = e[:, None]
    if tau.ndim == 1:
        tau = tau[:, None]
    return dict(_core.metrics(e, tau, Ts, settling_time))
