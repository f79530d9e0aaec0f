"""Edge modes of a Heisenberg box: H^1 functions with disjoint supports and bounded Rayleigh
quotients, which show that the Neumann sub-Laplacian on a box has no purely discrete spectrum.

On a box [0, L1] x [0, L2] x [0, L3] with the Brockett fields X1 = d1 - x2 d3, X2 = d2 + x1 d3,
the integral curves of X1 keep s = x3 + x1 x2 and x2 fixed.  Near the edge {x1 = 0, x3 = 0}
(x2 > 0) an X1-segment through the box runs from the face x1 = 0 to the face x3 = 0 and has
length s / x2, which shrinks to zero at the edge.  So

    u_k(x) = phi(x2) psi((x3 + x1 x2) / delta_k),   delta_k = delta_0 4^-k,

with phi = 0 for x2 <= L2 / 2 and psi supported in [1, 2],

is smooth on the closed box (it lies in H^1 and in WH^1), X1 u_k = 0 exactly, and
X2 u_k = phi' psi + 2 x1 phi psi' / delta_k, whose second term is bounded because x1 <= s / x2
<= 2 delta_k / x2 on the support.  The Rayleigh quotients

    R_k = int (X1 u_k)^2 + (X2 u_k)^2 / int u_k^2

tend to a finite limit as k -> infinity (the problem is invariant under the scaling), and the
supports {delta_k <= s <= 2 delta_k} are disjoint, so the u_k are orthogonal and so are their
X_i-derivatives.  By the min-max principle, the K-th Neumann eigenvalue (counted from the
bottom) is at most max_k R_k for every K: the spectrum has a point of accumulation in
[0, max_k R_k], so it is not purely discrete, and the embedding WH^1 -> L^2 is not compact.
:func:`edge_modes` computes the R_k by quadrature (the derivatives symbolically, with sympy, from
the space's own fields), never from a formula for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..errors import ReproInputError


@dataclass(frozen=True)
class EdgeModes:
    """The Rayleigh quotients R_k of the trial family, its supports and its bound."""

    lengths: tuple[float, float, float]
    deltas: tuple[float, ...]
    rayleigh: tuple[float, ...]
    x1_derivative_max: float
    supports_disjoint: bool
    inside_box: bool

    @property
    def bound(self) -> float:
        """max_k R_k: every Neumann eigenvalue count K has lambda_K <= this bound (min-max)."""
        return float(max(self.rayleigh))

    def to_dict(self) -> dict[str, Any]:
        return {"box lengths": list(self.lengths), "delta_k": list(self.deltas), "R_k": list(self.rayleigh),
                "max_k R_k": self.bound, "max |X1 u_k| / max |u_k| (0 by construction)": self.x1_derivative_max,
                "supports disjoint": self.supports_disjoint, "supports inside the box": self.inside_box,
                "limit of R_k (R_{K-1} / R_{K-2})": self.rayleigh[-1] / self.rayleigh[-2]}


def _bump(t: sp.Expr) -> sp.Expr:
    """psi: a C^1 bump on [0, 1], sin(pi t)^2."""
    return sp.sin(sp.pi * t) ** 2


def _rise(t: sp.Expr) -> sp.Expr:
    """phi: rises from 0 (to first order) at t = 0 to 1 at t = 1, sin(pi t / 2)^2."""
    return sp.sin(sp.pi * t / 2) ** 2


def edge_modes(box, count: int = 8, order: int = 24) -> EdgeModes:
    """The trial family u_0 .. u_{count-1} on a box with lo = 0, by Gauss-Legendre quadrature with
    ``order`` nodes per axis in the coordinates (x1 / (s / x2), x2, s / delta_k), for the box's own
    fields: on a HeisenbergBox X1 u_k = 0 and the R_k stay bounded; on a EuclideanBox (the control:
    the coordinate fields, whose WH^1 = H^1 embeds compactly) d3 u_k ~ 1 / delta_k and R_k grows
    like delta_k^-2.

    phi rises on x2 in [L2 / 2, L2] (zero below) and delta_0 = min(L3, L1 L2 / 2) / 4, so every support
    lies inside the box (checked)."""
    from .boxes import CoordinateBox

    if not isinstance(box, CoordinateBox) or box.ambient_dim != 3 or tuple(float(v) for v in box.lo) != (0.0, 0.0, 0.0):
        raise ReproInputError("edge_modes needs a 3-d box space (HeisenbergBox, EuclideanBox) with lo = (0, 0, 0); "
                              f"got {type(box).__name__}")
    if count < 2:
        raise ReproInputError(f"edge_modes needs at least 2 trial functions; got {count}")
    L1, L2, L3 = (float(v) for v in box.lengths)
    x1, x2, x3 = box.coords
    d = sp.Symbol("delta", positive=True)
    c = L2 / 2.0
    u = _rise((x2 - c) / (L2 - c)) * _bump((x3 + x1 * x2) / d - 1)
    fields = box.symbolic_fields()
    Xu = [sum(F[j] * sp.diff(u, box.coords[j]) for j in range(3)) for F in fields]
    f_u, f_x = sp.lambdify((x1, x2, x3, d), u, "numpy"), [sp.lambdify((x1, x2, x3, d), e, "numpy") for e in Xu]
    delta0 = min(L3, L1 * c) / 4.0
    z, w = np.polynomial.legendre.leggauss(order)
    g = (z + 1) / 2  # nodes on [0, 1]
    wg = w / 2
    T, Y, S = np.meshgrid(g, c + (L2 - c) * g, 1.0 + g, indexing="ij")
    W = (wg[:, None, None] * (wg[None, :, None] * (L2 - c)) * wg[None, None, :])
    rayleigh, x1max, inside = [], 0.0, True
    deltas = [delta0 * 4.0**-k for k in range(count)]
    for delta in deltas:
        s = S * delta  # s in [delta, 2 delta]
        xa = T * s / Y  # x1 in [0, s / x2]: the whole X1-segment inside the box
        xc = s - xa * Y
        inside &= bool(xa.max() <= L1 and xc.min() >= -1e-12 * L3 and xc.max() <= L3)
        jac = W * (s / Y) * delta  # dx1 dx2 dx3 = (s / x2) dt dx2 . delta dsigma
        uu = f_u(xa, Y, xc, delta)
        X = [np.broadcast_to(f(xa, Y, xc, delta), uu.shape) for f in f_x]
        x1max = max(x1max, float(np.abs(X[0]).max() / np.abs(uu).max()))
        rayleigh.append(float(np.sum(jac * (X[0] ** 2 + X[1] ** 2)) / np.sum(jac * uu**2)))
    disjoint = all(2 * deltas[k + 1] < deltas[k] for k in range(count - 1))
    return EdgeModes((L1, L2, L3), tuple(deltas), tuple(rayleigh), x1max, disjoint, inside)
