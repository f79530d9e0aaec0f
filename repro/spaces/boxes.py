"""The two box spaces of Section III: the Euclidean box (Laplacian) and the Heisenberg box.

* ``EuclideanBox``: coordinate fields X_i = d/dx_i, A = -Laplacian, zero flux (Neumann).
* ``HeisenbergBox``: the Brockett fields of eq. (brock), X1 = d1 - x2 d3, X2 = d2 + x1 d3,
  on a box with zero flux.  They are left-invariant for the group law
  (x.y)_3 = x3 + y3 + x1 y2 - x2 y1, and [X1, X2] = 2 d3.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import sympy as sp

from ..errors import ReproInputError, as_float_array, require_count, require_points
from ..lie import divergence
from .base import HypothesisStatus, Space


@dataclass(frozen=True)
class CoordinateBox(Space):
    """An axis-aligned box [lo, hi] in R^n with symbolic control fields."""

    lo: tuple[float, ...] = (0.0, 0.0, 0.0)
    hi: tuple[float, ...] = (1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        lo = as_float_array("box lower corner", self.lo)
        hi = as_float_array("box upper corner", self.hi)
        if lo.shape != hi.shape or lo.ndim != 1:
            raise ReproInputError(f"box corners must be 1-d of equal length; got {lo.shape} and {hi.shape}")
        if np.any(hi <= lo):
            raise ReproInputError(f"box must have hi > lo in every coordinate; got lo={tuple(lo)}, hi={tuple(hi)}")
        object.__setattr__(self, "lo", tuple(float(v) for v in lo))
        object.__setattr__(self, "hi", tuple(float(v) for v in hi))

    @property
    def ambient_dim(self) -> int:
        return len(self.lo)

    @property
    def dim(self) -> int:
        return len(self.lo)

    @property
    def lengths(self) -> np.ndarray:
        return np.asarray(self.hi) - np.asarray(self.lo)

    @property
    def volume(self) -> float:
        return float(np.prod(self.lengths))

    lebesgue_box = True

    @property
    def step_scale(self) -> float:
        """The box's largest side."""
        return float(np.max(self.lengths))

    @property
    def ambient_box(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The box itself."""
        return tuple(self.lo), tuple(self.hi)

    @cached_property
    def coords(self) -> tuple[sp.Symbol, ...]:
        return sp.symbols(f"x1:{self.ambient_dim + 1}", real=True)

    def symbolic_fields(self) -> list[sp.Matrix]:
        raise NotImplementedError

    @property
    def m(self) -> int:
        return len(self.symbolic_fields())

    def divergences(self) -> list[sp.Expr]:
        """div X_i for Lebesgue measure; all zero means every X_i is skew-adjoint."""
        return [divergence(X, self.coords) for X in self.symbolic_fields()]

    def quadrature(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Tensor Gauss-Legendre rule with ``order`` nodes per axis: exact for polynomials of degree
        <= 2 order - 1 in each coordinate; weights sum to the box volume."""
        order = require_count("quadrature order", order, 1)
        z, wz = np.polynomial.legendre.leggauss(order)
        lo, L = np.asarray(self.lo), self.lengths
        axes = [lo[k] + (z + 1) * L[k] / 2 for k in range(self.ambient_dim)]
        wts = [wz * L[k] / 2 for k in range(self.ambient_dim)]
        X = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        W = np.prod(np.stack([g.ravel() for g in np.meshgrid(*wts, indexing="ij")], axis=1), axis=1)
        return X, W

    def test_functions(self) -> tuple[sp.Expr, ...]:
        """Two polynomials times the bubble prod_k t_k^2 (1 - t_k)^2 (t = unit coordinates), which
        vanishes with its first derivatives on every face."""
        x = self.coords
        t = [(x[k] - self.lo[k]) / float(self.lengths[k]) for k in range(self.ambient_dim)]
        bubble = sp.Mul(*[(tk * (1 - tk)) ** 2 for tk in t])
        return (bubble * (1 + t[0] - t[1] / 2 + t[-1] / 3), bubble * (2 + t[0] * t[1] - t[-1] ** 2))

    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.asarray(self.lo) + rng.random((n, self.ambient_dim)) * self.lengths

    def _points(self, x, name: str = "points", *, keep_integers: bool = False) -> np.ndarray:
        """``x`` as rows (n, ambient_dim) of finite real coordinates, or one line saying why not."""
        return require_points(f"{name} of the {self.name} box", x, self.ambient_dim, keep_integers=keep_integers)

    def _controls(self, c, n: int) -> np.ndarray:
        """Flow controls as rows (n, m) or one row (1, m) for all points, finite and real."""
        c = require_points("controls c", c, self.m, keep_integers=True)
        if c.shape[0] not in (1, n):
            raise ReproInputError(f"controls c must have shape ({n}, {self.m}) or (1, {self.m}) for {n} point(s); "
                                  f"got {c.shape}")
        return c

    def contains(self, x: np.ndarray) -> np.ndarray:
        x = self._points(x)
        return np.all((x >= np.asarray(self.lo)) & (x <= np.asarray(self.hi)), axis=1)

    def conormal(self, x: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """D n with D = sum_i X_i X_i^T: the direction of zero-flux (conormal) reflection."""
        normal = as_float_array("normal", normal, (self.ambient_dim,))
        F = self.fields(x)  # (m, n, d)
        proj = np.einsum("mnd,d->mn", F, normal)
        return np.einsum("mn,mnd->nd", proj, F)


@dataclass(frozen=True)
class EuclideanBox(CoordinateBox):
    """Box with the coordinate fields d/dx_i: the holonomic baseline, Assumption 2 case 1."""

    name: str = field(init=False, default="euclidean")

    def symbolic_fields(self) -> list[sp.Matrix]:
        n = self.ambient_dim
        return [sp.Matrix([1 if k == i else 0 for k in range(n)]) for i in range(n)]

    @property
    def m(self) -> int:
        return self.ambient_dim

    bracket_depth = 0

    @property
    def homogeneous_dimension(self) -> int:
        return self.dim

    def exact_spectrum(self, k: int) -> np.ndarray:
        """The k smallest Neumann eigenvalues of -Laplacian: pi^2 sum_j (a_j / L_j)^2, a_j >= 0."""
        k = require_count("number of eigenvalues", k, 1)
        L = self.lengths
        # the k modes along the longest side lie below pi^2 (k-1)^2 / L_max^2, so a_j <= (k-1) L_j / L_max
        top = np.floor((k - 1) * L / L.max() + 1e-9).astype(int)
        axes = np.meshgrid(*[np.arange(t + 1) / Lj for t, Lj in zip(top, L)], indexing="ij")
        lam = np.sort(np.pi**2 * sum(a.ravel() ** 2 for a in axes))
        return lam[:k]

    def fields(self, x: np.ndarray) -> np.ndarray:
        x = self._points(x)
        eye = np.eye(self.ambient_dim)
        return np.broadcast_to(eye[:, None, :], (self.m, len(x), self.ambient_dim)).copy()

    def flow(self, x: np.ndarray, c: np.ndarray) -> np.ndarray:
        x = self._points(x, keep_integers=True)
        return x + self._controls(c, len(x))

    def hypotheses(self) -> tuple[HypothesisStatus, ...]:
        return (
            HypothesisStatus("asmp1(1)", "holds", "a box is convex, hence an epsilon-delta (uniform) domain for the Euclidean metric"),
            HypothesisStatus("asmp1(2)", "violated", "a box has a boundary"),
            HypothesisStatus("asmp1(3)", "violated", "span V = TM holds, but the box boundary is only Lipschitz (corners), not C^1"),
            HypothesisStatus("asmp2(1)", "violated", "bounded, convex (chain condition) and -A is the Laplacian, but the corners are not C^{1,1}: the paper's C^{1,1} requirement is met only after rounding the corners"),
            HypothesisStatus("asmp2(2)", "violated", "a box has a boundary"),
            HypothesisStatus("chow", "holds", "the coordinate fields span TM at every point"),
        )


@dataclass(frozen=True)
class HeisenbergBox(CoordinateBox):
    """The Brockett integrator (eq. brock) on a box with zero flux."""

    name: str = field(init=False, default="heisenberg")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.ambient_dim != 3:
            raise ReproInputError(f"the Heisenberg box is 3-dimensional; got corners of length {self.ambient_dim}")

    def symbolic_fields(self) -> list[sp.Matrix]:
        x1, x2, _ = self.coords
        return [sp.Matrix([1, 0, -x2]), sp.Matrix([0, 1, x1])]

    m = 2
    bracket_depth = 1
    homogeneous_dimension = 4

    def fields(self, x: np.ndarray) -> np.ndarray:
        x = self._points(x)
        n = len(x)
        F = np.zeros((2, n, 3))
        F[0, :, 0] = 1.0
        F[0, :, 2] = -x[:, 1]
        F[1, :, 1] = 1.0
        F[1, :, 2] = x[:, 0]
        return F

    def flow(self, x: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Exact flow of c1 X1 + c2 X2: x3 += x1 c2 - x2 c1 with the old x1, x2 (integer points and
        controls give exact integer points)."""
        x = self._points(x, keep_integers=True)
        c = self._controls(c, len(x))
        out = x.astype(np.result_type(x, c), copy=True)
        out[:, 0] += c[:, 0]
        out[:, 1] += c[:, 1]
        out[:, 2] += x[:, 0] * c[:, 1] - x[:, 1] * c[:, 0]
        return out

    @staticmethod
    def group_product(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(x.y) = (x1+y1, x2+y2, x3+y3 + x1 y2 - x2 y1); the fields are left-invariant for it."""
        x = np.atleast_2d(x)
        y = np.atleast_2d(y)
        out = x + y
        out[:, 2] += x[:, 0] * y[:, 1] - x[:, 1] * y[:, 0]
        return out

    def hypotheses(self) -> tuple[HypothesisStatus, ...]:
        return (
            HypothesisStatus("asmp1(1)", "violated", "a box is not epsilon-delta for the Carnot-Caratheodory metric: along the edges {x1 = 0, x3 = 0} and {x2 = 0, x3 = L3} the X1- (X2-) segments shrink to zero length, and trial functions with disjoint supports there keep bounded Rayleigh quotients (repro.spaces.edge_modes), so WH^1 is not compactly embedded in L^2, as it is on every epsilon-delta domain"),
            HypothesisStatus("asmp1(2)", "violated", "a box has a boundary"),
            HypothesisStatus("asmp1(3)", "violated", "span{X1, X2} has rank 2 < 3 = dim M at every point"),
            HypothesisStatus("asmp2(1)", "violated", "-A is the sub-Laplacian X1^2 + X2^2, not the Laplacian"),
            HypothesisStatus("asmp2(2)", "violated", "a box is not a compact manifold without boundary"),
            HypothesisStatus("chow", "holds", "[X1, X2] = 2 d3, so X1, X2, [X1, X2] span R^3 at every point"),
        )
