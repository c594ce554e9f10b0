"""``simulate``: one closed-loop run, returned as a ``SimulationResult``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Optional

import numpy as np

from ditsmpc import _core
from ditsmpc.scenario import Scenario


@dataclass
class SimulationResult:
    """Time series and metrics of one run (the layout of python-control's results).

    ``t`` (n_steps + 1,) in s; ``q``, ``dq`` (n_steps + 1, n) in rad, rad/s; ``tau`` (applied
    torque), ``d`` (disturbance torque), both N m, ``e = q - q_r`` (rad) and ``h`` (sliding
    variable, eq. 10), all (n_steps, n). ``active_constraints`` (n_steps,): how many bounds
    (``tau_max``, ``dtau_max`` per joint) the applied torque lies on at each step. Metrics as
    the paper defines them over those rows.
    A failed run (``success`` False) holds the steps completed before ``failed_step``.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    d: np.ndarray
    e: np.ndarray
    h: np.ndarray
    mse: float
    iafv: float
    max_abs_error: float
    rms_torque: float
    chattering: float
    success: bool
    message: str
    failed_step: Optional[int]
    method: str = ""
    scenario: str = ""
    seed: int = 0
    config: Dict[str, Any] = field(default_factory=dict)
    active_constraints: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.uint32))

    @property
    def metrics(self) -> Dict[str, float]:
        return {k: getattr(self, k) for k in _core.METRICS}

    def to_pandas(self) -> Any:
        """A DataFrame indexed by time: q, dq, tau, d, e, h per joint (needs pandas)."""
        import pandas as pd

        n = self.tau.shape[0]
        cols: Dict[str, np.ndarray] = {}
        for name in ("q", "dq", "tau", "d", "e", "h"):
            arr = getattr(self, name)[:n]
            for i in range(arr.shape[1]):
                cols[f"{name}{i + 1}"] = arr[:, i]
        return pd.DataFrame(cols, index=pd.Index(self.t[:n], name="t"))

    def save(self, path: str) -> None:
        """Writes every array and metric to a ``.npz`` file (no pickle)."""
        scalars = {k: np.asarray(v) for k, v in self.metrics.items()}
        np.savez(
            path,
            t=self.t, q=self.q, dq=self.dq, tau=self.tau, d=self.d, e=self.e, h=self.h,
            success=np.asarray(self.success), message=np.asarray(self.message),
            failed_step=np.asarray(-1 if self.failed_step is None else self.failed_step),
            method=np.asarray(self.method), scenario=np.asarray(self.scenario), seed=np.asarray(self.seed),
            **scalars,
        )

    def plot(self, ax: Any = None) -> Any:
        """Position error and torque against time (matplotlib figure)."""
        from ditsmpc.plotting import plot_result

        return plot_result(self, ax=ax)


def simulate(controller: _core.Controller, scenario: Scenario, seed: int = 0) -> SimulationResult:
    """Runs ``controller`` (a copy, reset) on ``scenario`` with the noise stream ``seed``.

    The controller object is not changed. A diverging run comes back with ``success`` False.
    """
    if not isinstance(controller, _core.Controller):
        raise _core.ParameterError(f"controller: expected a ditsmpc.Controller, got {type(controller).__name__}")
    if not isinstance(scenario, Scenario):
        raise _core.ParameterError(f"scenario: expected a ditsmpc.Scenario, got {type(scenario).__name__}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or not 0 <= int(seed) < 2**64:
        raise _core.ParameterError(f"seed: expected an integer in [0, 2**64), got {seed!r}")
    raw = _core.simulate(controller, scenario.to_json(), int(seed), True)
    return result_from_core(raw, raw["metrics"], controller, scenario, int(seed))


def result_from_core(raw: Dict[str, Any], m: Dict[str, Any], controller: _core.Controller, scenario: Scenario, seed: int) -> SimulationResult:
    """A ``SimulationResult`` from the core's arrays ``raw`` and metrics ``m``."""
    return SimulationResult(
        t=raw["t"], q=raw["q"], dq=raw["dq"], tau=raw["tau"], d=raw["d"], e=raw["e"], h=raw["h"],
        **{k: m[k] for k in _core.METRICS}, success=raw["success"], message=raw["message"],
        failed_step=raw["failed_step"], method=controller.method, scenario=scenario.name,
        seed=seed, config=controller.config, active_constraints=raw["active_constraints"],
    )
