"""Regenerate every figure and number of Section V (quick by default; --full at the paper's sizes)."""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="results", metavar="DIR", help="results folder (default: ./results)")
    p.add_argument("--full", action="store_true", help="the paper's sizes and 10 seeds (about 10 minutes)")
    p.add_argument("--refresh-data", action="store_true", help="also rewrite the reference tables in data/")


def main(args: argparse.Namespace) -> int:
    from ..examples.reproduce import manifest_summary, reproduce

    manifest = reproduce(args.out, full=args.full, refresh_data=args.refresh_data, progress=sys.stderr.isatty())
    print(manifest_summary(manifest))
    print(f"written to {args.out}")
    return 0
