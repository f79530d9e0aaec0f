"""Build the companion Jupyter Book: generate its data, build it offline with -W, verify the figures.

Generates the check report, the Section V reproduction and the benchmarks into book/_generated,
in this process and as cached tasks: a rebuild recomputes only what the code or the mode it
depends on changed (about 10 minutes from clean with --quick; longer at the paper's sizes).
Then runs 'jupyter-book build book -W --keep-going', executing again only the pages whose data
or code changed, and checks that the seven Section V figures and every registered check are in
the HTML.  Any warning or failed cell fails the build.  Needs a source checkout (the book's
sources are not in the wheel) and the book extra: pip install -e ".[book]".
"""

from __future__ import annotations

import argparse
import sys

from .check import _jobs  # the same job counts as repro check --jobs


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="quick data: checks without the slow ones, the quick reproduction and benchmarks")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output folder, passed to jupyter-book as --path-output: the pages go to DIR/_build/html "
                        "(default: book/_build/html)")
    p.add_argument("--data", metavar="DIR", default=None,
                   help="folder for the generated data the chapters read, and its caches (default: book/_generated)")
    p.add_argument("--reuse-data", action="store_true",
                   help="do not generate the data; rebuild the pages from the data already in the data folder")
    p.add_argument("--jobs", "-j", type=_jobs, default=None, metavar="N",
                   help="N processes for the checks, the Section V runs (Dask workers) and the pages (Sphinx "
                        "readers) (default: 2, or 1 on one core)")


def main(args: argparse.Namespace) -> int:
    from ..book import BookOptions, build_book
    from ..book.layout import default_jobs

    def log(msg: str) -> None:
        print(f"repro book: {msg}", file=sys.stderr, flush=True)

    opts = BookOptions(quick=args.quick, out=args.out, data=args.data, reuse_data=args.reuse_data,
                       jobs=args.jobs or default_jobs())
    result = build_book(log=log, options=opts)
    for k, v in result.wall.items():
        print(f"  {k}: {v:.1f} s")
    print(f"book ({result.mode} data) built and verified: {result.html / 'index.html'}")
    return 0
