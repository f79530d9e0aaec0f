"""The check report as keyed, cached tasks: one task per check module.

The records of a module's (check, space) pairs are kept in ``<data>/cache/checks/<mode>/<module>.json``
(with its provenance sidecar, :mod:`repro.book.keyed`) and reused while the module's key holds.
The key covers what a record can depend on:

* the pairs selected (the mode: quick leaves out the slow checks) and the hypothesis profile;
* the code the module can reach: the syntax trees without docstrings
  (:func:`repro.fingerprint.code_text`) of the ``theorems`` modules of its import closure, and
  the fingerprint (:func:`repro.fingerprint.fingerprint`) of the ``repro`` modules they import;
* the versions of Python and of the packages (:func:`repro.provenance.versions`);
* the *constant pool*: hypothesis draws some examples from the literals of every local module
  loaded, and ``theorems.runner`` loads every module of ``repro`` and ``theorems`` first, so a
  new literal anywhere in the two packages can change any check's examples.  The pool's hash is
  taken from hypothesis itself after the same imports.

The modules whose key does not hold are run together (``theorems.runner.run_pairs``, on the
given number of worker processes, in this process), and the report is assembled in the
registry's order: the same records as ``repro check --json``, as the runner gives the same
records for any selection and job count.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Sequence

from .. import provenance
from ..fingerprint import code_text, fingerprint, imported, with_parents
from . import keyed
from .layout import Log, say

FORMAT = "repro-book-checks/1"


# --- the code a check module can reach ------------------------------------------------------------

def _package_dir(name: str) -> Path:
    import importlib

    return Path(importlib.import_module(name).__file__ or "").parent


def _module_file(dotted: str) -> Path | None:
    """The source of ``dotted`` if it is a module of repro or theorems."""
    top, _, rest = dotted.partition(".")
    if top not in ("repro", "theorems"):
        return None
    base = _package_dir(top).joinpath(*rest.split(".")) if rest else _package_dir(top)
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def _imported(module: str, path: Path) -> set[str]:
    """The repro and theorems modules that ``module`` imports anywhere in its source."""
    found = {c for t in imported(path, module) for c in with_parents(t) if _module_file(c) is not None}
    found.discard(module)
    return found


@lru_cache(maxsize=None)
def module_code(module: str) -> str:
    """Hash of the code a theorems module can reach (see the module docstring)."""
    seen, todo = {module}, [module]
    while todo:
        m = todo.pop()
        if m.startswith("theorems"):
            path = _module_file(m)
            assert path is not None, m
            for dep in _imported(m, path) - seen:
                seen.add(dep)
                todo.append(dep)
    h = hashlib.sha256()
    for m in sorted(x for x in seen if x.startswith("theorems")):
        h.update(m.encode() + b"\0" + code_text(_module_file(m) or Path()).encode() + b"\0")
    h.update(fingerprint(*sorted(x for x in seen if x.startswith("repro"))).encode())
    return h.hexdigest()[:20]


def constant_pool() -> str:
    """Hash of the literals hypothesis draws from, once every local module is loaded (the runner's
    start-up); without hypothesis's pool (another version), the hash of every source instead."""
    from theorems.runner import import_local_modules

    import_local_modules()
    try:
        from hypothesis.internal.conjecture.providers import _get_local_constants

        pool = _get_local_constants()
        items = sorted((t, repr(v)) for t in ("integer", "float", "bytes", "string") for v in pool.set_for_type(t))
        return hashlib.sha256(repr(items).encode()).hexdigest()[:20]
    except (ImportError, AttributeError, TypeError):
        h = hashlib.sha256()
        for pkg in ("repro", "theorems"):
            for p in sorted(_package_dir(pkg).rglob("*.py")):
                h.update(p.read_bytes())
        return h.hexdigest()[:20]


# --- the cached report ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class CheckRun:
    """How the report of one build was made."""

    records: list[dict[str, Any]]
    modules: int
    run: tuple[str, ...]  #: the modules whose checks were run (the others came from the cache)
    seconds: float
    entries: tuple[Path, ...]  #: the cache entries the report was assembled from


def _entry(folder: Path, mode: str, module: str) -> Path:
    return folder / mode / f"{module}.json"


def _valid(data: Any, module: str, pairs: list[list[str]]) -> list[dict[str, Any]] | None:
    """The records of a cache entry if it holds one record per pair, in order."""
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("module") != module \
            or data.get("pairs") != pairs or not isinstance(data.get("records"), list):
        return None
    recs = data["records"]
    ok = len(recs) == len(pairs) and all(isinstance(r, dict) and [f"{r.get('label')}/{r.get('part')}", r.get("space")]
                                         == p for r, p in zip(recs, pairs))
    return recs if ok else None


def report(quick: bool, jobs: int, folder: Path, command: str, log: Log = None,
           on_start: Callable[[], object] | None = None) -> CheckRun:
    """The check report of ``quick`` or full mode, from the cache entries in ``folder`` where their
    key holds, running the checks of the other modules; ``on_start`` is called once the check
    workers run (at once when every module comes from the cache)."""
    from theorems import profiles
    from theorems.registry import Check, select
    from theorems.runner import run_pairs

    mode = "quick" if quick else "full"
    t0 = time.perf_counter()
    profile = profiles.load()
    selection = select(None, None, include_slow=not quick)
    by_module: dict[str, list[tuple[Check, str]]] = {}
    for c, sp in selection:
        by_module.setdefault(c.run.__module__, []).append((c, sp))
    pool, versions = constant_pool(), provenance.versions()
    keys, found = {}, {}
    for module, pairs in by_module.items():
        names = [[c.key, sp] for c, sp in pairs]
        keys[module] = provenance.config_key([FORMAT, module, names, profile, module_code(module), pool, versions])
        recs = _valid(keyed.load_json(_entry(folder, mode, module), keys[module]), module, names)
        if recs is not None:
            found[module] = recs
    stale = [m for m in by_module if m not in found]
    if not stale and on_start is not None:
        on_start()
    say(f"  {len(found)} of {len(by_module)} check modules from the cache" +
        (f"; running {sum(len(by_module[m]) for m in stale)} checks of {len(stale)} on {jobs} process(es)"
         if stale else ""), log)
    if stale:
        pairs = [p for m in stale for p in by_module[m]]
        records = iter(r.to_json() for r in run_pairs(pairs, jobs=jobs, profile=profile, progress=False,
                                                      on_start=on_start))
        for m in stale:
            names = [[c.key, sp] for c, sp in by_module[m]]
            found[m] = [next(records) for _ in names]
            data = {"format": FORMAT, "module": m, "pairs": names, "records": found[m]}
            rec = provenance.collect(config={"module": m, "mode": mode, "profile": profile, "checks": len(names)},
                                     mode=mode, key=keys[m], command=command)
            keyed.put(_entry(folder, mode, m), keyed.json_bytes(data), rec)
    by_pair = {(f"{r['label']}/{r['part']}", r["space"]): r for m in by_module for r in found[m]}
    out = [by_pair[(c.key, sp)] for c, sp in selection]
    return CheckRun(out, len(by_module), tuple(stale), time.perf_counter() - t0,
                    tuple(_entry(folder, mode, m) for m in by_module))


def not_passed(records: Sequence[dict[str, Any]]) -> int:
    """Records that did not pass with their negative control caught."""
    return sum(not (r.get("passed") and (r.get("negative_control") or {}).get("caught")) for r in records)
