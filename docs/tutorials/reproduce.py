"""Reproducing the paper: `python -m ditsmpc reproduce --html` with a few seeds (the report
in docs/REPRODUCTION.md uses 1000), then a look at the results from Python
(docs/tutorials/reproduce.md)."""

import subprocess
import textwrap
import sys
from pathlib import Path

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("reproduce_out")

# --8<-- [start:cli]
cmd = [sys.executable, "-m", "ditsmpc", "reproduce", "--seeds", "3", "--html",
       "--no-progress", "--out", str(OUT)]
done = subprocess.run(cmd, check=True, capture_output=True, text=True)
last = done.stdout.splitlines()[-1]  # "wrote OUT/table.md, ... in N s; seeds 0..2"
print(textwrap.fill(last.replace(str(OUT), "reproduce_out"), 80))
# --8<-- [end:cli]

# --8<-- [start:read]
import csv

with open(OUT / "table.csv") as f:
    rows = list(csv.DictReader(f))
for r in rows:
    if r["experiment"] == "Table 2":
        print(
            f"{r['preset']:6s} {r['method']:8s}"
            f" diverged {float(r['divergence_rate']):4.0%}"
            f"  IAFV median {float(r['iafv_median']):9.3g}"
            f" (paper {float(r['paper_iafv']):.3g})"
        )
pngs = sorted(p.name for p in OUT.glob("*.png"))
print(len(pngs), "figures, e.g.", pngs[0])
size = (OUT / "report.html").stat().st_size
print(f"report.html: {size // 1024} KiB, self-contained")
# --8<-- [end:read]

# For the page: the medians of table.csv beside the paper's numbers (the 5-95 % ranges are in
# table.md and report.html).
lines = ["| experiment | preset | method | MSE median (rad²) | IAFV median (N m) | diverged "
         "| paper MSE | paper IAFV |", "|---|---|---|---|---|---|---|---|"]
for r in rows:
    div = float(r["divergence_rate"])
    med = ("diverged", "diverged") if div >= 1 else (f"{float(r['mse_median']):.3g}", f"{float(r['iafv_median']):.3g}")
    paper = [("—" if v == "nan" else f"{float(v):.3g}") for v in (r["paper_mse"], r["paper_iafv"])]
    lines.append(f"| {r['experiment']} | {r['preset']} | {r['method'].upper()} | {med[0]} | {med[1]} "
                 f"| {100 * div:.0f} % of {r['seeds']} | {paper[0]} | {paper[1]} |")
(OUT / "table_medians.md").write_text("\n".join(lines) + "\n")
