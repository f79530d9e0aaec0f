"""Proposition prop:posytwo: for y^0 >= 0 with ||y^0||_1 = 1,
lim_{t -> inf} ||(y_2(t) - y^d)_+||_inf = 0.

Where y_2 exceeds y^d only r_2 acts and the excess z = y_2 - y^d solves z' = -r_2(z)(y^d + z)
at each node, whatever y_1 does.  For r_2 = min(k z, beta) this gives z(t) <= 1/(k t) (the
decay is algebraic where y^d = 0); for the smooth r_2 ~ k z^2, z(t) <= (2 k t)^{-1/2}.
The check measures the excess at T = 20 relative to max y^d, with a stated tolerance, and its
monotone decrease.  Control: a dead-zone r_2 (support [delta, inf)), which stops the excess at
delta = 0.2 max y^d."""

from __future__ import annotations

from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import dead_zone
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import closed_loop_inputs, realize, record_times, wrong_way
from .strategies import explore

LABEL = "prop:posytwo"
TITLE = "The excess of stopped agents over the target vanishes: ||(y_2 - y^d)_+||_inf -> 0"
H = ("y^0 >= 0 in L^inf, ||y^0||_1 = 1", "r_2 > 0 on (0, inf), continuous; r_i admissible", "asmp2")
T_END = 20.0
TOL = 0.02
#: the excess evolves by the exact per-node reaction alone, so a coarse splitting step suffices
DT_LONG = 0.5


@register(LABEL, "limit", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||(y_2(t) - y^d)_+||_inf -> 0 as t -> inf; measured at T = 20 against tolerance 0.02 max y^d.",
          quantity="max over drawn inputs of ||(y_2(T) - y^d)_+||_inf / max y^d at T = 20",
          control="dead-zone r_2 = min(k max(z - delta, 0), beta), delta = 0.2 max y^d")
def limit(case: Case, control: bool) -> Outcome:
    g = case.graph
    rows = []

    def measure(x):
        model, y1, y2 = realize(g, x)
        if control:
            r2 = dead_zone("right", model.r2.lipschitz, model.r2.bound, 0.2 * model.yd.max())
            model = ClosedLoop(g, model.yd, model.r1, r2)
        tr = solve(model, y1, y2, record_times(T_END), DT_LONG)
        E = model.excess(tr.y2)
        sup = E.max(axis=1)
        rows.append({"excess_0": float(sup[0] / model.yd.max()), "excess_T": float(sup[-1] / model.yd.max()),
                     "monotone_violation": wrong_way(E) / model.yd.max(), "r2": model.r2.describe()})
        return float(sup[-1] / model.yd.max())

    ex = explore(closed_loop_inputs(), measure, examples=5)
    return Outcome(ex.worst, TOL, {"T": T_END, "runs": rows, "worst_example": repr(ex.example),
                                   "max_monotone_violation": max(r["monotone_violation"] for r in rows)})
