"""Lemma lem:linfconvpos: for y^0 >= 0 with ||y^0||_1 = 1, ||y_1(t)||_1 -> 0 (the moving mass
vanishes), hence ||y_2(t)||_1 -> 1.

Measured at a stated T with a stated tolerance; the decay is algebraic (rmk:noexp), so the
default run (T = 20 max(1, 3/lambda_1), lambda_1 the spectral gap of A_1^1, gains k >= 20,
tolerance 0.05) is complemented by a slow run over the wider class k >= 5 to fifteen times that T
with tolerance 0.01.  Control: a target of mass 0.8 (not a
probability density), which leaves at least 0.2 of the mass moving forever."""

from __future__ import annotations

from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import DT_LONG, long_horizon, long_time_inputs, realize, scaled_target, spectral_gap
from .strategies import explore

LABEL = "lem:linfconvpos"
TITLE = "The moving mass vanishes: ||y_1(t)||_1 -> 0 and ||y_2(t)||_1 -> 1"
H = ("y^0 >= 0 in L^inf, ||y^0||_1 = 1", "y^d a probability density", "r_i admissible (eq. reacp)", "asmp2")


def _check(case: Case, control: bool, T0: float, tol: float, k_lo: float, examples: int) -> Outcome:
    g = case.graph
    T = long_horizon(g, T0)
    dt = DT_LONG * T / T0  # 100 steps at T0 = 20, 1500 at T0 = 300
    rows = []

    def measure(x):
        model, y1, y2 = realize(g, x)
        if control:
            model = scaled_target(model, 0.8)
        tr = solve(model, y1, y2, [0.0, T / 4, T / 2, T], dt)
        moving = [g.integrate(a) for a in tr.y1]
        rows.append({"moving_mass": moving, "stopped_mass_T": g.integrate(tr.y2[-1]), "kind": x[2].kind, "k": [x[2].k1, x[2].k2]})
        return moving[-1]

    ex = explore(long_time_inputs(k_lo), measure, examples=examples)
    return Outcome(ex.worst, tol, {"T": T, "dt": dt, "spectral_gap": spectral_gap(g), "tolerance": tol, "runs": rows,
                                   "worst_example": repr(ex.example)})


@register(LABEL, "limit", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||y_1(T)||_1 <= 0.05 at T = 20 max(1, 3/lambda_1) for gains k in [20, 100] (the limit 0, at a stated time "
                    "and tolerance; lambda_1 the spectral gap of A_1^1).",
          quantity="max over drawn inputs of ||y_1(T)||_1 at T = 20 max(1, 3/lambda_1)",
          control="a target of mass 0.8 (int y^d != int y^0)")
def limit(case: Case, control: bool) -> Outcome:
    return _check(case, control, 20.0, 0.05, 20.0, 3)


@register(LABEL, "limit-long", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=", slow=True,
          statement="||y_1(T)||_1 <= 0.01 at T = 300 max(1, 3/lambda_1) for gains k in [5, 100].",
          quantity="max over drawn inputs of ||y_1(T)||_1 at T = 300 max(1, 3/lambda_1)",
          control="a target of mass 0.8 (int y^d != int y^0)")
def limit_long(case: Case, control: bool) -> Outcome:
    return _check(case, control, 300.0, 0.01, 5.0, 6)
