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
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np

from ditsmpc import Controller, Scenario, Sinusoids, simulate

TS = 0.01
DURATION = 10.0
SETTLING = 2.0
SIGMA = 0.025
OMEGAS = [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0]
RATE_FACTOR = 3.0
TRANSIENT = 0.5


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


def gravity_max(omega: float) -> np.ndarray:
    """The largest |G_j(q_r(t))| along the reference (the core's gravity)."""
    plant = Controller.stable("ditsmpc").plant
    q = reference_q(omega)[:: max(1, int(0.02 / TS))]
    return np.max(np.abs(np.array([plant.gravity(x) for x in q])), axis=0)


def choose_limits() -> Dict[str, Any]:
    """The reference speed and limits by the rule in the module's docstring."""
    tried = []
    for omega in OMEGAS:
        res = simulate(Controller.stable("ditsmpc"), scenario(omega, sigma=0.0), 0)
        if not res.success:
            tried.append({"omega": omega, "unconstrained": res.message})
            continue
        peak = np.max(np.abs(res.tau[int(TRANSIENT / TS):]), axis=0)
        g = gravity_max(omega)
        tau_max = np.maximum(1.1 * g, peak / 1.45)
        ratio = peak / tau_max
        steps = np.abs(np.diff(res.tau, axis=0))[int(TRANSIENT / TS):]
        dtau = RATE_FACTOR * np.max(steps, axis=0)
        tried.append({"omega": omega, "peak": peak.tolist(), "gravity_max": g.tolist(), "ratio": ratio.tolist()})
        if np.any((ratio >= 1.3) & (ratio <= 1.6)):
            return {"omega": omega, "tau_max": tau_max.tolist(), "dtau_max": dtau.tolist(), "peak": peak.tolist(),
                    "gravity_max": g.tolist(), "ratio": ratio.tolist(), "tried": tried}
    raise RuntimeError(f"no reference speed in {OMEGAS} meets the rule: {tried}")


def configurations(limits: Dict[str, Any], p2: float) -> List[Tuple[str, str, Dict[str, Any]]]:
    """(label, method, keywords) of every compared controller."""
    lim = {"tau_max": limits["tau_max"], "dtau_max": limits["dtau_max"]}
    ys = [4500.0, 1.0, 1e-3, 1e-6, 1e3 * p2, 1e2 * p2, 1e1 * p2, p2]
    out: List[Tuple[str, str, Dict[str, Any]]] = []
    for y in ys:
        out.append((f"ditsmpc constrained Y={y:.3g}", "ditsmpc", {**lim, "Y": y, "constrained": True}))
        out.append((f"ditsmpc clipped Y={y:.3g}", "ditsmpc", {**lim, "Y": y}))
        out.append((f"ditsmpc unlimited Y={y:.3g}", "ditsmpc", {"Y": y}))
    for law in ("ditsmc", "aditsmc", "ctc"):
        out.append((f"{law} clipped", law, dict(lim)))
    return out


def _run(args: Tuple[str, Dict[str, Any], float, int, List[float], List[float]]) -> Dict[str, Any]:
    method, kw, omega, seed, tau_max, dtau_max = args
    c = Controller.stable(method, **kw)
    res = simulate(c, scenario(omega), seed)
    tau = res.tau
    tm, dm = np.asarray(tau_max), np.asarray(dtau_max)
    g0 = c.plant.gravity(reference_q(omega)[0])
    prev = np.vstack([g0[None, :], tau[:-1]]) if len(tau) else tau
    viol = float(np.max(np.abs(tau) - tm, initial=0.0)) if len(tau) else 0.0
    rate = float(np.max(np.abs(tau - prev) - dm, initial=0.0)) if len(tau) else 0.0
    on = float(np.mean(res.active_constraints > 0)) if len(tau) else 0.0
    return {"seed": seed, "success": bool(res.success), "mse": res.mse, "max_abs_error": res.max_abs_error,
            "iafv": res.iafv, "violation": max(viol, 0.0), "rate_violation": max(rate, 0.0), "on_bound": on}


def run(out: str, seeds: int, workers: int = 2, progress: bool = True) -> Dict[str, Any]:
    start = time.perf_counter()
    limits = choose_limits()
    d = Controller.stable("ditsmpc").diagnostics([0.0, 1.0])
    cb = np.asarray(d["CB"])
    p2 = float(np.linalg.norm(0.975 * cb) ** 2)
    configs = configurations(limits, p2)
    rows: List[Dict[str, Any]] = []
    per_seed: Dict[str, List[Dict[str, Any]]] = {}
    ctx = mp.get_context("fork")
    with ctx.Pool(workers) as pool:
        for label, method, kw in configs:
            t0 = time.perf_counter()
            jobs = [(method, kw, limits["omega"], s, limits["tau_max"], limits["dtau_max"]) for s in range(seeds)]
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
                print(f"{label:34s} diverged {100 * row['divergence_rate']:5.1f}%  MSE {row['mse_median']:.4g}  "
                      f"max|e| {row['max_abs_error_median']:.4g}  IAFV {row['iafv_median']:.4g}  "
                      f"viol {row['max_violation']:.3g}/{row['max_rate_violation']:.3g}  on bound {row['on_bound_mean']:.3f}  "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
    # Paired comparison per Y: constrained against clipped on the same seeds.
    paired = []
    for label, _, kw in configs:
        if "constrained" not in label:
            continue
        other = label.replace("constrained", "clipped")
        a, b = per_seed[label], per_seed[other]
        both = [(x, y) for x, y in zip(a, b) if x["success"] and y["success"]]
        if not both:
            continue
        ratio = [x["mse"] / y["mse"] for x, y in both if y["mse"] > 0]
        paired.append({
            "Y": kw["Y"], "seeds_both_ok": len(both),
            "mse_ratio_median": float(np.median(ratio)) if ratio else float("nan"),
            "max_abs_error_ratio_median": float(np.median([x["max_abs_error"] / y["max_abs_error"] for x, y in both if y["max_abs_error"] > 0])),
            "iafv_ratio_median": float(np.median([x["iafv"] / y["iafv"] for x, y in both if y["iafv"] > 0])),
            "fraction_constrained_better_mse": float(np.mean([x["mse"] < y["mse"] for x, y in both])),
        })
    result = {"setup": {"Ts": TS, "duration": DURATION, "settling_time": SETTLING, "sigma": SIGMA, "seeds": seeds,
                        "p2": p2, "limits": limits}, "rows": rows, "paired": paired,
              "seconds": time.perf_counter() - start}
    Path(out).mkdir(parents=True, exist_ok=True)
    Path(out, "constraints_results.json").write_text(json.dumps(result, indent=1))
    Path(out, "constraints_table.md").write_text(table(result))
    return result


def _fmt(v: float) -> str:
    return "n/a" if v != v else f"{v:.3g}"


def table(result: Dict[str, Any]) -> str:
    lines = ["| configuration | diverged | MSE median (rad^2) | max abs e median (rad) | IAFV median (N m) | max tau violation (N m) | max rate violation (N m) | steps on a bound |",
             "|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['label']} | {100 * r['divergence_rate']:.1f} % | {_fmt(r['mse_median'])} | {_fmt(r['max_abs_error_median'])} | "
                     f"{_fmt(r['iafv_median'])} | {_fmt(r['max_violation'])} | {_fmt(r['max_rate_violation'])} | {_fmt(r['on_bound_mean'])} |")
    lines += ["", "| Y | seeds (both ran) | MSE constrained / clipped (median of per-seed ratios) | max abs e ratio | IAFV ratio | seeds where constrained has lower MSE |",
              "|---|---|---|---|---|---|"]
    for p in result["paired"]:
        lines.append(f"| {p['Y']:.3g} | {p['seeds_both_ok']} | {_fmt(p['mse_ratio_median'])} | {_fmt(p['max_abs_error_ratio_median'])} | "
                     f"{_fmt(p['iafv_ratio_median'])} | {100 * p['fraction_constrained_better_mse']:.1f} % |")
    return "\n".join(lines) + "\n"


def main(out: str, seeds: int, progress: bool = True, workers: int = 2) -> Dict[str, Any]:
    return run(out, seeds, workers=workers, progress=progress)


__all__ = ["main", "run", "table", "choose_limits", "scenario"]
