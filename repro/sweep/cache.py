"""Per-task result files: ``<out>/tasks/<key>.json``, each written atomically.

A record holds the task key, its canonical configuration, the seed entropy, the outputs
(floats, which JSON stores in their shortest round-trip form, so a cached result is the
computed one bit for bit), the time it took, where it ran, and the provenance of the run that
made it.  Files are written with :func:`repro.io.write_json_atomic` (temporary file, fsync,
rename), so a sweep killed at any instant leaves only complete records and, at worst, a
stray temporary file, which a later run removes once it is a minute old.  A record that does not parse or does not
match its task (a file damaged outside the sweep) is reported and recomputed, never trusted.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..io import write_json_atomic
from .keys import TaskSpec


#: age (seconds) after which a temporary file in the cache is taken as left by a killed run
STALE_SECONDS = 60.0


@dataclass(frozen=True)
class TaskCache:
    """The directory of per-task records of one output folder (shared by every sweep in it)."""

    root: Path

    @property
    def folder(self) -> Path:
        return self.root / "tasks"

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def clean_temporaries(self, older_than: float = STALE_SECONDS) -> list[Path]:
        """Remove temporary files left by a run that was killed while writing.

        A write lives for milliseconds; only temporaries older than ``older_than`` seconds are
        removed, so a sweep running at the same time into the same folder is not disturbed.
        """
        if not self.folder.exists():
            return []
        now = time.time()
        stale = []
        for p in sorted(self.folder.glob(".*.json.*.tmp")):
            try:
                if now - p.stat().st_mtime > older_than:
                    p.unlink()
                    stale.append(p)
            except FileNotFoundError:  # renamed or removed meanwhile
                pass
        return stale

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
        return rec

    def store(self, spec: TaskSpec, result: dict[str, Any], provenance: dict[str, Any]) -> Path:
        """Write the record of a finished task atomically."""
        record = {
            "key": spec.key,
            "config": spec.canonical(),
            "entropy": f"{spec.entropy:064x}",
            "outputs": result["outputs"],
            "seconds": result.get("seconds"),
            "host": result.get("host"),
            "provenance": provenance,
        }
        return write_json_atomic(self.path(spec.key), record)
