"""Proposition prop:monprop (partial monotonicity): for all t >= s >= 0, pointwise,
(y^d - y_2(t))_+ <= (y^d - y_2(s))_+  (eq. moneq1)  and  (y^d - y_2(t))_- >= (y^d - y_2(s))_-
(eq. moneq2), i.e. the deficit and the excess of y_2 never grow.

On the grid the per-node reaction moves y_2 monotonically towards y^d and never across it, so
both hold to rounding over every pair of records t >= s.  Controls: an r_2 supported on both
sides (it also drains nodes below target, so the deficit grows); explicit Euler at k = 500
(it overshoots y^d, so an excess appears where there was none)."""

from __future__ import annotations

from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import TwoSided
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import (DT, ReactionSpec, SplitSpec, TargetSpec, closed_loop_inputs, euler_dt, realize,
                                record_times, with_gain, wrong_way)
from .strategies import DensitySpec, explore

#: the two-sided control's counterexample: almost every agent stopped (y_1 = 0.02 y), so where
#: y_2 < y^d the drain r_2 y_2 beats the supply r_1 y_1 and the deficit grows
DRAINED = (TargetSpec(1, 2, 0.3), SplitSpec(DensitySpec("smooth", 0, (0.5, 0.5, 0.5), 0.4), "constant", 0.98, 0),
           ReactionSpec("linear", 50.0, 50.0, 10.0, 10.0))

LABEL = "prop:monprop"
TITLE = "Partial monotonicity: the deficit (y^d - y_2)_+ and the excess (y_2 - y^d)_+ never grow"
H = ("y^0 in L^inf, y^0 >= 0", "r_i >= 0 bounded Lipschitz with supp r_1 = (-inf, 0], supp r_2 = [0, inf)", "asmp2")
T_END = 2.0


def _run(case: Case, x, broken: str | None):
    model, y1, y2 = realize(case.graph, x)
    if broken == "two-sided":
        model = ClosedLoop(model.graph, model.yd, model.r1, TwoSided("right", model.r2.lipschitz, model.r2.bound))
    if broken == "euler":
        model = with_gain(model, 500.0)
        return model, solve(model, y1, y2, record_times(T_END), euler_dt(model), scheme="euler")
    return model, solve(model, y1, y2, record_times(T_END), DT)


@register(LABEL, "moneq1", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="(y^d - y_2(t))_+ <= (y^d - y_2(s))_+ pointwise for all t >= s >= 0 (eq. moneq1).",
          quantity="max over drawn inputs, nodes and record pairs t >= s of [(y^d - y_2(t))_+ - (y^d - y_2(s))_+] / max y^d",
          control="r_2 = min(k|z|, beta) supported on both sides of 0")
def moneq1(case: Case, control: bool) -> Outcome:
    def measure(x):
        model, tr = _run(case, x, "two-sided" if control else None)
        return wrong_way(model.deficit(tr.y2)) / model.yd.max()

    ex = explore(closed_loop_inputs(5.0, 500.0), measure, examples=4, explicit=(DRAINED,) if control else ())
    return Outcome(ex.worst, 1e-12, {"worst_example": repr(ex.example), "values": ex.values, "T": T_END})


@register(LABEL, "moneq2", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="(y^d - y_2(t))_- >= (y^d - y_2(s))_- pointwise for all t >= s >= 0 (eq. moneq2): the excess never grows.",
          quantity="max over drawn inputs, nodes and record pairs t >= s of [(y_2(t) - y^d)_+ - (y_2(s) - y^d)_+] / max y^d",
          control="explicit Euler at k = 500 (step 0.5 / max A_ii): overshoot across y^d")
def moneq2(case: Case, control: bool) -> Outcome:
    def measure(x):
        model, tr = _run(case, x, "euler" if control else None)
        return wrong_way(model.excess(tr.y2)) / model.yd.max()

    ex = explore(closed_loop_inputs(5.0, 500.0), measure, examples=4)
    return Outcome(ex.worst, 1e-12, {"worst_example": repr(ex.example), "values": ex.values, "T": T_END})
