"""MkDocs hooks of the documentation site (mkdocs.yml, ``hooks:``).

- The root Markdown files are pages: README.md is the home page, ARCHITECTURE.md, BENCHMARKS.md
  and CHANGELOG.md keep their names; their links into ``docs/`` are made relative to the site.
- The tutorials are executed before the pages are read: each ``docs/tutorials/NAME.py`` runs in
  its own process (the installed ditsmpc, the C library of ``scripts/c_examples.sh``) with the
  output folder ``build/docs-tutorials/NAME`` as its argument. Its figures become files of the
  site (``tutorials/figures/...``) and what it prints is ``build/docs-tutorials/NAME/output.txt``,
  which the page includes. A tutorial that fails fails the build, with its output.

``DITSMPC_DOCS_TUTORIALS=reuse`` keeps the outputs already in ``build/docs-tutorials`` (the
strictness test builds a broken copy of the site that way); ``=skip`` is not offered: a page
whose figures are missing fails the strict build anyway.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, List

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "docs-tutorials"

#: Root Markdown files shown as pages (site path -> file).
ROOT_PAGES = {
    "index.md": "README.md",
    "ARCHITECTURE.md": "ARCHITECTURE.md",
    "BENCHMARKS.md": "BENCHMARKS.md",
    "CHANGELOG.md": "CHANGELOG.md",
}

#: The tutorials, in the order they run (the C one last: it needs the C library).
TUTORIALS = ("quickstart", "reproduce", "robustness", "own_loop", "urdf", "observers", "constraints", "embedding_c")

#: Pages whose tables are wide (10 columns and more): shown without the table of contents
#: beside them, so that the tables fit a 1280-pixel screen (the Markdown files stay plain, with
#: no front matter for GitHub to show).
WIDE_PAGES = {"REPRODUCTION.md", "PRESETS.md", "BENCHMARKS.md", "MULTI_DOF.md"}

#: Seconds each tutorial took in this build (also printed, one INFO line each).
TIMINGS: Dict[str, float] = {}


def _run_tutorials() -> None:
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    for name in TUTORIALS:
        out = OUT / name
        out.mkdir(parents=True, exist_ok=True)
        for old in out.iterdir():
            if old.is_file():
                old.unlink()
        start = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, str(ROOT / "docs" / "tutorials" / f"{name}.py"), str(out)],
            cwd=str(ROOT), env=env, capture_output=True, text=True, timeout=600,
        )
        TIMINGS[name] = time.perf_counter() - start
        if proc.returncode != 0:
            raise SystemExit(
                f"tutorial {name} failed (exit {proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
            )
        (out / "output.txt").write_text(proc.stdout)
        print(f"INFO    -  tutorial {name}: {TIMINGS[name]:.1f} s", file=sys.stderr)


def on_pre_build(config: Any) -> None:
    mode = os.environ.get("DITSMPC_DOCS_TUTORIALS", "run")
    if mode == "run":
        _run_tutorials()
    elif mode != "reuse":
        raise SystemExit(f"DITSMPC_DOCS_TUTORIALS: expected 'run' or 'reuse', got {mode!r}")


def on_files(files: Files, config: Any) -> Files:
    for dest, src in ROOT_PAGES.items():
        text = (ROOT / src).read_text(encoding="utf-8")
        # `docs/X.md` from the repository root is `X.md` on the site.
        text = re.sub(r"\]\(docs/", "](", text)
        if dest == "index.md":
            # The home page: no table of contents beside it, so that the README's code (up to
            # 100 columns) fits the page at 1280 pixels.
            text = "---\nhide:\n  - toc\n---\n\n" + text
        files.append(File.generated(config, dest, content=text))
    figures: List[Path] = sorted(p for p in OUT.glob("*/*") if p.suffix in (".png", ".svg", ".html"))
    for path in figures:
        files.append(File.generated(config, f"tutorials/figures/{path.name}", abs_src_path=str(path)))
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    if page.file.src_uri in WIDE_PAGES:
        hide = page.meta.setdefault("hide", [])
        if "toc" not in hide:
            hide.append("toc")
    return markdown
