"""Run one Section V example (one seed) and save its result and figures."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..examples import NAMES

    p.add_argument("example", metavar="EXAMPLE", help=f"one of: {', '.join(NAMES)}")
    p.add_argument("--full", action="store_true", help="the paper's number of agents")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--out", default="results", metavar="DIR", help="results folder (default: ./results)")


def main(args: argparse.Namespace) -> int:
    from .. import provenance
    from ..errors import require_count
    from ..examples import config, run_example
    from ..examples.reproduce import FIGURES
    from ..plotting import figures as F
    from ..plotting import save

    cfg = config(args.example, quick=not args.full)
    seed = require_count("seed", args.seed, minimum=0)
    result = run_example(cfg, seed, progress=sys.stderr.isatty())
    out = Path(args.out)
    path = result.save(out / "results" / cfg.name / f"seed{seed}.npz")
    prov = provenance.collect(seeds=[seed], config=cfg.to_dict())
    drawn = {"BI1": F.bi1, "L1nonin": lambda r: F.l1nonin([r]), "SO31": F.so31, "SO32": F.so32,
             "brockettint": F.brockettint, "L1inin": lambda r: F.l1inin([r]), "S2": F.s2}
    for label in FIGURES[cfg.name]:
        save(drawn[label](result), out / "figures" / label, prov)
    i = result.at(100.0) if cfg.horizon >= 100 else -1
    moving = "" if result.moving is None else f", moving at t = {result.times[i]:g}: {int(result.moving[i])}"
    print(f"{cfg.name}: N = {cfg.n_agents}, L1 at t = {result.times[i]:g}: {result.l1[i]:.3f} "
          f"(sampling floor {result.l1_floor:.3f}){moving}; {result.wall:.1f} s; saved {path}")
    return 0
