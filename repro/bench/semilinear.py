"""Semilinear-model benchmark: wall time per unit of model time of the Strang solver on a grid of
at least 10^5 nodes, against the linear model's step on the same grid (same run, same dt).

Baseline: the linear model y_t = -A_a^b y of Section III for the same target with floor 0.1 and
the diffusion law (a = b = 1/f), stepped by exp_step with the same dt.  Also reported: the pure
diffusion step exp(-dt A_1^1) on y_1, the semilinear solver's own diffusion part, so the
reaction's share is visible.
"""

from __future__ import annotations

import time

import numpy as np

from ..feedback import pair
from ..grid.builders import euclidean_box_graph
from ..grid.operator import assemble
from ..grid.stepping import exp_step
from ..semilinear.model import ClosedLoop
from ..semilinear.reactions import PaperLinear
from ..semilinear.solver import solve
from ..spaces import get_space
from ..targets import UnionTarget
from . import BenchRecord, benchmark

DT = 0.01


def _per_unit_time(fn, model_time: float, repeat: int) -> float:
    fn()  # warm up (compilation, caches)
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best / model_time


@benchmark("semilinear")
def semilinear_benchmarks(quick: bool = False) -> list[BenchRecord]:
    n = 16 if quick else 47  # 47^3 = 103,823 nodes
    steps = 2 if quick else 3
    box = get_space("euclidean")
    g = euclidean_box_graph(box, n)
    centers = ((0.3, 0.3, 0.3), (0.72, 0.7, 0.68))
    yd = UnionTarget(centers, 0.2, 0.0, box.volume).normalize_on(g.w, g.points)
    model = ClosedLoop(g, yd, PaperLinear("left", 20.0, 200.0), PaperLinear("right", 20.0, 200.0))
    rng = np.random.default_rng(np.random.SeedSequence([5, 1]))
    y = rng.random(g.n)
    y /= g.integrate(y)
    T = steps * DT
    semi = _per_unit_time(lambda: solve(model, 0.5 * y, 0.5 * y, [T], DT), T, 3)

    f = UnionTarget(centers, 0.2, 0.1, box.volume).normalize_on(g.w, g.points)
    p = pair("diffusion", f)
    lin_op = assemble(g, p.a, p.b)

    def linear():
        v = y
        for _ in range(steps):
            v = exp_step(lin_op, v, DT)

    lin = _per_unit_time(linear, T, 3)

    def diffusion():
        v = y
        for _ in range(steps):
            v = exp_step(model.operator, v, DT)

    dif = _per_unit_time(diffusion, T, 3)
    notes = {"nodes": g.n, "dt": DT, "model_time_per_round": T, "uniformization_rate_A11": model.operator.rate,
             "uniformization_rate_linear": lin_op.rate, "diffusion_only_seconds_per_unit_time": dif,
             "semilinear_over_diffusion_only": semi / dif}
    return [BenchRecord("semilinear strang per unit model time", semi, "s / model time", lin, semi / lin,
                        "linear model exp_step (floor 0.1, diffusion law), same grid and dt",
                        "report (the reaction is per-node closed form; cost set by the diffusion rate)", notes)]
