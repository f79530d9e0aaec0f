"""Broken ingredients for negative controls: each breaks one structural property on purpose."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps

from repro.grid.operator import GeneratorA


def negative_couplings(op: GeneratorA, gamma: float) -> GeneratorA:
    """A 'higher-order' stencil K - gamma K2 with negative two-step couplings.

    K2 couples nodes two edges apart, scaled to the row sums of K.  The result is still
    symmetric and mass-conserving, but -A is no longer Metzler: positivity, the Kato
    inequality and (for gamma > 1/4) the sign of the spectrum fail.
    """
    K = op.K
    d = np.asarray(K.sum(axis=1)).ravel()
    K2 = (K @ sps.diags(1.0 / np.where(d > 0, d, 1.0)) @ K).tolil()
    K2.setdiag(0.0)
    K2 = K2.tocsr()
    K2.eliminate_zeros()
    s = d.max() / max(float(np.asarray(K2.sum(axis=1)).max()), 1e-300)
    W = (K - gamma * s * K2).tocsr()
    W = 0.5 * (W + W.T)
    return GeneratorA(op.graph, op.a, op.b, op.mean, weights=W.tocsr())


def one_sided_mean(op: GeneratorA) -> sps.csr_matrix:
    """A = W^{-1} L' diag(a) with the one-sided edge value b_ij = b_i (not a symmetric mean)."""
    C = op.graph.C
    rows = np.repeat(np.arange(op.graph.n), np.diff(C.indptr))
    K = sps.csr_matrix((C.data * op.b[rows], C.indices, C.indptr), shape=C.shape)
    L = sps.diags(np.asarray(K.sum(axis=1)).ravel()) - K
    return (sps.diags(1.0 / op.graph.w) @ L @ sps.diags(op.a)).tocsr()


def boundary_nodes(op: GeneratorA) -> np.ndarray:
    """Nodes with fewer edges than the most connected node (the box faces); on a grid where every
    node has the same degree (a closed manifold), the lowest decile of the first coordinate."""
    deg = op.graph.degree
    nodes = np.flatnonzero(deg < deg.max())
    if nodes.size == 0:
        x = op.graph.points[:, 0]
        nodes = np.flatnonzero(x <= np.quantile(x, 0.1))
    return nodes


def leaky(matrix: sps.csr_matrix, nodes: np.ndarray, rate: float) -> sps.csr_matrix:
    """A + rate on ``nodes``: a Dirichlet-like leak through the boundary (mass is lost)."""
    leak = np.zeros(matrix.shape[0])
    leak[nodes] = rate
    return (matrix + sps.diags(leak)).tocsr()
