"""The flow-built lattice of the Heisenberg nilmanifold Gamma\\H (``repro.spaces.nilmanifold``).

Nodes.  With h = 1/n the nodes are the points q = (i h, j h, l h^2), 0 <= i, j < n, 0 <= l < n^2,
of the fundamental domain [0, 1)^3: the subgroup L_h = {(i h, j h, l h^2)} of H (the law maps it to
itself) cut to the domain.  It contains Gamma (h = n h^2), so L_h is a union of Gamma-orbits and
Gamma\\L_h is a finite set of n^4 points of M.  The dilation delta_n(x) = (n x1, n x2, n^2 x3) is a
group automorphism taking q to the integer triple (i, j, l) and Gamma to delta_n Gamma: the builder
works on those integers, so every node and every edge endpoint is exact.

Edges.  The time-h flow of c1 X1 + c2 X2 is right multiplication by (c1 h, c2 h, 0); under delta_n
it is right multiplication by (c1, c2, 0): (i, j, l) -> (i + c1, j + c2, l + i c2 - j c1), the
lattice maps of the Brockett box (``repro.grid.builders``).  The x3-shift of X1 is j h^2, a whole
number of x3-steps: this is why the x3 spacing is h^2 (the coarsest spacing for which every
endpoint is a node; h^2 / p would also do, with p times the nodes).  The endpoint is then reduced
modulo Gamma by ``reduce_mod_gamma(., scale=n)``, the twisted identification of Gamma in lattice
units: leaving through x1 = 1 shifts l by -n j (x3 -> x3 - x2), through x2 = 1 by +n i
(x3 -> x3 + x1), and l is taken mod n^2 (x3 -> x3 - 1).  All integers: reduced endpoints are nodes.

Weights.  Every node carries the Haar (Lebesgue) measure h^4 of its cell [i h, (i+1) h) x
[j h, (j+1) h) x [l h^2, (l+1) h^2) (these cells tile the domain: sum w = 1); an edge along
exp(+-h Y) has conductance wt h^4 / h^2, so (A u)_i contains wt (u(e^{hY} x) - 2 u(x) + u(e^{-hY} x)) / h^2
~ -wt Y^2 u.  The four-edge set mixes theta {X1, X2} and (1 - theta)/2 {X1 + X2, X1 - X2}, which
is consistent with -(X1^2 + X2^2) since (X1 + X2)^2 + (X1 - X2)^2 = 2 (X1^2 + X2^2); the error is
O(h^2) (symmetric second differences along exact flows).  C is symmetric by construction (each
flow edge is entered with its reverse, the flow of -Y), so A_a^b conserves mass exactly.

Degenerate variants.  ``edges="two"`` (X1, X2 only) keeps l + i j mod 2 on every edge, including
the twisted ones, so for even n that lattice has two components (the diagonal edges flip the
parity and connect the four-edge lattice); ``edges="first"`` (X1 alone, not bracket-generating)
splits into the discrete X1-orbits.  ``edges="first"`` is the negative control of ``chow``.

Resolutions.  The checks use n = 7 (2401 nodes).  At n = 6 the target balls of radius 0.25 of
the long-time checks cover only a few (i, j) columns, and the moving mass of lem:linfconvpos at
T = 20 is 0.076 (tolerance 0.05; 0.026 at n = 7 and n = 8); n = 8 (4096 nodes) makes the checks
with a dense eigendecomposition of the grid (thm:origbnd) about 30 times slower than n = 6.  The
spectral ladder n = 6, 8, 12, 16 is solved by :func:`lattice_spectrum` (blocks of n^2 unknowns).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps

from ..errors import (
    ReproInputError,
    require_choice,
    require_count,
    require_memory,
    require_open_interval,
    require_steps,
)
from ..spaces.nilmanifold import COVER, Nilmanifold, reduce_mod_gamma
from .discretize import Discretization, register_discretization
from .graph import WeightedGraph, require_build_memory

#: integer controls (c1, c2) of the flow edges of each edge set, with their share of theta
EDGE_SETS = {"four": ((1, 0), (0, 1), (1, 1), (1, -1)), "two": ((1, 0), (0, 1)), "first": ((1, 0),)}


def lattice_nodes(n: int) -> np.ndarray:
    """The integer nodes (i, j, l) of the lattice of level n (module docstring), in index order."""
    I, J, L = np.meshgrid(np.arange(n), np.arange(n), np.arange(n * n), indexing="ij")
    return np.stack([I.ravel(), J.ravel(), L.ravel()], axis=1).astype(np.int64)


def node_index(q: np.ndarray, n: int) -> np.ndarray:
    """Index of the integer node q = (i, j, l) (in the fundamental domain of delta_n Gamma)."""
    return (q[:, 0] * n + q[:, 1]) * (n * n) + q[:, 2]


def flow_targets(n: int, c: tuple[int, int]) -> np.ndarray:
    """Index of the node exp(h (c1 X1 + c2 X2)) q reduced mod Gamma, for every node q (exact, in integers)."""
    q = lattice_nodes(n)
    end = np.rint(reduce_mod_gamma(COVER.flow(q, np.array([c])), scale=n)).astype(np.int64)
    return node_index(end, n)


def nilmanifold_lattice(space: Nilmanifold, n: int, theta: float = 0.5, edges: str = "four") -> WeightedGraph:
    """The lattice of level n (h = 1/n, n^4 nodes) on Gamma\\H (module docstring)."""
    if not isinstance(space, Nilmanifold):
        raise ReproInputError(f"nilmanifold_lattice needs the nilmanifold space; got {type(space).__name__}")
    n = require_count("lattice level n (h = 1/n)", n, 2)
    require_choice("edge set", edges, EDGE_SETS)
    if edges == "four":
        theta = require_open_interval("theta (the share of the X1, X2 edges in the four-edge lattice)", theta, 0.0, 1.0)
    require_build_memory(f"nilmanifold_lattice: level n = {n}", float(n) ** 4, "take a smaller n")
    h = 1.0 / n
    moves = EDGE_SETS[edges]
    share = {"four": [theta, theta, (1 - theta) / 2, (1 - theta) / 2], "two": [1.0, 1.0], "first": [1.0]}[edges]
    src = np.arange(n**4)
    rows, cols, vals = [], [], []
    for c, wt in zip(moves, share):
        tgt = flow_targets(n, c)
        rows += [src, tgt]
        cols += [tgt, src]
        vals.append(np.full(2 * src.size, wt * h**2))
    C = sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(src.size,) * 2)
    points = lattice_nodes(n) * np.array([h, h, h * h])
    meta = {"h": h, "cells": (n, n, n * n), "theta": theta if edges == "four" else 1.0, "edge_set": edges,
            "kind": "nilmanifold"}
    return WeightedGraph(np.full(src.size, 1.0 / n**4), points, C, name=f"nilmanifold-{edges}-n{n}", meta=meta)


def lattice_spectrum(space: Nilmanifold, n: int, k: int, theta: float = 0.5, edges: str = "four") -> np.ndarray:
    """The k smallest eigenvalues of A_1^1 on the lattice of level n, by exact block diagonalization.

    The central translation l -> l + 1 (left multiplication by (0, 0, h^2), central, so it commutes
    with the flows and with Gamma) is an automorphism of the lattice with uniform weights, so
    A_1^1 is block diagonal in the discrete Fourier modes u(i, j, l) = phi(i, j) e^{2 pi i q l / n^2},
    q in Z / n^2: the block of q is the n^2 x n^2 Hermitian matrix
    (1/h^4) (deg - sum_edges c e^{2 pi i q l' / n^2}), the edges those of the nodes (i, j, 0) to
    (i', j', l').  Blocks q and -q are complex conjugate (same eigenvalues).  Every block is solved
    densely, so the list is the exact low spectrum of the graph (no eigenvalue can be missed).
    """
    if not isinstance(space, Nilmanifold):
        raise ReproInputError(f"lattice_spectrum needs the nilmanifold space; got {type(space).__name__}")
    n = require_count("lattice level n (h = 1/n)", n, 2)
    k = require_count("number of eigenvalues k", k, 1)
    if k > n**4:
        raise ReproInputError(f"number of eigenvalues k = {k} is above the {n**4} nodes of the lattice of level "
                              f"n = {n} (its spectrum has n^4 = {n**4} values); ask for k <= {n**4}")
    m = float(n) ** 2  # the size of each of the n^2 / 2 + 1 dense blocks
    require_memory(f"lattice_spectrum: level n = {n} (dense blocks of {m:.3g}^2 complex entries, lattice of "
                   f"{float(n) ** 4:.3g} nodes)", 48.0 * m * m + 1024.0 * float(n) ** 4, "take a smaller n")
    require_steps(f"lattice_spectrum: level n = {n} ({n * n // 2 + 1} dense Hermitian eigenproblems of size {n * n})",
                  (n * n // 2 + 1) * m**3, "take a smaller n", unit="operations (block size^3 per block)")
    g = nilmanifold_lattice(space, n, theta=theta, edges=edges)
    nz = n * n
    base = np.flatnonzero(g.points[:, 2] == 0.0)  # the nodes (i, j, 0), in (i, j) order
    rows = g.C[base].tocoo()
    dst = rows.col
    p_src, p_dst, l_dst = rows.row, dst // nz, dst % nz
    deg = np.asarray(g.C[base].sum(axis=1)).ravel()
    vals = []
    for q in range(nz // 2 + 1):
        B = np.zeros((n * n, n * n), dtype=np.complex128)
        np.add.at(B, (p_src, p_dst), -rows.data * np.exp(2j * np.pi * q * l_dst / nz))
        B[np.diag_indices(n * n)] += deg
        lam = np.linalg.eigvalsh(B) / g.w[0]
        vals.append(lam if q in (0, nz - q) else np.concatenate([lam, lam]))  # q and -q
    out = np.sort(np.concatenate(vals))
    return np.maximum(out[:k], 0.0) if out[0] > -1e-9 * out[-1] else out[:k]


register_discretization("nilmanifold", Discretization(
    "1/h: the lattice (i h, j h, l h^2) of [0, 1)^3, n^4 nodes, four flow edges reduced mod Gamma",
    nilmanifold_lattice, lambda s, n: nilmanifold_lattice(s, n, edges="first"), 7, (4, 6, 8),
    spectral_ladder=(6, 8, 12, 16),
    spectrum=lambda s, n, k, degenerate: lattice_spectrum(s, n, k, edges="first" if degenerate else "four")))

__all__ = ["nilmanifold_lattice", "lattice_spectrum", "lattice_nodes", "node_index", "flow_targets", "EDGE_SETS"]
