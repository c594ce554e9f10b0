"""Benchmark (not a test) of serial-arm batches in SIMD lanes (issue 18, docs/SIMD.md item 7): 64
seeds of a 10 s sinusoid about the Panda's home pose (torque noise 0.5, stable preset), one
thread, every lane path against one seed at a time (``lanes="off"``) in the same run, two rounds.

Run: python benches/bench_serial_lanes.py
"""

import time
from ditsmpc import Controller, monte_carlo, Scenario, Sinusoids, robots
arm = robots.panda()
home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
sc = Scenario(Sinusoids([[(0.2, 0.5 + 0.1 * i, 0.3 * i)] for i in range(7)], offset=home), duration=10.0,
              torque_noise_sigma=0.5, settling_time=0.5)
for method in ("ditsmc", "aditsmc", "ditsmpc", "ctc"):
    c = Controller.stable(method, plant=arm)
    for rnd in range(2):
        out = []
        for p in ("off", "sse2", "avx2", "avx512"):
            t0 = time.perf_counter()
            r = monte_carlo(c, sc, 64, n_threads=1, progress=False, lanes=p)
            out.append((p, (time.perf_counter() - t0) / r.steps.sum() * 1e9))
        print(f"{method:8s} {rnd} " + " ".join(f"{p}: {ns:7.1f} ns (x{out[0][1]/ns:.2f})" for p, ns in out), f"ok {r.success.sum()}/64")
