"""The benchmark records as a keyed, cached task.

The records of ``repro bench --json [--quick]`` are kept, with the machine facts of the run that
measured them (:func:`repro.bench.record.machine`: CPU, cores, versions, load, time), in
``<data>/cache/bench/<mode>.json`` with its provenance sidecar, and reused while the key holds:
the mode, the fingerprint of every module of :mod:`repro.bench` (and so of the code they reach),
the hashes of the package's data files (the peers' reference), and the facts of the machine
that a figure depends on (CPU model, cores, platform, versions; not the load or the time).
"""

from __future__ import annotations

import pkgutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import provenance
from ..fingerprint import fingerprint
from ..io import sha256_file
from . import keyed
from .layout import Log, say

#: names the key's scheme; the records are in the format of ``repro bench --save``
FORMAT = "repro-book-bench/1"
#: machine facts that are not part of the key (they differ between runs of the same benchmarks)
VOLATILE = ("load_before", "load_after", "time")


def bench_key(mode: str) -> str:
    """The key of the benchmark records of ``mode`` on this machine with this code."""
    import repro.bench as pkg

    from ..bench import record

    here = Path(pkg.__file__ or "").parent
    mods = [f"repro.bench.{m.name}" for m in pkgutil.iter_modules(pkg.__path__)]
    data = {p.name: sha256_file(p) for p in sorted(here.iterdir()) if p.is_file() and p.suffix != ".py"}
    facts = {k: v for k, v in record.machine().items() if k not in VOLATILE}
    return provenance.config_key([FORMAT, mode, fingerprint("repro.bench", *mods), data, facts])


@dataclass(frozen=True)
class BenchRun:
    """The benchmark records of a build and whether they came from the cache."""

    data: dict[str, Any]  #: ``{"format", "machine", "records"}``, as ``repro bench --save`` writes it
    cached: bool
    seconds: float
    entry: Path


def _valid(data: Any) -> bool:
    from ..bench import record

    return isinstance(data, dict) and data.get("format") == record.FORMAT and isinstance(data.get("machine"), dict) \
        and isinstance(data.get("records"), list) and all(isinstance(r, dict) and "name" in r for r in data["records"])


def bench(quick: bool, folder: Path, command: str, log: Log = None) -> BenchRun:
    """The benchmark records of ``quick`` or full mode: from the cache if the key holds, else measured now."""
    from ..bench import load_all, record

    mode = "quick" if quick else "full"
    t0 = time.perf_counter()
    entry = folder / f"{mode}.json"
    key = bench_key(mode)
    data = keyed.load_json(entry, key)
    if _valid(data):
        m = data["machine"]
        say(f"  from the cache: measured {m.get('time')} on {m.get('cpu')} ({m.get('cores')} cores, "
            f"load {m.get('load_before')})", log)
        return BenchRun(data, True, time.perf_counter() - t0, entry)
    load_before = record.load()
    benches = load_all()
    records = [{**r.to_json(), "bench": name} for name in benches for r in benches[name](quick=quick)]
    data = {"format": record.FORMAT, "machine": record.machine(load_before), "records": records}
    rec = provenance.collect(config={"mode": mode, "benchmarks": list(benches)}, mode=mode, key=key, command=command)
    keyed.put(entry, keyed.json_bytes(data), rec)
    return BenchRun(data, False, time.perf_counter() - t0, entry)
