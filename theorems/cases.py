"""The spaces the checks run on, each with its grids at check and refinement resolutions.

A *case* bundles a space, a builder ``build(resolution)`` and the resolutions the checks use,
plus the broken grids the negative controls need.  Other modules add cases (the sphere and
SO(3)) with :func:`register_case`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable

import numpy as np
import scipy.sparse as sps

from repro.errors import require_choice
from repro.grid.builders import euclidean_box_graph, heisenberg_lattice
from repro.grid.graph import WeightedGraph
from repro.spaces import Space, get_space


@dataclass(frozen=True, eq=False)
class Case:
    """A space with its grids; ``resolution`` is cells per side (Euclidean) or 1/h (lattices)."""

    name: str
    space: Space
    builder: Callable[[int], WeightedGraph]
    check_resolution: int
    refinements: tuple[int, ...]
    #: a grid of the same space whose fields do not bracket-generate (negative control of chow)
    degenerate_builder: Callable[[int], WeightedGraph]
    #: exact reference eigenvalues of A_1^1 (ascending, with multiplicity), if known
    exact_eigenvalues: Callable[[int], np.ndarray] | None = None
    #: "homogeneous dimension" Q of the sub-Riemannian structure (Weyl law N(lam) ~ lam^{Q/2})
    homogeneous_dimension: int = 3
    extra: dict[str, Any] = field(default_factory=dict)
    _cache: dict = field(default_factory=dict, repr=False)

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


def _euclidean_case() -> Case:
    box = get_space("euclidean")

    def x1_only(n: int) -> WeightedGraph:
        g = euclidean_box_graph(box, n)
        d = np.abs(g.points[g.C.nonzero()[0]] - g.points[g.C.nonzero()[1]])
        along_x1 = (d[:, 1] < 1e-12) & (d[:, 2] < 1e-12)
        r, c = g.C.nonzero()
        C = sps.csr_matrix((np.asarray(g.C[r, c]).ravel() * along_x1, (r, c)), shape=g.C.shape)
        return g.with_conductances(C, name=g.name + "-x1-only")

    def exact(k: int) -> np.ndarray:
        L = np.asarray(box.lengths)
        n = np.arange(0, 12)
        lam = sorted((np.pi**2) * ((a / L[0]) ** 2 + (b / L[1]) ** 2 + (c / L[2]) ** 2) for a in n for b in n for c in n)
        return np.asarray(lam[:k])

    return Case("euclidean", box, lambda n: euclidean_box_graph(box, n), 8, (6, 12, 24), x1_only, exact, 3)


def _heisenberg_case() -> Case:
    box = get_space("heisenberg")
    return Case("heisenberg", box, lambda r: heisenberg_lattice(box, 1.0 / r), 8, (6, 12, 24),
                lambda r: heisenberg_lattice(box, 1.0 / r, edges="two", boundary="drop"), None, 4)


def _sphere_case() -> Case:
    """S^2: polar grid about e1 (n rows, 2n columns, polar caps); 16 rows = 450 nodes for the checks."""
    from repro.grid.manifold_builders import sphere_grid

    sphere = get_space("sphere")
    from repro.targets import sphere_caps

    def caps_on(g: WeightedGraph) -> np.ndarray:  # the paper's six 30-degree caps, normalized on the grid
        return sphere_caps().normalize_on(g.w, g.points)

    return Case("sphere", sphere, lambda n: sphere_grid(sphere, n), 16, (8, 16, 32, 64),
                lambda n: sphere_grid(sphere, n, variant="latitude"),
                sphere.exact_spectrum, 2,
                {"weyl": "N(lam) ~ (lam/2) log lam (Grushin-type: rank drops on x1 = 0)", "paper_target": caps_on})


def _so3_case() -> Case:
    """SO(3): Euler-angle grid (n beta-rows, 2n gamma-columns, 2n^2 alpha-nodes); n = 4: 1024 nodes."""
    from repro.grid.manifold_builders import so3_grid
    from repro.spaces.so3 import paper_target

    def target_on(g: WeightedGraph) -> np.ndarray:  # c (A11^2 + A22^2 + A33^2), zero at 8 rotations
        y = paper_target(g.points)
        return y / g.integrate(y)

    so3 = get_space("so3")
    return Case("so3", so3, lambda n: so3_grid(so3, n), 4, (4, 6, 8),
                lambda n: so3_grid(so3, n, variant="meridian"),
                so3.exact_spectrum, 4, {"paper_target": target_on})


CASES: dict[str, Callable[[], Case]] = {"euclidean": _euclidean_case, "heisenberg": _heisenberg_case,
                                        "sphere": _sphere_case, "so3": _so3_case}
BOXES = ("euclidean", "heisenberg")
#: cases of the compact manifolds are added here by their modules (see ``register_case``)


def register_case(name: str, factory: Callable[[], Case]) -> None:
    CASES[name] = factory
    get_case.cache_clear()


@lru_cache(maxsize=None)
def get_case(name: str) -> Case:
    require_choice("space", name, CASES)
    return CASES[name]()
