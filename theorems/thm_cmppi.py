"""Theorem thm:cmppi (comparison principle): for y^0 >= 0 and f, g >= 0 bounded, the solution
of eq. yEq, y_t = -A y - g y + f, satisfies y(t) >= T^C(t) y^0 = e^{-||g||_inf t} T(t) y^0.

Computed exactly on piecewise-constant f, g (uniformization); every example is also run with f = 0
(the tight case).  Reported constant: gamma*, the smallest rate with y(t) >= e^{-gamma t} T(t) y^0
on the records, against ||g||_inf (the theorem's rate).  Control: the comparison with gamma = 0,
i.e. T(t) y^0 itself (gamma < ||g||_inf).  A partly negative y^0 is an erratum entry
(thm-cmppi-y0-sign), not a check: the proof needs T^C(t) y^0 >= 0."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.grid.stepping import exp_step
from repro.semilinear.linear_nonauto import PiecewiseConstant, solve_forced

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import ForcedSpec, forced
from .strategies import densities, explore

LABEL = "thm:cmppi"
TITLE = "Comparison principle: y(t) >= e^{-||g|| t} T(t) y^0"
H = ("y^0 >= 0", "f, g >= 0 with ||f(t)||_inf, ||g(t)||_inf <= C_1", "asmp2")
T_END = 2.0


def comparison(case: Case, spec: ForcedSpec, y0: np.ndarray, times: np.ndarray, method: str = "uniformization"):
    """(y, ||g||_inf) for the drawn g (as a) and f: y_t = -A y - g y + f, y(0) = y^0."""
    g = case.graph
    a, f = spec.realize(g, T_END)
    return solve_forced(assemble(g), a, PiecewiseConstant(f.knots, f.values), y0, times, method=method), a.sup


def free_flow(case: Case, y0: np.ndarray, times: np.ndarray) -> np.ndarray:
    """T(t) y^0 at ``times``."""
    out, y, now = [], y0.copy(), 0.0
    op = assemble(case.graph)
    for t in times:
        y = exp_step(op, y, t - now)
        now = t
        out.append(y)
    return np.array(out)


@register(LABEL, "lower-bound", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="y(t) >= T^C(t) y^0 with C = -A - ||g||_inf I, for t in [0, T].",
          quantity="min over drawn y^0, f (and f = 0), g and records t in [0, 2] of min_x (y - e^{-gamma t} T(t) y^0) / max y^0, "
                   "gamma = ||g||_inf",
          control="gamma = 0 in place of ||g||_inf (comparison with T(t) y^0)")
def lower_bound(case: Case, control: bool) -> Outcome:
    g = case.graph
    times = np.linspace(0.0, T_END, 9)
    gammas = []

    def measure(x):
        spec, dens = x
        y0 = dens.realize(g)
        Ty0 = free_flow(case, y0, times)
        worst = np.inf
        for sp in (spec, ForcedSpec(spec.a, spec.f, spec.pieces, spec.c, True)):
            y, G = comparison(case, sp, y0, times)
            gam = 0.0 if control else G
            worst = min(worst, float(np.min(y - np.exp(-gam * times)[:, None] * Ty0) / y0.max()))
            pos = (Ty0 > 1e-300) & (times[:, None] > 0) & (y > 0)
            ratio = np.where(pos, Ty0, 1.0) / np.where(pos, y, 1.0)
            star = float(np.max(np.where(pos, np.log(np.maximum(ratio, 1.0)) / np.where(times[:, None] > 0, times[:, None], 1.0), 0.0)))
            gammas.append({"gamma_star": star, "norm_g": G, "f_zero": sp.f_zero})
        return worst

    ex = explore(st.tuples(forced(), densities()), measure, examples=5, sense=">=")
    frac = [r["gamma_star"] / r["norm_g"] for r in gammas if r["norm_g"] > 0]
    return Outcome(ex.worst, -1e-12, {"min_margin": ex.worst, "gamma_star_over_norm_g_max": max(frac), "constants": gammas,
                                      "worst_example": repr(ex.example), "T": T_END})
