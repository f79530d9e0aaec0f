"""Run the theorem checks and their negative controls; print a table or JSON.

Exits non-zero if any check fails or any negative control is not caught.  ``--jobs N`` runs the
checks on N processes with the same records as ``--jobs 1`` (``theorems.runner``); a progress
bar on stderr gives an ETA from the table of measured durations ``theorems/durations.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("labels", nargs="*", metavar="LABEL", help="labels (or label/part) to run; default: all")
    p.add_argument("--space", action="append", dest="spaces", metavar="SPACE", help="only these spaces (repeatable)")
    p.add_argument("--json", action="store_true", help="print a JSON list of records")
    p.add_argument("--out", metavar="FILE", help="also write the JSON report to FILE (atomically)")
    p.add_argument("--profile", choices=["ci", "thorough"], default=None, help="hypothesis profile (default: ci)")
    p.add_argument("--quick", action="store_true", help="skip the checks marked slow (long refinements)")
    p.add_argument("--list", action="store_true", help="list the registered checks and exit")
    p.add_argument("--jobs", "-j", type=_jobs, default=1, metavar="N",
                   help="run the checks on N processes (one numba thread each); same records as --jobs 1")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a progress bar with an ETA on stderr (default: when stderr is a terminal and not --json)")
    p.add_argument("--record-durations", action="store_true",
                   help="rewrite the ETA table theorems/durations.json with the seconds of the checks run")


def _jobs(text: str) -> int:
    """A job count: a whole number >= 1."""
    if not (text.strip().isdigit() and int(text) >= 1):
        raise argparse.ArgumentTypeError(f"--jobs must be a whole number >= 1; got {text!r}")
    return int(text)


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, float):
        return f"{x:.3g}"
    return str(x)


def main(args: argparse.Namespace) -> int:
    from ..errors import require_output_file

    out = require_output_file(args.out) if args.out is not None else None
    if args.profile:  # the flag beats the environment, also for the profile loaded at import
        os.environ["REPRO_PROFILE"] = args.profile
    from theorems import profiles

    profile = profiles.load(args.profile)
    from theorems.registry import select
    from theorems.runner import record_durations, run_pairs

    pairs = select(args.labels or None, args.spaces, include_slow=not args.quick)
    if args.list:
        for c, sp in pairs:
            print(f"{c.key:45s} {sp:11s} {c.title}")
        return 0
    show = args.progress if args.progress is not None else (not args.json and sys.stderr.isatty())
    records = run_pairs(pairs, jobs=args.jobs, profile=profile, progress=show)
    if args.record_durations:
        record_durations(records)
    data = [r.to_json() for r in records]
    if out is not None:
        from repro.io import write_json_atomic

        write_json_atomic(out, data)
    bad = [r for r in records if not (r.passed and r.negative_control["caught"])]
    if args.json:
        print(json.dumps(data, indent=1))
        # the one-line summary goes to stderr, so that stdout stays one JSON document
        print(f"{len(records)} checks, {len(records) - len(bad)} passed with their control caught, {len(bad)} not"
              + (": " + ", ".join(f"{r.label}/{r.part}@{r.space}" for r in bad[:10])
                 + (f" and {len(bad) - 10} more" if len(bad) > 10 else "") if bad else ""), file=sys.stderr)
    else:
        head = f"{'label':34s} {'space':11s} {'measured':>10s} {'bound':>18s} {'margin':>10s}  pass  control caught"
        print(head)
        print("-" * len(head))
        for r in records:
            print(f"{r.label + '/' + r.part:34s} {r.space:11s} {_fmt(r.measured):>10s} {_fmt(r.bound):>18s} "
                  f"{_fmt(r.margin):>10s}  {'yes ' if r.passed else 'NO  '}  {r.negative_control['name'][:40]:40s} "
                  f"{'yes' if r.negative_control['caught'] else 'NO'}")
            if r.error:
                print(f"    error: {r.error}")
            if r.negative_control.get("error"):
                print(f"    control error: {r.negative_control['error']}")
        print(f"\n{len(records)} checks, {len(records) - len(bad)} passed with their control caught, {len(bad)} not.")
    return 0 if all(r.passed and r.negative_control["caught"] for r in records) else 1
