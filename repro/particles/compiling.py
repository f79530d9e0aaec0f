"""A one-line notice before a particle kernel group compiles, so that a first run does not look hung.

The particle kernels are numba functions compiled with ``cache=True`` (docs/architecture.md,
"Compiled kernels"): the first call on a fresh checkout compiles them (tens of seconds) and later
processes load numba's on-disk cache.  :func:`compile_notice` prints, once per group and process,

    compiling the box-sde kernels (once per checkout, about 27 s; later runs load them from numba's cache)

on standard error when the first call will compile: no signature is compiled in this process and
numba's cache index holds none for the current source.  Where numba's cache cannot be read, it
says nothing.
"""

from __future__ import annotations

import sys
from typing import Any, Iterable, TextIO

#: compile seconds of each particle kernel group from an empty cache, measured on one core of the
#: 2-core reference machine (``repro.precompile.JOBS`` uses the same figures)
COMPILE_SECONDS: dict[str, float] = {"box-sde": 26.8, "hybrid": 15.1, "manifold-sde": 8.8, "nilmanifold-sde": 6.7}

_NOTICED: set[str] = set()


def needs_compiling(dispatcher: Any) -> bool:
    """Whether the first call of a numba ``dispatcher`` in this process compiles it: nothing compiled
    here yet and numba's on-disk cache empty or stale for its source (False when that cannot be read)."""
    try:
        if dispatcher.signatures:
            return False
        return not dispatcher._cache._cache_file._load_index()
    except Exception:  # a dispatcher without a readable cache: say nothing
        return False


def compile_notice(group: str, dispatchers: Iterable[Any], show: bool = True, stream: TextIO | None = None) -> bool:
    """Print the notice of the module docstring for ``group`` if one of ``dispatchers`` will compile;
    at most once per group and process.  Returns whether it printed."""
    if not show or group in _NOTICED or not any(needs_compiling(d) for d in dispatchers):
        return False
    _NOTICED.add(group)
    seconds = COMPILE_SECONDS.get(group)
    about = f", about {seconds:.0f} s" if seconds else ""
    print(f"compiling the {group} kernels (once per checkout{about}; later runs load them from numba's cache)",
          file=stream or sys.stderr, flush=True)
    return True


__all__ = ["COMPILE_SECONDS", "needs_compiling", "compile_notice"]
