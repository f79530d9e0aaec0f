"""Definition "local mild solution" (unlabeled; stable name def:local-mild-solution): y solves
eq. clpPDEdsicon mildly if

    y_1(t) = T(t) y_1^0 + int_0^t T(t - s) (-F_1(y_2) y_1 + F_2(y_2) y_2)(s) ds,
    y_2(t) = y_2^0 + int_0^t (F_1(y_2) y_1 - F_2(y_2) y_2)(s) ds.

The check inserts the solver's trajectory (Strang, step dt) into both integral equations at
t = T, evaluating the integrals by the trapezoidal rule on the step grid and T(t - s) exactly
(uniformization).  The residual, relative to ||y(T)||_2, must vanish at the order of scheme and
quadrature: measured is its fitted order over dt = T/4 ... T/32 (band [1.7, 2.3], finest residual
reported).  Control: a time-rescaled trajectory (the solution for 1.2 A) inserted in the equations
for A."""

from __future__ import annotations

import numpy as np

from repro.grid.norms import l2
from repro.grid.operator import GeneratorA
from repro.grid.stepping import exp_step
from repro.numerics import loglog_slope
from repro.semilinear.model import ClosedLoop
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import closed_loop_inputs, realize
from .strategies import explore

LABEL = "def:local-mild-solution"
TITLE = "The computed solution is a mild solution (both integral equations hold)"
H = ("y^0 in L^inf, y^0 >= 0", "r_i admissible (eq. reacp)", "asmp2")


def mild_residual(model: ClosedLoop, op: GeneratorA, tr) -> float:
    """Relative residual of the two integral equations at the last record, trapezoidal rule."""
    t, Y1, Y2 = tr.t, tr.y1, tr.y2
    T = t[-1]
    w = np.full(t.size, t[1] - t[0])
    w[0] = w[-1] = 0.5 * (t[1] - t[0])
    q = np.array([model.F1(b) * a - model.F2(b) * b for a, b in zip(Y1, Y2)])
    r1 = exp_step(op, Y1[0], T) - sum(wk * exp_step(op, qk, T - tk) for wk, qk, tk in zip(w, q, t)) - Y1[-1]
    r2 = Y2[0] + np.tensordot(w, q, axes=1) - Y2[-1]
    return (l2(model.graph, r1) + l2(model.graph, r2)) / (l2(model.graph, Y1[-1]) + l2(model.graph, Y2[-1]))


@register(LABEL, "duhamel", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="in",
          statement="The solver's y satisfies the mild (Duhamel) form of eq. clpPDEdsicon; the residual vanishes at order 2 in dt.",
          quantity="fitted order of the relative mild residual at T = 4 / max A_ii over dt = T/4, T/8, T/16, T/32 "
                   "(inputs satisfying the equations to rounding at every dt are reported, not fitted)",
          control="the trajectory of the closed loop with 1.2 A (time-rescaled diffusion) inserted in the equations for A")
def duhamel(case: Case, control: bool) -> Outcome:
    g = case.graph
    rows = []

    def measure(x):
        model, y1, y2 = realize(g, x)
        op = model.operator
        run_model = model
        if control:
            run_model = ClosedLoop(g.with_conductances(1.2 * g.C), model.yd, model.r1, model.r2)
        T = 4.0 / op.rate
        res, dts = [], []
        for N in (4, 8, 16, 32):
            tr = solve(run_model, y1, y2, np.linspace(0.0, T, N + 1), T / N)
            res.append(mild_residual(model, op, tr))
            dts.append(T / N)
        if res[0] <= 1e-12:  # the trajectory satisfies the equations to rounding at every dt
            rows.append({"residuals": res, "dt": dts, "order": None, "resolved_to_rounding": True})
            return 0.0
        order = loglog_slope(dts, res)
        rows.append({"residuals": res, "dt": dts, "order": order, "resolved_to_rounding": False})
        return abs(order - 2.0)

    ex = explore(closed_loop_inputs(5.0, 50.0), measure, examples=3)
    informative = [r for r in rows if r["order"] is not None]
    worst = max(informative, key=lambda r: abs(r["order"] - 2.0)) if informative else {"order": float("nan")}
    return Outcome(worst["order"], (1.7, 2.3), {"runs": rows, "finest_residual_max": max(r["residuals"][-1] for r in rows),
                                               "worst_example": repr(ex.example)})
