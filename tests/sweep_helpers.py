"""A sweep task for the tests: it logs every computation, so a test can count recomputations.

Named by ``module = "sweep_helpers"`` in a test config; the tests put this folder on
PYTHONPATH so that Dask workers import it too.
"""

from __future__ import annotations

import os
import time

import numpy as np

from repro.errors import ReproInputError
from repro.sweep.tasks import Param, task


@task("test-counted", params={"x": Param(int, 0, "grid index"), "sleep": Param(float, 0.0, "seconds to wait"),
                              "log": Param(str, "", "file that gets one line per computation"),
                              "fail": Param(str, "", "'input': raise ReproInputError; 'nan': return NaN")},
      outputs=("value", "x2"))
def counted(params: dict, seed: np.random.SeedSequence) -> dict[str, float]:
    """Waits, draws one number from the task's stream, and logs the computation."""
    if params["fail"] == "input":
        raise ReproInputError(f"x = {params['x']} is not allowed")
    time.sleep(params["sleep"])
    value = float(np.random.default_rng(seed).random())
    if params["log"]:
        fd = os.open(params["log"], os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, f"{params['x']} {os.getpid()}\n".encode())
        finally:
            os.close(fd)
    if params["fail"] == "nan":
        value = float("nan")
    return {"value": value, "x2": float(params["x"] ** 2)}
