"""Theorem "L^1-Lyapunov stability" (unlabeled; stable name thm:L1-lyapunov): for y^0 >= 0 of
unit mass, ||y^0 - y^d||_1 <= eps implies ||y(t) - y^d||_1 <= 2 eps for all t >= 0.

With unit mass, int y_1 = D - E for the deficit D = ||(y^d - y_2)_+||_1 and the excess
E = ||(y_2 - y^d)_+||_1, so ||y - y^d||_1 = ||y_1||_1 + D + E = 2 D(t); prop:monprop makes D
non-increasing.  Hence ||y(t) - y^d||_1 <= ||y^0 - y^d||_1: the sharp factor is 1, not 2, and
the distance itself never grows.  The check measures sup_t ||y(t) - y^d||_1 / eps (the
tightness of the factor 2) and reports the largest increase of the distance between records.
Control: r_2 supported on both sides, which drains y_2 below the target (an unstable
equilibrium), started near y^d."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import TwoSided
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import DT, closed_loop_inputs, realize, record_times
from .strategies import explore, unit_floats

LABEL = "thm:L1-lyapunov"
TITLE = "L1-Lyapunov stability: ||y^0 - y^d||_1 <= eps implies ||y(t) - y^d||_1 <= 2 eps"
H = ("y^0 >= 0 in L^inf, int y^0 = 1", "r_i admissible (eq. reacp)", "asmp2")
T_END = 5.0


@register(LABEL, "factor-2", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="For every eps > 0, ||y^0 - y^d||_1 <= eps implies ||y(t) - y^d||_1 <= 2 eps for all t >= 0.",
          quantity="max over drawn starts y^0 = (1 - lam)(0, y^d) + lam y^* (lam in (0, 0.5], near and far) and records "
                   "t in [0, 5] of ||y(t) - y^d||_1 / ||y^0 - y^d||_1",
          control="r_2 = min(k|z|, beta) supported on both sides of 0 (overlapping supports), started near y^d")
def factor_2(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        inputs, lam = x
        model, y1, y2 = realize(g, inputs)
        if control:
            model = ClosedLoop(g, model.yd, model.r1, TwoSided("right", model.r2.lipschitz, model.r2.bound))
        y1, y2 = lam * y1, (1.0 - lam) * model.yd + lam * y2
        eps = model.distance(y1, y2)
        tr = solve(model, y1, y2, record_times(T_END), 2 * DT)
        dist = np.array([model.distance(a, b) for a, b in zip(tr.y1, tr.y2)])
        measure.increase = max(measure.increase, float(np.max(np.diff(dist)) / eps))
        return float(dist.max() / eps)

    measure.increase = -np.inf
    ex = explore(st.tuples(closed_loop_inputs(), unit_floats(1e-3, 0.5)), measure, examples=4)
    return Outcome(ex.worst, 2.0, {"sup_ratio": ex.worst, "sharp_factor_observed": ex.worst,
                                   "largest_increase_between_records_over_eps": measure.increase,
                                   "worst_example": repr(ex.example), "values": ex.values, "T": T_END})
