"""What a page reads and runs, recorded inside the kernel that executes it.

``repro book`` starts the recording from an IPython startup file (:mod:`repro.book.pages`);
the Sphinx extension ``book/_ext/page_stamps.py`` names the page in :data:`PAGE_ENV`.  After
each cell the page's *pending stamp* is written to ``$REPRO_BOOK_PAGES/pending/<page>.json``:

* ``files``: each file under the repository or the data folder that the page opened for reading
  (an ``open`` audit event not raised by the import system), with its SHA-256; ``dirs``: each
  folder of those that it listed (``os.listdir``, ``os.scandir``: a registry found by walking a
  package), with the hash of the sorted names;
* ``modules``: each module loaded from the repository, with the SHA-256 of its source and the
  first lines of its code objects that ran (a C profiler runs from the kernel's start; other
  threads are followed by a profile function);
* ``python``, ``dists``: the Python version and the versions of the distributions whose modules
  were loaded; ``env``: the environment variables the chapters read;
* ``opaque``: set when the page started a process that may run Python (which no profiler here
  follows); its stamp then covers all the repository's code.

Caches of code (``__pycache__``), the build folder and the virtual environment are not inputs,
nor what the import system and the finder of distributions read to load code.
"""

from __future__ import annotations

import os
import platform
import sys
import threading
from pathlib import Path
from types import CodeType
from typing import Any

from ..io import sha256_bytes, sha256_file, write_json_atomic
from .layout import DATA_ENV, REPO_HREF_ENV

#: environment variable naming the page being executed (set by the Sphinx extension)
PAGE_ENV = "REPRO_BOOK_PAGE"
#: environment variable naming the folder of the page stamps (set by ``repro book``)
PAGES_ENV = "REPRO_BOOK_PAGES"
#: the environment variables a chapter's output depends on
ENVIRONMENT = (DATA_ENV, REPO_HREF_ENV)
#: programs a page may start without its stamp covering all the code (they run no Python)
NOT_PYTHON = ("git",)
_EVENTS = frozenset({"open", "os.listdir", "os.scandir", "subprocess.Popen", "os.fork", "os.forkpty",
                     "os.posix_spawn", "os.spawn", "os.system", "os.exec"})
#: profiled functions that start a process running Python (multiprocessing raises no audit event)
_STARTS_PYTHON = (("multiprocessing/util.py", "spawnv_passfds"), ("multiprocessing/popen_fork.py", "_launch"))
#: the finder of distributions, which lists the folders of sys.path (the distributions are recorded by version)
_METADATA = os.path.join("importlib", "metadata", "__init__.py")


def listing_digest(folder: str | os.PathLike) -> str | None:
    """Hash of a folder's sorted entry names (None if it cannot be listed)."""
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return None
    return sha256_bytes("\0".join(names).encode("utf-8", "surrogateescape"))


class Recorder:
    """The recording of one page in one kernel (see the module docstring)."""

    def __init__(self, profiler: Any, root: Path, page: str, pages: Path) -> None:
        self.profiler, self.page, self.pages = profiler, page, pages
        self.root = str(root.resolve())
        data = os.environ.get(DATA_ENV)
        self.roots = tuple({self.root, *([str(Path(data).resolve())] if data else [])})
        self.excluded = tuple({str(Path(p).resolve()) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
                              | {str(pages.resolve().parent)})
        self.reads: set[str] = set()
        self.listed: set[str] = set()
        self.threaded: set[tuple[str, int]] = set()
        self.opaque: str | None = None
        self.paused = False  # while the recorder itself reads (to hash what the page read)
        self._hashes: dict[str, tuple[tuple[int, int], str]] = {}

    # --- what is an input ---

    def tracked(self, path: str) -> bool:
        """Whether ``path`` (absolute) is a file of the repository or the data, not a cache or the build."""
        inside = any(path == r or path.startswith(r + os.sep) for r in self.roots)
        return inside and not any(path == e or path.startswith(e + os.sep) for e in self.excluded) \
            and "__pycache__" not in Path(path).parts

    def audit(self, event: str, args: tuple) -> None:
        if event not in _EVENTS or self.paused:
            return
        if event == "open":
            path, mode, flags = args
            writes = any(c in mode for c in "wax+") if isinstance(mode, str) else \
                bool(flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT)) if isinstance(flags, int) else False
            if not (isinstance(path, int) or path is None or writes):
                self._note(path, self.reads)
        elif event in ("os.listdir", "os.scandir"):
            if not isinstance(args[0], int):
                self._note("." if args[0] is None else args[0], self.listed)
        elif event in ("subprocess.Popen", "os.posix_spawn"):
            program = args[0] or (args[1][0] if args[1] else "")
            if os.path.basename(os.fsdecode(program)) not in NOT_PYTHON:
                self.opaque = f"it started {os.fsdecode(program)}"
        else:
            self.opaque = f"it started a process ({event})"

    def _note(self, path: Any, into: set[str]) -> None:
        try:
            caller = sys._getframe(2).f_code.co_filename
            if caller.startswith("<frozen importlib") or caller.endswith(_METADATA):
                return  # the import system reads code and lists folders: code is recorded as modules
            full = os.path.abspath(os.fsdecode(path))
        except (TypeError, ValueError):  # no caller in Python, or not a path
            return
        if self.tracked(full):
            into.add(full)

    def thread_profile(self, frame: Any, event: str, arg: Any) -> None:
        """The profile function of threads started by the page: records the code of the repository that runs."""
        if event == "call" and frame.f_code.co_filename.startswith(self.root):
            self.threaded.add((frame.f_code.co_filename, frame.f_code.co_firstlineno))

    # --- the stamp ---

    def _sha(self, path: str) -> str | None:
        try:
            st = os.stat(path)
        except OSError:
            return None
        sig = (st.st_mtime_ns, st.st_size)
        known = self._hashes.get(path)
        if known is None or known[0] != sig:
            known = (sig, sha256_file(path))
            self._hashes[path] = known
        return known[1]

    def ran(self) -> dict[str, set[int]]:
        """First lines of the code objects that ran, by file (and whether a Python process was started)."""
        out: dict[str, set[int]] = {}
        for entry in self.profiler.getstats():
            code = entry.code
            if not isinstance(code, CodeType):
                continue
            name = code.co_filename
            if name.startswith(self.root):
                out.setdefault(name, set()).add(code.co_firstlineno)
            elif any(name.endswith(f) and code.co_name == n for f, n in _STARTS_PYTHON):
                self.opaque = "it started a process (multiprocessing)"
        for name, line in list(self.threaded):
            out.setdefault(name, set()).add(line)
        return out

    def stamp(self) -> dict[str, Any]:
        from importlib import metadata

        ran = self.ran()
        modules: dict[str, Any] = {}
        tops: set[str] = set()
        for name, mod in list(sys.modules.items()):
            f = getattr(mod, "__file__", None)
            if not isinstance(f, str):
                continue
            f = os.path.abspath(f)
            if f.endswith(".py") and self.tracked(f):
                modules[f] = {"module": name, "sha256": self._sha(f), "ran": sorted(ran.get(f, ()))}
            else:
                tops.add(name.partition(".")[0])
        dists = _distributions()
        versions = {}
        for top in sorted(tops):
            for dist in dists.get(top, ()):
                try:
                    versions[dist] = metadata.version(dist)
                except metadata.PackageNotFoundError:
                    continue
        return {"page": self.page, "env": {k: os.environ.get(k) for k in ENVIRONMENT},
                "python": platform.python_version(), "dists": dict(sorted(versions.items())),
                "files": {p: self._sha(p) for p in sorted(self.reads) if os.path.isfile(p)},
                "dirs": {p: listing_digest(p) for p in sorted(self.listed) if os.path.isdir(p)},
                "modules": dict(sorted(modules.items())), "opaque": self.opaque}

    def write(self, *_: Any) -> None:
        """Write the pending stamp (after every cell: the last one written is the page's)."""
        path = self.pages / "pending" / f"{self.page.replace('/', '__')}.json"
        self.paused = True
        try:
            data = self.stamp()
        except Exception as exc:  # noqa: BLE001  (no stamp: the page is executed again next time)
            data = {"page": self.page, "error": f"{type(exc).__name__}: {exc}"}
        try:
            write_json_atomic(path, data)
        finally:
            self.paused = False


_DISTS: list[dict[str, list[str]]] = []


def _distributions() -> dict[str, list[str]]:
    if not _DISTS:
        from importlib import metadata

        _DISTS.append(metadata.packages_distributions())
    return _DISTS[0]


def start(profiler: Any) -> Recorder | None:
    """Record the page named in :data:`PAGE_ENV` (``profiler``: a running ``cProfile.Profile``)."""
    page, pages = os.environ.get(PAGE_ENV), os.environ.get(PAGES_ENV)
    from .layout import ROOT

    if not page or not pages or ROOT is None:
        profiler.disable()
        return None
    from IPython import get_ipython

    rec = Recorder(profiler, ROOT, page, Path(pages))
    sys.addaudithook(rec.audit)
    threading.setprofile(rec.thread_profile)
    get_ipython().events.register("post_run_cell", rec.write)
    return rec
