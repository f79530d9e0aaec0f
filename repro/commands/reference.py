"""Compute the independent finite-element references of the Brockett box (scikit-fem).

Writes ``reference_eigenvalues.csv``, ``reference_peer.csv`` and ``reference_summary.json`` (each
with its provenance sidecar) into the repository's data/ (or ``--data DIR``), and the record the
peer benchmark reads (``repro/bench/peers_reference.json``).  Reference data are made from a
clean commit: a modified tree is refused unless ``--allow-dirty`` (or ``--data`` elsewhere).
``--quick`` runs small ladders into ``--data`` (for tests; it never writes data/).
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
    from ..bench.reference import write_reference

    summ = write_reference(data, quick=args.quick, progress=lambda line: print(line, file=sys.stderr, flush=True),
                           peers_file=peers_file)
    fam = summ["eigenvalues"].get("heisenberg-uniform/hex2/gamma=2", {}).get("lambda_1", {})
    if fam.get("limit") is not None:
        print(f"lambda_1 (Brockett box, a = b = 1): {fam['limit']:.6f} +- {fam['uncertainty']:.2g} "
              f"({100 * fam['relative_uncertainty']:.2g}%)")
    peer = summ["peer"]
    print(f"<x3^2>(1/2) (peer problem): {peer['x3']:.8f}"
          + (f" +- {peer['x3_extrapolation']['uncertainty']:.2g}" if peer["x3_extrapolation"]["uncertainty"] else ""))
    print(f"wrote {', '.join(sorted(str(p) for p in data.glob('reference_*') if not provenance.is_sidecar(p)))}")
    return 0
