"""Run one Section V example (one seed) and save its result and figures."""

from __future__ import annotations

import argparse
import sys


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..examples.config import NAMES

    p.add_argument("example", metavar="EXAMPLE", help=f"one of: {', '.join(NAMES)}")
    p.add_argument("--full", action="store_true", help="the paper's number of agents")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--out", default="results", metavar="DIR", help="results folder (default: ./results)")


def main(args: argparse.Namespace) -> int:
    from .. import provenance
    from ..errors import require_count, require_output_dir
    from ..examples import config, run_example
    from ..examples.run import require_feasible
    from ..io import clean_temporaries
    from ..plotting import save
    from ..section5.registry import of_example

    cfg = config(args.example, quick=not args.full)
    seed = require_count("--seed", args.seed, minimum=0)
    require_feasible(cfg)  # from the configuration alone, before the folder is made
    out = require_output_dir(args.out)  # before the run: a bad folder must not cost its minutes
    clean_temporaries(out)
    result = run_example(cfg, seed, progress=sys.stderr.isatty())
    path = result.save(out / "results" / cfg.name / f"seed{seed}.npz")
    prov = provenance.collect(seeds=[seed], config=cfg.to_dict())
    for fig in of_example(cfg.name):
        target = out / "figures" / fig.label
        save(fig.render([result]), target, prov, inputs=provenance.inputs_of([path], target.parent))
    i = result.at(100.0) if cfg.horizon >= 100 else -1
    moving = "" if result.moving is None else f", moving at t = {result.times[i]:g}: {int(result.moving[i])}"
    print(f"{cfg.name}: N = {cfg.n_agents}, L1 at t = {result.times[i]:g}: {result.l1[i]:.3f} "
          f"(sampling floor {result.l1_floor:.3f}){moving}; {result.wall:.1f} s; saved {path}")
    return 0
