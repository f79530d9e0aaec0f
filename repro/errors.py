"""User-input errors: one line saying what is wrong and what would be right.

Every public entry point validates its inputs with the helpers below and raises
:class:`ReproInputError`; the command line prints its message without a traceback.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Iterable

import numpy as np


class ReproInputError(ValueError):
    """A user error; ``str(err)`` is a single line meant for the user."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(message.split()))


def as_float_array(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array, checking finiteness and (optionally) shape."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ReproInputError(f"{name} must be numeric; got {type(value).__name__} ({exc})") from None
    if shape is not None and arr.shape != tuple(shape):
        raise ReproInputError(f"{name} has shape {arr.shape}; expected {tuple(shape)}")
    finite = np.isfinite(arr)
    if not finite.all():
        bad = int(arr.size - np.count_nonzero(finite))
        first = tuple(int(i) for i in np.unravel_index(int(np.argmin(finite.ravel())), arr.shape))
        at = f" at index {first[0] if len(first) == 1 else first}" if arr.ndim else ""
        raise ReproInputError(f"{name} has {bad} non-finite value(s) (first: {arr[first]}{at}); "
                              "all values must be finite")
    return arr


def require_positive(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Array of strictly positive, finite values (e.g. the coefficients a, b of A_a^b)."""
    arr = as_float_array(name, value, shape)
    if arr.size and arr.min() <= 0.0:
        at = f" at index {int(arr.argmin())}" if arr.ndim == 1 else ""
        raise ReproInputError(
            f"{name} must be > 0 everywhere (the theory needs it bounded below); "
            f"its minimum is {arr.min():.6g}{at}"
        )
    return arr


def require_positive_scalar(name: str, value) -> float:
    """A strictly positive finite scalar (eps, dt, h, a time ...)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ReproInputError(f"{name} must be a positive number; got {value!r}") from None
    if not np.isfinite(x) or x <= 0.0:
        raise ReproInputError(f"{name} must be a positive finite number; got {value!r}")
    return x


def require_count(name: str, value, minimum: int = 1) -> int:
    """An integer count >= minimum (agents, nodes, seeds ...)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (
        isinstance(value, float) and float(value).is_integer()
    ):
        raise ReproInputError(f"{name} must be an integer >= {minimum}; got {value!r}")
    n = int(value)
    if n < minimum:
        raise ReproInputError(f"{name} must be an integer >= {minimum}; got {n}")
    return n


def require_density(name: str, y, volumes: np.ndarray, *, rtol: float = 1e-9, normalize: bool = False) -> np.ndarray:
    """A nonnegative node density with sum(w * y) = 1 (or normalizable to 1 if ``normalize``).

    ``volumes`` are the node volumes w_i of the grid; the integral of y is sum_i w_i y_i.
    """
    arr = as_float_array(name, y, shape=np.shape(volumes))
    if arr.size and arr.min() < 0.0:
        raise ReproInputError(
            f"{name} must be nonnegative (a density); its minimum is {arr.min():.6g} at node {int(arr.argmin())}"
        )
    mass = float(np.dot(volumes, arr))
    if not np.isfinite(mass) or mass <= 0.0:
        raise ReproInputError(f"{name} has integral {mass:.6g}; a density needs a positive finite integral")
    if normalize:
        return arr / mass
    if abs(mass - 1.0) > rtol:
        raise ReproInputError(
            f"{name} integrates to {mass:.12g}, not 1; normalize it (divide by its integral) or pass normalize=True"
        )
    return arr


def require_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """One of a fixed set of names (a space, an example, a label ...)."""
    options = sorted(choices)
    if value not in options:
        raise ReproInputError(f"unknown {name} {value!r}; choose one of: {', '.join(options)}")
    return value


def require_nonnegative_scalar(name: str, value) -> float:
    """A finite scalar >= 0 (a tolerance, a floor ...)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ReproInputError(f"{name} must be a number >= 0; got {value!r}") from None
    if not np.isfinite(x) or x < 0.0:
        raise ReproInputError(f"{name} must be a finite number >= 0; got {value!r}")
    return x


def same_shape_arrays(name_a: str, a, name_b: str, b) -> tuple[np.ndarray, np.ndarray]:
    """Two finite float arrays of one shape (counts and cell masses, say)."""
    x, y = as_float_array(name_a, a), as_float_array(name_b, b)
    if x.shape != y.shape:
        raise ReproInputError(f"{name_a} has shape {x.shape} but {name_b} has shape {y.shape}; "
                              "they must match (one value per cell)")
    return x, y


# --- paths, addresses and the environment: checked before any work starts --------------------

def _writable_folder(folder: Path, flag: str, value: str) -> None:
    """Create ``folder`` (and parents) and probe it with a temporary file, or raise one line."""
    up = folder
    while not up.exists() and up != up.parent:
        up = up.parent
    if up.exists() and not up.is_dir():
        raise ReproInputError(f"{flag} {value!r}: {str(up)!r} is a file, so no folder can be made under it; "
                              "give a path whose parent folders are folders")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".repro-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ReproInputError(f"{flag} {value!r} is not writable ({exc.strerror or exc}); "
                              "give a folder you can write to") from None


def _non_empty_path(flag: str, path, example: str) -> tuple[Path, str]:
    value = "" if path is None else str(path)
    if not value.strip():
        raise ReproInputError(f"{flag} {value!r} is empty; give a path, e.g. {flag} {example}")
    return Path(value).expanduser(), value


def require_output_dir(path: str | os.PathLike, flag: str = "--out") -> Path:
    """An output folder, validated before any work: not empty, not a file, creatable and writable.

    The folder is created (with its parents) and probed with a temporary file.
    """
    folder, value = _non_empty_path(flag, path, "results")
    if folder.exists() and not folder.is_dir():
        raise ReproInputError(f"{flag} {value!r} is an existing file, not a folder; give a folder (new or existing)")
    _writable_folder(folder, flag, value)
    return folder


def require_output_file(path: str | os.PathLike, flag: str = "--out") -> Path:
    """An output file, validated before any work: not empty, not a folder, its folder writable.

    An existing file is replaced (atomically) by the writer; its folder is created if needed.
    """
    file, value = _non_empty_path(flag, path, "report.json")
    if file.is_dir():
        raise ReproInputError(f"{flag} {value!r} is an existing folder; give a file name, "
                              f"e.g. {flag} {str(file / 'report.json')!r}")
    _writable_folder(file.parent, flag, value)
    return file


#: transports of a Dask scheduler address (distributed.comm)
DASK_PROTOCOLS = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def require_scheduler_address(value: str, flag: str = "--scheduler") -> str:
    """A Dask scheduler address, [PROTOCOL://]HOST:PORT, checked before any connection is tried."""
    hint = "give PROTOCOL://HOST:PORT, e.g. tcp://127.0.0.1:8786"
    text = str(value).strip()
    proto, sep, rest = text.partition("://")
    if not sep:
        proto, rest = "tcp", text
    if proto not in DASK_PROTOCOLS:
        raise ReproInputError(f"{flag} {value!r}: unknown protocol {proto!r} "
                              f"(one of {', '.join(DASK_PROTOCOLS)}); {hint}")
    if proto == "inproc":
        if not rest:
            raise ReproInputError(f"{flag} {value!r} names no in-process address; {hint}")
        return text
    host, colon, port = rest.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ReproInputError(f"{flag} {value!r} is not a scheduler address (HOST:PORT with a port 1-65535); {hint}")
    return text


def require_reachable_scheduler(address: str, timeout: float, flag: str = "--scheduler") -> str:
    """A well-formed Dask scheduler address that answers a connection within ``timeout`` seconds.

    Probed with a plain connection before any client is made: a client whose construction
    fails is left half-made and reports a second error when it is collected.
    """
    address = require_scheduler_address(address, flag)
    timeout = require_positive_scalar("connect timeout", timeout)
    try:
        import asyncio

        from distributed.comm import connect
    except ImportError:
        return address  # reported by the runner, with how to install it

    async def probe() -> None:
        comm = await connect(address, timeout=timeout)
        await comm.close()

    try:
        asyncio.run(probe())
    except Exception as exc:  # OSError, TimeoutError, a TLS address without its security settings ...
        raise ReproInputError(f"{flag} {address!r}: cannot reach the Dask scheduler ({type(exc).__name__}: {exc}); "
                              "check the address and that the scheduler is running") from None
    return address
