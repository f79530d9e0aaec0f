"""Consistency of the graph operators with sum X_i^2, measured as an observed order.

* Euclidean box: the lowest 8 nonzero eigenvalues of A_1^1 against the exact cosine-mode values
  pi^2 |n|^2 / L^2 over three refinements; slope of log error vs log h.
* Heisenberg box: no closed form; Richardson ratios over three refinements,
  p = log2 |lam(h) - lam(h/2)| / |lam(h/2) - lam(h/4)|.
The negative control of the Euclidean checks scales the node volumes by a smooth factor
1 + 0.3 cos(pi x1) (unit coordinates): every structural property still holds, but the graph now
approximates a different operator, and both the order and the error cap catch it.  (Random +-30%
volume noise is not a good control: it averages out on the low modes.)  A Richardson order only
sees self-convergence, so that control converges too (to the other operator's spectrum, order
1.33) and is not caught; the Heisenberg control is instead a lattice that converges to nothing:
x3-face edges dropped, which grows spurious modes on the box edges (lambda_1 = 0.233, 0.157,
0.092, Richardson order 0.22)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from repro.grid.builders import heisenberg_lattice
from repro.grid.graph import WeightedGraph
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.numerics import loglog_slope
from repro.spaces import get_space

from .cases import Case
from .registry import Outcome, register

K = 8  # nonzero eigenvalues compared


def perturbed(g: WeightedGraph) -> WeightedGraph:
    lo, hi = g.points.min(axis=0), g.points.max(axis=0)
    u1 = (g.points[:, 0] - lo[0]) / (hi[0] - lo[0])
    return WeightedGraph(g.w * (1 + 0.3 * np.cos(np.pi * u1)), g.points, g.C, g.name + "-perturbed", g.meta)


_SPECTRA: dict = {}


def spectra(case: Case, control: bool, refinements=None, k: int = K,
            control_grid: Callable[[int], WeightedGraph] | None = None) -> tuple[list[float], list[np.ndarray]]:
    """Lowest k nonzero eigenvalues of A_1^1 at each refinement (computed once per case).  The
    control grid is ``control_grid(r)``, by default the case's grid with :func:`perturbed` volumes."""
    refinements = tuple(refinements or case.refinements)
    key = (case.name, control, refinements, k, control_grid)
    if key not in _SPECTRA:
        hs, lams = [], []
        for r in refinements:
            if not control:
                g = case.grid(r)
            else:
                g = control_grid(r) if control_grid else perturbed(case.grid(r))
            hs.append(float(g.meta.get("h", 1.0 / r)))
            lams.append(low_spectrum(assemble(g), k=k + 1, tol=1e-9).values[1:])
        _SPECTRA[key] = (hs, lams)
    return _SPECTRA[key]


def worst_in_band(values: np.ndarray, band: tuple[float, float]) -> float:
    """The value farthest outside (or nearest the edge of) the band."""
    lo, hi = band
    dist = np.minimum(values - lo, hi - values)
    return float(values[np.argmin(dist)])


@register("consistency", "euclidean-eigen-order", title="Observed order of the lowest eigenvalues (exact reference)",
          statement="The lowest 8 nonzero eigenvalues of the cell-centred Neumann Laplacian converge to "
                    "pi^2|n|^2/L^2 with observed order 2 over three refinements.",
          hypotheses=("a = b = 1",), spaces=("euclidean",), sense="in",
          quantity="fitted order (slope of log relative error vs log h), worst of the 8 eigenvalues",
          control="node volumes scaled by 1 + 0.3 cos(pi x1) (structure kept, consistency broken)")
def euclidean_order(case: Case, control: bool) -> Outcome:
    hs, lams = spectra(case, control)
    exact = case.exact_eigenvalues(K + 1)[1:]
    err = np.array([np.abs(lam - exact) / exact for lam in lams])  # (levels, K)
    orders = np.array([loglog_slope(hs, err[:, k]) for k in range(K)])
    band = (1.8, 2.3)
    return Outcome(worst_in_band(orders, band), band, {"h": hs, "orders": orders, "rel_error": err, "finest_rel_error": err[-1],
                                                       "exact": exact})


@register("consistency", "euclidean-finest-error", title="Observed order of the lowest eigenvalues (exact reference)",
          statement="At the finest level (24^3 cells) every one of the lowest 8 nonzero eigenvalues is within "
                    "1% of its exact value.",
          hypotheses=("a = b = 1",), spaces=("euclidean",), sense="<=",
          quantity="max relative eigenvalue error at the finest level",
          control="node volumes scaled by 1 + 0.3 cos(pi x1) (structure kept, consistency broken)")
def euclidean_finest(case: Case, control: bool) -> Outcome:
    _, lams = spectra(case, control)
    exact = case.exact_eigenvalues(K + 1)[1:]
    err = np.abs(lams[-1] - exact) / exact
    return Outcome(float(err.max()), 1e-2, {"finest_rel_error": err})


def _dropped_faces(r: int) -> WeightedGraph:
    return heisenberg_lattice(get_space("heisenberg"), 1.0 / r, boundary="drop")


@register("consistency", "heisenberg-richardson-order", title="Richardson-estimated order of the lowest eigenvalues",
          statement="The two lowest nonzero eigenvalues of the Brockett lattice on [0,1]^2 x [0,1/4] converge under "
                    "h = 1/8 -> 1/16 -> 1/32 with a Richardson order in [0.8, 2.5] (interior O(h^2); the x3-face "
                    "treatment is O(h)).",
          hypotheses=("a = b = 1",), spaces=("heisenberg",), sense="in", slow=True,
          quantity="Richardson order log2(|l(h)-l(h/2)| / |l(h/2)-l(h/4)|), worst of the lowest 2 eigenvalues",
          control="x3-face edges dropped (zero flux per field, not conormal): spurious box-edge modes, no convergence")
def heisenberg_richardson(case: Case, control: bool) -> Outcome:
    hs, lams = spectra(case, control, refinements=(8, 16, 32), k=2, control_grid=_dropped_faces)
    d1, d2 = np.abs(lams[0] - lams[1]), np.abs(lams[1] - lams[2])
    orders = np.log2(d1 / d2)
    band = (0.8, 2.5)
    extrap = lams[2] + (lams[2] - lams[1]) / (2.0 ** orders - 1.0)
    return Outcome(worst_in_band(orders, band), band, {"h": hs, "orders": orders, "eigenvalues": lams,
                                                       "richardson_extrapolated": extrap})
