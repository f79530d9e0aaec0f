"""The data the chapters read, generated into one folder (``book/_generated`` by default).

:func:`generate` writes, each with its provenance sidecar:

* ``checks.json``: the check report (``repro check --json [--quick]``), assembled from the
  per-module cache ``cache/checks/`` (:mod:`repro.book.check_cache`);
* ``reproduce/``: the Section V reproduction (``repro reproduce``, with its own task cache; its
  log in ``reproduce.log``), and ``reproduction.json``, the book's index of its results, figures
  and tables;
* ``bench.json``: the benchmark records with the facts of the machine that measured them, from
  ``cache/bench/`` (:mod:`repro.book.bench_cache`);
* ``mode.json``: the mode, the counts, the wall times and the provenance of the build that last
  changed the data.

The checks run in this process (with their worker processes) and the reproduction beside them,
as a child process (:func:`repro.book.children.child_process`: it ends with this process however
this one ends); the benchmarks run after both, alone.  A file whose content is unchanged is not
written again (nor its sidecar), so a rebuild with nothing changed leaves every file the pages
read as it was.  A failing check is a finding the book shows, not a build error.
"""

from __future__ import annotations

import contextlib
import json
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import provenance
from ..errors import ReproInputError
from . import keyed
from .children import child_process
from .layout import Log, data_folder, default_jobs, root, say

#: the files of a data folder that the chapters read
FILES = ("mode.json", "checks.json", "bench.json", "reproduction.json")
#: the log of the reproduction (a child process), in the data folder
REPRODUCE_LOG = "reproduce.log"
#: the keys of the reproduction's manifest that the book's index keeps
INDEX = ("mode", "code", "results", "figures", "tables")


@dataclass(frozen=True)
class DataOptions:
    """How the data is generated."""

    quick: bool = False
    jobs: int = field(default_factory=default_jobs)  #: worker processes for the checks and the runs

    @property
    def mode(self) -> str:
        return "quick" if self.quick else "full"

    @property
    def command(self) -> str:
        return "repro book" + (" --quick" if self.quick else "")


def _write(path: Path, data: Any, key: str, config: dict[str, Any], mode: str, command: str,
           inputs: list[dict[str, Any]] | None = None) -> bool:
    rec = provenance.collect(config=config, mode=mode, key=key, command=command)
    return keyed.put(path, keyed.json_bytes(data), rec, inputs)


def generate(data: str | Path | None = None, quick: bool = False, log: Log = None,
             options: DataOptions | None = None) -> dict[str, Any]:
    """Write the chapters' data into ``data`` (default ``book/_generated``); return this build's
    mode record (``mode.json`` holds that of the build that last changed the data)."""
    from importlib.util import find_spec

    from ..io import clean_temporaries
    from .check_cache import not_passed, report

    opts = options or DataOptions(quick=quick)
    folder = data_folder(data)
    folder.mkdir(parents=True, exist_ok=True)
    clean_temporaries(folder)
    mode, command = opts.mode, opts.command
    wall: dict[str, float] = {}
    t_all = time.perf_counter()

    # the Section V reproduction runs beside the checks, as a child (``repro reproduce``, its log in
    # reproduce.log): the two fill each other's idle time on the cores (the checks' last units,
    # the reproduction's figures, drawn in one process); it starts once the check workers run, so
    # that its start-up does not delay theirs, which are the longer path
    out = folder / "reproduce"
    # the runs on as many Dask workers as the checks have processes (in its own process without Dask)
    workers = opts.jobs if opts.jobs > 1 and find_spec("distributed") is not None else 1
    script = Path(sys.executable).with_name("repro")  # so the reproduction's provenance names its command
    program = [str(script)] if script.is_file() else [sys.executable, "-m", "repro.cli"]
    cmd = [*program, "reproduce", "--out", str(out), "--workers", str(workers), *([] if opts.quick else ["--full"])]
    t0 = time.perf_counter()
    say(f"checks ({mode}), and beside them the Section V reproduction ({mode}, log: {folder / REPRODUCE_LOG}) ...",
        log)
    with open(folder / REPRODUCE_LOG, "w") as fh, contextlib.ExitStack() as beside:
        children: list[subprocess.Popen] = []

        def start_reproduction() -> None:  # once the check workers run: it must not delay their start
            children.append(beside.enter_context(child_process(cmd, cwd=root(), stdout=fh, stderr=subprocess.STDOUT)))

        # the theorem checks: a failed check or an uncaught control is a finding, shown in the book
        checks = report(opts.quick, opts.jobs, folder / "cache" / "checks", command, log, on_start=start_reproduction)
        (child,) = children  # report calls on_start once, also when every module came from the cache
        bad = not_passed(checks.records)
        inputs = provenance.inputs_of(checks.entries, folder)
        _write(folder / "checks.json", checks.records, provenance.config_key(["checks", mode]),
               {"mode": mode, "checks": len(checks.records)}, mode, command, inputs)
        wall["checks"] = checks.seconds
        say(f"  {len(checks.records)} checks in {checks.seconds:.0f} s; {bad} not passed with their control caught",
            log)
        code = child.wait()
    if code != 0:
        tail = (folder / REPRODUCE_LOG).read_text(errors="replace").strip().splitlines()[-1:] or ["no output"]
        raise ReproInputError(f"the Section V reproduction failed (exit {code}): {tail[0][:300]} "
                              f"(full log: {folder / REPRODUCE_LOG})")

    # the book's index of the reproduction
    from ..section5.reproduce import TIMINGS, read_manifest
    from .bench_cache import bench

    index = {k: v for k, v in read_manifest(out).items() if k in INDEX}
    files = [p for ps in index["results"].values() for p in ps] + list(index["tables"].values())
    _write(folder / "reproduction.json", index, provenance.config_key(["reproduction", mode]), {"mode": mode},
           mode, command, provenance.inputs_of([out / p for p in files], folder))
    timings = json.loads((out / TIMINGS).read_text())
    wall["reproduce"] = float(timings["wall"]["total"])
    wall["checks and reproduce, side by side"] = time.perf_counter() - t0
    tasks = timings.get("tasks", {})
    say(f"  reproduction done in {wall['reproduce']:.0f} s ({tasks.get('computed', 0)} runs computed, "
        f"{tasks.get('from_cache', 0)} from the cache)", log)

    # the benchmarks
    say(f"benchmarks ({mode}) ...", log)
    benched = bench(opts.quick, folder / "cache" / "bench", command, log)
    _write(folder / "bench.json", benched.data, provenance.config_key(["bench", mode]), {"mode": mode}, mode, command,
           provenance.inputs_of([benched.entry], folder))
    wall["bench"] = benched.seconds
    say(f"  done in {benched.seconds:.0f} s", log)

    wall["total"] = time.perf_counter() - t_all
    key = provenance.config_key(["mode", mode])
    prov = provenance.collect(config={"mode": mode}, mode=mode, key=key, command=command)
    record = {"mode": mode, "quick": opts.quick, "checks_exit_code": int(bad > 0), "checks": len(checks.records),
              "checks_not_passed": bad, "checks_run": list(checks.run), "bench_cached": benched.cached,
              "reproduce_wall": timings.get("wall", {}), "wall": wall, "provenance": prov}
    mode_json = folder / "mode.json"
    inputs = provenance.inputs_of([folder / n for n in FILES if n != "mode.json"], folder)
    if keyed.fresh(mode_json, key, inputs) is None:  # the data changed: this build is the one that made it
        provenance.write_file(mode_json, lambda p: p.write_bytes(keyed.json_bytes(record)), prov, inputs)
    return record


def require_data(data: str | Path, quick: bool | None = None) -> dict[str, Any]:
    """The mode record of an existing data folder (for rebuilding the pages from it)."""
    data = Path(data)
    missing = [n for n in FILES if not (data / n).is_file()]
    if missing:
        raise ReproInputError(f"the data folder {data} lacks {', '.join(missing)}; run 'repro book' without "
                              "--reuse-data to generate it")
    try:
        record = json.loads((data / "mode.json").read_text())
    except (OSError, ValueError) as exc:
        raise ReproInputError(f"{data / 'mode.json'} is not JSON ({exc}); run 'repro book' without --reuse-data") \
            from None
    if quick is not None and record.get("quick") != quick:
        raise ReproInputError(f"the data in {data} is from {record.get('mode')} mode; "
                              f"rerun {'with' if record.get('quick') else 'without'} --quick, or without --reuse-data")
    return record
