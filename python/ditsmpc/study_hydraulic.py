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

``--arm arm2``: the paper's 2-DOF arm (eqs. 83-85) as the links, reference ``q_r = [A sin w t, A
cos w t]``, both joints driven by an actuator sized by ``arm2_sizing``: per joint, the
displacement ``D_m`` with ``P_s0 D_m = TORQUE_MARGIN`` times the largest gravity torque along the
reference (``P_s0 = 1e7`` Pa, the default supply; the one-joint default has the same margin,
``100 N m`` against ``9.8 N m``), and the volume, the valve's area gradient and the leakage scaled
with ``D_m`` from the defaults (the same actuator made larger: the no-load speed, 2 rad/s, and
``omega_h^2 J / D_m`` kept).

``--laws``: the law of every design (default DITSMPC; DITSMC and ADITSMC under their stable
presets share the designs' models and outputs).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

from ditsmpc import Arm2, Controller, HydraulicArm, Pendulums, Scenario, Sinusoids, simulate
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
ARMS = ["pendulum", "arm2"]
LAWS = ["ditsmpc"]
#: The actuator's torque at the default supply over the largest gravity torque along the reference.
TORQUE_MARGIN = 10.0
#: The default supply pressure (Pa), at which the actuators are sized.
P_S0 = 1e7


def conditions(arm: str = "pendulum") -> List[Dict[str, float]]:
    """The swept plants (the same on both arms): the bulk modulus at the default supply, then the
    supply at the default bulk modulus."""
    return [{"bulk_modulus": b} for b in BULK_MODULI] + [{"supply_pressure": s} for s in SUPPLY_PRESSURES]


def subset(cells: Optional[List[float]], arm: str = "pendulum") -> Optional[List[Dict[str, float]]]:
    """The conditions whose bulk modulus or supply pressure is in ``cells`` (``None``: all)."""
    if cells is None:
        return None
    return [c for c in conditions(arm) if next(iter(c.values())) in cells]


def reference(arm: str = "pendulum") -> Sinusoids:
    if arm == "arm2":
        return Sinusoids([[(AMPLITUDE, OMEGA, 0.0)], [(AMPLITUDE, OMEGA, math.pi / 2)]])
    return Sinusoids([[(AMPLITUDE, OMEGA, 0.0)]])


def peak_gravity(arm: str = "pendulum", samples: int = 2001) -> np.ndarray:
    """The largest ``|G_i(q_r(t))|`` per joint over one period of the reference."""
    rigid = Arm2() if arm == "arm2" else Pendulums(1)
    t = np.linspace(0.0, 2.0 * math.pi / OMEGA, samples)
    q = AMPLITUDE * np.stack([np.sin(OMEGA * t), np.cos(OMEGA * t)][: 2 if arm == "arm2" else 1], axis=1)
    return np.max(np.abs(np.array([rigid.gravity(qk) for qk in q])), axis=0)


def arm2_sizing() -> Dict[str, List[float]]:
    """The 2-DOF arm's per-joint actuator sizes (see the module docstring)."""
    d = HydraulicArm()
    dm = TORQUE_MARGIN * peak_gravity("arm2") / P_S0
    scale = dm / d.displacement[0]
    return {
        "displacement": dm.tolist(),
        "total_volume": (d.total_volume[0] * scale).tolist(),
        "area_gradient": (d.area_gradient[0] * scale).tolist(),
        "leakage": (d.leakage[0] * scale).tolist(),
    }


def hydraulic_arm(arm: str = "pendulum", **kw: Any) -> HydraulicArm:
    if arm == "arm2":
        sizes: Dict[str, Any] = arm2_sizing()
        sizes.update(kw)
        return HydraulicArm(Arm2(), **sizes)
    return HydraulicArm(**kw)


def scenario(duration: float = DURATION, arm: str = "pendulum") -> Scenario:
    return Scenario(
        name="hydraulic",
        reference=reference(arm),
        duration=duration,
        Ts=TS,
        sensor_noise_q=SIGMA_Q,
        sensor_noise_dq=SIGMA_DQ,
        settling_time=SETTLING,
    )


def q_start(arm: str = "pendulum") -> np.ndarray:
    return np.array([0.0, AMPLITUDE]) if arm == "arm2" else np.array([0.0])


def controller(design: str, law: str = "ditsmpc", arm: str = "pendulum", **plant: float) -> Controller:
    if design == "rigid":
        return Controller.stable(law, hydraulic_arm(arm, pressure_loop=PRESSURE_LOOP, model="rigid", **plant))
    p = hydraulic_arm(arm, **plant)
    if design == "full":
        return Controller.stable(law, p)
    s, u = p.equilibrium(q_start(arm))
    a, b = p.discretize(s, u, TS)
    c = sliding_surface(a, b, np.repeat(np.array(SURFACE_WEIGHTS), p.n_joints))
    return Controller.stable(law, p, output_matrix=c.tolist())


def saturation(design: str, plant: HydraulicArm, tau: np.ndarray) -> float:
    """The fraction of steps in which some joint's input asks more than its actuator can give: a
    valve command beyond the travel, or a torque command beyond ``D_m P_s``."""
    n = plant.n_joints
    tau = np.asarray(tau).reshape(-1, n)
    limit = np.ones(n) if design != "rigid" else np.asarray(plant.displacement) * np.asarray(plant.supply_pressure)
    return float(np.mean(np.any(np.abs(tau) >= limit, axis=1))) if len(tau) else 0.0


def cell(design: str, plant: Dict[str, float], seeds: int, law: str = "ditsmpc", arm: str = "pendulum") -> Dict[str, Any]:
    start = time.perf_counter()
    ctrl = controller(design, law, arm, **plant)
    p = ctrl.plant
    zeros = np.abs(np.asarray(ctrl.diagnostics(q_start(arm))["zero_dynamics"]))
    res = monte_carlo(ctrl, scenario(arm=arm), seeds, progress=False)
    ok = np.asarray(res.success)
    med = lambda v: float(np.median(np.asarray(v)[ok])) if ok.any() else None  # noqa: E731
    failed_steps = np.asarray(res.failed_step)[~ok]
    # One run of each kind replayed with its time series: the first seed that failed (its
    # message, its input saturation before failing) and the first that completed.
    why: Optional[Dict[str, Any]] = None
    if (~ok).any():
        seed = int(np.asarray(res.seed)[~ok][0])
        run = simulate(ctrl, scenario(arm=arm), seed=seed)
        tau = np.asarray(run.tau)
        why = {"seed": seed, "message": run.message, "input_saturated": saturation(design, p, tau),
               "last_abs_q": float(np.max(np.abs(np.asarray(run.q)[-1]))) if len(run.q) else None}
    sat_ok = None
    if ok.any():
        run = simulate(ctrl, scenario(arm=arm), seed=int(np.asarray(res.seed)[ok][0]))
        sat_ok = saturation(design, p, np.asarray(run.tau))
    beta = float(p.bulk_modulus[0])
    m = np.diag(p.mass_matrix(q_start(arm)))
    omega_h = float(np.max(np.sqrt(4 * np.asarray(p.bulk_modulus) * np.asarray(p.displacement) ** 2
                                   / (np.asarray(p.total_volume) * m))))
    return {
        "arm": arm,
        "law": law,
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


def stem(arm: str = "pendulum", laws: List[str] = LAWS) -> str:
    """The output files' stem: ``hydraulic`` for the one-joint DITSMPC study, else with the arm
    and the laws."""
    if arm == "pendulum" and list(laws) == LAWS:
        return "hydraulic"
    return "_".join(["hydraulic", arm] + ([] if list(laws) == LAWS else list(laws)))


def main(out: str = "docs", seeds: int = 1000, designs: List[str] = DESIGNS, progress: bool = True,
         plants: Optional[List[Dict[str, float]]] = None, arm: str = "pendulum",
         laws: List[str] = LAWS) -> List[Dict[str, Any]]:
    rows = []
    for plant in plants if plants is not None else conditions(arm):
        for law in laws:
            for d in designs:
                row = cell(d, plant, seeds, law, arm)
                rows.append(row)
                if progress:
                    print(f"{arm} {plant}, {law} {d}: divergence {row['divergence_rate']:.3f}, "
                          f"max|e| {row['max_abs_error']} ({row['seconds']:.1f} s)", flush=True)
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / f"{stem(arm, laws)}_results.json").write_text(json.dumps(rows, indent=1))
    (Path(out) / f"{stem(arm, laws)}_table.md").write_text(table(rows) + "\n")
    return rows


def table(rows: List[Dict[str, Any]]) -> str:
    """The study's Markdown table (metrics: medians over the runs that completed)."""
    lines = [
        "| beta_e (Pa) | P_s (Pa) | omega_h Ts | law | design | largest zero | divergence | failed at (median, s) | input saturated (first failure) | MSE (rad^2) | IAFV | max abs e (rad) |",
        "|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        fmt = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
        failed = r["median_failure_time_s"]
        why = r["first_failure"]
        sat = "-" if why is None else f"{why['input_saturated']:.2f}"
        lines.append(
            f"| {r['bulk_modulus']:.3g} | {r['supply_pressure']:.3g} | {r['omega_h_ts']:.3g} | {r.get('law', 'ditsmpc')} | {r['design']} | "
            f"{r['largest_zero']:.3g} | {r['divergence_rate']:.3f} | {'-' if failed is None else f'{failed:.2f}'} | "
            f"{sat} | {fmt(r['mse'])} | {fmt(r['iafv'])} | {fmt(r['max_abs_error'])} |"
        )
    return "\n".join(lines)


