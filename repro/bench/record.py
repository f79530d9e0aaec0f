"""Saved benchmark runs (``repro bench --save``) and their comparison (``repro bench --compare``).

A saved file is JSON: ``{"machine": {...}, "records": [BenchRecord.to_json(), ...]}``.  The
machine facts are the CPU model, the core count, the versions of Python, numpy, scipy and numba,
and the load averages when the run began and ended (``os.getloadavg``; a 1-minute load above
about 1 on 2 cores means another job shared the machine and the times are upper bounds).

A comparison pairs records by name and flags each whose ratio (the figure against its same-run
baseline) fell by more than :data:`TOLERANCE` relative to the saved one.
"""

from __future__ import annotations

import json
import os
import platform
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from ..errors import ReproInputError

#: a ratio that fell by more than this fraction is a regression
TOLERANCE = 0.20
FORMAT = "repro-bench/1"


def cpu_model() -> str:
    """The CPU model name (from /proc/cpuinfo where there is one)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def load() -> list[float]:
    """The 1-, 5- and 15-minute load averages (empty where the platform has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return []


def machine(load_before: list[float] | None = None) -> dict[str, Any]:
    """The facts of this machine that a saved figure depends on."""
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(),
            **{k: _version(k) for k in ("numpy", "scipy", "numba", "fipy", "py-pde")},
            "load_before": load() if load_before is None else load_before, "load_after": load(),
            "time": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def save(path: str | Path, records: list[dict[str, Any]], load_before: list[float] | None = None) -> Path:
    """Write ``records`` (JSON dicts) with the machine facts to ``path``, atomically and with its
    provenance sidecar (the revision, the versions, the lock), so a saved run can be verified."""
    from .. import provenance

    path = Path(path)
    text = json.dumps({"format": FORMAT, "machine": machine(load_before), "records": records}, indent=1)
    provenance.write_file(path, lambda p: p.write_text(text), provenance.collect(config={"benchmarks": sorted(
        {str(r.get("bench")) for r in records})}, mode="bench"))
    return path


def read(path: str | Path) -> dict[str, Any]:
    """A saved run: ``{"machine": ..., "records": [...]}``; one-line error if it is not one."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ReproInputError(f"cannot read the saved benchmark run {path}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("records"), list):
        raise ReproInputError(f"{path} is not a saved benchmark run (repro bench --save); it has no 'records' list")
    return data


def regressions(old: list[dict[str, Any]], new: list[dict[str, Any]], tolerance: float = TOLERANCE) -> list[str]:
    """One line per record whose ratio fell by more than ``tolerance`` from ``old`` to ``new``."""
    before = {r["name"]: r.get("ratio") for r in old}
    lines = []
    for r in new:
        a, b = before.get(r["name"]), r.get("ratio")
        if a is None or b is None or a <= 0:
            continue
        fall = 1.0 - b / a
        if fall > tolerance:
            lines.append(f"REGRESSION {r['name']}: ratio {a:.4g} -> {b:.4g} (fell {100 * fall:.0f}%, "
                         f"more than {100 * tolerance:.0f}%; {r.get('baseline_name') or 'baseline'})")
    return lines


def unmatched(old: list[dict[str, Any]], new: list[dict[str, Any]]) -> list[str]:
    """Names with a ratio in ``old`` that ``new`` lacks (not compared)."""
    names = {r["name"] for r in new}
    return [r["name"] for r in old if r.get("ratio") is not None and r["name"] not in names]
