"""The comparison the paper states but does not show (Section IV introduction): for a target
that vanishes on a region, the linear model of Section III needs a floor delta (f >= delta c > 0),
while the semilinear model stabilizes y^d itself.

Both start from the uniform density with every agent moving.  Reported at equal times:
* the L^1 error of the density of all agents against y^d: ||y(t) - y^d||_1 for the linear
  model (y_t = -A_a^b y, a = 1/f_delta, b by the feedback law), ||y_1 + y_2 - y^d||_1 for the
  semilinear model (and its pair distance ||y_1||_1 + ||y_2 - y^d||_1 of the L^1 theorems);
* the mass fraction still moving: 1 for the linear model, int y_1 for the semilinear one;
* the linear model's floor-limited error ||f_delta - y^d||_1 (its limit as t -> inf).

The linear model is solved exactly from the dense symmetric pencil of A_a^b (no time step); the
semilinear model by the Strang solver.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import ReproInputError, require_count, require_positive_scalar
from ..feedback import pair
from ..grid.builders import euclidean_box_graph
from ..grid.norms import l1
from ..grid.operator import assemble
from ..spaces import get_space
from ..targets import UnionTarget
from ..timegrid import time_grid
from .model import ClosedLoop
from .reactions import PaperLinear
from .solver import solve

COLUMNS = ("model", "floor", "t", "l1_error", "pair_distance", "moving_fraction", "floor_limited_error")


@dataclass(frozen=True)
class ComparisonConfig:
    """Grid, target (two balls, zero elsewhere), floors of the linear model, gains, record times."""

    resolution: int = 12
    centers: tuple[tuple[float, float, float], ...] = ((0.3, 0.3, 0.3), (0.72, 0.7, 0.68))
    radius: float = 0.2
    floors: tuple[float, ...] = (0.1, 0.01, 0.001)
    law: str = "diffusion"
    k: float = 20.0
    beta: float = 200.0
    times: tuple[float, ...] = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
    dt: float = 0.1

    def __post_init__(self) -> None:
        require_count("resolution", self.resolution, 2)
        require_positive_scalar("radius", self.radius)
        require_positive_scalar("k", self.k)
        require_positive_scalar("beta", self.beta)
        require_positive_scalar("dt", self.dt)
        if not self.floors or min(self.floors) <= 0:
            raise ReproInputError("floors must be a non-empty list of positive numbers")
        time_grid(self.times, "times", strict=True)


def _linear_run(graph, f: np.ndarray, law: str, y0: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Exact y(t) = exp(-t A_a^b) y0 from the pencil (L, W/a): A phi = lam phi, phi^T (W a) phi = I."""
    p = pair(law, f)
    op = assemble(graph, p.a, p.b)
    L, m = op.pencil()
    lam, psi = sla.eigh(L.toarray(), np.diag(m))  # L psi = lam (W/a) psi, psi = a phi
    coef = psi.T @ (graph.w * y0)  # components of a y0 ... in the (W/a)-orthonormal basis
    with np.errstate(under="ignore"):
        Z = (psi * np.exp(-np.outer(times, np.maximum(lam, 0.0)))[:, None, :]) @ coef
    return Z / p.a  # y = z / a


def comparison_table(config: ComparisonConfig = ComparisonConfig()):
    """The comparison as a pandas DataFrame with the columns of :data:`COLUMNS`."""
    import pandas as pd

    box = get_space("euclidean")
    g = euclidean_box_graph(box, config.resolution)
    ball = UnionTarget(config.centers, config.radius, 0.0, box.volume)
    yd = ball.normalize_on(g.w, g.points)
    y0 = np.full(g.n, 1.0 / g.total_volume)
    times = np.asarray(config.times, dtype=float)
    rows = []
    for delta in config.floors:
        f = UnionTarget(config.centers, config.radius, delta, box.volume).normalize_on(g.w, g.points)
        Y = _linear_run(g, f, config.law, y0, times)
        for t, y in zip(times, Y):
            err = l1(g, y - yd)
            rows.append(("linear", delta, t, err, float("nan"), 1.0, l1(g, f - yd)))
    model = ClosedLoop(g, yd, PaperLinear("left", config.k, config.beta), PaperLinear("right", config.k, config.beta))
    tr = solve(model, y0, np.zeros(g.n), times, config.dt)
    for t, a, b in zip(tr.t, tr.y1, tr.y2):
        rows.append(("semilinear", float("nan"), t, l1(g, a + b - yd), model.distance(a, b), g.integrate(a), 0.0))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def write_table(path, config: ComparisonConfig = ComparisonConfig()):
    """Write the comparison table as CSV with its provenance sidecar (repro.provenance.write_csv)."""
    from ..provenance import write_csv

    frame = comparison_table(config)
    return write_csv(path, frame, config=asdict(config), seeds=None,
                     command="python -c 'from repro.semilinear.compare import write_table; write_table(\"data/semilinear_vs_linear.csv\")'")
