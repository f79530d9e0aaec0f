"""Target densities y^d (Sections III-V): unions of balls, boxes or caps, with an optional floor.

A target is a function of points plus its exact normalizing constant, so that y^d integrates
to 1 for the space's reference measure.  Ball and cap volumes are exact when the pieces are
disjoint and lie inside the space; ``normalize_on`` gives the grid-quadrature constant for
any other case.  The exact constant ``c`` (and so ``y^d(x)``) of overlapping pieces is an
error, not a function that fails to integrate to 1; ``require_inside(space)`` checks that the
pieces lie in a space before anything is sampled or evaluated on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gamma, pi

import numpy as np

from .errors import ReproInputError, as_float_array, require_nonnegative_scalar, require_positive_scalar


def ball_volume(radius: float, dim: int) -> float:
    return pi ** (dim / 2) / gamma(dim / 2 + 1) * radius**dim


def cap_area(angular_radius: float) -> float:
    """Area of a geodesic cap of the unit sphere S^2."""
    return 2 * pi * (1 - np.cos(angular_radius))


@dataclass(frozen=True)
class UnionTarget:
    """y^d = c (sum_k 1_{P_k} + floor) for disjoint pieces P_k (balls in R^d or caps on S^2).

    ``kind="ball"``: Euclidean balls |x - center| < radius.  ``kind="cap"``: geodesic caps
    x . center >= cos(radius) on the unit sphere (centers are unit vectors).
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
        """Node values normalized by grid quadrature: sum_i w_i y_i = 1."""
        y = self.indicator(points) + self.floor
        mass = float(np.dot(w, y))
        if mass <= 0:
            raise ReproInputError("the target has no mass on this grid (no node inside a piece and floor 0)")
        return y / mass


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
