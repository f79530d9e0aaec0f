"""The Space contract: what every state space provides, with one signature each.

A *space* is the manifold M (or domain Omega) of the paper together with its control vector
fields X_1..X_m (Section II) and its reference measure mu.  Grids (``repro.grid``, through
``repro.grid.discretize.discretize(space, resolution)``) and particles (``repro.particles``,
through the stepper of ``space.code``) are built from it; they never hard-code a field.

The members, by group (abstract unless a default is given):

* identity: ``name`` (the registered name), ``code`` (the named stepper code solvers dispatch
  on; default ``name``);
* dimensions: ``dim`` (N), ``ambient_dim`` (coordinates stored per point), ``m`` (fields),
  ``has_boundary`` (default True), ``homogeneous_dimension`` (Q of the Weyl law N(lam) ~ lam^{Q/2});
* fields: ``coords`` (sympy symbols of the ambient coordinates), ``symbolic_fields()`` (X_i as
  coefficient vectors), ``fields(x)`` (their values), ``divergences()`` (div_mu X_i; zero means
  X_i^* = -X_i for mu), ``symbolic_bracket(i, j)`` and ``bracket_rank(x, depth, nfields)``
  (defaults from ``repro.lie``), ``bracket_depth`` (the depth at which the brackets span TM);
* flow: ``flow(x, c)``, the exact time-1 flow of sum_i c_i X_i (eq. diffop);
* measure: ``volume`` (mu(M)), ``unnormalized_volume`` (the volume of the metric before any
  normalization; default ``volume``), ``quadrature(order)`` (a rule for mu),
  ``sample_uniform(rng, n)`` (draws from mu / mu(M)), ``contains(x)``, ``as_coords(x)`` (points in
  the coordinates of ``coords``; default the identity), ``test_functions()`` (smooth functions on
  M for the weak-form checks);
* spectrum: ``exact_spectrum(k)``, the k smallest eigenvalues of A_1^1 = -sum_i X_i^2 (zero flux
  on a boundary), or None if not known (default);
* hypotheses: ``hypotheses()``, the status of the paper's assumptions (asmp1, asmp2, chow);
* your own densities and the particle steps: ``ambient_box`` (a box of ambient coordinates around
  the space's points, where a ``FunctionTarget``'s grid form lives; default None), ``retract(x)``
  (the point of M an ambient point stands for; default the identity), ``lebesgue_box`` (whether mu
  is Lebesgue measure on that box; default False) and ``step_scale`` (the length L of the SDE's
  long-step warning; default pi).

``tests/test_space_contract.py`` checks every member on every registered space.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import sympy as sp

from ..lie import bracket, numeric_rank

Status = Literal["holds", "violated", "not checkable"]

#: the structural assumptions every space reports on (asmp1, asmp2 of Section II and Chow's condition)
ASSUMPTIONS = ("asmp1(1)", "asmp1(2)", "asmp1(3)", "asmp2(1)", "asmp2(2)", "chow")


@dataclass(frozen=True)
class HypothesisStatus:
    """Whether one of the paper's hypotheses (asmp1, asmp2, ...) holds on a space, and why."""

    name: str
    status: Status
    evidence: str


@dataclass(frozen=True)
class Space(ABC):
    """A state space with m control fields in ambient coordinates of dimension ``ambient_dim``."""

    name: str = field(init=False, default="space")

    # --- identity ---------------------------------------------------------------------------
    @property
    def code(self) -> str:
        """The stepper code the particle solvers dispatch on (``repro.particles.codes``); unique
        among the registered spaces.  Default: ``name``."""
        return self.name

    # --- dimensions -------------------------------------------------------------------------
    @property
    @abstractmethod
    def dim(self) -> int:
        """Manifold dimension N."""

    @property
    @abstractmethod
    def ambient_dim(self) -> int:
        """Number of coordinates used to store a point."""

    @property
    @abstractmethod
    def m(self) -> int:
        """Number of control vector fields."""

    @property
    def has_boundary(self) -> bool:
        """True for a domain with a boundary (zero flux), False for a closed manifold."""
        return True

    @property
    def ambient_box(self) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        """The box of ambient coordinates a grid form of a density covers (``FunctionTarget.grid``):
        a box around the space's points in 3 coordinates, or None where there is none."""
        return None

    #: whether the space's measure is Lebesgue measure on ``ambient_box`` (a box; the nilmanifold's domain)
    lebesgue_box = False

    @property
    def step_scale(self) -> float:
        """The length L that a particle step v sqrt(2 dt) is measured against (the SDE's step warning):
        pi (half a great circle; SO(3)'s largest rotation angle), the largest side of a box."""
        return float(np.pi)

    def retract(self, x: np.ndarray) -> np.ndarray:
        """The point of the space that an ambient point x (n, ambient_dim) of ``ambient_box`` stands
        for, where a grid form reads the density (the identity on a box)."""
        return x

    @property
    @abstractmethod
    def homogeneous_dimension(self) -> int:
        """Q with N(lam) ~ lam^{Q/2} (Weyl law of the sub-Laplacian): sum_k k (n_k - n_{k-1})
        over the ranks n_k of the brackets of depth < k (generic points)."""

    # --- fields and brackets ----------------------------------------------------------------
    @property
    @abstractmethod
    def coords(self) -> tuple[sp.Symbol, ...]:
        """The ambient coordinates (``ambient_dim`` sympy symbols) the symbolic members use."""

    @abstractmethod
    def symbolic_fields(self) -> list[sp.Matrix]:
        """X_1..X_m as coefficient column vectors in ``coords`` (eq. diffop)."""

    @abstractmethod
    def fields(self, x: np.ndarray) -> np.ndarray:
        """X_i at points ``x`` (n, ambient_dim): array (m, n, ambient_dim)."""

    @abstractmethod
    def divergences(self) -> list[sp.Expr]:
        """div_mu X_i for the reference measure, in ``coords`` (on M); all zero means every X_i is
        skew-adjoint for mu, so A_1^1 = sum_i X_i^* X_i = -sum_i X_i^2."""

    def symbolic_bracket(self, i: int = 0, j: int = 1) -> sp.Matrix:
        """[X_i, X_j] = X_i X_j - X_j X_i (operator bracket) in ``coords``."""
        X = self.symbolic_fields()
        return bracket(X[i], X[j], self.coords)

    @property
    @abstractmethod
    def bracket_depth(self) -> int:
        """The depth r at which X_1..X_m and their brackets to depth r span TM at every point
        (0: the fields alone span; Chow's condition holds when such an r exists)."""

    def bracket_rank(self, x: np.ndarray, depth: int = 1, nfields: int | None = None) -> np.ndarray:
        """Rank of span{X_1..X_k and their brackets to ``depth``} at each point (k = ``nfields``,
        default m): the Chow-Rashevsky condition of Section II."""
        X = self.symbolic_fields()[: nfields or self.m]
        return numeric_rank(X, self.coords, self.as_coords(x), depth=depth)

    # --- flow ---------------------------------------------------------------------------------
    @abstractmethod
    def flow(self, x: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Exact time-1 flow of sum_i c_i X_i from ``x`` (n, ambient_dim), c (n, m) or (1, m)."""

    # --- measure ------------------------------------------------------------------------------
    @property
    @abstractmethod
    def volume(self) -> float:
        """mu(M), the total reference measure of the densities."""

    @property
    def unnormalized_volume(self) -> float:
        """The volume of M for its natural metric, before any normalization (default ``volume``)."""
        return self.volume

    @abstractmethod
    def quadrature(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Points (n, ambient_dim) and weights (summing to ``volume``) of a rule for mu, exact for
        polynomials (or trigonometric polynomials) of a degree growing with ``order``."""

    @abstractmethod
    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n points drawn from the normalized reference measure mu / mu(M)."""

    @abstractmethod
    def contains(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask of points that lie in M."""

    def as_coords(self, x: np.ndarray) -> np.ndarray:
        """Points (in any storage the space accepts) as rows in ``coords`` (default: unchanged)."""
        return np.atleast_2d(np.asarray(x, dtype=np.float64))

    @abstractmethod
    def test_functions(self) -> tuple[sp.Expr, ...]:
        """Smooth functions on M in ``coords`` (at least two, not constant), vanishing with their
        first derivatives on the boundary if there is one: int (X_i f) g + f (X_i g) + div_i f g
        dmu = 0 holds for them exactly (the weak form of ``divergences``)."""

    # --- spectrum and hypotheses ------------------------------------------------------------
    def exact_spectrum(self, k: int) -> np.ndarray | None:
        """The k smallest eigenvalues of A_1^1 = -sum_i X_i^2 (ascending, with multiplicity, zero
        flux on a boundary), or None when they are not known in closed form (default)."""
        return None

    @abstractmethod
    def hypotheses(self) -> tuple[HypothesisStatus, ...]:
        """The paper's structural assumptions (``ASSUMPTIONS``) on this space, with evidence."""
