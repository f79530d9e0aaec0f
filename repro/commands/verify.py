"""Verify outputs against their provenance: content hashes, inputs (transitively), modes.

PATH is a file or a folder (default: the source checkout's data/); a results folder of
`repro reproduce` or `repro sweep` is checked whole.  One line per problem; exit 1 if any.
"""

from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("paths", nargs="*", metavar="PATH", help="files or folders (default: data/ of the checkout)")


def main(args: argparse.Namespace) -> int:
    from .._checkout import require_checkout
    from ..verify import verify_paths

    paths = args.paths
    if not paths:
        paths = [require_checkout("repro verify without a PATH (it checks the repository's data/)") / "data"]
    report = verify_paths(paths)
    for line in report.problems:
        print(line)
    print(report.summary())
    return 0 if report.ok else 1
