"""Test configuration: floating-point errors raise, hypothesis uses the ``ci`` profile."""

from __future__ import annotations

import os

# small dense solves are faster, and reproducible to the last bit, on one BLAS thread
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import theorems.profiles  # noqa: F401  (registers and loads the hypothesis profiles)

np.seterr(all="raise")


@pytest.fixture(autouse=True)
def _fp_errors_raise():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)
