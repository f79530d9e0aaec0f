"""``repro book`` as one function: generate the data, build the pages, verify them."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ReproInputError
from .build import build_html
from .children import ending_workers
from .data import DataOptions, generate, require_data
from .layout import Log, data_folder, default_jobs, preflight, say
from .verify import verify_html


@dataclass(frozen=True)
class BookOptions:
    """What ``repro book`` was asked for."""

    quick: bool = False
    out: str | Path | None = None  #: the build goes to OUT/_build (default book/_build)
    data: str | Path | None = None  #: the data folder (default book/_generated)
    reuse_data: bool = False  #: build from the data already there, generating nothing
    jobs: int = field(default_factory=default_jobs)  #: processes for the checks, the runs and the pages


@dataclass
class BookBuild:
    html: Path
    data: Path
    mode: str
    wall: dict[str, float] = field(default_factory=dict)
    executed: tuple[str, ...] = ()  #: the pages executed by this build (the others came from the cache)


def build_book(quick: bool = False, out: str | Path | None = None, data: str | Path | None = None,
               reuse_data: bool = False, log: Log = None, options: BookOptions | None = None) -> BookBuild:
    """Generate the data (unless ``reuse_data``), build the book, verify it; raise on any problem.

    SIGTERM and SIGINT end the check workers and the build at once (:mod:`repro.book.children`).
    """
    opts = options or BookOptions(quick=quick, out=out, data=data, reuse_data=reuse_data)
    preflight()
    folder = data_folder(opts.data)
    wall: dict[str, float] = {}
    t_all = time.perf_counter()
    with ending_workers():
        if opts.reuse_data:
            record = require_data(folder, opts.quick)
            say(f"reusing the {record['mode']} data in {folder}", log)
        else:
            record = generate(folder, log=log, options=DataOptions(quick=opts.quick, jobs=opts.jobs))
            wall.update({f"generate: {k}": v for k, v in record["wall"].items() if k != "total"})
        t0 = time.perf_counter()
        built = build_html(opts.out, folder, log, jobs=opts.jobs)
        wall["jupyter-book build"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    problems = verify_html(built.html)
    wall["verify"] = time.perf_counter() - t0
    if problems:
        raise ReproInputError(f"the built book is incomplete: {problems[0]}" +
                              (f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""))
    wall["total"] = time.perf_counter() - t_all
    return BookBuild(built.html, folder, record["mode"], wall, built.executed)
