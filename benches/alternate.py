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
import re
import statistics
import subprocess

TIME = re.compile(r"([0-9.]+) ns per seed-step")


def one(binary, args):
    out = subprocess.run([binary, *args], check=True, capture_output=True, text=True).stdout
    found = TIME.findall(out)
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
    times = {a.base: [], a.new: []}
    for i in range(a.pairs):
        for b in (a.base, a.new) if i % 2 == 0 else (a.new, a.base):
            times[b].append(one(b, a.args))
    ratios = [n / b for b, n in zip(times[a.base], times[a.new])]
    q1, _, q3 = statistics.quantiles(ratios, n=4)
    for name, label in ((a.base, "base"), (a.new, "new")):
        t = times[name]
        print(f"{label}: {name}: median {statistics.median(t):.1f} ns, min {min(t):.1f} ns")
    print(f"new / base, {a.pairs} pairs: median {statistics.median(ratios):.3f} (quartiles {q1:.3f}-{q3:.3f})")


if __name__ == "__main__":
    main()
