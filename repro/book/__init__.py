"""The companion Jupyter Book: generate the data its chapters read, build it, verify the HTML.

``repro book`` (:mod:`repro.commands.book`) runs :func:`build_book` (:mod:`.pipeline`):

1. :func:`generate` (:mod:`.data`) writes the chapters' data into ``book/_generated``: the
   check report, the Section V reproduction and the benchmarks, each a keyed, cached task
   (:mod:`.check_cache`, :func:`repro.section5.reproduce.reproduce`, :mod:`.bench_cache`;
   :mod:`.keyed`), all run in this process;
2. :func:`build_html` (:mod:`.build`) runs ``jupyter-book build book -W --keep-going`` as a
   child process (:mod:`.children`); a page is executed again only when a file it read or the
   code it ran changed (:mod:`.pages`, recorded in the kernel by :mod:`.recorder`);
3. :func:`verify_html` (:mod:`.verify`) checks the figures and the check report in the HTML.

The chapters do ``from repro import book as rb`` and call the readers of :mod:`.chapters`.
"""

from __future__ import annotations

from .build import HtmlBuild, build_html
from .chapters import (
    bench,
    bench_run,
    check_report,
    check_report_html,
    checks,
    data_dir,
    evidence_html,
    flatten,
    image,
    manifest,
    mode,
    results,
    table,
)
from .children import run_child
from .data import DataOptions, generate, require_data
from .layout import (
    BOOK,
    CHECK_PAGE,
    CHECK_TABLE_ID,
    DATA_ENV,
    DEFAULT_DATA,
    FIGURES,
    REPO_HREF_ENV,
    ROOT,
    build_dir,
    figure_id,
    preflight,
)
from .pipeline import BookBuild, BookOptions, build_book
from .verify import registered_checks, verify_html

__all__ = ["build_book", "BookBuild", "BookOptions", "preflight", "run_child", "generate", "DataOptions",
           "require_data", "build_html", "HtmlBuild", "build_dir", "verify_html", "registered_checks", "FIGURES",
           "figure_id", "DATA_ENV", "REPO_HREF_ENV", "ROOT", "BOOK", "DEFAULT_DATA", "CHECK_PAGE", "CHECK_TABLE_ID",
           "data_dir", "mode", "manifest", "results", "table", "checks", "bench", "bench_run", "image", "flatten",
           "evidence_html", "check_report", "check_report_html"]
