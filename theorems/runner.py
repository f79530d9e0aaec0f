"""Run (check, space) pairs in this process or on worker processes, with a progress bar and an ETA.

**Same records for any job count.**  Every process first imports all local modules
(:func:`import_local_modules`), so that hypothesis draws the same examples in each.  Every check
runs with one BLAS thread (OpenBLAS can split a kernel differently for different thread counts
and change the last bits, see ``repro.sweep.threads``); with ``jobs > 1`` each worker also runs
numba on one thread, so that N workers do not oversubscribe the cores (the particle kernels give the same paths for any
thread count).  Workers are started with the ``spawn`` context, load the hypothesis profile of
the parent, and end as soon as the parent dies.  The records come back in the order of the
pairs, so a report differs between job counts only in the timing field :data:`TIMING_FIELDS`
(wall seconds of each check).

**ETA.**  The bar's length is the sum of the checks' expected seconds, read from the table
``theorems/durations.json`` (seconds measured per check key and space; ``repro check
--record-durations`` rewrites the entries of the pairs it runs).  A pair missing from the table
expects the median entry of the checks of its kind, slow or not (1 s if there is none).  A
finished check counts its expected seconds, a running one its elapsed time up to 95% of its
expectation.  tqdm's remaining time is
then the remaining expected work divided by the rate observed since the first check started,
i.e. the table scaled to this machine's speed and to the number of jobs.  With ``jobs > 1`` a
worker runs all pairs of one check module on one space (:func:`units`: the setups a module
caches per space are shared as in one process), and the longest groups are sent first (by the
same table), so that none starts last.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import queue
import statistics
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from .registry import Check, Record, load_all, run_check

#: the table of measured seconds per check key and space
DURATIONS = Path(__file__).with_name("durations.json")
#: record fields that depend on the machine's load, not on what was computed
TIMING_FIELDS = ("seconds",)

Table = dict[str, dict[str, float]]


def load_durations(path: Path = DURATIONS) -> Table:
    """The duration table ``{check key: {space: seconds}}`` (empty if the file is missing)."""
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        return {}


def record_durations(records: Sequence[Record], path: Path = DURATIONS) -> Table:
    """Rewrite the table's entries for ``records`` (others are kept); returns the new table."""
    from repro.io import write_json_atomic

    table = load_durations(path)
    for r in records:
        table.setdefault(f"{r.label}/{r.part}", {})[r.space] = round(float(r.seconds), 2)
    table = {k: dict(sorted(v.items())) for k, v in sorted(table.items())}
    write_json_atomic(path, table)
    return table


def expected_seconds(pairs: Sequence[tuple[Check, str]], table: Table) -> list[float]:
    """Each pair's expected seconds: its table entry, else the median entry of the registered checks
    of its kind (slow or not; 1 s if the table has none)."""
    checks = load_all()
    kind: dict[bool, list[float]] = {True: [], False: []}
    for key, by_space in table.items():
        if key in checks:
            kind[checks[key].slow].extend(by_space.values())
    default = {slow: statistics.median(v) if v else 1.0 for slow, v in kind.items()}
    return [float(table.get(c.key, {}).get(sp, default[c.slow])) for c, sp in pairs]


def without_timing(record: dict[str, Any]) -> dict[str, Any]:
    """A record's JSON without the timing fields: what must agree between job counts."""
    return {k: v for k, v in record.items() if k not in TIMING_FIELDS}


class Progress:
    """A tqdm bar over the expected seconds of the pairs, its postfix naming the running checks."""

    def __init__(self, pairs: Sequence[tuple[Check, str]], expected: Sequence[float], show: bool) -> None:
        from tqdm import tqdm

        self.names = [f"{c.key} {sp}" for c, sp in pairs]
        self.expected = list(expected)
        self.started: dict[tuple[int, ...], float] = {}
        self.ended: set[int] = set()
        self.finished = 0.0
        self.count = 0
        self.lock = threading.Lock()
        self.shown = show
        self.bar = tqdm(total=max(sum(self.expected), 1e-9), disable=not show, smoothing=0.0, leave=True,
                        bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]")
        self._desc()

    def _desc(self) -> None:
        self.bar.set_description_str(f"checks {self.count}/{len(self.names)}", refresh=False)

    def start(self, unit: Sequence[int]) -> None:
        """A unit of work (pair indices run one after the other by one process) starts now."""
        with self.lock:
            if not self.started and not self.ended:  # the clock starts with the first check, after the start-up
                self.bar.reset(total=self.bar.total)
            self.started[tuple(unit)] = time.monotonic()
        self.tick()

    def finish(self, unit: Sequence[int]) -> None:
        """The unit has ended (a pair already counted as ended is not counted again)."""
        with self.lock:
            self.started.pop(tuple(unit), None)
            new = [i for i in unit if i not in self.ended]
            self.ended.update(new)
            self.finished += sum(self.expected[i] for i in new)
            self.count += len(new)
            self._desc()
        self.tick()

    def _label(self, unit: tuple[int, ...]) -> str:
        more = f" +{len(unit) - 1} more" if len(unit) > 1 else ""
        return f"{self.names[unit[0]]}{more} (~{sum(self.expected[i] for i in unit):.0f} s)"

    def tick(self) -> None:
        """Move the bar by the work done (running units count their elapsed time) and refresh."""
        with self.lock:
            now = time.monotonic()
            running = sorted(self.started.items(), key=lambda kv: kv[1])
            partial = sum(min(now - t0, 0.95 * sum(self.expected[i] for i in unit)) for unit, t0 in running)
            self.bar.n = min(self.finished + partial, self.bar.total)
            self.bar.set_postfix_str("; ".join(self._label(unit) for unit, _ in running), refresh=False)
            self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


@contextlib.contextmanager
def _ticking(progress: Progress, every: float = 1.0) -> Iterator[None]:
    """Refresh the bar every ``every`` seconds from a background thread while the body runs."""
    stop = threading.Event()

    def loop() -> None:
        while not stop.wait(every):
            progress.tick()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the body with one thread in every BLAS library numpy and scipy load."""
    import numpy  # noqa: F401  (load the BLAS libraries before limiting them)
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def import_local_modules() -> None:
    """Import every module of the ``repro`` and ``theorems`` packages.

    Hypothesis draws some values from a pool of the literals in the local modules loaded when it
    draws, so a check's examples would depend on what the process imported before it (another
    check's lazy imports, the command modules of the CLI).  With every local module loaded first,
    the pool, hence every record, is the same in any process and for any selection of checks.
    A module that cannot be imported is skipped (the same in every process).
    """
    import importlib
    import pkgutil

    import repro
    import theorems

    for pkg in (repro, theorems):
        for mod in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + ".", onerror=lambda name: None):
            if mod.name.endswith("__main__"):
                continue
            try:
                importlib.import_module(mod.name)
            except Exception:  # noqa: BLE001  (an optional dependency missing: skipped everywhere alike)
                continue


_WORKER: dict[str, Any] = {}
#: seconds between two looks of a worker at its parent
PARENT_POLL = 0.25


def _watch_parent() -> None:
    """End this worker as soon as its parent dies, however it dies (``kill -9`` included): a
    daemon thread sees the worker re-parented and exits the process."""
    from multiprocessing import parent_process

    parent = parent_process()
    pid = parent.pid if parent is not None and parent.pid is not None else os.getppid()

    def watch() -> None:
        while os.getppid() == pid:
            time.sleep(PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


#: a run of at least this many pairs compiles the kernels first, split between the workers (a smaller one
#: compiles only what its checks call)
PRECOMPILE_MIN_PAIRS = 100


def _init_worker(profile: str, events: Any, started: Any = None, barrier: Any = None) -> None:
    """Worker start: it ends with its parent (:func:`_watch_parent`); the parent's hypothesis
    profile, one BLAS and one numba thread for its life; ``events`` is the queue on which the
    worker says when each pair starts and ends.  With ``started`` (a shared count) and ``barrier``,
    the worker compiles its share of the numba kernels (``repro.precompile``), the n-th started
    worker of ``barrier.parties`` the n-th share, and waits for the others' (at most 5 minutes)."""
    _watch_parent()
    if started is not None and barrier is not None:
        from threading import BrokenBarrierError

        from repro.precompile import compile_share

        with started.get_lock():
            index = started.value
            started.value += 1
        compile_share(index % barrier.parties, barrier.parties)
        try:
            barrier.wait(timeout=300)
        except BrokenBarrierError:
            pass
    os.environ["REPRO_PROFILE"] = profile
    _WORKER["events"] = events
    from repro.sweep.threads import single_threaded

    from . import profiles

    profiles.load(profile)
    stack = contextlib.ExitStack()
    stack.enter_context(single_threaded())
    atexit.register(stack.close)  # one thread each for the worker's life
    _WORKER["checks"] = load_all()
    import_local_modules()


def _work(unit: list[tuple[int, str, str]]) -> list[tuple[int, Record]]:
    """Run a unit's (index, check key, space) triples in order, reporting each start and end."""
    out = []
    for i, key, space in unit:
        _WORKER["events"].put(("start", i))
        out.append((i, run_check(_WORKER["checks"][key], space)))
        _WORKER["events"].put(("end", i))
    return out


def _drain(events: Any, bar: Progress) -> None:
    """Apply the workers' start and end events to the bar."""
    while True:
        try:
            what, i = events.get_nowait()
        except queue.Empty:
            return
        (bar.start if what == "start" else bar.finish)([i])


def units(pairs: Sequence[tuple[Check, str]]) -> list[list[int]]:
    """The pairs grouped by (check module, space), in order: one worker runs a group, so that the
    setups a module caches per space (a shared run, a spectrum) are computed once, as in one process."""
    groups: dict[tuple[str, str], list[int]] = {}
    for i, (c, sp) in enumerate(pairs):
        groups.setdefault((c.run.__module__, sp), []).append(i)
    return list(groups.values())


def run_pairs(pairs: Sequence[tuple[Check, str]], jobs: int = 1, profile: str | None = None, progress: bool = False,
              table: Table | None = None, on_start: Callable[[], object] | None = None) -> list[Record]:
    """Run every pair (check and negative control) on ``jobs`` processes; records in the order of ``pairs``.

    ``profile`` is the hypothesis profile the workers load (default: the one in force here);
    ``on_start`` is called once the workers are started (at once without workers), for work that
    should run beside the checks but not delay their start.
    """
    from . import profiles

    if jobs < 1:
        raise ValueError(f"jobs must be >= 1; got {jobs}")
    expected = expected_seconds(pairs, load_durations() if table is None else table)
    import_local_modules()
    bar = Progress(pairs, expected, progress)
    try:
        if jobs == 1 or len(pairs) <= 1:
            if on_start is not None:
                on_start()
            return _serial(pairs, bar)
        return _parallel(pairs, jobs, profile or profiles.active(), expected, bar, on_start)
    finally:
        bar.close()


def _serial(pairs: Sequence[tuple[Check, str]], bar: Progress) -> list[Record]:
    records = []
    with one_blas_thread(), (_ticking(bar) if bar.shown else contextlib.nullcontext()):
        for i, (c, sp) in enumerate(pairs):
            bar.start([i])
            records.append(run_check(c, sp))
            bar.finish([i])
    return records


def _parallel(pairs: Sequence[tuple[Check, str]], jobs: int, profile: str, expected: Sequence[float],
              bar: Progress, on_start: Callable[[], object] | None = None) -> list[Record]:
    groups = units(pairs)
    cost = [sum(expected[i] for i in u) for u in groups]
    order = sorted(range(len(groups)), key=lambda u: (-cost[u], u))  # longest first
    out: list[Record | None] = [None] * len(pairs)
    ctx = get_context("spawn")
    events = ctx.Queue()
    workers = min(jobs, len(groups))
    share = (ctx.Value("i", 0), ctx.Barrier(workers)) if len(pairs) >= PRECOMPILE_MIN_PAIRS else ()
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(profile, events, *share)) as pool:
        pending = {pool.submit(_work, [(i, pairs[i][0].key, pairs[i][1]) for i in groups[u]]) for u in order}
        try:
            if on_start is not None:  # the submits have spawned the workers
                on_start()
            while pending:
                done, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
                for fut in done:
                    for i, record in fut.result():
                        out[i] = record
                _drain(events, bar)
                bar.tick()
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise
    _drain(events, bar)
    for i in range(len(pairs)):  # end events still in flight
        bar.finish([i])
    assert all(r is not None for r in out)
    return [r for r in out if r is not None]


__all__ = ["DURATIONS", "TIMING_FIELDS", "load_durations", "record_durations", "expected_seconds", "without_timing",
           "Progress", "one_blas_thread", "import_local_modules", "run_pairs", "units"]
