"""Corollary CorIIhol: T_a^b(t) is positive and conserves mass; for a = b = 1,
||y0||_inf <= 1 implies ||T(t) y0||_inf <= 1 (the maximum principle)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.grid.stepping import ImplicitEuler, exp_step, expm_action

from .cases import Case
from .controls import boundary_nodes, leaky
from .registry import Outcome, register
from .strategies import coefficients, densities, explore

LABEL = "CorIIhol"
TITLE = "T_a^b(t) is positive and mass-conserving; for a = b = 1 it is an L^inf contraction"
H = ("a, b in L^inf, a, b >= c > 0", "y0 >= 0 with integral 1", "asmp1")


def _times(op) -> list[float]:
    return [1.0 / op.rate, 10.0 / op.rate, 100.0 / op.rate]


@register(LABEL, "positivity", title=TITLE, hypotheses=H, assumptions=("asmp1",), sense=">=",
          statement="y0 >= 0 implies T(t) y0 >= 0, for the package's exact exponential and implicit Euler steps.",
          quantity="min over t, steppers of min_i y_i(t) / max y0",
          control="explicit Euler with dt = 3 / max A_ii (not an M-matrix step)")
def positivity(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, y0s = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        y0 = y0s.realize(g)
        if control:
            dt, y = 3.0 / op.rate, y0.copy()
            worst = 0.0
            for _ in range(5):
                y = y - dt * (op.matrix @ y)
                worst = min(worst, y.min())
            return worst / y0.max()
        ie = ImplicitEuler(op, dt=10.0 / op.rate)
        ys = [exp_step(op, y0, t) for t in _times(op)] + [ie.advance(y0, 10 * ie.dt)]
        return min(min(y.min() for y in ys), 0.0) / y0.max()

    ex = explore(st.tuples(coefficients(), coefficients(), densities()), measure, examples=10, sense=">=")
    return Outcome(ex.worst, -1e-12, {"worst_example": repr(ex.example)})


@register(LABEL, "mass", title=TITLE, hypotheses=H, assumptions=("asmp1",), sense="<=",
          statement="sum_i w_i (T(t) y0)_i = sum_i w_i y0_i: exact exponential step to rounding, implicit Euler to the CG tolerance 1e-14.",
          quantity="max relative mass drift over t and steppers",
          control="Dirichlet-like leak on the boundary nodes (rate = max A_ii / 10)")
def mass(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, y0s = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        y0 = y0s.realize(g)
        m0 = g.integrate(y0)
        if control:
            A = leaky(op.matrix, boundary_nodes(op), op.rate / 10)
            with np.errstate(under="ignore"):
                minus_a = (-A).tocsr()
                ys = [expm_action(minus_a, y0, t) for t in _times(op)]
        else:
            ie = ImplicitEuler(op, dt=10.0 / op.rate)
            ys = [exp_step(op, y0, t) for t in _times(op)] + [ie.advance(y0, 10 * ie.dt)]
        return max(abs(g.integrate(y) - m0) / m0 for y in ys)

    ex = explore(st.tuples(coefficients(), coefficients(), densities()), measure, examples=10)
    return Outcome(ex.worst, 1e-12, {"worst_example": repr(ex.example)})


@register(LABEL, "linf", title=TITLE, hypotheses=("a = b = 1",) + H[1:], assumptions=("asmp1",), sense="<=",
          statement="For a = b = 1: ||T(t) y0||_inf <= ||y0||_inf for all t (the maximum principle).",
          quantity="max_t ||T(t) y0||_inf / ||y0||_inf",
          control="a = 1/f != 1 for a bump target f (b = 1/a), y0 constant: the hypothesis a = b = 1 is needed")
def linf(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        y0s, fs = x
        if control:
            f = fs.realize(g)
            op = assemble(g, 1.0 / f, f)
            y0 = np.full(g.n, 1.0 / g.total_volume)
        else:
            op = assemble(g)
            y0 = y0s.realize(g)
        ys = [exp_step(op, y0, t) for t in _times(op) + [1000.0 / op.rate]]
        return max(np.abs(y).max() for y in ys) / np.abs(y0).max()

    bumps = st.builds(lambda s: s, densities().filter(lambda d: d.kind == "smooth"))
    ex = explore(st.tuples(densities(), bumps), measure, examples=10)
    return Outcome(ex.worst, 1.0 + 1e-12, {"worst_example": repr(ex.example)})
