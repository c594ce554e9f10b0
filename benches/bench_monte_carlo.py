"""Benchmark (not a test) of Monte Carlo at scale: K seeds of paper_main (300 s, 30,000 steps
each) per law under the stable preset. Prints wall time on 2 threads, closed-loop steps per
second, parallel efficiency from 1 to 2 threads (measured on a subset, same run), and the peak
memory of each batch (child process, ru_maxrss), plus divergence rates per law and preset.
First, issue 18's table (the paper's three laws and the computed-torque baseline): in one run, ns per seed-step of every lane path against one seed at a
time (``lanes="off"``, the scalar path) on one thread, their ratio, the parallel efficiency of
the default path on 2 threads, and ``monte_carlo`` of the lane seeds against as many
``simulate`` calls (docs/SIMD.md).

Run: python benches/bench_monte_carlo.py [--seeds 10000] [--efficiency-seeds 1000] [--lane-seeds 400]
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import time

CHILD = r"""
import json, resource, sys, time
from ditsmpc import Controller, monte_carlo, scenarios
preset, method, seeds, threads = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
ctrl = getattr(Controller, preset)(method)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
res = monte_carlo(ctrl, scenarios.paper_main, seeds, n_threads=threads, progress=False)
wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"wall": wall, "steps": int(res.steps.sum()), "peak_kib": peak, "baseline_kib": before,
                  "divergence_rate": res.divergence_rate}))
"""


def batch(preset, method, seeds, threads):
    out = subprocess.run([sys.executable, "-c", CHILD, preset, method, str(seeds), str(threads)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def lanes_table(seeds):
    """Issue 18's numbers, every path in this process, back to back, two rounds."""
    import numpy as np

    import ditsmpc
    from ditsmpc import Controller, monte_carlo, scenarios, simulate

    paths = ["off"]
    for p in ("scalar", "sse2", "avx2", "avx512"):
        try:
            ditsmpc._core._lane_math("sin", np.zeros(1), path=p)
            paths.append(p)
        except ditsmpc.ParameterError:
            pass
    sc = scenarios.paper_main
    print(f"seeds in lanes: {seeds} seeds of paper_main (stable preset, {sc.n_steps} steps each), one thread unless said")
    print(f"{'law':8s} {'round':>5s} " + " ".join(f"{p:>14s}" for p in paths) + f" {'auto on 2 thr':>14s} {'eff':>5s} {'mc/simulate':>11s}")
    for method in ("ditsmc", "aditsmc", "ditsmpc", "ctc"):
        c = Controller.stable(method)
        for rnd in range(2):
            ns = {}
            for p in paths:
                t0 = time.perf_counter()
                res = monte_carlo(c, sc, seeds, n_threads=1, progress=False, lanes=p)
                ns[p] = (time.perf_counter() - t0) / res.steps.sum() * 1e9
                assert res.lanes in (p, "off"), res.lanes
            t0 = time.perf_counter()
            two = monte_carlo(c, sc, seeds, n_threads=2, progress=False)
            ns2 = (time.perf_counter() - t0) / two.steps.sum() * 1e9
            t0 = time.perf_counter()
            auto = monte_carlo(c, sc, seeds, n_threads=1, progress=False)
            t_mc = time.perf_counter() - t0
            t0 = time.perf_counter()
            for s in range(seeds):
                simulate(c, sc, seed=s)
            t_sim = time.perf_counter() - t0
            cells = " ".join(f"{ns[p]:6.1f} ns x{ns['off'] / ns[p]:4.2f}" for p in paths)
            eff = ns[auto.lanes] / (2 * ns2) if auto.lanes in ns else float("nan")
            print(f"{method:8s} {rnd:5d} {cells} {ns2:11.1f} ns {100 * eff:4.0f}% {t_mc / t_sim:11.2f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10000)
    ap.add_argument("--efficiency-seeds", type=int, default=1000)
    ap.add_argument("--lane-seeds", type=int, default=400)
    ap.add_argument("--lanes-only", action="store_true", help="only issue 18's table")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}")
    lanes_table(args.lane_seeds)
    if args.lanes_only:
        return
    print(f"{'law':8s} {'seeds':>6s} {'wall 2 thr (s)':>14s} {'steps/s':>10s} {'eff 1->2':>9s} {'peak RSS (MiB)':>15s} {'diverged':>9s}")
    # The paper's three laws (the BENCHMARKS.md table); other registered laws: ditsmpc.METHODS.
    for method in ("ditsmc", "aditsmc", "ditsmpc"):
        one = batch("stable", method, args.efficiency_seeds, 1)
        two_small = batch("stable", method, args.efficiency_seeds, 2)
        eff = one["wall"] / (2 * two_small["wall"])
        full = batch("stable", method, args.seeds, 2)
        print(f"{method:8s} {args.seeds:6d} {full['wall']:14.1f} {full['steps'] / full['wall']:10.3g} {100 * eff:8.0f}% "
              f"{full['peak_kib'] / 1024:15.1f} {100 * full['divergence_rate']:8.1f}%")
    print("\ndivergence rates, paper preset (1000 seeds):")
    for method in ("ditsmc", "aditsmc", "ditsmpc"):
        r = batch("paper", method, 1000, 2)
        print(f"  {method:8s} {100 * r['divergence_rate']:.1f} %")


if __name__ == "__main__":
    main()
