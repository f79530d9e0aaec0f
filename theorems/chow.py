"""The Chow-Rashevsky (Hormander) condition of Section II, and its discrete counterpart.

The fields and their brackets span TM at every point; on a grid this is matched by
connectivity: the kernel of A_1^1 is exactly the constants."""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum

from .cases import Case
from .registry import Outcome, register

TITLE = "Chow-Rashevsky condition: X_1, X_2, [X_1, X_2] span TM; on the grid, kernel of A = constants"


@register("chow", "bracket-rank", title=TITLE, hypotheses=("smooth vector fields X_1..X_m",), assumptions=("chow",),
          statement="rank span{X_i, [X_i, X_j], ...} = dim M at every point (checked at 200 uniform points, with "
                    "the brackets to the depth the space declares).",
          quantity="min over sampled points of rank - dim M", sense=">=",
          control="X_1 alone (its Lie algebra has rank 1)")
def rank(case: Case, control: bool) -> Outcome:
    sp = case.space
    pts = sp.sample_uniform(np.random.default_rng(np.random.SeedSequence([7, 1])), 200)
    r = sp.bracket_rank(pts, depth=sp.bracket_depth, nfields=1 if control else None)
    return Outcome(float(r.min() - sp.dim), 0.0, {"min_rank": int(r.min()), "dim": sp.dim})


@register("chow", "kernel-constants", title=TITLE, hypotheses=("bracket generating fields",), assumptions=("chow",),
          statement="The graph is connected and the kernel of A_1^1 is one-dimensional, spanned by the constants.",
          quantity="dimension of the numerical kernel of A_1^1 (eigenvalues below 1e-9 lambda_max)", sense="in",
          control="grid of non-bracket-generating fields (one field; the two-edge Brockett lattice)")
def kernel_constants(case: Case, control: bool) -> Outcome:
    g = case.degenerate() if control else case.graph
    op = assemble(g)
    spec = low_spectrum(op, k=min(16, g.n - 1))
    lam_max = float(spla.eigsh(op.L, k=1, M=None, which="LA", return_eigenvectors=False)[0]) / g.w.min()
    dim = int(np.sum(spec.values < 1e-9 * lam_max))
    const_residual = float(np.abs(op.matrix @ np.ones(g.n)).max())
    return Outcome(float(dim), (1, 1), {"components": int(g.components[0]), "A1_residual": const_residual,
                                        "report": g.report()})
