"""The order in which Sphinx reads (and so executes) the pages, balanced across its processes.

With ``-j N`` Sphinx reads the outdated pages in *chunks*: the sorted list of pages cut into
consecutive runs (``sphinx.util.parallel.make_chunks``), each chunk read whole by one of N
processes, the next chunk going to the first process that is free.  Pages execute while they are
read, and their costs differ by a factor of ten (the errata evidence against the introduction), so
alphabetical chunks can leave one process with most of the work.  Sphinx lets an extension reorder
the list (``env-before-read-docs``); the book's ``page_stamps`` extension puts it in the order of
:func:`balanced`, from the expected cost of each page that :func:`write_costs` leaves for it.

The cost of a page that will be executed is the time its last execution took on this machine
(``<build>/.repro-pages/seconds.json``, kept by :func:`record_seconds` from the execution cache),
else the time in the table shipped with the book (:data:`TABLE`, from an idle ``repro book --quick``),
else the median of the known times; a page whose execution is reused costs :data:`READ_SECONDS`.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..io import write_json_atomic

#: the measured seconds of each page of the book, executed by an idle ``repro book --quick``
TABLE = Path("_ext") / "page_seconds.json"
#: the file (in the build's page folder) with the expected cost of every page of this build
COSTS = "read_costs.json"
#: the file (in the build's page folder) with the seconds of each page's last execution
SECONDS = "seconds.json"
#: the cost of reading a page whose execution comes from the cache
READ_SECONDS = 0.5


def balanced(docnames: Sequence[str], cost: Mapping[str, float], sizes: Sequence[int], nproc: int) -> list[str]:
    """``docnames`` reordered so that Sphinx's chunks (consecutive runs of ``sizes`` pages, read by
    ``nproc`` processes) finish as nearly together as possible.

    The first ``nproc`` chunks start together: they get every page but the cheapest ones, spread
    by longest-first greedy filling (each page to the least loaded chunk with room); the cheapest
    pages, most expensive first, make up the chunks that follow.  Pages without a cost count as the
    median cost.
    """
    docs = list(docnames)
    if nproc < 2 or len(sizes) < 2 or sum(sizes) != len(docs):
        return docs
    known = [float(cost[d]) for d in docs if d in cost]
    fill = statistics.median(known) if known else 1.0
    c = {d: float(cost.get(d, fill)) for d in docs}
    by_cost = sorted(docs, key=lambda d: (-c[d], d))
    first = list(sizes[:nproc])
    later = sum(sizes[nproc:])
    head, tail = by_cost[:len(docs) - later], by_cost[len(docs) - later:]
    chunks: list[list[str]] = [[] for _ in first]
    load = [0.0] * len(first)
    for d in head:
        i = min((j for j in range(len(first)) if len(chunks[j]) < first[j]), key=lambda j: (load[j], j))
        chunks[i].append(d)
        load[i] += c[d]
    return [d for ch in chunks for d in ch] + tail


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _numbers(data: Mapping[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in data.items() if isinstance(v, (int, float)) and v >= 0}


def write_costs(folder: Path, book: Path, pages: Iterable[str], stale: Iterable[str]) -> dict[str, float]:
    """Write (into the build's page folder) and return the expected cost of reading each page: its
    execution time if it is ``stale`` (to be executed), else :data:`READ_SECONDS`."""
    measured = {**_numbers(_read_json(book / TABLE)), **_numbers(_read_json(folder / SECONDS))}
    fill = statistics.median(measured.values()) if measured else 1.0
    stale = set(stale)
    costs = {p: (measured.get(p, fill) if p in stale else READ_SECONDS) for p in pages}
    folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(folder / COSTS, costs)
    return costs


def read_costs(folder: str | Path) -> dict[str, float]:
    """The costs :func:`write_costs` left in ``folder`` (empty if there are none)."""
    return _numbers(_read_json(Path(folder) / COSTS))


def record_seconds(folder: Path, seconds: Mapping[str, float]) -> None:
    """Keep the execution seconds of the pages just executed (the others keep their last time)."""
    if seconds:
        write_json_atomic(folder / SECONDS, {**_numbers(_read_json(folder / SECONDS)), **_numbers(seconds)})
