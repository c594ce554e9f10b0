"""ditsmpc: the discrete-time integral terminal sliding mode predictive controller (DITSMPC) of
Xu, Sui and Xu (Sensors 2025, 25(5), 1351), the two laws it is compared with (DITSMC, ADITSMC),
a computed-torque baseline, the two-link arm it is tested on, and the tools to reproduce the
paper and go past it.

``METHODS`` (law -> its keywords), ``ESTIMATORS`` and ``METRICS`` (metric -> unit) come from
the core's registries.

The numerics live in the Rust core (``ditsmpc._core``); this package adds scenarios, metrics for
users' own arrays, plots and a command line. Units are SI: rad, rad/s, N m, s.
"""

from ditsmpc._core import (
    ESTIMATORS,
    MASTER_SEED,
    METHODS,
    METRICS,
    Arm2,
    Controller,
    FlexibleJointArm,
    HydraulicArm,
    ModelError,
    ParameterError,
    Pendulums,
    Plant,
    SerialArm,
    ShapeError,
    __version__,
    default_config,
    preset_config,
    zoh,
)
from ditsmpc.batch import MonteCarloResult, monte_carlo, sweep
from ditsmpc.metrics import metrics
from ditsmpc.scenario import Disturbance, Sampled, Scenario, Sinusoids, StepDisturbance, ViaPoints
from ditsmpc.simulate import SimulationResult, simulate
from ditsmpc.store import open_store
from ditsmpc import robots, scenarios

__all__ = [
    "ESTIMATORS",
    "MASTER_SEED",
    "METHODS",
    "METRICS",
    "Pendulums",
    "Plant",
    "Arm2",
    "Controller",
    "Disturbance",
    "FlexibleJointArm",
    "HydraulicArm",
    "MonteCarloResult",
    "ModelError",
    "ParameterError",
    "Sampled",
    "Scenario",
    "SerialArm",
    "ShapeError",
    "SimulationResult",
    "Sinusoids",
    "StepDisturbance",
    "ViaPoints",
    "__version__",
    "default_config",
    "metrics",
    "monte_carlo",
    "open_store",
    "preset_config",
    "robots",
    "scenarios",
    "simulate",
    "sweep",
    "zoh",
]
