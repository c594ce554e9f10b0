"""Times the Python entry points: ``ditsmpc.simulate`` of ``ditsmpc.scenarios.paper_main``
(30,000 steps, arrays returned) and ``Controller.step`` called from Python. Medians of many runs.

Cases (every law):

- ``simulate, fixed``: ``Controller.stable(law, model="fixed", q0=[0, 0])``, one linearization
  made at construction (``q0`` = the first reference sample diverges on paper_main; see
  BENCHMARKS.md);
- ``simulate, stable``: ``Controller.stable(law)``, the models along the reference (30,001
  equilibrium linearizations) computed inside the call;
- ``Controller.step``: one call with NumPy float64 arrays of shape (4,), fixed model, the inputs
  taken from a recorded run (cycled). Also with the stable preset (``model="reference"``: one
  linearization per call) and ``model="measured"``.

Usage: python benches/bench_python.py [--repeats R] [--calls C] [--laws ditsmc,aditsmc,ditsmpc]
[--simulate-only]. Two builds compare by running this script alternately in their virtual
environments (BENCHMARKS.md, "Issue 11's 2-DOF re-linearized step, session 11").
The whole ``simulate`` call is timed: scenario to JSON, validation, the models, the loop, the
arrays and the result object.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import ditsmpc
from ditsmpc import Controller, scenarios

# Every registered law that uses a model (the cases below choose the model mode; the
# computed-torque baseline has none).
LAWS = tuple(law for law, keywords in ditsmpc.METHODS.items() if "model" in keywords)


def fixed(law: str) -> Controller:
    return Controller.stable(law, model="fixed", q0=[0.0, 0.0])


def time_simulate(ctrl: Controller, repeats: int) -> list:
    sc = scenarios.paper_main
    res = ditsmpc.simulate(ctrl, sc)  # warm-up, and the check that the run completes
    if not res.success:
        raise SystemExit(f"{ctrl!r} failed on paper_main: {res.message}")
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ditsmpc.simulate(ctrl, sc)
        times.append(time.perf_counter() - t0)
    return times


def recorded_inputs(law: str, n: int) -> list:
    """``(s, r, r_next)`` as NumPy (4,) arrays along a recorded stable run of ``n`` steps."""
    sc = scenarios.paper_main.replace(duration=n * 0.01)
    res = ditsmpc.simulate(Controller.stable(law), sc)
    qr, dqr = sc.reference_samples()
    r = np.hstack([qr, dqr])
    s = np.hstack([res.q, res.dq])
    return [(np.ascontiguousarray(s[k]), np.ascontiguousarray(r[k]), np.ascontiguousarray(r[k + 1])) for k in range(n)]


def time_step(ctrl: Controller, inputs: list, batches: int, calls: int) -> list:
    """Per-call times (s): ``batches`` batches of ``calls`` calls each, inputs cycled."""
    step = ctrl.step
    m = len(inputs)
    per_call = []
    for b in range(batches + 1):
        t0 = time.perf_counter()
        for k in range(calls):
            s, r, rn = inputs[k % m]
            step(s, r, rn)
        dt = time.perf_counter() - t0
        if b > 0:  # the first batch is a warm-up
            per_call.append(dt / calls)
    return per_call


def time_loop_overhead(inputs: list, calls: int, batches: int) -> float:
    """The same Python loop without the call: what ``time_step`` includes besides ``step``."""
    m = len(inputs)
    per = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for k in range(calls):
            s, r, rn = inputs[k % m]
        per.append((time.perf_counter() - t0) / calls)
    return statistics.median(per)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=30, help="simulate calls per case (median)")
    p.add_argument("--calls", type=int, default=2000, help="Controller.step calls per batch")
    p.add_argument("--batches", type=int, default=50, help="batches of Controller.step calls (median)")
    p.add_argument("--laws", default=",".join(LAWS))
    p.add_argument("--simulate-only", action="store_true", help="skip the Controller.step cases")
    a = p.parse_args()
    laws = [x for x in a.laws.split(",") if x]

    print(f"ditsmpc {ditsmpc.__version__}, Python {platform.python_version()}, NumPy {np.__version__}, "
          f"{platform.machine()}, load average {os.getloadavg()[0]:.2f}")
    print(f"paper_main: {scenarios.paper_main.n_steps if hasattr(scenarios.paper_main, 'n_steps') else 30000} steps; "
          f"simulate: median of {a.repeats} calls; step: median of {a.batches} batches x {a.calls} calls\n")
    print(f"{'case':42} {'median':>10} {'min':>10} {'max':>10}")
    for law in laws:
        for name, ctrl, target in [
            ("simulate, fixed model", fixed(law), 25e-3),
            ("simulate, stable (models in the call)", Controller.stable(law), 60e-3),
        ]:
            t = time_simulate(ctrl, a.repeats)
            med = statistics.median(t)
            flag = "ok" if med <= target else "OVER"
            print(f"{law + ' ' + name:42} {med * 1e3:8.2f} ms {min(t) * 1e3:7.2f} ms {max(t) * 1e3:7.2f} ms"
                  f"   target <= {target * 1e3:.0f} ms {flag}")
    print()
    if a.simulate_only:
        return
    inputs = {law: recorded_inputs(law, 1000) for law in laws}
    overhead = time_loop_overhead(inputs[laws[0]], a.calls, a.batches)
    for law in laws:
        for name, ctrl in [
            ("step, fixed", fixed(law)),
            ("step, reference", Controller.stable(law)),
            ("step, measured", Controller.stable(law, model="measured")),
        ]:
            t = time_step(ctrl, inputs[law], a.batches, a.calls)
            print(f"{law + ' Controller.' + name:42} {statistics.median(t) * 1e6:8.3f} us "
                  f"{min(t) * 1e6:7.3f} us {max(t) * 1e6:7.3f} us")
    print(f"{'(Python loop alone, included above)':42} {overhead * 1e6:8.3f} us")


if __name__ == "__main__":
    main()
