"""Compile the package's numba kernels ahead of use, once, split between processes.

Every kernel is compiled with ``cache=True``: the first process that calls it compiles it (up to
half a minute for the parallel particle kernels) and writes numba's on-disk cache, and every later
process loads it in a fraction of a second.  Processes started together on a fresh checkout (the
pytest-xdist workers, the Dask workers of ``repro reproduce``) would each compile the same kernels
at the same time.  Instead, each takes a share of :data:`JOBS` (:func:`share`, balanced by the
measured compile seconds) and compiles it with :func:`compile_share`; once every share is done, all
of them load the rest from the cache.

Each job is a tiny call of a public entry point, so the compiled signatures are the ones real
calls use.  A job that fails is reported and skipped: the call that needs the kernel compiles it
(or raises) as it would have anyway.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .particles.compiling import COMPILE_SECONDS


def _box_sde() -> None:
    from .particles.rng import Streams
    from .particles.sde import SDEConfig, simulate
    from .spaces import HeisenbergBox
    from .targets import brockett_balls

    box = HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))
    for scheme in ("exact", "heun"):
        simulate(box, np.full((2, 3), 50.0), [0.05], SDEConfig(dt=0.05, scheme=scheme), target=brockett_balls(),
                 streams=Streams(0, ("c",)))


def _manifold_sde() -> None:
    from .particles.rng import Streams
    from .particles.sde import SDEConfig, simulate
    from .spaces import get_space

    for name in ("sphere", "so3"):
        space = get_space(name)
        simulate(space, space.sample_uniform(np.random.default_rng(0), 2), [0.01], SDEConfig(dt=0.01),
                 streams=Streams(0, ("c",)))


def _nilmanifold_sde() -> None:
    from .particles.rng import Streams
    from .particles.sde import SDEConfig, simulate
    from .spaces import get_space

    space = get_space("nilmanifold")
    simulate(space, space.sample_uniform(np.random.default_rng(0), 2), [0.01], SDEConfig(dt=0.01),
             streams=Streams(0, ("c",)))


def _hybrid() -> None:
    from .particles.hybrid import HybridConfig, simulate_hybrid
    from .particles.rng import Streams
    from .semilinear.reactions import PaperLinear
    from .spaces import HeisenbergBox, get_space
    from .targets import SphereCapsTarget, brockett_balls

    cfg = HybridConfig(0.05, 5.0, PaperLinear("left", k=1.0), PaperLinear("right", k=1.0))
    box = HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))
    simulate_hybrid(box, brockett_balls(floor=0.0), np.full((2, 3), 50.0), np.ones(2, bool), [0.05], cfg,
                    Streams(0, ("c",)))
    sphere = get_space("sphere")
    simulate_hybrid(sphere, SphereCapsTarget(), sphere.sample_uniform(np.random.default_rng(0), 2), np.ones(2, bool),
                    [0.05], replace(cfg, eps=0.1), Streams(0, ("c",)))  # caps for the normalized area: mass 1


def _estimators() -> None:
    from .particles.ensemble import regular_cells
    from .particles.kde import BumpKDE
    from .particles.rng import Streams
    from .particles.xoshiro import ziggurat_tables

    pts = np.random.default_rng(0).random((8, 3))
    BumpKDE(pts, 0.5, 8)(pts)
    regular_cells((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 2).counts(pts)
    g = Streams(0, ("c",)).chunk_generators(2, "c")[0]
    g.integers(2)
    g.random(2)
    g.standard_normal(2)
    g.standard_normal(2, tables=ziggurat_tables())


def _grid() -> None:
    import scipy.sparse as sps

    from .grid.builders import heisenberg_lattice
    from .grid.kernels import PARALLEL_MIN_NNZ, CSRMatVec, triad
    from .grid.operator import assemble
    from .grid.stepping import exp_step
    from .particles.lattice_twin import linear_twin, semilinear_twin
    from .particles.rng import Streams
    from .semilinear.model import ClosedLoop
    from .semilinear.reactions import PaperLinear
    from .spaces import get_space

    for n in (4, PARALLEL_MIN_NNZ):  # the serial and the parallel product
        CSRMatVec(sps.identity(n, format="csr"))(np.ones(n))
    triad(np.ones(4), np.ones(4), np.ones(4), 1.0)
    g = heisenberg_lattice(get_space("heisenberg"), 1 / 4)
    op = assemble(g)
    y0 = np.ones(g.n) / g.total_volume
    for method in ("uniformization", "expm_multiply"):
        exp_step(op, y0, 0.01, method=method)
    linear_twin(op, y0, [0.01], 4, Streams(0, ("c",)))
    model = ClosedLoop(g, y0, PaperLinear("left", k=1.0), PaperLinear("right", k=1.0))
    semilinear_twin(model, y0, np.zeros(g.n), [0.01], 0.005, 4, Streams(0, ("c",)))


def _reactions() -> None:
    from .semilinear.reactions import PaperLinear, SmoothSaturating, pair_flow

    u = np.ones(2)
    SmoothSaturating("left", k=1.0, beta=1.0).distance_flow(u, u, 0.1)
    pair_flow(PaperLinear("left", k=1.0, beta=1.0), PaperLinear("right", k=1.0, beta=1.0), u, u, u, 0.1)


@dataclass(frozen=True)
class Job:
    """One group of kernels: what compiles them, and about how many seconds that takes on one core."""

    name: str
    run: Callable[[], None]
    seconds: float


#: the kernels, with their compile seconds measured from an empty cache on the 2-core reference machine
#: (each group in turn in one process, ``NUMBA_CACHE_DIR`` empty)
JOBS: tuple[Job, ...] = (
    Job("box-sde", _box_sde, COMPILE_SECONDS["box-sde"]),
    Job("hybrid", _hybrid, COMPILE_SECONDS["hybrid"]),
    Job("manifold-sde", _manifold_sde, COMPILE_SECONDS["manifold-sde"]),
    Job("nilmanifold-sde", _nilmanifold_sde, COMPILE_SECONDS["nilmanifold-sde"]),
    Job("grid", _grid, 8.2),
    Job("estimators", _estimators, 3.3),
    Job("reactions", _reactions, 1.2),
)


def share(index: int, count: int, names: tuple[str, ...] | None = None) -> list[Job]:
    """The jobs (all, or those ``names``) of process ``index`` of ``count``: longest first, each to the
    least loaded process."""
    if not 0 <= index < count:
        raise ValueError(f"share {index} of {count} does not exist")
    unknown = sorted(set(names or ()) - {j.name for j in JOBS})
    if unknown:
        raise ValueError(f"unknown kernel groups {unknown}; the groups are {[j.name for j in JOBS]}")
    jobs = [j for j in JOBS if names is None or j.name in names]
    load = [0.0] * count
    mine: list[Job] = []
    for job in sorted(jobs, key=lambda j: -j.seconds):
        k = min(range(count), key=lambda i: (load[i], i))
        load[k] += job.seconds
        if k == index:
            mine.append(job)
    return mine


def compile_share(index: int = 0, count: int = 1, names: tuple[str, ...] | None = None) -> dict[str, float | str]:
    """Compile (or load from the cache) the kernels of share ``index`` of ``count`` (of all groups, or
    of those ``names``); the seconds of each job, or the error it raised."""
    import warnings

    from .particles.sde import StepBiasWarning

    out: dict[str, float | str] = {}
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", StepBiasWarning)  # the jobs' tiny calls take steps no run would
        for job in share(index, count, names):
            t0 = time.perf_counter()
            try:
                job.run()
            except Exception as exc:  # the call that needs the kernel will compile it, or raise, itself
                out[job.name] = f"{type(exc).__name__}: {exc}"
            else:
                out[job.name] = round(time.perf_counter() - t0, 3)
    return out


__all__ = ["Job", "JOBS", "share", "compile_share"]
