"""Problem prb:dissppde: the feedback K_i(y) = F_i(y_2) makes (0, y^d) an equilibrium of the
closed loop (its global asymptotic stability is checked by thm:L1-GAS; the bound
F_i(y_2) in [0, beta] by eq:reacp).

Measured: the drift of the solver started exactly at (0, y^d) over [0, 2].  Control: an r_2 whose support spills over 0
(r_2(0) = k delta > 0), for which y^d is not an equilibrium."""

from __future__ import annotations

import numpy as np

from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import ShiftedLinear
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import DT_LONG, closed_loop_inputs, realize
from .strategies import explore

LABEL = "prb:dissppde"
TITLE = "(0, y^d) is an equilibrium of the closed loop with the feedback K_i(y) = F_i(y_2)"
H = ("y^d in L^inf a probability density", "r_i admissible (eq. reacp)", "asmp2")


@register(LABEL, "equilibrium", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="Started at (0, y^d), the closed loop with K_i(y) = F_i(y_2) stays there.",
          quantity="max over drawn targets and r_i of sup_t ||y(t) - (0, y^d)||_inf / max y^d over [0, 2]",
          control="r_2 = min(k max(z + delta, 0), beta), delta = 0.05 max y^d (support spills over 0)")
def equilibrium(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        model, _, _ = realize(g, x)
        if control:
            model = ClosedLoop(g, model.yd, model.r1, ShiftedLinear("right", model.r2.lipschitz, model.r2.bound,
                                                                   -0.05 * model.yd.max()))
        y1, y2 = model.equilibrium
        tr = solve(model, y1, y2, np.linspace(0.0, 2.0, 5), DT_LONG)
        return float(max(np.abs(tr.y1).max(), np.abs(tr.y2 - model.yd).max()) / model.yd.max())

    ex = explore(closed_loop_inputs(), measure, examples=3)
    return Outcome(ex.worst, 1e-14, {"values": ex.values, "worst_example": repr(ex.example)})
