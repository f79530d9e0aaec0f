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


def _source_literals() -> dict[str, list]:
    """The literals hypothesis would collect from every source file of ``repro`` and ``theorems``, as
    sorted lists per type (floats as ``float.hex``, bytes as hex); kept in the storage folder, keyed
    by a hash of the sources, since parsing them all takes most of a second."""
    import hashlib
    import json

    from hypothesis.internal.constants_ast import Constants, _constants_from_source

    import repro
    import theorems
    from repro.io import write_text_atomic

    sources = [p for pkg in (repro, theorems) for p in sorted(Path(pkg.__file__).parent.rglob("*.py"))]
    texts = [p.read_bytes() for p in sources]
    digest = hashlib.sha256()
    for p, text in zip(sources, texts):
        digest.update(f"{p.parent.name}/{p.name}".encode() + b"\0" + text + b"\0")
    cache = storage_folder() / "constant-pools" / f"{digest.hexdigest()[:24]}.json"
    try:
        return json.loads(cache.read_text())
    except (OSError, ValueError):
        pass
    pool = Constants()
    for text in texts:
        pool |= _constants_from_source(text, limit=True)
    found = {"integers": sorted(pool.integers), "floats": sorted(float.hex(x) for x in pool.floats),
             "bytes": sorted(x.hex() for x in pool.bytes), "strings": sorted(pool.strings)}
    try:
        write_text_atomic(cache, json.dumps(found))
    except OSError:
        pass
    return found


def pin_constants() -> int:
    """Pin the pool of literals hypothesis draws some values from to the literals of every source file
    of ``repro`` and ``theorems``; the size of the pool.

    Hypothesis (6.13x and later) builds that pool from the local modules in ``sys.modules`` when it
    draws, so a check drew other inputs when run alone, in the whole test suite (whose test modules
    are local too) or in ``repro check``.  Pinned, every process draws the same inputs for a check
    whatever it imported.  The pool's sets are sorted, as hypothesis's own are, so that their order
    (which the draws follow) does not depend on the process's string hashing.  A hypothesis without
    the pool is left as it is (0).
    """
    try:
        from hypothesis.internal.conjecture import providers
        from hypothesis.internal.constants_ast import Constants
        from hypothesis.internal.floats import float_to_int
        from sortedcontainers import SortedSet
    except ImportError:
        return 0
    if not callable(getattr(providers, "_get_local_constants", None)):
        return 0
    found = _source_literals()
    pool = Constants(integers=SortedSet(found["integers"]),
                     floats=SortedSet((float.fromhex(x) for x in found["floats"]), key=float_to_int),
                     bytes=SortedSet(bytes.fromhex(x) for x in found["bytes"]), strings=SortedSet(found["strings"]))
    providers._local_constants = pool
    providers._get_local_constants = lambda: pool
    providers.CONSTANTS_CACHE.cache.clear()
    return len(pool)


load()  # ``repro check --profile NAME`` sets REPRO_PROFILE before this import, so the flag wins
pin_constants()
