"""One BLAS thread and one numba thread per task, wherever the task runs.

OpenBLAS splits some kernels differently for different thread counts, so the same
``numpy.linalg.eigh`` of a 600 x 600 matrix differs in its last bits between 1 and 2 threads
(measured on this project's machine).  Dask's nanny starts worker processes with
OPENBLAS_NUM_THREADS=1; an in-process serial run, or a worker started otherwise, would use
every core.  So each task runs with every BLAS library loaded in the process set to one thread
(through threadpoolctl, which finds the loaded libraries and calls their own thread-count
entry points) and numba set to one thread, and the previous settings are restored afterwards.
With one thread per task the result does not depend on the worker count; parallelism comes
from running tasks side by side.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any, Iterator

from threadpoolctl import ThreadpoolController, threadpool_limits


def _blas_pools() -> list[dict[str, Any]]:
    """threadpoolctl's description of every BLAS library loaded in this process now."""
    return ThreadpoolController().select(user_api="blas").info()


def blas_threads() -> dict[str, int]:
    """Thread count of every BLAS loaded in this process (library file name -> threads)."""
    return {Path(p["filepath"]).name: int(p["num_threads"]) for p in _blas_pools()}


@contextlib.contextmanager
def single_threaded() -> Iterator[dict[str, int]]:
    """Run the body with one BLAS thread and one numba thread; yields the previous BLAS counts."""
    import numba
    import numpy  # noqa: F401  (load numpy's BLAS before looking for it)
    import scipy.linalg  # noqa: F401  (and scipy's)

    previous = blas_threads()
    nb_previous = numba.get_num_threads()
    with threadpool_limits(limits=1, user_api="blas"):
        numba.set_num_threads(1)
        try:
            yield previous
        finally:
            numba.set_num_threads(nb_previous)
