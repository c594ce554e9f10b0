"""``python -m ditsmpc study observers``: every law x every disturbance estimator x seven
disturbance classes on the main reference, 2-DOF arm (docs/OBSERVERS.md).

For each class and each seed a scenario is drawn (the white torque noise of ``paper_main`` is
always there; deterministic disturbances get a random amplitude, frequency, phase or time per
seed from ``numpy.random.default_rng([class index, seed])``), and every model-based law of the
stable preset runs it with every estimator (``ditsmpc.ESTIMATORS``), the computed-torque law
once as the model-exact baseline. Reported per cell: median and 5-95 % of MSE, IAFV and max |e|
after settling over the successful seeds, the divergence rate, and the estimate's own error on
every successful seed (``estimate_error`` of ``simulate`` / ``monte_carlo``, computed in the
Rust closed loop): the RMS over ``t >= settling`` of ``C D(t) - C D_hat(t)``, where
``C D(t) = y(t+1) - (C A s(t) + C B u(t))`` is the lumped disturbance the estimate stands for,
known exactly in simulation.

Assumptions of this study (not from the paper): 20 s runs on ``paper_main``'s reference (its
first 20 s), settling after 5 s, event times uniform in [8, 12] s, the amplitudes below.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

import ditsmpc
from ditsmpc import Controller, Disturbance, Scenario, StepDisturbance, monte_carlo, simulate

#: The per-seed quantities of a cell: the metrics the study reports and the estimate's error.
FIELDS = ("mse", "iafv", "max_abs_error", "estimate_error", "success")
from ditsmpc.scenarios import paper_main

DURATION = 20.0
SETTLING = 5.0
LAWS = ("ditsmc", "aditsmc", "ditsmpc")
#: Every class with how its seeds are drawn (the ``sources`` of each scenario say the same).
CLASSES: Dict[str, str] = {
    "noise": "paper_main's white torque noise only (sigma = 0.025 N m, calibrated against Table 2)",
    "sensor": "assumption: sensor noise N(0, (1e-4 rad)^2) on q and N(0, (1e-3 rad/s)^2) on q' besides the torque noise",
    "constant": "assumption: constant torque U(-10, 10) N m per joint",
    "sinusoid": "assumption: per joint a torque A sin(w t + phi), A ~ U(2, 10) N m, w ~ U(1, 10) rad/s, phi ~ U(0, 2 pi)",
    "step": "assumption: per joint a torque step U(-10, 10) N m at t ~ U(8, 12) s",
    "payload": "assumption: at t ~ U(8, 12) s the true arm's link-2 parameters q01, q02, g2 grow by a factor U(1.1, 1.5) "
    "(a payload at the tip; v q01 > q02^2 holds up to 1.56)",
    "friction": "assumption: viscous friction b ~ U(1, 5) N m s/rad and Coulomb friction c ~ U(0.5, 3) N m per joint in the true arm",
}


def scenario(kind: str, seed: int) -> Scenario:
    """The scenario of class ``kind`` for ``seed`` (the torque noise seed is ``seed`` too)."""
    rng = np.random.default_rng([list(CLASSES).index(kind), seed])
    base = paper_main.replace(name=f"observers_{kind}", duration=DURATION, settling_time=SETTLING,
                              sources=(("class", CLASSES[kind]),))
    if kind == "noise":
        return base
    if kind == "sensor":
        return base.replace(sensor_noise_q=1e-4, sensor_noise_dq=1e-3)
    if kind == "constant":
        return base.replace(constant_disturbance=tuple(rng.uniform(-10, 10, 2)))
    if kind == "sinusoid":
        return base.replace(sinusoidal_disturbances=tuple(
            Disturbance(j, float(rng.uniform(2, 10)), float(rng.uniform(1, 10)), float(rng.uniform(0, 2 * math.pi))) for j in range(2)))
    if kind == "step":
        return base.replace(step_disturbances=tuple(
            StepDisturbance(j, float(rng.uniform(-10, 10)), float(rng.uniform(8, 12))) for j in range(2)))
    if kind == "payload":
        arm = json.loads(ditsmpc.Arm2().to_json())
        factor = float(rng.uniform(1.1, 1.5))
        for name in ("q01", "q02", "g2"):
            arm[name] *= factor
        return base.replace(plant_change=(float(rng.uniform(8, 12)), json.dumps(arm)))
    if kind == "friction":
        return base.replace(friction_viscous=tuple(rng.uniform(1, 5, 2)), friction_coulomb=tuple(rng.uniform(0.5, 3, 2)))
    raise ValueError(kind)


def cells() -> List[Tuple[str, str]]:
    """(law, estimator) pairs: every model-based law with every estimator, then ``ctc``."""
    return [(law, est) for law in LAWS for est in ditsmpc.ESTIMATORS] + [("ctc", "-")]


def controller(law: str, estimator: str) -> Controller:
    if law == "ctc":
        return Controller.stable("ctc")
    return Controller.stable(law, estimator=estimator)


def run_cell(law: str, estimator: str, kind: str, seeds: int) -> Dict[str, np.ndarray]:
    """Per-seed metrics of one cell."""
    c = controller(law, estimator)
    if kind in ("noise", "sensor"):
        mc = monte_carlo(c, scenario(kind, 0), seeds, progress=False)
        return {k: np.asarray(getattr(mc, k)) for k in FIELDS}
    out: Dict[str, List[Any]] = {k: [] for k in FIELDS}
    for seed in range(seeds):
        res = simulate(c, scenario(kind, seed), seed=seed)
        for k in out:
            out[k].append(getattr(res, k))
    return {k: np.asarray(v) for k, v in out.items()}


def cell_row(m: Dict[str, np.ndarray], **labels: Any) -> Dict[str, Any]:
    """One row of the results: the labels, the seed count, the divergence rate and the
    summaries of the metrics and (for a law with an estimate) of the estimate's error over the
    successful seeds."""
    success = m["success"].astype(bool)
    row: Dict[str, Any] = {**labels, "seeds": int(len(success)), "divergence_rate": float(1.0 - np.mean(success))}
    for metric in ("mse", "iafv", "max_abs_error"):
        row[metric] = summary(m[metric], success)
    ok = success & np.isfinite(m["estimate_error"])
    if ok.any():
        row["estimate_error_rms"] = summary(m["estimate_error"], ok) | {"seeds": int(ok.sum())}
    return row


def summary(values: np.ndarray, success: np.ndarray) -> Dict[str, float]:
    ok = values[success]
    if len(ok) == 0:
        return {"median": math.nan, "p5": math.nan, "p95": math.nan}
    p5, med, p95 = np.percentile(ok, [5, 50, 95])
    return {"median": float(med), "p5": float(p5), "p95": float(p95)}


def main(out: str = "docs", seeds: int = 1000, progress: bool = True, with_figures: bool = True) -> List[Dict[str, Any]]:
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    rows: List[Dict[str, Any]] = []
    start = time.perf_counter()
    for kind in CLASSES:
        for law, est in cells():
            row = cell_row(run_cell(law, est, kind, seeds), **{"class": kind, "law": law, "estimator": est})
            rows.append(row)
            # After every cell, so that a stopped run keeps what it computed.
            (folder / "observers_results.json").write_text(json.dumps(rows, indent=1))
            if progress:
                print(f"[{time.perf_counter() - start:7.1f} s] {kind:9s} {law:8s} {est:7s} "
                      f"MSE {row['mse']['median']:.3e} IAFV {row['iafv']['median']:.3e} div {row['divergence_rate']:.3f} "
                      f"est err {row.get('estimate_error_rms', {}).get('median', math.nan):.3e}", flush=True)
    (folder / "observers_results.json").write_text(json.dumps(rows, indent=1))
    (folder / "observers_table.md").write_text(table(rows))
    if with_figures:
        figures(rows, folder)
    return rows


#: The PUMA 560 section: the geared arm and point-to-point reference of ``study_serial``
#: (docs/MULTI_DOF.md), the laws that track it under the stable preset, the classes below.
PUMA_LAWS = ("aditsmc", "ditsmpc")
PUMA_CLASSES: Dict[str, str] = {
    "noise": "study_serial's white torque noise only (sigma = 0.1 N m on every joint)",
    "sensor": "assumption: sensor noise N(0, (1e-4 rad)^2) on q and N(0, (1e-3 rad/s)^2) on q' besides the torque noise",
    "constant": "assumption: constant torque U(-5, 5) N m per joint",
    "sinusoid": "assumption: per joint A sin(w t + phi), A ~ U(1, 5) N m, w ~ U(1, 10) rad/s, phi ~ U(0, 2 pi)",
    "step": "assumption: per joint a torque step U(-5, 5) N m at t ~ U(2.5, 4) s",
}


def puma_scenario(kind: str, draw: int) -> Scenario:
    """The PUMA scenario of class ``kind`` for disturbance draw ``draw``
    (``numpy.random.default_rng([100 + class index, draw])``)."""
    from ditsmpc import study_serial

    rng = np.random.default_rng([100 + list(PUMA_CLASSES).index(kind), draw])
    base = study_serial.scenario(study_serial.references("puma560")["point-to-point"]).replace(
        name=f"observers_puma_{kind}", sources=(("class", PUMA_CLASSES[kind]),))
    n = 6
    if kind == "noise":
        return base
    if kind == "sensor":
        return base.replace(sensor_noise_q=1e-4, sensor_noise_dq=1e-3)
    if kind == "constant":
        return base.replace(constant_disturbance=tuple(rng.uniform(-5, 5, n)))
    if kind == "sinusoid":
        return base.replace(sinusoidal_disturbances=tuple(
            Disturbance(j, float(rng.uniform(1, 5)), float(rng.uniform(1, 10)), float(rng.uniform(0, 2 * math.pi))) for j in range(n)))
    if kind == "step":
        return base.replace(step_disturbances=tuple(
            StepDisturbance(j, float(rng.uniform(-5, 5)), float(rng.uniform(2.5, 4))) for j in range(n)))
    raise ValueError(kind)


def puma(seeds: int = 1000, noise_seeds: int = 20, progress: bool = True,
         partial: Optional[Path] = None) -> List[Dict[str, Any]]:
    """The PUMA 560 rows: per cell ``seeds`` runs; the noise classes as ``seeds`` noise seeds,
    the deterministic ones as ``seeds / noise_seeds`` disturbance draws x ``noise_seeds`` noise
    seeds (draw ``i`` uses noise seeds ``i * noise_seeds ...``), each draw one ``monte_carlo``.
    ``partial``: a JSON file rewritten with the rows so far after every cell."""
    from ditsmpc import study_serial

    arm = study_serial.robot("puma560")
    rows: List[Dict[str, Any]] = []
    start = time.perf_counter()
    for kind in PUMA_CLASSES:
        for law in PUMA_LAWS:
            for est in ditsmpc.ESTIMATORS:
                c = Controller.stable(law, plant=arm, estimator=est)
                if kind in ("noise", "sensor"):
                    parts = [monte_carlo(c, puma_scenario(kind, 0), seeds, progress=False)]
                else:
                    draws = max(1, seeds // noise_seeds)
                    parts = [monte_carlo(c, puma_scenario(kind, i), list(range(i * noise_seeds, (i + 1) * noise_seeds)),
                                         progress=False) for i in range(draws)]
                m = {k: np.concatenate([np.asarray(getattr(p, k)) for p in parts]) for k in FIELDS}
                row = cell_row(m, **{"robot": "puma560", "class": kind, "law": law, "estimator": est})
                rows.append(row)
                if partial is not None:
                    partial.write_text(json.dumps(rows, indent=1))
                if progress:
                    print(f"[{time.perf_counter() - start:7.1f} s] puma {kind:9s} {law:8s} {est:12s} "
                          f"MSE {row['mse']['median']:.3e} IAFV {row['iafv']['median']:.3e} div {row['divergence_rate']:.3f} "
                      f"est err {row.get('estimate_error_rms', {}).get('median', math.nan):.3e}",
                          flush=True)
    return rows


def puma_main(out: str = "docs", seeds: int = 1000, progress: bool = True) -> List[Dict[str, Any]]:
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    rows = puma(seeds, progress=progress, partial=folder / "observers_puma_results.json")
    (folder / "observers_puma_results.json").write_text(json.dumps(rows, indent=1))
    (folder / "observers_puma_table.md").write_text(table(rows))
    return rows


def _fmt(s: Dict[str, float]) -> str:
    return f"{s['median']:.3g} [{s['p5']:.3g}, {s['p95']:.3g}]"


def table(rows: List[Dict[str, Any]]) -> str:
    lines = ["| class | law | estimator | MSE (rad^2) median [5 %, 95 %] | IAFV (N m) | max abs e after settling (rad) | divergence | estimate error RMS (rad) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        est = _fmt(r["estimate_error_rms"]) + f" ({r['estimate_error_rms']['seeds']} seeds)" if "estimate_error_rms" in r else "-"
        lines.append(f"| {r['class']} | {r['law']} | {r['estimator']} | {_fmt(r['mse'])} | {_fmt(r['iafv'])} | "
                     f"{_fmt(r['max_abs_error'])} | {r['divergence_rate']:.3f} | {est} |")
    return "\n".join(lines) + "\n"


def figures(rows: List[Dict[str, Any]], folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(CLASSES)
    ests = list(ditsmpc.ESTIMATORS)
    for metric, label in (("mse", "log10 median MSE (rad^2)"), ("iafv", "log10 median IAFV (N m)")):
        fig, axes = plt.subplots(1, len(kinds), figsize=(3.0 * len(kinds), 3.2), constrained_layout=True)
        for ax, kind in zip(axes, kinds):
            grid = np.full((len(LAWS), len(ests)), np.nan)
            for r in rows:
                if r["class"] == kind and r["law"] in LAWS:
                    grid[LAWS.index(r["law"]), ests.index(r["estimator"])] = math.log10(max(r[metric]["median"], 1e-300))
            im = ax.imshow(grid, cmap="viridis")
            for i in range(len(LAWS)):
                for j in range(len(ests)):
                    ax.text(j, i, f"{grid[i, j]:.2f}", ha="center", va="center", color="w", fontsize=7)
            ax.set_xticks(range(len(ests)), ests, rotation=45, fontsize=7)
            ax.set_yticks(range(len(LAWS)), LAWS, fontsize=7)
            ax.set_title(kind, fontsize=9)
            fig.colorbar(im, ax=ax, shrink=0.6)
        fig.suptitle(f"{label}: law x estimator per disturbance class (stable preset, 2-DOF arm)")
        fig.savefig(folder / f"observers_heatmap_{metric}.png", dpi=110)
        plt.close(fig)
    fig, axes = plt.subplots(len(kinds), 1, figsize=(9, 2.0 * len(kinds)), constrained_layout=True, sharex=True)
    for ax, kind in zip(axes, kinds):
        sc = scenario(kind, 0)
        for est, color in zip(ests, ("k", "C0", "C1", "C2", "C3", "C4")):
            res = simulate(controller("ditsmpc", est), sc, seed=0)
            t = res.t[: len(res.estimate)]
            ax.plot(t, res.lumped_disturbance[:, 0], color=color, lw=0.6, ls=":", label=f"C D, {est} run")
            ax.plot(t, res.estimate[:, 0], color=color, lw=0.8, label=f"estimate, {est}")
        ax.set_ylabel(f"{kind}\njoint 1 (rad)", fontsize=8)
    axes[0].legend(fontsize=6, ncol=4)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("DITSMPC (stable): the lumped disturbance C D (dotted) and its estimate, seed 0 of each class")
    fig.savefig(folder / "observers_estimates.png", dpi=110)
    plt.close(fig)
