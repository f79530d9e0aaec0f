"""Lemma lem:possolvar: for a in L^inf, a >= 0, the semigroup of C = -A - a satisfies
||T^C(t) y^0||_inf <= ||y^0||_inf.

Applied by scipy's expm_multiply (no positivity or maximum principle built in), on signed and
nonnegative data.  Reported: the largest ratio (1 is reached by a = 0 on a constant datum).
Control: a = -c on a drawn set (a negative rate)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.semilinear.linear_nonauto import PiecewiseConstant, solve_forced

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import magnitudes, pairs, rates
from .strategies import explore

LABEL = "lem:possolvar"
TITLE = "The semigroup of -A - a (a >= 0) is an L-infinity contraction"
H = ("a in L^inf, a >= 0", "y^0 in L^inf", "asmp2")
T_END = 2.0


@register(LABEL, "contraction", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||exp(t(-A - a)) y^0||_inf <= ||y^0||_inf for all t >= 0.",
          quantity="max over drawn a, y^0 (signed or not) and records t in [0, 2] of ||y(t)||_inf / ||y^0||_inf",
          control="a replaced by a - 2c on a drawn node set (negative there)")
def contraction(case: Case, control: bool) -> Outcome:
    g = case.graph
    op = assemble(g)
    times = np.concatenate([[0.0], np.geomspace(1e-4, 1.0, 8) * T_END])

    def measure(x):
        pa, pair, c = x
        a = pa.realize(g, c)
        if control:
            a = a - 2.0 * c * (np.random.default_rng(pa.seed).random(g.n) < 0.5)
        y0 = pair.realize(g)[0]
        knots = np.array([0.0, T_END])
        Y = solve_forced(op, PiecewiseConstant(knots, a[None, :], nonnegative=not control),
                         PiecewiseConstant(knots, np.zeros((1, g.n))), y0, times, method="expm_multiply")
        return float(np.abs(Y).max() / np.abs(y0).max())

    ex = explore(st.tuples(rates(), pairs(), magnitudes(0.1, 10.0)), measure, examples=6)
    return Outcome(ex.worst, 1.0 + 1e-12, {"max_ratio": ex.worst, "worst_example": repr(ex.example), "T": T_END})
