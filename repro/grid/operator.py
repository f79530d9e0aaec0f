"""The discrete operator A_a^b of eq. (Clpgenform1hol) on a weighted graph.

    (A_a^b u)_i = (1/w_i) sum_j c_ij b_ij (a_i u_i - a_j u_j),

the graph form of sum_i X_i^*(b X_i(a u)), with the discrete form

    omega(u, v) = 1/2 sum_ij c_ij b_ij (a_i u_i - a_j u_j)(a_i v_i - a_j v_j).

The edge coefficient b_ij is a symmetric mean of b_i and b_j.  The default is the arithmetic
mean (b_i + b_j)/2, which is second-order consistent for smooth b; the geometric and harmonic
means are available and keep every exact property below.  Exact, up to rounding:

* mass sum_i w_i (A u)_i = 0;  * -A is Metzler;  * A(1/a) = 0;
* A is self-adjoint in <u, v>_a = sum_i w_i a_i u_i v_i, with spectrum in [0, inf);
* for a = b = 1 the maximum principle;  * omega(|u|, |u|) <= omega(u, u).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Literal

import numpy as np
import scipy.sparse as sps

from ..errors import require_choice
from .graph import WeightedGraph
from .norms import inner_a, l2a

Mean = Literal["arithmetic", "geometric", "harmonic"]
#: the edge mean of ``assemble`` and ``GeneratorA`` when none is given (docs/architecture.md, "The edge mean, measured")
DEFAULT_MEAN: Mean = "arithmetic"

MEANS: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "arithmetic": lambda x, y: 0.5 * (x + y),
    "geometric": lambda x, y: np.sqrt(x * y),
    "harmonic": lambda x, y: 2.0 * x * y / (x + y),
}


@dataclass(frozen=True, eq=False)
class GeneratorA:
    """A_a^b on ``graph``; the semigroup T(t) = exp(-t A) solves y_t = -A y (eq. Mainsysan)."""

    graph: WeightedGraph
    a: np.ndarray
    b: np.ndarray
    mean: str = DEFAULT_MEAN
    weights: sps.csr_matrix | None = None

    @cached_property
    def K(self) -> sps.csr_matrix:
        """Symmetric edge weights K_ij = c_ij b_ij (or the given ``weights``)."""
        if self.weights is not None:
            return sps.csr_matrix(self.weights)
        C = self.graph.C
        rows = np.repeat(np.arange(self.graph.n), np.diff(C.indptr))
        bij = MEANS[self.mean](self.b[rows], self.b[C.indices])
        return sps.csr_matrix((C.data * bij, C.indices.copy(), C.indptr.copy()), shape=C.shape)

    @cached_property
    def L(self) -> sps.csr_matrix:
        """Graph Laplacian of K: L = diag(K 1) - K (symmetric, positive semidefinite)."""
        K = self.K
        return (sps.diags(np.asarray(K.sum(axis=1)).ravel()) - K).tocsr()

    @cached_property
    def matrix(self) -> sps.csr_matrix:
        """A = W^{-1} L diag(a), as CSR."""
        A = (sps.diags(1.0 / self.graph.w) @ self.L @ sps.diags(self.a)).tocsr()
        A.sort_indices()
        return A

    @cached_property
    def rate(self) -> float:
        """max_i A_ii, the uniformization rate (the largest exit rate of the jump process)."""
        return float(self.matrix.diagonal().max())

    @cached_property
    def _upper(self) -> sps.coo_matrix:
        return sps.triu(self.K, k=1).tocoo()

    def __matmul__(self, u: np.ndarray) -> np.ndarray:
        return self.matrix @ u

    def apply(self, u: np.ndarray) -> np.ndarray:
        return self.matrix @ u

    def form(self, u: np.ndarray, v: np.ndarray) -> float:
        """omega_a^b(u, v) = sum_{i<j} K_ij (a_i u_i - a_j u_j)(a_i v_i - a_j v_j)."""
        U = self._upper
        au, av = self.a * u, self.a * v
        return float(np.dot(U.data, (au[U.row] - au[U.col]) * (av[U.row] - av[U.col])))

    def inner(self, u: np.ndarray, v: np.ndarray) -> float:
        """<u, v>_a (``repro.grid.norms.inner_a``)."""
        return inner_a(self.graph, self.a, u, v)

    def norm(self, u: np.ndarray) -> float:
        """||u||_a (``repro.grid.norms.l2a``)."""
        return l2a(self.graph, self.a, u)

    @cached_property
    def equilibrium(self) -> np.ndarray:
        """f = 1/a normalized to unit mass; A f = 0 exactly (thm:stablin)."""
        f = 1.0 / self.a
        return f / self.graph.integrate(f)

    def pencil(self) -> tuple[sps.csr_matrix, np.ndarray]:
        """Symmetric pencil (L, W/a): A phi = lam phi  <=>  L psi = lam (W/a) psi with psi = a phi."""
        return self.L, self.graph.w / self.a


def assemble(graph: WeightedGraph, a=1.0, b=1.0, mean: Mean = DEFAULT_MEAN) -> GeneratorA:
    """Assemble A_a^b for a, b > 0 given as scalars, node arrays or functions of the points.

    Parameters
    ----------
    graph : WeightedGraph
        The grid (:func:`discretize`).
    a, b : float, numpy.ndarray or callable
        The coefficients, > 0: a = 1/f for a target f, and b by the feedback law (:func:`pair`).
    mean : str, optional
        The symmetric mean b_ij of b_i and b_j on an edge: ``"arithmetic"`` (default, second-order
        consistent for a smooth b), ``"geometric"`` or ``"harmonic"`` (``MEANS``); each keeps every
        exact property of the module docstring.

    Returns
    -------
    GeneratorA
        The operator: ``matrix``, ``apply``, ``form``, ``norm`` and ``equilibrium`` (1/a normalized).
    """
    require_choice("mean for b_ij", mean, MEANS)
    av = graph.node_array("a", a, positive=True)
    bv = graph.node_array("b", b, positive=True)
    return GeneratorA(graph, av, bv, mean)
