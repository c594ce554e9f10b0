"""The self-contained HTML report of ``python -m ditsmpc reproduce --html``.

One file: the table beside the paper's Table 2, verdicts computed from this run, every figure
inline as a ``data:image/png;base64`` URI, the versions and the command that produced it. It
loads nothing from the network (inline CSS, no script, no font), so it reads offline and can
be mailed as it is.
"""

from __future__ import annotations

import base64
import datetime
import html
import os
import platform
import sys
from typing import Any, Dict, List, Sequence, Tuple

from ditsmpc import _core

#: The paper's laws in the order of its Table 2 claims ("DITSMPC < ADITSMC < DITSMC").
ORDER = ("ditsmpc", "aditsmc", "ditsmc")


def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return "—" if x != x else f"{x:.3g}"
    return html.escape(str(x))


def _cell(row: Dict[str, Any], metric: str) -> str:
    if row["divergence_rate"] >= 1.0:
        return "diverged"
    return f"{_fmt(row[metric + '_median'])} [{_fmt(row[metric + '_p5'])}, {_fmt(row[metric + '_p95'])}]"


def _ratio_verdict(ours: float, paper: float) -> str:
    """How close a median is to the paper's number: within a factor 2, the same order (10), or not."""
    if not (ours == ours) or ours <= 0 or paper <= 0:
        return "not reproduced"
    f = max(ours / paper, paper / ours)
    if f <= 2.0:
        return f"reproduced (factor {f:.2g})"
    if f <= 10.0:
        return f"same order (factor {f:.2g})"
    return f"not reproduced (factor {f:.2g})"


def verdicts(rows: Sequence[Dict[str, Any]]) -> List[Tuple[str, str, str]]:
    """(claim, what this run measured, verdict) for each claim of Table 2 this run can test."""
    out: List[Tuple[str, str, str]] = []
    table2 = {(r["preset"], r["method"]): r for r in rows if r["experiment"] == "Table 2"}
    for preset in ("paper", "stable"):
        got = {m: table2.get((preset, m)) for m in ORDER}
        if not all(got.values()):
            continue
        for m in ORDER:
            r = got[m]
            assert r is not None
            for metric, col in (("MSE", "mse"), ("IAFV", "iafv")):
                claim = f"{m.upper()} {metric} {r['paper_' + col]:.3g} ({preset} preset)"
                if r["divergence_rate"] >= 1.0:
                    out.append((claim, f"diverged on all {r['seeds']} seeds", "not reproduced"))
                else:
                    med = r[col + "_median"]
                    verdict = _ratio_verdict(med, r["paper_" + col])
                    if (m, col, preset) == ("ditsmpc", "iafv", "stable"):
                        # scenarios.PAPER_SIGMA was calibrated on this number (REPRODUCTION.md).
                        verdict += ", by construction: the noise level was calibrated on it"
                    out.append((claim, f"median {med:.3g} over {r['seeds']} seeds, {100 * r['divergence_rate']:.0f} % diverged", verdict))
        for metric, col in (("MSE", "mse"), ("IAFV", "iafv")):
            claim = f"{metric} ordering DITSMPC < ADITSMC < DITSMC ({preset} preset)"
            if any(got[m]["divergence_rate"] >= 1.0 for m in ORDER):  # type: ignore[index]
                out.append((claim, "at least one law diverged on every seed", "not reproduced"))
                continue
            med = {m: got[m][col + "_median"] for m in ORDER}  # type: ignore[index]
            ranked = sorted(ORDER, key=lambda m: med[m])
            measured = " < ".join(m.upper() for m in ranked)
            out.append((claim, measured, "reproduced" if tuple(ranked) == ORDER else "not reproduced"))
    return out


def _versions() -> Dict[str, str]:
    import matplotlib
    import numpy

    return {
        "ditsmpc": _core.__version__,
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "matplotlib": matplotlib.__version__,
        "platform": platform.platform(),
    }


_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 2em auto;
       max-width: 1200px; padding: 0 1em; color: #222; line-height: 1.45; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.85em; display: block; overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.5em; text-align: left; vertical-align: top; }
th { background: #eef; }
td.num { font-variant-numeric: tabular-nums; white-space: nowrap; }
.ok { color: #060; font-weight: 600; } .no { color: #a00; font-weight: 600; } .mid { color: #850; font-weight: 600; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
code, pre { background: #f5f5f5; padding: 0.1em 0.3em; } pre { padding: 0.6em; overflow-x: auto; }
"""


def _verdict_class(v: str) -> str:
    if v.startswith("reproduced"):
        return "ok"
    if v.startswith("same order"):
        return "mid"
    return "no"


def render(rows: Sequence[Dict[str, Any]], seeds: int, pngs: Sequence[str], command: str) -> str:
    """The report as one HTML text (``pngs``: the PNG files to inline, in order)."""
    e = html.escape
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>ditsmpc reproduction report</title>", f"<style>{_CSS}</style></head><body>",
        "<h1>ditsmpc: the paper's experiment redone</h1>",
        "<p>Xu, Sui and Xu, <i>Sensors</i> 2025, 25(5), 1351. Every metric is the median and the "
        f"5-95 % range over the noise seeds 0..{seeds - 1}; the paper's Table 2 is beside ours. "
        "The full report with every assumption is docs/REPRODUCTION.md of the ditsmpc sources.</p>",
        "<h2>Table 2 side by side</h2>", "<table><thead><tr>",
    ]
    heads = ["experiment", "preset", "method", "overrides", "MSE (rad²) median [5 %, 95 %]", "IAFV (N m) median [5 %, 95 %]",
             "max abs e after settling (rad), median", "diverged", "paper MSE", "paper IAFV"]
    parts.append("".join(f"<th>{e(h)}</th>" for h in heads) + "</tr></thead><tbody>")
    for r in rows:
        cells = [e(r["experiment"]), e(r["preset"]), e(r["method"].upper()), e(r["overrides"] or "—")]
        nums = [_cell(r, "mse"), _cell(r, "iafv"), _fmt(r["max_abs_error_median"]),
                f"{100 * r['divergence_rate']:.0f} % of {r['seeds']}", _fmt(r["paper_mse"]), _fmt(r["paper_iafv"])]
        parts.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "".join(f'<td class="num">{c}</td>' for c in nums) + "</tr>")
    parts.append("</tbody></table>")
    parts.append("<h2>Verdicts</h2><p>Computed from this run: a median within a factor 2 of the paper's "
                 "number is <i>reproduced</i>, within 10 the <i>same order</i>.</p>")
    parts.append("<table><thead><tr><th>claim of the paper</th><th>this run</th><th>verdict</th></tr></thead><tbody>")
    for claim, measured, verdict in verdicts(rows):
        parts.append(f'<tr><td>{e(claim)}</td><td>{e(measured)}</td><td class="{_verdict_class(verdict)}">{e(verdict)}</td></tr>')
    parts.append("</tbody></table><h2>Figures</h2>")
    if not pngs:
        parts.append("<p>No figures: the run was made with <code>--no-figures</code>.</p>")
    for path in pngs:
        with open(path, "rb") as f:
            data = base64.b64encode(f.read()).decode("ascii")
        name = os.path.splitext(os.path.basename(path))[0]
        parts.append(f'<figure id="{e(name)}"><img alt="{e(name)}" src="data:image/png;base64,{data}">'
                     f"<figcaption>{e(name)} (also written as {e(name)}.png and .pdf)</figcaption></figure>")
    parts.append("<h2>How this report was made</h2>")
    parts.append(f"<p>Command:</p><pre>{e(command)}</pre>")
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    parts.append("<table><tbody>" + "".join(f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in _versions().items())
                 + f"<tr><th>written</th><td>{stamp}</td></tr></tbody></table>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


def write_html(path: str, rows: Sequence[Dict[str, Any]], seeds: int, pngs: Sequence[str], command: str) -> None:
    """Writes :func:`render`'s text to ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(render(rows, seeds, pngs, command))
