"""Two builds of a probe, run alternately on one machine: the median time of each and the
median of the per-pair ratios (B over A) with its quartiles. For hosts whose speed drifts
within minutes (BENCHMARKS.md, sessions 17-18): a drift moves both runs of a pair alike, so
the paired ratio keeps what one build changed. The order is swapped every pair.

Each run must print one line with "<number> ns per seed-step" (what
`cargo run --release --example monte_carlo_lanes -- SEEDS SECONDS THREADS PATH` prints when
it is given a path); copy the base build's binary away before building the other.

Run: python benches/alternate.py --pairs 30 BASE_BINARY NEW_BINARY -- 400 10 1 avx2
"""

import argparse
import os
import re
import statistics
import subprocess
import sys

TIME = re.compile(r"([0-9.]+) ns per seed-step")


def one(binary, args):
    run = subprocess.run([binary, *args], capture_output=True, text=True)
    if run.returncode != 0:
        sys.stderr.write(run.stderr)
        raise SystemExit(f"{binary} failed with exit code {run.returncode}")
    found = TIME.findall(run.stdout)
    if len(found) != 1:
        raise SystemExit(f"{binary}: expected one 'ns per seed-step' line, got {len(found)}")
    return float(found[0])


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--pairs", type=int, default=20)
    p.add_argument("base")
    p.add_argument("new")
    p.add_argument("args", nargs="*", help="the probe's arguments (after --)")
    a = p.parse_args()
    if a.pairs < 2:
        raise SystemExit("--pairs must be at least 2")
    # A path to a file as given (not looked up on PATH); the same binary twice is an A/A run.
    binaries = [os.path.abspath(b) if os.path.exists(b) else b for b in (a.base, a.new)]
    times = ([], [])
    for i in range(a.pairs):
        for side in (0, 1) if i % 2 == 0 else (1, 0):
            times[side].append(one(binaries[side], a.args))
    ratios = [n / b for b, n in zip(*times)]
    q1, _, q3 = statistics.quantiles(ratios, n=4, method="inclusive")
    for label, name, t in zip(("base", "new"), (a.base, a.new), times):
        print(f"{label}: {name}: median {statistics.median(t):.1f} ns, min {min(t):.1f} ns")
    median = statistics.median(ratios)
    print(f"new / base, {a.pairs} pairs: median {median:.3f} (quartiles {q1:.3f}-{q3:.3f})")


if __name__ == "__main__":
    main()
