"""The paper's experiments as ``Scenario`` instances. Each field's source is recorded in
``scenario.sources``: a paper equation, table or figure, or an assumption with its reason.

- ``paper_main``: the main comparison (Figs. 4-10, Table 2).
- ``paper_complex``: the complex trajectory (Figs. 11-12).
- ``paper_noiseless``: ``paper_main`` without noise (isolates the laws' own behaviour).

The sensitivity study (Figs. 13-14) is a controller override on ``paper_main``:
``SENSITIVITY_OVERRIDES``.
"""

from __future__ import annotations

import math

from ditsmpc.scenario import Scenario, Sinusoids

#: Torque noise of ``paper_main`` (N m). The paper says only "white noise interference";
#: 0.025 is the round value nearest to the calibration against Table 2's DITSMPC IAFV (0.0252)
#: (docs/REPRODUCTION.md, section "Noise calibration").
PAPER_SIGMA = 0.025

paper_main = Scenario(
    name="paper_main",
    reference=Sinusoids([[(1.0, 0.05, 0.0)], [(1.0, 0.05, math.pi / 2)]]),
    duration=300.0,
    Ts=0.01,
    torque_noise_sigma=PAPER_SIGMA,
    settling_time=5.0,
    sources={
        "reference": "assumption: q_r = [sin 0.05t, cos 0.05t]; the paper does not give its main reference. "
        "Slow (period 126 s), with direction changes inside the zoomed windows of Figs. 5-10 ([245, 265] s)",
        "duration": "assumption: 300 s; the figures zoom into [255, 265] s, so runs are >= 265 s long",
        "Ts": "Table 1 / Section 5: Ts = 0.01 s",
        "torque_noise_sigma": "assumption: white torque noise N(0, sigma^2) per joint, held over Ts; "
        "sigma calibrated against Table 2 (docs/REPRODUCTION.md)",
        "initial_state": "assumption: on the reference (not given in the paper)",
        "settling_time": "assumption: 5 s before max |e| counts (transient of the first-step delay estimate)",
        "substeps": "assumption: one RK4 step per Ts, torque held (integrator not given)",
        "sensor_noise_q, sensor_noise_dq": "assumption: none (the paper names only white noise interference)",
        "constant_disturbance, sinusoidal_disturbances": "assumption: none besides the white torque noise",
        "plant_scale": "assumption: none, the controller's model is the plant of eqs. 83-85 (Section 5)",
        "divergence_bound": "ours: a run whose |state| exceeds 1e4 rad or rad/s is stopped as diverged",
    },
)

paper_complex = Scenario(
    name="paper_complex",
    reference=Sinusoids([[(3.0, 0.02, 0.0), (2.0, 0.097, math.pi / 2)]] * 2),
    duration=300.0,
    Ts=0.01,
    torque_noise_sigma=PAPER_SIGMA,
    settling_time=5.0,
    sources={
        "reference": "Figs. 11-12: both joints track 3 sin(0.02t) + 2 cos(0.097t)",
        "duration": "assumption: 300 s (at least as long as the main experiment)",
        "Ts": "Table 1: Ts = 0.01 s",
        "torque_noise_sigma": "assumption: as paper_main",
        "initial_state": "assumption: on the reference",
        "settling_time": "assumption: 5 s",
        "substeps": "assumption: one RK4 step per Ts, torque held",
        "sensor_noise_q, sensor_noise_dq": "assumption: none",
        "constant_disturbance, sinusoidal_disturbances": "assumption: none besides the white torque noise",
        "plant_scale": "assumption: none (exact model)",
        "divergence_bound": "ours: |state| <= 1e4",
    },
)

paper_noiseless = paper_main.replace(name="paper_noiseless", torque_noise_sigma=0.0)

#: Figs. 13-14: lambda1 = 1.5, lambda2 = 0.9, alpha = 7/9, the rest as Table 1.
SENSITIVITY_OVERRIDES = {"lambda1": 1.5, "lambda2": 0.9, "alpha": 7.0 / 9.0}

__all__ = ["PAPER_SIGMA", "SENSITIVITY_OVERRIDES", "paper_complex", "paper_main", "paper_noiseless"]
