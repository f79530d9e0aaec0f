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


def _numeric(name: str, value) -> np.ndarray:
    """``value`` as an array of real numbers (not converted): complex, text and other non-numbers refused.

    numpy would turn complex values into their real part (with only a warning) and numeric text
    ("0.5") into numbers; both are refused here, so that no input is silently read as another.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ReproInputError(f"{name} must be numeric; got {type(value).__name__} ({exc})") from None
    kind = raw.dtype.kind
    if kind == "c":
        raise ReproInputError(f"{name} is complex ({raw.dtype}); give real values (the imaginary part would be "
                              "dropped)")
    if kind == "O":
        odd = next((v for v in raw.flat if isinstance(v, (str, bytes, complex, np.complexfloating))), None)
        if odd is not None:
            what = "complex" if isinstance(odd, (complex, np.complexfloating)) else "text"
            raise ReproInputError(f"{name} must be real numbers; it holds {what} ({odd!r})")
    elif kind not in "biuf":
        raise ReproInputError(f"{name} must be numeric; got {type(value).__name__} of dtype {raw.dtype} "
                              f"({np.array2string(raw.ravel()[:3], threshold=3)})")
    return raw


def as_float_array(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array, checking that it is real, finite and (optionally) of ``shape``."""
    raw = _numeric(name, value)
    try:
        arr = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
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


def require_points(name: str, value, dim: int, *, keep_integers: bool = False) -> np.ndarray:
    """Points as rows (n, dim) of finite reals (one point (dim,) is read as (1, dim)).

    ``keep_integers`` returns integer arrays unconverted (exact lattice arithmetic).
    """
    raw = _numeric(name, value)
    arr = raw if keep_integers and raw.dtype.kind in "iu" else as_float_array(name, raw)
    arr = np.atleast_2d(arr)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ReproInputError(f"{name} must have shape (n, {dim}) (one row of {dim} coordinates per point); "
                              f"got shape {arr.shape}")
    return arr


def require_indices(name: str, value, length: int, size: int, *, none: int | None = -1) -> np.ndarray:
    """``length`` whole-number indices into ``size`` items (int64), each in [0, size) or equal to ``none``."""
    raw = _numeric(name, value)
    arr = np.asarray(raw)
    if arr.shape != (length,):
        raise ReproInputError(f"{name} must have one entry per point, shape ({length},); got shape {arr.shape}")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            bad = arr[~(np.isfinite(arr) & (arr == np.round(np.where(np.isfinite(arr), arr, 0.0))))][0]
            raise ReproInputError(f"{name} must hold whole-number indices; got {bad!r}")
    elif arr.dtype.kind == "b":
        raise ReproInputError(f"{name} must hold indices, not booleans")
    idx = arr.astype(np.int64)
    ok = (idx >= 0) & (idx < size)
    if none is not None:
        ok |= idx == none
    if not ok.all():
        k = int(np.argmin(ok))
        allowed = f"0..{size - 1}" + (f" or {none} for none" if none is not None else "")
        raise ReproInputError(f"{name}[{k}] = {idx[k]} is out of range; an index must be {allowed}")
    return idx


#: the smallest double whose reciprocal is finite (about 5.6e-309, a subnormal; a Python division: no underflow trap)
SMALLEST_RECIPROCABLE = 1.0 / float(np.finfo(np.float64).max)


def require_positive(name: str, value, shape: tuple[int, ...] | None = None, *, reciprocal: bool = False) -> np.ndarray:
    """Array of strictly positive, finite values (e.g. the coefficients a, b of A_a^b).

    ``reciprocal``: 1 / value must be finite too (a value below about 5.6e-309, a subnormal, is refused).
    """
    arr = as_float_array(name, value, shape)
    if arr.size and arr.min() <= 0.0:
        at = f" at index {int(arr.argmin())}" if arr.ndim == 1 else ""
        raise ReproInputError(
            f"{name} must be > 0 everywhere (the theory needs it bounded below); "
            f"its minimum is {arr.min():.6g}{at}"
        )
    if reciprocal and arr.size and arr.min() < SMALLEST_RECIPROCABLE:
        at = f" at index {int(arr.argmin())}" if arr.ndim == 1 else ""
        raise ReproInputError(f"{name} has the value {arr.min():.6g}{at}, whose reciprocal overflows to inf; "
                              f"{name} must be >= {SMALLEST_RECIPROCABLE:.3g} (bounded below)")
    return arr


def _real_number(name: str, value, rule: str) -> float:
    """``value`` as a float; text, booleans and complex numbers are refused (not converted)."""
    if isinstance(value, (str, bytes, bool, np.bool_)) or np.iscomplexobj(value):
        raise ReproInputError(f"{name} must be {rule}; got {type(value).__name__} {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ReproInputError(f"{name} must be {rule}; got {value!r}") from None


def require_positive_scalar(name: str, value) -> float:
    """A strictly positive finite scalar (eps, dt, h, a time ...)."""
    x = _real_number(name, value, "a positive number")
    if not np.isfinite(x) or x <= 0.0:
        raise ReproInputError(f"{name} must be a positive finite number; got {value!r}")
    return x


def require_open_interval(name: str, value, lo: float, hi: float) -> float:
    """A real number strictly between ``lo`` and ``hi`` (a weight theta in (0, 1) ...)."""
    x = _real_number(name, value, f"a number in ({lo:g}, {hi:g})")
    if not lo < x < hi:
        raise ReproInputError(f"{name} must lie in ({lo:g}, {hi:g}); got {value!r}")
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


def require_unit_mass(name: str, mass: float, *, rtol: float = 1e-9, what: str = "the space") -> float:
    """A total mass of 1 to ``rtol`` (rounding); else one line saying what to divide by."""
    if not np.isfinite(mass) or mass <= 0.0:
        raise ReproInputError(f"{name} has integral {mass:.6g} over {what}; a density needs a positive finite integral")
    if abs(mass - 1.0) > rtol:
        raise ReproInputError(f"{name} integrates to {mass:.12g} over {what}, not 1; divide by it "
                              f"(a density must have mass 1 to within {rtol:g})")
    return mass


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
    require_unit_mass(name, mass, rtol=rtol, what="the grid")
    return arr


def require_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """One of a fixed set of names (a space, an example, a label ...)."""
    options = sorted(choices)
    if value not in options:
        raise ReproInputError(f"unknown {name} {value!r}; choose one of: {', '.join(options)}")
    return value


def require_nonnegative_scalar(name: str, value) -> float:
    """A finite scalar >= 0 (a tolerance, a floor ...)."""
    x = _real_number(name, value, "a number >= 0")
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


# --- resource guards: memory and step counts, estimated before anything is allocated or run ----
#
# Every builder, solver and sweep task estimates what it will allocate and how many steps it will
# take from its parameters alone, and refuses at once (one line naming the parameter and the
# estimate) what cannot fit or finish, instead of being killed by the kernel or running for days.
#
# * Memory: the budget is REPRO_MEMORY_BUDGET (bytes) if set, else MEMORY_FRACTION of the
#   machine's physical memory (os.sysconf, capped by a cgroup limit).  Physical, not currently
#   available, memory: the same call is accepted or refused whatever else runs at the moment
#   (the page cache, other processes); what is refused is what could never fit.
# * Steps: REPRO_MAX_STEPS (default DEFAULT_MAX_STEPS) bounds the agent-steps of a particle run
#   (agents x time steps) and the node-steps of a grid run (nodes x time steps);
#   REPRO_MAX_TIME_STEPS (default DEFAULT_MAX_TIME_STEPS) bounds the time steps of one run.  At the
#   throughput measured on a 2-core machine (1e5 to 2e6 agent-steps/s for the box, hybrid and
#   manifold steppers; 1e5 to 1e7 node-steps/s for the splitting solver) 1e11 agent-steps is half a
#   day to ten days of computing, while the largest runs of the package (Section V at the paper's
#   sizes: 5e7 agent-steps, 1e4 time steps) are 2000 times below it, and the runs that show a
#   progress bar (``repro.progress.PROGRESS_THRESHOLD`` = 2e9) 50 times below.  1e8
#   time steps are hours for the per-step Python loop of the grid solvers, and 1e4 times the
#   longest horizon / dt of the package.

#: share of the physical memory one computation may plan to use (REPRO_MEMORY_BUDGET overrides it)
MEMORY_FRACTION = 0.8
#: agent-steps (particles) or node-steps (grids) of one run (REPRO_MAX_STEPS overrides it)
DEFAULT_MAX_STEPS = 1e11
#: time steps of one run (REPRO_MAX_TIME_STEPS overrides it)
DEFAULT_MAX_TIME_STEPS = 1e8
BUDGET_VARIABLES = ("REPRO_MEMORY_BUDGET", "REPRO_MAX_STEPS", "REPRO_MAX_TIME_STEPS")


def format_bytes(n: float) -> str:
    """A byte count with a binary unit (``7.28 TiB``)."""
    if not np.isfinite(n):
        return f"{n} B"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if abs(n) < 1024.0 or unit == "EiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024.0
    return f"{n:.3g} EiB"


def physical_memory() -> float | None:
    """Bytes of physical memory (os.sysconf), capped by a cgroup memory limit; None if unknown."""
    total = None
    try:
        total = float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        try:
            with open("/proc/meminfo") as fh:
                for line in fh:
                    if line.startswith("MemTotal:"):
                        total = float(line.split()[1]) * 1024.0
        except OSError:
            pass
    for limit in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(limit).read_text().strip()
        except OSError:
            continue
        if text.isdigit() and (total is None or float(text) < total):
            total = float(text)
    return total if total and total > 0 else None


def _env_number(var: str, default: float | None, unit: str) -> float | None:
    text = os.environ.get(var)
    if text is None or not text.strip():
        return default
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not np.isfinite(value) or value <= 0:
        raise ReproInputError(f"environment variable {var}={text!r} must be a positive number of {unit} "
                              f"(e.g. {var}=8e9), or unset it")
    return value


def memory_budget() -> tuple[float, str]:
    """(bytes, where the figure comes from): REPRO_MEMORY_BUDGET, else MEMORY_FRACTION of physical memory."""
    env = _env_number("REPRO_MEMORY_BUDGET", None, "bytes")
    if env is not None:
        return env, "REPRO_MEMORY_BUDGET"
    total = physical_memory()
    if total is None:
        return float("inf"), "physical memory unknown"
    return MEMORY_FRACTION * total, (f"{MEMORY_FRACTION:.0%} of the {format_bytes(total)} of physical memory; "
                                     "set REPRO_MEMORY_BUDGET in bytes to change it")


def max_steps() -> float:
    """Agent-steps (or node-steps) one run may take: REPRO_MAX_STEPS, default DEFAULT_MAX_STEPS."""
    return float(_env_number("REPRO_MAX_STEPS", DEFAULT_MAX_STEPS, "steps"))


def max_time_steps() -> float:
    """Time steps one run may take: REPRO_MAX_TIME_STEPS, default DEFAULT_MAX_TIME_STEPS."""
    return float(_env_number("REPRO_MAX_TIME_STEPS", DEFAULT_MAX_TIME_STEPS, "time steps"))


def check_budget_environment() -> None:
    """Raise one line if a budget variable (REPRO_MEMORY_BUDGET, ...) is set to something else than a number > 0."""
    memory_budget()
    max_steps()
    max_time_steps()


def require_memory(what: str, nbytes: float, hint: str = "") -> float:
    """Refuse, before anything is allocated, a computation estimated to need more than the memory budget.

    ``what`` names the call and the parameter with its value and the size it implies (e.g.
    ``"euclidean_box_graph: n = 10000 cells per side (1e12 nodes)"``); ``hint`` says what to change.
    """
    budget, source = memory_budget()
    if not nbytes <= budget:
        size = (f"about {format_bytes(nbytes)}" if np.isfinite(nbytes)
                else "more than can be counted (the size overflows)")
        raise ReproInputError(f"{what} needs {size} of memory, above the budget of "
                              f"{format_bytes(budget)} ({source})" + (f"; {hint}" if hint else ""))
    return nbytes


def require_steps(what: str, steps: float, hint: str = "", unit: str = "agent-steps") -> float:
    """Refuse a run of more than REPRO_MAX_STEPS ``unit`` (agents x time steps, nodes x time steps)."""
    limit = max_steps()
    if not steps <= limit:
        raise ReproInputError(f"{what} makes {steps:.3g} {unit}, above the limit REPRO_MAX_STEPS = {limit:.3g} "
                              "(set REPRO_MAX_STEPS to change it)" + (f"; {hint}" if hint else ""))
    return steps


def require_time_steps(what: str, steps: float, hint: str = "") -> float:
    """Refuse a run of more than REPRO_MAX_TIME_STEPS time steps (horizon / dt)."""
    limit = max_time_steps()
    if not steps <= limit:
        raise ReproInputError(f"{what} makes {steps:.3g} time steps, above the limit REPRO_MAX_TIME_STEPS = "
                              f"{limit:.3g} (set REPRO_MAX_TIME_STEPS to change it)" + (f"; {hint}" if hint else ""))
    return steps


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
