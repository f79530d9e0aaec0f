"""Compute the independent finite-element references of the Brockett box (scikit-fem).

Writes ``reference_eigenvalues.csv``, ``reference_peer.csv`` and ``reference_summary.json`` (each
with its provenance sidecar) into the repository's data/ (or ``--data DIR``), and the record the
peer benchmark reads (``repro/bench/peers_reference.json``).  Reference data are made from a
clean commit: a modified tree is refused unless ``--allow-dirty`` (or ``--data`` elsewhere).
``--quick`` runs small ladders into ``--data`` (for tests; it never writes data/).
``--from-tables`` recomputes the summary from the verified tables.  ``--lattice``
writes the default lattice's lambda_1 under refinement (``lattice_gap.csv``) instead.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import ReproInputError


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", metavar="DIR", help="folder to write the tables into (default: data/ of the checkout)")
    p.add_argument("--quick", action="store_true", help="small ladders (needs --data; for tests)")
    p.add_argument("--allow-dirty", action="store_true", help="write data/ from a modified tree")
    p.add_argument("--from-tables", action="store_true", help="recompute only the summary (and the peer "
                   "benchmark's record) from the verified tables already in the data folder")
    p.add_argument("--lattice", action="store_true", help="instead: the default lattice's lambda_1 at h = 1/8 .. "
                   "1/32 for both pairs (lattice_gap.csv), for comparison with the reference")
    p.add_argument("--finest", type=int, metavar="R", help="with --lattice: add the level h = 1/R for the pair "
                   "a = b = 1 (64: 4.2e6 nodes, about 7 GB)")


def main(args: argparse.Namespace) -> int:
    from .. import provenance
    from .._checkout import require_checkout

    try:
        import skfem  # noqa: F401
    except ImportError:
        raise ReproInputError("repro reference needs scikit-fem: pip install -e '.[reference]'") from None
    if args.quick and not args.data:
        raise ReproInputError("--quick writes small ladders, never the repository's data/: give --data DIR")
    peers_file = None
    if args.data:
        data = Path(args.data)
    else:
        root = require_checkout("repro reference without --data (it rewrites the repository's data/)")
        data = root / "data"
        rev = provenance.revision()
        if provenance.is_dirty(rev) and not args.allow_dirty:
            raise ReproInputError(f"the tree is modified ({rev}): reference data are made from a clean commit; "
                                  "commit first, or pass --allow-dirty")
        from ..bench.peers import REFERENCE_FILE

        peers_file = REFERENCE_FILE
    if args.lattice:
        return _lattice(args, data)
    from ..bench.reference import write_reference, write_summary

    if args.from_tables:
        summ = write_summary(data, peers_file)
    else:
        summ = write_reference(data, quick=args.quick, progress=lambda line: print(line, file=sys.stderr, flush=True),
                               peers_file=peers_file)
    for pair, lam in summ["lambda_1"].items():
        print(f"lambda_1 (Brockett box, pair {pair}): {lam['limit']:.6f} +- {lam['uncertainty']:.2g} "
              f"({100 * lam['relative_uncertainty']:.2g}%; upper bound {lam['upper_bound']:.6f})")
    peer = summ["peer"]
    print(f"<x3^2>(1/2) (peer problem): {peer['x3']:.8f}"
          + (f" +- {peer['x3_extrapolation']['uncertainty']:.2g}" if peer["x3_extrapolation"]["uncertainty"] else ""))
    print(f"wrote {', '.join(sorted(str(p) for p in data.glob('reference_*') if not provenance.is_sidecar(p)))}")
    return 0


def _lattice(args: argparse.Namespace, data: Path) -> int:
    import pandas as pd

    from .. import provenance
    from ..bench.lattice_gap import LEVELS, lattice_gaps

    levels = list(LEVELS[:3] if args.quick else LEVELS)
    if args.finest and args.finest <= levels[-1]:
        raise ReproInputError(f"--finest must exceed the ladder's finest level 1/h = {levels[-1]}; got {args.finest}")
    rows = lattice_gaps(levels, progress=lambda line: print(line, file=sys.stderr, flush=True), finest=args.finest)
    data.mkdir(parents=True, exist_ok=True)
    path = provenance.write_csv(data / "lattice_gap.csv", pd.DataFrame(rows), float_format=None,
                                config={"levels": levels, "finest": args.finest,
                                        "mode": "quick" if args.quick else "full"})
    print(f"wrote {path}")
    return 0
