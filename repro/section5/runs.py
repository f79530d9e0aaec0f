"""One (example, seed) run of Section V as a keyed task of the sweep cache (``section5-run``).

The task's parameters are the example's whole configuration (canonical JSON) and the seed; its
version carries the fingerprint of the code a run can reach (:func:`code_fingerprint`, the
import closure of this module), so its key covers everything that changes the result: mode, N,
seeds, every configuration value, and the code.  A result of another mode, configuration or
code is never reused.  The run's random streams are keyed by (example, seed) as in
``repro run``, not by the task key, so a cached run and a fresh ``repro run`` of the same seed
agree.

The task returns the run's :class:`~repro.examples.results.ExampleResult` as NPZ bytes (the
cache keeps them as ``tasks/<key>.npz`` with their hash) and, as outputs, the figures that a
sweep table of runs would show.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from ..examples.config import KERNELS, ExampleConfig
from ..examples.results import ExampleResult
from ..fingerprint import fingerprint
from ..sweep.keys import TaskSpec
from ..sweep.tasks import Param, task

TASK = "section5-run"
VERSION = "1"
OUTPUTS = ("l1_end", "l1_floor", "agents", "wall")


def code_fingerprint() -> str:
    """Fingerprint of every module of the package that a run can import (:mod:`repro.fingerprint`)."""
    return fingerprint(__name__)


def config_json(cfg: ExampleConfig) -> str:
    return json.dumps(cfg.to_dict(), sort_keys=True, separators=(",", ":"), default=str)


def config_from_json(text: str) -> ExampleConfig:
    """The :class:`ExampleConfig` of a task's ``config`` parameter."""
    d = json.loads(text)
    d["beta"] = float(d["beta"])
    for key in ("figures", "snapshots"):
        d[key] = tuple(d[key])
    return ExampleConfig(**d)


def run_spec(cfg: ExampleConfig, seed: int, mode: str) -> TaskSpec:
    """The keyed task of one run (the mode is part of the key, as a label)."""
    params = (("config", config_json(cfg)), ("seed", int(seed)), ("mode", mode))
    return TaskSpec(TASK, __name__, f"{VERSION}+{code_fingerprint()}", params)


@task(TASK, params={"config": Param(str, help="the example's configuration (canonical JSON)"),
                    "seed": Param(int, 0, "the run's seed"),
                    "mode": Param(str, "quick", "the reproduction mode (a label in the key)")},
      outputs=OUTPUTS, version=VERSION, artifact=True, kernels=KERNELS)
def section5_run(params: dict[str, Any], seed: np.random.SeedSequence) -> dict[str, Any]:
    """One seed of one Section V example; the result as NPZ bytes."""
    from ..examples.run import run_example

    cfg = config_from_json(params["config"])
    r = run_example(cfg, params["seed"])
    outputs = {"l1_end": float(r.l1[-1]), "l1_floor": float(r.l1_floor), "agents": float(cfg.n_agents),
               "wall": float(r.wall)}
    r.wall = 0.0  # the saved result does not depend on the machine's speed (the record keeps the time)
    return {"outputs": outputs, "artifact": r.to_bytes()}


def load_run(data: bytes) -> ExampleResult:
    return ExampleResult.from_bytes(data)
