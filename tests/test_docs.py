"""The documentation site: every docstring example runs, the documented defaults are the core's,
the strict build passes (and fails on a deliberately broken copy), and the built site and the
HTML reproduction report work in headless Chromium (every page there, every image loaded,
nothing fetched from the network, search answering).

The site is the one ``scripts/test.sh`` builds (``DITSMPC_SITE``, with the tutorial outputs in
``build/docs-tutorials``); without it the first test that needs it builds it here (mkdocs and
chromium needed, else those tests are skipped: ``pip install ".[docs]"``, ``apt-get install
chromium``).
"""

from __future__ import annotations

import ast
import base64
import doctest
import functools
import http.server
import inspect
import json
import os
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import ditsmpc
import ditsmpc.reproduce

ROOT = Path(__file__).resolve().parents[1]
STUB = ROOT / "python" / "ditsmpc" / "_core.pyi"
TUTORIAL_OUT = ROOT / "build" / "docs-tutorials"
SCREENSHOTS = ROOT / "build" / "docs-screenshots"


# --------------------------------------------------------------------------------------------
# Docstrings: every example runs, the documented defaults are the core's
# --------------------------------------------------------------------------------------------


def _globs(tmp_path: Path) -> dict:
    g = {name: getattr(ditsmpc, name) for name in ditsmpc.__all__}
    g.update(np=np, ditsmpc=ditsmpc, tmp_path=tmp_path)
    return g


def _stub_docstrings():
    """(qualified name, docstring) of every documented node of the stub, attribute
    docstrings (a string after an annotation) included."""
    tree = ast.parse(STUB.read_text())
    out = []

    def walk(body, prefix):
        for i, node in enumerate(body):
            if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
                doc = ast.get_docstring(node, clean=False)
                if doc:
                    out.append((prefix + node.name, doc))
                if isinstance(node, ast.ClassDef):
                    walk(node.body, prefix + node.name + ".")
            elif isinstance(node, ast.AnnAssign) and i + 1 < len(body):
                nxt = body[i + 1]
                if isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str):
                    out.append((prefix + node.target.id, nxt.value.value))  # type: ignore[union-attr]

    walk(tree.body, "ditsmpc._core.")
    return out


def _python_docstrings():
    """(qualified name, docstring) of the public Python layer (the names ``ditsmpc`` exports
    that are defined in Python, with their methods, and the modules the reference shows)."""
    out = []
    seen = set()
    objs = [getattr(ditsmpc, n) for n in ditsmpc.__all__] + [ditsmpc.reproduce.reproduce]
    for obj in objs:
        if not (inspect.ismodule(obj) or inspect.isclass(obj) or inspect.isroutine(obj)):
            continue  # data of the core (METHODS, ...): documented in the stub
        mod = getattr(obj, "__module__", None) or ""
        if inspect.ismodule(obj):
            items = [(f"{obj.__name__}.{k}", v) for k, v in vars(obj).items() if inspect.isfunction(v) and v.__module__ == obj.__name__ and not k.startswith("_")]
            items.append((obj.__name__, obj))
        elif mod.startswith("ditsmpc._core"):
            continue
        else:
            items = [(f"{mod}.{obj.__name__}", obj)]
            if inspect.isclass(obj):
                items += [(f"{mod}.{obj.__name__}.{k}", v) for k, v in vars(obj).items() if not k.startswith("_") or k == "__init__"]
        for name, o in items:
            o = getattr(o, "__func__", o)
            o = o.fget if isinstance(o, property) else o
            doc = getattr(o, "__doc__", None)
            if doc and id(o) not in seen and ">>>" in doc:
                seen.add(id(o))
                out.append((name, inspect.cleandoc(doc) if not inspect.ismodule(o) else doc))
    return out


DOCSTRINGS = _stub_docstrings() + _python_docstrings()


@pytest.mark.parametrize("name, doc", [d for d in DOCSTRINGS if ">>>" in d[1]], ids=lambda x: x if isinstance(x, str) and "\n" not in x else "")
def test_docstring_example_runs(name, doc, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    test = doctest.DocTestParser().get_doctest(inspect.cleandoc(doc), _globs(tmp_path), name, str(STUB), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    out: list = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)


def test_every_public_name_has_a_docstring_with_an_example():
    documented = {q: d for q, d in DOCSTRINGS}
    documented.update(dict(_stub_docstrings()))
    missing, no_example = [], []
    for name in ditsmpc.__all__:
        obj = getattr(ditsmpc, name)
        if name.startswith("__") or inspect.ismodule(obj):
            continue
        mod = getattr(obj, "__module__", "ditsmpc._core") if (inspect.isclass(obj) or callable(obj)) else "ditsmpc._core"
        key = f"{'ditsmpc._core' if mod.startswith('ditsmpc._core') else mod}.{name}"
        doc = documented.get(key) or (inspect.getdoc(obj) if not mod.startswith("ditsmpc._core") else None)
        if not doc:
            missing.append(key)
        elif ">>>" not in doc and name not in ("MAX_THREADS", "MASTER_SEED"):
            no_example.append(key)
    assert not missing, f"no docstring: {missing}"
    assert not no_example, f"no example: {no_example}"


def test_documented_controller_defaults_are_the_cores():
    tree = ast.parse(STUB.read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Controller")
    doc = ast.get_docstring(cls)
    section = doc.split("Other Parameters")[1].split("Raises")[0]
    found = dict(re.findall(r"^(\w+) : [^\n]+\n    Default ``(.+?)``\.", section, flags=re.M))
    expected = {}
    for method in ditsmpc.METHODS:
        expected.update(ditsmpc.preset_config("paper", method))
    expected.pop("method")
    assert set(found) == set(expected), (set(found) ^ set(expected))
    for name, text in found.items():
        value = ast.literal_eval(text.strip('"')) if not text.startswith('"') else text.strip('"')
        assert value == expected[name], (name, value, expected[name])


# --------------------------------------------------------------------------------------------
# The strict build
# --------------------------------------------------------------------------------------------


def _mkdocs_env(**extra) -> dict:
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1", MPLBACKEND="Agg", **extra)
    return env


def _build(root: Path, site: Path, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(root / "mkdocs.yml"), "--site-dir", str(site)],
        cwd=str(root), env=_mkdocs_env(**env), capture_output=True, text=True, timeout=900,
    )


@functools.lru_cache(maxsize=None)
def _site() -> Path:
    given = os.environ.get("DITSMPC_SITE")
    if given:
        return Path(given)
    pytest.importorskip("mkdocs")
    pytest.importorskip("mkdocstrings")
    site = ROOT / "build" / "docs-site"
    proc = _build(ROOT, site)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return site


@pytest.fixture(scope="module")
def site() -> Path:
    return _site()


def _nav_pages() -> list:
    """Every page of mkdocs.yml's nav as its built .html path."""
    text = (ROOT / "mkdocs.yml").read_text()
    nav = text.split("\nnav:\n", 1)[1]
    return [m.replace(".md", ".html") for m in re.findall(r"([\w/.-]+\.md)\s*$", nav, flags=re.M)]


def test_every_nav_page_and_figure_is_built(site):
    pages = _nav_pages()
    assert len(pages) >= 20
    for page in pages:
        assert (site / page).is_file(), page
    for tutorial in ("quickstart", "reproduce", "robustness", "own_loop", "urdf", "embedding_c"):
        html = (site / "tutorials" / f"{tutorial}.html").read_text()
        imgs = re.findall(r'<img[^>]+src="([^"]+)"', html)
        assert imgs, tutorial
        for src in imgs:
            assert (site / "tutorials" / src).is_file(), (tutorial, src)
        # The page shows what its code printed.
        printed = (TUTORIAL_OUT / tutorial / "output.txt").read_text().splitlines()
        assert printed and all(line.strip()[:40] in _text(html) for line in printed[:3] if line.strip()), tutorial


def _text(html_text: str) -> str:
    import html

    return html.unescape(re.sub(r"<[^>]+>", "", html_text))


def test_api_reference_is_read_from_the_stub(site):
    page = _text((site / "api" / "controller.html").read_text())
    # Sentences that are only in the stub's docstrings (not in the binary's).
    assert "Other Parameters" in page and "Default 0.975." in page.replace("``", "")
    assert "to_control" in page and "StateSpace(A, B, C, 0, dt=Ts)" in page
    # The constructor's parameters (``__new__`` in the stub) are the class's signature.
    plants = re.sub(r"\s+", "", _text((site / "api" / "plants.html").read_text()))
    assert "Arm2(v:Optional[float]=None,q01:Optional[float]=None" in plants


COPY = ("mkdocs.yml", "README.md", "ARCHITECTURE.md", "BENCHMARKS.md", "CHANGELOG.md", "docs", "python", "scripts")


def _copy_tree(dest: Path) -> None:
    dest.mkdir(parents=True)
    for name in COPY:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pdf"))
        else:
            shutil.copy2(src, dest / name)
    shutil.copytree(TUTORIAL_OUT, dest / "build" / "docs-tutorials")


def test_strict_build_fails_on_a_broken_copy(site, tmp_path):
    """A copy of the sources that built the site (in strict mode, with no warning), with two
    faults: a docstring referencing a name that does not exist, and a page linking to a page
    that does not exist. The strict build fails, and its only warnings are those two."""
    bad = tmp_path / "bad"
    _copy_tree(bad)
    sim = bad / "python" / "ditsmpc" / "simulate.py"
    text = sim.read_text()
    marker = "One closed-loop run of ``controller``"
    assert marker in text
    sim.write_text(text.replace(marker, "See [ditsmpc.NoSuchFunction][]. " + marker, 1))
    page = bad / "docs" / "tutorials" / "quickstart.md"
    page.write_text(page.read_text() + "\nSee [a page that is not there](missing_page.md).\n")
    proc = _build(bad, tmp_path / "bad-site", DITSMPC_DOCS_TUTORIALS="reuse")
    log = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "Aborted with 2 warnings in strict mode" in log, log[-3000:]
    warnings = [line for line in log.splitlines() if line.startswith("WARNING")]
    assert len(warnings) == 2, warnings
    assert any("NoSuchFunction" in w for w in warnings) and any("missing_page.md" in w for w in warnings), warnings


# --------------------------------------------------------------------------------------------
# Headless Chromium
# --------------------------------------------------------------------------------------------


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("no chromium (scripts/test.sh installs Debian's package)")


def _chrome(*args: str, timeout: float = 120) -> str:
    cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
           "--disable-background-networking", "--disable-component-update", "--disable-sync", "--mute-audio", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


class _Quiet(http.server.SimpleHTTPRequestHandler):
    """The site's files, and ``/_wait``: an answer after 0.1 s of real time. Chromium's
    virtual time (``--virtual-time-budget``) runs ahead of the clock while nothing is pending,
    and would let a page's polling loop end before the search worker (real CPU time) is ready;
    it waits for a pending request, so the checker page polls through ``/_wait``."""

    def do_GET(self):
        if self.path.startswith("/_wait"):
            import time

            time.sleep(0.1)
            self.send_response(204)
            self.end_headers()
            return
        super().do_GET()

    def log_message(self, *args):  # noqa: D401 - silence the per-request log
        pass


@pytest.fixture(scope="module")
def served(site, tmp_path_factory):
    """A copy of the site served on 127.0.0.1 (Material's search worker needs http), with
    the checker page beside it."""
    root = tmp_path_factory.mktemp("served") / "site"
    shutil.copytree(site, root)
    handler = functools.partial(_Quiet, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield root, f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


CHECKER = """<!DOCTYPE html><html><head><meta charset="utf-8"><title>checker</title></head><body>
<pre id="result">running</pre>
<script>
const pages = PAGES;
const results = [];
const sleep = () => fetch("/_wait", {cache: "no-store"}).catch(() => null);
function load(frame, url) {
  return new Promise(resolve => { frame.onload = () => resolve(); frame.src = url; });
}
async function imagesSettled(doc) {
  for (let i = 0; i < 50; i++) {
    if ([...doc.images].every(im => im.complete)) return;
    await sleep();
  }
}
async function main() {
  const frame = document.createElement("iframe");
  frame.style.width = "1280px"; frame.style.height = "900px";
  document.body.appendChild(frame);
  for (const page of pages) {
    const head = await fetch(page, {method: "HEAD", cache: "no-store"});
    if (!head.ok) { results.push({page, status: head.status}); continue; }
    await load(frame, page);
    const doc = frame.contentDocument, win = frame.contentWindow;
    await imagesSettled(doc);
    const imgs = [...doc.images];
    const external = win.performance.getEntriesByType("resource").map(e => e.name)
      .filter(n => !n.startsWith(location.origin) && !n.startsWith("data:"));
    // Code that needs a horizontal scroll bar at 1280 pixels: its first characters.
    const wide = [...doc.querySelectorAll("pre > code")].filter(c => c.scrollWidth > c.clientWidth + 1)
      .map(c => c.textContent.trim().slice(0, 40));
    // Tables that need a horizontal scroll bar (Material wraps each in a scrolling box).
    const wideTables = [...doc.querySelectorAll(".md-typeset__scrollwrap")]
      .filter(w => w.scrollWidth > w.clientWidth + 1).length;
    results.push({page, status: head.status, title: doc.title, wideTables, h1: (doc.querySelector("h1") || {}).textContent || "",
      images: imgs.length, broken: imgs.filter(im => !(im.complete && im.naturalWidth > 0)).map(im => im.getAttribute("src")),
      external, wide});
  }
  // Search: Material opens the search with the query of "?q=" and answers once its worker
  // has built the index.
  await load(frame, "index.html?q=monte_carlo");
  let hits = 0;
  for (let i = 0; i < 300 && !hits; i++) {
    await sleep();
    hits = frame.contentDocument.querySelectorAll(".md-search-result__item").length;
  }
  document.getElementById("result").textContent = JSON.stringify({results, search_hits: hits});
}
main().catch(e => { document.getElementById("result").textContent = "ERROR " + e; });
</script></body></html>
"""


def _dumped_json(dom: str, element: str = "result") -> dict:
    m = re.search(rf'<pre id="{element}">(.*?)</pre>', dom, flags=re.S)
    assert m, dom[-2000:]
    text = m.group(1)
    import html

    text = html.unescape(text)
    assert not text.startswith(("running", "ERROR")), text
    return json.loads(text)


def test_site_in_headless_chromium(served):
    root, url = served
    pages = _nav_pages() + ["tutorials/figures/report.html"]
    (root / "_checker.html").write_text(CHECKER.replace("PAGES", json.dumps(pages)))
    dom = _chrome("--virtual-time-budget=120000", "--dump-dom", f"{url}/_checker.html", timeout=300)
    found = _dumped_json(dom)
    by_page = {r["page"]: r for r in found["results"]}
    assert set(by_page) == set(pages)
    for page, r in by_page.items():
        assert r["status"] == 200 and r["h1"].strip(), (page, r)            # the page is there
        assert not r["broken"], (page, r["broken"])                          # every image loaded
        assert not r["external"], (page, r["external"])                      # nothing from the network
    for tutorial in ("quickstart", "reproduce", "robustness", "own_loop", "urdf", "embedding_c"):
        assert by_page[f"tutorials/{tutorial}.html"]["images"] >= 1
        # The tutorials' code (and their printed output) fits the page: no scroll bar.
        assert not by_page[f"tutorials/{tutorial}.html"]["wide"], (tutorial, by_page[f"tutorials/{tutorial}.html"]["wide"])
        assert not by_page[f"tutorials/{tutorial}.html"]["wideTables"], tutorial
    print({p: r["wideTables"] for p, r in by_page.items() if r.get("wideTables")})  # for the record (-s)
    assert not by_page["index.html"]["wide"], by_page["index.html"]["wide"]
    assert by_page["tutorials/figures/report.html"]["images"] == len(list((TUTORIAL_OUT / "reproduce").glob("*.png")))
    assert found["search_hits"] > 0                                          # search answers


REPORT_CHECK = """<script>
window.addEventListener("load", () => {
  const imgs = [...document.images];
  const external = performance.getEntriesByType("resource").map(e => e.name).filter(n => !n.startsWith("data:"));
  const out = document.createElement("pre"); out.id = "check";
  out.textContent = JSON.stringify({images: imgs.length,
    decoded: imgs.filter(im => im.complete && im.naturalWidth > 0).length, external});
  document.body.appendChild(out);
});
</script></body>"""


def test_html_report_opens_offline_with_every_figure(site, tmp_path):
    report = site / "tutorials" / "figures" / "report.html"
    text = report.read_text()
    pngs = sorted((TUTORIAL_OUT / "reproduce").glob("*.png"))
    assert len(pngs) >= 18
    for png in pngs:                                   # every figure reproduce wrote, inline
        assert "data:image/png;base64," + base64.b64encode(png.read_bytes()).decode() in text, png.name
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)      # no remote resource
    assert "python -m ditsmpc reproduce" in text and ditsmpc.__version__ in text
    assert "Verdicts" in text and "paper MSE" in text
    # Offline: a copy alone in a folder, opened from the file system with every host unresolvable.
    alone = tmp_path / "report.html"
    alone.write_text(text.replace("</body>", REPORT_CHECK, 1))
    dom = _chrome("--host-resolver-rules=MAP * ~NOTFOUND", "--virtual-time-budget=10000", "--dump-dom", alone.as_uri())
    found = _dumped_json(dom, "check")
    assert found == {"images": len(pngs), "decoded": len(pngs), "external": []}


def test_screenshots(site):
    """Screenshots of the home page, the Controller API page and a tutorial, for a person to
    look at (build/docs-screenshots); the test checks they were written."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    for name, page, height in (("home", "index.html", 1400), ("api_controller", "api/controller.html", 2400),
                               ("tutorial_quickstart", "tutorials/quickstart.html", 2400)):
        out = SCREENSHOTS / f"{name}.png"
        out.unlink(missing_ok=True)
        _chrome("--hide-scrollbars", f"--window-size=1280,{height}", f"--screenshot={out}", (site / page).as_uri())
        assert out.stat().st_size > 20_000, name
