"""The weighted graph every grid is (docs/architecture.md, "Grids").

Nodes i carry volumes w_i > 0 and positions; symmetric conductances c_ij = c_ji >= 0 come from
the vector fields.  Nothing here knows which space produced the graph.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sps
from scipy.sparse.csgraph import connected_components

from ..errors import ReproInputError, as_float_array, require_memory

#: peak bytes per node of building a grid graph (points, index arrays, the COO triplets, the CSR matrix and
#: its symmetry check): 400 to 590 B measured on the Euclidean, Heisenberg, nilmanifold, S^2 and SO(3)
#: builders from 1.6e4 to 4.1e6 nodes; twice that, for the temporaries of other sizes
BUILD_BYTES_PER_NODE = 1024.0


def require_build_memory(what: str, nodes: float, hint: str, bytes_per_node: float = BUILD_BYTES_PER_NODE) -> float:
    """Refuse a grid of ``nodes`` nodes whose build would exceed the memory budget (before anything is allocated)."""
    return require_memory(f"{what} ({nodes:.3g} nodes)", nodes * bytes_per_node, hint)


@dataclass(frozen=True, eq=False)
class WeightedGraph:
    """Node volumes ``w`` (n,), positions ``points`` (n, d), symmetric conductances ``C`` (n, n)."""

    w: np.ndarray
    points: np.ndarray
    C: sps.csr_matrix
    name: str = "graph"
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        w = as_float_array("node volumes", self.w)
        if w.ndim != 1 or w.size == 0:
            raise ReproInputError(f"node volumes must be a non-empty 1-d array; got shape {w.shape}")
        if w.min() <= 0:
            raise ReproInputError(f"node volumes must be > 0; minimum is {w.min():.6g}")
        pts = as_float_array("node points", self.points)
        if pts.ndim != 2 or pts.shape[0] != w.size:
            raise ReproInputError(f"node points must have shape ({w.size}, d); got {pts.shape}")
        kind = getattr(getattr(self.C, "dtype", None), "kind", None) or np.asarray(self.C).dtype.kind
        if kind == "c":
            raise ReproInputError("conductances are complex; give real c_ij >= 0 (the imaginary part would be dropped)")
        if kind not in "biuf":
            raise ReproInputError(f"conductances must be a real (sparse) matrix; got {type(self.C).__name__}")
        C = sps.csr_matrix(self.C, dtype=np.float64)
        if C.shape != (w.size, w.size):
            raise ReproInputError(f"conductances must be {w.size}x{w.size}; got {C.shape}")
        C.sum_duplicates()
        C.eliminate_zeros()
        if C.nnz and (C.data.min() < 0 or not np.all(np.isfinite(C.data))):
            raise ReproInputError("conductances must be finite and >= 0")
        if C.diagonal().any():
            C.setdiag(0.0)
            C.eliminate_zeros()
        asym = abs(C - C.T)
        if asym.nnz and asym.max() > 1e-14 * max(1.0, C.max()):
            raise ReproInputError("conductances must be symmetric (c_ij = c_ji)")
        C.sort_indices()
        object.__setattr__(self, "w", w)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "C", C)

    @property
    def n(self) -> int:
        return self.w.size

    @property
    def total_volume(self) -> float:
        return float(self.w.sum())

    @cached_property
    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Upper-triangle edge list (i, j, c_ij) with i < j."""
        U = sps.triu(self.C, k=1).tocoo()
        return U.row.astype(np.int64), U.col.astype(np.int64), U.data

    @cached_property
    def components(self) -> tuple[int, np.ndarray]:
        """(number of connected components, component label of each node)."""
        return connected_components(self.C, directed=False)

    @cached_property
    def degree(self) -> np.ndarray:
        return np.diff(self.C.indptr)

    def report(self) -> dict[str, Any]:
        """Components, isolated nodes and the degree range; printed for every lattice built."""
        ncomp, labels = self.components
        sizes = np.bincount(labels)
        deg = self.degree
        return {
            "name": self.name,
            "nodes": int(self.n),
            "edges": int(self.C.nnz // 2),
            "components": int(ncomp),
            "largest_component": int(sizes.max()),
            "isolated_nodes": int(np.count_nonzero(deg == 0)),
            "min_degree": int(deg.min()),
            "max_degree": int(deg.max()),
            **{k: v for k, v in self.meta.items() if isinstance(v, (int, float, str, tuple))},
        }

    def node_array(self, name: str, value, *, positive: bool = False) -> np.ndarray:
        """A node field from a scalar, an array (n,) or a function of the points."""
        if callable(value):
            value = value(self.points)
        arr = np.broadcast_to(as_float_array(name, value), (self.n,)) if np.ndim(value) == 0 else as_float_array(name, value, (self.n,))
        if positive and arr.min() <= 0:
            raise ReproInputError(f"{name} must be > 0 at every node; its minimum is {arr.min():.6g}")
        return np.array(arr, dtype=np.float64)

    def integrate(self, u: np.ndarray) -> float:
        """sum_i w_i u_i, the discrete integral."""
        return float(np.dot(self.w, u))

    def with_conductances(self, C: sps.spmatrix, name: str | None = None) -> "WeightedGraph":
        return WeightedGraph(self.w, self.points, C, name or self.name, dict(self.meta))
