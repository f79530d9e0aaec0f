"""Hypothesis profiles shared by pytest and ``repro check``.

* ``ci``: derandomized, no example database, no deadline; the CI budget.
* ``thorough``: ten times the examples, still derandomized, for long local runs.
Select with the environment variable ``REPRO_PROFILE`` (or ``--profile`` on the command line).
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

_SUPPRESS = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
             HealthCheck.large_base_example, HealthCheck.nested_given]

settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=False,
                          suppress_health_check=_SUPPRESS, max_examples=10)
settings.register_profile("thorough", derandomize=True, database=None, deadline=None, print_blob=False,
                          suppress_health_check=_SUPPRESS, max_examples=100)

#: multiplier applied to each check's own example count
SCALE = {"ci": 1, "thorough": 10}


def active() -> str:
    return os.environ.get("REPRO_PROFILE", "ci")


def load(name: str | None = None) -> str:
    name = name or active()
    from repro.errors import require_choice

    require_choice("hypothesis profile", name, SCALE)
    os.environ["REPRO_PROFILE"] = name
    settings.load_profile(name)
    return name


load()
