"""What every state space provides: control fields, exact flows, measure, sampling, brackets.

A *space* is the manifold M (or domain Omega) of the paper together with its control vector
fields X_1..X_m (Section II).  Grids (repro.grid) and particles (repro.particles) are built from
it; they never hard-code a field.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

Status = Literal["holds", "violated", "not checkable"]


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

    @abstractmethod
    def fields(self, x: np.ndarray) -> np.ndarray:
        """X_i at points ``x`` (n, ambient_dim): array (m, n, ambient_dim)."""

    @abstractmethod
    def flow(self, x: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Exact time-1 flow of sum_i c_i X_i from ``x`` (n, ambient_dim), c (n, m)."""

    @property
    @abstractmethod
    def volume(self) -> float:
        """Total measure of the space (the reference measure of the densities)."""

    @abstractmethod
    def sample_uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n points drawn from the normalized reference measure."""

    @abstractmethod
    def contains(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask of points inside the space."""

    @abstractmethod
    def bracket_rank(self, x: np.ndarray) -> np.ndarray:
        """Numeric rank of span{X_1, X_2, [X_1, X_2]} at each point (Chow condition)."""

    @abstractmethod
    def hypotheses(self) -> tuple[HypothesisStatus, ...]:
        """The paper's structural assumptions (asmp1, asmp2) on this space, with evidence."""

    @property
    def has_boundary(self) -> bool:
        return True
