"""Bad input: a one-line error naming the bad value, exit code 2 on the command line, no traceback,
and nothing started before the error.

Command-line cases run in-process (``repro.cli.main``) where that is equivalent; the cases
whose failure happened at interpreter start or exit (environment variables read at import, a
half-made Dask client collected at exit) run ``python -m repro.cli`` in a subprocess.  API cases
call the public function directly and expect :class:`ReproInputError`.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from repro import cli
from repro.errors import ReproInputError

ROOT = Path(__file__).resolve().parents[1]
CONFIG = str(ROOT / "examples" / "sweeps" / "linear-gap-laws.toml")
#: a location no process may write to, not even root's (sysfs); the cases using it need Linux
READ_ONLY = "/sys/repro-bad-input"

HUGE_SWEEP = """[sweep]
task = "linear-gap"
replicates = 100000000
[grid]
cells = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
delta = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
"""

#: a saved benchmark run (repro bench --save), and two that are not quite one
_RECORD = {"name": "a", "value": 1.0, "unit": "s", "baseline": None, "ratio": None, "baseline_name": "", "goal": ""}
_NO_RATIO = {k: v for k, v in _RECORD.items() if k != "ratio"}


def _saved_run(*records: dict) -> str:
    import json

    return json.dumps({"format": "repro-bench/1", "machine": {}, "records": list(records)})


def _sweep(task: str, **values) -> str:
    """A sweep config of one grid point (each value a one-entry grid axis)."""
    lines = ["[sweep]", f'task = "{task}"', "[grid]"] + [f"{k} = [{v!r}]".replace("'", '"') for k, v in values.items()]
    return "\n".join(lines) + "\n"


#: files in the folder of every command-line case (the folder must be unchanged after the error)
FILES = {
    "huge.toml": HUGE_SWEEP,
    "good.json": _saved_run(_RECORD),
    "noratio.json": _saved_run(_NO_RATIO),
    "textratio.json": _saved_run({**_RECORD, "ratio": "x"}),
    "this.toml": '[sweep]\ntask = "linear-gap"\nmodule = "this"\n[grid]\ndelta = [0.1]\n',
    "agents.toml": _sweep("section5-example", n_agents=10**12),
    "cells.toml": _sweep("linear-gap", cells=100000),
    "horizon.toml": _sweep("section5-example", horizon=1e300),
}


@dataclass(frozen=True)
class Case:
    """One bad input: CLI arguments (``env`` set: in a subprocess, unless ``subprocess=False`` is asked for
    a variable read at call time) or an API call (``env`` set for the call), and a fragment of the
    expected message that names the bad value."""

    names: str
    argv: tuple[str, ...] = ()
    call: Callable[[], object] | None = None
    env: dict[str, str] = field(default_factory=dict)
    subprocess: bool = False


def cli_case(id_: str, *argv: str, names: str, env: dict[str, str] | None = None, subprocess: bool | None = None):
    """A command line; with ``env`` it runs in a subprocess, unless ``subprocess=False`` (a variable read at
    call time)."""
    sub = bool(env) if subprocess is None else subprocess
    return pytest.param(Case(names, argv, env=env or {}, subprocess=sub), id=id_)


def api_case(id_: str, call: Callable[[], object], names: str, env: dict[str, str] | None = None):
    return pytest.param(Case(names, call=call, env=env or {}), id=id_)


# --- API calls ---------------------------------------------------------------------------------


def _pair(f):
    from repro.feedback import pair

    return lambda: pair("diffusion", np.asarray(f, dtype=float))


def _balls(**kw):
    from repro.targets import brockett_balls

    return lambda: brockett_balls(**kw)


def _overlapping_c():
    from repro.targets import UnionTarget

    return UnionTarget(((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), 0.8, 0.0, 10.0).c


def _sample_outside():
    from repro.particles.coefficients import sample
    from repro.spaces import get_space
    from repro.targets import brockett_balls

    return sample(brockett_balls(), get_space("euclidean"), np.random.default_rng(0), 10)


def _operator():
    from repro.grid.builders import euclidean_box_graph
    from repro.grid.operator import assemble
    from repro.spaces import get_space

    return assemble(euclidean_box_graph(get_space("euclidean"), 4))


def _low_spectrum(**kw):
    from repro.grid.spectrum import low_spectrum

    return lambda: low_spectrum(_operator(), **kw)


def _exp_step(t, **kw):
    from repro.grid.stepping import exp_step

    def call():
        op = _operator()
        return exp_step(op, np.full(op.graph.n, 1.0), t, **kw)

    return call


def _box_graph(n, space="euclidean"):
    from repro.grid.builders import euclidean_box_graph
    from repro.spaces import get_space

    return lambda: euclidean_box_graph(get_space(space), n)


def _kde(n_norm):
    from repro.particles.kde import BumpKDE

    return lambda: BumpKDE(np.zeros((4, 3)), 0.1, n_norm)


def _ensemble(fn, counts, p):
    from repro.particles import ensemble

    return lambda: getattr(ensemble, fn)(np.asarray(counts, float), np.asarray(p, float))


def _linear_gap(cells):
    from repro.sweep.linear import linear_gap

    return lambda: linear_gap({"space": "euclidean", "cells": cells, "law": "diffusion", "delta": 0.1}, None)


def _huge_sweep_config():
    import tomllib

    from repro.sweep.config import parse

    return parse(tomllib.loads(HUGE_SWEEP), "huge.toml").require_size()


def _helper(name, *args):
    from repro import errors

    return lambda: getattr(errors, name)(*args)


# --- resource guards and strict inputs: helpers ------------------------------------------------------


def _space(name):
    from repro.spaces import get_space

    return get_space(name)


def _hbox(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0)):
    from repro.spaces import HeisenbergBox

    return HeisenbergBox(lo, hi)


def _lattice(h, space="heisenberg", **kw):
    from repro.grid.builders import heisenberg_lattice

    return lambda: heisenberg_lattice(_space(space) if isinstance(space, str) else space, h, **kw)


def _nil_lattice(n, **kw):
    from repro.grid.nilmanifold import nilmanifold_lattice

    return lambda: nilmanifold_lattice(_space("nilmanifold"), n, **kw)


def _nil_spectrum(n, k, space="nilmanifold"):
    from repro.grid.nilmanifold import lattice_spectrum

    return lambda: lattice_spectrum(_space(space), n, k)


def _manifold_grid(fn, *args):
    from repro.grid import manifold_builders

    return lambda: getattr(manifold_builders, fn)(*args)


def _graph(w=(1.0, 1.0), points=((0.0,), (1.0,)), C=None):
    import scipy.sparse as sps

    from repro.grid.graph import WeightedGraph

    return lambda: WeightedGraph(np.asarray(w), np.asarray(points), sps.csr_matrix((2, 2)) if C is None else C)


def _box_call(space, method, *args):
    return lambda: getattr(_space(space), method)(*args)


def _reduce(x):
    return lambda: _space("nilmanifold").reduce(x)


def _reduce_mod(x, scale):
    from repro.spaces.nilmanifold import reduce_mod_gamma

    return lambda: reduce_mod_gamma(np.asarray(x), scale)


def _bump(src, eps=0.1, n=4, geometry="euclidean"):
    from repro.particles.kde import BumpKDE

    return lambda: BumpKDE(np.asarray(src), eps, n, geometry)


def _sums(points=None, exclude=None, geometry="euclidean"):
    """kernel_sums of a 4-source estimate (no kernel runs: the inputs are refused first)."""
    from repro.particles.kde import BumpKDE

    src = np.eye(4, 3) if geometry == "euclidean" else np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [-1.0, 0, 0]])
    return lambda: BumpKDE(src, 0.5, 4, geometry).kernel_sums(
        src if points is None else np.asarray(points), None if exclude is None else np.asarray(exclude)
    )


def _brute(src=np.zeros((4, 3)), pts=np.zeros((4, 3)), eps=0.1, **kw):
    from repro.particles.kde import brute_force

    return lambda: brute_force(np.asarray(src), np.asarray(pts), eps, **kw)


def _kde_c(eps, geometry="euclidean"):
    from repro.particles.kde import normalization

    return lambda: normalization(eps, geometry)


def _simulate(times=(0.1,), dt=0.1, target=None, x0=None, space="heisenberg", n=4):
    from repro.particles.sde import SDEConfig, simulate

    def call():
        sp = _space(space) if isinstance(space, str) else space
        X = np.tile(0.5 * (np.asarray(sp.lo) + np.asarray(sp.hi)), (n, 1)) if x0 is None else x0
        return simulate(sp, X, list(times), SDEConfig(dt=dt), target=target() if callable(target) else target)

    return call


def _hybrid(yd=None, times=(0.05,), dt=0.05, eps=5.0, space="brockett", n=4):
    from repro.particles.hybrid import HybridConfig, simulate_hybrid
    from repro.semilinear.reactions import PaperLinear
    from repro.targets import brockett_balls

    def call():
        sp = BROCKETT_BOX() if space == "brockett" else _space(space)
        target = brockett_balls(floor=0.0) if yd is None else yd()
        x0 = sp.sample_uniform(np.random.default_rng(0), n)
        cfg = HybridConfig(dt, eps, PaperLinear("left", k=1.0), PaperLinear("right", k=1.0))
        return simulate_hybrid(sp, target, x0, np.ones(n, bool), list(times), cfg)

    return call


def BROCKETT_BOX():
    from repro.spaces import HeisenbergBox

    return HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))


class _Scaled:
    """A ball target times a factor, in the form the hybrid kernels evaluate (compiled_form)."""

    def __init__(self, target, scale: float) -> None:
        self.target, self.scale = target, scale

    def compiled_form(self):
        return self.target, self.scale

    def __call__(self, x):
        return self.scale * self.target(x)


def _scaled_balls(scale):
    from repro.targets import brockett_balls

    return lambda: _Scaled(brockett_balls(floor=0.0), scale)


def _caps(floor=0.0):
    from repro.targets import UnionTarget, sphere_caps

    return lambda: UnionTarget(sphere_caps().centers, np.pi / 6, floor, 4 * np.pi, "cap")


def _ball(centers=((0.5, 0.5, 0.1),), radius=0.05, floor=0.1, volume=5.0):
    from repro.targets import UnionTarget

    return lambda: UnionTarget(centers, radius, floor, volume)


def _cosine(lo=(0.0, 0.0, 0.0), hi=(2.0, 2.0, 2.0)):
    from repro.particles.coefficients import CosineTarget

    return lambda: CosineTarget(lo, hi, 0.5, (1, 0, 0))


def _loop_model(yd_scale=1.0):
    from repro.grid.builders import euclidean_box_graph
    from repro.semilinear.model import ClosedLoop
    from repro.semilinear.reactions import PaperLinear

    g = euclidean_box_graph(_space("euclidean"), 3)
    yd = np.full(g.n, yd_scale / g.total_volume)
    return ClosedLoop(g, yd, PaperLinear("left", k=1.0), PaperLinear("right", k=1.0)), g


def _solve(times=(1.0,), dt=0.1, mass=1.0):
    from repro.semilinear.solver import solve

    def call():
        model, g = _loop_model()
        y = np.full(g.n, mass / g.total_volume)
        return solve(model, y, 0 * y, list(times), dt)

    return call


def _implicit_euler(t, dt=1e-3):
    from repro.grid.stepping import ImplicitEuler

    def call():
        op = _operator()
        return ImplicitEuler(op, dt).advance(np.full(op.graph.n, 1.0), t)

    return call


def _twin(kind, **kw):
    from repro.particles import lattice_twin

    def call():
        model, g = _loop_model()
        y = np.full(g.n, 1.0 / g.total_volume)
        if kind == "linear":
            return lattice_twin.linear_twin(model.operator, y, [kw.get("t", 1.0)], kw.get("n", 10))
        return lattice_twin.semilinear_twin(model, y, 0 * y, [kw.get("t", 1.0)], kw.get("dt", 0.1), kw.get("n", 10))

    return call


def _example(name="brockett", **changes):
    from repro.examples import config
    from repro.examples.run import run_example

    return lambda: run_example(config(name, quick=True).with_(**changes), 0)


def _plan(**mode):
    from repro.section5 import Mode
    from repro.section5.studies import require_feasible_plan

    return lambda: require_feasible_plan(Mode(**mode))


def _sweep_parse(text):
    import tomllib

    from repro.sweep.config import parse

    return lambda: parse(tomllib.loads(text), "cfg.toml")


def _l1(counts, p, n_total=None):
    from repro.particles.ensemble import l1_distance

    return lambda: l1_distance(np.asarray(counts), np.asarray(p), n_total)


def _assemble(a=1.0, b=1.0):
    from repro.grid.operator import assemble

    return lambda: assemble(_operator().graph, a, b)


def _call(module, name, *args, **kw):
    import importlib

    return lambda: getattr(importlib.import_module(module), name)(*args, **kw)


HUGE = str(2**40)
C1 = np.array([[1.0 + 1.0j, 0.0, 0.0]])


CASES = [
    # output paths, checked before any work
    cli_case("run-out-existing-file", "run", "brockett", "--out", "afile", names="'afile' is an existing file"),
    cli_case("run-out-empty", "run", "brockett", "--out", "", names="--out '' is empty"),
    cli_case("run-out-under-a-file", "run", "brockett", "--out", "afile/sub", names="'afile' is a file"),
    cli_case("run-out-read-only", "run", "brockett", "--out", READ_ONLY, names=f"'{READ_ONLY}' is not writable"),
    cli_case("run-seed-negative", "run", "brockett", "--seed", "-1", names="got -1"),
    cli_case("run-unknown-example", "run", "brocket", names="'brocket'"),
    cli_case(
        "sweep-out-existing-file", "sweep", CONFIG, "--serial", "--out", "afile", names="'afile' is an existing file"
    ),
    cli_case("sweep-out-empty", "sweep", CONFIG, "--serial", "--out", "", names="--out '' is empty"),
    cli_case(
        "sweep-out-read-only", "sweep", CONFIG, "--serial", "--out", READ_ONLY, names=f"'{READ_ONLY}' is not writable"
    ),
    cli_case("sweep-out-under-a-file", "sweep", CONFIG, "--serial", "--out", "afile/sweeps", names="'afile' is a file"),
    cli_case("check-out-existing-dir", "check", "chow", "--out", "adir", names="'adir' is an existing folder"),
    cli_case("check-out-under-a-file", "check", "chow", "--out", "afile/x.json", names="'afile' is a file"),
    cli_case("check-out-empty", "check", "chow", "--out", "", names="--out '' is empty"),
    cli_case(
        "check-out-read-only",
        "check",
        "chow",
        "--out",
        f"{READ_ONLY}/x.json",
        names=f"'{READ_ONLY}/x.json' is not writable",
    ),
    # sweep configs and schedulers
    cli_case("sweep-config-is-a-folder", "sweep", "adir", names="'adir' is a folder; give a CONFIG file"),
    cli_case("sweep-config-missing", "sweep", "missing.toml", names="'missing.toml' does not exist"),
    cli_case("sweep-no-config", "sweep", names="give a CONFIG file"),
    cli_case("sweep-too-many-tasks", "sweep", "huge.toml", "--serial", names="10000000000 tasks"),
    cli_case(
        "sweep-scheduler-not-an-address",
        "sweep",
        CONFIG,
        "--scheduler",
        "notanaddress",
        names="'notanaddress'",
        subprocess=True,
    ),
    cli_case(
        "sweep-scheduler-port-zero", "sweep", CONFIG, "--scheduler", "tcp://127.0.0.1:0", names="'tcp://127.0.0.1:0'"
    ),
    cli_case("sweep-scheduler-unknown-protocol", "sweep", CONFIG, "--scheduler", "foo://host:8786", names="'foo'"),
    cli_case(
        "sweep-scheduler-unreachable",
        "sweep",
        CONFIG,
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--connect-timeout",
        "0.5",
        names="'tcp://127.0.0.1:1': cannot reach",
    ),
    cli_case("bench-unknown-name", "bench", "manifold", names="'manifold'"),
    # the environment, checked at start; an explicit flag beats it (test_profile_flag_beats_the_environment)
    cli_case(
        "env-numba-threads-zero", "run", "brockett", env={"NUMBA_NUM_THREADS": "0"}, names="NUMBA_NUM_THREADS='0'"
    ),
    cli_case(
        "env-numba-threads-not-a-number",
        "check",
        "--list",
        env={"NUMBA_NUM_THREADS": "abc"},
        names="NUMBA_NUM_THREADS='abc'",
    ),
    cli_case("env-mplbackend-bogus", "run", "brockett", env={"MPLBACKEND": "bogus"}, names="MPLBACKEND='bogus'"),
    cli_case(
        "env-repro-profile-bogus",
        "check",
        "--list",
        env={"REPRO_PROFILE": "bogus"},
        names="environment variable REPRO_PROFILE='bogus'",
    ),
    # the API
    api_case("pair-target-with-zero", _pair([1.0, 0.0, 2.0]), names="minimum is 0 at index 1"),
    api_case("pair-target-with-nan", _pair([1.0, np.nan]), names="nan at index 1"),
    api_case("pair-target-with-inf", _pair([1.0, np.inf]), names="inf at index 1"),
    api_case("pair-target-negative", _pair([1.0, -2.0]), names="minimum is -2"),
    api_case("brockett-floor-nan", _balls(floor=np.nan), names="floor must be a finite number >= 0; got nan"),
    api_case("brockett-floor-inf", _balls(floor=np.inf), names="got inf"),
    api_case("brockett-floor-negative", _balls(floor=-0.1), names="got -0.1"),
    api_case("brockett-overlapping-balls", _balls(radius=60.0), names="radius 60 is above box / 4 = 25"),
    api_case("union-target-overlap-constant", _overlapping_c, names="overlap (centers 1 apart, radius 0.8"),
    api_case("sample-target-outside-space", _sample_outside, names="ball at (25.0, 25.0, 25.0)"),
    api_case("kde-fractional-agent-count", _kde(2.7), names="got 2.7"),
    api_case("kde-zero-agent-count", _kde(0), names="got 0"),
    api_case("low-spectrum-negative-tol", _low_spectrum(tol=-1), names="tol must be a finite number >= 0; got -1"),
    api_case("low-spectrum-fractional-k", _low_spectrum(k=2.5), names="got 2.5"),
    api_case("exp-step-huge-time", _exp_step(1e12), names="t = 1e+12"),
    api_case("exp-step-huge-time-expm", _exp_step(1e12, method="expm_multiply"), names="t = 1e+12"),
    api_case("exp-step-time-nan", _exp_step(np.nan), names="got nan"),
    api_case("box-graph-cells-nan", _box_graph(np.nan), names="got nan"),
    api_case("box-graph-cells-fractional", _box_graph(2.5), names="got 2.5"),
    api_case("box-graph-on-the-sphere", _box_graph(8, "sphere"), names="got Sphere"),
    api_case(
        "l1-distance-shapes",
        _ensemble("l1_distance", [1, 2, 3], [0.5, 0.5]),
        names="(3,) but cell masses p has shape (2,)",
    ),
    api_case(
        "chi2-test-shapes", _ensemble("chi2_test", [1, 2, 3], [0.5, 0.5]), names="(3,) but cell masses p has shape (2,)"
    ),
    api_case("chi2-test-negative-counts", _ensemble("chi2_test", [1, -2], [0.5, 0.5]), names="minima are -2"),
    api_case("linear-gap-grid-inside-the-balls", _linear_gap(2), names="euclidean3d-2x2x2"),
    api_case("sweep-config-too-large", _huge_sweep_config, names="10000000000 tasks"),
    api_case("output-dir-is-a-file", _helper("require_output_dir", __file__), names="is an existing file"),
    api_case("output-file-is-a-dir", _helper("require_output_file", str(ROOT)), names="is an existing folder"),
    api_case(
        "scheduler-address-without-port", _helper("require_scheduler_address", "tcp://host"), names="'tcp://host'"
    ),
]


#: the resource guards: refused at once, from the parameters alone, naming the parameter and the estimate
GUARDS = [
    # builders: nodes x bytes per node against the memory budget
    api_case("heisenberg-lattice-h-1e-4", _lattice(1e-4, _hbox()), names="lattice spacing h = 0.0001"),
    api_case("heisenberg-lattice-h-1e-300", _lattice(1e-300), names="h = 1e-300"),
    api_case("nilmanifold-lattice-n-400", _nil_lattice(400), names="level n = 400 (2.56e+10 nodes)"),
    api_case("box-graph-n-10000", _box_graph(10000), names="n = 10000 cells per side (1e+12 nodes)"),
    api_case("box-graph-one-long-axis", _box_graph((10, 10, 10**9)), names="(1e+11 nodes)"),
    api_case("sphere-grid-huge", _manifold_grid("sphere_grid", _space("sphere"), 10**6), names="n = 1000000 rows"),
    api_case("so3-grid-huge", _manifold_grid("so3_grid", _space("so3"), 200), names="so3_grid: n = 200 rows"),
    api_case(
        "so3-spectrum-huge",
        _manifold_grid("so3_grid_spectrum", _space("so3"), 200, 4),
        names="so3_grid_spectrum: n = 200 rows",
    ),
    api_case("lattice-spectrum-work", _nil_spectrum(40, 5), names="lattice_spectrum: level n = 40"),
    api_case(
        "memory-budget-from-env",
        _box_graph(8),
        names="budget of 1000 B (REPRO_MEMORY_BUDGET)",
        env={"REPRO_MEMORY_BUDGET": "1000"},
    ),
    api_case(
        "memory-budget-env-not-a-number",
        _box_graph(8),
        names="REPRO_MEMORY_BUDGET='8 GB'",
        env={"REPRO_MEMORY_BUDGET": "8 GB"},
    ),
    api_case("kde-sources-1e18-apart", _bump([[0.0, 0.0, 0.0], [1e18, 0.0, 0.0]]), names="spread over 1e+18"),
    api_case(
        "brute-force-memory", _brute(), names="brute_force: blocks of 256 queries", env={"REPRO_MEMORY_BUDGET": "100"}
    ),
    # particle runs: time steps, agent-steps and memory
    api_case("simulate-horizon-1e300", _simulate([1e300], 0.1), names="snapshot time = 1e+300 with dt = 0.1"),
    api_case("simulate-dt-1e-9", _simulate([10.0], 1e-9), names="makes 1e+10 time steps"),
    api_case(
        "simulate-agent-steps",
        _simulate([10.0], 0.1, n=10),
        names="10 agents x 100 time steps makes 1e+03",
        env={"REPRO_MAX_STEPS": "100"},
    ),
    api_case(
        "simulate-time-steps-env",
        _simulate([10.0], 0.1),
        names="REPRO_MAX_TIME_STEPS = 10",
        env={"REPRO_MAX_TIME_STEPS": "10"},
    ),
    api_case(
        "simulate-memory",
        _simulate([0.1, 0.2, 0.3], 0.1),
        names="4 agents x 3 snapshots",
        env={"REPRO_MEMORY_BUDGET": "100"},
    ),
    api_case("hybrid-horizon-1e300", _hybrid(times=[1e300]), names="snapshot time = 1e+300 with dt = 0.05"),
    api_case(
        "hybrid-agent-steps",
        _hybrid(times=[5.0], n=10),
        names="simulate_hybrid: 10 agents x 100 time steps",
        env={"REPRO_MAX_STEPS": "10"},
    ),
    api_case(
        "hybrid-memory", _hybrid(), names="simulate_hybrid: 4 agents x 1 snapshots", env={"REPRO_MEMORY_BUDGET": "1000"}
    ),
    api_case("twin-jumps", _twin("linear", n=1000, t=1e12), names="linear_twin: 1000 agents to t = 1e+12"),
    api_case("semilinear-twin-dt-1e-300", _twin("semilinear", dt=1e-300), names="semilinear_twin: times up to 1"),
    # grid solvers
    api_case("solve-dt-1e-300", _solve(dt=1e-300), names="solve: times up to 1 with dt = 1e-300"),
    api_case("solve-node-steps", _solve(times=[10.0], dt=0.1), names="node-steps", env={"REPRO_MAX_STEPS": "1000"}),
    api_case(
        "solve-records-memory",
        _solve(times=np.linspace(1e-3, 100.0, 100000)),
        names="solve: 100000 records",
        env={"REPRO_MEMORY_BUDGET": "1e6"},
    ),
    api_case("implicit-euler-t-1e12", _implicit_euler(1e12), names="ImplicitEuler.advance: t = 1e+12"),
    api_case("implicit-euler-negative-t", _implicit_euler(-1.0), names="time t must be a finite number >= 0"),
    # the examples, the reproduction and sweeps: estimated from their configurations
    api_case("example-agents-1e12", _example(n_agents=10**12), names="n_agents = 1000000000000"),
    api_case("example-horizon-1e300", _example(horizon=1e300), names="horizon = 1e+300 s with dt = 0.05 s"),
    api_case("example-hybrid-agents", _example("brockett-interacting", n_agents=10**9), names="n_agents = 1000000000"),
    api_case(
        "example-so3-memory",
        _example("so3", n_agents=10**6),
        names="1000000 agents x 101 snapshots of 9",
        env={"REPRO_MEMORY_BUDGET": "1e9"},
    ),
    api_case("reproduce-seeds-1e9", _plan(agents=10, seeds=10**9), names="(--seeds = 1000000000)"),
    api_case("reproduce-agents-1e9", _plan(agents=10**9), names="n_agents = 1000000000"),
    api_case(
        "sweep-n-agents-1e12",
        _sweep_parse(_sweep("section5-example", n_agents=10**12)),
        names="[grid] n_agents = 1000000000000",
    ),
    api_case(
        "sweep-cells-100000",
        _sweep_parse(_sweep("linear-gap", cells=100000)),
        names="cells = 100000 on the euclidean box (1e+15 nodes",
    ),
    api_case(
        "sweep-heisenberg-cells",
        _sweep_parse(_sweep("linear-decay", space="heisenberg", cells=2000)),
        names="cells = 2000 on the heisenberg box",
    ),
    api_case(
        "sweep-horizon-1e300",
        _sweep_parse(_sweep("section5-example", horizon=1e300)),
        names="horizon = 1e+300 s with dt = 0.025 s",
    ),
    api_case(
        "time-steps-overflow",
        _call("repro.timegrid", "whole_steps", [1e308], 1e-10),
        names="snapshot time = 1e+308 with dt = 1e-10 makes inf time steps",
    ),
    # the command line: refused before any folder or file is made
    cli_case(
        "cli-reproduce-seeds-1e9",
        "reproduce",
        "--agents",
        "10",
        "--seeds",
        "1000000000",
        "--out",
        "out",
        names="makes 25000000004 runs",
    ),
    cli_case(
        "cli-reproduce-agents-1e9", "reproduce", "--agents", "1000000000", "--out", "out", names="n_agents = 1000000000"
    ),
    cli_case("reproduce-seeds-0", "reproduce", "--seeds", "0", "--out", "out", names="--seeds must be an integer >= 1"),
    cli_case(
        "reproduce-agents-5", "reproduce", "--agents", "5", "--out", "out", names="--agents must be an integer >= 10"
    ),
    cli_case(
        "cli-sweep-n-agents-1e12", "sweep", "agents.toml", "--serial", "--out", "out", names="n_agents = 1000000000000"
    ),
    cli_case("cli-sweep-cells-100000", "sweep", "cells.toml", "--serial", "--out", "out", names="cells = 100000"),
    cli_case("cli-sweep-horizon-1e300", "sweep", "horizon.toml", "--serial", "--out", "out", names="horizon = 1e+300"),
    cli_case(
        "env-memory-budget-text",
        "run",
        "brockett",
        "--out",
        "out",
        env={"REPRO_MEMORY_BUDGET": "lots"},
        subprocess=False,
        names="REPRO_MEMORY_BUDGET='lots'",
    ),
    cli_case(
        "env-max-steps-negative",
        "run",
        "brockett",
        "--out",
        "out",
        env={"REPRO_MAX_STEPS": "-1"},
        subprocess=False,
        names="REPRO_MAX_STEPS='-1'",
    ),
    cli_case(
        "env-max-time-steps-nan",
        "run",
        "brockett",
        "--out",
        "out",
        env={"REPRO_MAX_TIME_STEPS": "nan"},
        subprocess=False,
        names="REPRO_MAX_TIME_STEPS='nan'",
    ),
    cli_case(
        "run-over-the-step-limit",
        "run",
        "brockett",
        "--out",
        "out",
        env={"REPRO_MAX_STEPS": "1e6"},
        subprocess=False,
        names="n_agents = 2000, horizon = 100 s: 2000 agents x 2000 time steps",
    ),
]

#: no silent acceptance: complex, non-finite, subnormal, text, wrong-shape, wrong-space, out-of-range
STRICT = [
    # complex input (numpy would keep the real part, with only a warning)
    api_case("graph-complex-volumes", _graph(w=(1.0 + 1.0j, 1.0)), names="node volumes is complex"),
    api_case("graph-complex-points", _graph(points=((0.0j,), (1.0,))), names="node points is complex"),
    api_case(
        "graph-complex-conductances",
        lambda: _graph(C=__import__("scipy.sparse").sparse.csr_matrix(np.array([[0.0, 1.0j], [1.0j, 0.0]])))(),
        names="conductances are complex",
    ),
    api_case(
        "pair-complex",
        _call("repro.feedback", "pair", "diffusion", np.array([1.0 + 1.0j, 2.0])),
        names="target density f is complex",
    ),
    api_case("kde-complex-sources", _bump(np.zeros((4, 3)) + 0j), names="kernel sources is complex"),
    api_case("kde-complex-queries", _sums(points=np.eye(4, 3) + 0j), names="query points is complex"),
    api_case(
        "exp-step-complex-y",
        lambda: __import__("repro.grid.stepping", fromlist=["exp_step"]).exp_step(
            _operator(), np.full(64, 1.0 + 0j), 0.1
        ),
        names="y is complex",
    ),
    api_case("reduce-complex", _reduce(C1), names="points of the nilmanifold is complex"),
    api_case("assemble-complex-a", _assemble(a=1.0 + 1.0j), names="a is complex"),
    api_case("simulate-complex-x0", _simulate(x0=np.full((2, 3), 0.1 + 0j)), names="initial positions is complex"),
    api_case("l1-complex-counts", _l1([1.0 + 0j, 1.0], [0.5, 0.5]), names="counts is complex"),
    api_case("union-target-complex-centers", _ball(centers=((0.5 + 1j, 0.5, 0.1),)), names="target centers is complex"),
    api_case(
        "sde-config-complex-dt",
        lambda: __import__("repro.particles.sde", fromlist=["SDEConfig"]).SDEConfig(dt=0.1 + 0j),
        names="dt must be a positive number; got complex",
    ),
    api_case(
        "flow-complex-controls",
        _box_call("heisenberg", "flow", [[0.5, 0.5, 0.1]], [[0.1j, 0.0]]),
        names="controls c is complex",
    ),
    # text where numbers are meant (numpy would parse it)
    api_case(
        "pair-text", _call("repro.feedback", "pair", "diffusion", ["1", "2"]), names="target density f must be numeric"
    ),
    api_case("lattice-theta-text", _lattice(0.25, theta="0.5"), names="theta (the share of the X1, X2 edges"),
    api_case("nil-lattice-theta-text", _nil_lattice(4, theta="0.5"), names="must be a number in (0, 1); got str"),
    api_case("lattice-h-text", _lattice("0.25"), names="lattice spacing h must be a positive number; got str"),
    api_case("kde-eps-text", _bump(np.zeros((4, 3)), eps="0.1"), names="kernel width eps must be a positive number"),
    api_case("box-graph-cells-text", _box_graph("8"), names="cells per side must be 3 whole numbers"),
    api_case(
        "sphere-grid-rows-text",
        _manifold_grid("sphere_grid", _space("sphere"), "16"),
        names="rows of the sphere grid must be an integer",
    ),
    api_case("times-text", _simulate(times=["0.1"]), names="snapshot times must be numeric"),
    api_case(
        "sde-config-dt-text",
        lambda: __import__("repro.particles.sde", fromlist=["SDEConfig"]).SDEConfig(dt="0.1"),
        names="dt must be a positive number; got str",
    ),
    api_case("brockett-radius-text", _balls(radius="12.5"), names="ball radius must be a positive number"),
    api_case(
        "scalar-bool", _helper("require_positive_scalar", "eps", True), names="eps must be a positive number; got bool"
    ),
    api_case("floor-text", _helper("require_nonnegative_scalar", "floor", "0"), names="floor must be a number >= 0"),
    # non-finite and subnormal-to-infinite values
    api_case(
        "pair-subnormal",
        _call("repro.feedback", "pair", "diffusion", [1e-320, 1.0]),
        names="target density f has the value 9.99989e-321 at index 0, whose reciprocal overflows to inf",
    ),
    api_case("reduce-1e300", _reduce([[1e300, 1e300, 0.0]]), names="x3 + s a x2 - s b x1 overflows"),
    api_case("reduce-1e17", _reduce([[1e17, 0.3, 0.2]]), names="would keep fewer than 10 bits"),
    api_case("reduce-nan", _reduce([[np.nan, 0.3, 0.2]]), names="points of the nilmanifold has 1 non-finite"),
    api_case("reduce-mod-gamma-scale-0", _reduce_mod([[0.5, 0.5, 0.5]], 0), names="scale must be a positive finite"),
    api_case("reduce-mod-gamma-scale-nan", _reduce_mod([[0.5, 0.5, 0.5]], np.nan), names="got nan"),
    api_case("reduce-mod-gamma-scale-negative", _reduce_mod([[0.5, 0.5, 0.5]], -1), names="got -1"),
    api_case(
        "reduce-mod-gamma-scale-text", _reduce_mod([[0.5, 0.5, 0.5]], "2"), names="scale must be a positive number"
    ),
    api_case("reduce-mod-gamma-int-scale-float", _reduce_mod([[1, 2, 3]], 2.5), names="scale must be a whole number"),
    api_case("reduce-mod-gamma-int-overflow", _reduce_mod([[2**40, 2**40, 0]], 1), names="overflow int64"),
    api_case(
        "flow-nan-time",
        _box_call("heisenberg", "flow", [[0.5, 0.5, 0.1]], [[np.nan, 0.0]]),
        names="controls c has 1 non-finite",
    ),
    api_case(
        "euclidean-flow-inf",
        _box_call("euclidean", "flow", [[0.5, 0.5, 0.5]], [[np.inf, 0.0, 0.0]]),
        names="controls c has 1 non-finite",
    ),
    api_case(
        "nil-flow-nan-time",
        _box_call("nilmanifold", "flow", [[0.5, 0.5, 0.5]], [[np.nan, 0.0]]),
        names="controls has 1 non-finite",
    ),
    api_case("contains-nan", _box_call("euclidean", "contains", [[np.nan, 0.5, 0.5]]), names="has 1 non-finite"),
    api_case("kde-eps-1e-300", _bump(np.zeros((4, 3)), eps=1e-300, n=50), names="kernel width eps = 1e-300 is below"),
    api_case("kde-normalization-eps-1e-300", _kde_c(1e-300), names="eps^3 underflows"),
    api_case("hybrid-eps-1e-300", _hybrid(eps=1e-300), names="kernel width eps = 1e-300"),
    api_case("lattice-theta-nan", _lattice(0.25, theta=np.nan), names="must lie in (0, 1); got nan"),
    api_case("brute-force-eps-nan", _brute(eps=np.nan), names="kernel width eps must be a positive finite number"),
    # wrong shapes: one line, not a broadcast error
    api_case(
        "heisenberg-fields-n-by-2",
        _box_call("heisenberg", "fields", np.zeros((4, 2))),
        names="points of the heisenberg box must have shape (n, 3)",
    ),
    api_case("euclidean-fields-n-by-2", _box_call("euclidean", "fields", np.zeros((4, 2))), names="shape (n, 3)"),
    api_case(
        "euclidean-contains-n-by-2",
        _box_call("euclidean", "contains", np.zeros((4, 2))),
        names="points of the euclidean box must have shape (n, 3)",
    ),
    api_case(
        "heisenberg-contains-n-by-4", _box_call("heisenberg", "contains", np.zeros((4, 4))), names="got shape (4, 4)"
    ),
    api_case(
        "flow-controls-n-by-3",
        _box_call("heisenberg", "flow", np.zeros((2, 3)), np.zeros((2, 3))),
        names="controls c must have shape (n, 2)",
    ),
    api_case(
        "flow-controls-rows",
        _box_call("heisenberg", "flow", np.zeros((3, 3)), np.zeros((2, 2))),
        names="controls c must have shape (3, 2) or (1, 2)",
    ),
    api_case(
        "euclidean-flow-points-n-by-2",
        _box_call("euclidean", "flow", np.zeros((2, 2)), np.zeros((2, 3))),
        names="points of the euclidean box must have shape (n, 3)",
    ),
    api_case(
        "conormal-normal-shape",
        _box_call("heisenberg", "conormal", np.zeros((2, 3)), np.zeros(2)),
        names="normal has shape (2,); expected (3,)",
    ),
    api_case("reduce-n-by-2", _reduce(np.zeros((3, 2))), names="shape (n, 3)"),
    api_case("brute-force-points-n-by-2", _brute(pts=np.zeros((3, 2))), names="query points must have shape (n, 3)"),
    api_case("brute-force-sources-n-by-2", _brute(src=np.zeros((3, 2))), names="kernel sources must have shape (n, 3)"),
    api_case("kde-sources-n-by-2", _bump(np.zeros((3, 2))), names="kernel sources must have shape (n, 3)"),
    api_case("kde-queries-n-by-2", _sums(points=np.zeros((3, 2))), names="query points must have shape (n, 3)"),
    api_case("exclude-wrong-length", _sums(exclude=[0, 1]), names="exclude (a source index per query point"),
    api_case("l1-shapes-2d", _l1([[1.0, 2.0]], [0.5, 0.5]), names="counts has shape (1, 2)"),
    api_case(
        "solve-initial-shape",
        lambda: __import__("repro.semilinear.solver", fromlist=["solve"]).solve(
            _loop_model()[0], np.ones(5), np.ones(5), [1.0], 0.1
        ),
        names="y_1 has shape (5,); expected (27,)",
    ),
    # wrong space
    api_case("heisenberg-lattice-on-a-euclidean-box", _lattice(0.25, "euclidean"), names="got EuclideanBox"),
    api_case("heisenberg-lattice-on-the-sphere", _lattice(0.25, "sphere"), names="got Sphere"),
    api_case("lattice-spectrum-on-a-box", _nil_spectrum(4, 3, "heisenberg"), names="needs the nilmanifold space"),
    api_case(
        "nil-lattice-on-a-box",
        lambda: __import__("repro.grid.nilmanifold", fromlist=["x"]).nilmanifold_lattice(_space("euclidean"), 4),
        names="needs the nilmanifold space",
    ),
    api_case(
        "so3-spectrum-on-the-sphere",
        _manifold_grid("so3_grid_spectrum", _space("sphere"), 4, 3),
        names="needs the SO(3) space; got Sphere",
    ),
    api_case(
        "simulate-caps-on-a-box",
        _simulate(target=_caps(0.1)),
        names="a target of caps is not a density on the heisenberg",
    ),
    api_case(
        "hybrid-balls-on-the-sphere",
        _hybrid(
            yd=lambda: __import__("repro.targets", fromlist=["x"]).brockett_balls(floor=0.0), space="sphere", eps=0.1
        ),
        names="a target of balls is not a density on the sphere",
    ),
    # out of range and not normalized
    api_case("simulate-balls-outside-the-box", _simulate(target=_balls()), names="every ball of the target"),
    api_case(
        "hybrid-balls-outside-the-box",
        _hybrid(yd=_balls(floor=0.0), space="heisenberg"),
        names="every ball of the target (radius 12.5",
    ),
    api_case(
        "simulate-target-mass", _simulate(target=_ball()), names="integrates to 0.0509937969719 over the heisenberg"
    ),
    api_case(
        "simulate-cosine-of-another-box", _simulate(target=_cosine()), names="the target integrates to 0.0411971839"
    ),
    api_case("hybrid-target-x1000", _hybrid(yd=_scaled_balls(1000.0)), names="the target y^d integrates to 1000"),
    api_case(
        "hybrid-target-x5",
        _hybrid(yd=_scaled_balls(5.0)),
        names="integrates to 5 over the heisenberg space, not 1; divide by it",
    ),
    api_case(
        "hybrid-area-caps-on-the-normalized-sphere",
        _hybrid(yd=_caps(), space="sphere", eps=0.1),
        names="integrates to 0.0795774715459 over the sphere space",
    ),
    api_case(
        "solve-initial-mass-x5", _solve(mass=5.0), names="the initial state y_1 + y_2 integrates to 5 over the grid"
    ),
    api_case("solve-initial-mass-x1000", _solve(mass=1000.0), names="integrates to 1000"),
    api_case(
        "closed-loop-target-x5", lambda: _loop_model(5.0), names="target y^d integrates to 5 over the grid, not 1"
    ),
    api_case("lattice-spectrum-k-too-large", _nil_spectrum(3, 10**6), names="k = 1000000 is above the 81 nodes"),
    api_case(
        "so3-spectrum-k-too-large",
        _manifold_grid("so3_grid_spectrum", _space("so3"), 4, 10**6),
        names="k = 1000000 is above the 1024 nodes",
    ),
    api_case("lattice-theta-zero", _lattice(0.25, theta=0.0), names="must lie in (0, 1); got 0.0"),
    api_case("nil-lattice-theta-1.5", _nil_lattice(4, theta=1.5), names="got 1.5"),
    api_case(
        "exclude-out-of-range",
        _sums(exclude=[0, 1, 2, 7]),
        names="exclude (a source index per query point, -1 for none)[3] = 7 is out of range",
    ),
    api_case("exclude-negative", _sums(exclude=[0, 1, 2, -2]), names="[3] = -2 is out of range"),
    api_case("exclude-fractional", _sums(exclude=[0, 1.5, 2, 3]), names="must hold whole-number indices; got"),
    api_case("exclude-booleans", _sums(exclude=[True, False, True, False]), names="must hold indices, not booleans"),
    api_case("brute-force-eps-0", _brute(eps=0.0), names="kernel width eps must be a positive finite number; got 0.0"),
    api_case("brute-force-block-0", _brute(block=0), names="block must be an integer >= 1; got 0"),
    api_case("brute-force-unknown-geometry", _brute(geometry="torus"), names="unknown kernel geometry 'torus'"),
    api_case(
        "brute-force-sphere-off-the-sphere", _brute(geometry="sphere"), names="kernel sources must lie on the unit"
    ),
    api_case(
        "kde-sphere-sources-off-the-sphere",
        _bump(np.full((4, 3), 2.0), geometry="sphere"),
        names="kernel sources must lie on the unit sphere",
    ),
    api_case(
        "kde-sphere-queries-off-the-sphere",
        _sums(points=np.full((4, 3), 0.5), geometry="sphere"),
        names="query points must lie on the unit sphere",
    ),
    api_case("kde-sphere-eps-above-pi", _bump(np.eye(3), eps=4.0, geometry="sphere"), names="needs eps <= pi"),
    api_case("l1-negative-counts", _l1([3.0, -1.0], [0.5, 0.5]), names="counts must be >= 0"),
    api_case("l1-negative-p", _l1([1.0, 1.0], [1.5, -0.5]), names="cell masses p must be >= 0"),
    api_case("l1-p-not-summing-to-1", _l1([1.0, 1.0], [0.5, 0.6]), names="cell masses p sum to 1.1, not 1"),
    api_case("l1-more-counts-than-agents", _l1([3.0, 3.0], [0.5, 0.5], 4), names="more than n_total = 4"),
    api_case("indices-helper", _helper("require_indices", "idx", [0, 5], 2, 3), names="idx[1] = 5 is out of range"),
    api_case(
        "points-helper-one-point", _helper("require_points", "x", [0.5, 0.5], 3), names="x must have shape (n, 3)"
    ),
    api_case("unit-mass-helper", _helper("require_unit_mass", "f", 5.0), names="f integrates to 5 over the space"),
    # sweep configs name only registered task modules
    api_case(
        "sweep-module-this",
        _sweep_parse('[sweep]\ntask = "linear-gap"\nmodule = "this"\n[grid]\ndelta = [0.1]\n'),
        names="task module 'this' is not a registered task module",
    ),
    api_case(
        "sweep-module-os",
        _sweep_parse('[sweep]\ntask = "linear-gap"\nmodule = "os"\n[grid]\ndelta = [0.1]\n'),
        names="'os' is not a registered task module",
    ),
    api_case(
        "sweep-module-registered-but-missing",
        _sweep_parse('[sweep]\ntask = "t"\nmodule = "no_such_module_xyz"\n[grid]\nx = [1]\n'),
        names="cannot import task module 'no_such_module_xyz'",
        env={"REPRO_TASK_MODULES": "no_such_module_xyz"},
    ),
    cli_case(
        "cli-sweep-module-this",
        "sweep",
        "this.toml",
        "--serial",
        "--out",
        "out",
        names="task module 'this' is not a registered task module",
    ),
    # saved benchmark runs are checked before use; --save is checked before anything runs
    cli_case(
        "bench-compare-without-ratio",
        "bench",
        "--compare",
        "noratio.json",
        "noratio.json",
        names="noratio.json: record 0 ('a') lacks 'ratio'",
    ),
    cli_case(
        "bench-compare-new-without-ratio",
        "bench",
        "--compare",
        "good.json",
        "noratio.json",
        names="noratio.json: record 0 ('a') lacks 'ratio'",
    ),
    cli_case(
        "bench-compare-text-ratio",
        "bench",
        "--compare",
        "textratio.json",
        "good.json",
        names="has ratio = 'x'; expected int or float or null",
    ),
    cli_case(
        "bench-save-read-only",
        "bench",
        "particles-kde",
        "--save",
        f"{READ_ONLY}/b.json",
        names=f"--save '{READ_ONLY}/b.json' is not writable",
    ),
    cli_case(
        "bench-save-a-folder", "bench", "particles-kde", "--save", "adir", names="--save 'adir' is an existing folder"
    ),
    cli_case("bench-save-under-a-file", "bench", "particles-kde", "--save", "afile/b.json", names="'afile' is a file"),
]

CASES += GUARDS + STRICT


def _run_cli(case: Case, cwd: Path, capsys) -> tuple[int, str]:
    if case.subprocess:
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_NUM_THREADS", "MPLBACKEND", "REPRO_PROFILE")}
        env.update({"NUMBA_NUM_THREADS": "1", **case.env})
        out = subprocess.run(
            [sys.executable, "-m", "repro.cli", *case.argv],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=env,
            timeout=120,
        )
        return out.returncode, out.stderr
    code = cli.main(list(case.argv))
    return code, capsys.readouterr().err


@pytest.mark.parametrize("case", CASES)
def test_bad_input_gives_one_line(case: Case, tmp_path: Path, monkeypatch, capsys):
    if READ_ONLY in " ".join(case.argv) and not Path("/sys").is_dir():
        pytest.skip("needs a read-only sysfs (Linux)")
    if case.call is not None:
        monkeypatch.chdir(tmp_path)
        for k, v in case.env.items():
            monkeypatch.setenv(k, v)
        with pytest.raises(ReproInputError) as exc:
            case.call()
        message = str(exc.value)
        assert "\n" not in message and case.names in message, message
        assert not any(tmp_path.iterdir())  # nothing was written before the error
        return
    (tmp_path / "afile").write_text("a file, not a folder\n")
    (tmp_path / "adir").mkdir()
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    if not case.subprocess:
        for k, v in case.env.items():
            monkeypatch.setenv(k, v)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, err = _run_cli(case, tmp_path, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("repro ") and ": error: " in lines[0], lines[0]
    assert case.names in lines[0], lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing was written before the error


def test_profile_flag_beats_the_environment_and_no_hypothesis_folder(tmp_path: Path):
    """REPRO_PROFILE=bogus with --profile ci runs (the flag wins), and the check leaves no .hypothesis/."""
    env = {**os.environ, "REPRO_PROFILE": "bogus", "NUMBA_NUM_THREADS": "1"}
    env.pop("HYPOTHESIS_STORAGE_DIRECTORY", None)
    out = subprocess.run(
        [sys.executable, "-m", "repro.cli", "check", "eq:Mainsysan/sign", "--space", "euclidean", "--profile", "ci"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "1 checks, 1 passed" in out.stdout
    assert not (tmp_path / ".hypothesis").exists()


@pytest.mark.parametrize("delta", [0.1, 0.25])
def test_linear_gap_target_ratio_is_one_plus_one_over_delta(delta: float):
    """max y^d / min y^d = 1 + 1/delta on a grid that resolves the target (cells = 2 is refused above)."""
    from repro.sweep.linear import linear_gap

    out = linear_gap({"space": "euclidean", "cells": 8, "law": "diffusion", "delta": delta}, None)
    assert out["target_ratio"] == pytest.approx(1.0 + 1.0 / delta, rel=1e-12)


def test_bench_names_of_the_readme_are_groups():
    from repro.bench import load_all
    from repro.commands.bench import selected

    benches = load_all()
    assert selected(["manifolds"], benches) == ["manifold-grids"]
    assert selected(["particles", "particles-kde"], benches) == ["particles-sde", "particles-kde"]


# --- the guards let the package's legitimate large runs through ------------------------------------


class _Built(Exception):
    """Raised in place of building a grid once its guard has passed."""


def test_the_brockett_lattice_at_h_1_64_is_not_refused(monkeypatch):
    """4.2e6 nodes (about 2.5 GB measured to build, 7 GB in the gap's eigen-solve) fit the default budget of a
    machine of 16 GiB or more: the builder's guard and the linear task's budget both let it through."""
    from repro.errors import memory_budget, physical_memory
    from repro.grid import builders
    from repro.grid.graph import BUILD_BYTES_PER_NODE
    from repro.sweep.linear import linear_budget

    monkeypatch.delenv("REPRO_MEMORY_BUDGET", raising=False)
    if (physical_memory() or 0) < 16 * 2**30:
        pytest.skip("needs 16 GiB of physical memory")
    seen = []

    def guard(what, nodes, hint, *args):
        seen.append(nodes)
        guard_of_the_module(what, nodes, hint, *args)  # the real guard: must not refuse
        raise _Built

    guard_of_the_module = builders.require_build_memory
    monkeypatch.setattr(builders, "require_build_memory", guard)
    with pytest.raises(_Built):
        builders.heisenberg_lattice(_space("heisenberg"), 1 / 64)
    assert 4.19e6 <= seen[0] <= 4.3e6 and seen[0] * BUILD_BYTES_PER_NODE < memory_budget()[0]
    linear_budget({"space": "heisenberg", "cells": 64, "law": "diffusion", "delta": 0.1})


def test_the_full_reproduction_and_the_shipped_sweeps_are_not_refused():
    from repro.section5 import Mode
    from repro.section5.studies import require_feasible_plan
    from repro.sweep.config import load

    assert require_feasible_plan(Mode(full=True)) > 100
    for path in sorted((ROOT / "examples" / "sweeps").glob("*.toml")):
        assert load(path).size >= 1
