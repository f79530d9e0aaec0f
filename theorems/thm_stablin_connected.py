"""Proof step of thm:stablin: ker A_1^1 = constants.  On a graph the kernel of A is spanned by
the indicators of the connected components, so it is one-dimensional iff the graph is
connected."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum

from .cases import Case
from .registry import Outcome, register
from .strategies import explore


def kernel_dimension(op) -> int:
    spec = low_spectrum(op, k=min(12, op.graph.n - 1))
    return int(np.sum(spec.values < 1e-9 * 4 * op.rate))


def cut(graph, seed: int, fraction: float):
    """Remove every edge crossing a random hyperplane through the graph (fraction sets its offset)."""
    rng = np.random.default_rng(seed)
    d = rng.standard_normal(graph.points.shape[1])
    s = graph.points @ d
    level = np.quantile(s, fraction)
    side = s > level
    C = graph.C.tocoo()
    keep = side[C.row] == side[C.col]
    return graph.with_conductances(sps.csr_matrix((C.data[keep], (C.row[keep], C.col[keep])), shape=C.shape))


@register("thm:stablin:kernel-iff-connected", "kernel-vs-components",
          title="ker A_1^1 = constants iff the graph is connected (kernel dimension = number of components)",
          statement="The kernel dimension of A_1^1 equals the number of connected components; it is 1 on the grid.",
          hypotheses=("bracket generating fields",), assumptions=("chow",), sense="in",
          quantity="kernel dimension of A_1^1 (the grid must give 1); details: |dim - components| on cut graphs",
          control="the grid cut in two by a random hyperplane (a disconnected domain)")
def kernel_vs_components(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        seed, frac = x
        h = cut(g, seed, frac)
        return abs(kernel_dimension(assemble(h)) - h.components[0])

    ex = explore(st.tuples(st.integers(0, 2**32 - 1), st.sampled_from([0.3, 0.5, 0.7])), measure, examples=3)
    graph = cut(g, 1, 0.5) if control else g
    dim = kernel_dimension(assemble(graph))
    return Outcome(float(dim), (1, 1), {"max_mismatch_dim_vs_components_on_cut_graphs": ex.worst,
                                       "components": int(graph.components[0])})
