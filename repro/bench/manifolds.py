"""Grids on S^2 and SO(3): nodes, assembly time and low-spectrum solve time per refinement level.

The baseline of each solve time is the assembly time of the same level (ratio = solve/assembly);
for SO(3) the block-diagonal solve (repro.grid.manifold_builders.so3_grid_spectrum) is also
timed against low_spectrum on the assembled graph.
"""

from __future__ import annotations

import time

from ..grid.manifold_builders import so3_grid, so3_grid_spectrum, sphere_grid
from ..grid.operator import assemble
from ..grid.spectrum import low_spectrum
from ..spaces.so3 import SO3
from ..spaces.sphere import Sphere
from . import BenchRecord, benchmark

K = 20  # eigenpairs solved (the checks use the lowest 13 / 19 nonzero ones)


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _assembled(g):
    op = assemble(g)
    _ = op.matrix  # the CSR matrix is built lazily: time it here
    return op


def _levels(space: str, quick: bool) -> tuple[int, ...]:
    if space == "sphere":
        return (8, 16) if quick else (8, 16, 32, 64, 128)
    return (4,) if quick else (4, 6, 8)


@benchmark("manifold-grids")
def manifold_grids(quick: bool) -> list[BenchRecord]:
    out: list[BenchRecord] = []
    for name, space, build in (("sphere", Sphere(), sphere_grid), ("so3", SO3(), so3_grid)):
        for n in _levels(name, quick):
            g, t_build = _timed(lambda: build(space, n))
            op, t_asm = _timed(lambda: _assembled(g))
            spec, t_solve = _timed(lambda: low_spectrum(op, k=K + 1))
            notes = {"nodes": g.n, "edges": int(g.C.nnz // 2), "build_s": t_build, "gap": float(spec.values[1])}
            out.append(BenchRecord(f"{name}-n{n}-assembly", t_asm, "s", None, None, "", "", notes))
            out.append(BenchRecord(f"{name}-n{n}-low-spectrum", t_solve, "s", t_asm, t_solve / t_asm,
                                   "assembly of the same level", f"{K + 1} eigenpairs", notes))
            if name == "so3":
                _, t_block = _timed(lambda: so3_grid_spectrum(space, n, K + 1))
                out.append(BenchRecord(f"so3-n{n}-block-spectrum", t_block, "s", t_solve, t_block / t_solve,
                                       "low_spectrum (sparse shift-invert) on the same grid",
                                       "exact block-diagonal solve", notes))
    return out
