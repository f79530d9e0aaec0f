"""Running the four examples of Section V on the particle solvers.

Each runner builds the example's space, target, initial law and feedback from its
:class:`~repro.examples.config.ExampleConfig`, runs one seed, and returns an
:class:`~repro.examples.results.ExampleResult` (curves and snapshots).  Random streams are keyed
by (example, seed) through SeedSequence, so a result depends on nothing else.
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np

from ..errors import require_choice, require_count, require_positive_scalar, require_time_steps
from ..particles.ensemble import SphereCells, cell_masses, l1_distance, regular_cells, sampling_floor
from ..particles.rng import Streams
from ..spaces import HeisenbergBox
from ..targets import SphereCapsTarget, UnionTarget, brockett_balls
from .config import ExampleConfig
from .results import ExampleResult

BOX = HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))


def curve_times(cfg: ExampleConfig) -> np.ndarray:
    n = int(round(cfg.horizon / cfg.curve_every))
    return np.round(np.arange(n + 1) * cfg.curve_every, 12)


def _snap_index(times: np.ndarray, snaps) -> np.ndarray:
    return np.array([int(np.argmin(np.abs(times - s))) for s in snaps])


def _initial(space, cfg: ExampleConfig, streams: Streams) -> np.ndarray:
    require_choice("initial law", cfg.initial, ("uniform",))
    rng = np.random.default_rng(np.random.SeedSequence(streams.seed, spawn_key=streams.words + (0,)))
    return space.sample_uniform(rng, cfg.n_agents)


def brockett_target(cfg: ExampleConfig) -> UnionTarget:
    """Eight balls of radius 12.5 at {25, 75}^3; floor 0.001 without interaction, none with it."""
    return brockett_balls(floor=0.0 if cfg.interacting else 0.001)


@lru_cache(maxsize=8)
def box_cells(l1_cells: int, target: UnionTarget):
    """The L1 cells of the Brockett box and the exact target mass of each (eq. (L1) of Section V).

    The masses are quadratures of ball-box intersections (seconds of work) that every seed of a
    setting shares, so they are computed once per process; the arrays are read-only.
    """
    cells = regular_cells(BOX.lo, BOX.hi, l1_cells)
    p = cell_masses(cells, target)
    p.flags.writeable = False
    return cells, p


def run_brockett(cfg: ExampleConfig, seed: int, progress: bool = False) -> ExampleResult:
    """Example V.1: the linear law u = 0, v = D / y^d (eq. diffgena, b = a), reflected conormally.

    ``cfg.D`` is the speed v inside the balls: the SDE's D is cfg.D * c, so v = cfg.D in the
    balls and 1000 cfg.D in the floor region.
    """
    from ..particles.sde import SDEConfig, simulate

    yd = brockett_target(cfg)
    streams = Streams(seed, (cfg.name,))
    times = curve_times(cfg)
    x0 = _initial(BOX, cfg, streams)
    t0 = time.perf_counter()
    run = simulate(BOX, x0, times, SDEConfig(dt=cfg.dt, D=cfg.D * yd.c, law="diffusion", scheme=cfg.scheme),
                   target=yd, streams=streams.child("sde"), progress=progress)
    wall = time.perf_counter() - t0
    cells, p = box_cells(cfg.l1_cells, yd)
    l1 = np.array([l1_distance(cells.counts(X), p) for X in run.positions])
    inball = np.array([yd.indicator(X).mean() for X in run.positions])
    idx = _snap_index(times, cfg.snapshots)
    return ExampleResult(cfg.name, seed, cfg.to_dict(), times, l1, sampling_floor(p, cfg.n_agents).mean,
                         times[idx], run.positions[idx],
                         extra={"in_ball_fraction": inball, "target_in_ball_fraction": yd.support_mass,
                                "stats": dict(run.stats)}, wall=wall)


def run_so3(cfg: ExampleConfig, seed: int, progress: bool = False) -> ExampleResult:
    """Example V.2 on SO(3): u = 0, v = D / y^d with y^d = c (A11^2 + A22^2 + A33^2) + floor.

    The paper's target vanishes at eight rotations, where v = D / y^d is unbounded; the run uses
    the floored target (y^d + floor) / (1 + floor), whose L1 distance to y^d is stated.
    """
    from ..particles.coefficients import So3DiagonalTarget
    from ..particles.sde import SDEConfig, simulate
    from ..spaces import get_space
    from ..spaces.so3 import paper_target_marginal, push_forward

    space = get_space("so3")
    floor = float(cfg.extra.get("target_floor", 0.02))
    target = So3DiagonalTarget(floor=floor)
    streams = Streams(seed, (cfg.name,))
    times = curve_times(cfg)
    x0 = _initial(space, cfg, streams)
    t0 = time.perf_counter()
    run = simulate(space, x0, times, SDEConfig(dt=cfg.dt, D=cfg.D, law="diffusion", scheme="heun"), target=target,
                   streams=streams.child("sde"), progress=progress)
    wall = time.perf_counter() - t0
    cells = SphereCells(8, 16)
    curves, floors = {}, {}
    for label, e, j in (("minus_e2", (0.0, -1.0, 0.0), 1), ("e3", (0.0, 0.0, 1.0), 2)):
        p = cells.masses(lambda n, j=j: (paper_target_marginal(n, j) + floor) / (1 + floor), volume=1.0)
        p = p / p.sum()
        curves[label] = np.array([l1_distance(cells.counts(push_forward(X, e)), p) for X in run.positions])
        floors[label] = sampling_floor(p, cfg.n_agents).mean
    idx = _snap_index(times, cfg.snapshots)
    return ExampleResult(cfg.name, seed, cfg.to_dict(), times, curves["e3"], floors["e3"], times[idx],
                         run.positions[idx],
                         extra={"l1_minus_e2": curves["minus_e2"], "l1_floor_minus_e2": floors["minus_e2"],
                                "target_floor": floor, "stats": dict(run.stats)}, wall=wall)


def rates(cfg: ExampleConfig):
    """r_1, r_2 of eqs. (reac), (reac2) with gain k (times N for densities in agents per volume)."""
    from ..semilinear.reactions import PaperLinear

    k = cfg.k * (cfg.n_agents if cfg.density_units == "agents" else 1.0)
    return PaperLinear("left", k=k, beta=cfg.beta), PaperLinear("right", k=k, beta=cfg.beta)


def run_interacting(cfg: ExampleConfig, seed: int, progress: bool = False) -> ExampleResult:
    """Examples V.3 (Brockett box) and V.4 (S^2): the switching diffusion (eqs. litSDE2, ch2marko)."""
    from ..particles.hybrid import HybridConfig, simulate_hybrid
    from ..spaces import get_space

    require_choice("density units", cfg.density_units, ("probability", "agents"))
    if cfg.name.startswith("brockett"):
        space, yd = BOX, brockett_target(cfg)
        cells, p = box_cells(cfg.l1_cells, yd)
    else:
        space, yd = get_space("sphere"), SphereCapsTarget()
        cells = SphereCells(cfg.l1_cells, 2 * cfg.l1_cells)
        p = cells.masses(yd, volume=1.0)
        p = p / p.sum()
    r1, r2 = rates(cfg)
    hc = HybridConfig(dt=cfg.dt, eps=cfg.eps, r1=r1, r2=r2, D=cfg.D, density_from=cfg.density_from,
                      self_count=cfg.self_count)
    streams = Streams(seed, (cfg.name,))
    times = curve_times(cfg)
    x0 = _initial(space, cfg, streams)
    t0 = time.perf_counter()
    run = simulate_hybrid(space, yd, x0, np.ones(cfg.n_agents, bool), times, hc, streams=streams.child("hybrid"),
                          progress=progress)
    wall = time.perf_counter() - t0
    N = cfg.n_agents
    stopped = ~run.moving
    l1 = np.array([l1_distance(cells.counts(X[s]), p, n_total=N) if s.any() else float(np.abs(p).sum())
                   for X, s in zip(run.positions, stopped)])
    l1_all = np.array([l1_distance(cells.counts(X), p) for X in run.positions])
    moving = run.moving.sum(axis=1)
    idx = _snap_index(times, cfg.snapshots)
    return ExampleResult(cfg.name, seed, cfg.to_dict(), times, l1, sampling_floor(p, N).mean, times[idx],
                         run.positions[idx], moving=moving, moving_at=run.moving[idx],
                         extra={"l1_all_agents": l1_all, "switches": run.switches.sum(axis=0),
                                "stats": dict(run.stats)}, wall=wall)


RUNNERS = {"brockett": run_brockett, "so3": run_so3, "brockett-interacting": run_interacting,
           "sphere-interacting": run_interacting}


#: coordinates stored per agent (SO(3): a rotation matrix)
COORDINATES = {"brockett": 3, "so3": 9, "brockett-interacting": 3, "sphere-interacting": 3}


def require_feasible(cfg: ExampleConfig) -> None:
    """Refuse, before anything is drawn or allocated, a run whose time steps (horizon / dt), agent-steps
    (n_agents x time steps) or memory (the positions at every record time, curve_every apart) exceed the
    budgets of :mod:`repro.errors`; each message names the parameter."""
    from ..particles.sde import require_run_size

    require_choice("example", cfg.name, RUNNERS)
    n = require_count("n_agents", cfg.n_agents, 1)
    horizon = require_positive_scalar("horizon", cfg.horizon)
    dt = require_positive_scalar("dt", cfg.dt)
    every = require_positive_scalar("curve_every", cfg.curve_every)
    steps = horizon / dt  # a Python float: inf, not an error, when it overflows
    require_time_steps(f"{cfg.name}: horizon = {horizon:g} s with dt = {dt:g} s", steps, "take a shorter horizon")
    records = horizon / every + 1.0
    require_time_steps(f"{cfg.name}: horizon = {horizon:g} s recorded every {every:g} s", records,
                       "take a shorter horizon or a larger curve_every")
    require_run_size(f"{cfg.name}: n_agents = {n}, horizon = {horizon:g} s", n, steps, int(records),
                     COORDINATES[cfg.name], per_agent=256.0 if cfg.interacting else 64.0)


def run_example(cfg: ExampleConfig, seed: int = 0, progress: bool = False) -> ExampleResult:
    """Run one seed of an example (refused at once, by :func:`require_feasible`, if it cannot fit or finish)."""
    require_choice("example", cfg.name, RUNNERS)
    require_feasible(cfg)
    return RUNNERS[cfg.name](cfg, seed, progress)
