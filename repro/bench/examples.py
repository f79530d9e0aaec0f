"""Wall time of each Section V example (one seed) at the paper's size (``--quick``: the quick
configuration), with its throughput in agent-steps per second.

Baseline: the share of the ten-minute budget of ``repro reproduce --full`` per example run
(600 s / the number of runs that mode makes); the ratio is budget share / wall time (> 1 is
within budget).
"""

from __future__ import annotations

import time

from . import BenchRecord, benchmark

FULL_BUDGET_S = 600.0
#: distinct runs of each example in ``repro reproduce --full``: figure seeds, the numbers table
#: (as-stated units, N = 1000 without interaction) and the k and eps studies
RUNS_FULL = {"brockett": 5, "so3": 2, "brockett-interacting": 41, "sphere-interacting": 10}


@benchmark("examples")
def examples(quick: bool = False) -> list[BenchRecord]:
    from ..examples import NAMES, config, run_example

    records = []
    share = FULL_BUDGET_S / sum(RUNS_FULL.values())
    for name in NAMES:
        cfg = config(name, quick=quick)
        run_example(cfg.with_(horizon=1.0, snapshots=(0.0, 1.0)), 0)  # compile and warm the caches
        t0 = time.perf_counter()
        r = run_example(cfg, 0)
        wall = time.perf_counter() - t0
        steps = round(cfg.horizon / cfg.dt) * cfg.n_agents
        records.append(BenchRecord(f"example {name} (N = {cfg.n_agents})", wall, "s", share, share / wall,
                                   "budget share of repro reproduce --full per run", "ratio >= 1",
                                   {"agent_steps_per_s": steps / r.wall if r.wall else None, "solver_s": r.wall,
                                    "dt": cfg.dt, "horizon": cfg.horizon}))
    return records
