"""The default Brockett lattice's spectral gap lambda_1 under refinement, for comparison with the
finite-element reference (:mod:`repro.bench.reference`): the table ``repro reference --lattice``
writes (``data/lattice_gap.csv``), with each level's time and peak memory."""

from __future__ import annotations

import resource
import time
from typing import Any, Callable, Sequence

#: 1/h of the levels (1/64 is 4.2e6 nodes: add it with ``--finest 64``)
LEVELS = (8, 12, 16, 24, 32)


def lattice_gaps(levels: Sequence[int] = LEVELS, pairs: Sequence[str] = ("uniform", "cosine"), tol: float = 1e-6,
                 progress: Callable[[str], None] | None = None, finest: int | None = None,
                 finest_pairs: Sequence[str] = ("uniform",)) -> list[dict[str, Any]]:
    """lambda_1 of A_a^b on ``heisenberg_lattice(box, 1/r)`` (default x3-faces, edge mean) for each
    level and (a, b) pair of the reference, by LOBPCG with AMG and the constants deflated
    (:func:`repro.grid.spectrum.spectral_gap`); ``finest`` adds one more level for ``finest_pairs``
    (1/64: 4.2e6 nodes, 7 GB and most of an hour per pair).  ``peak_rss_gb`` is the process's
    running maximum (``ru_maxrss``) after the level, so it is a level's own peak only while the
    levels grow: in the table the cosine rows, run after 1/64, all show that level's 7.2 GB."""
    from ..grid.builders import heisenberg_lattice
    from ..grid.operator import assemble
    from ..grid.spectrum import spectral_gap
    from ..spaces import get_space
    from .reference import pair_functions

    box = get_space("heisenberg")
    rows = []
    for pair in pairs:
        a, b = pair_functions(box, pair)
        for r in [*levels, *([finest] if finest and pair in finest_pairs else [])]:
            t0 = time.perf_counter()
            g = heisenberg_lattice(box, 1.0 / r)
            op = assemble(g) if a is None else assemble(g, a(g.points), b(g.points))
            lam = float(spectral_gap(op, k=1, tol=tol)[0])
            rows.append({"pair": pair, "inverse_h": r, "nodes": g.n, "lambda_1": lam,
                         "boundary": g.meta["boundary"], "mean": op.mean, "seconds": time.perf_counter() - t0,
                         "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6})
            if progress:
                progress(f"lattice {pair} h=1/{r}: lambda_1 = {lam:.6f} ({g.n} nodes, {rows[-1]['seconds']:.1f} s)")
    return rows
