"""Eq. (SDEhol) -> eq. (Mainsys1hol): the forward equation of the Stratonovich SDE.

For the generator L phi = sum_i (v X_i)^2 phi + u_i X_i phi and divergence-free X_i, the
adjoint is L* y = sum_i X_i(v X_i(v y)) - X_i(u_i y), because

    (L phi) y - phi (L* y) = div( sum_i [v^2 y X_i phi - phi v X_i(v y) + u_i phi y] X_i ),

a divergence, so the two integrate to the same value under zero flux.  Verified symbolically
for generic functions v, u_i, phi, y."""

from __future__ import annotations

import sympy as sp

from repro.lie import apply_field, divergence

from .cases import BOXES, Case
from .registry import Outcome, register


def adjoint_defect(fields, coords) -> sp.Expr:
    v = sp.Function("v")(*coords)
    phi = sp.Function("phi")(*coords)
    y = sp.Function("y")(*coords)
    us = [sp.Function(f"u{i + 1}")(*coords) for i in range(len(fields))]
    L_phi = sum(v * apply_field(X, v * apply_field(X, phi, coords), coords) + u * apply_field(X, phi, coords)
                for X, u in zip(fields, us))
    Lstar_y = sum(apply_field(X, v * apply_field(X, v * y, coords), coords) - apply_field(X, u * y, coords)
                  for X, u in zip(fields, us))
    J = sp.zeros(len(coords), 1)
    for X, u in zip(fields, us):
        J += (v**2 * y * apply_field(X, phi, coords) - phi * v * apply_field(X, v * y, coords) + u * phi * y) * X
    return sp.simplify(sp.expand(L_phi * y - phi * Lstar_y - divergence(J, coords)))


@register("eq:Mainsys1hol", "adjoint-symbolic", title="Forward equation of the Stratonovich SDE (eq. Mainsys1hol)",
          statement="(L phi) y - phi (L* y) is a divergence for L = sum (v X_i)^2 + u_i X_i and "
                    "L* y = sum X_i(v X_i(v y)) - X_i(u_i y): the density solves y_t = L* y with zero flux.",
          hypotheses=("X_i divergence-free (skew-adjoint)",), assumptions=(), spaces=BOXES, sense="<=",
          quantity="1 if the symbolic defect is nonzero, else 0",
          control="a field that is not divergence-free (x1 d/dx1 in place of X_1)")
def adjoint(case: Case, control: bool) -> Outcome:
    space = case.space
    fields = list(space.symbolic_fields())[:2]
    coords = space.coords
    if control:
        fields[0] = sp.Matrix([coords[0]] + [0] * (len(coords) - 1))
    defect = adjoint_defect(fields, coords)
    return Outcome(0.0 if defect == 0 else 1.0, 0.0, {"defect": str(defect)[:300]})
