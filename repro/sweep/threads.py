"""One BLAS thread and one numba thread per task, wherever the task runs.

OpenBLAS splits some kernels differently for different thread counts, so the same
``numpy.linalg.eigh`` of a 600 x 600 matrix differs in its last bits between 1 and 2 threads
(measured on this project's machine).  Dask's nanny starts worker processes with
OPENBLAS_NUM_THREADS=1; an in-process serial run, or a worker started otherwise, would use
every core.  So each task runs with the BLAS libraries loaded in the process set to one thread
(through their ``*openblas_set_num_threads*`` entry points, found in the process's memory map)
and numba set to one thread, and the previous settings are restored afterwards.  With one
thread per task the result does not depend on the worker count; parallelism comes from
running tasks side by side.
"""

from __future__ import annotations

import contextlib
import ctypes
import sys
from functools import lru_cache
from pathlib import Path
from typing import Iterator

_SETTERS = ("openblas_set_num_threads", "openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
            "scipy_openblas_set_num_threads64_")
_GETTERS = ("openblas_get_num_threads", "openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
            "scipy_openblas_get_num_threads64_")


def _loaded_openblas() -> list[str]:
    maps = Path("/proc/self/maps")
    if not sys.platform.startswith("linux") or not maps.exists():
        return []
    found = []
    for line in maps.read_text().splitlines():
        path = line.split()[-1] if line.split() else ""
        if "openblas" in Path(path).name.lower() and ".so" in path and path not in found:
            found.append(path)
    return found


@lru_cache(maxsize=None)
def _controls(path: str) -> tuple[object, object] | None:
    try:
        lib = ctypes.CDLL(path)
    except OSError:
        return None
    setter = next((getattr(lib, s) for s in _SETTERS if hasattr(lib, s)), None)
    getter = next((getattr(lib, g) for g in _GETTERS if hasattr(lib, g)), None)
    if setter is None or getter is None:
        return None
    setter.argtypes, setter.restype = [ctypes.c_int], None
    getter.argtypes, getter.restype = [], ctypes.c_int
    return setter, getter


def blas_threads() -> dict[str, int]:
    """Thread count of every OpenBLAS loaded in this process (library file name -> threads)."""
    out = {}
    for path in _loaded_openblas():
        ctl = _controls(path)
        if ctl is not None:
            out[Path(path).name] = int(ctl[1]())
    return out


@contextlib.contextmanager
def single_threaded() -> Iterator[dict[str, int]]:
    """Run the body with one BLAS thread and one numba thread; yields the previous BLAS counts."""
    import numba
    import numpy  # noqa: F401  (load numpy's BLAS before looking for it)
    import scipy.linalg  # noqa: F401  (and scipy's)

    previous = {}
    for path in _loaded_openblas():
        ctl = _controls(path)
        if ctl is not None:
            previous[path] = int(ctl[1]())
            ctl[0](1)
    nb_previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield {Path(p).name: n for p, n in previous.items()}
    finally:
        numba.set_num_threads(nb_previous)
        for path, n in previous.items():
            _controls(path)[0](n)
