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


class QuickRuns:
    """Quick runs of the Section V examples, each computed once per test session and shared by every
    test file and every pytest-xdist worker (a file lock per run; the result is saved with its
    provenance and verified when read back, as every result is)."""

    def __init__(self, root) -> None:
        self.root = root
        root.mkdir(parents=True, exist_ok=True)

    def __call__(self, name: str, seed: int):
        import fcntl

        from repro.examples import config, run_example
        from repro.examples.results import ExampleResult

        path = self.root / f"{name}-seed{seed}.npz"
        with open(self.root / f"{name}-seed{seed}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # another worker computing this run: wait for it
            if not path.exists():
                with np.errstate(under="ignore"):  # the kernel estimate's bump underflows to 0 at its edge
                    run_example(config(name, quick=True), seed=seed).save(path)
        return ExampleResult.load(path)


@pytest.fixture(scope="session")
def quick_runs(tmp_path_factory) -> QuickRuns:
    """The session's :class:`QuickRuns` (in the folder all workers of this session share: the parent of
    a pytest-xdist worker's temporary folder is the session's)."""
    base = tmp_path_factory.getbasetemp()
    return QuickRuns((base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "quick-runs")
