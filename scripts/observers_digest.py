"""The digest tables of docs/OBSERVERS.md from the observers study's raw results
(``observers_results.json`` of ``python -m ditsmpc study observers``, ``observers_puma_results.json``
of ``... --robot puma560``): per class and law, the delay estimate's medians and every observer's
median as a multiple of it, and the medians of the estimate's own error.

    python scripts/observers_digest.py docs/observers_results.json
    python scripts/observers_digest.py docs/observers_puma_results.json
"""

import argparse
import json
import math
from pathlib import Path
from typing import Any, Dict, List

METRICS = (("mse", "MSE"), ("iafv", "IAFV"), ("max_abs_error", "max e"))


def _med(row: Dict[str, Any], key: str) -> float:
    return row[key]["median"] if key in row else math.nan


def ratios(rows: List[Dict[str, Any]], law: str, estimators: List[str]) -> str:
    """Delay's medians and the others' as multiples, one line per class, divergence rates."""
    others = [e for e in estimators if e != "delay"]
    head = ["class"]
    for _, label in METRICS:
        head += [f"delay {label}", *others]
    head.append("divergence " + "/".join(e[0] if e != "kalman_state" else "ks" for e in estimators))
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for kind in dict.fromkeys(r["class"] for r in rows):
        cell = {r["estimator"]: r for r in rows if r["class"] == kind and r["law"] == law}
        if "delay" not in cell:
            continue
        out = [kind]
        for key, _ in METRICS:
            base = _med(cell["delay"], key)
            out.append(f"{base:.3g}")
            out += [f"x{_med(cell[e], key) / base:.2f}" if e in cell else "-" for e in others]
        out.append("/".join(f"{cell[e]['divergence_rate']:.3g}" if e in cell else "-" for e in estimators))
        lines.append("| " + " | ".join(out) + " |")
    return "\n".join(lines)


def estimate_errors(rows: List[Dict[str, Any]], laws: List[str], estimators: List[str]) -> str:
    """Median RMS of the estimate's error after settling per class x law, one column per
    estimator (the seeds it covers: the successful ones)."""
    head = ["class", "law", *estimators, "seeds"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for kind in dict.fromkeys(r["class"] for r in rows):
        for law in laws:
            cell = {r["estimator"]: r for r in rows if r["class"] == kind and r["law"] == law}
            if not cell:
                continue
            vals = [f"{_med(cell[e], 'estimate_error_rms'):.3g}" if e in cell else "-" for e in estimators]
            seeds = sorted({cell[e]["estimate_error_rms"]["seeds"] for e in estimators if e in cell and "estimate_error_rms" in cell[e]})
            lines.append("| " + " | ".join([kind, law, *vals, "-".join(map(str, (seeds[0], seeds[-1]) if len(seeds) > 1 else seeds))]) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("results")
    a = p.parse_args()
    rows = json.loads(Path(a.results).read_text())
    laws = [law for law in dict.fromkeys(r["law"] for r in rows) if law != "ctc"]
    estimators = [e for e in dict.fromkeys(r["estimator"] for r in rows) if e != "-"]
    for law in laws:
        print(f"\n{law}:\n")
        print(ratios(rows, law, estimators))
    print("\nestimate error (median RMS of C D - C D_hat after settling):\n")
    print(estimate_errors(rows, laws, estimators))


if __name__ == "__main__":
    main()
