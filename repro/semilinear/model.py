"""The closed loop of Section IV, eq. (clpPDEdsicon), on a weighted graph.

    (y_1)_t = -A y_1 - F_1(y_2) y_1 + F_2(y_2) y_2,
    (y_2)_t =          F_1(y_2) y_1 - F_2(y_2) y_2,       F_i(y_2) = r_i(y_2 - y^d),

with A = A_1^1 (zero flux on the box faces, none on a closed manifold).  y_1 is the density of
moving agents, y_2 that of stopped ones; only y_1 diffuses.  The target equilibrium is
(0, y^d).  Node arrays only: nothing here knows which space produced the graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from ..errors import ReproInputError, as_float_array, require_density
from ..grid.graph import WeightedGraph
from ..grid.norms import l1
from ..grid.operator import GeneratorA, assemble
from .reactions import Reaction


@lru_cache(maxsize=16)
def plain_operator(graph: WeightedGraph) -> GeneratorA:
    """A_1^1 of ``graph``, assembled once per graph and shared by every closed loop on it (eq. clpPDEdsicon)."""
    return assemble(graph)


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """Configuration of eq. clpPDEdsicon: grid, target node values y^d, r_1 (left), r_2 (right).

    ``operator`` defaults to A_1^1 of ``graph``; negative controls pass a broken one (any object
    with ``graph``, ``matrix`` and ``rate``, as used by :func:`repro.grid.stepping.exp_step`).
    ``unit_mass=False`` admits a target whose integral is not 1 (a negative control).
    """

    graph: WeightedGraph
    yd: np.ndarray
    r1: Reaction
    r2: Reaction
    operator: GeneratorA | None = None
    unit_mass: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.graph, WeightedGraph):
            raise ReproInputError(f"graph must be a WeightedGraph; got {type(self.graph).__name__}")
        if self.unit_mass:
            yd = require_density("target y^d", self.yd, self.graph.w)
        else:
            yd = as_float_array("target y^d", self.yd, (self.graph.n,))
            if yd.min() < 0:
                raise ReproInputError(f"target y^d must be nonnegative; its minimum is {yd.min():.6g}")
        for name, r, side in (("r_1", self.r1, "left"), ("r_2", self.r2, "right")):
            if not isinstance(r, Reaction):
                raise ReproInputError(f"{name} must be a Reaction; got {type(r).__name__}")
            if r.side != side:
                raise ReproInputError(f"{name} must act on the {side} half-line (side={side!r}); got side={r.side!r}")
        object.__setattr__(self, "yd", np.array(yd, dtype=np.float64))
        if self.operator is None:
            object.__setattr__(self, "operator", plain_operator(self.graph))

    @property
    def n(self) -> int:
        return self.graph.n

    @property
    def one_sided(self) -> bool:
        """Both r_i vanish off their half-lines (then the exact per-node reaction applies)."""
        return self.r1.one_sided and self.r2.one_sided

    @cached_property
    def rate_bound(self) -> float:
        """c = max(sup r_1, sup r_2): the bound ||a_i(t)||_inf <= c of lem:linfbnd for a_i = F_i(y_2)."""
        return float(max(self.r1.bound, self.r2.bound))

    def F1(self, y2: np.ndarray) -> np.ndarray:
        """F_1(y_2) = r_1(y_2 - y^d) (eq. reacp): the stopping rate of moving agents."""
        return self.r1(y2 - self.yd)

    def F2(self, y2: np.ndarray) -> np.ndarray:
        """F_2(y_2) = r_2(y_2 - y^d): the restarting rate of stopped agents."""
        return self.r2(y2 - self.yd)

    def rhs(self, y1: np.ndarray, y2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The right-hand side of eq. clpPDEdsicon at (y_1, y_2)."""
        y1 = as_float_array("y_1", y1, (self.n,))
        y2 = as_float_array("y_2", y2, (self.n,))
        q = self.F1(y2) * y1 - self.F2(y2) * y2
        return -(self.operator.matrix @ y1) - q, q

    @property
    def equilibrium(self) -> tuple[np.ndarray, np.ndarray]:
        """The target equilibrium (0, y^d)."""
        return np.zeros(self.n), self.yd.copy()

    def mass(self, y1: np.ndarray, y2: np.ndarray) -> float:
        """||y||_1 = int y_1 + int y_2 for y >= 0."""
        return self.graph.integrate(y1) + self.graph.integrate(y2)

    def distance(self, y1: np.ndarray, y2: np.ndarray) -> float:
        """||y - y^d||_1 = ||y_1||_1 + ||y_2 - y^d||_1 (the norm of the L^1 stability theorems)."""
        return l1(self.graph, y1) + l1(self.graph, y2 - self.yd)

    def deficit(self, y2: np.ndarray) -> np.ndarray:
        """(y^d - y_2)_+ (eq. moneq1)."""
        return np.maximum(self.yd - y2, 0.0)

    def excess(self, y2: np.ndarray) -> np.ndarray:
        """(y_2 - y^d)_+ = -(y^d - y_2)_- (eq. moneq2, prop:posytwo)."""
        return np.maximum(y2 - self.yd, 0.0)
