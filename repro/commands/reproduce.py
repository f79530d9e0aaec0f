"""Regenerate every figure and number of Section V (quick by default; --full at the paper's sizes).

The runs are keyed, cached tasks in DIR/tasks: a run killed at any point and started again
computes only what was unfinished, and gives the same files bit for bit.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="results", metavar="DIR", help="results folder (default: ./results)")
    p.add_argument("--full", action="store_true", help="the paper's sizes and 10 seeds")
    p.add_argument("--agents", type=int, metavar="N", help="replace every example's N (a smoke test; not "
                   "reference data)")
    p.add_argument("--seeds", type=int, metavar="K", help="replace every seed count (a smoke test; not "
                   "reference data)")
    p.add_argument("--refresh-data", action="store_true", help="also rewrite the reference tables in data/ "
                   "(a source checkout at a clean commit)")
    p.add_argument("--allow-dirty", action="store_true", help="let --refresh-data write from a modified tree")
    p.add_argument("--from-results", metavar="DIR", help="rerun nothing: refresh data/ from a results folder "
                   "written earlier by `repro reproduce --out DIR` (every file verified)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the tasks on this Dask scheduler")
    p.add_argument("--workers", type=int, metavar="N", help="run the tasks on a local Dask cluster of N worker "
                   "processes; 1 runs them in this process (default: one worker per available core when "
                   "the dist extra is installed, else this process); the outputs are the same for any N")


def main(args: argparse.Namespace) -> int:
    from ..errors import ReproInputError, require_output_dir, require_reachable_scheduler
    from ..section5 import Mode
    from ..section5.reproduce import manifest_summary, refresh_from_results, reproduce
    from ..section5.studies import require_feasible_plan
    from ..sweep.runner import local_workers

    if args.from_results is not None:
        if args.full or args.agents or args.seeds or args.scheduler or args.workers:
            raise ReproInputError("--from-results reruns nothing; it takes no --full, --agents, --seeds, --scheduler "
                                  "or --workers")
        if not args.from_results:
            raise ReproInputError("--from-results is empty; give the folder of an earlier `repro reproduce --out`")
        for name, path in refresh_from_results(args.from_results, allow_dirty=args.allow_dirty).items():
            print(f"{name}: {path}")
        return 0
    if args.allow_dirty and not args.refresh_data:
        raise ReproInputError("--allow-dirty applies to --refresh-data only")
    if args.scheduler is not None and args.workers is not None:
        raise ReproInputError("--scheduler and --workers exclude each other")
    if args.workers is not None and args.workers < 1:
        raise ReproInputError(f"--workers must be an integer >= 1; got {args.workers}")
    workers = local_workers(args.workers, args.scheduler)
    mode = Mode(full=args.full, agents=args.agents, seeds=args.seeds)
    require_feasible_plan(mode)  # from the declarations alone, before the folder is made
    require_output_dir(args.out)
    if args.scheduler is not None:
        require_reachable_scheduler(args.scheduler, 10.0)
    manifest = reproduce(args.out, mode, refresh_data=args.refresh_data, allow_dirty=args.allow_dirty,
                         scheduler=args.scheduler, workers=workers, progress=sys.stderr.isatty(),
                         command=" ".join(["repro", *sys.argv[1:]]) if sys.argv[0].endswith("repro") else None)
    print(manifest_summary(manifest))
    print(f"written to {args.out}")
    return 0
