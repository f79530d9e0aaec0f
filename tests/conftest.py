"""Test configuration: floating-point errors raise, hypothesis uses the ``ci`` profile."""

from __future__ import annotations

import numpy as np
import pytest

import theorems.profiles  # noqa: F401  (registers and loads the hypothesis profiles)

np.seterr(all="raise")


@pytest.fixture(autouse=True)
def _fp_errors_raise():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)
