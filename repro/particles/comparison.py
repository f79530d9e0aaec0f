"""The grid solver and the particle SDE of one linear model, read on the same cells (eqs. Mainsysan, SDEhol).

Both solve y_t = -A_a^b y with a = 1/f and b by the feedback law (``repro.feedback``), whose
equilibrium is the target f (thm:stablin), for any target of ``repro.targets`` on a 3-d box:

* the grid: y(s) = exp(-s A_a^b) y0 (``repro.grid.operator.assemble``, ``repro.grid.stepping.exp_step``)
  on a grid of the space, with f and y0 their cell averages (``cell_average``);
* the particles: N agents of the reflected SDE (``repro.particles.sde.simulate``) started i.i.d. from y0.

**Time.**  The SDE with diffusion scale D (``SDEConfig.D``: v = D sqrt(a b), u_i = D^2 (a X_i b -
b X_i a) / 2, ``repro.particles.coefficients``) has the forward operator -D^2 A_a^b: the SDE at time
t is the grid at s = D^2 t.  The times given and reported are the SDE's; ``grid_times`` are D^2 t.
This is the convention of ``repro.examples.run``, whose clock is the SDE's and whose D carries the
target's scale (the Brockett run takes the SDE's D = cfg.D c, so that v = D / y^d = cfg.D in the balls).

**Cells.**  Both solutions are read on the particles' L1 cells (a regular n^3 grid of the box): the
grid solution projected onto them (``project_onto_cells``), the agents' histogram, and the target's
masses p (``cell_masses``).  The three curves are

* ``grid_l1`` = sum_c |P_c(t) - p_c|: the grid's error on these cells; its limit is the grid's
  discretization error of f (the grid's cell averages of f, read on other cells);
* ``particle_l1`` = sum_c |n_c / N - p_c| (eq. (L1) of Section V); its limit is the sampling floor,
  the mean of the same estimator for N i.i.d. draws from p (``sampling_floor``, exact);
* ``between_l1`` = sum_c |n_c / N - P_c(t)|: the particles against the grid, beside
  ``between_floor``, the sampling floor of N draws from P(t).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ReproInputError, as_float_array, require_choice, require_count
from ..feedback import pair
from ..grid.discretize import discretize
from ..grid.graph import WeightedGraph
from ..grid.operator import DEFAULT_MEAN, MEANS, assemble
from ..grid.stepping import exp_step
from ..spaces import Space
from ..timegrid import time_grid
from .coefficients import sample
from .ensemble import GridCells, cell_average, cell_masses, project_onto_cells, regular_cells, sampling_floor
from .rng import Streams
from .sde import SDEConfig, simulate


@dataclass(frozen=True)
class ComparisonConfig:
    """SDE snapshot ``times`` (multiples of ``dt``), the SDE's ``D``, ``law`` and ``scheme``, ``n_agents``,
    the grid's ``resolution`` (``discretize``; None: the checks' resolution), ``cells`` per side of the
    L1 histogram, and the ``seed`` of the agents' streams.

    Parameters
    ----------
    times : tuple of float
        The SDE's snapshot times, strictly increasing multiples of ``dt`` (the grid's are D^2 t).
    dt : float
        The SDE's time step.
    D : float, optional
        The SDE's diffusion scale.
    law : str, optional
        The feedback law, for both solvers.
    scheme : str, optional
        The SDE's scheme.
    n_agents : int, optional
        The number N of agents.
    resolution : int, optional
        The grid's resolution (None: the checks' resolution).
    cells : int, optional
        The L1 cells per side.
    seed : int, optional
        The seed of the agents' streams.
    mean : str, optional
        The grid's edge mean b_ij (``repro.grid.operator.MEANS``; default ``DEFAULT_MEAN``).
    """

    times: tuple[float, ...]
    dt: float
    D: float = 1.0
    law: str = "diffusion"
    scheme: str = "heun"
    n_agents: int = 20_000
    resolution: int | None = None
    cells: int = 8
    seed: int = 0
    mean: str = DEFAULT_MEAN

    def __post_init__(self) -> None:
        require_choice("mean for b_ij", self.mean, MEANS)
        SDEConfig(dt=self.dt, D=self.D, law=self.law, scheme=self.scheme)  # validates them
        object.__setattr__(self, "times", tuple(float(t) for t in time_grid(self.times, "snapshot times",
                                                                              strict=True)))
        require_count("number of agents", self.n_agents)
        require_count("L1 cells per side", self.cells)
        if self.resolution is not None:
            require_count("grid resolution", self.resolution)

    @property
    def sde(self) -> SDEConfig:
        return SDEConfig(dt=self.dt, D=self.D, law=self.law, scheme=self.scheme)


@dataclass(frozen=True, eq=False)
class SolverComparison:
    """The two solvers' L1 curves on the same cells (module docstring), at the SDE times ``times``.

    Attributes
    ----------
    times : numpy.ndarray
        The SDE's times t (``grid_times`` = D^2 t).
    p : numpy.ndarray
        The target's mass in each cell.
    grid_masses, counts : numpy.ndarray
        (times, cells): the grid solution projected onto the cells, and the agents' histogram.
    grid_l1, particle_l1, between_l1 : numpy.ndarray
        The L1 distances of the grid to the target, of the agents to the target, and of the agents
        to the grid, at each time.
    floor : float
        The sampling floor: the mean L1 distance of N i.i.d. draws from ``p``.
    between_floor : numpy.ndarray
        The sampling floor of N i.i.d. draws from the projected grid solution, at each time.
    meta : dict
        The grid's nodes, the cells, the law, the scheme, dt and the wall times of both solvers.
    """

    times: np.ndarray
    D: float
    n_agents: int
    p: np.ndarray  # the target's mass in each cell
    grid_masses: np.ndarray  # (times, cells): the grid solution projected onto the cells
    counts: np.ndarray  # (times, cells): the agents' histogram
    grid_l1: np.ndarray
    particle_l1: np.ndarray
    between_l1: np.ndarray
    floor: float  # mean L1 of N i.i.d. draws from p
    between_floor: np.ndarray  # mean L1 of N i.i.d. draws from the projected grid solution
    meta: dict = field(default_factory=dict)

    @property
    def grid_times(self) -> np.ndarray:
        """The grid's times s = D^2 t (the SDE's forward operator is -D^2 A_a^b)."""
        return self.D**2 * self.times

    def table(self) -> str:
        """The curves as text, one line per time."""
        rows = [f"{'t (SDE)':>9} {'s = D^2 t':>11} {'grid L1':>9} {'particle L1':>12} {'between':>9} "
                f"{'floor':>7}"]
        for k, t in enumerate(self.times):
            rows.append(f"{t:9.4g} {self.grid_times[k]:11.4g} {self.grid_l1[k]:9.4f} {self.particle_l1[k]:12.4f} "
                        f"{self.between_l1[k]:9.4f} {self.floor:7.4f}")
        return "\n".join(rows)


def compare_curves(times, D: float, p, grid_masses, counts, meta: dict | None = None) -> SolverComparison:
    """The L1 curves of a grid solution (its masses ``grid_masses`` (T, cells) on the cells) and of a
    particle histogram (``counts`` (T, cells), N agents each) against the target's cell masses ``p``."""
    t = as_float_array("times", times)
    p = as_float_array("target cell masses p", p)
    P = as_float_array("grid masses", grid_masses)
    n = as_float_array("particle counts", counts)
    if t.ndim != 1 or p.ndim != 1 or P.shape != (t.size, p.size) or n.shape != P.shape:
        raise ReproInputError(f"compare_curves needs times (T,), p (cells,), grid masses and counts (T, cells); got "
                              f"{t.shape}, {p.shape}, {P.shape} and {n.shape}")
    if P.min() < -1e-12 or n.min() < 0:
        raise ReproInputError("grid masses and counts must be >= 0")
    N = n.sum(axis=1)
    if np.any(N != N[0]) or N[0] < 1:
        raise ReproInputError(f"every histogram must count the same N >= 1 agents; the totals range over "
                              f"{N.min():g} to {N.max():g}")
    N0 = int(N[0])
    P = np.maximum(P, 0.0)
    return SolverComparison(
        times=t, D=float(D), n_agents=N0, p=p, grid_masses=P, counts=n.astype(np.int64),
        grid_l1=np.abs(P - p).sum(axis=1), particle_l1=np.abs(n / N0 - p).sum(axis=1),
        between_l1=np.abs(n / N0 - P).sum(axis=1), floor=sampling_floor(p, N0).mean,
        between_floor=np.array([sampling_floor(m / m.sum(), N0).mean for m in P]), meta=dict(meta or {}))


def compare_solvers(space: Space, target, config: ComparisonConfig, initial=None, graph: WeightedGraph | None = None,
                    progress: bool | None = None, streams: Streams | None = None) -> SolverComparison:
    """Run the grid solver and the SDE for ``target`` from ``initial`` (None: uniform; any target of
    ``repro.targets``) on a 3-d box space and compare them on the same cells (module docstring).

    Parameters
    ----------
    space : Space
        A 3-d box space (``get_space("heisenberg")``, ``get_space("euclidean")``).
    target : object
        The target y^d, any target of ``repro.targets`` the SDE takes on the box, bounded below.
    config : ComparisonConfig
        The times, the SDE's step, D, law and scheme, N, the grid's resolution and the L1 cells.
    initial : object, optional
        The initial density, a target of ``repro.targets`` (None: uniform); the grid starts from
        its cell averages, the agents from i.i.d. draws.
    graph : WeightedGraph, optional
        The grid (None: ``discretize(space, config.resolution)``).
    progress : bool, optional
        Whether the SDE shows a progress bar.
    streams : Streams, optional
        The agents' random streams (None: keyed by ``config.seed``).

    Returns
    -------
    SolverComparison
        The L1 curves of both solvers on the same cells, the sampling floors and the run's facts.
    """
    if not (hasattr(space, "lo") and len(space.lo) == 3):
        raise ReproInputError(f"compare_solvers runs on the 3-d box spaces; {space.name} has no box of 3 coordinates")
    graph = discretize(space, config.resolution) if graph is None else graph
    grid = GridCells(graph, space.lo, space.hi)
    cells = regular_cells(space.lo, space.hi, (config.cells,) * 3)
    f = cell_average(target, grid)
    if not f.min() > 0.0:
        raise ReproInputError("the grid solver needs a target bounded below (a = 1/f); its cell average is 0 on some "
                              "cell: add a floor")
    fb = pair(config.law, f)
    op = assemble(graph, fb.a, fb.b, mean=config.mean)
    times = np.asarray(config.times)
    t0 = time.perf_counter()
    y = cell_average(initial, grid)
    masses, last = [], 0.0
    for t in times:
        y = exp_step(op, y, config.D**2 * (t - last), progress=progress)
        last = t
        masses.append(project_onto_cells(y, grid, cells))
    grid_wall = time.perf_counter() - t0
    streams = Streams(config.seed, ("compare-solvers",)) if streams is None else streams
    x0 = sample(initial, space, streams.generator("x0"), config.n_agents)
    t0 = time.perf_counter()
    run = simulate(space, x0, times, config.sde, target, streams.child("sde"), progress=progress)
    sde_wall = time.perf_counter() - t0
    counts = np.array([cells.counts(X) for X in run.positions])
    meta = {"space": space.name, "grid_nodes": graph.n, "mean": op.mean, "cells": cells.n, "law": config.law,
            "scheme": config.scheme, "dt": config.dt, "grid_seconds": grid_wall, "sde_seconds": sde_wall,
            "sde_stats": dict(run.stats)}
    if hasattr(target, "interpolation_error"):
        meta["interpolation_error"] = target.interpolation_error
    return compare_curves(times, config.D, cell_masses(cells, target), masses, counts, meta)


__all__ = ["ComparisonConfig", "SolverComparison", "compare_curves", "compare_solvers"]
