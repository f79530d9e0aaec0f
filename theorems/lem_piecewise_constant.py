"""Lemma "piecewise-constant coefficients" (unlabeled; stable name lem:piecewise-constant):
for a_1, a_2 >= 0, piecewise constant in time with ||a_i(t)||_inf <= c, the solution of
eq. vareq1 obeys ||y(t)||_inf <= e^{ct} ||y^0||_inf (eq. linfgro).

The solution is the product of the exact semigroups T^{C_j} of the pieces (applied by
expm_multiply, no positivity built in), over 2-8 pieces of [0, 2] with drawn rate fields.
Control: a_1 = -c on the first piece."""

from __future__ import annotations

from hypothesis import strategies as st

from .cases import Case
from .lem_Linffbnd import measure_growth, strategy
from .registry import Outcome, register
from .semilinear_inputs import growth_bound

LABEL = "lem:piecewise-constant"
TITLE = "L-infinity growth bound e^{ct} for piecewise-constant-in-time rates"
H = ("a_1, a_2 >= 0, piecewise constant in time, ||a_i(t)||_inf <= c", "y^0 in L^inf x L^inf", "asmp2")


@register(LABEL, "bound", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||y(t)||_inf <= e^{ct} ||y^0||_inf for t in [0, T] (eq. linfgro).",
          quantity="max over drawn rates, pieces, y^0 and records t in [0, 2] of ||y(t)||_inf / (e^{ct} ||y^0||_inf)",
          control="a_1 = -c on the first piece (a negative rate)")
def bound(case: Case, control: bool) -> Outcome:
    def measure(x):
        inputs, pieces = x
        ratio, expo = measure_growth(case, inputs, pieces, control)
        return ratio, [expo]

    return growth_bound(st.tuples(strategy(), st.integers(2, 8)), measure, examples=4)
