"""The jupyter-book build: ``jupyter-book build book -W --keep-going``, with per-page invalidation.

The build runs as a child process (:func:`repro.book.children.run_child`): Sphinx keeps global
state (its registry of extensions and the docutils settings) that a second build in the same
process would inherit, its log goes to ``<build>/build.log`` whole, and a hung kernel is ended
with the whole process group.  Before it, :func:`repro.book.pages.invalidate` drops the cached
executions whose inputs changed; after it, :func:`repro.book.pages.adopt` stamps the new ones.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import ReproInputError
from . import pages, reading
from .children import run_child
from .layout import DATA_ENV, REPO_HREF_ENV, Log, build_dir, data_folder, require_book_extra, root, say
from .recorder import ENVIRONMENT

#: lines of the build log that report a problem (Sphinx's warnings and errors, failed cells); the
#: kernel's own "[IPKernelApp] WARNING" lines about its transport are not
_PROBLEM = re.compile(r"(^|: )(WARNING|ERROR|CRITICAL|SEVERE):|Execution Failed|CellExecutionError|Exception occurred")
#: the child's program: jupyter-book's command line, with Sphinx's parallel reading (``sphinx-build -j``),
#: which jupyter-book's ``build_sphinx`` takes as ``jobs`` but its command line does not offer
_LAUNCHER = ("import functools, sys; import jupyter_book.sphinx as jbs; from jupyter_book.cli.main import main; "
             "jbs.build_sphinx = functools.partial(jbs.build_sphinx, jobs={jobs}); sys.exit(main())")
#: the file that decided, before page stamps, when the whole execution cache was stale
_OLD_FINGERPRINT = ".repro-book-fingerprint"


@dataclass(frozen=True)
class HtmlBuild:
    """A finished build: the HTML folder, and the pages executed (the others came from the cache)."""

    html: Path
    executed: tuple[str, ...]
    reused: tuple[str, ...]


def build_html(out: str | Path | None = None, data: str | Path | None = None, log: Log = None,
               timeout: float | None = None, jobs: int = 1) -> HtmlBuild:
    """Run ``jupyter-book build book -W --keep-going``; return the HTML folder and the pages executed.

    ``jobs`` > 1 reads (and so executes) the pages in that many Sphinx processes (MyST-NB and the
    book's extensions are safe for parallel reading).

    Raises :class:`ReproInputError` with the first problem (a warning or a failed cell) and the
    path of the full log when the build is not clean.
    """
    require_book_extra()
    where = root()
    book = where / "book"
    data = data_folder(data)
    bdir = build_dir(out)
    bdir.mkdir(parents=True, exist_ok=True)
    (bdir / _OLD_FINGERPRINT).unlink(missing_ok=True)
    html_dir = bdir / "html"
    env = dict(os.environ)
    env[DATA_ENV] = str(data)
    env[REPO_HREF_ENV] = os.path.relpath(where, html_dir)
    store = pages.PageStore(bdir)
    env.update(store.kernel_env())
    toc = pages.toc_pages(book)
    decided = pages.invalidate(store, book, toc, {k: env.get(k) for k in ENVIRONMENT}, log)
    reading.write_costs(store.folder, book, toc, decided.stale)  # the order of reading (repro.book.reading)
    if jobs > 1:  # the parallel readers would race to create the cache's database
        pages.create_cache(store)
    cmd = [sys.executable, "-c", _LAUNCHER.format(jobs=int(jobs)), "build", str(book), "-W", "--keep-going"]
    if out is not None:
        cmd += ["--path-output", str(Path(out).resolve())]
    log_path = bdir / "build.log"
    say(f"jupyter-book build (log: {log_path}) ...", log)
    t0 = time.perf_counter()
    before = pages.record_keys(store)
    try:
        with open(log_path, "w") as fh:
            try:
                proc = run_child(cmd, cwd=where, env=env, stdout=fh, stderr=subprocess.STDOUT, timeout=timeout)
            except subprocess.TimeoutExpired:
                raise ReproInputError(f"the book build took longer than {timeout:g} s; see {log_path}") from None
    finally:
        executed = tuple(pages.adopt(store, book, before, where, log))
    text = re.sub(r"\x1b\[[0-9;]*m", "", log_path.read_text(errors="replace"))  # without colour codes
    problems = [ln.strip() for ln in text.splitlines() if _PROBLEM.search(ln)]
    if proc.returncode != 0 or not (html_dir / "index.html").is_file():
        first = problems[0] if problems else "no warning in the log"
        raise ReproInputError(f"the book build failed (exit {proc.returncode}): {first[:300]} (full log: {log_path})")
    say(f"  built in {time.perf_counter() - t0:.0f} s: {html_dir / 'index.html'}; executed "
        f"{', '.join(executed) if executed else 'no page'} ({len(decided.kept)} from the cache)", log)
    return HtmlBuild(html_dir, executed, decided.kept)
