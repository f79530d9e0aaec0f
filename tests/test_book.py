"""The companion book: ``repro book`` builds it, the HTML holds the seven Section V figures and
the whole check report, and a real headless Chromium loads every page without a broken image or
a console error from the book's own files.

The build takes several minutes (the checks, the quick reproduction and the benchmarks are
generated first), so those tests are ``slow``.  Set ``REPRO_BOOK_HTML`` to the HTML folder of an
existing build (``book/_build/html`` after ``repro book --quick``) to check that build instead
of making a new one.  The other tests are fast: they exercise the HTML verification, the check
report table, the command's errors, the caching decisions (the check report's cache entries,
the page stamps that decide which pages execute again) and the end of every process a killed
``repro book`` started, on small synthetic inputs.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from repro import book as rb
from repro.errors import ReproInputError

BOOK = Path(__file__).resolve().parents[1] / "book"

CHROMIUM = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def repro(*args: str, timeout: float = 600, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "repro.cli", *args], capture_output=True, text=True, timeout=timeout,
                          env=env)


# --- fast tests: verification and report on synthetic inputs -------------------------------------

PNG_1x1 = base64.b64decode("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8DwHwAFBQIAX8jx0gAAAABJRU5ErkJggg==")


def _fake_book(root: Path, figures=rb.FIGURES, labels=None, broken: str | None = None) -> Path:
    html = root / "html"
    (html / "_images").mkdir(parents=True)
    (html / "index.html").write_text("<html><body>index</body></html>")
    pages: dict[str, list[str]] = {}
    for label, page in figures.items():
        pages.setdefault(page, []).append(label)
    for page, labels_on_page in pages.items():
        body = []
        for label in labels_on_page:
            img = html / "_images" / f"{label}.png"
            img.write_bytes(b"not a png" if label == broken else PNG_1x1)
            body.append(f'<figure class="align-default" id="{rb.figure_id(label)}"><div class="cell_output">'
                        f'<img alt="x" src="_images/{label}.png" /></div><figcaption>{label}</figcaption></figure>')
        (html / f"{page}.html").write_text("<html><body>" + "".join(body) + "</body></html>")
    keys = rb.registered_checks() if labels is None else labels
    rows = "".join(f"<tr><td>{k}</td><td>x &lt; 1</td></tr>" for k in keys)
    (html / "checks.html").write_text(f'<html><body><table id="{rb.CHECK_TABLE_ID}"><tbody>{rows}</tbody></table>'
                                      "</body></html>")
    return html


def test_verify_accepts_a_complete_book(tmp_path):
    assert rb.verify_html(_fake_book(tmp_path)) == []


def test_verify_names_a_missing_figure(tmp_path):
    figures = {k: v for k, v in rb.FIGURES.items() if k != "SO32"}
    problems = rb.verify_html(_fake_book(tmp_path, figures))
    assert len(problems) == 1 and "SO32" in problems[0] and "fig-so32" in problems[0]


def test_verify_names_a_broken_image(tmp_path):
    problems = rb.verify_html(_fake_book(tmp_path, broken="S2"))
    assert len(problems) == 1 and "S2" in problems[0] and "no readable image" in problems[0]


def test_verify_names_missing_checks(tmp_path):
    keys = rb.registered_checks()
    problems = rb.verify_html(_fake_book(tmp_path, labels=keys[1:]))
    assert len(problems) == 1 and keys[0] in problems[0]


def test_verify_names_scripts_from_the_network_or_missing(tmp_path):
    html = _fake_book(tmp_path)
    (html / "_static").mkdir()
    (html / "_static" / "here.js").write_text("")
    (html / "models.html").write_text('<html><head><script src="_static/here.js?v=1"></script>'
                                      '<script async src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js">'
                                      '</script><script src="_static/mathjax/MathJax.js?v=2"></script></head></html>')
    (html / "notes.html").write_text((html / "models.html").read_text())
    problems = rb.verify_html(html)
    assert len(problems) == 2, problems
    assert problems[0].startswith("models.html and 1 more page(s) loads a script from the network")
    assert "cdn.jsdelivr.net" in problems[0]
    assert "lacks" in problems[1] and "_static/mathjax/MathJax.js" in problems[1]


def test_check_report_lists_every_registered_check_once_per_space():
    from theorems.registry import load_all

    checks = load_all()
    key = next(iter(checks))
    c = checks[key]
    space = c.space_names()[0]
    record = {"label": c.label, "part": c.part, "statement": c.statement, "space": space, "passed": False,
              "measured": 2.0, "bound": 1.0, "sense": "<=", "in_hypothesis": True, "source": c.source,
              "negative_control": {"name": c.control_name, "caught": True, "measured": 3.0, "bound": 1.0}}
    frame = rb.check_report([record])
    assert len(frame) == sum(len(ch.space_names()) for ch in checks.values())
    assert set(frame["check"]) == set(checks)
    row = frame[(frame["check"] == key) & (frame["space"] == space)].iloc[0]
    assert row["status"] == "FAIL" and row["control caught"]
    others = frame[~((frame["check"] == key) & (frame["space"] == space))]
    assert others["status"].str.startswith("not run").all()
    html = rb.check_report_html(frame)
    assert f'<table id="{rb.CHECK_TABLE_ID}"' in html and html.count("<tr class=") == len(frame)
    assert "check-fail" in html and "&lt;" not in key  # the failed check is marked as such


def test_check_report_escapes_text():
    from theorems.registry import load_all

    c = next(iter(load_all().values()))
    record = {"label": c.label, "part": c.part, "statement": "<script>alert(1)</script> & y < 1",
              "space": c.space_names()[0], "passed": True, "measured": 0.5, "bound": [0, 1], "sense": "in",
              "in_hypothesis": None, "source": "/nowhere/x.py:3",
              "negative_control": {"name": "<b>c</b>", "caught": True, "measured": 5.0, "bound": [0, 1]}}
    html = rb.check_report_html(rb.check_report([record]))
    assert "<script>" not in html and "&lt;script&gt;" in html and "&lt;b&gt;c&lt;/b&gt;" in html
    assert "in [0, 1]" in html


def test_evidence_html_flattens_nested_dicts():
    html = rb.evidence_html({"a": {"b": 1.0, "c": [1, 2]}, "d <": "x"}, 0.5)
    assert "a / b" in html and "[1, 2]" in html and "d &lt;" in html and "0.50 s" in html


def _book_extra(tmp_path: Path, importable: bool) -> dict[str, str]:
    """An environment whose jupyter-book and myst-nb are stand-ins: empty modules when
    ``importable`` (so the command gets past its check of the book extra), else modules that
    fail to import, as when the extra is not installed."""
    fake = tmp_path / ("extra" if importable else "no-extra")
    for name in ("jupyter_book", "myst_nb"):
        (fake / name).mkdir(parents=True, exist_ok=True)
        (fake / name / "__init__.py").write_text("" if importable else f"raise ImportError({f'No module named {name!r}'!r})\n")
    path = [str(fake), *filter(None, [os.environ.get("PYTHONPATH")])]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(path))


def test_book_command_is_listed_and_rejects_missing_data(tmp_path):
    assert "book" in repro("--help").stdout
    out = repro("book", "--reuse-data", "--data", str(tmp_path / "none"), env=_book_extra(tmp_path, True))
    assert out.returncode == 2, out.stderr
    assert "lacks" in out.stderr and "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_book_without_the_extra_fails_at_once_in_one_line(tmp_path):
    t0 = time.perf_counter()
    out = repro("book", "--quick", "--out", str(tmp_path / "out"), "--data", str(tmp_path / "data"), timeout=120,
                env=_book_extra(tmp_path, False))
    assert out.returncode == 2, out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert 'pip install -e ".[book]"' in line and "Traceback" not in out.stderr
    assert time.perf_counter() - t0 < 30 and not (tmp_path / "data").exists()  # no work was started


# --- caching decisions: the check report, the page stamps (fast, on synthetic inputs) ----------------

class _FakeRecord:
    def __init__(self, check, space: str, run: int) -> None:
        self.data = {"label": check.label, "part": check.part, "space": space, "passed": True, "run": run,
                     "negative_control": {"caught": True}}

    def to_json(self) -> dict:
        return dict(self.data)


@pytest.fixture
def fake_checks(monkeypatch):
    """Two check modules of two pairs each; run_pairs replaced by a recorder of what it was asked to run,
    and the code of each module by a value the test sets."""
    import theorems.registry as registry
    import theorems.runner as runner
    from repro.book import check_cache

    checks = registry.load_all()
    pairs = [(checks[k], sp) for k in ("chow/bracket-rank", "eq:reacp/admissible") for sp in ("euclidean", "sphere")]
    ran: list[list[tuple[str, str]]] = []
    code = {"theorems.chow": "a", "theorems.eq_reacp": "b"}

    def run_pairs(todo, jobs=1, profile=None, progress=False, on_start=None):
        ran.append([(c.key, sp) for c, sp in todo])
        if on_start is not None:
            on_start()
        return [_FakeRecord(c, sp, len(ran)) for c, sp in todo]

    monkeypatch.setattr(registry, "select", lambda labels, spaces, include_slow=True: list(pairs))
    monkeypatch.setattr(runner, "run_pairs", run_pairs)
    monkeypatch.setattr(check_cache, "module_code", lambda module: code[module])
    monkeypatch.setattr(check_cache, "constant_pool", lambda: "pool")
    return check_cache, ran, code


def test_a_cached_check_module_is_reused_and_recomputed_when_its_code_changes(tmp_path, fake_checks):
    check_cache, ran, code = fake_checks
    started: list[int] = []
    first = check_cache.report(True, 1, tmp_path, "test", on_start=lambda: started.append(len(ran)))
    assert len(ran) == 1 and len(ran[0]) == 4 and set(first.run) == {"theorems.chow", "theorems.eq_reacp"}
    again = check_cache.report(True, 1, tmp_path, "test", on_start=lambda: started.append(len(ran)))
    assert len(ran) == 1 and again.run == () and again.records == first.records  # nothing changed: all reused
    assert started == [1, 1]  # once per report: when the checks run, and at once when none has to
    code["theorems.eq_reacp"] = "b2"  # one check module's code changed: only its checks run
    third = check_cache.report(True, 1, tmp_path, "test")
    assert ran[-1] == [("eq:reacp/admissible", "euclidean"), ("eq:reacp/admissible", "sphere")]
    assert third.run == ("theorems.eq_reacp",)
    assert [r["run"] for r in third.records] == [1, 1, 2, 2]  # in the registry's order, the others from the cache
    full = check_cache.report(False, 1, tmp_path, "test")  # the other mode has entries of its own
    assert len(ran[-1]) == 4 and len(full.records) == 4


def test_a_damaged_check_cache_entry_is_recomputed(tmp_path, fake_checks):
    check_cache, ran, _ = fake_checks
    first = check_cache.report(True, 1, tmp_path, "test")
    entry = next(p for p in first.entries if p.name == "theorems.chow.json")
    entry.write_bytes(entry.read_bytes()[:-20])  # truncated
    check_cache.report(True, 1, tmp_path, "test")
    assert ran[-1] == [("chow/bracket-rank", "euclidean"), ("chow/bracket-rank", "sphere")]
    data = json.loads(entry.read_text())  # rewritten whole, with a sidecar that matches it
    data["records"][0]["passed"] = False  # edited: its sidecar's hash no longer matches
    entry.write_text(json.dumps(data))
    assert check_cache.report(True, 1, tmp_path, "test").records[0]["passed"] is True
    assert ran[-1][0] == ("chow/bracket-rank", "euclidean")
    entry.with_name(entry.name + ".provenance.json").unlink()  # no sidecar: not trusted either
    check_cache.report(True, 1, tmp_path, "test")
    assert len(ran) == 4


def test_a_check_modules_code_covers_the_modules_it_imports():
    from repro.book.check_cache import _imported, _module_file

    found = _imported("theorems.thm_stablin", _module_file("theorems.thm_stablin"))
    assert {"theorems.cases", "theorems.registry", "theorems.strategies", "repro.grid.operator",
            "repro.grid.spectrum"} <= found
    assert not any(m.startswith(("numpy", "hypothesis")) for m in found)


def _page_module(tmp_path: Path, body_f: str = "return 1", body_g: str = "return 2", top: str = "K = 3") -> Path:
    path = tmp_path / "figs.py"
    path.write_text(f'"""A module."""\n{top}\n\n\ndef f():\n    """F."""\n    {body_f}\n\n\n'
                    f"def g():\n    {body_g}\n\n\n@staticmethod\ndef h():\n    return 4\n")
    return path


def _stamp(tmp_path: Path, modules: dict[str, list[int]], files: list[Path], opaque=None) -> dict:
    from repro.book import pages
    from repro.io import sha256_file

    pending = {"page": "p", "env": {"A": "1"}, "python": __import__("platform").python_version(), "dists": {},
               "files": {str(f): sha256_file(f) for f in files}, "dirs": {},
               "modules": {p: {"sha256": sha256_file(p), "ran": ran} for p, ran in modules.items()},
               "opaque": opaque}
    return pages.finish(pending, "hash", tmp_path)


def test_a_page_stamp_holds_until_what_the_page_read_or_ran_changes(tmp_path):
    from repro.book import pages

    mod = _page_module(tmp_path)
    data = tmp_path / "data.json"
    data.write_text("[1]")
    stamp = _stamp(tmp_path, {str(mod): [5]}, [data])  # f (lines 5-7) ran, g did not
    assert stamp["modules"][str(mod)]["leave_out"] == ["g"]  # h is decorated: never left out
    env = {"A": "1"}
    assert pages.why_stale(stamp, env) is None
    _page_module(tmp_path, body_g="return 22")  # a function the page did not run
    assert pages.why_stale(stamp, env) is None
    _page_module(tmp_path, body_f="return 11")  # the function it ran
    assert "code it ran" in pages.why_stale(stamp, env)
    _page_module(tmp_path, top="K = 33")  # the module's top-level code
    assert "code it ran" in pages.why_stale(stamp, env)
    _page_module(tmp_path)
    assert pages.why_stale(stamp, env) is None
    assert "other data" in pages.why_stale(stamp, {"A": "2"})
    data.write_text("[2]")
    assert "data.json changed" in pages.why_stale(stamp, env)


def test_a_figure_edit_stales_only_the_pages_that_drew_that_figure(tmp_path):
    """With the real figure module: one page ran bi1, another so31; an edit inside bi1 stales the first only."""
    import ast

    from repro.book import pages

    src = (Path(rb.ROOT) / "repro" / "plotting" / "figures.py").read_text()
    mod = tmp_path / "figures.py"
    mod.write_text(src)
    plain = pages.plain_functions(ast.parse(src))
    helpers = [fn.lineno for name, fn in plain.items() if name.startswith("_")]
    drew = {page: _stamp(tmp_path, {str(mod): [plain[fig].lineno, *helpers]}, [])
            for page, fig in (("brockett", "bi1"), ("so3", "so31"))}
    bi1 = plain["bi1"]
    first = bi1.body[1] if ast.get_docstring(bi1) is not None else bi1.body[0]
    lines = src.splitlines(keepends=True)
    lines.insert(first.lineno - 1, " " * first.col_offset + "_ = 0\n")  # one statement more inside bi1
    mod.write_text("".join(lines))
    assert "code it ran" in pages.why_stale(drew["brockett"], {"A": "1"})
    assert pages.why_stale(drew["so3"], {"A": "1"}) is None


def test_a_failed_reproduction_beside_the_checks_fails_the_data_step_in_one_line(tmp_path, monkeypatch):
    """The reproduction runs as a child beside the checks; when it fails, the data step stops with its
    exit code and last line (and the log's path), and writes no index of it."""
    from repro.book import check_cache
    from repro.book.data import REPRODUCE_LOG, DataOptions, generate

    data = tmp_path / "data"
    data.mkdir()
    (data / "reproduce").write_text("a file where the reproduction's folder goes\n")
    def report(*_, on_start, **__):  # every module from the cache: the reproduction starts at once
        on_start()
        return check_cache.CheckRun([], 0, (), 0.0, ())

    monkeypatch.setattr(check_cache, "report", report)
    with pytest.raises(ReproInputError, match=r"reproduction failed \(exit 2\): .*is an existing file, not a folder"):
        generate(data, options=DataOptions(quick=True, jobs=1))
    assert (data / REPRODUCE_LOG).is_file() and not (data / "reproduction.json").exists()


def _makespan(order: list[str], cost: dict[str, float], sizes: list[int], nproc: int) -> float:
    """When the last chunk ends: Sphinx's chunks in order, each to the first free process."""
    free = [0.0] * nproc
    start = 0
    for n in sizes:
        i = free.index(min(free))
        free[i] += sum(cost[d] for d in order[start:start + n])
        start += n
    return max(free)


def test_the_pages_are_read_in_chunks_of_equal_expected_work():
    """Sphinx's -j 2 cuts the sorted pages into consecutive chunks (``make_chunks``: 7, 7 and 1 for the
    15 pages).  With the page times of an idle build, the balanced order ends within 3 % of the best
    order (every split tried); the costliest pages filling the first chunk (the control) end 15 % or
    more after it.  (With 13 pages the alphabetical order was 18 % after the best; with the two new
    pages it is 1.3 %, so the control is the costliest-first order.)"""
    from itertools import combinations

    from repro.book.reading import TABLE, balanced

    cost = json.loads((BOOK / TABLE).read_text())
    docs = sorted(cost)
    try:
        from sphinx.util.parallel import make_chunks
    except ImportError:  # the formula of sphinx.util.parallel.make_chunks for fewer than 20 pages
        def make_chunks(args, nproc):
            n = max(len(args) // nproc, 1)
            return [args[i:i + n] for i in range(0, len(args), n)]
    sizes = [len(c) for c in make_chunks(docs, 2)]
    order = balanced(docs, cost, sizes, 2)
    assert sorted(order) == docs
    best = min(_makespan([*a, *b, *last], cost, sizes, 2)
               for a in combinations(docs, sizes[0])
               for rest in [[d for d in docs if d not in a]]
               for b in combinations(rest, sizes[1])
               for last in [[d for d in rest if d not in b]])
    assert _makespan(order, cost, sizes, 2) <= 1.03 * best, (order, best)
    costliest_first = sorted(docs, key=lambda d: -cost[d])
    assert _makespan(costliest_first, cost, sizes, 2) >= 1.15 * best
    assert balanced(docs, cost, [len(docs)], 2) == docs and balanced(docs, cost, sizes, 1) == docs  # serial reading


def test_the_shipped_page_times_name_exactly_the_pages_of_the_table_of_contents():
    from repro.book.pages import toc_pages
    from repro.book.reading import TABLE

    times = json.loads((BOOK / TABLE).read_text())
    assert sorted(times) == sorted(toc_pages(BOOK))
    assert all(isinstance(v, (int, float)) and v > 0 for v in times.values())


def test_reading_costs_prefer_this_machines_last_execution_and_charge_little_for_a_cached_page(tmp_path):
    from repro.book import reading

    book = tmp_path / "book"
    (book / "_ext").mkdir(parents=True)
    (book / reading.TABLE).write_text(json.dumps({"a": 10.0, "b": 20.0, "c": 30.0}))
    folder = tmp_path / "pages"
    reading.record_seconds(folder, {"a": 4.0})
    reading.record_seconds(folder, {"b": 7.0})  # a later build executed b only: a keeps its time
    costs = reading.write_costs(folder, book, ["a", "b", "c", "d", "e"], stale=["a", "b", "d"])
    # d has no time of its own: the median of the times known (4, 7, 30)
    assert costs == {"a": 4.0, "b": 7.0, "c": reading.READ_SECONDS, "d": 7.0, "e": reading.READ_SECONDS}
    assert reading.read_costs(folder) == costs  # what the Sphinx extension reads


def _cached_notebooks(cache_dir: Path, book: Path, names: list[str]) -> dict:
    """Cache records of one-cell notebooks for the pages ``names``, by page."""
    import nbformat
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    cache = get_cache(str(cache_dir))
    records = {}
    for name in names:
        nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(f"print({name!r})")],
                                      metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                               "language": "python"}})
        records[name] = cache.cache_notebook_bundle(CacheBundleIn(nb, str(book / f"{name}.md")), check_validity=False)
    return records


def test_page_invalidation_drops_exactly_the_pages_whose_inputs_changed(tmp_path):
    pytest.importorskip("jupyter_cache")
    from repro.book import pages
    from repro.io import write_json_atomic

    book = tmp_path / "book"
    book.mkdir()
    store = pages.PageStore(tmp_path / "_build")
    recs = _cached_notebooks(store.cache, book, ["intro", "brockett", "so3"])
    pks = {name: r.pk for name, r in recs.items()}
    inputs = {name: tmp_path / f"{name}.json" for name in pks}
    for f in inputs.values():
        f.write_text("1")
    env = {"A": "1"}
    stamps = {str(r.pk): {**_stamp(tmp_path, {}, [inputs[name]]), "page": name, "hashkey": r.hashkey}
              for name, r in recs.items()}
    stamps[str(pks["so3"])]["hashkey"] = "another execution"  # not the stamp of this record
    write_json_atomic(store.stamps, stamps)
    inputs["brockett"].write_text("2")
    decided = pages.invalidate(store, book, ["intro", "brockett", "so3", "models"], env)
    assert decided.kept == ("intro",)
    assert set(decided.stale) == {"brockett", "so3", "models"}  # changed input; no valid stamp; never executed
    assert "brockett.json changed" in decided.stale["brockett"]
    assert json.loads(store.reread.read_text()) == ["brockett", "models", "so3"]
    left = {r.pk for r in pages._records(store)}
    assert left == {pks["intro"]} and set(json.loads(store.stamps.read_text())) == {str(pks["intro"])}


def test_adopt_stamps_the_records_a_build_made(tmp_path):
    pytest.importorskip("jupyter_cache")
    from repro.book import pages
    from repro.io import write_json_atomic

    book = tmp_path / "book"
    book.mkdir()
    store = pages.PageStore(tmp_path / "_build")
    _cached_notebooks(store.cache, book, ["intro"])
    before = pages.record_keys(store)
    new = {name: r.pk for name, r in _cached_notebooks(store.cache, book, ["checks"]).items()}
    data = tmp_path / "checks.json"
    data.write_text("[]")
    pending = _stamp(tmp_path, {}, [data])
    write_json_atomic(store.pending / "checks.json", {**pending, "page": "checks", "modules": {}})
    assert pages.adopt(store, book, before, tmp_path) == ["checks"]
    stamps = json.loads(store.stamps.read_text())
    assert list(stamps) == [str(new["checks"])]
    assert stamps[str(new["checks"])]["files"] == {str(data): pending["files"][str(data)]}
    assert not store.pending.exists()


def test_the_recorder_notes_reads_listings_and_python_processes(tmp_path):
    import cProfile

    from repro.book.recorder import Recorder

    root = tmp_path / "repo"
    (root / "__pycache__").mkdir(parents=True)
    (root / "a.txt").write_text("a")
    rec = Recorder(cProfile.Profile(), root, "page", tmp_path / "build" / ".repro-pages")
    rec.audit("open", (str(root / "a.txt"), "r", 0))
    rec.audit("open", (str(root / "b.txt"), "w", 0))  # written, not read
    rec.audit("open", (str(root / "__pycache__" / "x.pyc"), "rb", 0))  # a cache of code
    rec.audit("open", (str(tmp_path / "elsewhere.txt"), "r", 0))  # outside the repository and the data
    rec.audit("os.listdir", (str(root),))
    frozen = {}
    exec(compile("def read(rec, path):\n    rec.audit('open', (path, 'r', 0))\n",
                 "<frozen importlib._bootstrap_external>", "exec"), frozen)
    frozen["read"](rec, str(root / "c.py"))  # the import system reading code
    assert rec.reads == {str(root / "a.txt")} and rec.listed == {str(root)}
    rec.audit("subprocess.Popen", ("git", ["git", "status"], None, None))
    assert rec.opaque is None
    rec.audit("subprocess.Popen", (sys.executable, [sys.executable, "-c", "1"], None, None))
    assert rec.opaque and sys.executable in rec.opaque


def test_code_compiled_without_running_is_decorated():
    """Page stamps leave out the plain functions that did not run; a function compiled by numba
    (which runs without a Python frame) must therefore be decorated, never compiled by a call."""
    import ast

    compilers = {"jit", "njit", "vectorize", "guvectorize", "cfunc", "generated_jit", "stencil"}
    found = []
    for pkg in ("repro", "theorems"):
        for path in sorted((Path(rb.ROOT) / pkg).rglob("*.py")):
            tree = ast.parse(path.read_bytes())
            decorators = {id(d) for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
                          for d in n.decorator_list}
            for n in ast.walk(tree):
                if isinstance(n, ast.Call) and id(n) not in decorators:
                    f = n.func
                    name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
                    if name in compilers:
                        found.append(f"{path.relative_to(rb.ROOT)}:{n.lineno}")
    assert not found, found


# --- children: none outlives repro book ----------------------------------------------------------

def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


def _children(pid: int) -> list[int]:
    """The live children of ``pid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            state, ppid = stat.read_text().rsplit(")", 1)[1].split()[:2]
        except (OSError, IndexError, ValueError):
            continue
        if int(ppid) == pid and state != "Z":
            found.append(int(stat.parent.name))
    return found


def _cmdline(pid: int) -> list[bytes]:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return []


def _wait_until(condition, timeout: float, step: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(step)
    return condition()


def _end(*pids: int) -> None:
    for pid in pids:
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)


linux_only = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads processes from /proc (Linux)")


@linux_only
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT], ids=lambda s: s.name)
def test_a_killed_book_leaves_no_check_running(tmp_path, sig):
    """``repro book`` is killed while its check workers (spawned by ``theorems.runner``) run the
    checks and the reproduction beside them has started; the workers, the reproduction, and every
    other child, end with it."""
    cmd = [sys.executable, "-m", "repro.cli", "book", "--quick", "--jobs", "2", "--out", str(tmp_path / "out"),
           "--data", str(tmp_path / "data")]
    book = subprocess.Popen(cmd, env=_book_extra(tmp_path, True), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    children: list[int] = []

    def workers_started() -> bool:  # both check workers run (past their exec), and the reproduction
        children[:] = _children(book.pid)
        lines = [_cmdline(c) for c in children]
        return (sum(any(b"spawn_main" in arg for arg in line) for line in lines) == 2
                and any(b"reproduce" in line for line in lines))

    def alive() -> list[int]:
        return [c for c in children if _alive(c)]

    try:
        assert _wait_until(workers_started, 120), f"repro book started no check workers: {children}"
        time.sleep(1.0)  # into the checks
        os.kill(book.pid, sig)
        book.wait(30)
        assert _wait_until(lambda: not alive(), 15), f"{alive()} outlived repro book ({sig.name})"
    finally:
        _end(book.pid, *children)
        book.wait()


_CHILD = """
import os, subprocess, sys, time
grandchild = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
with open(sys.argv[1] + ".tmp", "w") as fh:
    fh.write(f"{os.getpid()} {grandchild.pid}")
os.replace(sys.argv[1] + ".tmp", sys.argv[1])
time.sleep(120)
"""


@linux_only
def test_run_child_ends_the_childs_whole_group_on_sigterm(tmp_path):
    """A SIGTERM to the parent ends the child and the child's own children."""
    pids = tmp_path / "pids"
    parent = subprocess.Popen([sys.executable, "-c", "import sys; from repro.book import run_child; "
                               "run_child([sys.executable, '-c', sys.argv[1], sys.argv[2]])", _CHILD, str(pids)])
    try:
        assert _wait_until(pids.is_file, 60), "the child did not start"
        child, grandchild = map(int, pids.read_text().split())
        os.kill(parent.pid, signal.SIGTERM)
        assert parent.wait(30) == 128 + signal.SIGTERM
        assert _wait_until(lambda: not _alive(child) and not _alive(grandchild), 15)
    finally:
        _end(parent.pid, *(map(int, pids.read_text().split()) if pids.is_file() else ()))
        parent.wait()


def test_missing_jupyter_book_is_a_one_line_error(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_jupyter_book(name, *args, **kwargs):
        if name == "jupyter_book":
            raise ImportError("No module named 'jupyter_book'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_jupyter_book)
    with pytest.raises(ReproInputError, match=r'pip install -e "\.\[book\]"'):
        rb.build_html(tmp_path / "out", tmp_path)


def test_chapters_are_executable_myst_notebooks():
    """Every chapter in the table of contents carries the jupytext header that makes its code
    cells execute (format_name myst, format_version, jupytext_version, kernelspec python3)."""
    yaml = pytest.importorskip("yaml")
    toc = yaml.safe_load((rb.BOOK / "_toc.yml").read_text())
    files = [toc["root"]] + [c["file"] for part in toc["parts"] for c in part["chapters"]]
    assert set(rb.FIGURES.values()) | {rb.CHECK_PAGE} <= set(files)
    for name in files:
        text = (rb.BOOK / f"{name}.md").read_text()
        assert text.startswith("---\n"), name
        header = yaml.safe_load(text.split("---\n")[1])
        rep = header["jupytext"]["text_representation"]
        assert rep["format_name"] == "myst" and rep["format_version"] and rep["jupytext_version"], name
        assert header["kernelspec"]["name"] == "python3" and header["kernelspec"]["language"] == "python", name
        assert "```{code-cell} ipython3" in text, name
    config = yaml.safe_load((rb.BOOK / "_config.yml").read_text())
    assert config["execute"]["execute_notebooks"] == "cache" and config["only_build_toc_files"] is True
    assert "_generated" in config["exclude_patterns"]


def test_figure_pages_draw_and_do_not_embed_pngs():
    """The Section V figures are drawn by repro.plotting.figures in visible code cells, never
    embedded from files."""
    for label, page in rb.FIGURES.items():
        text = (rb.BOOK / f"{page}.md").read_text()
        assert f"F.{label.lower()}(" in text, (label, page)
        assert f":name: {rb.figure_id(label)}" in text, (label, page)
        assert ".png" not in text and "{image}" not in text and "hide-input" not in text, page


# --- slow tests: a real build, and a real browser ------------------------------------------------

_BUILD: dict[str, object] = {}


def _quick_build(tmp_path_factory) -> tuple[subprocess.CompletedProcess, Path, float]:
    """Build the book once per test run: ``repro book --quick --out TMP``."""
    if "html" not in _BUILD:
        out = tmp_path_factory.mktemp("book")
        env = dict(os.environ, OPENBLAS_NUM_THREADS=os.environ.get("OPENBLAS_NUM_THREADS", "1"))
        t0 = time.perf_counter()
        proc = repro("book", "--quick", "--out", str(out), "--data", str(out / "data"), timeout=3600, env=env)
        _BUILD.update(proc=proc, html=out / "_build" / "html", seconds=time.perf_counter() - t0)
    return _BUILD["proc"], _BUILD["html"], _BUILD["seconds"]  # type: ignore[return-value]


@pytest.mark.slow
def test_quick_build_holds_the_figures_and_the_check_report(tmp_path_factory):
    proc, html, seconds = _quick_build(tmp_path_factory)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "built and verified" in proc.stdout
    assert rb.verify_html(html) == []
    for label, page in rb.FIGURES.items():
        text = (html / f"{page}.html").read_text()
        assert f'id="{rb.figure_id(label)}"' in text and label in text
    report = (html / "checks.html").read_text()
    for key in rb.registered_checks():
        assert f"<td>{key}</td>" in report, key
    print(f"repro book --quick: {seconds:.0f} s")


def _chromium() -> str | None:
    for name in CHROMIUM:
        path = shutil.which(name)
        if path:
            return path
    return None


class _CDP:
    """A minimal Chrome DevTools Protocol client over one page target's websocket."""

    def __init__(self, ws_url: str) -> None:
        import websocket  # websocket-client

        self.ws = websocket.create_connection(ws_url, timeout=60, suppress_origin=True)
        self.next_id = 0
        self.events: list[dict] = []

    def call(self, method: str, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def wait_for(self, method: str, timeout: float) -> dict | None:
        import websocket

        end = time.monotonic() + timeout
        for i, ev in enumerate(self.events):
            if ev.get("method") == method:
                return self.events.pop(i)
        while time.monotonic() < end:
            self.ws.settimeout(max(0.05, end - time.monotonic()))
            try:
                msg = json.loads(self.ws.recv())
            except websocket.WebSocketTimeoutException:
                break
            if msg.get("method") == method:
                return msg
            self.events.append(msg)
        self.ws.settimeout(60)
        return None

    def close(self) -> None:
        self.ws.close()


@pytest.fixture
def browser(tmp_path):
    """A headless Chromium with a fresh profile; yields a CDP client of its page."""
    exe = _chromium()
    if exe is None:
        pytest.skip("Chromium is not installed (on Debian: apt-get install -y chromium)")
    profile = tmp_path / "profile"
    log = open(tmp_path / "chromium.log", "w")
    proc = subprocess.Popen([exe, "--headless", "--no-sandbox", "--disable-gpu", f"--user-data-dir={profile}",
                             "--remote-debugging-port=0", "--no-first-run", "--no-default-browser-check",
                             "--disable-extensions", "--disable-background-networking", "--disable-component-update",
                             "--disable-sync", "--window-size=1280,900", "about:blank"],
                            stdout=log, stderr=subprocess.STDOUT)
    cdp = None
    try:
        port_file = profile / "DevToolsActivePort"
        end = time.monotonic() + 60
        while not (port_file.is_file() and port_file.read_text().strip()) and time.monotonic() < end:
            if proc.poll() is not None:
                pytest.fail(f"Chromium exited with {proc.returncode}: {(tmp_path / 'chromium.log').read_text()[-2000:]}")
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30) as resp:
            targets = json.load(resp)
        page = next(t for t in targets if t.get("type") == "page")
        cdp = _CDP(page["webSocketDebuggerUrl"])
        for domain in ("Page", "Runtime", "Log", "Network"):
            cdp.call(f"{domain}.enable")
        # the book must not need the network: block every http(s) request outright
        cdp.call("Network.setBlockedURLs", urls=["http://*", "https://*"])
        yield cdp
    finally:
        if cdp is not None:
            cdp.close()
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=20)
        log.close()


IMAGES_JS = """
(async () => {
  const imgs = Array.from(document.images);
  await Promise.all(imgs.map(img => { img.loading = 'eager'; return img.decode().catch(() => null); }));
  return JSON.stringify(imgs.map(img => ({src: img.currentSrc || img.src, complete: img.complete,
                                           width: img.naturalWidth})));
})()
"""


MATH_JS = r"""
(() => {
  const math = Array.from(document.querySelectorAll('span.math, div.math'));
  // MathJax moves the TeX into a script element without its delimiters; left in place, it is raw
  const raw = math.filter(e => /\\\(|\\\[/.test(e.textContent)).length;
  const typeset = document.querySelectorAll('span.MathJax, div.MathJax_Display').length;
  const failed = math.filter(e => e.textContent.includes('Math Processing Error')).length;
  return JSON.stringify({math: math.length, raw: raw, typeset: typeset, failed: failed});
})()
"""


def _math(browser: _CDP, timeout: float = 30.0) -> dict:
    """How many formulas the page has, how many are still raw TeX, how many MathJax typeset."""
    end = time.monotonic() + timeout
    while True:
        res = browser.call("Runtime.evaluate", expression=MATH_JS, returnByValue=True)
        state = json.loads(res["result"]["value"])
        if state["math"] == 0 or (state["raw"] == 0 and state["typeset"] > 0) or time.monotonic() > end:
            return state
        time.sleep(0.2)


def _images(browser: _CDP, tries: int = 3) -> list[dict] | None:
    """The page's images once they are decoded; follows a redirect (index.html is one)."""
    for _ in range(tries):
        time.sleep(0.3)
        try:
            res = browser.call("Runtime.evaluate", expression=IMAGES_JS, awaitPromise=True, returnByValue=True)
        except RuntimeError as exc:
            if "navigated" not in str(exc):
                raise
            browser.wait_for("Page.loadEventFired", timeout=60)
            continue
        return json.loads(res["result"]["value"])
    return None


MATHJAX_BLANK_FONT = "Access to font at 'about:blank' from origin"


def _book_error(ev: dict, requests: dict[str, str], root: str) -> str | None:
    """A console error, uncaught exception or failed load that comes from a file of the book."""
    method, p = ev.get("method"), ev.get("params", {})
    if method == "Runtime.exceptionThrown":
        d = p.get("exceptionDetails", {})
        frames = (d.get("stackTrace") or {}).get("callFrames") or []
        urls = [d.get("url", "")] + [f.get("url", "") for f in frames]
        if any(u.startswith(root) for u in urls):
            return f"exception: {d.get('exception', {}).get('description') or d.get('text')} ({urls})"
    elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
        frames = (p.get("stackTrace") or {}).get("callFrames") or []
        if any(f.get("url", "").startswith(root) for f in frames):
            args = " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", []))
            return f"console.error: {args} ({frames[0].get('url')})"
    elif method == "Log.entryAdded":
        e = p.get("entry", {})
        # MathJax 2 probes the browser with a font at about:blank on purpose; the browser logs the
        # refusal, which MathJax expects (mathjax/MathJax#926: "the error message is normal")
        if e.get("text", "").startswith(MATHJAX_BLANK_FONT):
            return None
        if e.get("level") == "error" and e.get("url", "").startswith(root):
            return f"log: {e.get('text')} ({e.get('url')})"
    elif method == "Network.loadingFailed":
        url = requests.get(p.get("requestId"), "")
        if url.startswith(root) and not p.get("canceled"):
            return f"failed to load {url}: {p.get('errorText')}"
    return None


@pytest.mark.slow
@pytest.mark.browser
def test_browser_loads_every_page_without_broken_images_or_errors(browser, tmp_path_factory):
    t_start = time.perf_counter()
    env_html = os.environ.get("REPRO_BOOK_HTML")
    if env_html:
        html = Path(env_html).resolve()
        assert (html / "index.html").is_file(), f"REPRO_BOOK_HTML={env_html} holds no built book"
    else:
        proc, html, _ = _quick_build(tmp_path_factory)
        assert proc.returncode == 0, proc.stderr[-3000:]
    root = html.as_uri()
    pages = sorted(html.glob("*.html"))
    assert len(pages) >= 12, [p.name for p in pages]
    problems: list[str] = []
    figures_seen = formulas_seen = 0
    for page in pages:
        browser.events.clear()
        url = page.as_uri()
        browser.call("Page.navigate", url=url)
        if browser.wait_for("Page.loadEventFired", timeout=60) is None:
            problems.append(f"{page.name}: the page did not finish loading in 60 s")
            continue
        images = _images(browser)
        if images is None:
            problems.append(f"{page.name}: the page kept navigating away")
            continue
        for img in images:
            if not (img["complete"] and img["width"] > 0):
                problems.append(f"{page.name}: broken image {img['src']}")
        figures_seen += sum(1 for img in images if "/_images/" in img["src"])
        math = _math(browser)  # with the network blocked, a CDN MathJax would leave every formula raw
        formulas_seen += math["math"]
        if math["math"] and (math["raw"] or math["failed"] or not math["typeset"]):
            problems.append(f"{page.name}: of {math['math']} formulas {math['raw']} left as TeX source, "
                            f"{math['failed']} failed, {math['typeset']} typeset")
        if page.name == f"{rb.CHECK_PAGE}.html":
            rows = browser.call("Runtime.evaluate", returnByValue=True,
                                expression=f"(() => {{ const t = document.getElementById('{rb.CHECK_TABLE_ID}'); "
                                           "return t ? t.tBodies[0].rows.length : -1; })()")["result"]["value"]
            expected = _registered_pairs()
            if rows != expected:
                problems.append(f"{page.name}: the check report table has {rows} rows, expected {expected}")
        # drain what arrived while the page ran, then look for the book's own errors
        browser.wait_for("__none__", timeout=0.3)
        requests = {e["params"]["requestId"]: e["params"]["request"]["url"] for e in browser.events
                    if e.get("method") == "Network.requestWillBeSent"}
        for ev in browser.events:
            err = _book_error(ev, requests, root)
            if err:
                problems.append(f"{page.name}: {err}")
    assert figures_seen >= len(rb.FIGURES), f"only {figures_seen} images from _images/ in the whole book"
    assert formulas_seen > 0, "no formula (span.math or div.math) in the whole book"
    assert not problems, "\n".join(problems[:40])
    print(f"browser test: {len(pages)} pages in {time.perf_counter() - t_start:.1f} s")


def _registered_pairs() -> int:
    """(check, space) pairs in the registry: the rows of the check report."""
    from theorems.registry import load_all

    return sum(len(c.space_names()) for c in load_all().values())
