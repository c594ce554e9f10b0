"""Adds the cells of one estimator to the 2-DOF observers study already in ``docs/``
(``observers_results.json``), with the same seeds, scenarios and metrics as
``python -m ditsmpc study observers`` (python/ditsmpc/study_observers.py), and rewrites
``observers_table.md`` and the figures. Used when an estimator is added and the other cells
are unchanged (their code paths are: ``estimator="delay"`` is pinned bit-identical).

    python scripts/observers_add_estimator.py kalman_state --seeds 1000 --estimate-seeds 10 --out docs
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np

import ditsmpc
from ditsmpc import study_observers as so


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("estimator", choices=ditsmpc.ESTIMATORS)
    p.add_argument("--seeds", type=int, default=1000)
    p.add_argument("--estimate-seeds", type=int, default=10)
    p.add_argument("--out", default="docs")
    p.add_argument("--no-figures", action="store_true")
    a = p.parse_args()
    folder = Path(a.out)
    path = folder / "observers_results.json"
    rows = [r for r in json.loads(path.read_text()) if r["estimator"] != a.estimator]
    start = time.perf_counter()
    for kind in so.CLASSES:
        for law in so.LAWS:
            m = so.run_cell(law, a.estimator, kind, a.seeds)
            row = {"class": kind, "law": law, "estimator": a.estimator, "seeds": a.seeds,
                   "divergence_rate": float(1.0 - np.mean(m["success"]))}
            for metric in ("mse", "iafv", "max_abs_error"):
                row[metric] = so.summary(m[metric], m["success"])
            errs = []
            for seed in range(min(a.estimate_seeds, a.seeds)):
                try:
                    t, truth, estimate = so.replay(law, a.estimator, so.scenario(kind, seed), seed)
                except ditsmpc.ParameterError:
                    continue
                after = t >= so.SETTLING
                if after.any() and np.isfinite(truth[after]).all():
                    errs.append(float(np.sqrt(np.mean((truth[after] - estimate[after]) ** 2))))
            row["estimate_error_rms"] = so.summary(np.asarray(errs), np.ones(len(errs), bool)) | {"seeds": len(errs)}
            # Keep the study's order: after the law's other estimators.
            at = max((i for i, r in enumerate(rows) if r["class"] == kind and r["law"] == law), default=len(rows) - 1)
            rows.insert(at + 1, row)
            print(f"[{time.perf_counter() - start:7.1f} s] {kind:9s} {law:8s} {a.estimator} MSE {row['mse']['median']:.3e} "
                  f"IAFV {row['iafv']['median']:.3e} div {row['divergence_rate']:.3f}", flush=True)
            path.write_text(json.dumps(rows, indent=1))
    (folder / "observers_table.md").write_text(so.table(rows))
    if not a.no_figures:
        so.figures(rows, folder)


if __name__ == "__main__":
    main()
