"""Sweepable task of the Section V examples: one run of an example with its parameters changed.

``section5-example`` runs ``repro.examples.run_example`` on the example's configuration (quick
or the paper's N) with the swept parameters replaced, and reports the figures of the numbers
table and the parameter studies at the end of the horizon.  The run's integer seed is drawn
from the task's SeedSequence, so a sweep over ``replicates`` gives independent runs that do not
depend on the worker count.  The k and eps studies of ``repro reproduce`` are this task over
k and eps (see examples/sweeps/brockett-k-eps.toml).
"""

from __future__ import annotations

import numpy as np

from ..examples.config import KERNELS
from .tasks import Param, task

EXAMPLES = ("brockett", "so3", "brockett-interacting", "sphere-interacting")

PARAMS = {
    "example": Param(str, "brockett-interacting", "Section V example", choices=EXAMPLES),
    "full": Param(bool, False, "the paper's number of agents (else the quick configuration's)"),
    "n_agents": Param(int, 0, "number of agents (0: the configuration's)"),
    "horizon": Param(float, 100.0, "final time (s)", positive=True),
    "k": Param(float, 0.0, "reaction gain k (interacting examples; 0: the configuration's)"),
    "eps": Param(float, 0.0, "kernel width eps (interacting examples; 0: the configuration's)"),
    "D": Param(float, 0.0, "speed scale D (0: the configuration's)"),
    "density_units": Param(str, "config", "units of the densities in the rates",
                           choices=("config", "probability", "agents")),
    "density_from": Param(str, "config", "agents in the kernel estimate", choices=("config", "stopped", "all")),
    "self_count": Param(str, "config", "keep each agent's own kernel term", choices=("config", "yes", "no")),
}

#: outputs are finite: without interaction every agent moves (fraction 1); ``reached_90pct`` is 0 when
#: fewer than 90% have stopped by the horizon, and ``time_to_90pct_stopped`` is then the horizon
OUTPUTS = ("l1_end", "l1_floor", "moving_fraction_end", "reached_90pct", "time_to_90pct_stopped", "agents", "run_seed")


def example_config(params: dict):
    """The example's configuration with the swept parameters replaced."""
    from ..errors import ReproInputError
    from ..examples import config

    cfg = config(params["example"], quick=not params["full"])
    changes: dict = {"horizon": params["horizon"],
                     "snapshots": tuple(t for t in cfg.snapshots if t <= params["horizon"]) or (0.0,)}
    if params["n_agents"]:
        changes["n_agents"] = params["n_agents"]
    if params["D"]:
        changes["D"] = params["D"]
    for name in ("k", "eps"):
        if params[name]:
            if not cfg.interacting:
                raise ReproInputError(f"{name} applies to the interacting examples; {cfg.name} has none")
            changes[name] = params[name]
    for name in ("density_units", "density_from"):
        if params[name] != "config":
            changes[name] = params[name]
    if params["self_count"] != "config":
        changes["self_count"] = params["self_count"] == "yes"
    if cfg.horizon % cfg.curve_every or params["horizon"] % cfg.curve_every:
        raise ReproInputError(f"horizon must be a multiple of {cfg.curve_every} s; got {params['horizon']}")
    return cfg.with_(**changes)


def example_budget(params: dict) -> None:
    """Refuse a run whose agent-steps, time steps or memory exceed the budgets (``repro.examples.require_feasible``)."""
    from ..examples.run import require_feasible

    require_feasible(example_config(params))


@task("section5-example", params=PARAMS, outputs=OUTPUTS, version="1", kernels=KERNELS, budget=example_budget)
def section5_example(params: dict, seed: np.random.SeedSequence) -> dict[str, float]:
    """One run of a Section V example; figures at the end of the horizon."""
    from ..examples import run_example

    cfg = example_config(params)
    run_seed = int(seed.generate_state(1)[0])
    r = run_example(cfg, run_seed)
    N = cfg.n_agents
    moving, reached, t90 = 1.0, 0.0, float(cfg.horizon)
    if r.moving is not None:
        hit = np.flatnonzero(r.moving <= 0.1 * N)
        moving = float(r.moving[-1] / N)
        if hit.size:
            reached, t90 = 1.0, float(r.times[hit[0]])
    values = (float(r.l1[-1]), float(r.l1_floor), moving, reached, t90, float(N), float(run_seed))
    return dict(zip(OUTPUTS, values))
