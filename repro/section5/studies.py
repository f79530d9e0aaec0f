"""Seed ensembles, the numbers of Section V, and the parameter studies the paper states but
does not show (k and eps for the Brockett example with interaction).

Every function takes the :class:`~repro.section5.mode.Mode` and a *run source*
``runs(cfg, seed) -> ExampleResult`` (in ``repro reproduce``, the keyed task cache; by
default, runs made once per process), and returns tidy pandas tables; figures read the tables.
:func:`plan` lists every (configuration, seed) the numbers and studies read, from the same
declarations, so the runs can be computed (and cached) before the tables are assembled.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from typing import Callable

from ..examples.config import AS_STATED, ExampleConfig
from ..examples.results import ExampleResult
from ..examples.run import run_example
from .mode import NAMES, Mode

#: where runs come from: ``runs(cfg, seed) -> ExampleResult``
RunSource = Callable[[ExampleConfig, int], ExampleResult]

_RUNS: dict[tuple[str, int], ExampleResult] = {}


def cached_run(cfg: ExampleConfig, seed: int) -> ExampleResult:
    """Run (cfg, seed) once per process (the default run source)."""
    key = (json.dumps(cfg.to_dict(), sort_keys=True, default=str), seed)
    if key not in _RUNS:
        _RUNS[key] = run_example(cfg, seed)
    return _RUNS[key]


def ensemble(cfg: ExampleConfig, seeds: int, runs: RunSource = cached_run) -> list[ExampleResult]:
    """Seeds 0..seeds-1 of an example."""
    return [runs(cfg, seed) for seed in range(seeds)]


def summary(results: list[ExampleResult], t: float = 100.0) -> dict:
    """Moving count, L1 and time to 90% stopped at time t, as mean and sd over the seeds."""
    cfg = results[0].config
    N = cfg["n_agents"]
    out = {"runs": len(results), "N": N}
    l1 = np.array([r.l1[r.at(t)] for r in results])
    out.update(l1_mean=float(l1.mean()), l1_sd=float(l1.std(ddof=1)) if len(l1) > 1 else 0.0,
               l1_floor=float(results[0].l1_floor))
    if results[0].moving is not None:
        mv = np.array([r.moving[r.at(t)] for r in results], dtype=float)
        t90 = []
        for r in results:
            hit = np.flatnonzero(r.moving <= 0.1 * N)
            t90.append(float(r.times[hit[0]]) if hit.size else float("nan"))
        out.update(moving_mean=float(mv.mean()), moving_sd=float(mv.std(ddof=1)) if len(mv) > 1 else 0.0,
                   t90_mean=float(np.nanmean(t90)) if np.isfinite(t90).any() else float("nan"),
                   t90_reached=int(np.isfinite(t90).sum()))
    return out


@dataclass(frozen=True)
class NumberRow:
    quantity: str
    paper: str
    ours: str
    setting: str
    note: str


def _pm(mean: float, sd: float, digits: int = 1) -> str:
    return f"{mean:.{digits}f} +- {sd:.{digits}f}"


STATED = "as stated (probability densities in the rates)"
AGENTS = "densities in agents per unit volume, D = 20"


def number_settings(mode: Mode) -> dict[str, tuple[ExampleConfig, int]]:
    """The settings of the numbers table: label -> (configuration, number of seeds)."""
    seeds = mode.number_seeds
    base = mode.config("brockett-interacting")
    return {
        f"brockett-interacting: {STATED}": (base.with_(**AS_STATED["brockett-interacting"]), seeds),
        f"brockett-interacting: {AGENTS}": (base, seeds),
        "sphere-interacting": (mode.config("sphere-interacting"), seeds),
        "brockett at the interacting example's N": (
            mode.config("brockett").with_(n_agents=base.n_agents, seeds=seeds), min(seeds, 3)),
        "brockett at the paper's N": (mode.config("brockett"), 1),
    }


def numbers(mode: Mode, runs: RunSource = cached_run) -> tuple[pd.DataFrame, dict]:
    """The numbers table (paper value beside ours) and the raw summaries it was built from."""
    rows: list[NumberRow] = []
    settings = number_settings(mode)
    raw: dict = {label: summary(ensemble(cfg, n, runs)) for label, (cfg, n) in settings.items()}
    base = settings[f"brockett-interacting: {AGENTS}"][0]

    # Example V.3: 40 agents moving at t = 100 s
    for label in (STATED, AGENTS):
        s = raw[f"brockett-interacting: {label}"]
        rows.append(NumberRow("Brockett with interaction: agents moving at t = 100 s", "40",
                              _pm(s["moving_mean"] * 1000 / s["N"], s["moving_sd"] * 1000 / s["N"]),
                              label, f"per 1000 agents; N = {s['N']}, {s['runs']} seeds"))
    # Example V.4: 62 agents moving at t = 100 s (k not given)
    sph = settings["sphere-interacting"][0]
    s = raw["sphere-interacting"]
    rows.append(NumberRow("S^2 with interaction: agents moving at t = 100 s", "62",
                          _pm(s["moving_mean"] * 1000 / s["N"], s["moving_sd"] * 1000 / s["N"]),
                          f"k = {sph.k} (not given), eps = 0.1, densities for the normalized area",
                          f"per 1000 agents; N = {s['N']}, {s['runs']} seeds"))
    # L1 at t = 100 s: with interaction smaller than without (N = 1000 in both, like for like)
    s_lin = raw["brockett at the interacting example's N"]
    s_int = raw[f"brockett-interacting: {AGENTS}"]
    rows.append(NumberRow("L1 at t = 100 s, with interaction (stopped agents) vs without (all agents)",
                          "smaller with interaction",
                          f"{s_int['l1_mean']:.3f} vs {s_lin['l1_mean']:.3f}",
                          f"same N = {base.n_agents}, same estimator (10^3 cells); floors "
                          f"{s_int['l1_floor']:.3f} and {s_lin['l1_floor']:.3f}",
                          "smaller" if s_int["l1_mean"] < s_lin["l1_mean"] else "not smaller"))
    full_lin = settings["brockett at the paper's N"][0]
    s_full = raw["brockett at the paper's N"]
    rows.append(NumberRow("L1 at t = 100 s, the paper's own comparison (N = 10,000 without vs 1,000 with)",
                          "smaller with interaction", f"{s_int['l1_mean']:.3f} vs {s_full['l1_mean']:.3f}",
                          f"floors {s_int['l1_floor']:.3f} (N = {base.n_agents}) and {s_full['l1_floor']:.3f} "
                          f"(N = {full_lin.n_agents})",
                          "not like for like: the sampling floor depends on N"))
    return pd.DataFrame([r.__dict__ for r in rows]), raw


def study_settings(mode: Mode, parameter: str, values, **fixed) -> list[tuple[float, ExampleConfig, int]]:
    """(value, configuration, number of seeds) of a study of one parameter of Example V.3."""
    base = mode.config("brockett-interacting").with_(**fixed)
    return [(v, base.with_(**{parameter: v}), mode.study_seeds) for v in values]


def study(mode: Mode, parameter: str, values, runs: RunSource = cached_run, **fixed) -> pd.DataFrame:
    """Sweep one parameter of the Brockett example with interaction; one row per (value, seed)."""
    rows = []
    for v, cfg, seeds in study_settings(mode, parameter, values, **fixed):
        for r in ensemble(cfg, seeds, runs):
            N = cfg.n_agents
            stopped0 = ~r.moving_at[-1]
            hit = np.flatnonzero(r.moving <= 0.1 * N)
            rows.append({parameter: v, "seed": r.seed, **{k: fixed[k] for k in fixed},
                         "moving_fraction_at_100": float(r.moving[r.at(100.0)] / N),
                         "l1_at_100": float(r.l1[r.at(100.0)]), "l1_floor": float(r.l1_floor),
                         "time_to_90pct_stopped": float(r.times[hit[0]]) if hit.size else float("nan"),
                         "restarts": int(r.extra["switches"][1]),
                         "mean_travel_of_stopped": float(np.linalg.norm(
                             r.positions[-1][stopped0] - r.positions[0][stopped0], axis=1).mean())
                         if stopped0.any() else float("nan")})
    return pd.DataFrame(rows)


#: the values of the studies: the paper names k = 10, 500 (its value), 50000 and eps = 0.1, 5 (its
#: value), 20; the others fill the decades between them
K_VALUES = (10.0, 50.0, 500.0, 2000.0, 10000.0, 50000.0)
EPS_VALUES = (0.1, 0.5, 1.0, 2.0, 5.0, 20.0)
#: the eps study's two kernel estimates: the theory's (stopped agents, no self term) and eq. (kern) read literally
EPS_ESTIMATES = {"stopped agents (K_i(y) = F_i(y_2))": {},
                 "all agents, self included (eq. kern)": {"density_from": "all", "self_count": True}}


def k_study(mode: Mode, runs: RunSource = cached_run) -> pd.DataFrame:
    """k from 10 to 50000: slow transitions for small k, premature stops for large k."""
    return study(mode, "k", K_VALUES, runs)


def eps_study(mode: Mode, runs: RunSource = cached_run) -> pd.DataFrame:
    """eps from 0.1 to 20, with the theory's estimate (stopped agents, no self term) and the text's
    literal sum over all agents including each agent's own kernel term."""
    parts = []
    for label, fixed in EPS_ESTIMATES.items():
        part = study(mode, "eps", EPS_VALUES, runs, **fixed)
        part["estimate"] = label
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


def plan_settings(mode: Mode) -> list[tuple[ExampleConfig, int]]:
    """(configuration, number of seeds) of everything the figures, the numbers and the studies read."""
    settings = [(mode.config(name), mode.figure_seeds(name)) for name in NAMES]
    settings += list(number_settings(mode).values())
    studies = study_settings(mode, "k", K_VALUES)
    for fixed in EPS_ESTIMATES.values():
        studies += study_settings(mode, "eps", EPS_VALUES, **fixed)
    return settings + [(cfg, n) for _, cfg, n in studies]


def require_feasible_plan(mode: Mode) -> int:
    """The number of runs of a reproduction (before repeats are merged), refused at once, from the
    declarations alone, when the runs are more than a sweep may hold (``repro.sweep.config.MAX_TASKS``),
    their agent-steps together more than REPRO_MAX_STEPS, or one run cannot fit or finish
    (``repro.examples.run.require_feasible``)."""
    from ..errors import ReproInputError, require_steps
    from ..examples.run import require_feasible
    from ..sweep.config import MAX_TASKS

    settings = plan_settings(mode)
    runs = sum(n for _, n in settings)
    if runs > MAX_TASKS:
        raise ReproInputError(f"the reproduction in mode {mode.name} makes {runs} runs (--seeds = {mode.seeds}), above "
                              f"the limit of {MAX_TASKS} tasks of a sweep; give fewer --seeds")
    for cfg, _ in settings:
        require_feasible(cfg)
    work = sum(n * cfg.n_agents * cfg.horizon / cfg.dt for cfg, n in settings)
    require_steps(f"the reproduction in mode {mode.name} ({runs} runs)", work, "give fewer --agents or --seeds")
    return runs


def plan(mode: Mode) -> list[tuple[ExampleConfig, int]]:
    """Every (configuration, seed) the figures, the numbers and the studies read, without repeats."""
    wanted = [(cfg, s) for cfg, n in plan_settings(mode) for s in range(n)]
    seen, out = set(), []
    for cfg, s in wanted:
        k = (json.dumps(cfg.to_dict(), sort_keys=True, default=str), s)
        if k not in seen:
            seen.add(k)
            out.append((cfg, s))
    return out
