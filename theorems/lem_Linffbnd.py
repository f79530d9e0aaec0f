"""Lemma lem:Linffbnd: for a = (a_1, a_2) in L^inf, a >= 0, the semigroup of C = -bA + B,
(B y) = (-a_1 y_1 + a_2 y_2, a_1 y_1 - a_2 y_2), satisfies ||T^C(t) y^0||_inf <= e^{||a||_inf t} ||y^0||_inf.

T^C(t) is applied by scipy's expm_multiply on the 2n x 2n generator (no positivity built in).
The drawn data include signed y^0; every example also runs the constant datum (1, 1).  Reported:
the largest ratio ||y(t)||_inf / (e^{ct} ||y^0||_inf) and the used fraction of the exponent,
max_t log(||y(t)||/||y^0||) / (ct), which tends to 1 as t -> 0 for a_1 = 0, a_2 = c (the bound is
tight at t = 0+, and far from tight later: ||T^C(t)||_inf stays bounded).  Control: negative rates."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.semilinear.linear_nonauto import PiecewiseConstant, solve_coupled

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import PairSpec, RateSpec, growth_ratios, magnitudes, pairs, rates
from .strategies import DensitySpec, explore

LABEL = "lem:Linffbnd"
TITLE = "L-infinity growth bound e^{||a|| t} for the autonomous switching system"
H = ("a = (a_1, a_2) in L^inf, a >= 0", "y^0 in L^inf x L^inf", "asmp2")
T_END = 2.0


def measure_growth(case: Case, x, pieces: int, negative: bool):
    """Run the switching system with rates drawn per piece (``pieces`` equal pieces of [0, 2]);
    returns (max bound ratio, max exponent fraction); ``negative`` sets a_1 = -c on the first piece."""
    (pa1, pa2, pair, c), g = x, case.graph
    op = assemble(g)
    knots = np.linspace(0.0, T_END, pieces + 1)
    rng = np.random.default_rng([pa1.seed, pa2.seed])
    scale = np.concatenate([[1.0], rng.random(pieces - 1)])  # piece 0 reaches c; the others are drawn below it
    a1 = np.array([RateSpec(pa1.kind, (pa1.seed + 7919 * j) % 2**32).realize(g, c * scale[j]) for j in range(pieces)])
    a2 = np.array([RateSpec(pa2.kind, (pa2.seed + 7919 * j) % 2**32).realize(g, c * scale[j]) for j in range(pieces)])
    if negative:  # a_1 = -c on the whole piece (the control's negative rate)
        a1[0] = -c
    A1 = PiecewiseConstant(knots, a1, nonnegative=not negative)
    A2 = PiecewiseConstant(knots, a2)
    cc = max(A1.sup, A2.sup)
    times = np.concatenate([[0.0], np.geomspace(1e-4, 1.0, 8) * T_END])
    worst = (0.0, -np.inf)
    for y1, y2 in (pair.realize(g), PairSpec("constant", 0, DensitySpec("smooth", 0, (0.5,) * 3, 0.1)).realize(g)):
        Y1, Y2 = solve_coupled(op, A1, A2, y1, y2, times, method="expm_multiply")
        r = growth_ratios(times, Y1, Y2, cc, y1, y2)
        worst = (max(worst[0], r[0]), max(worst[1], r[1]))
    return worst


def strategy():
    return st.tuples(rates(), rates(), pairs(), magnitudes(0.1, 10.0))


@register(LABEL, "bound", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||T^C(t) y^0||_inf <= e^{||a||_inf t} ||y^0||_inf for all t >= 0 (autonomous a >= 0).",
          quantity="max over drawn a, y^0 and records t in [0, 2] of ||y(t)||_inf / (e^{ct} ||y^0||_inf), c = ||a||_inf",
          control="a_1 = -c on every node (negative rates)")
def bound(case: Case, control: bool) -> Outcome:
    expos = []

    def measure(x):
        ratio, expo = measure_growth(case, x, 1, control)
        expos.append(expo)
        return ratio

    # pieces = 1: the autonomous case; a negative a_1 is set on the single piece
    ex = explore(strategy(), measure, examples=4)
    return Outcome(ex.worst, 1.0 + 1e-12, {"max_ratio": ex.worst, "max_exponent_fraction": max(expos),
                                           "exponent_fractions": expos, "worst_example": repr(ex.example), "T": T_END})
