"""Mutation testing: how many small defects of the package's own code does the default suite catch?

A *mutant* (one entry of ``tests/mutants.toml``) is a one-place change of one file: a text
``find`` that must occur exactly once in it, its ``replace``-ment, and a one-line ``reason``
naming the defect it models.  Each mutant also names the tests relevant to it (``tests``: test
files or pytest node ids, in the order to run them; ``k``: an optional ``-k`` expression); a
mutant that names none runs the test files that import the mutated module, directly or through
other modules of the package (:func:`derived_tests`).

:func:`run` copies the checkout's files (``git ls-files``: the tracked files and the new ones
that are not ignored) into a scratch folder, runs the relevant tests of every selected mutant
there once unmutated (the *baseline*, which must pass), then, one mutant at a time, applies it,
runs its tests with ``-x`` (the first failure is the *killing test*) under a time limit, and
restores the file.  The tests import the scratch copy's own ``repro`` and ``theorems``
(``PYTHONPATH`` and the working folder are the scratch folder) and run as the default suite does
(``-m 'not slow'``).  A mutant whose tests exceed the time limit counts as killed (the defect
made the suite hang), and is marked so.

The result is the *kill matrix*: one row per mutant with its id, file, reason, whether it was
killed, the first failing test and the seconds taken (:data:`COLUMNS`), written as CSV and JSON,
each with its provenance sidecar (:mod:`repro.provenance`).
"""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tarfile
import tempfile
import time
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

from .errors import ReproInputError
from .fingerprint import imported

#: the curated list, relative to the checkout's root
MUTANTS_FILE = Path("tests") / "mutants.toml"
#: columns of the kill matrix
COLUMNS = ("id", "file", "reason", "killed", "first_failing_test", "seconds", "equivalent", "note", "tests")
#: the keys a mutant entry may have
_KEYS = {"id", "file", "find", "replace", "reason", "tests", "k", "equivalent", "note"}
_REQUIRED = ("id", "file", "find", "replace", "reason")
#: default time limit of one mutant's tests, in seconds
TIMEOUT = 600.0
#: modules that import every module of a package at run time (the registry loads every check)
LOADS_ALL = {"theorems.registry": "theorems."}
#: the first failing test of a mutant whose tests ran out of time
TIMED_OUT = "(timeout)"


@dataclass(frozen=True)
class Mutant:
    """One one-place change of one file of the package, and the tests relevant to it."""

    id: str
    file: str
    find: str
    replace: str
    reason: str
    tests: tuple[str, ...] = ()
    k: str | None = None
    #: True when the change cannot alter what is computed (``note`` gives the argument)
    equivalent: bool = False
    note: str = ""


@dataclass
class Result:
    """The outcome of one mutant: killed or not, by which test, in how many seconds."""

    mutant: Mutant
    killed: bool
    first_failing_test: str | None
    seconds: float
    tests: list[str] = field(default_factory=list)

    def row(self) -> dict[str, Any]:
        """The kill-matrix row (:data:`COLUMNS`)."""
        m = self.mutant
        return {"id": m.id, "file": m.file, "reason": m.reason, "killed": "yes" if self.killed else "no",
                "first_failing_test": self.first_failing_test or "", "seconds": round(self.seconds, 2),
                "equivalent": "yes" if m.equivalent else "no", "note": m.note, "tests": " ".join(self.tests)}


# --- the list ------------------------------------------------------------------------------------

def _mutant(entry: Any, where: str) -> Mutant:
    if not isinstance(entry, dict):
        raise ReproInputError(f"{where}: each [[mutant]] must be a table; got {type(entry).__name__}")
    name = entry.get("id", "?")
    unknown = sorted(set(entry) - _KEYS)
    if unknown:
        raise ReproInputError(f"{where}: mutant {name!r} has unknown key(s) {', '.join(unknown)}; "
                              f"allowed: {', '.join(sorted(_KEYS))}")
    missing = [k for k in _REQUIRED if not isinstance(entry.get(k), str) or not entry[k].strip()]
    if missing:
        raise ReproInputError(f"{where}: mutant {name!r} lacks {', '.join(missing)} (non-empty strings)")
    if entry["find"] == entry["replace"]:
        raise ReproInputError(f"{where}: mutant {name!r} replaces its find text by itself (no change)")
    tests = entry.get("tests", [])
    if not isinstance(tests, list) or not all(isinstance(t, str) and t for t in tests):
        raise ReproInputError(f"{where}: mutant {name!r}: tests must be a list of test files or node ids")
    k = entry.get("k")
    if k is not None and not (isinstance(k, str) and k.strip()):
        raise ReproInputError(f"{where}: mutant {name!r}: k must be a non-empty -k expression")
    equivalent = entry.get("equivalent", False)
    if not isinstance(equivalent, bool):
        raise ReproInputError(f"{where}: mutant {name!r}: equivalent must be true or false")
    if equivalent and not str(entry.get("note", "")).strip():
        raise ReproInputError(f"{where}: mutant {name!r} is marked equivalent without a note giving the argument")
    return Mutant(entry["id"], entry["file"], entry["find"], entry["replace"], " ".join(entry["reason"].split()),
                  tuple(tests), k, equivalent, " ".join(str(entry.get("note", "")).split()))


def parse_mutants(text: str, where: str = "mutant list") -> list[Mutant]:
    """The mutants of a TOML text with one ``[[mutant]]`` table per mutant; ids must be unique."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ReproInputError(f"{where} is not valid TOML ({exc})") from None
    entries = data.get("mutant")
    if not isinstance(entries, list) or not entries:
        raise ReproInputError(f"{where} has no [[mutant]] tables")
    mutants = [_mutant(e, where) for e in entries]
    seen: set[str] = set()
    for m in mutants:
        if m.id in seen:
            raise ReproInputError(f"{where}: mutant id {m.id!r} is used twice")
        seen.add(m.id)
    return mutants


def load_mutants(path: str | os.PathLike) -> list[Mutant]:
    """The mutants listed in the TOML file ``path``."""
    p = Path(path)
    if not p.is_file():
        raise ReproInputError(f"mutant list {p} does not exist")
    return parse_mutants(p.read_text(encoding="utf-8"), str(p))


def select(mutants: list[Mutant], only: Iterable[str] | None) -> list[Mutant]:
    """The mutants named in ``only`` (all if None), in list order; an unknown id is an error."""
    if not only:
        return list(mutants)
    ids = {m.id for m in mutants}
    unknown = [i for i in only if i not in ids]
    if unknown:
        raise ReproInputError(f"unknown mutant id(s) {', '.join(unknown)}; 'repro mutate --list' lists the "
                              f"{len(ids)} ids")
    wanted = set(only)
    return [m for m in mutants if m.id in wanted]


# --- applying a mutant ---------------------------------------------------------------------------

def mutated_text(mutant: Mutant, text: str) -> str:
    """``text`` with the mutant's one change; its find text must occur exactly once."""
    count = text.count(mutant.find)
    if count == 0:
        raise ReproInputError(f"mutant {mutant.id}: its find text does not occur in {mutant.file} "
                              "(the code changed; update the mutant)")
    if count > 1:
        raise ReproInputError(f"mutant {mutant.id}: its find text occurs {count} times in {mutant.file}; "
                              "give more context so that it names one place")
    return text.replace(mutant.find, mutant.replace, 1)


def check_applicable(mutants: Iterable[Mutant], root: str | os.PathLike) -> None:
    """Raise (one line) for the first mutant whose file is missing or whose find text is absent or ambiguous."""
    for m in mutants:
        p = Path(root) / m.file
        if not p.is_file():
            raise ReproInputError(f"mutant {m.id}: file {m.file} does not exist")
        mutated_text(m, p.read_text(encoding="utf-8"))


class applied:
    """Context manager: the mutant applied to its file under ``root``, the original restored after
    (bytes and modification time, so compiled caches keyed by them stay valid)."""

    def __init__(self, mutant: Mutant, root: str | os.PathLike) -> None:
        self.path = Path(root) / mutant.file
        self.mutant = mutant

    def __enter__(self) -> Path:
        self.original = self.path.read_bytes()
        self.stat = self.path.stat()
        self.path.write_text(mutated_text(self.mutant, self.original.decode("utf-8")), encoding="utf-8")
        return self.path

    def __exit__(self, *exc: object) -> None:
        self.path.write_bytes(self.original)
        os.utime(self.path, ns=(self.stat.st_atime_ns, self.stat.st_mtime_ns))


# --- the scratch copy ----------------------------------------------------------------------------

def _git(root: str | os.PathLike, *args: str) -> bytes:
    """The output of a read-only git command in the checkout (one-line error if git fails)."""
    try:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, timeout=120, check=True).stdout
    except subprocess.CalledProcessError as exc:
        msg = exc.stderr.decode("utf-8", "replace").strip().splitlines()
        raise ReproInputError(f"git {' '.join(args)} failed in {root}: {msg[-1] if msg else exc}") from None
    except (OSError, subprocess.SubprocessError) as exc:
        raise ReproInputError(f"cannot run git {' '.join(args)} in {root} ({exc})") from None


def checkout_files(root: str | os.PathLike) -> list[str]:
    """The files of the checkout at ``root``: tracked, plus new files that are not ignored (read-only git)."""
    out = _git(root, "ls-files", "--cached", "--others", "--exclude-standard", "-z")
    names = sorted({n for n in out.decode("utf-8").split("\0") if n})
    return [n for n in names if (Path(root) / n).is_file()]


def resolve_revision(root: str | os.PathLike, revision: str) -> str:
    """The full commit id of ``revision`` (e.g. ``HEAD``) in the checkout."""
    try:
        return _git(root, "rev-parse", "--verify", "--quiet", f"{revision}^{{commit}}").decode().strip()
    except ReproInputError:
        raise ReproInputError(f"--revision {revision!r} is not a commit of the checkout {root}") from None


def scratch_copy(root: str | os.PathLike, dest: str | os.PathLike, revision: str | None = None,
                 extra: Iterable[str] = ()) -> Path:
    """Copy the checkout's files into ``dest``: those of the working tree (:func:`checkout_files`,
    keeping their times), or those of the commit ``revision`` (``git archive``) plus the ``extra``
    files (the mutant list, new test files) that the commit lacks, from the working tree."""
    root, dest = Path(root), Path(dest)
    if revision is None:
        names = checkout_files(root)
    else:
        with tarfile.open(fileobj=io.BytesIO(_git(root, "archive", "--format=tar", revision))) as tar:
            tar.extractall(dest, filter="data")
        names = [n for n in extra if not (dest / n).exists() and (root / n).is_file()]
    for name in names:
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / name, target)
    return dest


# --- which tests -----------------------------------------------------------------------------------

def module_name(path: str) -> str:
    """The dotted module of a file path relative to the root (``repro/grid/stepping.py`` -> ``repro.grid.stepping``)."""
    parts = list(Path(path).with_suffix("").parts)
    if parts and parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, name: str) -> frozenset[str]:
    """The modules (and candidate submodules ``pkg.name``) that a file imports, absolute."""
    try:
        return imported(path, name)
    except (SyntaxError, UnicodeDecodeError):
        return frozenset()


def _modules(root: Path) -> dict[str, Path]:
    """The modules of the package, its checks and its tests, by dotted name."""
    out: dict[str, Path] = {}
    for top in ("repro", "theorems", "tests"):
        for p in sorted((root / top).rglob("*.py")):
            out[module_name(p.relative_to(root).as_posix())] = p
    return out


def dependents(root: str | os.PathLike, file: str) -> list[Path]:
    """The files of the modules that import the module of ``file``, directly or through other
    modules of the package (an import of ``a.b.c`` also loads ``a`` and ``a.b``; the registry
    loads every check, :data:`LOADS_ALL`), with ``file`` itself."""
    root = Path(root)
    modules = _modules(root)
    graph: dict[str, set[str]] = {}
    for name, p in modules.items():
        deps = set()
        for imp in _imports(p, name):
            parts = imp.split(".")
            deps.update(".".join(parts[:i]) for i in range(1, len(parts) + 1) if ".".join(parts[:i]) in modules)
        graph[name] = deps - {name}
    for name, prefix in LOADS_ALL.items():
        graph.setdefault(name, set()).update(n for n in modules if n.startswith(prefix) and n != name)
    target = module_name(file)
    users: dict[str, set[str]] = {}
    for name, deps in graph.items():
        for d in deps:
            users.setdefault(d, set()).add(name)
    found, todo = {target}, [target]
    while todo:
        for u in users.get(todo.pop(), ()):
            if u not in found:
                found.add(u)
                todo.append(u)
    return [p for n, p in modules.items() if n in found]


def derived_tests(root: str | os.PathLike, file: str) -> list[str]:
    """The test files that import the module of ``file``, directly or through the package (:func:`dependents`)."""
    root = Path(root)
    return [p.relative_to(root).as_posix() for p in dependents(root, file)
            if p.parent.name == "tests" and p.name.startswith("test_")]


# --- compiled caches ---------------------------------------------------------------------------------

#: numba's cache files (index and data), kept in the __pycache__ folder beside each source file
_NUMBA_CACHE = ("*.nbi", "*.nbc")


def _cache_files(root: Path) -> list[Path]:
    return sorted(p for pat in _NUMBA_CACHE for p in root.rglob(f"__pycache__/{pat}"))


def snapshot_caches(root: str | os.PathLike, dest: str | os.PathLike) -> int:
    """Copy the compiled (numba) caches of the scratch folder, as the baseline left them, to ``dest``."""
    root, dest = Path(root), Path(dest)
    files = _cache_files(root)
    for f in files:
        target = dest / f.relative_to(root)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(f, target)
    return len(files)


def reset_caches(root: str | os.PathLike, snapshot: str | os.PathLike, mutant: Mutant) -> None:
    """Restore the baseline's compiled caches, less those of the mutated module and of every module
    that imports it.  numba checks a cache against its own source file only, so a kernel compiled
    with an inlined callee would otherwise keep the callee's old code (the mutant unseen), or keep a
    mutant's code after the file is restored (a later mutant falsely killed)."""
    root, snapshot = Path(root), Path(snapshot)
    for f in _cache_files(root):
        f.unlink()
    for f in _cache_files(snapshot):
        target = root / f.relative_to(snapshot)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(f, target)
    for src in dependents(root, mutant.file):
        for pat in _NUMBA_CACHE:
            for f in (src.parent / "__pycache__").glob(f"{src.stem}.{pat}"):
                f.unlink()


def test_files(mutants: Iterable[Mutant]) -> list[str]:
    """The test files that the mutants name (node ids reduced to their files), in order."""
    out: list[str] = []
    for m in mutants:
        out += [f for f in (t.split("::")[0] for t in m.tests) if f not in out]
    return out


def tests_of(mutant: Mutant, root: str | os.PathLike) -> list[str]:
    """The tests a mutant runs: the ones it names, else :func:`derived_tests`."""
    tests = list(mutant.tests) or derived_tests(root, mutant.file)
    if not tests:
        raise ReproInputError(f"mutant {mutant.id}: no test imports {mutant.file}; name its tests")
    return tests


# --- running the tests -----------------------------------------------------------------------------

@dataclass
class Outcome:
    """One pytest run: passed, the first failing test (or why nothing ran), seconds."""

    passed: bool
    first_failure: str | None
    seconds: float
    timed_out: bool = False
    returncode: int = 0


def _first_failure(xml: Path) -> str | None:
    """The node id of the first failed or erroring test case of a JUnit XML report."""
    try:
        root = ET.parse(xml).getroot()
    except (OSError, ET.ParseError):
        return None
    for case in root.iter("testcase"):
        if any(child.tag in ("failure", "error") for child in case):
            cls, name = case.get("classname", ""), case.get("name", "")
            path = cls.replace(".", "/") + ".py" if cls else ""
            return f"{path}::{name}" if path else name
    return None


def pytest_command(tests: list[str], k: str | None, junit: Path, python: str = sys.executable) -> list[str]:
    """The pytest invocation of one run: stop at the first failure, no cache, a JUnit report."""
    cmd = [python, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", "-rN",
           f"--junitxml={junit}", "-o", "junit_family=xunit1"]
    if k:
        cmd += ["-k", k]
    return cmd + ["--", *tests]


def _env(root: Path) -> dict[str, str]:
    """The environment of a run in the scratch folder: its own packages first, one thread."""
    return dict(os.environ, PYTHONPATH=str(root), NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1",
                OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1", MPLBACKEND="Agg")


def own_packages(root: str | os.PathLike, python: str = sys.executable) -> None:
    """Raise unless a process started in the scratch folder imports that folder's repro and theorems."""
    root = Path(root)
    code = "import repro, theorems; print(repro.__file__); print(theorems.__file__)"
    out = subprocess.run([python, "-c", code], cwd=root, env=_env(root), capture_output=True, text=True, timeout=120)
    files = [Path(line).resolve() for line in out.stdout.split()]
    if out.returncode != 0 or len(files) != 2 or not all(f.is_relative_to(root.resolve()) for f in files):
        raise ReproInputError(f"the scratch copy {root} does not import its own packages "
                              f"(got {', '.join(map(str, files)) or out.stderr.strip().splitlines()[-1:]})")


def run_tests(root: str | os.PathLike, tests: list[str], k: str | None = None, timeout: float = TIMEOUT,
              python: str = sys.executable) -> Outcome:
    """Run ``tests`` in the scratch folder ``root`` (importing its own packages), niced, one thread."""
    root = Path(root)
    env = _env(root)
    with tempfile.TemporaryDirectory(prefix="repro-mutate-") as tmp:
        junit = Path(tmp) / "junit.xml"
        cmd = pytest_command(tests, k, junit, python)
        t0 = time.perf_counter()
        nice = shutil.which("nice")
        proc = subprocess.Popen(([nice, "-n", "10"] if nice else []) + cmd, cwd=root, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            out, _ = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # the run's own process group
            proc.communicate()
            return Outcome(False, TIMED_OUT, time.perf_counter() - t0, timed_out=True, returncode=-9)
        except BaseException:  # interrupted: the tests do not outlive the harness
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            raise
        seconds = time.perf_counter() - t0
        text = out.decode("utf-8", "replace")
        if proc.returncode == 0:
            return Outcome(True, None, seconds)
        if proc.returncode in (3, 4, 5):  # internal error, usage error, nothing collected: not a verdict
            last = next((line for line in reversed(text.strip().splitlines()) if line.strip()), "")
            raise ReproInputError(f"pytest could not run {' '.join(tests)} (exit {proc.returncode}): {last.strip()}")
        first = _first_failure(junit) or next((line.split()[1] for line in text.splitlines()
                                               if line.startswith(("FAILED ", "ERROR ")) and len(line.split()) > 1),
                                              f"(pytest exit {proc.returncode})")
        return Outcome(False, first, seconds, returncode=proc.returncode)


def baseline(root: str | os.PathLike, mutants: list[Mutant], timeout: float, python: str = sys.executable,
             log: Callable[[str], None] | None = None) -> float:
    """Run every selected mutant's tests once, unmutated (one run per distinct ``k``); raise unless they pass."""
    groups: dict[str | None, list[str]] = {}
    for m in mutants:
        tests = groups.setdefault(m.k, [])
        tests += [t for t in tests_of(m, root) if t not in tests]
    total = 0.0
    for k, tests in groups.items():
        if log:
            log(f"baseline: {len(tests)} test target(s){f' with -k {k!r}' if k else ''}")
        out = run_tests(root, tests, k, timeout * max(1, len(tests)), python)
        total += out.seconds
        if not out.passed:
            raise ReproInputError(f"the unmutated copy fails its tests (first: {out.first_failure}); "
                                  "fix the suite before measuring mutants")
    return total


def run_mutant(mutant: Mutant, root: str | os.PathLike, timeout: float = TIMEOUT,
               python: str = sys.executable, caches: str | os.PathLike | None = None) -> Result:
    """Apply ``mutant`` to the scratch folder ``root``, run its tests with -x, restore the file
    (``caches``: the baseline's compiled caches, restored first less those the mutant affects)."""
    tests = tests_of(mutant, root)
    if caches is not None:
        reset_caches(root, caches, mutant)
    with applied(mutant, root):
        out = run_tests(root, tests, mutant.k, timeout, python)
    return Result(mutant, not out.passed, out.first_failure, out.seconds, tests)


def kill_rate(results: list[Result]) -> tuple[int, int]:
    """(killed, total)."""
    return sum(r.killed for r in results), len(results)


# --- the whole run ---------------------------------------------------------------------------------

def run(checkout: str | os.PathLike, mutants: list[Mutant], timeout: float = TIMEOUT, python: str = sys.executable,
        scratch: str | os.PathLike | None = None, progress: bool | None = None,
        log: Callable[[str], None] | None = None, revision: str | None = None,
        extra: Iterable[str] = ()) -> tuple[list[Result], dict[str, float]]:
    """Copy the checkout (its working tree, or the commit ``revision`` plus the ``extra`` files),
    pass the baseline, run every mutant; (results, wall times)."""
    from tqdm import tqdm

    wall: dict[str, float] = {}
    t0 = time.perf_counter()
    own = scratch is None
    folder = Path(tempfile.mkdtemp(prefix="repro-mutants-")) if own else Path(scratch)  # type: ignore[arg-type]
    caches = Path(tempfile.mkdtemp(prefix="repro-mutant-caches-"))
    try:
        scratch_copy(checkout, folder, revision, extra)
        check_applicable(mutants, folder)
        own_packages(folder, python)
        wall["baseline"] = baseline(folder, mutants, timeout, python, log)
        snapshot_caches(folder, caches)
        results = []
        show = sys.stderr.isatty() if progress is None else progress
        with tqdm(mutants, desc="mutants", unit="mutant", disable=not show) as bar:
            for m in bar:
                bar.set_postfix_str(m.id)
                r = run_mutant(m, folder, timeout, python, caches)
                results.append(r)
                if log:
                    log(f"{m.id}: {'killed by ' + str(r.first_failing_test) if r.killed else 'SURVIVED'} "
                        f"({r.seconds:.1f} s)")
        wall["mutants"] = sum(r.seconds for r in results)
    finally:
        shutil.rmtree(caches, ignore_errors=True)
        if own:
            shutil.rmtree(folder, ignore_errors=True)
    wall["total"] = time.perf_counter() - t0
    return results, wall


def frame(results: list[Result]):
    """The kill matrix as a pandas DataFrame (:data:`COLUMNS`)."""
    import pandas as pd

    return pd.DataFrame([r.row() for r in results], columns=list(COLUMNS))


def write_matrix(results: list[Result], csv_path: str | os.PathLike, json_path: str | os.PathLike | None,
                 config: dict[str, Any], wall: dict[str, float]) -> list[Path]:
    """Write the kill matrix as CSV (and JSON), each with its provenance sidecar."""
    from . import provenance

    killed, total = kill_rate(results)
    record = provenance.collect(config=config, extra={"killed": killed, "total": total, "wall": wall})
    out = [provenance.write_csv(csv_path, frame(results), record=record)]
    if json_path is not None:
        doc = {"killed": killed, "total": total, "timeout": config.get("timeout"), "wall": wall,
               "mutants": [{**r.row(), "find": r.mutant.find, "replace": r.mutant.replace, "tests": r.tests,
                            "k": r.mutant.k} for r in results]}
        text = json.dumps(doc, indent=1) + "\n"
        out.append(provenance.write_file(json_path, lambda p: p.write_text(text, encoding="utf-8"), record))
    return out


def read_matrix(path: str | os.PathLike, mutants: list[Mutant]) -> list[Result]:
    """The results of a kill matrix written by :func:`write_matrix` (verified against its sidecar),
    for the mutants of the current list (rows of mutants no longer listed are dropped)."""
    from . import provenance

    frame = provenance.read_csv(path, keep_default_na=False, dtype=str)
    by_id = {m.id: m for m in mutants}
    return [Result(by_id[r["id"]], r["killed"] == "yes", r["first_failing_test"] or None, float(r["seconds"]),
                   r["tests"].split()) for r in frame.to_dict("records") if r["id"] in by_id]


def merge(mutants: list[Mutant], old: list[Result], new: list[Result]) -> list[Result]:
    """The rows of ``old`` with those of ``new`` replacing them, in the order of the list."""
    rows = {r.mutant.id: r for r in old} | {r.mutant.id: r for r in new}
    return [rows[m.id] for m in mutants if m.id in rows]


__all__ = ["Mutant", "Result", "Outcome", "COLUMNS", "MUTANTS_FILE", "TIMEOUT", "parse_mutants", "load_mutants",
           "select", "mutated_text", "check_applicable", "applied", "checkout_files", "scratch_copy",
           "derived_tests", "dependents", "snapshot_caches", "reset_caches", "test_files", "tests_of",
           "resolve_revision", "run_tests", "baseline", "run_mutant", "run", "kill_rate", "frame", "write_matrix",
           "read_matrix", "merge", "module_name", "own_packages"]
