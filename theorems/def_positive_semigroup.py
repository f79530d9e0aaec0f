"""Definition (positive semigroup, Section II): u >= 0 implies T(t) u >= 0.

For a matrix generator -A this holds iff -A is Metzler (off-diagonal entries >= 0)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps
from hypothesis import strategies as st

from repro.grid.operator import assemble

from .cases import Case
from .controls import negative_couplings
from .registry import Outcome, register
from .strategies import coefficients, explore


@register("def:positive-semigroup", "metzler", title="-A_a^b is Metzler, so exp(-tA) >= 0 entrywise",
          statement="Every off-diagonal entry of -A_a^b is >= 0 (the graph generator of a positive semigroup).",
          hypotheses=("c_ij >= 0", "a, b > 0"), assumptions=(), sense=">=",
          quantity="min off-diagonal entry of -A_a^b divided by max |A_ij|",
          control="negative two-step couplings (gamma = 0.1)")
def metzler(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        A = (negative_couplings(op, 0.1) if control else op).matrix
        off = -(A - sps.diags(A.diagonal())).tocoo()
        return float(min(off.data.min(), 0.0) / np.abs(A.data).max())

    ex = explore(st.tuples(coefficients(), coefficients()), measure, examples=10, sense=">=")
    return Outcome(ex.worst, 0.0, {"worst_example": repr(ex.example)})
