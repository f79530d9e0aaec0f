"""Ensemble summaries: histograms on the grid cells, the L1 estimator, its sampling floor, chi^2.

* :class:`GridCells` bins agents into the cells of a grid graph (cell-centred Euclidean grids and
  the Heisenberg lattice boxes): nodes lie on columns over an x_1 x x_2 (x ...) tiling, each
  column is cut at the midpoints between its nodes and its end cells reach the box faces.  The
  construction checks that these cells have exactly the node volumes w_i.
* The L1 estimator of an ensemble against a target with cell masses p_i is
  sum_i |n_i / N - p_i| (= sum_i w_i |y^_i - y_i| with y^_i = n_i / (N w_i)).
* The *sampling floor* is the value of the same estimator for N i.i.d. draws from the target:
  its mean sum_i E|n_i - N p_i| / N is exact (de Moivre's formula for the binomial mean absolute
  deviation); its spread comes from multinomial draws.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import lgamma
from typing import Any

import numba as nb
import numpy as np
from scipy import stats as sps_stats

from ..errors import ReproInputError, as_float_array, require_count, require_nonnegative_scalar, same_shape_arrays
from ..grid.graph import WeightedGraph

@nb.njit(cache=True)
def _bin(points, edges1, edges2, ncol2, col_off, col_edges, node_of):
    n = points.shape[0]
    out = np.empty(n, np.int64)
    for p in range(n):
        i = np.searchsorted(edges1, points[p, 0], side="right") - 1
        j = np.searchsorted(edges2, points[p, 1], side="right") - 1
        i = min(max(i, 0), edges1.shape[0] - 2)
        j = min(max(j, 0), edges2.shape[0] - 2)
        col = i * ncol2 + j
        lo = col_off[col]
        hi = col_off[col + 1]  # edges lo..hi (hi - lo cells)
        e = col_edges[lo + col: hi + col + 1]
        k = np.searchsorted(e, points[p, 2], side="right") - 1
        k = min(max(k, 0), hi - lo - 1)
        out[p] = node_of[lo + k]
    return out


def _edges(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    u = np.unique(values)
    return np.concatenate([[lo], 0.5 * (u[1:] + u[:-1]), [hi]])


@dataclass(frozen=True, eq=False)
class GridCells:
    """The cells of a 3-d grid graph on the box [lo, hi], for binning agents by node."""

    graph: WeightedGraph
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        pts = self.graph.points
        if pts.shape[1] != 3:
            raise ReproInputError(f"grid cells are built for 3-d grids; got {pts.shape[1]}-d node points")
        lo, hi = np.asarray(self.lo, float), np.asarray(self.hi, float)
        e1, e2 = _edges(pts[:, 0], lo[0], hi[0]), _edges(pts[:, 1], lo[1], hi[1])
        i = np.searchsorted(e1, pts[:, 0], side="right") - 1
        j = np.searchsorted(e2, pts[:, 1], side="right") - 1
        n2 = e2.size - 1
        col = i * n2 + j
        order = np.lexsort((pts[:, 2], col))
        counts = np.bincount(col, minlength=(e1.size - 1) * n2)
        if counts.min() < 1:
            raise ReproInputError("some column of the grid has no node; the nodes do not tile the box as columns")
        off = np.concatenate([[0], np.cumsum(counts)])
        z = pts[order, 2]
        edges = []
        vol = np.empty(self.graph.n)
        for c in range(counts.size):
            zc = z[off[c]:off[c + 1]]
            ec = np.concatenate([[lo[2]], 0.5 * (zc[1:] + zc[:-1]), [hi[2]]])
            edges.append(ec)
            ci, cj = divmod(c, n2)
            vol[order[off[c]:off[c + 1]]] = (e1[ci + 1] - e1[ci]) * (e2[cj + 1] - e2[cj]) * np.diff(ec)
        if not np.allclose(vol, self.graph.w, rtol=1e-9, atol=0.0):
            bad = int(np.argmax(np.abs(vol - self.graph.w) / self.graph.w))
            raise ReproInputError(f"the grid's node volumes are not its column cells (node {bad}: cell "
                                  f"{vol[bad]:.6g} vs w {self.graph.w[bad]:.6g}); cannot bin agents on this graph")
        object.__setattr__(self, "_e1", e1)
        object.__setattr__(self, "_e2", e2)
        object.__setattr__(self, "_n2", n2)
        object.__setattr__(self, "_off", off.astype(np.int64))
        object.__setattr__(self, "_colz", np.concatenate(edges))
        object.__setattr__(self, "_node", order.astype(np.int64))

    @property
    def n(self) -> int:
        return self.graph.n

    @property
    def volumes(self) -> np.ndarray:
        return self.graph.w

    @property
    def x3_edges(self) -> list[np.ndarray]:
        """Per column (x_1 cell major), the x_3 edges of its cells."""
        out, off = [], self._off
        for c in range(off.size - 1):
            out.append(self._colz[off[c] + c: off[c + 1] + c + 1])
        return out

    def node_of(self, points: np.ndarray) -> np.ndarray:
        """The node (cell) of each point."""
        pts = np.ascontiguousarray(as_float_array("points", points))
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ReproInputError(f"points must have shape (N, 3); got {pts.shape}")
        return _bin(pts, self._e1, self._e2, self._n2, self._off, self._colz, self._node)

    def counts(self, points: np.ndarray) -> np.ndarray:
        return np.bincount(self.node_of(points), minlength=self.n)

    def density(self, points: np.ndarray) -> np.ndarray:
        """The histogram density y^_i = n_i / (N w_i) (integrates to 1 on the grid)."""
        return self.counts(points) / (len(points) * self.graph.w)


@dataclass(frozen=True)
class SphereCells:
    """Equal-area cells of S^2: ``bands`` equal steps in x_3 times ``sectors`` equal steps in the
    longitude (Archimedes: equal steps in x_3 have equal area)."""

    bands: int = 8
    sectors: int = 16

    @property
    def n(self) -> int:
        return self.bands * self.sectors

    @property
    def volumes(self) -> np.ndarray:
        return np.full(self.n, 4.0 * np.pi / self.n)

    def node_of(self, points: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(as_float_array("points on S^2", points))
        b = np.clip(np.floor((x[:, 2] + 1.0) / 2.0 * self.bands).astype(np.int64), 0, self.bands - 1)
        phi = np.arctan2(x[:, 1], x[:, 0]) + np.pi
        s = np.clip(np.floor(phi / (2 * np.pi) * self.sectors).astype(np.int64), 0, self.sectors - 1)
        return b * self.sectors + s

    def counts(self, points: np.ndarray) -> np.ndarray:
        return np.bincount(self.node_of(points), minlength=self.n)

    def masses(self, density, volume: float = 4.0 * np.pi, sub: int = 24) -> np.ndarray:
        """Cell masses of a density for a multiple of the area with total ``volume`` (4 pi: the area;
        1: the normalized area), by the midpoint rule with sub x sub points per cell."""
        dz, dphi = 2.0 / self.bands, 2 * np.pi / self.sectors
        out = np.empty(self.n)
        u = (np.arange(sub) + 0.5) / sub
        for b in range(self.bands):
            z = -1.0 + (b + u) * dz
            for s in range(self.sectors):
                phi = -np.pi + (s + u) * dphi
                Z, P = np.meshgrid(z, phi, indexing="ij")
                r = np.sqrt(np.maximum(1.0 - Z**2, 0.0))
                pts = np.stack([(r * np.cos(P)).ravel(), (r * np.sin(P)).ravel(), Z.ravel()], axis=1)
                out[b * self.sectors + s] = float(np.mean(density(pts))) * dz * dphi * volume / (4.0 * np.pi)
        return out


def regular_cells(lo, hi, n) -> GridCells:
    """Cells of a regular n_1 x n_2 x n_3 grid of the box [lo, hi]."""
    from ..grid.builders import euclidean_box_graph
    from ..spaces import EuclideanBox

    box = EuclideanBox(lo=tuple(lo), hi=tuple(hi))
    return GridCells(euclidean_box_graph(box, n), box.lo, box.hi)


# --------------------------------------------------------------------- cell masses ----

def _disk_rect_area(rho: np.ndarray, a: float, b: float, c: float, d: float) -> np.ndarray:
    """Area of the disk u^2 + v^2 <= rho^2 inside [a, b] x [c, d], for every radius in ``rho`` (> 0)."""
    r2 = rho * rho

    def G(u: np.ndarray) -> np.ndarray:  # int_0^u sqrt(rho^2 - s^2) ds, for 0 <= u <= rho
        return 0.5 * (u * np.sqrt(np.maximum(r2 - u * u, 0.0)) + r2 * np.arcsin(np.minimum(u / rho, 1.0)))

    def F(x: float, y: float) -> np.ndarray:  # area of {0 <= u <= x, 0 <= v <= y, u^2 + v^2 <= rho^2}, signed
        X, Y = np.minimum(abs(x), rho), np.minimum(abs(y), rho)
        u0 = np.sqrt(np.maximum(r2 - Y * Y, 0.0))
        return np.sign(x) * np.sign(y) * np.where(X * X + Y * Y <= r2, X * Y, Y * u0 + G(X) - G(u0))

    return F(b, d) - F(a, d) - F(b, c) + F(a, c)


#: the 40-point Gauss-Legendre rule moved to [0, 1] (nodes, weights), for :func:`ball_box_volume`
_GL_U, _GL_W = (lambda x, w: ((x + 1.0) / 2.0, w / 2.0))(*np.polynomial.legendre.leggauss(40))


def ball_box_volume(center, radius: float, lo, hi) -> float:
    """Volume of the ball |x - center| < radius inside the box [lo, hi], to ~1e-14 relative.

    The volume is the integral over x_1 of the disk-rectangle area (closed form) of the slice.  Between
    the kinks (where the slice's disk meets an edge or a corner of the rectangle) the area is analytic in
    x_1, and at a kink it behaves like |x_1 - k|^(3/2); on each piece, x_1 = p + (q - p)(3u^2 - 2u^3)
    makes the integrand smooth in u, which a 40-point Gauss-Legendre rule then integrates.
    """
    c = np.asarray(center, float)
    lo, hi = np.asarray(lo, float) - c, np.asarray(hi, float) - c
    a, b = max(lo[0], -radius), min(hi[0], radius)
    if a >= b:
        return 0.0
    e2 = [lo[1] ** 2, hi[1] ** 2, lo[2] ** 2, hi[2] ** 2]
    e2 += [u + v for u in e2[:2] for v in e2[2:]]
    kinks = sorted({s * np.sqrt(radius * radius - q) for q in e2 if q < radius * radius for s in (-1.0, 1.0)} | {0.0})
    ends = np.array([a, *(k for k in kinks if a < k < b), b])
    p, q = ends[:-1, None], ends[1:, None]
    u = _GL_U[None, :]
    x1 = p + (q - p) * (u * u * (3.0 - 2.0 * u))
    jac = (q - p) * 6.0 * u * (1.0 - u)
    rho = np.sqrt(np.maximum(radius * radius - x1 * x1, 0.0))
    live = rho > 0.0
    area = np.zeros_like(rho)
    area[live] = _disk_rect_area(rho[live], lo[1], hi[1], lo[2], hi[2])
    return float(max(np.sum(area * jac * _GL_W[None, :]), 0.0))


def cell_masses(cells: GridCells, target: Any, order: int = 4) -> np.ndarray:
    """The target mass of every cell.

    Exact (to rounding) for None (uniform), a UnionTarget of balls (:func:`ball_box_volume`), a
    CosineTarget (closed form), a GridTarget (:meth:`~repro.targets.GridTarget.box_masses`) and node
    values (their cells' masses, normalized); any other callable y^d (a FunctionTarget) by the tensor
    Gauss-Legendre rule with ``order`` nodes per axis in every cell (exact for polynomials of degree
    <= 2 order - 1 per coordinate), scaled to total 1.
    """
    from ..targets import CosineTarget, GridTarget, UnionTarget
    from .coefficients import CompiledTarget

    if isinstance(target, CompiledTarget):
        target = target.source
    lo, hi = np.asarray(cells.lo), np.asarray(cells.hi)
    vol_box = float(np.prod(hi - lo))
    w = cells.volumes
    if target is None:
        return w / vol_box
    if isinstance(target, np.ndarray):
        y = as_float_array("target node values", target, (cells.n,))
        return w * y / float(np.dot(w, y))
    # cell boxes
    boxes = _cell_boxes(cells)
    if isinstance(target, CosineTarget):
        L = np.asarray(target.hi) - np.asarray(target.lo)
        k = np.pi * np.asarray(target.modes) / L
        prod = np.ones(cells.n)
        for j in range(3):
            a, b = boxes[:, 0, j] - target.lo[j], boxes[:, 1, j] - target.lo[j]
            prod *= (b - a) if k[j] == 0 else (np.sin(k[j] * b) - np.sin(k[j] * a)) / k[j]
        return (w + target.alpha * prod) / target.volume
    if isinstance(target, UnionTarget) and target.kind == "ball":
        inside = np.zeros(cells.n)
        for ctr in target.centers:
            near = np.all((boxes[:, 0, :] < np.asarray(ctr) + target.radius) & (boxes[:, 1, :] > np.asarray(ctr) - target.radius), axis=1)
            for i in np.flatnonzero(near):
                inside[i] += ball_box_volume(ctr, target.radius, boxes[i, 0], boxes[i, 1])
        return target.c * (inside + target.floor * w)
    if isinstance(target, GridTarget):
        target.require_box(lo, hi, "the cells' box")
        return target.box_masses(boxes)
    if callable(target):
        m = _quadrature_masses(boxes, target, require_count("quadrature order", order))
        return m / m.sum()
    raise ReproInputError(f"no cell masses for a target of type {type(target).__name__}; give None, a target of "
                          "repro.targets or a function of points")


def _quadrature_masses(boxes: np.ndarray, density, order: int, chunk: int = 1 << 19) -> np.ndarray:
    """int over each box (n, 2, 3) of ``density`` by the tensor Gauss-Legendre rule, order^3 nodes per box."""
    z, wz = np.polynomial.legendre.leggauss(order)
    u = np.stack([g.ravel() for g in np.meshgrid(*(3 * [(z + 1.0) / 2.0]), indexing="ij")], axis=1)  # (q, 3)
    wu = np.prod(np.stack([g.ravel() for g in np.meshgrid(*(3 * [wz / 2.0]), indexing="ij")], axis=1), axis=1)
    out = np.empty(len(boxes))
    step = max(1, chunk // len(u))
    for s in range(0, len(boxes), step):
        b = boxes[s:s + step]
        size = b[:, 1, :] - b[:, 0, :]
        pts = b[:, None, 0, :] + u[None, :, :] * size[:, None, :]
        vals = np.asarray(density(pts.reshape(-1, 3)), dtype=np.float64).reshape(len(b), len(u))
        out[s:s + step] = (vals @ wu) * np.prod(size, axis=1)
    return out


def cell_average(target: Any, graph: WeightedGraph | GridCells, space: Any = None,
                 order: int = 4) -> np.ndarray:
    """The cell averages y_i = (1 / w_i) int_{cell i} y^d of ``target`` on a grid: the node values of y^d
    for the grid solver, with sum_i w_i y_i = 1 (the mass of eq. (Mainsysan) kept by the grid).

    ``graph`` is a grid (``WeightedGraph``) of ``space``, or its :class:`GridCells`.  On a 3-d box the
    cells are the grid's column cells (``GridCells``: they have exactly the node volumes) and the masses
    are :func:`cell_masses` (exact for None, balls, CosineTarget, GridTarget and node values;
    Gauss-Legendre with ``order``^3 nodes per cell for a FunctionTarget or any other function).  On
    another space (S^2, SO(3), a box of other dimension), whose grids carry no cell geometry, the rule
    is the nodal one, y_i proportional to y^d at node i (``UnionTarget.normalize_on``).
    """
    if isinstance(graph, GridCells):
        cells = graph
    else:
        if not isinstance(graph, WeightedGraph):
            raise ReproInputError(f"cell_average needs a grid (WeightedGraph) or its GridCells; got "
                                  f"{type(graph).__name__}")
        if space is None:
            raise ReproInputError("cell_average needs the grid's space (cell_average(target, graph, space)), "
                                  "or the grid's GridCells")
        if not (hasattr(space, "lo") and len(space.lo) == 3 and graph.points.shape[1] == 3):
            pts = graph.points
            if target is None:
                y = np.ones(graph.n)
            elif isinstance(target, np.ndarray):
                y = as_float_array("target node values", target, (graph.n,))
            elif callable(target):
                y = as_float_array("the target at the nodes", target(pts))
            else:
                raise ReproInputError(f"no node values for a target of type {type(target).__name__}")
            mass = float(np.dot(graph.w, y))
            if not mass > 0.0 or y.min() < 0.0:
                raise ReproInputError(f"the target has node values of integral {mass:.6g} and minimum {y.min():.6g} "
                                      "on this grid; a density needs values >= 0 of positive integral")
            return y / mass
        cells = GridCells(graph, space.lo, space.hi)
    return cell_masses(cells, target, order) / cells.volumes


@nb.njit(cache=True)
def _box_overlaps(boxes, vals, e1, e2, n2, off, colz, node, out):
    """out[c] += vals[i] |box i cap cell c| over every pair: the cells of (e1, e2, off, colz, node) of GridCells."""
    m1 = e1.shape[0] - 1
    for i in range(boxes.shape[0]):
        v = vals[i]
        if v == 0.0:
            continue
        a0, b0 = boxes[i, 0, 0], boxes[i, 1, 0]
        a1, b1 = boxes[i, 0, 1], boxes[i, 1, 1]
        a2, b2 = boxes[i, 0, 2], boxes[i, 1, 2]
        for ci in range(max(np.searchsorted(e1, a0, side="right") - 1, 0), m1):
            if e1[ci] >= b0:
                break
            l0 = min(b0, e1[ci + 1]) - max(a0, e1[ci])
            if l0 <= 0.0:
                continue
            for cj in range(max(np.searchsorted(e2, a1, side="right") - 1, 0), n2):
                if e2[cj] >= b1:
                    break
                l1 = min(b1, e2[cj + 1]) - max(a1, e2[cj])
                if l1 <= 0.0:
                    continue
                col = ci * n2 + cj
                s = off[col]
                t = off[col + 1]
                ez = colz[s + col: t + col + 1]
                for k in range(max(np.searchsorted(ez, a2, side="right") - 1, 0), t - s):
                    if ez[k] >= b2:
                        break
                    l2 = min(b2, ez[k + 1]) - max(a2, ez[k])
                    if l2 > 0.0:
                        out[node[s + k]] += v * l0 * l1 * l2


def project_onto_cells(y: np.ndarray, grid: GridCells, cells: GridCells) -> np.ndarray:
    """The masses on ``cells`` (the particles' L1 cells) of a grid solution y (node values on ``grid``'s
    cells): the finite-volume reading of y, y_i on cell i of the grid, integrated exactly over each cell
    (sum_i y_i ``|grid cell i cap cell c|``); their total is sum_i w_i y_i when both tile the same box."""
    y = as_float_array("grid solution y", y, (grid.n,))
    if not (np.allclose(grid.lo, cells.lo) and np.allclose(grid.hi, cells.hi)):
        raise ReproInputError(f"the grid's box {list(grid.lo)} to {list(grid.hi)} is not the cells' box "
                              f"{list(cells.lo)} to {list(cells.hi)}; project onto cells of the same box")
    out = np.zeros(cells.n)
    _box_overlaps(np.ascontiguousarray(_cell_boxes(grid)), y, cells._e1, cells._e2, cells._n2, cells._off,
                  cells._colz, cells._node, out)
    return out


def _cell_boxes(cells: GridCells) -> np.ndarray:
    """(n, 2, 3) lower and upper corners of every cell."""
    out = np.empty((cells.n, 2, 3))
    e1, e2, n2 = cells._e1, cells._e2, cells._n2
    for c, ez in enumerate(cells.x3_edges):
        ci, cj = divmod(c, n2)
        nodes = cells._node[cells._off[c]:cells._off[c + 1]]
        out[nodes, 0, 0], out[nodes, 1, 0] = e1[ci], e1[ci + 1]
        out[nodes, 0, 1], out[nodes, 1, 1] = e2[cj], e2[cj + 1]
        out[nodes, 0, 2], out[nodes, 1, 2] = ez[:-1], ez[1:]
    return out


# -------------------------------------------------------------- estimators, floors ----

def l1_distance(counts: np.ndarray, p: np.ndarray, n_total: int | None = None) -> float:
    """sum_i |n_i / N - p_i|, N = sum_i n_i unless ``n_total`` is given (e.g. all agents, when the
    counts are those of the stopped ones and p has the target's full mass)."""
    counts, p = same_shape_arrays("counts", counts, "cell masses p", p)
    if counts.size and counts.min() < 0:
        raise ReproInputError(f"counts must be >= 0 (agents per cell); the minimum is {counts.min():g} at cell "
                              f"{int(np.argmin(counts.ravel()))}")
    if p.size and p.min() < 0:
        raise ReproInputError(f"cell masses p must be >= 0 (a target's mass per cell); the minimum is {p.min():g} at cell "
                              f"{int(np.argmin(p.ravel()))}")
    total = float(p.sum())
    if abs(total - 1.0) > 1e-9:
        raise ReproInputError(f"cell masses p sum to {total:.12g}, not 1; divide them by their sum (the target's "
                              "mass over the cells must be 1)")
    N = counts.sum() if n_total is None else require_nonnegative_scalar("n_total", n_total)
    if N <= 0:
        raise ReproInputError("the ensemble is empty (no agents counted)")
    if n_total is not None and counts.sum() > N:
        raise ReproInputError(f"the counts add up to {counts.sum():g} agents, more than n_total = {N:g}")
    return float(np.abs(counts / N - p).sum())


def binomial_mad(n: int, p: np.ndarray) -> np.ndarray:
    """E|X - n p| for X ~ Bin(n, p), exactly: 2 k C(n, k) p^k (1-p)^(n-k+1), k = floor(n p) + 1."""
    p = np.asarray(p, dtype=np.float64)
    out = np.zeros_like(p)
    ok = (p > 0) & (p < 1)
    k = np.floor(n * p[ok]) + 1
    logc = np.array([lgamma(n + 1) - lgamma(kk + 1) - lgamma(n - kk + 1) for kk in k])
    with np.errstate(under="ignore"):
        out[ok] = 2.0 * k * np.exp(logc + k * np.log(p[ok]) + (n - k + 1) * np.log1p(-p[ok]))
    return out


@dataclass(frozen=True)
class Floor:
    """The sampling floor of the L1 estimator for N i.i.d. draws: exact mean, MC spread."""

    mean: float
    sd: float
    q: dict


def sampling_floor(p: np.ndarray, n_agents: int, rng: np.random.Generator | None = None, reps: int = 0) -> Floor:
    """L1 of N i.i.d. draws from cell masses ``p`` under :func:`l1_distance`."""
    n = require_count("number of agents", n_agents)
    p = as_float_array("cell masses", p)
    if p.min() < 0 or abs(p.sum() - 1.0) > 1e-9:
        raise ReproInputError(f"cell masses must be >= 0 and sum to 1; they sum to {p.sum():.12g}")
    mean = float(binomial_mad(n, p).sum() / n)
    if reps and rng is not None:
        draws = rng.multinomial(n, p / p.sum(), size=reps)
        vals = np.abs(draws / n - p).sum(axis=1)
        return Floor(mean, float(vals.std(ddof=1)), {q: float(np.quantile(vals, q)) for q in (0.5, 0.99, 0.999)})
    return Floor(mean, float("nan"), {})


@dataclass(frozen=True)
class Chi2:
    statistic: float
    dof: int
    pvalue: float
    bins: int


def chi2_test(counts: np.ndarray, p: np.ndarray, min_expected: float = 5.0) -> Chi2:
    """Pearson chi^2 of counts against cell masses p; bins with expected < min_expected are pooled
    (smallest first, into groups reaching min_expected)."""
    counts, p = same_shape_arrays("counts", counts, "cell masses p", p)
    if counts.ndim != 1 or counts.size < 2:
        raise ReproInputError(f"chi2_test needs 1-d counts over at least 2 cells; got shape {counts.shape}")
    if counts.min() < 0 or p.min() < 0:
        raise ReproInputError(f"counts and cell masses must be >= 0; their minima are {counts.min():g} and {p.min():g}")
    N, P = counts.sum(), p.sum()
    if N <= 0 or P <= 0:
        raise ReproInputError(f"chi2_test needs positive totals; the counts sum to {N:g} and p to {P:g}")
    min_expected = require_nonnegative_scalar("min_expected", min_expected)
    E = N * p / P
    order = np.argsort(E, kind="stable")
    groups = np.empty(E.size, np.int64)
    g, acc = 0, 0.0
    for idx in order:
        groups[idx] = g
        acc += E[idx]
        if acc >= min_expected:
            g, acc = g + 1, 0.0
    if acc > 0 and g > 0:  # fold the last, small group into the previous one
        groups[groups == g] = g - 1
    ng = int(groups.max()) + 1
    O = np.bincount(groups, weights=counts, minlength=ng)
    Eg = np.bincount(groups, weights=E, minlength=ng)
    stat = float(((O - Eg) ** 2 / Eg).sum())
    dof = ng - 1
    return Chi2(stat, dof, float(sps_stats.chi2.sf(stat, dof)), ng)


__all__ = ["GridCells", "SphereCells", "regular_cells", "cell_masses", "cell_average", "project_onto_cells",
           "ball_box_volume", "l1_distance", "binomial_mad",
           "sampling_floor", "Floor", "chi2_test", "Chi2"]
