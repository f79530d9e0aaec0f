"""Per-task result files: ``<out>/tasks/<key>.json`` (and ``<key>.npz`` for array results).

A record holds the task key, its canonical configuration, the seed entropy, the outputs
(floats, which JSON stores in their shortest round-trip form, so a cached result is the
computed one bit for bit), the time it took, where it ran, and the provenance of the run that
made it.  A task that returns arrays (``artifact``: NPZ bytes) has them written first to
``<key>.npz`` and named in the record with their SHA-256 and size; the record is written last.
Every file is written atomically (temporary file, fsync, rename), so a run killed at any
instant leaves complete records, at worst an artifact without its record (recomputed), and
stray temporary files, which a later run removes once they are a minute old.  A record that
does not parse, does not match its task, or whose artifact differs from its hash (a file damaged
outside the run) is reported and recomputed, never trusted.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..io import STALE_SECONDS, clean_temporaries, sha256_bytes, sha256_file, write_bytes_atomic, write_json_atomic
from .keys import TaskSpec

__all__ = ["TaskCache", "STALE_SECONDS"]


@dataclass(frozen=True)
class TaskCache:
    """The directory of per-task records of one output folder (shared by every sweep in it)."""

    root: Path

    @property
    def folder(self) -> Path:
        return Path(self.root) / "tasks"

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def artifact_path(self, key: str) -> Path:
        return self.folder / f"{key}.npz"

    def clean_temporaries(self, older_than: float = STALE_SECONDS) -> list[Path]:
        """Remove temporary files left by a run that was killed while writing, anywhere in the root.

        A temporary whose writer is dead (its lock free) is removed at once; one without the lock mark
        only when older than ``older_than`` seconds (:func:`repro.io.clean_temporaries`), so a sweep
        running at the same time into the same folder is not disturbed.
        """
        return clean_temporaries(self.root, older_than)

    def load(self, spec: TaskSpec) -> dict[str, Any] | None:
        """The record of ``spec`` if a valid one exists; None if absent; raises ValueError if damaged."""
        p = self.path(spec.key)
        if not p.exists():
            return None
        try:
            rec = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{p.name} does not parse ({exc})") from None
        if not isinstance(rec, dict) or rec.get("key") != spec.key or rec.get("config") != spec.canonical():
            raise ValueError(f"{p.name} does not hold the record of task {spec.key}")
        out = rec.get("outputs")
        if not isinstance(out, dict) or not all(isinstance(v, float) and math.isfinite(v) for v in out.values()):
            raise ValueError(f"{p.name} has no valid outputs")
        art = rec.get("artifact")
        if art is not None:
            a = self.artifact_path(spec.key)
            if not a.is_file():
                raise ValueError(f"{p.name} names the artifact {a.name}, which is missing")
            if a.stat().st_size != art.get("size") or sha256_file(a) != art.get("sha256"):
                raise ValueError(f"{a.name} differs from the hash in {p.name}")
        return rec

    def artifact(self, spec: TaskSpec) -> bytes:
        """The verified artifact bytes of a finished task (ValueError if absent or damaged)."""
        rec = self.load(spec)
        if rec is None or rec.get("artifact") is None:
            raise ValueError(f"task {spec.key} has no finished artifact")
        data = self.artifact_path(spec.key).read_bytes()
        if sha256_bytes(data) != rec["artifact"]["sha256"]:
            raise ValueError(f"{spec.key}.npz changed while it was read")
        return data

    def store(self, spec: TaskSpec, result: dict[str, Any], provenance: dict[str, Any]) -> Path:
        """Write the record of a finished task atomically (its artifact first, if it has one)."""
        record = {
            "key": spec.key,
            "config": spec.canonical(),
            "entropy": f"{spec.entropy:064x}",
            "outputs": result["outputs"],
            "seconds": result.get("seconds"),
            "host": result.get("host"),
            "provenance": provenance,
        }
        blob = result.get("artifact")
        if blob is not None:
            a = write_bytes_atomic(self.artifact_path(spec.key), blob)
            record["artifact"] = {"file": a.name, "sha256": sha256_bytes(blob), "size": len(blob)}
        return write_json_atomic(self.path(spec.key), record)
