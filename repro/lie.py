"""Vector fields as first-order operators, Lie brackets and the Chow–Rashevsky rank (Section II).

Fields are sympy column vectors of coefficients in a coordinate chart; ``apply_field`` is the
action (X f)(x) = d/dt f(e^{tX}x) at t = 0 of eq. (diffop).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp


def apply_field(X: sp.Matrix, f: sp.Expr, coords: Sequence[sp.Symbol]) -> sp.Expr:
    """(X f) = sum_k X^k df/dx_k."""
    return sp.expand(sum(X[k] * sp.diff(f, coords[k]) for k in range(len(coords))))


def bracket(X: sp.Matrix, Y: sp.Matrix, coords: Sequence[sp.Symbol]) -> sp.Matrix:
    """Lie bracket [X, Y] = XY - YX, componentwise [X,Y]^k = X(Y^k) - Y(X^k)."""
    return sp.Matrix([sp.simplify(apply_field(X, Y[k], coords) - apply_field(Y, X[k], coords)) for k in range(len(coords))])


def divergence(X: sp.Matrix, coords: Sequence[sp.Symbol], density: sp.Expr = sp.Integer(1)) -> sp.Expr:
    """Divergence of X for the measure ``density * dx``: (1/rho) sum_k d(rho X^k)/dx_k.

    X is skew-adjoint for that measure (X* = -X) iff this vanishes.
    """
    return sp.simplify(sum(sp.diff(density * X[k], coords[k]) for k in range(len(coords))) / density)


def adjoint_field(X: sp.Matrix, g: sp.Expr, coords: Sequence[sp.Symbol]) -> sp.Expr:
    """X^* g = -div(g X) = -(X g + g div X), the formal adjoint for Lebesgue measure."""
    divX = sum(sp.diff(X[k], coords[k]) for k in range(len(coords)))
    return -apply_field(X, g, coords) - g * divX


def forward_operator(fields: Sequence[sp.Matrix], coords: Sequence[sp.Symbol], y: sp.Expr, v: sp.Expr,
                     us: Sequence[sp.Expr]) -> sp.Expr:
    """L* y = sum_i X_i^*(v X_i^*(v y)) + X_i^*(u_i y): the forward operator of the Stratonovich SDE
    with generator L = sum_i (v X_i)^2 + u_i X_i (eqs. SDEhol, Mainsys1hol)."""
    return sum(adjoint_field(X, v * adjoint_field(X, v * y, coords), coords) + adjoint_field(X, u * y, coords)
               for X, u in zip(fields, us))


def lie_algebra(fields: Sequence[sp.Matrix], coords: Sequence[sp.Symbol], depth: int = 1) -> list[sp.Matrix]:
    """V^0 ∪ ... ∪ V^depth: the fields and their iterated brackets up to ``depth``."""
    layers = [list(fields)]
    for _ in range(depth):
        new = [bracket(X, Y, coords) for X in fields for Y in layers[-1]]
        layers.append([v for v in new if any(sp.simplify(c) != 0 for c in v)])
    return [v for layer in layers for v in layer]


def numeric_rank(fields: Sequence[sp.Matrix], coords: Sequence[sp.Symbol], points: np.ndarray, depth: int = 1,
                 rtol: float = 1e-10) -> np.ndarray:
    """Rank of the span of the fields and their brackets (to ``depth``) at each point."""
    vecs = lie_algebra(fields, coords, depth)
    fn = sp.lambdify(list(coords), sp.Matrix.hstack(*vecs), modules="numpy")
    ranks = np.empty(len(points), dtype=int)
    for i, p in enumerate(points):
        M = np.asarray(fn(*p), dtype=float)
        s = np.linalg.svd(M, compute_uv=False)
        ranks[i] = int(np.sum(s > rtol * max(1.0, s[0])))
    return ranks
