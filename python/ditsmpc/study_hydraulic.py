"""``python -m ditsmpc study compliance --plant hydraulic``: DITSMPC on the hydraulic arm as the
bulk modulus and the supply pressure fall, with the designs of issue 14 (docs/COMPLIANCE.md).

Setup (assumptions of this study, not from the paper): one joint, ``Pendulums(1)`` as the link
(``J = 2`` kg m^2, gravity torque ``9.8 cos q`` N m) driven by ``ditsmpc.HydraulicArm`` with its
defaults (Merritt's form; ``D_m = 1e-5`` m^3/rad, ``V_t = 1e-4`` m^3, ``C_tl = 1e-13``
m^3/(s Pa), a valve of 1.2 l/min no-load flow at 10 MPa) except the swept bulk modulus
(``BULK_MODULI``, at ``P_s = 1e7`` Pa) and supply pressure (``SUPPLY_PRESSURES``, at ``beta_e =
7e8`` Pa); ``Ts = 0.01`` s; reference ``q_r = A sin w t`` (``A = 0.5`` rad, ``w = 1`` rad/s),
``DURATION`` s, settling ``SETTLING`` s; sensor noise ``SIGMA_Q`` rad on ``q`` and ``SIGMA_DQ``
rad/s on ``q'`` (the same for every design: the designs' inputs have different units, a valve
command or a torque, so input noise would not compare); the stable preset of DITSMPC; the plant
starts on the reference (``P_L`` carrying gravity) and chooses its own RK4 substeps.

Designs:

- ``rigid`` (a) through (d): the law on the rigid model driven by torque (``model="rigid"``), its
  torque turned into a valve command by the plant's inner pressure loop (flow-law inversion,
  bandwidth ``PRESSURE_LOOP`` 1/s, idealised as continuous).
- ``full`` (b): the law on the full linearized model (valve command in, ``3`` states) with the
  link output ``q + kappa q'``: the negative control.
- ``surface`` (c): the full model with an output of relative degree one designed in regular form
  (``study_compliance.sliding_surface``, weights ``SURFACE_WEIGHTS`` on ``[q, q', p]``),
  designed at the initial reference point.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

from ditsmpc import Controller, HydraulicArm, Scenario, Sinusoids, simulate
from ditsmpc.batch import monte_carlo
from ditsmpc.study_compliance import sliding_surface

TS = 0.01
DURATION = 5.0
SETTLING = 1.0
SIGMA_Q = 1e-4
SIGMA_DQ = 1e-3
AMPLITUDE = 0.5
OMEGA = 1.0
PRESSURE_LOOP = 200.0
#: Bulk moduli (Pa) from Merritt's design value 7e8 down to heavily aerated oil.
BULK_MODULI = [7e8, 5e8, 3e8, 2e8, 1e8, 3e7, 1e7]
#: Supply pressures (Pa) from 10 MPa down to near the 0.98 MPa that carries gravity.
SUPPLY_PRESSURES = [5e6, 3e6, 2e6, 1.5e6, 1.2e6]
DESIGNS = ["rigid", "full", "surface"]
#: Weights of the surface's LQ design on ``[q, q', p]`` (``p`` in MPa).
SURFACE_WEIGHTS = (1.0, 1e-3, 1e-4)


def conditions() -> List[Dict[str, float]]:
    """The swept plants: the bulk modulus at the default supply, then the supply at the default
    bulk modulus."""
    return [{"bulk_modulus": b} for b in BULK_MODULI] + [{"supply_pressure": s} for s in SUPPLY_PRESSURES]


def scenario(duration: float = DURATION) -> Scenario:
    return Scenario(
        name="hydraulic",
        reference=Sinusoids([[(AMPLITUDE, OMEGA, 0.0)]]),
        duration=duration,
        Ts=TS,
        sensor_noise_q=SIGMA_Q,
        sensor_noise_dq=SIGMA_DQ,
        settling_time=SETTLING,
    )


def q_start() -> np.ndarray:
    return np.array([0.0])


def controller(design: str, **plant: float) -> Controller:
    if design == "rigid":
        return Controller.stable("ditsmpc", HydraulicArm(pressure_loop=PRESSURE_LOOP, model="rigid", **plant))
    p = HydraulicArm(**plant)
    if design == "full":
        return Controller.stable("ditsmpc", p)
    s, u = p.equilibrium(q_start())
    a, b = p.discretize(s, u, TS)
    c = sliding_surface(a, b, np.array(SURFACE_WEIGHTS))
    return Controller.stable("ditsmpc", p, output_matrix=c.tolist())


def saturation(design: str, plant: HydraulicArm, tau: np.ndarray) -> float:
    """The fraction of steps whose input asks more than the actuator can give: a valve command
    beyond the travel, or a torque command beyond ``D_m P_s``."""
    limit = 1.0 if design != "rigid" else float(plant.displacement[0] * plant.supply_pressure[0])
    return float(np.mean(np.abs(tau) >= limit)) if len(tau) else 0.0


def cell(design: str, plant: Dict[str, float], seeds: int) -> Dict[str, Any]:
    start = time.perf_counter()
    ctrl = controller(design, **plant)
    p = ctrl.plant
    zeros = np.abs(np.asarray(ctrl.diagnostics(q_start())["zero_dynamics"]))
    res = monte_carlo(ctrl, scenario(), seeds, progress=False)
    ok = np.asarray(res.success)
    med = lambda v: float(np.median(np.asarray(v)[ok])) if ok.any() else None  # noqa: E731
    failed_steps = np.asarray(res.failed_step)[~ok]
    # One run of each kind replayed with its time series: the first seed that failed (its
    # message, its input saturation before failing) and the first that completed.
    why: Optional[Dict[str, Any]] = None
    if (~ok).any():
        seed = int(np.asarray(res.seed)[~ok][0])
        run = simulate(ctrl, scenario(), seed=seed)
        tau = np.asarray(run.tau).ravel()
        why = {"seed": seed, "message": run.message, "input_saturated": saturation(design, p, tau),
               "last_abs_q": float(abs(np.asarray(run.q).ravel()[-1])) if len(run.q) else None}
    sat_ok = None
    if ok.any():
        run = simulate(ctrl, scenario(), seed=int(np.asarray(res.seed)[ok][0]))
        sat_ok = saturation(design, p, np.asarray(run.tau).ravel())
    beta = float(p.bulk_modulus[0])
    omega_h = math.sqrt(4 * beta * p.displacement[0] ** 2 / (p.total_volume[0] * p.mass_matrix(q_start())[0, 0]))
    return {
        "design": design,
        "bulk_modulus": beta,
        "supply_pressure": float(p.supply_pressure[0]),
        "omega_h_ts": omega_h * TS,
        "largest_zero": float(zeros.max()),
        "seeds": int(len(ok)),
        "divergence_rate": float(1.0 - ok.mean()),
        "mse": med(res.mse),
        "iafv": med(res.iafv),
        "max_abs_error": med(res.max_abs_error),
        "max_abs_error_worst": float(np.max(np.asarray(res.max_abs_error)[ok])) if ok.any() else None,
        "median_failure_time_s": float(np.median(failed_steps) * TS) if len(failed_steps) else None,
        "input_saturated_completed": sat_ok,
        "first_failure": why,
        "seconds": time.perf_counter() - start,
    }


def main(out: str = "docs", seeds: int = 1000, designs: List[str] = DESIGNS, progress: bool = True,
         plants: Optional[List[Dict[str, float]]] = None) -> List[Dict[str, Any]]:
    rows = []
    for plant in plants if plants is not None else conditions():
        for d in designs:
            row = cell(d, plant, seeds)
            rows.append(row)
            if progress:
                print(f"{plant}, {d}: divergence {row['divergence_rate']:.3f}, "
                      f"max|e| {row['max_abs_error']} ({row['seconds']:.1f} s)", flush=True)
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / "hydraulic_results.json").write_text(json.dumps(rows, indent=1))
    (Path(out) / "hydraulic_table.md").write_text(table(rows) + "\n")
    return rows


def table(rows: List[Dict[str, Any]]) -> str:
    """The study's Markdown table (metrics: medians over the runs that completed)."""
    lines = [
        "| beta_e (Pa) | P_s (Pa) | omega_h Ts | design | largest zero | divergence | failed at (median, s) | input saturated (first failure) | MSE (rad^2) | IAFV | max abs e (rad) |",
        "|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        fmt = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
        failed = r["median_failure_time_s"]
        why = r["first_failure"]
        sat = "-" if why is None else f"{why['input_saturated']:.2f}"
        lines.append(
            f"| {r['bulk_modulus']:.3g} | {r['supply_pressure']:.3g} | {r['omega_h_ts']:.3g} | {r['design']} | "
            f"{r['largest_zero']:.3g} | {r['divergence_rate']:.3f} | {'-' if failed is None else f'{failed:.2f}'} | "
            f"{sat} | {fmt(r['mse'])} | {fmt(r['iafv'])} | {fmt(r['max_abs_error'])} |"
        )
    return "\n".join(lines)


