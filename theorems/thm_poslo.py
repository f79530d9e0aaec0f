"""Theorem thm:poslo (positive lower bound): for y^0 >= 0 and f, g >= 0 with
||f(t)||_inf, ||g(t)||_inf <= C_1, there are tau, eps, delta > 0, independent of y^0 and T, with
y(t) >= eps ||y^0||_1 for t in [tau, tau + delta] (the paper writes "t >= [tau, tau + delta]").

Constants from the proof, on the grid: k(t) = min_{x,y} p_t(x, y), the minimum of the heat
kernel of A_1^1 (the thm:origbnd constant; nondecreasing in t); tau = the first time on a
doubling grid t = 2^j / max A_ii with k(tau) >= 1/(2|Omega|); delta = tau; eps = k(tau) e^{-C_1 (tau + delta)}.
The check measures min_{t in [tau, tau+delta]} min_x y(t) / (eps ||y^0||_1) over drawn data
(each also with f = 0).  Control: the same constants on a grid cut into two components."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.linalg as sla
from hypothesis import strategies as st

from repro.grid.graph import WeightedGraph
from repro.grid.operator import assemble
from repro.semilinear.linear_nonauto import PiecewiseConstant, solve_forced

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import ForcedSpec, cut_graph, forced
from .strategies import densities, explore

LABEL = "thm:poslo"
TITLE = "Positive lower bound y >= eps ||y^0||_1 on [tau, tau + delta]"
H = ("y^0 >= 0", "f, g >= 0 with ||f(t)||_inf, ||g(t)||_inf <= C_1", "asmp2 (through thm:origbnd)")


@lru_cache(maxsize=8)
def _pencil(graph: WeightedGraph) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of A_1^1 from the dense symmetric pencil (L, W): A = phi diag(lam) phi^T W."""
    op = assemble(graph)
    lam, phi = sla.eigh(op.L.toarray(), np.diag(graph.w))
    return np.maximum(lam, 0.0), phi


def kernel_minimum(graph: WeightedGraph, t: float) -> float:
    """k(t) = min_{x,y} p_t(x, y), p_t(x, y) = (exp(-t A) delta_y / w_y)(x), for A = A_1^1."""
    lam, phi = _pencil(graph)
    with np.errstate(under="ignore"):
        return float(((phi * np.exp(-t * lam)) @ phi.T).min())


@lru_cache(maxsize=8)
def first_time(graph: WeightedGraph) -> tuple[float, float]:
    """(tau, k(tau)): the first t = 2^j / max A_ii with k(t) >= 1/(2 |Omega|) (k is nondecreasing)."""
    t = 1.0 / assemble(graph).rate
    for _ in range(40):
        k = kernel_minimum(graph, t)
        if k >= 0.5 / graph.total_volume:
            return t, k
        t *= 2.0
    return float("inf"), 0.0


def constants(tau: float, k_tau: float, C1: float) -> dict:
    """tau, delta = tau and eps = k(tau) e^{-C_1 (tau + delta)} of thm:poslo for the bound C_1."""
    return {"tau": tau, "delta": tau, "k_tau": k_tau, "C1": C1, "eps": k_tau * float(np.exp(-2.0 * C1 * tau))}


@register(LABEL, "lower-bound", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="y(t) >= eps ||y^0||_1 for t in [tau, tau + delta], with tau, delta, eps from the heat-kernel minimum.",
          quantity="min over drawn y^0, f (and f = 0), g and t in [tau, tau + delta] of min_x y(t) / (eps ||y^0||_1)",
          control="the same tau, delta, eps on the grid cut into two components (no connectivity)")
def lower_bound(case: Case, control: bool) -> Outcome:
    g0 = case.graph
    g = cut_graph(g0) if control else g0
    op = assemble(g)
    tau, k_tau = first_time(g0)
    found = []

    def measure(x):
        spec, dens = x
        cst = constants(tau, k_tau, spec.c)
        y0 = dens.realize(g)
        T = 2.0 * cst["tau"]
        times = np.linspace(cst["tau"], T, 5)
        worst = np.inf
        for sp in (spec, ForcedSpec(spec.a, spec.f, spec.pieces, spec.c, True)):
            a, f = sp.realize(g, T)
            y = solve_forced(op, a, PiecewiseConstant(f.knots, f.values), y0, np.concatenate([[0.0], times]))[1:]
            worst = min(worst, float(y.min() / (cst["eps"] * g.integrate(y0))))
        found.append({**cst, "min_ratio": worst})
        return worst

    ex = explore(st.tuples(forced(), densities()), measure, examples=5, sense=">=")
    return Outcome(ex.worst, 1.0, {"constants": found, "worst_example": repr(ex.example)})
