"""The paper's experiment redone: Table 2 and the analogues of Figs. 4-14, under the ``paper``
preset (EQUATIONS.md as transcribed) and the ``stable`` preset (the documented deviations that
work), with the paper's numbers beside ours. Run it with ``python -m ditsmpc reproduce``.

Every metric is the median and the 5-95 % range over the seeds; the seeds are 0..K-1, so the
same command gives the same numbers every time.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ditsmpc import _core, scenarios
from ditsmpc.batch import MonteCarloResult, monte_carlo
from ditsmpc.scenario import Scenario

PRESETS = ("paper", "stable")

#: Table 2 of the paper: (MSE, IAFV).
PAPER_TABLE2: Dict[str, tuple] = {
    "aditsmc": (3.24e-6, 6.97e3),
    "ditsmc": (6.75e-5, 1.85e4),
    "ditsmpc": (2.08e-6, 5.22e3),
}

#: The paper's laws, in the registry's order (``ditsmpc.METHODS``). Laws registered beyond
#: them (the computed-torque baseline) are not in the paper: they get rows of their own, marked.
METHODS = tuple(m for m in _core.METHODS if m in PAPER_TABLE2)
EXTRA_METHODS = tuple(m for m in _core.METHODS if m not in PAPER_TABLE2)


@dataclass
class Experiment:
    """One row of the reproduction table."""

    label: str
    preset: str
    method: str
    scenario: Scenario
    overrides: Dict[str, Any]

    def controller(self) -> _core.Controller:
        factory = _core.Controller.paper if self.preset == "paper" else _core.Controller.stable
        return factory(self.method, **self.overrides)


def experiments(presets: Sequence[str]) -> List[Experiment]:
    """Table 2 per preset, plus the complex trajectory, the sensitivity study and the classical
    reaching law for DITSMC (P5), each under the stable preset."""
    out = []
    for preset in presets:
        for m in METHODS:
            out.append(Experiment("Table 2", preset, m, scenarios.paper_main, {}))
    if "stable" in presets:
        out.append(Experiment("Table 2, DITSMC with reaching law (P5)", "stable", "ditsmc", scenarios.paper_main, {"switching": "reaching"}))
        for m in METHODS:
            out.append(Experiment("Complex trajectory (Figs. 11-12)", "stable", m, scenarios.paper_complex, {}))
        for m in METHODS:
            out.append(Experiment("Sensitivity (Figs. 13-14)", "stable", m, scenarios.paper_main, dict(scenarios.SENSITIVITY_OVERRIDES)))
        for m in EXTRA_METHODS:
            out.append(Experiment(f"Baseline not in the paper ({m.upper()})", "stable", m, scenarios.paper_main, {}))
    return out


def summarize(exp: Experiment, res: MonteCarloResult) -> Dict[str, Any]:
    s = res.summary()
    paper = PAPER_TABLE2.get(exp.method) if exp.label == "Table 2" else None
    return {
        "experiment": exp.label,
        "preset": exp.preset,
        "method": exp.method,
        "scenario": exp.scenario.name,
        "overrides": ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in exp.overrides.items()),
        "seeds": int(s["seeds"]),
        "divergence_rate": s["divergence_rate"],
        **{k: s[k] for k in s if k not in ("seeds", "divergence_rate")},
        "paper_mse": paper[0] if paper else math.nan,
        "paper_iafv": paper[1] if paper else math.nan,
    }


def run_table(
    presets: Sequence[str], seeds: int, progress: bool = True, n_threads: Optional[int] = None, results: Optional[Dict[str, MonteCarloResult]] = None
) -> List[Dict[str, Any]]:
    """Every experiment over seeds ``0..seeds-1``, with one progress bar for all of them.
    If ``results`` is a dict, the Table 2 batches are stored in it by ``preset/method``."""
    rows = []
    exps = experiments(presets)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(exps) * seeds, desc="reproduce", unit="run")
    try:
        for exp in exps:
            if bar is not None:
                bar.set_postfix_str(f"{exp.preset} {exp.method} {exp.scenario.name}")
            res = monte_carlo(exp.controller(), exp.scenario, seeds, n_threads=n_threads, progress=bar if bar is not None else False)
            rows.append(summarize(exp, res))
            if results is not None and exp.label == "Table 2" and not exp.overrides:
                results[f"{exp.preset}/{exp.method}"] = res
    finally:
        if bar is not None:
            bar.close()
    return rows


def _fmt(x: float) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"


def _cell(row: Dict[str, Any], metric: str) -> str:
    if row["divergence_rate"] >= 1.0:
        return "diverged"
    return f"{_fmt(row[metric + '_median'])} [{_fmt(row[metric + '_p5'])}, {_fmt(row[metric + '_p95'])}]"


def markdown_table(rows: List[Dict[str, Any]]) -> str:
    head = (
        "| experiment | preset | method | overrides | MSE (rad²) median [5 %, 95 %] | IAFV (N m) median [5 %, 95 %] "
        "| max abs e after 5 s (rad) median | diverged | paper MSE | paper IAFV |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in rows:
        lines.append(
            f"| {r['experiment']} | {r['preset']} | {r['method'].upper()} | {r['overrides'] or '—'} | {_cell(r, 'mse')} | "
            f"{_cell(r, 'iafv')} | {_fmt(r['max_abs_error_median'])} | {100 * r['divergence_rate']:.0f} % of {r['seeds']} | "
            f"{_fmt(r['paper_mse'])} | {_fmt(r['paper_iafv'])} |"
        )
    return head + "\n".join(lines) + "\n"


def write_csv(rows: List[Dict[str, Any]], path: str) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def calibrate_sigma(
    target_iafv: float = PAPER_TABLE2["ditsmpc"][1],
    method: str = "ditsmpc",
    sigmas: Sequence[float] = (0.0, 0.01, 0.02, 0.025, 0.03, 0.05, 0.1, 0.2),
    seeds: int = 50,
    progress: bool = False,
) -> Dict[str, Any]:
    """Sweeps the torque-noise sigma on ``paper_main`` under the stable preset, and finds by
    linear interpolation of the median IAFV the sigma that gives ``target_iafv``."""
    ctrl = _core.Controller.stable(method)
    medians = []
    for s in sigmas:
        res = monte_carlo(ctrl, scenarios.paper_main.replace(torque_noise_sigma=float(s)), seeds, progress=progress)
        medians.append(float(np.median(res.iafv)))
    sig = np.asarray(sigmas, dtype=float)
    med = np.asarray(medians)
    order = np.argsort(med)
    calibrated = float(np.interp(target_iafv, med[order], sig[order])) if med.min() <= target_iafv <= med.max() else math.nan
    return {"method": method, "target_iafv": target_iafv, "sigmas": sig.tolist(), "iafv_median": medians, "sigma": calibrated}


def reproduce(
    out: str = "reproduce_out",
    presets: Sequence[str] = PRESETS,
    seeds: int = 100,
    progress: bool = True,
    figures: bool = True,
    html: bool = False,
    command: Optional[str] = None,
) -> List[Dict[str, Any]]:
    """Redoes the paper's experiment and writes its results into the folder ``out``.

    Parameters
    ----------
    out
        Output folder, created if missing.
    presets
        ``"paper"``, ``"stable"`` or both (the default).
    seeds
        Noise seeds ``0..seeds-1`` per experiment (an integer >= 1).
    progress
        One tqdm bar over every experiment.
    figures
        Also write every figure as ``NAME.png`` and ``NAME.pdf``.
    html
        Also write ``report.html``: one self-contained file (the table beside the paper's
        Table 2, the verdicts, every PNG figure inline as a data URI, the versions and the
        command), readable offline.
    command
        The command line shown in the HTML report (default: a ``reproduce(...)`` call).

    Returns
    -------
    list of dict
        One row per experiment (the columns of ``table.csv``).

    Examples
    --------
    >>> rows = reproduce("reproduce_out", presets=["stable"], seeds=3, figures=False)  # doctest: +SKIP
    """
    os.makedirs(out, exist_ok=True)
    batches: Dict[str, MonteCarloResult] = {}
    rows = run_table(presets, seeds, progress=progress, results=batches)
    md = markdown_table(rows)
    with open(os.path.join(out, "table.md"), "w") as f:
        f.write(f"Seeds 0..{seeds - 1}; scenario defaults of ditsmpc {_core.__version__}.\n\n" + md)
    write_csv(rows, os.path.join(out, "table.csv"))
    written: List[str] = []
    if figures:
        from ditsmpc import figures as figs

        written = figs.write_all(out, presets, batches)
    if html:
        from ditsmpc import report

        if command is None:
            command = f"ditsmpc.reproduce.reproduce({out!r}, presets={list(presets)!r}, seeds={seeds}, figures={figures}, html=True)"
        report.write_html(os.path.join(out, "report.html"), rows, seeds, [os.path.join(out, s + ".png") for s in written], command)
    return rows
