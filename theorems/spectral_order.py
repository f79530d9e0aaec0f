"""The grid spectrum against the exact spectrum ``Space.exact_spectrum``, on every space whose
discretization declares a spectral ladder (``repro.grid.discretize.Discretization.spectral_ladder``).

``consistency/eigen-order``: the lowest K nonzero eigenvalues of A_1^1 (with multiplicity; K the
end of the first cluster of the exact spectrum at or after ``K_MIN``) on each grid of the ladder,
the max relative error against the exact values, and the order p fitted to error ~ h^p with
h = 1/resolution.  The grids' flow edges are symmetric second differences, so p = 2 is expected;
the band allows the pre-asymptotic drift of the fit.  The negative control is the degenerate grid
of the same ladder (fields that do not bracket-generate): its kernel is larger than the constants,
it does not converge to the sub-Laplacian, and the fitted order is near 0.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from repro.grid.discretize import discretization, discretize
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.numerics import loglog_slope
from repro.spaces import SPACES, get_space

from .cases import Case
from .registry import Outcome, register

#: at least this many nonzero eigenvalues are compared (up to the end of a cluster)
K_MIN = 24
ORDER_BAND = (1.6, 2.6)


def spectral_spaces() -> tuple[str, ...]:
    """The registered spaces whose discretization declares a spectral ladder."""
    return tuple(n for n in SPACES if discretization(get_space(n)).spectral_ladder)


def cluster_end(exact: np.ndarray, k_min: int) -> int:
    """The smallest K >= k_min such that exact[K + 1] > exact[K] (exact[0] = 0 is not counted)."""
    for K in range(k_min, exact.size - 1):
        if exact[K + 1] > exact[K] * (1 + 1e-9):
            return K
    raise ValueError("the exact spectrum asked for is too short to end a cluster")


def grid_eigenvalues(space, resolution: int, k: int, degenerate: bool) -> np.ndarray:
    """The k lowest eigenvalues of A_1^1 on the grid (the discretization's solver, or ``low_spectrum``)."""
    d = discretization(space)
    if d.spectrum is not None:
        return d.spectrum(space, resolution, k, degenerate)
    g = discretize(space, resolution, degenerate=degenerate)
    return low_spectrum(assemble(g), k=min(k + 12, g.n - 1)).values[:k]


@lru_cache(maxsize=None)
def eigen_errors(space_name: str, control: bool) -> dict:
    """Max relative error of the lowest K nonzero eigenvalues at each level of the ladder, and the fit."""
    space = get_space(space_name)
    ladder = discretization(space).spectral_ladder
    K = cluster_end(space.exact_spectrum(4 * K_MIN), K_MIN)
    exact = space.exact_spectrum(K + 1)[1:]
    errs = []
    for r in ladder:
        lam = grid_eigenvalues(space, r, K + 1, control)
        errs.append(float(np.max(np.abs(lam[1:] - exact) / exact)))
    h = 1.0 / np.asarray(ladder, dtype=np.float64)
    pair = [float(np.log(errs[i] / errs[i + 1]) / np.log(h[i] / h[i + 1])) for i in range(len(h) - 1)]
    return {"ladder": list(ladder), "h": h, "K": K, "max_rel_error": errs, "order_fit": loglog_slope(h, errs),
            "order_pairwise": pair, "grid": "degenerate" if control else "default"}


@register("consistency", "eigen-order", title="Grid A_1^1: observed order of the low spectrum (exact reference)",
          hypotheses=("a = b = 1",), assumptions=("asmp2",), spaces=spectral_spaces(), sense="in",
          statement="The lowest K nonzero eigenvalues (with multiplicity) of the space's grids along its spectral "
                    "ladder converge to the exact spectrum of -(X1^2 + X2^2); the order fitted to max relative "
                    "error ~ h^p (h = 1/resolution) lies in the band.",
          quantity="fitted order p of max_k |lam_k,h - lam_k| / lam_k ~ h^p",
          control="the degenerate grid of the same ladder (fields that do not bracket-generate)")
def eigen_order(case: Case, control: bool) -> Outcome:
    rec = eigen_errors(case.name, control)
    return Outcome(rec["order_fit"], ORDER_BAND, rec)
