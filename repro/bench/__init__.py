"""Benchmarks: each reports a figure and its ratio to a baseline measured in the same run.

Modules in this package register functions with :func:`benchmark`; ``repro bench`` runs them.
A benchmark returns a list of :class:`BenchRecord`.
"""

from __future__ import annotations

import importlib
import pkgutil
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable


@dataclass
class BenchRecord:
    name: str
    value: float
    unit: str
    baseline: float | None
    ratio: float | None
    baseline_name: str = ""
    goal: str = ""
    notes: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


BENCHMARKS: dict[str, Callable[..., list[BenchRecord]]] = {}


def benchmark(name: str):
    """Register ``fn(quick: bool) -> list[BenchRecord]`` under ``name``."""

    def deco(fn):
        BENCHMARKS[name] = fn
        return fn

    return deco


def load_all() -> dict[str, Callable[..., list[BenchRecord]]]:
    import repro.bench as pkg

    for m in pkgutil.iter_modules(pkg.__path__):
        importlib.import_module(f"repro.bench.{m.name}")
    return BENCHMARKS


def best_time(fn: Callable[[], Any], repeat: int = 5, min_time: float = 0.2) -> float:
    """Best wall time of ``fn`` over ``repeat`` rounds (each round loops until ``min_time``)."""
    fn()  # warm up (compilation, caches)
    best = float("inf")
    for _ in range(repeat):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            el = time.perf_counter() - t0
            if el >= min_time:
                break
        best = min(best, el / n)
    return best
