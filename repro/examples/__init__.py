"""The four examples of Section V: configurations, runners, results, studies and the
``repro reproduce`` pipeline.

The configurations import at once; the runners and results (which import the solvers) when first
used, so that reading a configuration (``repro --help``, a bad argument) stays light."""

from typing import Any

from .config import FULL, NAMES, PARAMETERS, ExampleConfig, config, parameter_table

_LAZY = {"ExampleResult": "results", "run_example": "run"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["FULL", "NAMES", "PARAMETERS", "ExampleConfig", "ExampleResult", "config", "parameter_table", "run_example"]
