"""Run a parameter sweep from a CONFIG (TOML) on a local Dask cluster, a Dask scheduler, or serially.

Each task is keyed and seeded by a hash of its configuration and cached as it finishes, so a
rerun resumes where a killed run stopped; every mode writes the same table bit for bit
(OUT/NAME.parquet, or .csv without pyarrow) with its provenance (repro provenance FILE).
Examples: examples/sweeps/*.toml.  repro sweep --tasks lists the tasks and their parameters.
"""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", metavar="CONFIG", help="sweep config (.toml; .yaml with PyYAML)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--serial", action="store_true", help="run in this process, one task after another")
    where.add_argument("--scheduler", metavar="ADDRESS", help="use the existing Dask cluster at ADDRESS (tcp://host:port)")
    p.add_argument("--out", metavar="DIR", default="results/sweeps", help="output folder (default: results/sweeps)")
    p.add_argument("--workers", type=int, metavar="N", help="local cluster size (default: one worker per core)")
    p.add_argument("--memory-limit", metavar="SIZE", help="memory limit per local worker, e.g. 2GiB "
                   "(default: 90%% of the machine's memory shared out)")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="SECONDS",
                   help="how long to try reaching --scheduler (default: 10)")
    p.add_argument("--format", choices=["auto", "parquet", "csv"], default="auto", dest="table_format",
                   help="results table format (default: Parquet if pyarrow is installed, else CSV)")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument("--progress", action="store_true", default=None, help="always show the progress bar")
    bar.add_argument("--no-progress", action="store_false", dest="progress", help="never show the progress bar")
    p.add_argument("--tasks", action="store_true", help="list the registered tasks and their parameters, and exit")
    p.add_argument("--yes", action="store_true", help="run a sweep above the size limit "
                   "(repro.sweep.config.MAX_TASKS tasks; refused otherwise)")


def _list_tasks() -> int:
    from ..sweep.tasks import REQUIRED, load_all

    for name, t in sorted(load_all().items()):
        print(f"{name}  (version {t.version}, {t.module})\n    {t.description}")
        for pname, p in t.params.items():
            default = "required" if p.default is REQUIRED else f"default {p.default!r}"
            choices = f"; one of {', '.join(p.choices)}" if p.choices else ""
            print(f"    {pname:10s} {p.kind.__name__:5s} {default}{choices}  {p.help}")
        if t.outputs:
            print(f"    outputs: {', '.join(t.outputs)}")
    return 0


def main(args: argparse.Namespace) -> int:
    from ..errors import ReproInputError, require_output_dir, require_reachable_scheduler

    if args.tasks:
        return _list_tasks()
    if not args.config:
        raise ReproInputError("give a CONFIG file (see examples/sweeps/), or --tasks to list the tasks")
    from ..sweep.config import load
    from ..sweep.runner import RunOptions, run_sweep

    config = load(args.config)
    config.require_size(allow_large=args.yes)
    options = RunOptions(out=args.out, serial=args.serial, scheduler=args.scheduler, workers=args.workers,
                         memory_limit=args.memory_limit, connect_timeout=args.connect_timeout,
                         progress=args.progress, table_format=args.table_format)
    if args.scheduler is not None:  # probed here: a Dask client that fails to connect errs twice
        require_reachable_scheduler(args.scheduler, args.connect_timeout)
    require_output_dir(args.out)  # before any task runs
    result = run_sweep(config, options, command=" ".join(["repro", *sys.argv[1:]]) if sys.argv[1:2] == ["sweep"]
                       else None)
    for note in result.damaged:
        print(f"repro sweep: note: damaged cache record recomputed: {note}", file=sys.stderr)
    b = result.backend
    where = b.get("backend", "?") + (f" ({b['workers']} workers)" if "workers" in b else "")
    print(f"{result.table}: {len(result.frame)} tasks, {result.computed} computed, {result.cached} from cache "
          f"[{where}, {result.seconds:.1f} s]")
    return 0
