"""``python -m ditsmpc study constraints``: torque and rate limits inside DITSMPC's predictive QP
against clipping after the law (docs/CONSTRAINTS.md).

Setup (assumptions of this study, not from the paper): the 2-DOF arm of eqs. 83-85, the stable
preset (model along the reference, lead output kappa = 0.02 s, true integral), ``Ts = 0.01`` s,
reference ``q_r = [sin w t, cos w t]`` with the smallest ``w`` of ``OMEGAS`` for which the
unconstrained law's peak torque (noise-free run, after the start-up transient of the first
``TRANSIENT`` s, whose first-step spike is not a property of the reference) exceeds ``tau_max`` by 30-60 % on at least
one joint while ``tau_max >= 1.1`` times the largest gravity torque along the reference, where
``tau_max_j = max(1.1 G_max_j, peak_j / 1.45)``; ``dtau_max_j`` = ``RATE_FACTOR`` = 3 times the
unconstrained law's largest torque step after the first ``TRANSIENT`` s (noise-free): it binds
at the start (from the gravity torque) and while a saturated loop recovers, not along the
regular motion (0.8 to 2 times made every limited configuration lose the reference, probed by
hand on seed 0). White torque noise
``sigma = 0.025`` N m (paper_main's), ``DURATION`` s, settling 2 s, seeds 0..K-1, every run
recorded. Per configuration: divergence rate, medians of MSE, max |e| after settling and
IAFV, the largest violation of ``tau_max`` and of ``dtau_max`` by the applied torque over every
step of every run (``tau(-1)`` = gravity at the initial position), and the mean fraction of
steps with a bound active.

The constrained law runs with both nominal ``u_eq`` sequences of its QP's rows
(``nominal``, ``_core.NOMINAL_SEQUENCES``): ``frozen`` (``u_eq(t)`` at every predicted move) and
``rolled`` (eq. 16 rolled forward on the linear model with ``u_mp = 0``); the paired table
compares each with clipping and ``rolled`` with ``frozen`` on the same seeds.

``--robot puma560``: the same rule on ``robots.puma560(geared=True)`` (stable preset, 6 s runs,
settling 1 s, torque noise 0.1 N m: ``study_serial``'s set-up), reference ``q_r = home + a
sin(w t + 0.5 i)`` per joint ``i`` with ``study_serial``'s home posture and ``a = 0.2`` rad,
``w`` the smallest of ``PUMA_OMEGAS`` that meets the rule. No published torque limits of the
PUMA 560 were found (docs/MULTI_DOF.md), so the limits are the rule's, on the three arm joints
only (``PUMA_LIMITED``): the wrist's gravity torques and peaks lie below the torque noise, and
its joints get ``UNLIMITED``. Fewer cells than on the 2-DOF arm (``PUMA_Y_FACTORS``), every one
over all seeds.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ditsmpc import Controller, Scenario, Sinusoids, _core, robots, simulate

TS = 0.01
DURATION = 10.0
SETTLING = 2.0
SIGMA = 0.025
OMEGAS = [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0]
RATE_FACTOR = 3.0
TRANSIENT = 0.5
NOMINALS = tuple(_core.NOMINAL_SEQUENCES)

PUMA_HOME = [0.0, -0.6, 0.9, 0.0, 0.5, 0.0]
PUMA_AMPLITUDE = 0.2
PUMA_OMEGAS = [1.5, 2.0, 3.0, 4.0]
PUMA_DURATION = 6.0
PUMA_SETTLING = 1.0
PUMA_SIGMA = 0.1
#: ``Y`` of the PUMA cells as multiples of its ``||lambda1 CB||^2`` (and Table 1's 4500).
PUMA_Y_FACTORS = [1e1, 1.0]
#: The PUMA joints the rule limits (the arm joints); the wrist's gravity torques (< 0.03 N m)
#: and peaks (about 0.1 N m) lie below the study's torque noise, so its joints get ``UNLIMITED``.
PUMA_LIMITED = 3
UNLIMITED = 1e9

_PLANTS: Dict[str, Any] = {}


def plant(robot: str) -> Any:
    """The study's arm (``None``: the 2-DOF arm of the presets), made once per process."""
    if robot == "arm2":
        return None
    if robot not in _PLANTS:
        _PLANTS[robot] = robots.puma560(geared=True)
    return _PLANTS[robot]


def make(robot: str, method: str, **kw: Any) -> Any:
    arm = plant(robot)
    return Controller.stable(method, **kw) if arm is None else Controller.stable(method, plant=arm, **kw)


def puma_scenario(omega: float, sigma: float = PUMA_SIGMA) -> Scenario:
    terms = [[(PUMA_AMPLITUDE, omega, 0.5 * i)] for i in range(len(PUMA_HOME))]
    return Scenario(name=f"puma_sin_{omega:g}", reference=Sinusoids(terms, offset=PUMA_HOME), duration=PUMA_DURATION,
                    Ts=TS, torque_noise_sigma=sigma, settling_time=PUMA_SETTLING)


def puma_reference_q(omega: float) -> np.ndarray:
    t = np.arange(0, round(PUMA_DURATION / TS) + 1) * TS
    return np.stack([h + PUMA_AMPLITUDE * np.sin(omega * t + 0.5 * i) for i, h in enumerate(PUMA_HOME)], axis=1)


def robot_scenario(robot: str, omega: float, sigma: Optional[float] = None) -> Scenario:
    if robot == "arm2":
        return scenario(omega) if sigma is None else scenario(omega, sigma=sigma)
    return puma_scenario(omega) if sigma is None else puma_scenario(omega, sigma=sigma)


def robot_reference_q(robot: str, omega: float) -> np.ndarray:
    return reference_q(omega) if robot == "arm2" else puma_reference_q(omega)


def scenario(omega: float, sigma: float = SIGMA, duration: float = DURATION) -> Scenario:
    return Scenario(
        name=f"sin_cos_{omega:g}",
        reference=Sinusoids([[(1.0, omega, 0.0)], [(1.0, omega, math.pi / 2)]]),
        duration=duration,
        Ts=TS,
        torque_noise_sigma=sigma,
        settling_time=SETTLING,
    )


def reference_q(omega: float, duration: float = DURATION) -> np.ndarray:
    t = np.arange(0, round(duration / TS) + 1) * TS
    return np.stack([np.sin(omega * t), np.cos(omega * t)], axis=1)


def gravity_max(omega: float, robot: str = "arm2") -> np.ndarray:
    """The largest |G_j(q_r(t))| along the reference (the core's gravity)."""
    arm = make(robot, "ditsmpc").plant
    q = robot_reference_q(robot, omega)[:: max(1, int(0.02 / TS))]
    return np.max(np.abs(np.array([arm.gravity(x) for x in q])), axis=0)


def choose_limits(robot: str = "arm2") -> Dict[str, Any]:
    """The reference speed and limits by the rule in the module's docstring."""
    tried = []
    for omega in OMEGAS if robot == "arm2" else PUMA_OMEGAS:
        res = simulate(make(robot, "ditsmpc"), robot_scenario(robot, omega, sigma=0.0), 0)
        if not res.success:
            tried.append({"omega": omega, "unconstrained": res.message})
            continue
        peak = np.max(np.abs(res.tau[int(TRANSIENT / TS):]), axis=0)
        g = gravity_max(omega, robot)
        tau_max = np.maximum(1.1 * g, peak / 1.45)
        steps = np.abs(np.diff(res.tau, axis=0))[int(TRANSIENT / TS):]
        dtau = RATE_FACTOR * np.max(steps, axis=0)
        if robot != "arm2":
            tau_max[PUMA_LIMITED:] = UNLIMITED
            dtau[PUMA_LIMITED:] = UNLIMITED
        ratio = peak / tau_max
        tried.append({"omega": omega, "peak": peak.tolist(), "gravity_max": g.tolist(), "ratio": ratio.tolist()})
        if np.any((ratio >= 1.3) & (ratio <= 1.6)):
            return {"omega": omega, "tau_max": tau_max.tolist(), "dtau_max": dtau.tolist(), "peak": peak.tolist(),
                    "gravity_max": g.tolist(), "ratio": ratio.tolist(), "tried": tried}
    raise RuntimeError(f"no reference speed meets the rule: {tried}")


def configurations(limits: Dict[str, Any], p2: float, robot: str = "arm2") -> List[Tuple[str, str, Dict[str, Any]]]:
    """(label, method, keywords) of every compared controller. The frozen constrained rows keep
    their earlier label (``ditsmpc constrained Y=...``)."""
    lim = {"tau_max": limits["tau_max"], "dtau_max": limits["dtau_max"]}
    if robot == "arm2":
        ys = [4500.0, 1.0, 1e-3, 1e-6, 1e3 * p2, 1e2 * p2, 1e1 * p2, p2]
        others = ("ditsmc", "aditsmc", "ctc")
    else:
        ys = [4500.0] + [f * p2 for f in PUMA_Y_FACTORS]
        others = ("aditsmc", "ctc")
    out: List[Tuple[str, str, Dict[str, Any]]] = []
    for y in ys:
        for nominal in NOMINALS:
            tag = "" if nominal == "frozen" else f" {nominal}"
            out.append((f"ditsmpc constrained{tag} Y={y:.3g}", "ditsmpc", {**lim, "Y": y, "constrained": True, "nominal": nominal}))
        out.append((f"ditsmpc clipped Y={y:.3g}", "ditsmpc", {**lim, "Y": y}))
        out.append((f"ditsmpc unlimited Y={y:.3g}", "ditsmpc", {"Y": y}))
    for law in others:
        out.append((f"{law} clipped", law, dict(lim)))
    return out


def _run(args: Tuple[str, str, Dict[str, Any], float, int, List[float], List[float]]) -> Dict[str, Any]:
    robot, method, kw, omega, seed, tau_max, dtau_max = args
    c = make(robot, method, **kw)
    res = simulate(c, robot_scenario(robot, omega), seed)
    tau = res.tau
    tm, dm = np.asarray(tau_max), np.asarray(dtau_max)
    g0 = c.plant.gravity(robot_reference_q(robot, omega)[0])
    prev = np.vstack([g0[None, :], tau[:-1]]) if len(tau) else tau
    viol = float(np.max(np.abs(tau) - tm, initial=0.0)) if len(tau) else 0.0
    rate = float(np.max(np.abs(tau - prev) - dm, initial=0.0)) if len(tau) else 0.0
    on = float(np.mean(res.active_constraints > 0)) if len(tau) else 0.0
    return {"seed": seed, "success": bool(res.success), "mse": res.mse, "max_abs_error": res.max_abs_error,
            "iafv": res.iafv, "violation": max(viol, 0.0), "rate_violation": max(rate, 0.0), "on_bound": on}


def run(out: str, seeds: int, workers: int = 2, progress: bool = True, robot: str = "arm2") -> Dict[str, Any]:
    start = time.perf_counter()
    limits = choose_limits(robot)
    c0 = make(robot, "ditsmpc")
    d = c0.diagnostics([0.0, 1.0] if robot == "arm2" else PUMA_HOME)
    cb = np.asarray(d["CB"])
    p2 = float(np.linalg.norm(c0.config["lambda1"] * cb) ** 2)
    configs = configurations(limits, p2, robot)
    rows: List[Dict[str, Any]] = []
    per_seed: Dict[str, List[Dict[str, Any]]] = {}
    ctx = mp.get_context("fork")
    with ctx.Pool(workers) as pool:
        for label, method, kw in configs:
            t0 = time.perf_counter()
            jobs = [(robot, method, kw, limits["omega"], s, limits["tau_max"], limits["dtau_max"]) for s in range(seeds)]
            runs = pool.map(_run, jobs, chunksize=max(1, seeds // (8 * workers)))
            per_seed[label] = runs
            ok = [r for r in runs if r["success"]]
            med = lambda k: float(np.median([r[k] for r in ok])) if ok else float("nan")  # noqa: E731
            row = {
                "label": label, "method": method, "keywords": {k: v for k, v in kw.items() if k not in ("tau_max", "dtau_max")},
                "divergence_rate": 1.0 - len(ok) / len(runs), "mse_median": med("mse"),
                "max_abs_error_median": med("max_abs_error"), "iafv_median": med("iafv"),
                "max_violation": max(r["violation"] for r in ok) if ok else float("nan"),
                "max_rate_violation": max(r["rate_violation"] for r in ok) if ok else float("nan"),
                "on_bound_mean": float(np.mean([r["on_bound"] for r in ok])) if ok else float("nan"),
            }
            rows.append(row)
            if progress:
                print(f"{label:42s} diverged {100 * row['divergence_rate']:5.1f}%  MSE {row['mse_median']:.4g}  "
                      f"max|e| {row['max_abs_error_median']:.4g}  IAFV {row['iafv_median']:.4g}  "
                      f"viol {row['max_violation']:.3g}/{row['max_rate_violation']:.3g}  on bound {row['on_bound_mean']:.3f}  "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
    # Paired comparisons per Y on the same seeds: each nominal sequence against clipping, and
    # rolled against frozen.
    paired = []
    for label, _, kw in configs:
        if "constrained" not in label:
            continue
        y_tag = label.split(" Y=")[1]
        others = [(f"ditsmpc clipped Y={y_tag}", "clipped")]
        if kw["nominal"] != "frozen":
            others.append((f"ditsmpc constrained Y={y_tag}", "constrained frozen"))
        for other, against in others:
            paired.append(_paired(label, other, against, kw, per_seed))
    paired = [p for p in paired if p]
    result = {"setup": {"robot": robot, "Ts": TS, "duration": DURATION if robot == "arm2" else PUMA_DURATION,
                        "settling_time": SETTLING if robot == "arm2" else PUMA_SETTLING,
                        "sigma": SIGMA if robot == "arm2" else PUMA_SIGMA, "seeds": seeds,
                        "p2": p2, "limits": limits}, "rows": rows, "paired": paired,
              "seconds": time.perf_counter() - start}
    stem = "constraints" if robot == "arm2" else f"constraints_{robot}"
    Path(out).mkdir(parents=True, exist_ok=True)
    Path(out, f"{stem}_results.json").write_text(json.dumps(result, indent=1))
    Path(out, f"{stem}_table.md").write_text(table(result))
    return result


def _paired(label: str, other: str, against: str, kw: Dict[str, Any], per_seed: Dict[str, List[Dict[str, Any]]]) -> Dict[str, Any]:
    """``label`` against ``other`` on the seeds where both ran ({} when none did)."""
    a, b = per_seed[label], per_seed[other]
    both = [(x, y) for x, y in zip(a, b) if x["success"] and y["success"]]
    if not both:
        return {}
    ratio = [x["mse"] / y["mse"] for x, y in both if y["mse"] > 0]
    return {
        "Y": kw["Y"], "nominal": kw["nominal"], "against": against, "seeds_both_ok": len(both),
        "mse_ratio_median": float(np.median(ratio)) if ratio else float("nan"),
        "max_abs_error_ratio_median": float(np.median([x["max_abs_error"] / y["max_abs_error"] for x, y in both if y["max_abs_error"] > 0])),
        "iafv_ratio_median": float(np.median([x["iafv"] / y["iafv"] for x, y in both if y["iafv"] > 0])),
        "fraction_constrained_better_mse": float(np.mean([x["mse"] < y["mse"] for x, y in both])),
    }


def _fmt(v: float) -> str:
    return "n/a" if v != v else f"{v:.3g}"


def table(result: Dict[str, Any]) -> str:
    lines = ["| configuration | diverged | MSE median (rad^2) | max abs e median (rad) | IAFV median (N m) | max tau violation (N m) | max rate violation (N m) | steps on a bound |",
             "|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['label']} | {100 * r['divergence_rate']:.1f} % | {_fmt(r['mse_median'])} | {_fmt(r['max_abs_error_median'])} | "
                     f"{_fmt(r['iafv_median'])} | {_fmt(r['max_violation'])} | {_fmt(r['max_rate_violation'])} | {_fmt(r['on_bound_mean'])} |")
    lines += ["", "| Y | constrained (nominal) | against | seeds (both ran) | MSE ratio (median of per-seed ratios) | max abs e ratio | IAFV ratio | seeds where the first has lower MSE |",
              "|---|---|---|---|---|---|---|---|"]
    for p in result["paired"]:
        lines.append(f"| {p['Y']:.3g} | {p['nominal']} | {p['against']} | {p['seeds_both_ok']} | {_fmt(p['mse_ratio_median'])} | {_fmt(p['max_abs_error_ratio_median'])} | "
                     f"{_fmt(p['iafv_ratio_median'])} | {100 * p['fraction_constrained_better_mse']:.1f} % |")
    return "\n".join(lines) + "\n"


def main(out: str, seeds: int, progress: bool = True, workers: int = 2, robot: str = "arm2") -> Dict[str, Any]:
    return run(out, seeds, workers=workers, progress=progress, robot=robot)


__all__ = ["main", "run", "table", "choose_limits", "scenario"]
