"""The spaces the checks run on, each with its grids at check and refinement resolutions.

A *case* is a registered space (``repro.spaces.SPACES``) with its discretization
(``repro.grid.discretize``): the grid at the checks' resolution, a refinement ladder and the
degenerate grid the negative controls of ``chow`` need.  Every registered space is a case, so a
check registered for all spaces (``spaces="*"``) runs on a newly registered space by itself.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Callable

import numpy as np

from repro.grid.discretize import Discretization, discretization, discretize
from repro.grid.graph import WeightedGraph
from repro.spaces import SPACES, Space, get_space


@dataclass(frozen=True, eq=False)
class Case:
    """A space with its grids; what ``resolution`` means is the space's (``repro.grid.discretize``)."""

    name: str
    space: Space
    _cache: dict = field(default_factory=dict, repr=False)

    @cached_property
    def discretization(self) -> Discretization:
        return discretization(self.space)

    @property
    def check_resolution(self) -> int:
        return self.discretization.check_resolution

    @property
    def refinements(self) -> tuple[int, ...]:
        return self.discretization.refinements

    def builder(self, resolution: int) -> WeightedGraph:
        """The space's grid at ``resolution`` (not cached)."""
        return discretize(self.space, resolution)

    def degenerate_builder(self, resolution: int) -> WeightedGraph:
        """A grid of the same space whose fields do not bracket-generate (negative control of chow)."""
        return discretize(self.space, resolution, degenerate=True)

    def grid(self, resolution: int | None = None) -> WeightedGraph:
        r = self.check_resolution if resolution is None else resolution
        if r not in self._cache:
            self._cache[r] = self.builder(r)
        return self._cache[r]

    @property
    def graph(self) -> WeightedGraph:
        return self.grid()

    def degenerate(self) -> WeightedGraph:
        key = ("degenerate", self.check_resolution)
        if key not in self._cache:
            self._cache[key] = self.degenerate_builder(self.check_resolution)
        return self._cache[key]

    @property
    def exact_eigenvalues(self) -> Callable[[int], np.ndarray] | None:
        """The exact eigenvalues of A_1^1 (``Space.exact_spectrum``), or None if not known."""
        return self.space.exact_spectrum if self.space.exact_spectrum(1) is not None else None

    @property
    def homogeneous_dimension(self) -> int:
        return self.space.homogeneous_dimension


class _Cases(Mapping[str, Callable[[], Case]]):
    """One case factory per registered space (a live view of ``repro.spaces.SPACES``)."""

    def __getitem__(self, name: str) -> Callable[[], Case]:
        SPACES.lookup(name)
        return lambda: Case(name, get_space(name))

    def __iter__(self) -> Iterator[str]:
        return iter(SPACES)

    def __len__(self) -> int:
        return len(SPACES)


CASES: Mapping[str, Callable[[], Case]] = _Cases()
#: the checks that need a box (faces, a Lebesgue measure on a coordinate box)
BOXES = ("euclidean", "heisenberg")


@lru_cache(maxsize=None)
def get_case(name: str) -> Case:
    return CASES[name]()
