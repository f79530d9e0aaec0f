"""Lemma lem:linfconvpos: for y^0 >= 0 with ||y^0||_1 = 1, ||y_1(t)||_1 -> 0 (the moving mass
vanishes), hence ||y_2(t)||_1 -> 1.

Measured at a stated T with a stated tolerance; the decay is algebraic (rmk:noexp), so the
default run (T = 20 max(1, 3/lambda_1), lambda_1 the spectral gap of A_1^1, gains k >= 20,
tolerance 0.05) is complemented by a slow run over the wider class k >= 5 to fifteen times that T
with tolerance 0.01.  A drawn run still above the tolerance at T goes on in doublings up to 8 T
(``semilinear_inputs.long_time_check``): a limit is a statement about late times, and a slow input
(almost all of the mass stopped in a corner, far from y^d) needs more time, not a looser bound.  Control: a target of mass 0.8 (not a
probability density), which leaves at least 0.2 of the mass moving forever."""

from __future__ import annotations

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import long_time_check

LABEL = "lem:linfconvpos"
TITLE = "The moving mass vanishes: ||y_1(t)||_1 -> 0 and ||y_2(t)||_1 -> 1"
H = ("y^0 >= 0 in L^inf, ||y^0||_1 = 1", "y^d a probability density", "r_i admissible (eq. reacp)", "asmp2")


def _check(case: Case, control: bool, T0: float, tol: float, k_lo: float, examples: int) -> Outcome:
    g = case.graph

    def measure(model, tr, r):
        moving = [g.integrate(a) for a in tr.y1]
        return moving[-1], {"moving_mass": moving, "stopped_mass_T": g.integrate(tr.y2[-1]), "kind": r.kind, "k": [r.k1, r.k2]}

    return long_time_check(g, control, T0, tol, k_lo, examples, lambda T: [0.0, T / 4, T / 2, T], measure)


@register(LABEL, "limit", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||y_1(T)||_1 <= 0.05 by T = 20 max(1, 3/lambda_1), or by one of its doublings up to 8 times that, for "
                    "gains k in [20, 100] (the limit 0, at a stated time and tolerance; lambda_1 the spectral gap of A_1^1).",
          quantity="max over drawn inputs of ||y_1(T)||_1 at the end of the run (T = 20 max(1, 3/lambda_1), doubled while "
                   "above 0.05, up to 8 times)",
          control="a target of mass 0.8 (int y^d != int y^0)")
def limit(case: Case, control: bool) -> Outcome:
    return _check(case, control, 20.0, 0.05, 20.0, 3)


@register(LABEL, "limit-long", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=", slow=True,
          statement="||y_1(T)||_1 <= 0.01 by T = 300 max(1, 3/lambda_1), or by one of its doublings up to 8 times that, for "
                    "gains k in [5, 100].",
          quantity="max over drawn inputs of ||y_1(T)||_1 at the end of the run (T = 300 max(1, 3/lambda_1), doubled while "
                   "above 0.01, up to 8 times)",
          control="a target of mass 0.8 (int y^d != int y^0)")
def limit_long(case: Case, control: bool) -> Outcome:
    return _check(case, control, 300.0, 0.01, 5.0, 6)
