"""``python -m ditsmpc study compliance``: DITSMPC on the flexible-joint arm as the joint stiffness
falls, with the designs of issue 14 (docs/COMPLIANCE.md).

Setup (assumptions of this study, not from the paper): the paper's 2-DOF arm (eqs. 83-85) as the
links, Spong's flexible joints (``ditsmpc.FlexibleJointArm``) with reflected rotor inertia
``B = 0.5`` kg m^2 per joint and the stiffness ``K`` chosen so that the fastest joint mode of the
linearization at the initial reference point has ``omega Ts`` in ``OMEGA_TS``; joint damping
``D`` for a damping ratio ``ZETA`` of that mode; ``Ts = 0.01`` s; reference
``q_r = [A sin w t, A cos w t]`` (``A = 0.5`` rad, ``w = 1`` rad/s), ``DURATION`` s, settling
``SETTLING`` s; white torque noise ``SIGMA`` (paper_main's); the stable preset of DITSMPC (model
along the reference, lead output ``kappa = 0.02`` s); the plant starts on the reference with the
motors preloaded (``theta = q + K^-1 G(q)``) and chooses its own RK4 substeps.

Designs:

- ``rigid`` (a): the law on the rigid model with ``M + B`` (``model="rigid"``), link output.
- ``full`` (b): the law on the full linearized model with the link output ``q + kappa q'``: the
  negative control (sampling zeros outside the unit circle).
- ``surface`` (c): the full model with an output ``y = C s`` of relative degree one designed in
  regular form: ``T`` orthogonal with ``T B = [0; B2]``, ``x2 = -L x1`` with ``L`` the discrete
  LQ gain of ``(A11, A12)`` (weights ``SURFACE_WEIGHTS`` on ``[q, theta, q', theta']``), so that
  the zero dynamics are ``eig(A11 - A12 L)``, inside the unit circle; ``C`` is normalised so
  that its ``q`` block is the identity. Designed at the initial reference point.
- ``composite`` (d): (a) plus the damping term ``K_v (theta' - q')`` on the motor, with ``K_v``
  for a damping ratio ``ZETA_V`` of the motor against a locked link (``K_v = 2 zeta_v
  sqrt(K B) - D``), idealised as a continuous inner loop.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
from scipy.linalg import solve_discrete_are

from ditsmpc import Arm2, Controller, FlexibleJointArm, Scenario, Sinusoids
from ditsmpc.batch import monte_carlo

TS = 0.01
DURATION = 5.0
SETTLING = 1.0
SIGMA = 0.025
AMPLITUDE = 0.5
OMEGA = 1.0
ROTOR_INERTIA = 0.5
ZETA = 0.02
ZETA_V = 0.7
#: The issue's range 0.05 to 3, and 10 and 30 to find where the rigid design starts to work.
OMEGA_TS = [0.05, 0.1, 0.3, 1.0, 2.0, 3.0, 10.0, 30.0]
DESIGNS = ["rigid", "full", "surface", "composite"]
#: Weights of the surface's LQ design on ``[q, theta, q', theta']`` (per joint).
SURFACE_WEIGHTS = (1.0, 1e-2, 1e-3, 1e-5)
LAWS = ["ditsmpc"]


def scenario(sigma: float = SIGMA, duration: float = DURATION) -> Scenario:
    return Scenario(
        name="compliance",
        reference=Sinusoids([[(AMPLITUDE, OMEGA, 0.0)], [(AMPLITUDE, OMEGA, math.pi / 2)]]),
        duration=duration,
        Ts=TS,
        torque_noise_sigma=sigma,
        settling_time=SETTLING,
    )


def q_start() -> np.ndarray:
    return np.array([0.0, AMPLITUDE])


def fastest_mode(plant: FlexibleJointArm, q: np.ndarray) -> float:
    """The largest |eigenvalue| of the continuous linearization at the equilibrium of ``q``."""
    s, u = plant.equilibrium(q)
    a, _ = plant.jacobians(s, u)
    return float(np.abs(np.linalg.eigvals(a)).max())


def plant_for(omega_ts: float, **kw: Any) -> FlexibleJointArm:
    """The flexible arm whose fastest joint mode at the start has ``omega Ts = omega_ts``."""
    q = q_start()
    k = 1e4
    for _ in range(30):
        p = FlexibleJointArm(Arm2(), stiffness=k, damping=0.0, rotor_inertia=ROTOR_INERTIA)
        ratio = omega_ts / (fastest_mode(p, q) * TS)
        k *= ratio**2
        if abs(ratio - 1.0) < 1e-10:
            break
    mu = 1.0 / ROTOR_INERTIA + np.trace(np.linalg.inv(Arm2().mass_matrix(q)))
    damping = 2.0 * ZETA * math.sqrt(k / mu)
    return FlexibleJointArm(Arm2(), stiffness=k, damping=damping, rotor_inertia=ROTOR_INERTIA, **kw)


def sliding_surface(a: np.ndarray, b: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """An output ``C`` (m x n) of relative degree one whose discrete zero dynamics are
    ``eig(A11 - A12 L)`` of the regular form, ``L`` the LQ gain of ``(A11, A12)``."""
    n, m = b.shape
    qf, _ = np.linalg.qr(b, mode="complete")
    t = np.vstack([qf[:, m:].T, qf[:, :m].T])  # T B = [0; B2]
    ah = t @ a @ t.T
    a11, a12 = ah[: n - m, : n - m], ah[: n - m, n - m :]
    t1 = t[: n - m]
    q1 = t1 @ np.diag(weights) @ t1.T
    r1 = t[n - m :] @ np.diag(weights) @ t[n - m :].T
    p = solve_discrete_are(a11, a12, q1, r1)
    gain = np.linalg.solve(r1 + a12.T @ p @ a12, a12.T @ p @ a11)
    c = np.hstack([gain, np.eye(m)]) @ t
    return np.linalg.solve(c[:, :m], c)


def controller(design: str, omega_ts: float, law: str = "ditsmpc") -> Controller:
    if design in ("rigid", "composite"):
        kv = 0.0
        if design == "composite":
            p0 = plant_for(omega_ts)
            kv = np.maximum(2.0 * ZETA_V * np.sqrt(p0.stiffness * p0.rotor_inertia) - p0.damping, 0.0)
        return Controller.stable(law, plant_for(omega_ts, model="rigid", deflection_damping=kv))
    plant = plant_for(omega_ts)
    if design == "full":
        return Controller.stable(law, plant)
    s, u = plant.equilibrium(q_start())
    a, b = plant.discretize(s, u, TS)
    weights = np.repeat(np.array(SURFACE_WEIGHTS), plant.n_joints)
    c = sliding_surface(a, b, weights)
    return Controller.stable(law, plant, output_matrix=c.tolist())


def cell(design: str, omega_ts: float, seeds: int, law: str = "ditsmpc") -> Dict[str, Any]:
    start = time.perf_counter()
    ctrl = controller(design, omega_ts, law)
    plant = ctrl.plant
    zeros = np.abs(np.asarray(ctrl.diagnostics(q_start())["zero_dynamics"]))
    q = q_start()
    deflection = plant.gravity(q) / plant.stiffness
    res = monte_carlo(ctrl, scenario(), seeds, progress=False)
    ok = np.asarray(res.success)
    med = lambda v: float(np.median(np.asarray(v)[ok])) if ok.any() else None  # noqa: E731
    failed_steps = np.asarray(res.failed_step)[~ok]
    return {
        "law": law,
        "design": design,
        "omega_ts": omega_ts,
        "stiffness": float(plant.stiffness[0]),
        "damping": float(plant.damping[0]),
        "deflection_rad": [float(x) for x in deflection],
        "largest_zero": float(zeros.max()),
        "seeds": int(len(ok)),
        "divergence_rate": float(1.0 - ok.mean()),
        "mse": med(res.mse),
        "iafv": med(res.iafv),
        "max_abs_error": med(res.max_abs_error),
        "max_abs_error_worst": float(np.max(np.asarray(res.max_abs_error)[ok])) if ok.any() else None,
        "median_failure_time_s": float(np.median(failed_steps) * TS) if len(failed_steps) else None,
        "seconds": time.perf_counter() - start,
    }


def stem(laws: List[str] = LAWS) -> str:
    """The output files' stem: ``compliance`` for the DITSMPC study, else with the laws."""
    return "compliance" if list(laws) == LAWS else "_".join(["compliance"] + list(laws))


def main(out: str = "docs", seeds: int = 1000, omega_ts: List[float] = OMEGA_TS, designs: List[str] = DESIGNS,
         progress: bool = True, laws: List[str] = LAWS) -> List[Dict[str, Any]]:
    rows = []
    for w in omega_ts:
        for law in laws:
            for d in designs:
                row = cell(d, w, seeds, law)
                rows.append(row)
                if progress:
                    print(f"omega Ts = {w:g}, {law} {d}: divergence {row['divergence_rate']:.3f}, "
                          f"max|e| {row['max_abs_error']} ({row['seconds']:.1f} s)", flush=True)
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / f"{stem(laws)}_results.json").write_text(json.dumps(rows, indent=1))
    (Path(out) / f"{stem(laws)}_table.md").write_text(table(rows) + "\n")
    return rows


def table(rows: List[Dict[str, Any]]) -> str:
    """The study's Markdown table (metrics: medians over the runs that completed)."""
    lines = [
        "| omega Ts | K (N m/rad) | static deflection (rad) | law | design | largest zero | divergence | failed at (median, s) | MSE (rad^2) | IAFV | max abs e (rad) |",
        "|---:|---:|---:|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        fmt = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
        failed = r["median_failure_time_s"]
        lines.append(
            f"| {r['omega_ts']:g} | {r['stiffness']:.4g} | {max(abs(x) for x in r['deflection_rad']):.3g} | {r.get('law', 'ditsmpc')} | {r['design']} | "
            f"{r['largest_zero']:.3g} | {r['divergence_rate']:.3f} | {'-' if failed is None else f'{failed:.2f}'} | "
            f"{fmt(r['mse'])} | {fmt(r['iafv'])} | {fmt(r['max_abs_error'])} |"
        )
    return "\n".join(lines)
