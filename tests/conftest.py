"""Test configuration: floating-point errors raise, hypothesis uses the ``ci`` profile."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path
from typing import Callable

# small dense solves are faster, and reproducible to the last bit, on one BLAS thread
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
# the tests' own task module (tests/sweep_helpers.py), which their sweep configs name: a config may name only a
# registered task module (repro.sweep.tasks.allowed_modules), and whoever runs the sweep registers this one
os.environ.setdefault("REPRO_TASK_MODULES", "sweep_helpers")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import theorems.profiles  # noqa: F401  (registers and loads the hypothesis profiles)

np.seterr(all="raise")


@pytest.fixture(autouse=True)
def _fp_errors_raise():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _shared_root(tmp_path_factory) -> Path:
    """The folder all workers of this session share (the parent of a pytest-xdist worker's temporary
    folder is the session's)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


class Once:
    """Work computed once per test session and shared by every test file and every pytest-xdist worker:
    ``once(name, build)`` calls ``build(path)`` unless another worker has, under a file lock per name
    (a worker that finds the lock taken waits), and returns ``path``."""

    def __init__(self, root: Path) -> None:
        self.root = root
        root.mkdir(parents=True, exist_ok=True)

    def __call__(self, name: str, build: Callable[[Path], object]) -> Path:
        import fcntl

        path, done = self.root / name, self.root / f"{name}.done"
        with open(self.root / f"{name}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # another worker building it: wait for it
            if not done.exists():
                build(path)
                done.touch()
        return path


@pytest.fixture(scope="session")
def once(tmp_path_factory) -> Once:
    """The session's :class:`Once`."""
    return Once(_shared_root(tmp_path_factory) / "once")


class QuickRuns:
    """Quick runs of the Section V examples, each computed once per test session (:class:`Once`); the
    result is saved with its provenance and verified when read back, as every result is."""

    def __init__(self, once: Once) -> None:
        self.once = once

    def __call__(self, name: str, seed: int):
        from repro.examples import config, run_example
        from repro.examples.results import ExampleResult

        def build(path: Path) -> None:
            with np.errstate(under="ignore"):  # the kernel estimate's bump underflows to 0 at its edge
                run_example(config(name, quick=True), seed=seed).save(path)

        return ExampleResult.load(self.once(f"quick-{name}-seed{seed}.npz", build))


@pytest.fixture(scope="session")
def quick_runs(once) -> QuickRuns:
    """The session's :class:`QuickRuns`."""
    return QuickRuns(once)


@pytest.fixture
def in_process(capsys):
    """``in_process(*ARGS)``: ``repro ARGS`` through ``repro.cli.main`` in this process (its imports
    already paid by the test session), as a CompletedProcess.  For commands that leave the process's
    state alone (no ``--profile``, no cluster): they behave as from the shell, where the tests of the
    entry point itself call them."""
    from repro.cli import main

    def run(*args: str) -> subprocess.CompletedProcess:
        capsys.readouterr()
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(["repro", *args], code, out, err)

    return run


#: a run of at least this many tests on pytest-xdist workers compiles the kernels first (below)
PRECOMPILE_MIN_TESTS = 100


def _share_the_cores(workers: int) -> None:
    """A pytest-xdist worker runs the compiled kernels on its share of the cores (one thread each on
    two cores and two workers): the parallel regions of several workers, each on every core, would
    oversubscribe them (test_theorems.py on two workers: 150 s with two threads each, 140 s with
    one).  NUMBA_NUM_THREADS, the most threads a test may ask for, is left as it is: the tests of
    results for any thread count still run their kernels on 1 and on that many threads."""
    import numba

    numba.set_num_threads(max(1, min(numba.config.NUMBA_NUM_THREADS, (os.cpu_count() or 1) // max(workers, 1))))


def pytest_collection_finish(session) -> None:
    """On pytest-xdist workers, before any test: each worker compiles its share of the numba kernels
    (``repro.precompile``) and waits for the others' shares, so that a fresh checkout compiles every
    kernel once, not once per worker.  Only for runs of many tests (every worker collects them all,
    so all decide alike); a worker that waits longer than 5 minutes goes on, and a worker started
    to replace a crashed one (gw2 of 2, ...) takes the share of the one it replaces."""
    worker, count = os.environ.get("PYTEST_XDIST_WORKER"), int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if worker:
        _share_the_cores(count)
    factory = getattr(session.config, "_tmp_path_factory", None)  # absent with -p no:tmpdir
    if not worker or count < 2 or factory is None or len(session.items) < PRECOMPILE_MIN_TESTS:
        return
    from repro.precompile import compile_share

    root = _shared_root(factory) / "precompiled"
    root.mkdir(parents=True, exist_ok=True)
    compile_share(int(worker.removeprefix("gw")) % count, count)
    (root / f"{worker}.done").touch()
    deadline = time.monotonic() + 300
    while len(list(root.glob("*.done"))) < count and time.monotonic() < deadline:
        time.sleep(0.1)
