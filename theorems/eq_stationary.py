"""Stationarity of the target under the feedback laws of Section III.

* eq. (Mainsys1hol2): u_i = X_i f / f, v_i = 1 gives sum X_i^2 y - div(sum (X_i f/f) X_i y),
  and y = f is stationary.
* eq. (diffgena): u_i = 0, v_i = 1/f (Stratonovich) gives div(a grad_H(a .)) with a = 1/f, and f
  is stationary; so are the three graph pairs b = a, 1, 1/a: A_a^b (1/a) = 0.
Symbolic for generic positive f on the boxes, and on every grid."""

from __future__ import annotations

import sympy as sp

from repro.feedback import LAWS, pair
from repro.grid.operator import assemble
from repro.lie import apply_field, forward_operator

from .cases import BOXES, Case
from .registry import Outcome, register
from .strategies import densities, explore


def _fields(case: Case, control: bool):
    space = case.space
    fields = list(space.symbolic_fields())[:2]
    if control:  # not divergence-free: breaks skew-adjointness
        fields[0] = sp.Matrix([space.coords[0]] + [0] * (len(space.coords) - 1))
    return fields, space.coords


forward = forward_operator


@register("eq:Mainsys1hol2", "stationary-symbolic", title="f is stationary under u_i = X_i f / f, v_i = 1",
          statement="L* f = 0 for L = sum X_i^2 + (X_i f / f) X_i and every positive smooth f: eq. (Mainsys1hol2).",
          hypotheses=("X_i skew-adjoint", "f >= c > 0"), assumptions=(), spaces=BOXES, sense="<=",
          quantity="1 if the symbolic residual is nonzero, else 0",
          control="a field that is not divergence-free (x1 d/dx1 in place of X_1)")
def drift_symbolic(case: Case, control: bool) -> Outcome:
    fields, coords = _fields(case, control)
    f = sp.exp(sp.Function("g")(*coords))  # generic positive f
    us = [apply_field(X, f, coords) / f for X in fields]
    res = sp.simplify(forward(fields, coords, f, sp.Integer(1), us))
    return Outcome(0.0 if res == 0 else 1.0, 0.0, {"residual": str(res)[:300]})


@register("eq:diffgena", "stationary-symbolic", title="f is stationary under u_i = 0, v_i = 1/f (Stratonovich)",
          statement="sum_i X_i((1/f) X_i((1/f) f)) = 0: the forward operator div(a grad_H(a .)) of the law "
                    "u_i = 0, v_i = 1/f annihilates f; the Ito reading sum_i X_i^2 (f / f^2) does not.",
          hypotheses=("X_i skew-adjoint", "f >= c > 0", "Stratonovich interpretation"), assumptions=(),
          spaces=BOXES, sense="<=", quantity="1 if the symbolic residual is nonzero, else 0",
          control="the Ito reading of v = 1/f (forward operator sum X_i^2 (v^2 y))")
def diffusion_symbolic(case: Case, control: bool) -> Outcome:
    fields, coords = case.space.symbolic_fields()[:2], case.space.coords
    f = sp.exp(sp.Function("g")(*coords))
    v = 1 / f
    if control:
        res = sum(apply_field(X, apply_field(X, v**2 * f, coords), coords) for X in fields)
    else:
        res = forward(fields, coords, f, v, [0] * len(fields))
    res = sp.simplify(res)
    return Outcome(0.0 if res == 0 else 1.0, 0.0, {"residual": str(res)[:300]})


@register("eq:diffgena", "stationary-graph", title="f = 1/a is stationary for the three graph pairs b = a, 1, 1/a",
          statement="A_a^b f = 0 to rounding for a = 1/f and each feedback law (b = a, b = 1, b = 1/a).",
          hypotheses=("f >= c > 0, integral 1",), assumptions=(), sense="<=",
          quantity="max over laws of ||A_a^b f||_a / (max A_ii ||f||_a)",
          control="no feedback (u = 0, v = 1: A_1^1), whose equilibrium is uniform, not f")
def graph_stationary(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(fs):
        f = fs.realize(g) + 0.05 / g.total_volume
        f /= g.integrate(f)
        worst = 0.0
        for law in LAWS:
            p = pair(law, f)
            op = assemble(g) if control else assemble(g, p.a, p.b)
            ref = assemble(g, p.a, p.b)
            worst = max(worst, ref.norm(op.matrix @ f) / (op.rate * ref.norm(f)))
        return worst

    ex = explore(densities(), measure, examples=10)
    return Outcome(ex.worst, 1e-13, {"worst_example": repr(ex.example), "laws": list(LAWS)})
