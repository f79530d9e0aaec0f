"""Theorem thm:solpo: for y^0 >= 0 in L^inf the global mild solution of eq. vecpde is
non-negative and ||y(t)||_1 = ||y^0||_1 for all t >= 0.

On the grid: the Strang splitting keeps both exactly (uniformization for y_1, the exact
per-node reaction moves mass between y_1 and y_2 at each node).  Controls: explicit Euler at
the paper's k = 500 overshoots y^d and drives densities negative; a Dirichlet-like leak on the
boundary loses mass."""

from __future__ import annotations

from repro.semilinear.model import ClosedLoop
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import DT, LeakyOperator, closed_loop_inputs, euler_dt, realize, record_times, with_gain
from .strategies import explore

LABEL = "thm:solpo"
TITLE = "Positivity and conservation of mass for the closed loop"
H = ("y^0 in L^inf, y^0 >= 0", "r_i bounded, Lipschitz, supp r_1 = (-inf, 0], supp r_2 = [0, inf)", "asmp2")
T_END = 2.0


def _outcome(ex, bound: float) -> Outcome:
    """The worst drawn figure against ``bound``, with every figure and the run's T and step."""
    return Outcome(ex.worst, bound, {"worst_example": repr(ex.example), "values": ex.values, "T": T_END, "dt": DT})


@register(LABEL, "positivity", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="y_1(t), y_2(t) >= 0 for all t >= 0 when y^0 >= 0.",
          quantity="min over drawn inputs, records t in [0, 2] and nodes of min(y_1, y_2) / max y^0",
          control="explicit Euler at k = 500 (step 0.5 / max A_ii): the reaction overshoots y^d")
def positivity(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        model, y1, y2 = realize(g, x)
        if control:
            model = with_gain(model, 500.0)
            tr = solve(model, y1, y2, record_times(T_END), euler_dt(model), scheme="euler")
        else:
            tr = solve(model, y1, y2, record_times(T_END), DT)
        return min(tr.y1.min(), tr.y2.min()) / max(y1.max(), y2.max())

    return _outcome(explore(closed_loop_inputs(5.0, 500.0), measure, examples=4, sense=">="), 0.0)


@register(LABEL, "mass", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||y(t)||_1 = ||y^0||_1 for all t >= 0.",
          quantity="max over drawn inputs and records t in [0, 2] of |int(y_1 + y_2)(t) - 1|",
          control="a Dirichlet-like leak (rate 10 max A_ii) on the boundary nodes")
def mass(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        model, y1, y2 = realize(g, x)
        if control:
            model = ClosedLoop(g, model.yd, model.r1, model.r2, LeakyOperator(model.operator, 10.0 * model.operator.rate))
        tr = solve(model, y1, y2, record_times(T_END), DT)
        return max(abs(model.mass(a, b) - 1.0) for a, b in zip(tr.y1, tr.y2))

    return _outcome(explore(closed_loop_inputs(), measure, examples=4), 1e-12)
