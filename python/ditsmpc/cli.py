"""Command line: ``python -m ditsmpc reproduce [--out DIR] [--preset paper|stable|both] [--seeds K] [--html]``
``python -m ditsmpc calibrate`` and ``python -m ditsmpc study serial | observers | constraints | compliance [--seeds K]``."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from typing import List, Optional


def _print_table(rows) -> None:
    print(f"{'experiment':40s} {'preset':6s} {'method':8s} {'MSE median':>11s} {'paper MSE':>10s} {'IAFV median':>12s} {'paper IAFV':>10s} {'diverged':>9s}")
    for r in rows:
        div = r["divergence_rate"]
        mse = "diverged" if div >= 1 else f"{r['mse_median']:.3g}"
        iafv = "diverged" if div >= 1 else f"{r['iafv_median']:.3g}"
        pm = "" if r["paper_mse"] != r["paper_mse"] else f"{r['paper_mse']:.3g}"
        pi = "" if r["paper_iafv"] != r["paper_iafv"] else f"{r['paper_iafv']:.3g}"
        label = r["experiment"] + (f" [{r['overrides']}]" if r["overrides"] and r["experiment"] == "Table 2" else "")
        print(f"{label[:40]:40s} {r['preset']:6s} {r['method']:8s} {mse:>11s} {pm:>10s} {iafv:>12s} {pi:>10s} {100 * div:8.0f}%")


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ditsmpc", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="Table 2 and Figs. 4-14 of the paper, beside the paper's numbers")
    rep.add_argument("--out", default="reproduce_out", help="output folder (default: reproduce_out)")
    rep.add_argument("--preset", choices=["paper", "stable", "both"], default="both")
    rep.add_argument("--seeds", type=int, default=100, help="noise seeds 0..K-1 per experiment (default 100)")
    rep.add_argument("--no-figures", action="store_true", help="only the table")
    rep.add_argument("--no-progress", action="store_true")
    rep.add_argument("--html", action="store_true",
                     help="also write report.html: one self-contained file (table, verdicts, figures inline, versions, command)")
    cal = sub.add_parser("calibrate", help="sweep the torque-noise sigma against Table 2's DITSMPC IAFV")
    cal.add_argument("--seeds", type=int, default=50)
    st = sub.add_parser("study", help="studies beyond the paper: 'serial' (every law on the PUMA 560 and the Panda), "
                        "'observers' (every law x every disturbance estimator x seven disturbance classes), "
                        "'constraints' (limits inside DITSMPC's QP against clipping, docs/CONSTRAINTS.md), "
                        "'compliance' (the designs on the flexible-joint arm as the stiffness falls and on the hydraulic arm "
                        "as the bulk modulus and the supply pressure fall, docs/COMPLIANCE.md)")
    st.add_argument("name", choices=["serial", "observers", "constraints", "compliance"])
    st.add_argument("--out", default="docs", help="output folder of the table, results and figures (default: docs)")
    st.add_argument("--seeds", type=int, default=1000)
    st.add_argument("--no-figures", action="store_true")
    st.add_argument("--plant", choices=["flexible", "hydraulic", "both"], default="both",
                    help="compliance: the flexible-joint arm, the hydraulic arm or both (default)")
    st.add_argument("--arm", choices=["pendulum", "arm2"], default="pendulum",
                    help="compliance, hydraulic: the links, a one-joint pendulum (default) or the 2-DOF arm")
    st.add_argument("--laws", nargs="+", choices=["ditsmc", "aditsmc", "ditsmpc"], default=["ditsmpc"],
                    help="compliance: the laws of the designs (default ditsmpc)")
    st.add_argument("--cells", nargs="+", type=float, default=None,
                    help="compliance: a subset of the sweep (flexible: omega Ts values; hydraulic: bulk moduli "
                         "and supply pressures in Pa, each matched to its own list)")
    st.add_argument("--robot", choices=["arm2", "puma560"], default="arm2",
                    help="observers, constraints: the 2-DOF arm (default) or the geared PUMA 560")
    args = parser.parse_args(argv)

    if args.command == "study":
        if args.seeds < 1:
            parser.error("--seeds must be >= 1")
        if args.name == "observers":
            from ditsmpc import study_observers

            start = time.perf_counter()
            if args.robot == "puma560":
                obs = study_observers.puma_main(args.out, args.seeds, progress=True)
                print(study_observers.table(obs))
                print(f"wrote {args.out}/observers_puma_table.md, observers_puma_results.json in {time.perf_counter() - start:.1f} s")
                return 0
            obs = study_observers.main(args.out, args.seeds, progress=True, with_figures=not args.no_figures)
            print(study_observers.table(obs))
            print(f"wrote {args.out}/observers_table.md, observers_results.json in {time.perf_counter() - start:.1f} s")
            return 0
        if args.name == "constraints":
            from ditsmpc import study_constraints

            start = time.perf_counter()
            result = study_constraints.main(args.out, args.seeds, progress=True, robot=args.robot)
            stem = "constraints" if args.robot == "arm2" else f"constraints_{args.robot}"
            print(study_constraints.table(result))
            print(f"wrote {args.out}/{stem}_table.md, {stem}_results.json in {time.perf_counter() - start:.1f} s")
            return 0
        if args.name == "compliance":
            from ditsmpc import study_compliance

            if args.plant in ("flexible", "both"):
                start = time.perf_counter()
                rows = study_compliance.main(args.out, args.seeds, progress=True, laws=args.laws,
                                             **({} if args.cells is None else {"omega_ts": args.cells}))
                print(study_compliance.table(rows))
                stem = study_compliance.stem(args.laws)
                print(f"wrote {args.out}/{stem}_table.md, {stem}_results.json in {time.perf_counter() - start:.1f} s")
            if args.plant in ("hydraulic", "both"):
                from ditsmpc import study_hydraulic

                start = time.perf_counter()
                rows = study_hydraulic.main(args.out, args.seeds, progress=True, arm=args.arm, laws=args.laws,
                                            plants=study_hydraulic.subset(args.cells, args.arm))
                print(study_hydraulic.table(rows))
                stem = study_hydraulic.stem(args.arm, args.laws)
                print(f"wrote {args.out}/{stem}_table.md, {stem}_results.json in {time.perf_counter() - start:.1f} s")
            return 0
        from ditsmpc import study_serial

        start = time.perf_counter()
        rows = study_serial.main(args.out, args.seeds, progress=True, with_figures=not args.no_figures)
        print(study_serial.table(rows))
        print(f"wrote {args.out}/multi_dof_table.md, multi_dof_results.json in {time.perf_counter() - start:.1f} s")
        return 0

    if args.command == "reproduce":
        if args.seeds < 1:
            parser.error("--seeds must be >= 1")
        from ditsmpc.reproduce import reproduce

        presets = ["paper", "stable"] if args.preset == "both" else [args.preset]
        start = time.perf_counter()
        command = "python -m ditsmpc " + " ".join(shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
        rows = reproduce(args.out, presets, args.seeds, progress=not args.no_progress, figures=not args.no_figures,
                         html=args.html, command=command)
        _print_table(rows)
        print(f"\nwrote {args.out}/table.md, table.csv" + ("" if args.no_figures else " and figures (PNG, PDF)")
              + (", report.html" if args.html else "")
              + f" in {time.perf_counter() - start:.1f} s; seeds 0..{args.seeds - 1}")
        return 0
    if args.command == "calibrate":
        from ditsmpc.reproduce import calibrate_sigma

        res = calibrate_sigma(seeds=args.seeds)
        for s, v in zip(res["sigmas"], res["iafv_median"]):
            print(f"sigma = {s:6.3f} N m   DITSMPC IAFV median = {v:.4g} N m")
        print(f"sigma matching the paper's {res['target_iafv']:.3g}: {res['sigma']:.4f} N m")
        return 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
