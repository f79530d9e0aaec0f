"""Eq. reacp: F_i(f)(x) = r_i(f(x) - y^d(x)) with r_i : R -> [0, beta] globally Lipschitz,
supp r_1 = (-inf, 0] and supp r_2 = [0, inf).

Property test of the reaction library on drawn parameters: r is sampled on [-z_max, z_max]
(plus points near 0) and every property of eq. reacp is measured: sup r <= beta, difference
quotients <= the stated Lipschitz constant, r = 0 at 0 and on the other half-line, r > 0 on the
open half-line, r >= 0.  Control: a dead zone (r = 0 on (0, delta)), which breaks the support."""

from __future__ import annotations

from hypothesis import strategies as st

from repro.semilinear.reactions import dead_zone, measure_admissibility

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import reactions
from .strategies import explore, unit_floats

LABEL = "eq:reacp"
TITLE = "The transition functions r_i: bounded, Lipschitz, supported on their half-lines"
H = ("r_i : R -> [0, beta] globally Lipschitz", "supp r_1 = (-inf, 0], supp r_2 = [0, inf)")


@register(LABEL, "admissible", title=TITLE, hypotheses=H, sense="<=",
          statement="The library's r_1 (paper's capped k|z|, smooth variant) are bounded by beta, Lipschitz with the stated "
                    "constant, zero on [0, inf) and positive on (-inf, 0); r_2 symmetrically.",
          quantity="max over drawn r_1, r_2 of the largest measured violation of eq. reacp (relative; 1 = a support violation)",
          control="dead-zone r_i = min(k max(|z| - delta, 0), beta), delta drawn in [0.01, 1]")
def admissible(case: Case, control: bool) -> Outcome:
    worst_props = {}

    def measure(x):
        spec, delta = x
        r1, r2 = spec.realize()
        if control:
            r1, r2 = dead_zone("left", r1.lipschitz, r1.bound, delta), dead_zone("right", r2.lipschitz, r2.bound, delta)
        worst = 0.0
        for r in (r1, r2):
            v = measure_admissibility(r, 20.0).violations(r.bound, r.lipschitz)
            v["lipschitz"] = max(v["lipschitz"] - 1e-9, 0.0)  # difference quotients of a kink carry rounding
            for k, val in v.items():
                worst_props[k] = max(worst_props.get(k, 0.0), val)
            worst = max(worst, max(v.values()))
        return worst

    ex = explore(st.tuples(reactions(0.1, 500.0), unit_floats(0.01, 1.0)), measure, examples=10)
    return Outcome(ex.worst, 0.0, {"violations_by_property": worst_props, "worst_example": repr(ex.example)})
