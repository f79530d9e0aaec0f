"""Sweepable tasks of the linear model y_t = -A_a^b y (eq. Mainsysan) on the box grids.

The target is the Section V Brockett target (eight balls of radius 12.5 at {25, 75}^3 in
[0, 100]^3, ``repro.targets.brockett_balls``) carried affinely onto the chosen box, with floor
delta: y^d = c (1_union + delta), normalized by grid quadrature.  A feedback law of Section III
(``repro.feedback``) turns it into the pair (a, b) = (1/y^d, b(a)) of A_a^b, whose equilibrium
is y^d (thm:stablin).

* ``linear-gap``: lambda_1 of A_a^b, the rate of thm:stablin, on a grid of ``cells`` per side.
* ``linear-decay``: a random initial density y_0 (i.i.d. uniform node values, normalized; drawn
  from the task's seed) is advanced to time T by uniformization (``exp_step``); reports the L1
  and L^2_a distances to the discrete equilibrium and the margin of the bound
  ||y_T - f||_a <= exp(-lambda_1 T) ||y_0 - f||_a of thm:stablin.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ReproInputError, require_memory
from ..feedback import LAWS, pair
from ..grid.discretize import discretize
from ..grid.graph import WeightedGraph
from ..grid.norms import l1
from ..grid.operator import GeneratorA, assemble
from ..grid.spectrum import low_spectrum
from ..grid.stepping import exp_step
from ..spaces import get_space
from ..targets import brockett_balls
from .tasks import Param, task

BOXES = ("euclidean", "heisenberg")

PARAMS = {
    "space": Param(str, "euclidean", "box space (repro.spaces)", choices=BOXES),
    "cells": Param(int, 8, "grid resolution: cells per side (Euclidean) or 1/h (Heisenberg lattice)", minimum=2),
    "law": Param(str, "diffusion", "feedback law of Section III", choices=LAWS),
    "delta": Param(float, 0.1, "floor of the target, y^d = c (1_union + delta)", positive=True),
}


def box_grid(space: str, cells: int) -> WeightedGraph:
    """The grid of the box ``space`` at resolution ``cells`` (``repro.grid.discretize``)."""
    return discretize(get_space(space), cells)


def box_target(space: str, graph: WeightedGraph, delta: float) -> np.ndarray:
    """Node values of the Brockett target with floor ``delta`` carried onto the box ``space``.

    The grid must resolve the target: some node inside the balls and some outside them.  A
    grid whose nodes all lie in the balls (cells = 2 puts one node at each centre) sees a
    uniform target, without its floor, so its gap, rate and ratio (1 instead of 1 + 1/delta)
    would be those of another problem; it is refused like a grid that misses the balls.
    """
    box = get_space(space)
    unit = 100.0 * (graph.points - np.asarray(box.lo)) / box.lengths
    target = brockett_balls(floor=delta)
    inside = int(target.indicator(unit).sum())
    if inside == 0:
        raise ReproInputError(f"no node of the {graph.name} grid lies in the target's balls; refine the grid (cells)")
    if inside == graph.n:
        raise ReproInputError(f"every node of the {graph.name} grid lies in the target's balls, so the floor "
                              f"delta = {delta:g} is not on the grid (max/min y^d = 1, not 1 + 1/delta = "
                              f"{1 + 1 / delta:.6g}); refine the grid (cells)")
    return target.normalize_on(graph.w, unit)


#: largest grid whose gap is computed densely; above it, LOBPCG.  Not shift-invert Lanczos: its
#: ARPACK start vector comes from fresh OS entropy, so repeated runs differ in the last bits.
DENSE_MAX = 1500


def gap_of(op: GeneratorA) -> float:
    """lambda_1 of A_a^b by a route that repeats bit for bit (dense, or LOBPCG whose AMG
    set-up draws from numpy's global stream, which the sweep runner seeds per task)."""
    return low_spectrum(op, k=2, method="dense" if op.graph.n <= DENSE_MAX else "lobpcg").gap


#: peak bytes per node of a linear task: the grid, A_a^b and the gap's eigen-solve (LOBPCG with AMG: about
#: 7 GB measured on the 4.2e6-node Brockett lattice at h = 1/64, 1.7 kB per node)
TASK_BYTES_PER_NODE = 2048.0


def grid_nodes(space: str, cells: int) -> float:
    """The node count of ``box_grid(space, cells)``, from the parameters alone (nothing is built)."""
    L = get_space(space).lengths
    if space == "heisenberg":  # (L1 / h) (L2 / h) columns of about L3 / h^2 nodes, h = 1 / cells
        return float(L[0] * cells) * float(L[1] * cells) * (float(L[2]) * float(cells) ** 2 + 1.0)
    return float(cells) ** len(L)


def linear_budget(params: dict) -> None:
    """Refuse a grid whose build and eigen-solve would exceed the memory budget (before anything is built)."""
    nodes = grid_nodes(params["space"], params["cells"])
    require_memory(f"cells = {params['cells']} on the {params['space']} box ({nodes:.3g} nodes: the grid, A_a^b "
                   "and the gap's eigen-solve)", nodes * TASK_BYTES_PER_NODE, "take fewer cells")


def linear_operator(params: dict) -> tuple[GeneratorA, np.ndarray]:
    """A_a^b for the task's target and law, and the target node values y^d."""
    linear_budget(params)
    g = box_grid(params["space"], params["cells"])
    yd = box_target(params["space"], g, params["delta"])
    fb = pair(params["law"], yd)
    return assemble(g, fb.a, fb.b), yd


@task("linear-gap", params=PARAMS, outputs=("gap", "nodes", "rate", "target_ratio"), version="1", kernels=("grid",),
      budget=linear_budget)
def linear_gap(params: dict, seed: np.random.SeedSequence) -> dict[str, float]:
    """Spectral gap lambda_1 of A_a^b for the floored Brockett target under a feedback law (thm:stablin).

    Deterministic: the seed is not used.  ``rate`` is max_i (A_a^b)_ii, ``target_ratio`` is
    max y^d / min y^d over the nodes, which is 1 + 1/delta on every grid that resolves the
    target (``box_target`` refuses the others).
    """
    op, yd = linear_operator(params)
    return {"gap": gap_of(op), "nodes": float(op.graph.n), "rate": op.rate,
            "target_ratio": float(yd.max() / yd.min())}


@task("linear-decay", params={**PARAMS, "T": Param(float, 0.05, "final time", positive=True)},
      outputs=("l1_0", "l1_T", "l2a_0", "l2a_T", "gap", "log_margin", "mass_defect", "min_density"), version="1",
      kernels=("grid",), budget=linear_budget)
def linear_decay(params: dict, seed: np.random.SeedSequence) -> dict[str, float]:
    """Distance to the target at time T from a random initial density drawn with the task's seed (thm:stablin).

    ``log_margin`` = log(||y_T - f||_a / ||y_0 - f||_a) + lambda_1 T, which thm:stablin bounds
    by 0; ``mass_defect`` = |sum w y_T - 1| and ``min_density`` = min y_T (exact positivity).
    """
    op, _ = linear_operator(params)
    g = op.graph
    rng = np.random.default_rng(seed)
    u = rng.random(g.n)
    y0 = u / g.integrate(u)
    f = op.equilibrium
    yT = exp_step(op, y0, params["T"])
    gap = gap_of(op)
    e0, eT = op.norm(y0 - f), op.norm(yT - f)
    return {"l1_0": l1(g, y0 - f), "l1_T": l1(g, yT - f), "l2a_0": e0, "l2a_T": eT, "gap": gap,
            "log_margin": math.log(eT / e0) + gap * params["T"], "mass_defect": abs(g.integrate(yT) - 1.0),
            "min_density": float(yT.min())}
