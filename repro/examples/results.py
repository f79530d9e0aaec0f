"""Results of one example run, saved as NPZ (arrays) with a JSON sidecar (config, provenance)."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import provenance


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
    #: the NPZ entry holding the scalars and the configuration as UTF-8 JSON
    META = "meta_json"

    def to_bytes(self) -> bytes:
        """The result as one self-contained NPZ (arrays, plus the metadata as JSON); deterministic."""
        arrays = {k: getattr(self, k) for k in self.ARRAYS if getattr(self, k) is not None}
        arrays.update({f"extra_{k}": np.asarray(v) for k, v in self.extra.items() if isinstance(v, np.ndarray)})
        meta = {"name": self.name, "seed": self.seed, "config": self.config, "l1_floor": self.l1_floor,
                "wall": self.wall, "extra": {k: v for k, v in self.extra.items() if not isinstance(v, np.ndarray)}}
        arrays[self.META] = np.frombuffer(json.dumps(meta, sort_keys=True, default=str).encode(), dtype=np.uint8)
        buf = io.BytesIO()
        _savez_deterministic(buf, arrays)
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> "ExampleResult":
        with np.load(io.BytesIO(data)) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(arrays.pop(cls.META).tobytes().decode())
        extra = dict(meta.get("extra", {}))
        extra.update({k[len("extra_"):]: v for k, v in arrays.items() if k.startswith("extra_")})
        return cls(meta["name"], meta["seed"], meta["config"], arrays["times"], arrays["l1"], meta["l1_floor"],
                   arrays["snapshots"], arrays["positions"], arrays.get("moving"), arrays.get("moving_at"), extra,
                   meta.get("wall", 0.0))

    def save(self, path: str | Path, command: str | None = None, record: dict[str, Any] | None = None,
             inputs: list[dict[str, Any]] | None = None, data: bytes | None = None) -> Path:
        """Write the NPZ atomically with its provenance sidecar (content hash, seeds, configuration)."""
        blob = data if data is not None else self.to_bytes()
        rec = record if record is not None else provenance.collect(seeds=[self.seed], config=self.config,
                                                                   command=command)
        return provenance.write_file(path, lambda p: p.write_bytes(blob), rec, inputs)

    @classmethod
    def load(cls, path: str | Path) -> "ExampleResult":
        """Read a saved result after verifying it against its provenance record."""
        provenance.verify(path)
        return cls.from_bytes(Path(path).read_bytes())

    def at(self, t: float) -> int:
        """Index of curve time t."""
        i = int(np.argmin(np.abs(self.times - t)))
        if abs(self.times[i] - t) > 1e-9 * max(1.0, t):
            raise KeyError(f"time {t} is not on the curve grid")
        return i


def _savez_deterministic(buf, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` with fixed zip timestamps, so equal results give equal bytes."""
    import zipfile

    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asanyarray(arr), allow_pickle=False)
            zf.writestr(info, member.getvalue())
