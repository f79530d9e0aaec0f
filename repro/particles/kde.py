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
column meets; the finer cells are used when the sources are dense.  Building is a counting sort, O(N); each query touches O(1) expected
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

from ..errors import ReproInputError, as_float_array, require_choice, require_count, require_positive_scalar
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


def normalization(eps: float, geometry: str = "euclidean") -> float:
    """c(eps) with c(eps) int K_eps(x, y) dx = 1 (Lebesgue measure in R^3, area on S^2)."""
    eps = require_positive_scalar("kernel width eps", eps)
    require_choice("kernel geometry", geometry, GEOMETRIES)
    if geometry == "euclidean":
        return 1.0 / (eps**3 * bump_integral_r3())
    if eps > pi:
        raise ReproInputError(f"the geodesic kernel needs eps <= pi on S^2; got {eps}")
    return 1.0 / _sphere_integral(float(eps))


@nb.njit(cache=True)
def _cell_coords(p, lo, h, n):
    i = int((p[0] - lo[0]) / h)
    j = int((p[1] - lo[1]) / h)
    k = int((p[2] - lo[2]) / h)
    return min(max(i, 0), n[0] - 1), min(max(j, 0), n[1] - 1), min(max(k, 0), n[2] - 1)


@nb.njit(cache=True)
def _cell_sort(pts, lo, h, n):
    """Stable counting sort of points into cells: (order, start), point order[p] the p-th in cell
    order, cell c = order[start[c]:start[c+1]]."""
    m = pts.shape[0]
    ncell = n[0] * n[1] * n[2]
    cell = np.empty(m, np.int64)
    count = np.zeros(ncell + 1, np.int64)
    for q in range(m):
        i, j, k = _cell_coords(pts[q], lo, h, n)
        c = (i * n[1] + j) * n[2] + k
        cell[q] = c
        count[c + 1] += 1
    for c in range(ncell):
        count[c + 1] += count[c]
    start = count.copy()
    fill = count[:-1].copy()
    order = np.empty(m, np.int64)
    for q in range(m):
        c = cell[q]
        order[fill[c]] = q
        fill[c] += 1
    return order, start


@nb.njit(cache=True)
def _build(src, lo, h, n):
    """Counting sort of the sources into cells: (order, start, sorted sources) with cell c = [start[c], start[c+1])."""
    m = src.shape[0]
    order, start = _cell_sort(src, lo, h, n)
    sorted_src = np.empty((m, 3))
    for p in range(m):
        for d in range(3):
            sorted_src[p, d] = src[order[p], d]
    return order, start, sorted_src


@nb.njit(cache=True)
def _qorder(qry, lo, h, n):
    """Queries sorted by cell (counting sort), so that neighbouring queries share cache lines."""
    return _cell_sort(qry, lo, h, n)[0]


@nb.njit(parallel=True, cache=True, fastmath=False)
def _query(qry, qorder, qself, order, start, ssrc, lo, h, n, r, eps, sphere, reach, out):
    """out[q] = sum over sources within r of the bump kernel (unnormalized); skips source qself[q]."""
    nq = qry.shape[0]
    r2 = r * r
    inv = 1.0 / eps
    for t in nb.prange(nq):
        q = qorder[t]
        x0 = qry[q, 0]
        x1 = qry[q, 1]
        x2 = qry[q, 2]
        i0 = int(np.floor((x0 - lo[0]) / h))
        j0 = int(np.floor((x1 - lo[1]) / h))
        acc = 0.0
        skip = qself[q]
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
                for p in range(start[base + ka], start[base + kb]):
                    d0 = ssrc[p, 0] - x0
                    d1 = ssrc[p, 1] - x1
                    d2 = ssrc[p, 2] - x2
                    s = d0 * d0 + d1 * d1 + d2 * d2
                    if s < r2:
                        if order[p] == skip:
                            continue
                        if sphere:
                            tt = 2.0 * np.arcsin(0.5 * np.sqrt(s)) * inv
                            u = tt * tt
                        else:
                            u = s * inv * inv
                        if u < 1.0:
                            acc += np.exp(-1.0 / (1.0 - u))
        out[q] = acc


@dataclass(frozen=True, eq=False)
class BumpKDE:
    """rho~ = c(eps) (1/n_norm) sum_j K_eps(., x_j) over the ``sources``; ``n_norm`` is N_p."""

    sources: np.ndarray
    eps: float
    n_norm: int
    geometry: str = "euclidean"

    def __post_init__(self) -> None:
        require_choice("kernel geometry", self.geometry, GEOMETRIES)
        eps = require_positive_scalar("kernel width eps", self.eps)
        src = np.ascontiguousarray(as_float_array("kernel sources", self.sources).reshape(-1, 3) if np.size(self.sources) == 0
                                   else as_float_array("kernel sources", self.sources))
        if src.ndim != 2 or src.shape[1] != 3:
            raise ReproInputError(f"kernel sources must have shape (n, 3); got {src.shape}")
        n_norm = require_count("the normalizing agent count N_p (n_norm)", self.n_norm, 1)
        if self.geometry == "sphere":
            if eps > pi:
                raise ReproInputError(f"the geodesic kernel needs eps <= pi; got {eps}")
            r = 2.0 * np.sin(eps / 2.0)
            lo = np.full(3, -1.0 - 1e-12)
            span = np.full(3, 2.0 + 2e-12)
        else:
            r = eps
            lo = src.min(axis=0) if len(src) else np.zeros(3)
            span = (src.max(axis=0) - lo) if len(src) else np.zeros(3)
        per_cell = len(src) * r**3 / max(float(np.prod(np.maximum(span, r))), 1e-300)
        reach = 2 if per_cell > DENSE else 1
        # cells of side h >= r / reach: the (2 reach + 1)^2 columns around a query cover its r-ball;
        # each column is scanned only over the cells its chord of the ball meets.  The cell count is
        # capped at MAX_CELLS_PER_SOURCE per source (a narrow kernel in a wide box would otherwise
        # allocate (span / eps)^3 mostly empty cells): coarser cells only add distance checks.
        h = r / reach
        cap = max(4096.0, MAX_CELLS_PER_SOURCE * len(src))
        volume = float(np.prod(np.maximum(span, r)))
        if volume / h**3 > cap:
            h = (volume / cap) ** (1.0 / 3.0)
        n = np.maximum(1, np.floor(span / h).astype(np.int64) + 1)
        h = float(max(h, float(np.max(span / n)) * (1 + 1e-12)))
        order, start, ssrc = _build(src, lo, h, n)
        object.__setattr__(self, "sources", src)
        object.__setattr__(self, "eps", eps)
        object.__setattr__(self, "n_norm", n_norm)
        object.__setattr__(self, "_grid", (lo, h, n, r, order, start, ssrc, reach))

    @property
    def c(self) -> float:
        return normalization(self.eps, self.geometry)

    def kernel_sums(self, points: np.ndarray, exclude: np.ndarray | None = None) -> np.ndarray:
        """sum_j K_eps(x_q, x_j) at each query point (unnormalized); ``exclude[q]`` is a source index
        left out of query q's sum (-1 for none)."""
        pts = np.ascontiguousarray(as_float_array("query points", points))
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ReproInputError(f"query points must have shape (n, 3); got {pts.shape}")
        ex = np.full(len(pts), -1, np.int64) if exclude is None else np.ascontiguousarray(exclude, dtype=np.int64)
        if ex.shape != (len(pts),):
            raise ReproInputError(f"exclude must have one entry per query point; got shape {ex.shape}")
        lo, h, n, r, order, start, ssrc, reach = self._grid
        out = np.empty(len(pts))
        with threads_for(len(pts) * 32):
            _query(pts, _qorder(pts, lo, h, n), ex, order, start, ssrc, lo, h, n, r, self.eps, self.geometry == "sphere", reach,
                   out)
        return out

    def __call__(self, points: np.ndarray, exclude: np.ndarray | None = None) -> np.ndarray:
        """rho~ at the query points."""
        sums = self.kernel_sums(points, exclude)
        with np.errstate(under="ignore"):  # kernel values near the rim are far below 1e-300
            return self.c / self.n_norm * sums


def brute_force(sources: np.ndarray, points: np.ndarray, eps: float, geometry: str = "euclidean",
                block: int = 256) -> np.ndarray:
    """Unnormalized kernel sums by plain NumPy over all pairs (reference and benchmark baseline)."""
    src = np.asarray(sources, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64)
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


__all__ = ["BumpKDE", "normalization", "bump_integral_r3", "brute_force", "GEOMETRIES"]
