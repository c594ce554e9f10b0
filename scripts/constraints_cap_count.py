"""How often the constrained QP's iteration cap is hit in the closed loops of the constraints study
(docs/CONSTRAINTS.md, "The cap").

``simulate`` does not record the solver's status per step, so every run of a constrained cell is
replayed: a fresh controller is stepped with the run's recorded states and the reference, its
torque checked equal to the recorded one bit for bit (so the replay is the same closed loop), and
``diagnostics()["solver_status"]`` / ``["solver_iterations"]`` read after every step.

    python scripts/constraints_cap_count.py --robot arm2 --seeds 1000 --out docs/constraints_cap_arm2.json
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import time
from collections import Counter
from typing import Any, Dict, List, Tuple

import numpy as np

from ditsmpc import simulate
from ditsmpc import study_constraints as sc


def reference(robot: str, omega: float, k: int) -> np.ndarray:
    """``[q_r, q_r']`` at step ``k`` (the study's sinusoids, written out here)."""
    t = k * sc.TS
    if robot == "arm2":
        phases = [0.0, math.pi / 2]
        q = [math.sin(omega * t + p) for p in phases]
        dq = [omega * math.cos(omega * t + p) for p in phases]
    else:
        phases = [0.5 * i for i in range(len(sc.PUMA_HOME))]
        q = [h + sc.PUMA_AMPLITUDE * math.sin(omega * t + p) for h, p in zip(sc.PUMA_HOME, phases)]
        dq = [sc.PUMA_AMPLITUDE * omega * math.cos(omega * t + p) for p in phases]
    return np.array(q + dq)


def _replay(args: Tuple[str, Dict[str, Any], float, int]) -> Dict[str, Any]:
    robot, kw, omega, seed = args
    c = sc.make(robot, "ditsmpc", **kw)
    res = simulate(c, sc.robot_scenario(robot, omega), seed)
    fresh = sc.make(robot, "ditsmpc", **kw)
    status: Counter = Counter()
    iters: List[int] = []
    mismatch = 0
    for k in range(res.tau.shape[0]):
        s = np.concatenate([res.q[k], res.dq[k]])
        tau = fresh.step(s, reference(robot, omega, k), reference(robot, omega, k + 1))
        mismatch += int(not np.array_equal(tau, res.tau[k]))
        d = fresh.diagnostics()
        status[d["solver_status"]] += 1
        iters.append(int(d["solver_iterations"]))
    return {"seed": seed, "status": dict(status), "max_iterations": max(iters), "iterations": sum(iters),
            "steps": len(iters), "mismatch": mismatch}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", choices=["arm2", "puma560"], default="arm2")
    ap.add_argument("--seeds", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    start = time.perf_counter()
    limits = sc.choose_limits(args.robot)
    c0 = sc.make(args.robot, "ditsmpc")
    d = c0.diagnostics([0.0, 1.0] if args.robot == "arm2" else sc.PUMA_HOME)
    p2 = float(np.linalg.norm(c0.config["lambda1"] * np.asarray(d["CB"])) ** 2)
    cells = [(label, kw) for label, method, kw in sc.configurations(limits, p2, args.robot) if kw.get("constrained")]
    out = []
    with mp.get_context("fork").Pool(args.workers) as pool:
        for label, kw in cells:
            runs = pool.map(_replay, [(args.robot, kw, limits["omega"], s) for s in range(args.seeds)],
                            chunksize=max(1, args.seeds // (8 * args.workers)))
            status: Counter = Counter()
            for r in runs:
                status.update(r["status"])
            row = {"label": label, "seeds": args.seeds, "steps": sum(r["steps"] for r in runs), "status": dict(status),
                   "max_iterations": max(r["max_iterations"] for r in runs),
                   "mean_iterations": sum(r["iterations"] for r in runs) / sum(r["steps"] for r in runs),
                   "replay_mismatches": sum(r["mismatch"] for r in runs)}
            out.append(row)
            print(json.dumps(row), flush=True)
    print(f"{time.perf_counter() - start:.0f} s")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"robot": args.robot, "limits": limits, "cells": out}, f, indent=1)


if __name__ == "__main__":
    main()
