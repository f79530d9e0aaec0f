"""Target densities y^d (Sections III-V): unions of balls, boxes or caps, with an optional floor.

A target is a function of points plus its exact normalizing constant, so that y^d integrates
to 1 for the space's reference measure.  Ball and cap volumes are exact when the pieces are
disjoint and lie inside the space; ``normalize_on`` gives the grid-quadrature constant for
any other case.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gamma, pi

import numpy as np

from .errors import ReproInputError, as_float_array, require_positive_scalar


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
        require_positive_scalar("target radius", self.radius)
        require_positive_scalar("space volume", self.total_volume)
        if self.floor < 0:
            raise ReproInputError(f"target floor must be >= 0; got {self.floor}")
        if self.kind not in ("ball", "cap"):
            raise ReproInputError(f"target kind must be 'ball' or 'cap'; got {self.kind!r}")
        if self.kind == "cap" and not np.allclose(np.linalg.norm(c, axis=1), 1.0):
            raise ReproInputError("cap centers must be unit vectors")

    @property
    def piece_volume(self) -> float:
        return cap_area(self.radius) if self.kind == "cap" else ball_volume(self.radius, len(self.centers[0]))

    @property
    def support_volume(self) -> float:
        return len(self.centers) * self.piece_volume

    @property
    def c(self) -> float:
        """Normalizing constant: 1 / (|union| + floor |space|) for disjoint pieces."""
        return 1.0 / (self.support_volume + self.floor * self.total_volume)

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
    """The Section V Brockett target: eight balls of radius 12.5 at {25, 75}^3 in [0, 100]^3."""
    q1, q3 = box / 4, 3 * box / 4
    centers = tuple((a, b, c) for a in (q1, q3) for b in (q1, q3) for c in (q1, q3))
    return UnionTarget(centers, radius, floor, box**3, "ball")


def sphere_caps(angular_radius: float = np.pi / 6) -> UnionTarget:
    """The Section V sphere target read as 'x_i^2 >= 0.75 for some i': caps of 30 deg at +-e_i."""
    centers = tuple(tuple(float(s) * e for e in row) for row in np.eye(3) for s in (1.0, -1.0))
    return UnionTarget(centers, angular_radius, 0.0, 4 * np.pi, "cap")
