"""Reproducing the paper: `python -m ditsmpc reproduce --html` with a few seeds (the report
in docs/REPRODUCTION.md uses 1000), then a look at the results from Python
(docs/tutorials/reproduce.md)."""
import subprocess
import sys
from pathlib import Path

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("reproduce_out")

# --8<-- [start:cli]
cmd = [sys.executable, "-m", "ditsmpc", "reproduce", "--seeds", "3", "--html", "--no-progress", "--out", str(OUT)]
done = subprocess.run(cmd, check=True, capture_output=True, text=True)
print(done.stdout.splitlines()[-1])      # "wrote ... in N s"
# --8<-- [end:cli]

# --8<-- [start:read]
import csv

with open(OUT / "table.csv") as f:
    rows = list(csv.DictReader(f))
for r in rows:
    if r["experiment"] == "Table 2":
        print(f"{r['preset']:6s} {r['method']:8s} diverged {float(r['divergence_rate']):4.0%}  "
              f"IAFV median {float(r['iafv_median']):9.3g} (paper {float(r['paper_iafv']):.3g})")
print(sorted(p.name for p in OUT.glob("*.png"))[:4], "...", len(list(OUT.glob("*.png"))), "figures")
print("report.html:", (OUT / "report.html").stat().st_size // 1024, "KiB, self-contained")
# --8<-- [end:read]
