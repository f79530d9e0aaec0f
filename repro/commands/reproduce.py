"""Regenerate every figure and number of Section V (quick by default; --full at the paper's sizes)."""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="results", metavar="DIR", help="results folder (default: ./results)")
    p.add_argument("--full", action="store_true", help="the paper's sizes and 10 seeds (about 10 minutes)")
    p.add_argument("--refresh-data", action="store_true", help="also rewrite the reference tables in data/")
    p.add_argument("--from-results", metavar="DIR", help="rerun nothing: refresh data/ from a results folder "
                   "written earlier by `repro reproduce --out DIR`")


def main(args: argparse.Namespace) -> int:
    from ..examples.reproduce import manifest_summary, refresh_from_results, reproduce

    if args.from_results:
        for name, path in refresh_from_results(args.from_results).items():
            print(f"{name}: {path}")
        return 0
    manifest = reproduce(args.out, full=args.full, refresh_data=args.refresh_data, progress=sys.stderr.isatty())
    print(manifest_summary(manifest))
    print(f"written to {args.out}")
    return 0
