"""Task keys and seeds: a stable hash of a task's canonical configuration.

The canonical configuration of one task is the JSON text (sorted keys, no spaces, floats in
Python's shortest round-trip form) of

    {"scheme": 1, "task": name, "version": task version, "params": {...every parameter...},
     "replicate": r, "seed": root seed}

Its SHA-256 digest names the task (``key``, the first 20 hex digits) and seeds it: the task's
stream is ``SeedSequence(entropy=int(digest, 16))``.  Nothing else enters: not the position of
the task in the grid, the number of workers, the scheduling order or the machine, so a result
depends only on its configuration.  Parameters are coerced to their declared kind before
hashing (delta = 1 and delta = 1.0 are the same task).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

SCHEME = 1
KEY_LENGTH = 20


def canonical_json(data: Any) -> str:
    """The canonical text of plain data (dicts, lists, str, int, float, bool)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


@dataclass(frozen=True)
class TaskSpec:
    """One task of a sweep: which task, with which parameters, replicate and root seed.

    ``params`` is a tuple of (name, value) pairs in the task's declared order; everything is a
    builtin (str, int, float, bool), so a spec pickles as plain data.
    """

    task: str
    module: str
    version: str
    params: tuple[tuple[str, Any], ...]
    replicate: int = 0
    seed: int = 0

    def canonical(self) -> dict[str, Any]:
        return {"scheme": SCHEME, "task": self.task, "version": self.version, "params": dict(self.params),
                "replicate": self.replicate, "seed": self.seed}

    @cached_property
    def digest(self) -> str:
        return hashlib.sha256(canonical_json(self.canonical()).encode("ascii")).hexdigest()

    @property
    def key(self) -> str:
        """The task key: first 20 hex digits of the SHA-256 of the canonical configuration."""
        return self.digest[:KEY_LENGTH]

    @property
    def entropy(self) -> int:
        """The 256-bit entropy of the task's SeedSequence."""
        return int(self.digest, 16)

    def seed_sequence(self) -> np.random.SeedSequence:
        return np.random.SeedSequence(entropy=self.entropy)

    def payload(self) -> dict[str, Any]:
        """What a worker receives: plain data only (no config objects, no closures)."""
        return {"key": self.key, "task": self.task, "module": self.module, "params": dict(self.params),
                "entropy": self.entropy}
