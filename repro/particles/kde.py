"""The bump-kernel density estimate of eqs. (kern), (kern1) with an O(N) neighbour search.

    rho~(x) = c(eps) (1/N_p) sum_j K_eps(x, x_j),   K_eps = exp(-1 / (1 - (d / eps)^2)) for d < eps,

with d = |x - y| in R^3 (eq. kern1) or the geodesic distance acos(x . y) on S^2, and c(eps)
fixed by c(eps) int K_eps(x, y) dx = 1:

* R^3:  c(eps) = 1 / (eps^3 I_3),  I_3 = 4 pi int_0^1 exp(-1/(1 - r^2)) r^2 dr;
* S^2 (area measure):  c(eps) = 1 / (2 pi int_0^eps exp(-1/(1 - (t/eps)^2)) sin t dt), eps <= pi.

Neighbours come from a cell list: sources are sorted into cubic cells of side r / 2 or r (r = eps in
R^3; on S^2 the chord radius r = 2 sin(eps / 2) in the embedding cube [-1, 1]^3, since the
geodesic distance is below eps exactly when the chord is below r), and each query scans, in the
5 x 5 (or 3 x 3) columns of cells around it, the cells that the r-ball's chord through each
column meets; the finer cells are used when the sources are dense.  Building is a counting sort, O(N),
that also lays the sources out in cell order; the queries are laid out the same way (or, when they
are the sources, taken in the sources' order).  Each scanned run of sources is first filtered without
branches, then the kernel is summed over the neighbours within r.  Each query touches O(1) expected
neighbours at fixed density, so all N queries cost O(N).  Every query sums its neighbours in a
fixed order on one thread, so the result does not depend on the thread count.

Which agents enter the sum is the caller's choice (``repro.particles.hybrid``): by default the
stopped agents only, as the feedback K_i(y) = F_i(y_2) says; the sum over all agents written in
the text is an option.  ``exclude`` removes each query's own term (self-counting).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import exp, pi, sin

import numba as nb
import numpy as np
from scipy import integrate

from ..errors import (
    ReproInputError,
    as_float_array,
    require_choice,
    require_count,
    require_indices,
    require_memory,
    require_points,
    require_positive_scalar,
)
from .threads import threads_for

GEOMETRIES = ("euclidean", "sphere")
#: cells have side r / reach (r the search radius): reach 2 when a cell of side r would hold more
#: than DENSE sources on average (fewer distance checks), else reach 1 (fewer cells per query)
DENSE = 50.0
#: at most this many cells per source (and at least 4096 cells in all)
MAX_CELLS_PER_SOURCE = 8.0


def _bump(s: float) -> float:
    return exp(-1.0 / (1.0 - s * s)) if abs(s) < 1.0 else 0.0


@lru_cache(maxsize=None)
def bump_integral_r3() -> float:
    """I_3 = int_{|z| < 1} exp(-1/(1 - |z|^2)) dz = 4 pi int_0^1 exp(-1/(1-r^2)) r^2 dr."""
    val, _ = integrate.quad(lambda r: _bump(r) * r * r, 0.0, 1.0, epsabs=0.0, epsrel=1e-13, limit=200)
    return 4.0 * pi * val


@lru_cache(maxsize=None)
def _sphere_integral(eps: float) -> float:
    val, _ = integrate.quad(lambda t: _bump(t / eps) * sin(t), 0.0, eps, epsabs=0.0, epsrel=1e-13, limit=200)
    return 2.0 * pi * val


#: the smallest kernel width: below it eps^3 (and the cell volumes of the neighbour search) underflow,
#: c(eps) = 1 / (eps^3 I_3) overflows, and the search divides by zero
MIN_EPS = 1e-100
#: how far from |x| = 1 a point on S^2 may be (the sphere steppers keep |x| = 1 to rounding)
UNIT_TOLERANCE = 1e-6


def _width(eps) -> float:
    """The kernel width: a positive finite number >= MIN_EPS."""
    eps = require_positive_scalar("kernel width eps", eps)
    if eps < MIN_EPS:
        raise ReproInputError(f"kernel width eps = {eps:g} is below {MIN_EPS:g}: eps^3 underflows, so the kernel's "
                              "normalization c(eps) = 1 / (eps^3 I_3) and the neighbour search overflow; "
                              "give a wider eps")
    return eps


def _on_sphere(name: str, pts: np.ndarray) -> None:
    """Refuse points of the geodesic kernel that are not unit vectors (their kernel sums would be 0)."""
    if pts.size:
        off = np.abs(np.linalg.norm(pts, axis=1) - 1.0)
        if off.max() > UNIT_TOLERANCE:
            k = int(np.argmax(off))
            raise ReproInputError(f"{name} must lie on the unit sphere for geometry 'sphere'; point {k} has |x| = "
                                  f"{np.linalg.norm(pts[k]):.6g} (normalize them, or use geometry 'euclidean')")


def cell_list_bytes(src: np.ndarray, r: float, sphere: bool) -> float:
    """Bytes of the cell list :func:`cell_list` makes for these sources (the cell count of ``_layout``, in Python)."""
    m = src.shape[0]
    if sphere:
        span = np.full(3, 2.0 + 2e-12)
    elif m:
        span = src.max(axis=0) - src.min(axis=0)
    else:
        span = np.zeros(3)
    span = [float(v) for v in span]
    volume = max(span[0], r) * max(span[1], r) * max(span[2], r)
    per_cell = m * r**3.0 / max(volume, 1e-300)
    h = r / (2 if per_cell > DENSE else 1)
    cap = max(4096.0, MAX_CELLS_PER_SOURCE * m)
    if h**3.0 == 0.0 or volume / h**3.0 > cap:
        h = (volume / cap) ** (1.0 / 3.0)
    cells = 1.0
    for v in span:
        cells *= max(1.0, np.floor(v / h) + 1.0) if h > 0 else 1.0
    return 8.0 * cells + 64.0 * m


def normalization(eps: float, geometry: str = "euclidean") -> float:
    """c(eps) with c(eps) int K_eps(x, y) dx = 1 (Lebesgue measure in R^3, area on S^2)."""
    eps = _width(eps)
    require_choice("kernel geometry", geometry, GEOMETRIES)
    if geometry == "euclidean":
        return 1.0 / (eps**3 * bump_integral_r3())
    if eps > pi:
        raise ReproInputError(f"the geodesic kernel needs eps <= pi on S^2; got {eps}")
    return 1.0 / _sphere_integral(float(eps))


@nb.njit(cache=True, inline="always")
def _cell_of(x0, x1, x2, lo, h, n):
    """The index (i n_1 + j) n_2 + k of the cell holding (x0, x1, x2), clamped to the grid."""
    i = min(max(int((x0 - lo[0]) / h), 0), n[0] - 1)
    j = min(max(int((x1 - lo[1]) / h), 0), n[1] - 1)
    k = min(max(int((x2 - lo[2]) / h), 0), n[2] - 1)
    return (i * n[1] + j) * n[2] + k


@nb.njit(cache=True)
def _cell_sort(pts, lo, h, n):
    """Stable counting sort of points into cells: (order, start, sorted points) with the p-th point in
    cell order ``pts[order[p]]``, and cell c holding p in [start[c], start[c+1]).  Cells are numbered
    with k fastest, so the column (i, j) of cells is one run of p as well."""
    m = pts.shape[0]
    ncell = n[0] * n[1] * n[2]
    cell = np.empty(m, np.int64)
    start = np.zeros(ncell + 1, np.int64)
    for q in range(m):
        c = _cell_of(pts[q, 0], pts[q, 1], pts[q, 2], lo, h, n)
        cell[q] = c
        start[c + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(m, np.int64)
    srt = np.empty((m, 3))
    for q in range(m):
        p = fill[cell[q]]
        fill[cell[q]] = p + 1
        order[p] = q
        srt[p, 0] = pts[q, 0]
        srt[p, 1] = pts[q, 1]
        srt[p, 2] = pts[q, 2]
    return order, start, srt


@nb.njit(cache=True)
def _widest_column(start, n):
    """The most sources in one column (i, j) of cells."""
    best = 0
    for col in range(n[0] * n[1]):
        best = max(best, start[(col + 1) * n[2]] - start[col * n[2]])
    return best


#: queries per parallel task of ``_query`` (each task has its own scratch buffers)
QUERY_BLOCK = 256


@nb.njit(parallel=True, cache=True, fastmath=False)
def _query(qry, qorder, qself, order, start, ssrc, lo, h, n, r, eps, sphere, reach, widest, out):
    """out[qorder[t]] = sum over sources within r of qry[t] of the bump kernel (unnormalized), leaving out
    source qself[qorder[t]].  Each scanned run of sources is first filtered without branches (the
    squared distances within r and their indices, kept in order), then summed: the same terms in the
    same order as a plain scan."""
    nq = qry.shape[0]
    r2 = r * r
    inv = 1.0 / eps
    for blk in nb.prange((nq + QUERY_BLOCK - 1) // QUERY_BLOCK):
        near = np.empty(widest)
        at = np.empty(widest, np.int64)
        for t in range(blk * QUERY_BLOCK, min((blk + 1) * QUERY_BLOCK, nq)):
            x0 = qry[t, 0]
            x1 = qry[t, 1]
            x2 = qry[t, 2]
            q = qorder[t]
            skip = qself[q]
            i0 = int(np.floor((x0 - lo[0]) / h))
            j0 = int(np.floor((x1 - lo[1]) / h))
            acc = 0.0
            for i in range(max(i0 - reach, 0), min(i0 + reach + 1, n[0])):
                ci = lo[0] + i * h
                dx = max(ci - x0, x0 - ci - h, 0.0)
                for j in range(max(j0 - reach, 0), min(j0 + reach + 1, n[1])):
                    cj = lo[1] + j * h
                    dy = max(cj - x1, x1 - cj - h, 0.0)
                    rest = r2 - dx * dx - dy * dy
                    if rest <= 0.0:
                        continue  # the column misses the ball
                    dz = np.sqrt(rest)
                    ka = max(int(np.floor((x2 - dz - lo[2]) / h)), 0)
                    kb = min(int(np.floor((x2 + dz - lo[2]) / h)) + 1, n[2])
                    if ka >= kb:
                        continue
                    base = (i * n[1] + j) * n[2]
                    hits = 0
                    for p in range(start[base + ka], start[base + kb]):
                        d0 = ssrc[p, 0] - x0
                        d1 = ssrc[p, 1] - x1
                        d2 = ssrc[p, 2] - x2
                        s = d0 * d0 + d1 * d1 + d2 * d2
                        near[hits] = s
                        at[hits] = p
                        hits += s < r2
                    for e in range(hits):
                        if order[at[e]] == skip:
                            continue
                        s = near[e]
                        if sphere:
                            tt = 2.0 * np.arcsin(0.5 * np.sqrt(s)) * inv
                            u = tt * tt
                        else:
                            u = s * inv * inv
                        if u < 1.0:
                            acc += np.exp(-1.0 / (1.0 - u))
            out[q] = acc


@nb.njit(cache=True)
def _layout(src, r, sphere):
    """The cells for sources ``src`` and search radius r: (lo, h, n, reach) (module docstring).

    Cells have side h >= r / reach, so the (2 reach + 1)^2 columns around a query cover its r-ball
    and each column is scanned only over the cells its chord of the ball meets.  The cell count is
    capped at MAX_CELLS_PER_SOURCE per source (a narrow kernel in a wide box would otherwise allocate
    (span / eps)^3 mostly empty cells): coarser cells only add distance checks.
    """
    m = src.shape[0]
    lo = np.zeros(3)
    span = np.zeros(3)
    if sphere:
        lo[:] = -1.0 - 1e-12
        span[:] = 2.0 + 2e-12
    elif m > 0:
        for k in range(3):
            a = src[0, k]
            b = src[0, k]
            for q in range(1, m):
                a = min(a, src[q, k])
                b = max(b, src[q, k])
            lo[k] = a
            span[k] = b - a
    volume = max(span[0], r) * max(span[1], r) * max(span[2], r)
    per_cell = m * r**3.0 / max(volume, 1e-300)
    reach = 2 if per_cell > DENSE else 1
    h = r / reach
    cap = max(4096.0, MAX_CELLS_PER_SOURCE * m)
    if volume / h**3.0 > cap:
        h = (volume / cap) ** (1.0 / 3.0)
    n = np.empty(3, np.int64)
    widest_h = 0.0
    for k in range(3):
        n[k] = max(1, int(np.floor(span[k] / h)) + 1)
        widest_h = max(widest_h, span[k] / n[k])
    h = max(h, widest_h * (1 + 1e-12))
    return lo, h, n, reach


@nb.njit(cache=True)
def cell_list(src, r, sphere):
    """The cell list of the sources for search radius r: (lo, h, n, r, reach, order, start, sorted
    sources, widest column)."""
    lo, h, n, reach = _layout(src, r, sphere)
    order, start, ssrc = _cell_sort(src, lo, h, n)
    return lo, h, n, r, reach, order, start, ssrc, _widest_column(start, n)


@nb.njit(cache=True)
def cell_sums(grid, qry, exclude, queries_are_sources, eps, sphere, out):
    """out[q] = sum over the sources within r of qry[q] of the bump kernel (unnormalized), leaving out
    source ``exclude[q]``; the queries are laid out in cell order first (or, when they are the
    sources, taken in the sources' order)."""
    lo, h, n, r, reach, order, start, ssrc, widest = grid
    if queries_are_sources:
        _query(ssrc, order, exclude, order, start, ssrc, lo, h, n, r, eps, sphere, reach, widest, out)
    else:
        qorder, _, qsorted = _cell_sort(qry, lo, h, n)  # neighbouring queries share cache lines
        _query(qsorted, qorder, exclude, order, start, ssrc, lo, h, n, r, eps, sphere, reach, widest, out)


def search_radius(eps: float, geometry: str) -> float:
    """The cell list's search radius: eps in R^3, the chord 2 sin(eps / 2) of the geodesic radius on S^2."""
    return float(2.0 * np.sin(eps / 2.0)) if geometry == "sphere" else float(eps)


@dataclass(frozen=True, eq=False)
class BumpKDE:
    """rho~ = c(eps) (1/n_norm) sum_j K_eps(., x_j) over the ``sources``; ``n_norm`` is N_p."""

    sources: np.ndarray
    eps: float
    n_norm: int
    geometry: str = "euclidean"

    def __post_init__(self) -> None:
        require_choice("kernel geometry", self.geometry, GEOMETRIES)
        eps = _width(self.eps)
        src = as_float_array("kernel sources", self.sources)
        src = np.ascontiguousarray(src.reshape(-1, 3) if np.size(self.sources) == 0 else src)
        if src.ndim != 2 or src.shape[1] != 3:
            raise ReproInputError(f"kernel sources must have shape (n, 3); got {src.shape}")
        n_norm = require_count("the normalizing agent count N_p (n_norm)", self.n_norm, 1)
        if self.geometry == "sphere":
            if eps > pi:
                raise ReproInputError(f"the geodesic kernel needs eps <= pi; got {eps}")
            _on_sphere("kernel sources", src)
        r = search_radius(eps, self.geometry)
        spread = float(np.ptp(src, axis=0).max()) if len(src) else 0.0
        require_memory(f"BumpKDE: {len(src)} sources spread over {spread:.3g} with eps = {eps:g} (the neighbour "
                       "search's cells)", cell_list_bytes(src, r, self.geometry == "sphere"),
                       "use a wider eps, or sources closer together")
        object.__setattr__(self, "sources", src)
        object.__setattr__(self, "eps", eps)
        object.__setattr__(self, "n_norm", n_norm)

    @property
    def _grid(self) -> tuple:
        """The sources' cell list, built (compiled code) at the first query, after every input was checked."""
        grid = self.__dict__.get("_cells")
        if grid is None:
            grid = cell_list(self.sources, search_radius(self.eps, self.geometry), self.geometry == "sphere")
            object.__setattr__(self, "_cells", grid)
        return grid

    @property
    def c(self) -> float:
        return normalization(self.eps, self.geometry)

    def kernel_sums(self, points: np.ndarray, exclude: np.ndarray | None = None) -> np.ndarray:
        """sum_j K_eps(x_q, x_j) at each query point (unnormalized); ``exclude[q]`` is a source index
        left out of query q's sum (-1 for none)."""
        pts = np.ascontiguousarray(as_float_array("query points", points))
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ReproInputError(f"query points must have shape (n, 3); got {pts.shape}")
        if self.geometry == "sphere":
            _on_sphere("query points", pts)
        ex = (np.full(len(pts), -1, np.int64) if exclude is None else
              np.ascontiguousarray(require_indices("exclude (a source index per query point, -1 for none)", exclude,
                                                   len(pts), len(self.sources))))
        same = pts.shape == self.sources.shape and np.array_equal(pts, self.sources)
        out = np.empty(len(pts))
        with threads_for(len(pts) * 32):
            cell_sums(self._grid, pts, ex, same, self.eps, self.geometry == "sphere", out)
        return out

    def __call__(self, points: np.ndarray, exclude: np.ndarray | None = None) -> np.ndarray:
        """rho~ at the query points."""
        sums = self.kernel_sums(points, exclude)
        with np.errstate(under="ignore"):  # kernel values near the rim are far below 1e-300
            return self.c / self.n_norm * sums


def brute_force(sources: np.ndarray, points: np.ndarray, eps: float, geometry: str = "euclidean",
                block: int = 256) -> np.ndarray:
    """Unnormalized kernel sums by plain NumPy over all pairs (reference and benchmark baseline)."""
    require_choice("kernel geometry", geometry, GEOMETRIES)
    eps = _width(eps)
    src = require_points("kernel sources", sources, 3)
    pts = require_points("query points", points, 3)
    block = require_count("block", block, 1)
    if geometry == "sphere":
        _on_sphere("kernel sources", src)
        _on_sphere("query points", pts)
    require_memory(f"brute_force: blocks of {block} queries against {len(src)} sources",
                   6.0 * 8.0 * min(block, len(pts)) * len(src),
                   "use BumpKDE (the neighbour search), or a smaller block")
    out = np.empty(len(pts))
    for a in range(0, len(pts), block):
        P = pts[a:a + block]
        d2 = ((P[:, None, :] - src[None, :, :]) ** 2).sum(axis=2)
        if geometry == "sphere":
            u = (2.0 * np.arcsin(np.minimum(0.5 * np.sqrt(d2), 1.0)) / eps) ** 2
        else:
            u = d2 / (eps * eps)
        inside = u < 1.0
        val = np.zeros_like(u)
        with np.errstate(under="ignore"):
            val[inside] = np.exp(-1.0 / (1.0 - u[inside]))
        out[a:a + block] = val.sum(axis=1)
    return out


__all__ = ["BumpKDE", "normalization", "bump_integral_r3", "brute_force", "search_radius", "GEOMETRIES"]
