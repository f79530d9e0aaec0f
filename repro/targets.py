"""Target densities y^d (Sections III-V): every type a solver accepts lives here.

A target is a function of points that integrates to 1 for the space's reference measure:

* :class:`UnionTarget`: unions of disjoint balls (boxes) or caps (S^2) with an optional floor, and
  its exact normalizing constant (the Brockett balls :func:`brockett_balls`, the sphere caps
  :func:`sphere_caps` and :class:`SphereCapsTarget` of Section V);
* :class:`CosineTarget` (boxes), :class:`ZonalTarget` (S^2), :class:`So3DiagonalTarget` (SO(3)):
  smooth closed forms with exact gradients;
* your own density: :class:`GridTarget` (node values on a regular grid over a box, read as their
  multilinear interpolant) and :class:`FunctionTarget` (a vectorized callable f(x), normalized by
  the space's quadrature; the particle kernels evaluate it through a GridTarget sampled from it).

Ball and cap volumes are exact when the pieces are disjoint and lie inside the space;
``normalize_on`` gives the grid-quadrature constant for any other case.  The exact constant ``c``
(and so ``y^d(x)``) of overlapping pieces is an error, not a function that fails to integrate to 1;
``require_inside(space)`` checks that the pieces lie in a space before anything is sampled or
evaluated on it.  The exact cell averages of any target on a grid are
``repro.particles.ensemble.cell_average``.

The grid interpolation (:func:`grid_interpolate3`, :func:`grid_gradient3`) is compiled: the
particle kernels (``repro.particles.coefficients``) inline it, and :class:`GridTarget` calls the
same functions on arrays of points, so there is one implementation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from math import gamma, pi
from typing import Any, Callable

import numba as nb
import numpy as np

from .errors import ReproInputError, as_float_array, require_count, require_nonnegative_scalar, require_positive_scalar


def ball_volume(radius: float, dim: int) -> float:
    return pi ** (dim / 2) / gamma(dim / 2 + 1) * radius**dim


def cap_area(angular_radius: float) -> float:
    """Area of a geodesic cap of the unit sphere S^2."""
    return 2 * pi * (1 - np.cos(angular_radius))


@dataclass(frozen=True)
class UnionTarget:
    """y^d = c (sum_k 1_{P_k} + floor) for disjoint pieces P_k (balls in R^d or caps on S^2).

    ``kind="ball"``: Euclidean balls ``|x - center| < radius``.  ``kind="cap"``: geodesic caps
    ``x . center >= cos(radius)`` on the unit sphere (centers are unit vectors).

    Parameters
    ----------
    centers : tuple of tuple of float
        The pieces' centers, one point each (unit vectors for caps).
    radius : float
        The common radius (the angular radius of a cap), > 0.
    floor : float
        The floor, >= 0, added to the indicator everywhere (> 0 keeps a = 1/y^d bounded).
    total_volume : float
        The measure of the space the target lives on (the box's volume, 1 for the normalized area).
    kind : str, optional
        ``"ball"`` (default) or ``"cap"``.
    """

    centers: tuple[tuple[float, ...], ...]
    radius: float
    floor: float
    total_volume: float
    kind: str = "ball"

    def __post_init__(self) -> None:
        c = as_float_array("target centers", self.centers)
        if c.ndim != 2 or len(c) == 0:
            raise ReproInputError(f"target centers must be a non-empty list of points; got shape {c.shape}")
        r = require_positive_scalar("target radius", self.radius)
        require_positive_scalar("space volume", self.total_volume)
        require_nonnegative_scalar("target floor", self.floor)
        if self.kind not in ("ball", "cap"):
            raise ReproInputError(f"target kind must be 'ball' or 'cap'; got {self.kind!r}")
        if self.kind == "cap" and not np.allclose(np.linalg.norm(c, axis=1), 1.0):
            raise ReproInputError("cap centers must be unit vectors")
        gap = np.inf  # the smallest distance between two centers (geodesic for caps)
        if len(c) > 1:
            i, j = np.triu_indices(len(c), 1)
            gap = float(np.arccos(np.clip((c[i] * c[j]).sum(axis=1), -1.0, 1.0)).min() if self.kind == "cap"
                        else np.linalg.norm(c[i] - c[j], axis=1).min())
        object.__setattr__(self, "_center_gap", gap)
        if self.kind == "cap" and r > np.pi:
            raise ReproInputError(f"a cap's angular radius must be <= pi; got {r}")

    @property
    def piece_volume(self) -> float:
        return cap_area(self.radius) if self.kind == "cap" else ball_volume(self.radius, len(self.centers[0]))

    @property
    def support_volume(self) -> float:
        return len(self.centers) * self.piece_volume

    @property
    def support_mass(self) -> float:
        """The target's mass in its pieces, c (1 + floor) |union| (the density there is c (1 + floor))."""
        return self.c * (1.0 + self.floor) * self.support_volume

    @property
    def disjoint(self) -> bool:
        """Whether the pieces are pairwise disjoint (they may touch)."""
        return self._center_gap >= 2.0 * self.radius

    @property
    def c(self) -> float:
        """Normalizing constant: 1 / (|union| + floor |space|) for disjoint pieces."""
        if not self.disjoint:
            raise ReproInputError(
                f"the target's {self.kind}s overlap (centers {self._center_gap:.6g} apart, radius {self.radius:g}; "
                f"disjoint needs radius <= {self._center_gap / 2:.6g}), so c = 1/(|union| + floor |space|) is not its "
                "normalizing constant; use disjoint pieces, or normalize_on(w, points) on a grid")
        return 1.0 / (self.support_volume + self.floor * self.total_volume)

    def require_inside(self, space) -> None:
        """Raise unless every piece lies in ``space`` (a space of :mod:`repro.spaces`)."""
        C = np.asarray(self.centers, dtype=np.float64)
        dim = int(getattr(space, "ambient_dim", C.shape[1]))
        where = getattr(space, "name", type(space).__name__)
        if C.shape[1] != dim:
            raise ReproInputError(f"the target has {C.shape[1]}-d centers but the {where} space has {dim} "
                                  "coordinates; give a target made for this space")
        if self.kind == "cap":
            points = C
        else:  # an axis-aligned box holds a ball iff it holds its 2 d extreme points
            step = self.radius * np.eye(dim)
            points = np.concatenate([C[:, None, :] + step, C[:, None, :] - step], axis=1).reshape(-1, dim)
        inside = np.asarray(space.contains(points), dtype=bool).reshape(len(C), -1).all(axis=1)
        if not inside.all():
            k = int(np.argmin(inside))
            box = (f" [{', '.join(map(str, space.lo))}] to [{', '.join(map(str, space.hi))}]"
                   if hasattr(space, "lo") else "")
            at = tuple(float(v) for v in C[k])
            raise ReproInputError(f"the target's {self.kind} at {at} of radius {self.radius:g} "
                                  f"does not lie in the {where} space{box}; give a target inside the space "
                                  "(or the space it was made for)")

    def indicator(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, dtype=np.float64))
        C = np.asarray(self.centers)
        if self.kind == "cap":
            inside = (x @ C.T) >= np.cos(self.radius)
        else:
            d2 = ((x[:, None, :] - C[None, :, :]) ** 2).sum(axis=2)
            inside = d2 < self.radius**2
        return inside.any(axis=1).astype(np.float64)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """y^d at points x."""
        return self.c * (self.indicator(x) + self.floor)

    def normalize_on(self, w: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Node values normalized by grid quadrature: sum_i w_i y_i = 1 (the nodal rule; the exact cell
        averages of disjoint balls are ``repro.particles.ensemble.cell_average``)."""
        y = self.indicator(points) + self.floor
        mass = float(np.dot(w, y))
        if mass <= 0:
            raise ReproInputError("the target has no mass on this grid (no node inside a piece and floor 0)")
        return y / mass


@dataclass(frozen=True)
class CosineTarget:
    """f(x) = (1 + alpha prod_k cos(pi n_k (x_k - lo_k) / L_k)) / vol on the box [lo, hi], vol its volume.

    A smooth density bounded below by ``(1 - |alpha|) / vol``; it integrates to 1 on the box when
    some n_k >= 1 (each cosine factor with n_k >= 1 integrates to 0).

    Parameters
    ----------
    lo, hi : tuple of float
        The box's corners, hi > lo (L_k = hi_k - lo_k).
    alpha : float, optional
        The amplitude, ``|alpha| < 1``.
    modes : tuple of int, optional
        The mode n_k >= 0 on each axis, not all zero.
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    alpha: float = 0.5
    modes: tuple[int, ...] = (1, 0, 0)

    def __post_init__(self) -> None:
        lo = as_float_array("target box lower corner", self.lo)
        hi = as_float_array("target box upper corner", self.hi)
        if lo.shape != hi.shape or lo.ndim != 1 or np.any(hi <= lo):
            raise ReproInputError(f"target box needs hi > lo of equal length; got lo={self.lo}, hi={self.hi}")
        if len(self.modes) != lo.size or any(int(n) != n or n < 0 for n in self.modes) or not any(self.modes):
            raise ReproInputError(f"modes must be {lo.size} integers >= 0, not all zero; got {self.modes}")
        if not abs(float(self.alpha)) < 1.0:
            raise ReproInputError(f"alpha must satisfy |alpha| < 1 (f bounded below); got {self.alpha}")
        object.__setattr__(self, "lo", tuple(float(v) for v in lo))
        object.__setattr__(self, "hi", tuple(float(v) for v in hi))
        object.__setattr__(self, "modes", tuple(int(n) for n in self.modes))

    @property
    def volume(self) -> float:
        return float(np.prod(np.asarray(self.hi) - np.asarray(self.lo)))

    def _phases(self, x: np.ndarray) -> np.ndarray:
        L = np.asarray(self.hi) - np.asarray(self.lo)
        return pi * np.asarray(self.modes) * (np.atleast_2d(x) - np.asarray(self.lo)) / L

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return (1.0 + self.alpha * np.prod(np.cos(self._phases(x)), axis=1)) / self.volume

    def gradient(self, x: np.ndarray) -> np.ndarray:
        th = self._phases(x)
        L = np.asarray(self.hi) - np.asarray(self.lo)
        k = pi * np.asarray(self.modes) / L
        cos, sin = np.cos(th), np.sin(th)
        out = np.empty_like(th)
        for j in range(th.shape[1]):
            others = np.prod(np.delete(cos, j, axis=1), axis=1)
            out[:, j] = -self.alpha * k[j] * sin[:, j] * others
        return out / self.volume


@dataclass(frozen=True)
class So3DiagonalTarget:
    """f(A) = (A_11^2 + A_22^2 + A_33^2 + floor) / (1 + floor) for normalized Haar measure on SO(3).

    E[A_ii^2] = 1/3 under Haar measure, so f integrates to 1; floor = 0 is the paper's target,
    which vanishes at the rotations by 120 degrees about (+-1, +-1, +-1)/sqrt 3.

    Parameters
    ----------
    floor : float, optional
        The floor, >= 0.
    """

    floor: float = 0.1

    def __post_init__(self) -> None:
        if not float(self.floor) >= 0:
            raise ReproInputError(f"the floor must be >= 0; got {self.floor}")

    def __call__(self, x: np.ndarray) -> np.ndarray:
        A = np.atleast_2d(np.asarray(x, dtype=np.float64)).reshape(-1, 9)
        return (A[:, 0] ** 2 + A[:, 4] ** 2 + A[:, 8] ** 2 + self.floor) / (1.0 + self.floor)


@dataclass(frozen=True)
class ZonalTarget:
    """f(x) = (1 + alpha x . e) / volume on S^2, e a unit axis: smooth, bounded below by
    ``(1 - |alpha|) / volume``, of integral 1 for the area of total ``volume`` (x . e has mean 0).

    Parameters
    ----------
    alpha : float, optional
        The amplitude, ``|alpha| < 1``.
    axis : tuple of float, optional
        The unit axis e.
    volume : float, optional
        The total area of the sphere's measure (1: the normalized area, as ``get_space("sphere")``).
    """

    alpha: float = 0.5
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    volume: float = 1.0

    def __post_init__(self) -> None:
        if not abs(float(self.alpha)) < 1.0:
            raise ReproInputError(f"alpha must satisfy |alpha| < 1 (f bounded below); got {self.alpha}")
        e = as_float_array("zonal axis", self.axis, shape=(3,))
        if abs(np.linalg.norm(e) - 1.0) > 1e-12:
            raise ReproInputError(f"the zonal axis must be a unit vector; |e| = {np.linalg.norm(e):.6g}")
        object.__setattr__(self, "axis", tuple(float(v) for v in e))
        object.__setattr__(self, "volume", require_positive_scalar("total area", self.volume))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return (1.0 + self.alpha * np.atleast_2d(x) @ np.asarray(self.axis)) / self.volume

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """The gradient of the linear extension to R^3 (its tangential part is the gradient on S^2)."""
        return np.broadcast_to(self.alpha * np.asarray(self.axis) / self.volume, np.atleast_2d(x).shape).copy()


def brockett_balls(floor: float = 0.001, box: float = 100.0, radius: float = 12.5) -> UnionTarget:
    """The Section V Brockett target: eight balls of radius 12.5 at {25, 75}^3 in [0, 100]^3.

    ``radius`` <= box / 4 keeps the balls disjoint and inside the box (so that c is exact).
    """
    box = require_positive_scalar("box side", box)
    radius = require_positive_scalar("ball radius", radius)
    require_nonnegative_scalar("target floor", floor)
    if radius > box / 4:
        raise ReproInputError(f"ball radius {radius:g} is above box / 4 = {box / 4:g}: the eight balls would overlap "
                              f"and leave the box; give radius <= {box / 4:g}")
    q1, q3 = box / 4, 3 * box / 4
    centers = tuple((a, b, c) for a in (q1, q3) for b in (q1, q3) for c in (q1, q3))
    return UnionTarget(centers, radius, floor, box**3, "ball")


def sphere_caps(angular_radius: float = np.pi / 6) -> UnionTarget:
    """The Section V sphere target read as 'x_i^2 >= 0.75 for some i': caps of 30 deg at +-e_i."""
    centers = tuple(tuple(float(s) * e for e in row) for row in np.eye(3) for s in (1.0, -1.0))
    return UnionTarget(centers, angular_radius, 0.0, 4 * np.pi, "cap")


@dataclass(frozen=True)
class SphereCapsTarget:
    """The S^2 target of Section V (six 30-degree caps, 'x_i^2 >= 0.75 for some i') for the sphere's measure.

    Parameters
    ----------
    normalized : bool, optional
        True (default): a density for the normalized area (total 1); False: for the area (4 pi).
    """

    normalized: bool = True

    @cached_property
    def caps(self) -> UnionTarget:
        """The caps (built once per target: the hybrid stepper evaluates y^d at every step)."""
        return sphere_caps()

    @property
    def scale(self) -> float:
        """4 pi for the normalized area (|S^2| = 1), 1 for the area."""
        return 4 * np.pi if self.normalized else 1.0

    def compiled_form(self) -> tuple[UnionTarget, float]:
        """(caps, scale): y^d = scale * caps, the form the hybrid kernels evaluate."""
        return self.caps, self.scale

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.caps(x) * self.scale


# ------------------------------------------------------------------ your own density ---

#: a grid target's compiled parameters (:attr:`GridTarget.params`): lo (3), 1/h (3; 0 on an axis
#: of one node), nodes per axis (3; 1 pads a box of fewer than 3 coordinates), 1.0 if gradient
#: grids follow (else 0.0); then the node values in C order, then the gradient grids, one per axis
GRID_HEADER = 10


@nb.njit(cache=True, inline="always")
def _grid_cell(params, k, x):
    """(i, u): the grid cell of coordinate x on axis k and x's place u in it, both clamped to the box."""
    n = int(params[6 + k])
    if n < 2:
        return 0, 0.0
    t = (x - params[k]) * params[3 + k]
    if not t > 0.0:
        return 0, 0.0
    if t >= n - 1:
        return n - 2, 1.0
    i = int(t)
    return i, t - i


@nb.njit(cache=True, inline="always")
def grid_interpolate3(params, base, x0, x1, x2):
    """The multilinear interpolant at (x0, x1, x2) of the node grid stored at params[base:] (C order,
    the shape and spacing of the header :data:`GRID_HEADER`); the box faces' values outside it."""
    i0, u0 = _grid_cell(params, 0, x0)
    i1, u1 = _grid_cell(params, 1, x1)
    i2, u2 = _grid_cell(params, 2, x2)
    n1 = int(params[7])
    n2 = int(params[8])
    o0 = n1 * n2 if params[6] > 1.0 else 0  # the next node on each axis (none on an axis of one node)
    o1 = n2 if n1 > 1 else 0
    o2 = 1 if n2 > 1 else 0
    j = base + (i0 * n1 + i1) * n2 + i2
    c00 = params[j] + u2 * (params[j + o2] - params[j])
    c01 = params[j + o1] + u2 * (params[j + o1 + o2] - params[j + o1])
    c10 = params[j + o0] + u2 * (params[j + o0 + o2] - params[j + o0])
    c11 = params[j + o0 + o1] + u2 * (params[j + o0 + o1 + o2] - params[j + o0 + o1])
    c0 = c00 + u1 * (c01 - c00)
    c1 = c10 + u1 * (c11 - c10)
    return c0 + u0 * (c1 - c0)


@nb.njit(cache=True, inline="always")
def grid_gradient3(params, x0, x1, x2, out):
    """grad f at (x0, x1, x2) into out[0:3]: the interpolated gradient grids when given, else the
    gradient of the interpolant (on a cell face, that of the cell above it)."""
    n0 = int(params[6])
    n1 = int(params[7])
    n2 = int(params[8])
    if params[9] > 0.0:
        m = n0 * n1 * n2
        for k in range(3):
            out[k] = grid_interpolate3(params, GRID_HEADER + (k + 1) * m, x0, x1, x2)
        return
    i0, u0 = _grid_cell(params, 0, x0)
    i1, u1 = _grid_cell(params, 1, x1)
    i2, u2 = _grid_cell(params, 2, x2)
    o0 = n1 * n2 if n0 > 1 else 0
    o1 = n2 if n1 > 1 else 0
    o2 = 1 if n2 > 1 else 0
    j = GRID_HEADER + (i0 * n1 + i1) * n2 + i2
    v000 = params[j]
    v001 = params[j + o2]
    v010 = params[j + o1]
    v011 = params[j + o1 + o2]
    v100 = params[j + o0]
    v101 = params[j + o0 + o2]
    v110 = params[j + o0 + o1]
    v111 = params[j + o0 + o1 + o2]
    a0 = (1.0 - u1) * (1.0 - u2)
    a1 = (1.0 - u1) * u2
    a2 = u1 * (1.0 - u2)
    a3 = u1 * u2
    out[0] = params[3] * (a0 * (v100 - v000) + a1 * (v101 - v001) + a2 * (v110 - v010) + a3 * (v111 - v011))
    b0 = (1.0 - u0) * (1.0 - u2)
    b1 = (1.0 - u0) * u2
    b2 = u0 * (1.0 - u2)
    b3 = u0 * u2
    out[1] = params[4] * (b0 * (v010 - v000) + b1 * (v011 - v001) + b2 * (v110 - v100) + b3 * (v111 - v101))
    d0 = (1.0 - u0) * (1.0 - u1)
    d1 = (1.0 - u0) * u1
    d2 = u0 * (1.0 - u1)
    d3 = u0 * u1
    out[2] = params[5] * (d0 * (v001 - v000) + d1 * (v011 - v010) + d2 * (v101 - v100) + d3 * (v111 - v110))


@nb.njit(cache=True)
def _interpolate_points(params, base, X, out):
    for p in range(X.shape[0]):
        out[p] = grid_interpolate3(params, base, X[p, 0], X[p, 1], X[p, 2])


@nb.njit(cache=True)
def _gradient_points(params, X, out):
    g = np.empty(3)
    for p in range(X.shape[0]):
        grid_gradient3(params, X[p, 0], X[p, 1], X[p, 2], g)
        for k in range(3):
            out[p, k] = g[k]


@nb.njit(cache=True, inline="always")
def _moments(a, b):
    """(int_a^b (1 - u) du, int_a^b u du)."""
    s = 0.5 * (b * b - a * a)
    return (b - a) - s, s


@nb.njit(cache=True)
def _box_integrals(params, boxes, out):
    """out[q] = the exact integral of the interpolant over the box boxes[q] (lower, upper corner) within
    the grid's box: per grid cell it meets, the trilinear polynomial integrated over the overlap."""
    n0 = int(params[6])
    n1 = int(params[7])
    n2 = int(params[8])
    n = (n0, n1, n2)
    o = (n1 * n2 if n0 > 1 else 0, n2 if n1 > 1 else 0, 1 if n2 > 1 else 0)
    for q in range(boxes.shape[0]):
        # per axis: the grid cells met and the overlap's ends in cell units (an axis of one node: [0, 1]
        # in units of the box's own length, weight (1, 0))
        t_lo = np.empty(3)
        t_hi = np.empty(3)
        first = np.empty(3, np.int64)
        last = np.empty(3, np.int64)
        scale = 1.0
        empty = False
        for k in range(3):
            if n[k] < 2:
                t_lo[k] = 0.0
                t_hi[k] = 0.0
                first[k] = 0
                last[k] = 0
                scale *= boxes[q, 1, k] - boxes[q, 0, k]
                continue
            h = 1.0 / params[3 + k]
            a = min(max((boxes[q, 0, k] - params[k]) * params[3 + k], 0.0), n[k] - 1.0)
            b = min(max((boxes[q, 1, k] - params[k]) * params[3 + k], 0.0), n[k] - 1.0)
            if b <= a:
                empty = True
                break
            t_lo[k] = a
            t_hi[k] = b
            first[k] = min(int(a), n[k] - 2)
            last[k] = min(int(np.ceil(b)) - 1, n[k] - 2)
            scale *= h
        if empty:
            out[q] = 0.0
            continue
        total = 0.0
        for i0 in range(first[0], last[0] + 1):
            if n0 < 2:
                m00, m01 = 1.0, 0.0
            else:
                m00, m01 = _moments(max(t_lo[0] - i0, 0.0), min(t_hi[0] - i0, 1.0))
            for i1 in range(first[1], last[1] + 1):
                if n1 < 2:
                    m10, m11 = 1.0, 0.0
                else:
                    m10, m11 = _moments(max(t_lo[1] - i1, 0.0), min(t_hi[1] - i1, 1.0))
                for i2 in range(first[2], last[2] + 1):
                    if n2 < 2:
                        m20, m21 = 1.0, 0.0
                    else:
                        m20, m21 = _moments(max(t_lo[2] - i2, 0.0), min(t_hi[2] - i2, 1.0))
                    j = GRID_HEADER + (i0 * n1 + i1) * n2 + i2
                    s = 0.0
                    for c0 in range(2):
                        w0 = m01 if c0 else m00
                        for c1 in range(2):
                            w1 = m11 if c1 else m10
                            for c2 in range(2):
                                w2 = m21 if c2 else m20
                                s += w0 * w1 * w2 * params[j + c0 * o[0] + c1 * o[1] + c2 * o[2]]
                    total += s
        out[q] = total * scale


def _box(lo, hi, what: str) -> tuple[np.ndarray, np.ndarray]:
    lo_a = as_float_array(f"{what} lower corner", lo)
    hi_a = as_float_array(f"{what} upper corner", hi)
    if lo_a.ndim != 1 or lo_a.shape != hi_a.shape or np.any(hi_a <= lo_a):
        raise ReproInputError(f"{what} needs corners lo < hi of equal length; got lo={tuple(np.atleast_1d(lo_a))}, "
                              f"hi={tuple(np.atleast_1d(hi_a))}")
    return lo_a, hi_a


def _points(x, d: int, what: str) -> np.ndarray:
    x = np.atleast_2d(as_float_array("points", x))
    if x.ndim != 2 or x.shape[1] != d:
        raise ReproInputError(f"{what} takes points of shape (n, {d}) ({d} coordinates); got shape {x.shape}")
    return x


def _pad3(x: np.ndarray, fill: float = 0.0) -> np.ndarray:
    """Rows of d <= 3 coordinates as rows of 3 (the missing ones ``fill``), contiguous."""
    out = np.full((x.shape[0], 3), fill)
    out[:, : x.shape[1]] = x
    return out


def _pad_boxes(b: np.ndarray) -> np.ndarray:
    """Boxes (n, 2, d <= 3) as boxes (n, 2, 3); a padded axis is [0, 1], on which y^d is constant."""
    full = np.zeros((len(b), 2, 3))
    full[:, 1, :] = 1.0
    full[:, :, : b.shape[2]] = b
    return full


def _first_bad(mask: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.unravel_index(int(np.argmax(mask.ravel())), mask.shape))


@dataclass(frozen=True, eq=False)
class GridTarget:
    """y^d = the multilinear interpolant of node values on a regular grid over the box [lo, hi], divided
    by its integral (your own density as data; the particle kernels evaluate it compiled).

    ``values`` has shape (n_1, ..., n_d), d <= 3 the box's coordinates: n_k >= 2 nodes on axis k at
    lo_k + j (hi_k - lo_k) / (n_k - 1), the faces included, values >= 0 and finite.  They are stored
    divided by the interpolant's integral ``mass`` (exact: on each grid cell the integral of the
    multilinear interpolant is the mean of its corner values times its volume, the tensor trapezoid
    rule), so that y^d integrates to 1 for the Lebesgue measure of the box.  ``gradients`` (optional,
    shape (n_1, ..., n_d, d)) are node values of grad f, interpolated the same way and divided by the
    same mass, for the laws "ito" and "drift" (X_i a = -X_i f / f^2); without them the gradient is
    that of the interpolant (piecewise polynomial, bounded; on a cell face that of the cell above).

    Parameters
    ----------
    values : array_like
        The node values, shape (n_1, ..., n_d), finite and >= 0 (any total: they are normalized).
    lo, hi : tuple of float
        The box's corners (those of the space the target is for).
    gradients : array_like, optional
        The node values of grad f, shape (n_1, ..., n_d, d).
    normalize : bool, optional
        Divide by the interpolant's integral over the box (default).  False keeps the values as given:
        a density of another measure read through the box's coordinates (the grid form of a
        ``FunctionTarget`` on S^2, already normalized by the sphere's quadrature); ``mass`` is then 1.
    """

    values: Any
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    gradients: Any = None
    normalize: bool = True
    mass: float = field(init=False)

    def __post_init__(self) -> None:
        lo, hi = _box(self.lo, self.hi, "the grid target's box")
        d = lo.size
        if not 1 <= d <= 3:
            raise ReproInputError(f"a GridTarget lives on a box of 1 to 3 coordinates; the box has {d}")
        v = as_float_array("grid target values", self.values)
        if v.ndim != d:
            raise ReproInputError(f"grid target values have {v.ndim} axes (shape {v.shape}) but the box has {d} "
                                  f"coordinates; give values of shape (n_1, ..., n_{d}), one axis per coordinate")
        if min(v.shape) < 2:
            raise ReproInputError(f"grid target values need >= 2 nodes on every axis (the faces); got shape {v.shape}")
        if v.min() < 0.0:
            raise ReproInputError(f"grid target values must be >= 0 (a density); the minimum is {v.min():.6g} at "
                                  f"node {_first_bad(v == v.min())}")
        g = None
        if self.gradients is not None:
            g = as_float_array("grid target gradients", self.gradients)
            if g.shape != v.shape + (d,):
                raise ReproInputError(f"grid target gradients have shape {g.shape}; give one gradient of {d} "
                                      f"components per node, shape {v.shape + (d,)}")
        object.__setattr__(self, "lo", tuple(float(t) for t in lo))
        object.__setattr__(self, "hi", tuple(float(t) for t in hi))
        raw = self._pack(v, g)
        mass = float(self._integrals(raw, _pad_boxes(np.stack([lo, hi])[None]))[0]) if self.normalize else 1.0
        if not 0.0 < mass < np.inf or not (self.normalize or v.max() > 0.0):
            raise ReproInputError(f"the grid target has mass {mass:.6g} (its interpolant's integral); a density needs "
                                  "a positive finite mass: values > 0 somewhere, none overflowing")
        v, g = v / mass, (None if g is None else g / mass)
        v.flags.writeable = False
        if g is not None:
            g.flags.writeable = False
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "gradients", g)
        object.__setattr__(self, "mass", mass)
        params = raw
        params[GRID_HEADER:] /= mass
        params.flags.writeable = False
        object.__setattr__(self, "_params", params)

    def _pack(self, v: np.ndarray, g: np.ndarray | None) -> np.ndarray:
        d = v.ndim
        n = np.ones(3)
        n[:d] = v.shape
        lo, L = np.zeros(3), np.ones(3)
        lo[:d] = self.lo
        L[:d] = np.asarray(self.hi) - np.asarray(self.lo)
        ih = np.where(n > 1, (n - 1) / L, 0.0)
        grids = [v.ravel()]
        if g is not None:
            grids += [g[..., k].ravel() if k < d else np.zeros(v.size) for k in range(3)]
        head = np.concatenate([lo, ih, n, [0.0 if g is None else 1.0]])
        return np.ascontiguousarray(np.concatenate([head, *grids]))

    @staticmethod
    def _integrals(params: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        out = np.empty(len(boxes))
        _box_integrals(params, np.ascontiguousarray(boxes, dtype=np.float64), out)
        return out

    @property
    def dim(self) -> int:
        return len(self.lo)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.values.shape

    @property
    def params(self) -> np.ndarray:
        """The compiled form: header :data:`GRID_HEADER`, values, gradient grids (read-only)."""
        return self._params

    @property
    def has_gradients(self) -> bool:
        return self.gradients is not None

    @property
    def max_value(self) -> float:
        """sup y^d (a multilinear interpolant takes its extremes at nodes)."""
        return float(self.values.max())

    @property
    def volume(self) -> float:
        return float(np.prod(np.asarray(self.hi) - np.asarray(self.lo)))

    def nodes(self) -> np.ndarray:
        """The grid's nodes as rows (C order of ``values``)."""
        axes = [np.linspace(a, b, n) for a, b, n in zip(self.lo, self.hi, self.shape)]
        return np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """y^d at points x (n, d): the interpolant, by the compiled function the kernels inline."""
        x = _pad3(_points(x, self.dim, "this grid target"))
        out = np.empty(len(x))
        _interpolate_points(self._params, GRID_HEADER, x, out)
        return out

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """grad y^d at points x (n, d), as the kernels evaluate it (class docstring)."""
        x = _pad3(_points(x, self.dim, "this grid target"))
        out = np.empty((len(x), 3))
        _gradient_points(self._params, x, out)
        return out[:, : self.dim]

    def box_masses(self, boxes) -> np.ndarray:
        """The exact integral of y^d over each box (n, 2, d) (lower, upper corners; the part in the grid's box)."""
        b = as_float_array("boxes", boxes)
        d = self.dim
        if b.ndim != 3 or b.shape[1:] != (2, d):
            raise ReproInputError(f"boxes must have shape (n, 2, {d}) (lower and upper corners); got {b.shape}")
        return self._integrals(self._params, _pad_boxes(b))

    def require_box(self, lo, hi, where: str = "the space") -> None:
        """Raise unless the grid's box is [lo, hi] (to rounding)."""
        lo_a, hi_a = np.atleast_1d(np.asarray(lo, float)), np.atleast_1d(np.asarray(hi, float))
        if lo_a.size != self.dim:
            raise ReproInputError(f"the grid target has {self.dim} coordinates but {where} has {lo_a.size}; give "
                                  f"values of shape (n_1, ..., n_{lo_a.size}) over its box")
        scale = np.maximum(np.abs(hi_a - lo_a), 1.0)
        if np.any(np.abs(np.asarray(self.lo) - lo_a) > 1e-12 * scale) or np.any(
                np.abs(np.asarray(self.hi) - hi_a) > 1e-12 * scale):
            raise ReproInputError(f"the grid target's box {list(self.lo)} to {list(self.hi)} is not the box of "
                                  f"{where}, {lo_a.tolist()} to {hi_a.tolist()}; give values on a grid over that box")


@dataclass(frozen=True, eq=False)
class FunctionTarget:
    """y^d = f / int_M f dmu for your own vectorized f: points (n, d) -> values (n,), f >= 0.

    ``space`` is the space f is a density on (a space of ``repro.spaces``); the integral is its
    quadrature with ``order`` nodes (per axis on a box), and ``mass`` keeps it.  ``grad`` (optional:
    points (n, d) -> (n, d)) is grad f, which the laws "ito" and "drift" need (X_i a, eq. SDEhol).

    The grid solver evaluates y^d itself (cell averages by quadrature,
    ``repro.particles.ensemble.cell_average``).  The compiled particle kernels evaluate :attr:`grid`:
    f sampled once on ``resolution`` nodes per axis of the space's box, read as a :class:`GridTarget`
    (normalized again, exactly, so the kernels' density integrates to 1).  The error that introduces
    is measured, :attr:`interpolation_error` = ``int |y^d - grid| dmu`` by the same quadrature (its
    Gauss nodes are not grid nodes); it is O(h^2) for a smooth f.

    Parameters
    ----------
    f : callable
        The density up to its constant: points (n, d) -> values (n,), finite and >= 0.
    space : Space
        The space f is a density on (:func:`get_space`).
    grad : callable, optional
        grad f: points (n, d) -> (n, d).
    resolution : int or tuple of int, optional
        The nodes per axis of the grid form the particle kernels evaluate.
    order : int, optional
        The quadrature's nodes (per axis on a box) for the integral of f and the interpolation error.
    """

    f: Callable[[np.ndarray], Any]
    space: Any
    grad: Callable[[np.ndarray], Any] | None = None
    resolution: int | tuple[int, ...] = 65
    order: int = 40
    mass: float = field(init=False)

    def __post_init__(self) -> None:
        if not callable(self.f):
            raise ReproInputError(f"f must be a callable f(x) of points (n, d) returning (n,) values; got "
                                  f"{type(self.f).__name__}")
        if self.grad is not None and not callable(self.grad):
            raise ReproInputError(f"grad must be None or a callable grad(x) of points (n, d) returning (n, d); got "
                                  f"{type(self.grad).__name__}")
        if not (callable(getattr(self.space, "quadrature", None)) and hasattr(self.space, "ambient_dim")):
            raise ReproInputError(f"space must be a space of repro.spaces (e.g. get_space('heisenberg')), whose "
                                  f"quadrature integrates f; got {type(self.space).__name__}")
        order = require_count("quadrature order", self.order)
        d = int(self.space.ambient_dim)
        res = (self.resolution,) * d if np.ndim(self.resolution) == 0 else tuple(self.resolution)
        if len(res) != d:
            raise ReproInputError(f"resolution gives {len(res)} axes; give one count or {d} (one per coordinate)")
        res = tuple(require_count("grid target resolution (nodes per axis)", r, 2) for r in res)
        object.__setattr__(self, "resolution", res if len(set(res)) > 1 else res[0])
        object.__setattr__(self, "_res", res)
        X, W = self.space.quadrature(order)
        mass = float(np.dot(W, self._evaluate(X, "at the quadrature nodes")))
        if not mass > 0.0 or not np.isfinite(mass):
            raise ReproInputError(f"f has integral {mass:.6g} over the {self._where} (by its quadrature of order "
                                  f"{order}); a density needs a positive finite integral: give f > 0 somewhere")
        object.__setattr__(self, "mass", mass)

    @property
    def _where(self) -> str:
        return f"{getattr(self.space, 'name', type(self.space).__name__)} space"

    @property
    def dim(self) -> int:
        return int(self.space.ambient_dim)

    def _evaluate(self, x: np.ndarray, where: str) -> np.ndarray:
        """f at points x, checked: one finite value >= 0 per point."""
        try:
            with np.errstate(under="ignore"):  # a density's far tails may underflow to 0
                v = self.f(x)
        except Exception as exc:  # the user's function, on the points it will see
            raise ReproInputError(f"f raised {type(exc).__name__} ({exc}) on points of shape {x.shape}, the "
                                  f"{x.shape[1]} coordinates of the {self._where}; give f(x) for x of shape (n, "
                                  f"{x.shape[1]})") from None
        v = np.asarray(v)
        if v.shape != (len(x),):
            raise ReproInputError(f"f must return one value per point, shape ({len(x)},) for points of shape "
                                  f"{x.shape}; it returned shape {v.shape}")
        v = as_float_array(f"f {where}", v)
        if v.min() < 0.0:
            k = int(np.argmin(v))
            raise ReproInputError(f"f is negative {where} (minimum {v[k]:.6g} at x = {tuple(np.round(x[k], 6))}); a "
                                  "density must be >= 0")
        return v

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """y^d = f / mass at points x (n, d)."""
        x = _points(x, self.dim, f"this FunctionTarget (on the {self._where})")
        return self._evaluate(x, "at the given points") / self.mass

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """grad y^d = grad f / mass at points x (n, d)."""
        if self.grad is None:
            raise ReproInputError("this FunctionTarget has no gradient; give FunctionTarget(f, space, grad=...) "
                                  "(the laws 'ito' and 'drift' need X_i a)")
        x = _points(x, self.dim, f"this FunctionTarget (on the {self._where})")
        try:
            with np.errstate(under="ignore"):
                g = np.asarray(self.grad(x))
        except Exception as exc:
            raise ReproInputError(f"grad raised {type(exc).__name__} ({exc}) on points of shape {x.shape}") from None
        if g.shape != x.shape:
            raise ReproInputError(f"grad must return one gradient per point, shape {x.shape}; it returned {g.shape}")
        return as_float_array("grad f", g) / self.mass

    @cached_property
    def grid(self) -> GridTarget:
        """f sampled on ``resolution`` nodes per axis of the space's ``ambient_box``, as a GridTarget.

        On a box, f at the nodes, with grad f if given, normalized exactly on the box.  On S^2 and the
        nilmanifold, f at the point each node stands for (``space.retract``: x / |x|, the reduction
        mod Gamma) divided by the quadrature's mass; the kernels read it at the agents' points of the
        sphere or of the fundamental domain, and its gradient is the interpolant's."""
        box = getattr(self.space, "ambient_box", None)
        if box is None or len(box[0]) != len(self._res):
            raise ReproInputError(f"a FunctionTarget's grid form needs a space with a box of its ambient coordinates "
                                  f"around it (the boxes, S^2, the nilmanifold); the {self._where} has none (on it the "
                                  f"particle kernels evaluate the built-in targets: {accepted_targets()})")
        lo, hi = box
        axes = [np.linspace(a, b, n) for a, b, n in zip(lo, hi, self._res)]
        nodes = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
        on_box = bool(getattr(self.space, "lebesgue_box", False))
        vals = self._evaluate(np.asarray(self.space.retract(nodes)), "at the grid nodes") / self.mass
        grads = None
        if self.grad is not None and hasattr(self.space, "lo"):
            grads = self.gradient(nodes).reshape(self._res + (self.dim,))
        return GridTarget(vals.reshape(self._res), lo, hi, grads, normalize=on_box)

    @cached_property
    def interpolation_error(self) -> float:
        """int |y^d - grid| dmu, by the space's quadrature of ``order`` (the L1 error the kernels' form adds)."""
        X, W = self.space.quadrature(self.order)
        return float(np.dot(W, np.abs(self(X) - self.grid(X))))


#: every target type a particle solver accepts, and where (an unknown type's error lists them all)
TARGET_TYPES = {
    "None": "f = 1, any space",
    "UnionTarget": "balls on the boxes, caps on S^2, with a floor > 0",
    "CosineTarget": "the boxes",
    "GridTarget": "3-d boxes",
    "FunctionTarget": "3-d boxes, S^2 and the nilmanifold, through its grid",
    "ZonalTarget": "S^2",
    "So3DiagonalTarget": "SO(3), with a floor > 0",
}


def accepted_targets() -> str:
    """The accepted target types as one phrase (for error messages)."""
    return "; ".join(f"{name} ({where})" for name, where in TARGET_TYPES.items())
