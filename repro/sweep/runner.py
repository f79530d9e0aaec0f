"""Run a sweep: serially, on a local Dask cluster (default) or on an existing Dask scheduler.

Every mode runs the same function, :func:`execute`, on the same plain-data payload of each
task (``TaskSpec.payload``: task name, module, parameters, seed entropy; no config objects or
closures are pickled), inside the same environment:

* one BLAS thread and one numba thread (``repro.sweep.threads``), a process-wide lock so that
  tasks of a multi-threaded worker do not share those settings, numpy errors raised (except
  underflow), and numpy's and Python's global streams seeded from the task's key (libraries
  that draw from them, such as pyamg's spectral-radius estimate, then repeat too);

so a task's outputs depend on its configuration only, and ``--serial``, a local cluster and a
remote one give the same table bit for bit.

Results are cached per task as they arrive (``repro.sweep.cache``), by the client, so the
workers need no shared file system.  A rerun, after a crash or ``kill -9``, loads the finished
tasks and computes only the others.  The tidy table (one row per task: key, parameters,
replicate, outputs; Parquet when pyarrow is installed, else CSV with exact floats) is written
atomically at the end with its provenance sidecar (``repro.provenance``).

Local cluster: one worker process per core, one thread each, an explicit memory limit per
worker (90% of the machine's memory limit shared out), no dashboard, and the numba kernels
compiled once in the client (``cache=True`` writes them to disk) and loaded by every worker
before the first task.  ``scheduler=ADDRESS`` connects to an existing cluster and changes
nothing on it (the warm-up is a plain ``client.run``).
"""

from __future__ import annotations

import contextlib
import logging
import os
import random
import socket
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from .. import __version__
from ..errors import ReproInputError, require_count, require_reachable_scheduler, require_scheduler_address
from ..io import clean_temporaries, write_text_atomic
from .cache import TaskCache
from .config import SweepConfig
from .keys import TaskSpec

#: environment of local worker processes (numba's pool too; the nanny sets the BLAS ones)
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: share of the machine's memory limit given to the workers of a local cluster
MEMORY_SHARE = 0.9

_LOCK = threading.Lock()


@dataclass(frozen=True)
class RunOptions:
    """How to run a sweep: where to write, on what, with how many workers."""

    out: Path = Path("results/sweeps")
    serial: bool = False
    scheduler: str | None = None
    workers: int | None = None
    memory_limit: str | None = None
    connect_timeout: float = 10.0
    progress: bool | None = None  # None: when stderr is a terminal
    table_format: str = "auto"  # "auto" (Parquet if pyarrow is installed), "parquet" or "csv"
    progress_file: Any = None  # stream of the progress bar (default sys.stderr)
    allow_large: bool = False  # run a sweep above repro.sweep.config.MAX_TASKS tasks (--yes)

    def __post_init__(self) -> None:
        if self.serial and self.scheduler:
            raise ReproInputError("--serial and --scheduler exclude each other")
        if self.scheduler is not None:
            require_scheduler_address(self.scheduler)
        if self.workers is not None:
            if self.serial or self.scheduler:
                raise ReproInputError("--workers sets the size of the local cluster; it does not apply with "
                                      f"{'--serial' if self.serial else '--scheduler'}")
            require_count("--workers", self.workers, 1)
        if self.memory_limit is not None and (self.serial or self.scheduler):
            raise ReproInputError("--memory-limit applies to the local cluster only")
        if self.table_format not in ("auto", "parquet", "csv"):
            raise ReproInputError(f"table format must be auto, parquet or csv; got {self.table_format!r}")
        if not self.connect_timeout > 0:
            raise ReproInputError(f"connect timeout must be > 0 seconds; got {self.connect_timeout}")
        object.__setattr__(self, "out", Path(self.out))


@dataclass
class SweepResult:
    """What a run did: the table written, and how many tasks were computed or loaded."""

    table: Path
    frame: Any
    computed: int
    cached: int
    damaged: list[str] = field(default_factory=list)
    removed_temporaries: int = 0
    seconds: float = 0.0
    backend: dict[str, Any] = field(default_factory=dict)


# --- the task environment (runs in the worker, or in-process with --serial) -------------------

@contextlib.contextmanager
def _global_streams(entropy: int) -> Iterator[None]:
    """Seed numpy's and Python's global streams from the task's key; restore them afterwards."""
    np_state, py_state = np.random.get_state(), random.getstate()
    ss = np.random.SeedSequence(entropy=entropy, spawn_key=(0xFFFFFFFF,))  # not the task's own stream
    np.random.seed(ss.generate_state(8))
    random.seed(int(ss.generate_state(4, np.uint64)[0]))
    try:
        yield
    finally:
        np.random.set_state(np_state)
        random.setstate(py_state)


def _outputs(task, raw) -> dict[str, float]:
    if not isinstance(raw, dict):
        raise TypeError(f"task {task.name!r} returned {type(raw).__name__}; it must return dict[str, float]")
    if task.outputs is not None and tuple(raw) != task.outputs:
        raise TypeError(f"task {task.name!r} returned outputs {list(raw)}; it declares {list(task.outputs)}")
    out = {}
    for k, v in raw.items():
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise TypeError(f"task {task.name!r} output {k!r} is {type(v).__name__}; outputs must be real numbers")
        x = float(v)
        if not np.isfinite(x):
            raise FloatingPointError(f"task {task.name!r} output {k!r} is {x}")
        out[str(k)] = x
    return out


def execute(payload: dict[str, Any], single: bool = True) -> dict[str, Any]:
    """Run one task from its payload; returns its outputs, or the error as text (never raises).

    ``single`` (the default, and always on workers) runs the task with one BLAS and one numba
    thread; ``single=False`` keeps the process's threads (results do not depend on them: every
    random stream is keyed by the task and chunk, not by the thread).
    """
    from .tasks import get_task

    host = f"{socket.gethostname()}:{os.getpid()}"
    t0 = time.perf_counter()
    try:
        from .threads import single_threaded

        threads = single_threaded() if single else contextlib.nullcontext()
        with _LOCK, threads, _global_streams(payload["entropy"]), \
                np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            task = get_task(payload["task"], (payload["module"],))
            raw = task.fn(dict(payload["params"]), np.random.SeedSequence(entropy=payload["entropy"]))
            artifact = None
            if task.artifact:
                if not isinstance(raw, dict) or not isinstance(raw.get("artifact"), bytes):
                    raise TypeError(f"task {task.name!r} declares an artifact; it must return "
                                    "{'outputs': dict[str, float], 'artifact': bytes}")
                raw, artifact = raw.get("outputs", {}), raw["artifact"]
            outputs = _outputs(task, raw)
    except Exception as exc:  # reported with the task's key; the other tasks go on
        return {"key": payload["key"], "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc(),
                "host": host}
    out = {"key": payload["key"], "outputs": outputs, "seconds": time.perf_counter() - t0, "host": host}
    if artifact is not None:
        out["artifact"] = artifact
    return out


def warm_up(modules: tuple[str, ...] = (), kernels: tuple[str, ...] = (), workers: tuple[str, ...] = (),
            dask_worker: Any = None) -> dict[str, Any]:
    """Import the task modules and compile (to numba's disk cache) or load this process's share of the
    kernel groups ``kernels`` (``repro.precompile``): on a Dask worker (``client.run`` passes it as
    ``dask_worker``), the share of its address among ``workers``, so that workers started together
    compile each kernel once."""
    from ..precompile import compile_share
    from .tasks import load_all

    t0 = time.perf_counter()
    load_all(modules)
    index, count = 0, 1
    if workers and dask_worker is not None and dask_worker.address in workers:
        index, count = sorted(workers).index(dask_worker.address), len(workers)
    compiled = compile_share(index, count, kernels) if kernels else {}
    return {"repro": __version__, "seconds": time.perf_counter() - t0, "compiled": compiled}


# --- backends ---------------------------------------------------------------------------------

def default_workers() -> int:
    """The cores this process may run on (its CPU affinity)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def local_workers(workers: int | None, scheduler: str | None) -> int | None:
    """The size of the local Dask cluster for ``--workers`` (None: run in this process).

    Unset, it is one worker per available core, or this process when Dask (the dist extra) is not
    installed; one worker (given or the only core) runs in this process, where no cluster would help.
    """
    from importlib.util import find_spec

    if scheduler is not None:
        return None
    if workers is None:
        if find_spec("distributed") is None:
            return None
        workers = default_workers()
    return workers if workers > 1 else None


def _memory_limit(options: RunOptions, workers: int) -> int:
    from dask.utils import parse_bytes
    from distributed.system import MEMORY_LIMIT

    if options.memory_limit is None:
        return int(MEMORY_SHARE * MEMORY_LIMIT / workers)
    try:
        limit = int(parse_bytes(options.memory_limit))
    except (ValueError, TypeError):
        raise ReproInputError(f"--memory-limit must be a size such as 2GiB or 500MB; got {options.memory_limit!r}") from None
    if limit <= 0:
        raise ReproInputError(f"--memory-limit must be positive; got {options.memory_limit!r}")
    return limit


@contextlib.contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Keep distributed's own log lines off the terminal while connecting (errors are ours to tell)."""
    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        log.setLevel(level)


@contextlib.contextmanager
def dask_client(options: RunOptions, modules: tuple[str, ...],
                kernels: tuple[str, ...] = ()) -> Iterator[tuple[Any, dict[str, Any]]]:
    """A distributed Client on a new local cluster or on ``options.scheduler``; with backend facts."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ReproInputError("dask.distributed is not installed: pip install 'repro-density-stabilization[dist]', "
                              "or run with --serial") from None
    cluster = None
    with _quiet_distributed():
        if options.scheduler:
            addr = options.scheduler
            require_reachable_scheduler(addr, options.connect_timeout)
            try:
                client = Client(addr, timeout=f"{options.connect_timeout}s", set_as_default=False)
            except (OSError, TimeoutError, ValueError, TypeError) as exc:
                raise ReproInputError(f"cannot reach the Dask scheduler at {addr}: {exc}") from None
            try:
                client.wait_for_workers(1, timeout=options.connect_timeout)
            except (TimeoutError, OSError):
                client.close()
                raise ReproInputError(f"the Dask scheduler at {addr} has no workers "
                                      f"(waited {options.connect_timeout:g} s)") from None
            info = {"backend": "scheduler", "scheduler": addr}
        else:
            n = options.workers or default_workers()
            limit = _memory_limit(options, n)
            warm_up(modules)  # the task modules import here
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, memory_limit=limit,
                                   dashboard_address=None, silence_logs=logging.CRITICAL, env=dict(WORKER_ENV))
            client = Client(cluster, set_as_default=False)
            info = {"backend": "local", "memory_limit_per_worker": limit}
    try:
        try:
            addresses = tuple(client.scheduler_info()["workers"])
            warm = client.run(warm_up, modules, kernels, addresses)
        except Exception as exc:  # a worker without the package, or without a task module
            raise ReproInputError(f"the Dask workers cannot run repro tasks ({type(exc).__name__}: {exc}); "
                                  "install this package (and any task module) on every worker") from None
        versions = sorted({w["repro"] for w in warm.values()})
        if versions != [__version__]:
            raise ReproInputError(f"the Dask workers run repro {', '.join(versions)}; this client runs {__version__}")
        info["workers"] = len(warm)
        info["threads_per_worker"] = sorted({int(w["nthreads"]) for w in client.scheduler_info()["workers"].values()})
        info["warm_up_seconds_max"] = max(w["seconds"] for w in warm.values())
        info["compiled"] = {k: v for w in warm.values() for k, v in w["compiled"].items()}
        yield client, info
    finally:
        with _quiet_distributed():
            client.close()
            if cluster is not None:
                cluster.close()


def _run_serial(pending: list[TaskSpec], handle, single: bool = True) -> dict[str, Any]:
    for spec in pending:
        handle(spec, execute(spec.payload(), single))
    return {"backend": "serial", "workers": 1, "threads": "one per task" if single else "the process's"}


def _run_dask(pending: list[TaskSpec], handle, options: RunOptions, modules: tuple[str, ...]) -> dict[str, Any]:
    from .tasks import get_task

    kernels = tuple(sorted({k for spec in pending for k in get_task(spec.task, (spec.module,)).kernels}))
    with dask_client(options, modules, kernels) as (client, info):
        from distributed import as_completed

        by_key = {}
        futures = []
        for spec in pending:
            fut = client.submit(execute, spec.payload(), key=f"repro-sweep-{spec.key}", pure=False)
            by_key[fut.key] = spec
            futures.append(fut)
        for fut, res in as_completed(futures, loop=client.loop, with_results=True, raise_errors=False):
            spec = by_key[fut.key]
            if isinstance(res, BaseException):  # the worker died (memory limit?) or the task was lost
                res = {"key": spec.key, "error": f"{type(res).__name__}: {res} (worker lost; memory limit "
                       f"{info.get('memory_limit_per_worker', 'of the cluster')} bytes per worker?)"}
            handle(spec, res)
            fut.release()
        return info


# --- the sweep ---------------------------------------------------------------------------------

def _table(config: SweepConfig, specs: list[TaskSpec], records: dict[str, dict[str, Any]]):
    import pandas as pd

    task = config.get_task()
    names = list(records[specs[0].key]["outputs"])
    rows = []
    for s in specs:
        out = records[s.key]["outputs"]
        if list(out) != names:
            raise ReproInputError(f"task {task.name!r} returned outputs {list(out)} for {s.key} but {names} for "
                                  f"{specs[0].key}; every task of a sweep must return the same outputs")
        rows.append({"key": s.key, **dict(s.params), "replicate": s.replicate, **out})
    frame = pd.DataFrame(rows, columns=["key", *task.params, "replicate", *names])
    for name, p in task.params.items():
        frame[name] = frame[name].astype({bool: "bool", int: "int64", float: "float64", str: "object"}[p.kind])
    frame["replicate"] = frame["replicate"].astype("int64")
    for name in names:
        frame[name] = frame[name].astype("float64")
    return frame


def _format(options: RunOptions) -> str:
    from ..provenance import parquet_available

    if options.table_format == "parquet" and not parquet_available():
        raise ReproInputError("the Parquet table needs pyarrow (pip install pyarrow); or use the CSV table")
    if options.table_format == "auto":
        return "parquet" if parquet_available() else "csv"
    return options.table_format


def _describe(spec: TaskSpec) -> str:
    return ", ".join(f"{k}={v}" for k, v in spec.params) + f", replicate={spec.replicate}"


@dataclass
class TaskRun:
    """What :func:`run_tasks` did: the records of every task, and how many were computed or loaded."""

    records: dict[str, dict[str, Any]]
    computed: int
    cached: int
    damaged: list[str]
    removed_temporaries: int
    backend: dict[str, Any]
    run_provenance: dict[str, Any]


def run_tasks(specs: list[TaskSpec], options: RunOptions, modules: tuple[str, ...] = (), command: str | None = None,
              desc: str = "tasks", all_threads: bool = False) -> TaskRun:
    """Run (or resume) keyed tasks into the cache of ``options.out``: load the finished, compute the rest.

    The one implementation behind ``repro sweep`` and ``repro reproduce``.  Each finished task
    is stored as it arrives, so a run killed at any point and started again computes only the
    unfinished ones.  ``all_threads`` keeps the process's threads for in-process (``--serial``)
    runs; workers always run one thread per task.  A failed task raises one line after the
    others have finished (they stay cached).
    """
    from tqdm import tqdm

    from .. import provenance

    cache = TaskCache(options.out)
    removed = cache.clean_temporaries()
    records: dict[str, dict[str, Any]] = {}
    damaged: list[str] = []
    for s in specs:
        try:
            rec = cache.load(s)
        except ValueError as exc:
            damaged.append(str(exc))
            rec = None
        if rec is not None:
            records[s.key] = rec
    cached = len(records)
    pending = [s for s in dict((s.key, s) for s in specs).values() if s.key not in records]
    base = provenance.collect(command=command)
    run_prov = {k: base[k] for k in ("revision", "dirty", "versions", "platform", "created", "command")}
    failures: list[str] = []
    show = options.progress if options.progress is not None else sys.stderr.isatty()
    bar = tqdm(total=len(records) + len(pending), initial=cached, desc=desc, unit="task", disable=not show,
               file=options.progress_file or sys.stderr, mininterval=0.2)

    def handle(spec: TaskSpec, res: dict[str, Any]) -> None:
        if "error" in res:
            failures.append(f"{spec.key} ({_describe(spec)}): {res['error']}")
            if res.get("traceback"):
                write_text_atomic(options.out / "errors" / f"{spec.key}.txt", res["traceback"])
        else:
            cache.store(spec, res, run_prov)
            records[spec.key] = {"outputs": res["outputs"]}  # artifacts are verified when read
        bar.update(1)

    try:
        if not pending:
            backend = {"backend": "none (every task cached)"}
        elif options.serial:
            backend = _run_serial(pending, handle, single=not all_threads)
        else:
            backend = _run_dask(pending, handle, options, modules)
    finally:
        bar.close()
    removed += cache.clean_temporaries()  # and what a write killed during the run left (a lost worker's)
    if failures:
        raise ReproInputError(f"{len(failures)} of {len(pending)} task(s) failed (tracebacks in {options.out / 'errors'}; "
                              f"the {len(pending) - len(failures)} others are cached; rerun to retry); first: {failures[0]}")
    return TaskRun(records, len(pending), cached, damaged, len(removed), backend, run_prov)


def run_sweep(config: SweepConfig, options: RunOptions | None = None, command: str | None = None) -> SweepResult:
    """Run (or resume) ``config``; write the table and its provenance; return what was done.

    The table's provenance names every task record it was made from (``tasks/<key>.json``) with
    its SHA-256, so ``repro verify`` can check the table against the records transitively.
    """
    from .. import provenance

    options = options or RunOptions()
    t0 = time.perf_counter()
    fmt = _format(options)
    config.require_size(allow_large=options.allow_large)
    specs = config.expand()
    if not specs:
        raise ReproInputError(f"{config.source}: the grid is empty")
    modules = (config.module,) if config.module else ()
    run = run_tasks(specs, options, modules, command, desc=config.name)
    frame = _table(config, specs, run.records)
    task = config.get_task()
    cache = TaskCache(options.out)
    sweep_config = {**config.to_json(), "task_version": task.version, "task_module": task.module,
                    "tasks": {s.key: s.canonical() for s in specs}}
    record = provenance.collect(
        seeds={"scheme": "numpy SeedSequence(entropy=int(sha256(canonical task config), 16)); see repro.sweep.keys",
               "root_seed": config.seed, "replicates": config.replicates,
               "entropy": {s.key: f"{s.entropy:064x}" for s in specs}},
        config=sweep_config, command=command, mode="sweep",
        extra={"sweep": {**run.backend, "tasks": len(specs), "computed": run.computed, "from_cache": run.cached,
                         "threads_per_task": {"blas": 1, "numba": 1}, "format": fmt}},
    )
    inputs = [provenance.input_entry(cache.path(s.key), options.out, {"mode": "sweep", "config_key": s.key})
              for s in specs]
    path = options.out / f"{config.name}.{fmt}"
    if fmt == "parquet":
        provenance.write_parquet(path, frame, record=record, inputs=inputs)
    else:
        provenance.write_csv(path, frame, float_format=None, record=record, inputs=inputs)
    clean_temporaries(options.out)  # at the end as at the start: a successful run leaves no temporary
    return SweepResult(path, frame, run.computed, run.cached, run.damaged, run.removed_temporaries,
                       time.perf_counter() - t0, run.backend)
