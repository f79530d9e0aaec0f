"""Hypothesis profiles shared by pytest and ``repro check``.

* ``ci``: derandomized, no example database, no deadline; the CI budget.
* ``thorough``: ten times the examples, still derandomized, for long local runs.
Select with the environment variable ``REPRO_PROFILE`` or with ``--profile`` on the command
line; the flag beats the variable, and an unknown name is an error naming where it came from.

Hypothesis also keeps a cache of source constants in its storage folder (``.hypothesis/`` in
the current folder by default).  Unless ``HYPOTHESIS_STORAGE_DIRECTORY`` says otherwise, that
folder is moved to the system's temporary folder, so that a check leaves nothing behind in
the folder it is run from.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis.configuration import set_hypothesis_home_dir

from repro.errors import ReproInputError

ENV = "REPRO_PROFILE"

_SUPPRESS = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
             HealthCheck.large_base_example, HealthCheck.nested_given]

settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=False,
                          suppress_health_check=_SUPPRESS, max_examples=10)
settings.register_profile("thorough", derandomize=True, database=None, deadline=None, print_blob=False,
                          suppress_health_check=_SUPPRESS, max_examples=100)

#: multiplier applied to each check's own example count
SCALE = {"ci": 1, "thorough": 10}


def _checked(name: str, source: str) -> str:
    """``name`` if it is a profile; ``source`` says where it came from ("--profile", or "REPRO_PROFILE=")."""
    if name not in SCALE:
        shown = f"{source}{name!r}" if source.endswith("=") else f"{source} {name!r}"
        raise ReproInputError(f"{shown} is not a hypothesis profile; choose one of: {', '.join(SCALE)}")
    return name


def active() -> str:
    """The profile in force: ``REPRO_PROFILE`` (set by :func:`load`), ``ci`` when unset."""
    return _checked(os.environ.get(ENV, "ci"), f"environment variable {ENV}=")


def storage_folder() -> Path:
    """Where hypothesis keeps its caches: ``HYPOTHESIS_STORAGE_DIRECTORY``, else a per-user temporary folder."""
    where = os.environ.get("HYPOTHESIS_STORAGE_DIRECTORY")
    if where:
        return Path(where)
    user = os.getuid() if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"repro-hypothesis-{user}"


def load(name: str | None = None, source: str = "--profile") -> str:
    """Load profile ``name`` (given by ``source``, e.g. a flag), else the one ``REPRO_PROFILE`` names."""
    name = _checked(name, source) if name else active()
    os.environ[ENV] = name
    settings.load_profile(name)
    set_hypothesis_home_dir(storage_folder())
    return name


load()  # ``repro check --profile NAME`` sets REPRO_PROFILE before this import, so the flag wins
