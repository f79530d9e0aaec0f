"""Results of one example run, saved as NPZ (arrays) with a JSON sidecar (config, provenance)."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import provenance
from ..io import write_atomic
from .config import ExampleConfig


@dataclass
class ExampleResult:
    """What a figure or table needs from one run; solvers fill it, figures only read it."""

    name: str
    seed: int
    config: dict[str, Any]
    times: np.ndarray  # curve times
    l1: np.ndarray  # L1 distance of the agents (stopped agents, if interacting) to y^d
    l1_floor: float  # the L1 of N i.i.d. draws from y^d under the same estimator
    snapshots: np.ndarray
    positions: np.ndarray  # (snapshots, N, d)
    moving: np.ndarray | None = None  # moving count at the curve times (interacting)
    moving_at: np.ndarray | None = None  # (snapshots, N) bool (interacting)
    extra: dict[str, Any] = field(default_factory=dict)  # other curves (arrays) and figures (floats)
    wall: float = 0.0

    ARRAYS = ("times", "l1", "snapshots", "positions", "moving", "moving_at")

    def save(self, path: str | Path, command: str | None = None) -> Path:
        path = Path(path)
        arrays = {k: getattr(self, k) for k in self.ARRAYS if getattr(self, k) is not None}
        arrays.update({f"extra_{k}": np.asarray(v) for k, v in self.extra.items() if isinstance(v, np.ndarray)})
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        write_atomic(path, lambda p: p.write_bytes(buf.getvalue()))
        meta = {"name": self.name, "seed": self.seed, "config": self.config, "l1_floor": self.l1_floor,
                "wall": self.wall, "extra": {k: v for k, v in self.extra.items() if not isinstance(v, np.ndarray)}}
        write_atomic(path.with_suffix(".json"), lambda p: p.write_text(json.dumps(meta, indent=1, default=str)))
        provenance.write(path, provenance.collect(seeds=[self.seed], config=self.config, command=command))
        return path

    @classmethod
    def load(cls, path: str | Path) -> "ExampleResult":
        path = Path(path)
        meta = json.loads(path.with_suffix(".json").read_text())
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        extra = dict(meta.get("extra", {}))
        extra.update({k[len("extra_"):]: v for k, v in arrays.items() if k.startswith("extra_")})
        return cls(meta["name"], meta["seed"], meta["config"], arrays["times"], arrays["l1"], meta["l1_floor"],
                   arrays["snapshots"], arrays["positions"], arrays.get("moving"), arrays.get("moving_at"), extra,
                   meta.get("wall", 0.0))

    def at(self, t: float) -> int:
        """Index of curve time t."""
        i = int(np.argmin(np.abs(self.times - t)))
        if abs(self.times[i] - t) > 1e-9 * max(1.0, t):
            raise KeyError(f"time {t} is not on the curve grid")
        return i


def config_of(result: ExampleResult) -> ExampleConfig:
    c = dict(result.config)
    c["beta"] = float(c["beta"])
    for key in ("figures", "snapshots"):
        c[key] = tuple(c[key])
    return ExampleConfig(**c)
