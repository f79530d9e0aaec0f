"""The four examples of Section V: configurations, runners, results, studies and the
``repro reproduce`` pipeline."""

from .config import FULL, NAMES, PARAMETERS, ExampleConfig, config, parameter_table
from .results import ExampleResult
from .run import run_example

__all__ = ["FULL", "NAMES", "PARAMETERS", "ExampleConfig", "ExampleResult", "config", "parameter_table", "run_example"]
