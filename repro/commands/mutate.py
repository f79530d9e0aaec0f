"""Mutation report: apply each curated mutant to a scratch copy, run its tests, write the kill matrix.

The mutants are listed in tests/mutants.toml (one-place changes of the package's code, each with
the defect it models and the tests relevant to it).  The unmutated copy must pass those tests
first.  Then each mutant runs its tests with -x: the first failure is its killing test.  The
matrix (mutant, file, reason, killed, first failing test, seconds) is written as CSV (--out) and
JSON (--json, default beside the CSV), with provenance sidecars.  --revision HEAD mutates the
committed files instead of the working tree; --only ID ... --update reruns a few mutants and
replaces their rows.  Slow (about half an hour): run it niced, e.g.
`nice -n 10 repro mutate --out data/mutation_matrix.csv --json book/_build/mutation_matrix.json`.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--list", action="store_true", help="list the mutants (id, file, reason) and exit")
    p.add_argument("--only", nargs="+", metavar="ID", help="run only these mutants")
    p.add_argument("--out", metavar="FILE", default="mutation_matrix.csv",
                   help="the kill matrix as CSV (default: mutation_matrix.csv)")
    p.add_argument("--json", metavar="FILE", help="the kill matrix as JSON (default: the CSV's name with .json)")
    p.add_argument("--timeout", type=float, default=None, metavar="S",
                   help="time limit of one mutant's tests in seconds (default: 600)")
    p.add_argument("--mutants", metavar="FILE", help="the mutant list (default: tests/mutants.toml of the checkout)")
    p.add_argument("--update", action="store_true", help="rerun only the --only mutants and replace their rows "
                   "in the existing matrix --out (after a test was strengthened)")
    p.add_argument("--revision", metavar="REV", help="mutate the files of this commit (e.g. HEAD), with the test files "
                   "the mutants name that it lacks, instead of the working tree (stable while the tree is edited)")


def main(args: argparse.Namespace) -> int:
    from .. import mutation
    from .._checkout import require_checkout
    from ..errors import ReproInputError, require_output_file, require_positive_scalar

    root = require_checkout("repro mutate (it copies the repository's files and runs its tests)")
    mutants = mutation.load_mutants(args.mutants or root / mutation.MUTANTS_FILE)
    chosen = mutation.select(mutants, args.only)
    if args.list:
        for m in chosen:
            print(f"{m.id:32s} {m.file:38s} {m.reason}")
        return 0
    timeout = mutation.TIMEOUT if args.timeout is None else require_positive_scalar("--timeout", args.timeout)
    out = require_output_file(args.out)
    if out.suffix != ".csv":
        raise ReproInputError(f"--out {args.out!r} must name a .csv file")
    js = require_output_file(args.json, "--json") if args.json else out.with_suffix(".json")
    old: list = []
    previous: dict = {}
    if args.update:
        if not args.only:
            raise ReproInputError("--update reruns the mutants named with --only; name them")
        from .. import provenance

        old = mutation.read_matrix(out, mutants)  # verified first
        previous = provenance.read(out)
    revision = mutation.resolve_revision(root, args.revision) if args.revision else None
    if revision is None:
        mutation.check_applicable(chosen, root)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # clean up the scratch copy when terminated
    results, wall = mutation.run(root, chosen, timeout, log=log, revision=revision,
                                 extra=mutation.test_files(chosen))
    config = {"mutants": [m.id for m in chosen], "timeout": timeout,
              "suite": "default (-m 'not slow'), per-mutant subsets",
              "list": str(Path(args.mutants).resolve()) if args.mutants else mutation.MUTANTS_FILE.as_posix(),
              "source": f"commit {revision} and the test files it lacks" if revision else "working tree"}
    if args.update:
        config = {**previous.get("config", {}), "updated": [m.id for m in chosen], "update_source": config["source"],
                  "mutants": [m.id for m in mutants if m.id in {r.mutant.id for r in old + results}]}
        wall = {**{k: v for k, v in previous.get("wall", {}).items()}, "update": wall["total"]}
        results = mutation.merge(mutants, old, results)
    written = mutation.write_matrix(results, out, js, config, wall)
    killed, total = mutation.kill_rate(results)
    for r in results:
        if not r.killed:
            print(f"survived: {r.mutant.id} ({r.mutant.file}): {r.mutant.reason}")
    print(f"{killed}/{total} mutants killed ({100.0 * killed / total:.1f}%) in {wall['total']:.0f} s; "
          f"wrote {', '.join(str(p) for p in written)}")
    return 0
