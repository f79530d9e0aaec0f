"""Seed ensembles, the numbers of Section V, and the parameter studies the paper states but
does not show (k and eps for the Brockett example with interaction).

Everything here runs examples and returns tidy pandas tables; figures read the tables.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .config import AS_STATED, ExampleConfig, config
from .results import ExampleResult
from .run import run_example


_RUNS: dict[tuple[str, int], ExampleResult] = {}


def cached_run(cfg: ExampleConfig, seed: int, progress: bool = False) -> ExampleResult:
    """Run (cfg, seed) once per process: the numbers, the figures and the studies share runs."""
    key = (json.dumps(cfg.to_dict(), sort_keys=True, default=str), seed)
    if key not in _RUNS:
        _RUNS[key] = run_example(cfg, seed, progress)
    return _RUNS[key]


def ensemble(cfg: ExampleConfig, seeds: int | None = None, progress: bool = False) -> list[ExampleResult]:
    """Seeds 0..seeds-1 of an example (its own seed count by default)."""
    return [cached_run(cfg, seed, progress) for seed in range(seeds or cfg.seeds)]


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


def numbers(quick: bool = False, progress: bool = False) -> tuple[pd.DataFrame, dict]:
    """The numbers table (paper value beside ours) and the raw summaries it was built from."""
    raw: dict = {}
    rows: list[NumberRow] = []
    seeds = 3 if quick else 10

    # Example V.3: 40 agents moving at t = 100 s
    base = config("brockett-interacting", quick)
    stated = base.with_(**AS_STATED["brockett-interacting"])
    for label, cfg in (("as stated (probability densities in the rates)", stated),
                       ("densities in agents per unit volume, D = 20", base)):
        s = summary(ensemble(cfg, seeds, progress))
        raw[f"brockett-interacting: {label}"] = s
        rows.append(NumberRow("Brockett with interaction: agents moving at t = 100 s", "40",
                              _pm(s["moving_mean"] * 1000 / s["N"], s["moving_sd"] * 1000 / s["N"]),
                              label, f"per 1000 agents; N = {s['N']}, {s['runs']} seeds"))
    # Example V.4: 62 agents moving at t = 100 s (k not given)
    sph = config("sphere-interacting", quick)
    s = summary(ensemble(sph, seeds, progress))
    raw["sphere-interacting"] = s
    rows.append(NumberRow("S^2 with interaction: agents moving at t = 100 s", "62",
                          _pm(s["moving_mean"] * 1000 / s["N"], s["moving_sd"] * 1000 / s["N"]),
                          f"k = {sph.k} (not given), eps = 0.1, densities for the normalized area",
                          f"per 1000 agents; N = {s['N']}, {s['runs']} seeds"))
    # L1 at t = 100 s: with interaction smaller than without (N = 1000 in both, like for like)
    lin = config("brockett", quick).with_(n_agents=base.n_agents, seeds=seeds)
    s_lin = summary(ensemble(lin, min(seeds, 3), progress))
    s_int = raw["brockett-interacting: densities in agents per unit volume, D = 20"]
    raw["brockett at the interacting example's N"] = s_lin
    rows.append(NumberRow("L1 at t = 100 s, with interaction (stopped agents) vs without (all agents)",
                          "smaller with interaction",
                          f"{s_int['l1_mean']:.3f} vs {s_lin['l1_mean']:.3f}",
                          f"same N = {base.n_agents}, same estimator (10^3 cells); floors "
                          f"{s_int['l1_floor']:.3f} and {s_lin['l1_floor']:.3f}",
                          "smaller" if s_int["l1_mean"] < s_lin["l1_mean"] else "not smaller"))
    full_lin = config("brockett", quick)
    s_full = summary(ensemble(full_lin, 1, progress))
    raw["brockett at the paper's N"] = s_full
    rows.append(NumberRow("L1 at t = 100 s, the paper's own comparison (N = 10,000 without vs 1,000 with)",
                          "smaller with interaction", f"{s_int['l1_mean']:.3f} vs {s_full['l1_mean']:.3f}",
                          f"floors {s_int['l1_floor']:.3f} (N = {base.n_agents}) and {s_full['l1_floor']:.3f} "
                          f"(N = {full_lin.n_agents})",
                          "not like for like: the sampling floor depends on N"))
    return pd.DataFrame([r.__dict__ for r in rows]), raw


def study(parameter: str, values, quick: bool = False, seeds: int | None = None, progress: bool = False,
          **fixed) -> pd.DataFrame:
    """Sweep one parameter of the Brockett example with interaction; one row per (value, seed)."""
    base = config("brockett-interacting", quick).with_(**fixed)
    rows = []
    for v in values:
        cfg = base.with_(**{parameter: v})
        for r in ensemble(cfg, seeds or (2 if quick else 3), progress):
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


def k_study(quick: bool = False, progress: bool = False) -> pd.DataFrame:
    """k in {10, 500, 50000}: slow transitions for small k, premature stops for large k."""
    return study("k", [10.0, 500.0, 50000.0], quick, progress=progress)


def eps_study(quick: bool = False, progress: bool = False) -> pd.DataFrame:
    """eps in {0.1, 5, 20}, with the theory's estimate (stopped agents, no self term) and the text's
    literal sum over all agents including each agent's own kernel term."""
    a = study("eps", [0.1, 5.0, 20.0], quick, progress=progress)
    a["estimate"] = "stopped agents (K_i(y) = F_i(y_2))"
    b = study("eps", [0.1, 5.0, 20.0], quick, progress=progress, density_from="all", self_count=True)
    b["estimate"] = "all agents, self included (eq. kern)"
    return pd.concat([a, b], ignore_index=True)
