"""Lemma lem:postimvar: for bounded a, f >= 0, the solution of
e = -int_0^t T(t-s)(a e)(s) ds + int_0^t T(t-s) f(s) ds (i.e. e_t = -A e - a e + f, e(0) = 0)
is non-negative.

a and f are piecewise constant in time with drawn fields; the solution is applied by scipy's
expm_multiply on the generator [[-A - a, f], [0, 0]] (no positivity built in).
Control: f partly negative."""

from __future__ import annotations

import numpy as np

from repro.grid.operator import assemble
from repro.semilinear.linear_nonauto import PiecewiseConstant, solve_forced

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import forced
from .strategies import explore

LABEL = "lem:postimvar"
TITLE = "Positivity of the variation-of-constants solution with a source f >= 0"
H = ("a, f >= 0 with ||a(t)||_inf, ||f(t)||_inf <= C", "asmp2")
T_END = 2.0


@register(LABEL, "positive", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="e(t) >= 0 for t in [0, T] when a, f >= 0 and e(0) = 0.",
          quantity="min over drawn a, f and records t in [0, 2] of min_x e(x, t) / max |e|",
          control="f replaced by f - c/2 (partly negative)")
def positive(case: Case, control: bool) -> Outcome:
    g = case.graph
    op = assemble(g)
    times = np.linspace(0.0, T_END, 17)

    def measure(spec):
        spec = spec if not spec.f_zero else type(spec)(spec.a, spec.f, spec.pieces, spec.c, False)
        a, f = spec.realize(g, T_END)
        if control:
            f = PiecewiseConstant(f.knots, f.values - 0.5 * spec.c, nonnegative=False)
        E = solve_forced(op, a, f, np.zeros(g.n), times, method="expm_multiply")
        return float(min(E.min(), 0.0) / max(np.abs(E).max(), 1e-300))

    ex = explore(forced(), measure, examples=6, sense=">=")
    return Outcome(ex.worst, -1e-12, {"min_ratio": ex.worst, "worst_example": repr(ex.example), "T": T_END})
