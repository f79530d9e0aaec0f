"""Processes that never outlive ``repro book``: the child it runs, and the check workers.

:func:`run_child` runs a command as a child in a process group of its own (:func:`child_process`
starts one that runs beside the caller); :func:`ending_workers`
makes SIGTERM and SIGINT end the worker processes of :mod:`multiprocessing` (the check workers
of ``theorems.runner``, which also watch their parent and end when it is killed outright).
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
from typing import IO, Any, Callable, Iterator

#: prctl(2) option: the signal a child gets when its parent dies (Linux)
_PR_SET_PDEATHSIG = 1
#: seconds a child's process group (or a worker) has to end after SIGTERM before it gets SIGKILL
GRACE = 5.0


def _libc() -> Any | None:
    """The C library on Linux (loaded in the parent: a forked child must not load libraries)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:  # pragma: no cover
        return None


def _die_with(parent: int, libc: Any | None) -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the child get SIGKILL when ``parent`` dies (kill -9 included)."""
    if libc is None:
        return None

    def preexec() -> None:
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != parent:  # the parent died before prctl took effect
            os.kill(os.getpid(), signal.SIGKILL)

    return preexec


def _end_group(proc: subprocess.Popen) -> None:
    """End the child's whole process group: SIGTERM, and SIGKILL to what is left once the child
    has ended or :data:`GRACE` s have passed."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(GRACE)
    proc.wait()


def _terminate(signum: int, frame: Any) -> None:
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def child_process(cmd: list[str], *, cwd: str | os.PathLike | None = None, env: dict[str, str] | None = None,
                  stdout: IO[str] | int | None = subprocess.DEVNULL, stderr: IO[str] | int | None = subprocess.PIPE
                  ) -> Iterator[subprocess.Popen]:
    """``cmd`` started now as a child that never outlives this process, running beside the body,
    which waits for it (``proc.wait()``, ``proc.communicate()``).

    The child leads a process group of its own; on Linux it gets SIGKILL when this process dies,
    however it dies.  When the body raises (an interrupt included, a timeout, any other exception)
    the child's whole group is ended before the exception goes on.
    """
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=stdout, stderr=stderr, text=True,
                            start_new_session=True, preexec_fn=_die_with(os.getpid(), _libc()))
    try:
        yield proc
    except BaseException:
        _end_group(proc)
        raise


def run_child(cmd: list[str], *, cwd: str | os.PathLike | None = None, env: dict[str, str] | None = None,
              stdout: IO[str] | int | None = subprocess.DEVNULL, stderr: IO[str] | int = subprocess.PIPE,
              timeout: float | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``cmd`` as a child (:func:`child_process`) and wait for it; its stderr is returned as text
    unless ``stderr`` sends it elsewhere.  SIGTERM while it runs ends it, as SIGINT does."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main else None
    try:
        with child_process(cmd, cwd=cwd, env=env, stdout=stdout, stderr=stderr) as proc:
            _, err = proc.communicate(timeout=timeout)
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)
    return subprocess.CompletedProcess(cmd, proc.returncode, None, err)


def end_workers() -> None:
    """End this process's :mod:`multiprocessing` children: SIGTERM, then SIGKILL after :data:`GRACE` s."""
    workers = multiprocessing.active_children()
    for w in workers:
        with contextlib.suppress(OSError):
            w.terminate()
    for w in workers:
        w.join(GRACE)
        if w.is_alive():
            with contextlib.suppress(OSError):
                w.kill()
            w.join()


def _interrupt(signum: int, frame: Any) -> None:
    end_workers()  # a pool that is shut down waits for its running work; ended workers have none
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def ending_workers() -> Iterator[None]:
    """While the body runs (in the main thread), SIGTERM and SIGINT first end the worker
    processes, then raise (SystemExit and KeyboardInterrupt), so the command ends at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
