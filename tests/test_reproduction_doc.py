"""The numbers in docs/REPRODUCTION.md are the ones `reproduce` prints: regenerate a part of
its Table 2 block (1000 seeds, as stated there) and compare the rows text for text; and the
command line runs end to end."""

import os
import pathlib

import pytest

from ditsmpc import reproduce as rep
from ditsmpc.batch import monte_carlo

DOC = pathlib.Path(__file__).resolve().parents[1] / "docs" / "REPRODUCTION.md"


def doc_rows():
    return [line for line in DOC.read_text().splitlines() if line.startswith("| Table 2 |")]


@pytest.mark.parametrize(
    "preset,method",
    [("paper", "ditsmc"), ("paper", "aditsmc"), ("paper", "ditsmpc"), ("stable", "ditsmpc"), ("stable", "aditsmc")],
)
def test_table2_rows_match_the_report(preset, method):
    exp = next(e for e in rep.experiments([preset]) if e.method == method and e.label == "Table 2")
    res = monte_carlo(exp.controller(), exp.scenario, 1000, progress=False)
    row = rep.markdown_table([rep.summarize(exp, res)]).splitlines()[-1]
    assert row in doc_rows(), f"regenerated row not in the report:\n{row}"


def test_command_line_writes_table_and_figures(tmp_path):
    from ditsmpc.cli import main

    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out), "--seeds", "2", "--no-progress"]) == 0
    names = set(os.listdir(out))
    assert {"table.md", "table.csv", "fig04_tracking_stable.png", "fig04_tracking_stable.pdf", "p1_paper_preset_divergence.png"} <= names
    assert "Table 2" in (out / "table.md").read_text()
