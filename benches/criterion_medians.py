"""Prints the median of every criterion benchmark (criterion's own summary line shows the mean).

Usage, after `cargo bench --bench loop_rate`: python benches/criterion_medians.py [TARGET_DIR]
(default: target). Reads TARGET_DIR/criterion/**/new/{estimates,benchmark}.json; for the
closed_loop_step group (3,000 steps per iteration) it also prints the time per step.
"""

from __future__ import annotations

import json
import os
import sys

STEPS = {"closed_loop_step": 3000}


def fmt(ns: float) -> str:
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.2f} us"
    return f"{ns / 1e6:.2f} ms"


def main() -> None:
    root = os.path.join(sys.argv[1] if len(sys.argv) > 1 else "target", "criterion")
    rows = []
    for dirpath, _, files in os.walk(root):
        if os.path.basename(dirpath) == "new" and "estimates.json" in files and "benchmark.json" in files:
            with open(os.path.join(dirpath, "estimates.json")) as f:
                median = json.load(f)["median"]
            with open(os.path.join(dirpath, "benchmark.json")) as f:
                name = json.load(f)["full_id"]
            ci = median["confidence_interval"]
            rows.append((name, median["point_estimate"], ci["lower_bound"], ci["upper_bound"]))
    if not rows:
        raise SystemExit(f"no criterion results under {root}: run `cargo bench --bench loop_rate` first")
    for name, med, lo, hi in sorted(rows):
        line = f"{name:50} median {fmt(med):>10}  (95% CI {fmt(lo)} .. {fmt(hi)})"
        steps = STEPS.get(name.split("/")[0])
        if steps:
            line += f"  = {med / steps:.1f} ns/step, {1e3 / (med / steps):.2f} M steps/s"
        print(line)


if __name__ == "__main__":
    main()
