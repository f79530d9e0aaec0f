"""Graph builders: the Euclidean box (Neumann) and the Heisenberg lattice box.

Euclidean box
    Cell-centred finite volumes on an n_1 x ... x n_d grid of [lo, hi]; w = prod h_k and
    c = w / h_k^2 across each interior face.  Dropping boundary faces is the zero-flux
    (Neumann) condition.

Heisenberg lattice (docs/architecture.md, "Grids")
    Lattice points q = (i h, j h, k h^2).  The time-h flows of the Brockett fields are lattice
    maps: X1: (i,j,k) -> (i+1, j, k-j), X2: (i,j,k) -> (i, j+1, k+i), and so are those of
    X1 + X2: (i+1, j+1, k+i-j) and X1 - X2: (i+1, j-1, k-i-j).  Each edge carries
    (u(e^{hY}x) - 2u(x) + u(e^{-hY}x))/h^2 ~ Y^2 u; since (X1+X2)^2 + (X1-X2)^2 = 2(X1^2+X2^2)
    the mix  theta * {X1, X2} + (1-theta)/2 * {X1+X2, X1-X2}  is consistent with X1^2 + X2^2.
    The X1, X2 edges alone keep k + i j (mod 2), so that graph has two components (the
    negative control of ``chow``); the diagonal edges flip the parity and connect it.

    Node positions are the left translate p = g . q with g = lo + (h/2, h/2, h^2/2): the fields
    are left-invariant, so every edge is still an exact flow, and the x1, x2 cells tile
    [lo_1, hi_1] x [lo_2, hi_2] exactly for every h.  A column keeps the nodes with
    p_3 in [lo_3, hi_3]; its end cells are stretched to the faces, so sum w = |box| exactly.
    x3-faces (``boundary``).  A flow edge whose endpoint leaves through an x3-face is
    ``"clamp"``-ed to the end node of its target column (default), ``"mirror"``-ed in the face,
    or ``"drop"``-ped.  Dropping imposes zero flux on each
    field separately rather than the conormal condition sum_i (X_i . n) X_i u = 0; where an
    x1- or x2-face meets an x3-face the nodes then keep only one flow direction and the graph
    grows spurious near-zero eigenvalues localized on those box edges (lambda_1 = 0.233, 0.157,
    0.092 at h = 1/8, 1/16, 1/32 on [0,1]^2 x [0,1/4]: no convergence).  Clamping keeps every
    node coupled along every field and converges (lambda_1 = 1.70, 1.39, 1.30).  Edges that
    leave through an x1- or x2-face are dropped (the cell-centred Neumann condition).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sps

from ..errors import ReproInputError, require_choice, require_open_interval, require_positive_scalar
from ..spaces.boxes import CoordinateBox, EuclideanBox, HeisenbergBox
from .graph import BUILD_BYTES_PER_NODE, WeightedGraph, require_build_memory


def _as_counts(n, d: int) -> tuple[int, ...]:
    """``n`` cells per side (one integer, or d of them), each a whole number >= 2."""
    counts = (n,) * d if np.ndim(n) == 0 else tuple(np.ravel(n))

    def whole(c) -> bool:
        if isinstance(c, (bool, np.bool_)) or not isinstance(c, (int, float, np.integer, np.floating)):
            return False
        return bool(np.isfinite(c)) and float(c).is_integer() and bool(c >= 2)

    if len(counts) != d or not all(whole(c) for c in counts):
        raise ReproInputError(f"cells per side must be {d} whole numbers >= 2 (one, or one per axis); got {n!r}")
    return tuple(int(c) for c in counts)


def euclidean_box_graph(box: EuclideanBox, n) -> WeightedGraph:
    """Cell-centred Neumann Laplacian on ``box`` with ``n`` cells per side (int or tuple)."""
    if not isinstance(box, CoordinateBox):
        raise ReproInputError(f"euclidean_box_graph needs a box space (e.g. EuclideanBox); got {type(box).__name__}")
    d = box.ambient_dim
    counts = _as_counts(n, d)
    require_build_memory(f"euclidean_box_graph: n = {n!r} cells per side", float(np.prod(np.asarray(counts, float))),
                         "take fewer cells per side", BUILD_BYTES_PER_NODE * max(1.0, d / 3.0))
    h = box.lengths / np.asarray(counts)
    vol = float(np.prod(h))
    grids = np.meshgrid(*[box.lo[k] + (np.arange(counts[k]) + 0.5) * h[k] for k in range(d)], indexing="ij")
    points = np.stack([g.ravel() for g in grids], axis=1)
    index = np.arange(int(np.prod(counts))).reshape(counts)
    rows, cols, vals = [], [], []
    for k in range(d):
        lo_sl = [slice(None)] * d
        hi_sl = [slice(None)] * d
        lo_sl[k] = slice(0, counts[k] - 1)
        hi_sl[k] = slice(1, counts[k])
        r = index[tuple(lo_sl)].ravel()
        c = index[tuple(hi_sl)].ravel()
        rows += [r, c]
        cols += [c, r]
        vals += [np.full(2 * r.size, vol / h[k] ** 2)]
    C = sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(points.shape[0],) * 2)
    return WeightedGraph(np.full(points.shape[0], vol), points, C, name=f"euclidean{d}d-{'x'.join(map(str, counts))}",
                         meta={"h": float(h.max()), "cells": counts, "kind": "euclidean"})


def _integer_ratio(name: str, x: float) -> int:
    r = round(x)
    if r < 1 or abs(x - r) > 1e-9 * max(1.0, abs(x)):
        raise ReproInputError(f"{name} must be a whole number for the lattice; got {x:.12g} (choose h so that it is)")
    return int(r)


def heisenberg_lattice(box: HeisenbergBox, h: float, theta: float = 0.5, edges: str = "four",
                       boundary: str = "clamp") -> WeightedGraph:
    """The Brockett lattice box with spacing (h, h, h^2); see the module docstring.

    ``edges="four"`` mixes the X1, X2 and X1 +- X2 flow edges with weights theta and
    (1-theta)/2; ``edges="two"`` keeps only X1, X2.  With the default ``boundary="clamp"`` that
    lattice is still connected for h <= 1/8 (a few nodes at the x3-faces are isolated at h = 1/4,
    1/6); with ``boundary="drop"`` (the negative control) it splits into two parity classes of
    equal size plus 1/h small pieces along the edges where the x3-faces meet the sides x1 = lo1,
    x2 = lo2 (10, 14, 18 components at h = 1/8, 1/12, 1/16).
    """
    if not isinstance(box, HeisenbergBox):
        raise ReproInputError(f"heisenberg_lattice needs the Heisenberg box (its edges are flows of the Brockett fields); "
                              f"got {type(box).__name__}" + ("; use euclidean_box_graph for it" if isinstance(box, EuclideanBox) else ""))
    h = require_positive_scalar("lattice spacing h", h)
    require_choice("edge set", edges, ("four", "two"))
    require_choice("x3-face treatment", boundary, ("drop", "clamp", "mirror"))
    if edges == "four":
        theta = require_open_interval("theta (the share of the X1, X2 edges in the four-edge lattice)", theta, 0.0, 1.0)
    L = box.lengths
    side = [float(v) / h for v in L[:2]]  # Python floats: inf, not an error, on overflow
    nodes = side[0] * side[1] * (float(L[2]) / (h * h) + 1.0) if h * h > 0.0 else math.inf
    require_build_memory(f"heisenberg_lattice: lattice spacing h = {h:g} on a box of sides "
                         f"{' x '.join(f'{v:g}' for v in L)}", nodes, "take a larger h")
    nx = _integer_ratio("box length L1 / h", L[0] / h)
    ny = _integer_ratio("box length L2 / h", L[1] / h)
    nz = _integer_ratio("box length L3 / h^2", L[2] / h**2)
    lo = np.asarray(box.lo)
    g1, g2 = lo[0] + 0.5 * h, lo[1] + 0.5 * h
    I, J = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    # p3 = lo3 + h^2/2 + k h^2 + g1 (j h) - g2 (i h) = lo3 + h^2 (k + 1/2 + s_ij)
    s = (g1 * J - g2 * I) / h
    # keep nodes strictly inside the slab (no node on an x3-face, where every flow leaves)
    kmin = (np.floor(-0.5 - s + 1e-9) + 1).astype(np.int64)
    kmax = (np.ceil(nz - 0.5 - s - 1e-9) - 1).astype(np.int64)
    count = (kmax - kmin + 1).ravel()
    if count.min() < 1:
        raise ReproInputError("the box is too thin for this h: some lattice columns hold no node; refine h")
    offset = np.concatenate([[0], np.cumsum(count)])
    n = int(offset[-1])
    col = np.repeat(np.arange(nx * ny), count)
    Ii, Jj = I.ravel()[col], J.ravel()[col]
    Kk = kmin.ravel()[col] + (np.arange(n) - offset[col])
    t = Kk + 0.5 + s.ravel()[col]  # p3 = lo3 + h^2 t, t in [0, nz]
    points = np.stack([lo[0] + (Ii + 0.5) * h, lo[1] + (Jj + 0.5) * h, lo[2] + h**2 * t], axis=1)
    # cell heights in units of h^2, end cells stretched to the faces so that sum w = |box|
    top = np.minimum(t + 0.5, nz)
    bottom = np.maximum(t - 0.5, 0.0)
    first = Kk == kmin.ravel()[col]
    last = Kk == kmax.ravel()[col]
    bottom[first] = 0.0
    top[last] = nz
    w = h**4 * (top - bottom)

    kmin_f, kmax_f = kmin.ravel(), kmax.ravel()
    s_f = s.ravel()

    def index_of(i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        c = np.where(ok, i * ny + j, 0)
        if boundary == "clamp":  # an exit through an x3-face lands on the end node of the column
            k = np.clip(k, kmin_f[c], kmax_f[c])
        elif boundary == "mirror":  # reflect the endpoint in the x3-face: t -> -t or 2 nz - t
            t_end = k + 0.5 + s_f[c]
            t_end = np.where(t_end < 0, -t_end, np.where(t_end > nz, 2 * nz - t_end, t_end))
            k = np.clip(np.rint(t_end - 0.5 - s_f[c]).astype(np.int64), kmin_f[c], kmax_f[c])
        ok &= (k >= kmin_f[c]) & (k <= kmax_f[c])
        return np.where(ok, offset[c] + (k - kmin_f[c]), -1)

    moves = [((1, 0), lambda i, j, k: k - j), ((0, 1), lambda i, j, k: k + i)]
    weights = [1.0, 1.0] if edges == "two" else [theta, theta]
    if edges == "four":
        moves += [((1, 1), lambda i, j, k: k + i - j), ((1, -1), lambda i, j, k: k - i - j)]
        weights += [(1.0 - theta) / 2.0] * 2
    rows, cols, vals = [], [], []
    src = np.arange(n)
    for ((di, dj), dk), wt in zip(moves, weights):
        tgt = index_of(Ii + di, Jj + dj, dk(Ii, Jj, Kk))
        keep = tgt >= 0
        r, c = src[keep], tgt[keep]
        rows += [r, c]
        cols += [c, r]
        vals.append(np.full(2 * r.size, wt * h**2))
    C = sps.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    meta = {"h": h, "cells": (nx, ny, nz), "theta": theta if edges == "four" else 1.0, "edge_set": edges,
            "boundary": boundary, "kind": "heisenberg"}
    if edges == "four":
        w, points, C, merged = _merge_strays(w, points, C, col)
        meta["merged_nodes"] = merged
    return WeightedGraph(w, points, C, name=f"heisenberg-{edges}-h{h:.4g}", meta=meta)


def _merge_strays(w: np.ndarray, points: np.ndarray, C: sps.csr_matrix, column: np.ndarray):
    """Fold nodes cut off from the main component into the nearest main node of their column.

    Near the x3-faces of corner columns every flow can leave the box, which isolates a few
    end nodes.  Their cells are absorbed by the nearest connected node of the same column, so
    the graph is connected and sum w = |box| still holds exactly.
    """
    from scipy.sparse.csgraph import connected_components

    ncomp, labels = connected_components(C, directed=False)
    if ncomp == 1:
        return w, points, C, 0
    main = np.argmax(np.bincount(labels))
    keep = labels == main
    n = w.size
    pos = np.arange(n)
    # nodes are ordered by column, then height: the nearest kept node below/above in order
    prev = np.maximum.accumulate(np.where(keep, pos, -1))
    nxt = np.minimum.accumulate(np.where(keep, pos, n)[::-1])[::-1]
    stray = np.flatnonzero(~keep)
    p, q = prev[stray], nxt[stray]
    p_ok = (p >= 0) & (column[np.clip(p, 0, n - 1)] == column[stray])
    q_ok = (q < n) & (column[np.clip(q, 0, n - 1)] == column[stray])
    if not np.all(p_ok | q_ok):
        raise ReproInputError("a whole lattice column is disconnected from the box; the box is too thin for this h")
    dp = np.where(p_ok, np.abs(points[np.clip(p, 0, n - 1), 2] - points[stray, 2]), np.inf)
    dq = np.where(q_ok, np.abs(points[np.clip(q, 0, n - 1), 2] - points[stray, 2]), np.inf)
    target = np.where(dp <= dq, p, q)
    w = w.copy()
    np.add.at(w, target, w[stray])
    idx = np.flatnonzero(keep)
    return w[idx], points[idx], C[idx][:, idx].tocsr(), int((~keep).sum())


__all__ = ["euclidean_box_graph", "heisenberg_lattice"]
_ = math
