"""Verify outputs against their provenance: content hashes, inputs (transitively), modes.

PATH is a file or a folder (default: the source checkout's data/); a results folder of
`repro reproduce` or `repro sweep` is checked whole, a reproduction against its manifest.  One
line per problem (a malformed record, a file its record does not describe, a broken input chain,
a file the manifest lists that is missing or one it does not list, a folder with nothing to
verify); exit 1 if any.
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
