"""Per-page invalidation of the executed notebooks (the jupyter-cache of the build folder).

jupyter-cache reuses a page's outputs while the page's code cells are unchanged; it does not see
what the cells read or which code they ran.  ``repro book`` keeps, for every cache record, the
*stamp* of the execution that made it (:mod:`repro.book.recorder` writes it from inside the
kernel), in ``<build>/.repro-pages/stamps.json``, and:

* before a build, :func:`invalidate` removes each record whose stamp no longer holds: a file the
  page read or a folder it listed changed, the code it ran changed, the versions of Python or of
  the distributions it loaded changed, or it was executed with other data or links
  (:data:`~repro.book.recorder.ENVIRONMENT`).  A record without a valid stamp is removed too.
  The pages left without a record are listed in ``reread.json``, which the Sphinx extension
  ``book/_ext/page_stamps.py`` hands to Sphinx as outdated, so they are read and executed again;
* after the build, :func:`adopt` makes the pending stamp of each page executed into the stamp
  of its new record.

**The code a page ran.**  A module's stamp holds the hash of its source and the hash of its
*used code*: its syntax tree (docstrings kept, positions not) in which the body of each plain
top-level function that did not run is left out.  A plain function has no decorator, one
definition, and is not named by the module's top-level code (a decorated or registered function
can act without running as Python, e.g. compiled by numba).  So an edit of one figure function
drops only the pages that drew that figure; an edit of a module's top-level code, of a class, or
of a function that ran drops every page that loaded the module.  A page that started a process
running Python (``opaque``) has all the code of ``repro`` and ``theorems`` in its stamp.
"""

from __future__ import annotations

import ast
import json
import platform
import shutil
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

from ..errors import ReproInputError
from ..io import sha256_bytes, sha256_file, write_json_atomic, write_text_atomic
from . import reading
from .layout import Log, say
from .recorder import PAGES_ENV, listing_digest

#: the IPython startup file that starts the recording in every kernel of the build
STARTUP = """\
# written by repro book (repro.book.pages): record what this page reads and runs
def _repro_book_record():
    import cProfile

    profiler = cProfile.Profile(builtins=False, subcalls=False)  # which code runs, not who calls whom
    profiler.enable()  # before any import, so that the code run by imports is seen too
    from repro.book.recorder import start

    start(profiler)


_repro_book_record()
del _repro_book_record
"""
#: packages whose code an opaque page's stamp covers
PACKAGES = ("repro", "theorems")

Function = ast.FunctionDef | ast.AsyncFunctionDef


@dataclass(frozen=True)
class PageStore:
    """Where the stamps of one build folder live."""

    build: Path

    @property
    def folder(self) -> Path:
        return self.build / ".repro-pages"

    @property
    def stamps(self) -> Path:
        return self.folder / "stamps.json"

    @property
    def pending(self) -> Path:
        return self.folder / "pending"

    @property
    def reread(self) -> Path:
        return self.folder / "reread.json"

    @property
    def ipython(self) -> Path:
        return self.folder / "ipython"

    @property
    def cache(self) -> Path:
        return self.build / ".jupyter_cache"

    def kernel_env(self) -> dict[str, str]:
        """The environment of the build that makes every kernel record its page (a fresh IPython
        folder holding only the startup file, so no user configuration enters the pages either)."""
        startup = self.ipython / "profile_default" / "startup" / "00-repro-book.py"
        startup.parent.mkdir(parents=True, exist_ok=True)
        if not startup.is_file() or startup.read_text() != STARTUP:
            write_text_atomic(startup, STARTUP)
        return {"IPYTHONDIR": str(self.ipython), PAGES_ENV: str(self.folder)}


# --- the code a page ran -----------------------------------------------------------------------------

def _top_level(tree: ast.Module) -> list[ast.AST]:
    """The code a module runs when imported: its statements, but only the decorators, defaults
    and annotations of its functions (class bodies run, and are kept whole)."""
    parts: list[ast.AST] = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            parts += [*node.decorator_list, node.args, *([node.returns] if node.returns is not None else [])]
        else:
            parts.append(node)
    return parts


def plain_functions(tree: ast.Module) -> dict[str, Function]:
    """The module's plain top-level functions (see the module docstring), by name."""
    top = _top_level(tree)
    bound = Counter(n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)))
    named: set[str] = set()
    for part in top:
        for n in ast.walk(part):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                bound[n.id] += 1
            elif isinstance(n, ast.Name):
                named.add(n.id)
            elif isinstance(n, (ast.Import, ast.ImportFrom)):
                bound.update((a.asname or a.name).partition(".")[0] for a in n.names)
    return {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and not n.decorator_list and bound[n.name] == 1 and n.name not in named}


def not_run(source: bytes, ran: Iterable[int]) -> list[str]:
    """The plain top-level functions of ``source`` none of whose code ran (``ran``: the first lines
    of the code objects that ran)."""
    lines = sorted(set(ran))
    out = []
    for name, fn in plain_functions(ast.parse(source)).items():
        end = fn.end_lineno or fn.lineno
        if not any(fn.lineno <= ln <= end for ln in lines):
            out.append(name)
    return sorted(out)


def used_code(source: bytes, leave_out: Iterable[str]) -> str:
    """Hash of the syntax tree of ``source`` without the bodies of the plain functions ``leave_out``
    (docstrings are kept: a page may show one)."""
    tree = ast.parse(source)
    plain = plain_functions(tree)
    for name in leave_out:
        fn = plain.get(name)
        if fn is None:
            continue  # no longer a plain function: its code counts (and differs from the stamp's)
        doc = fn.body[:1] if ast.get_docstring(fn) is not None else []
        fn.body = [*doc, ast.Pass()]
    return sha256_bytes(ast.dump(tree, include_attributes=False).encode())


def _module_entry(path: str, sha: str | None, ran: Iterable[int] | None) -> dict[str, Any]:
    """A module's entry in a stamp, from the source the kernel saw (``sha``): the plain functions
    that did not run are left out (none if ``ran`` is None).  None digests if the source has
    changed since (the page is then executed again)."""
    try:
        source: bytes | None = Path(path).read_bytes()
    except OSError:
        source = None
    if source is None or sha is None or sha256_bytes(source) != sha:
        return {"sha256": None, "leave_out": [], "code": None}
    leave = [] if ran is None else not_run(source, ran)
    return {"sha256": sha, "leave_out": leave, "code": used_code(source, leave)}


def all_code(root: Path) -> dict[str, dict[str, Any]]:
    """Entries of every module of :data:`PACKAGES`, nothing left out."""
    return {str(p): _module_entry(str(p), sha256_file(p), None) for pkg in PACKAGES
            for p in sorted((root / pkg).rglob("*.py")) if "__pycache__" not in p.parts}


def finish(pending: dict[str, Any], hashkey: str, root: Path) -> dict[str, Any]:
    """The stamp of a cache record from the pending stamp its execution wrote."""
    if pending.get("opaque"):
        modules = all_code(root)
    else:
        modules = {p: _module_entry(p, m.get("sha256"), m.get("ran", ())) for p, m in pending["modules"].items()}
    return {"page": pending["page"], "hashkey": hashkey, "env": pending["env"], "python": pending["python"],
            "dists": pending["dists"], "files": pending["files"], "dirs": pending["dirs"], "modules": modules,
            "opaque": pending.get("opaque")}


# --- does a stamp hold ----------------------------------------------------------------------------------

class _Now:
    """What is there now (each file hashed once per build)."""

    def __init__(self) -> None:
        self.shas: dict[str, str | None] = {}
        self.versions: dict[str, str | None] = {}

    def sha(self, path: str) -> str | None:
        if path not in self.shas:
            try:
                self.shas[path] = sha256_file(path)
            except OSError:
                self.shas[path] = None
        return self.shas[path]

    def version(self, dist: str) -> str | None:
        from importlib import metadata

        if dist not in self.versions:
            try:
                self.versions[dist] = metadata.version(dist)
            except metadata.PackageNotFoundError:
                self.versions[dist] = None
        return self.versions[dist]


def why_stale(stamp: dict[str, Any], env: dict[str, str | None], now: _Now | None = None) -> str | None:
    """Why a page's stamp no longer holds (one line), or None if it does."""
    now = now or _Now()
    if stamp.get("env") != env:
        return "it was executed with other data or links"
    if stamp.get("python") != platform.python_version():
        return "the Python version changed"
    for dist, version in stamp.get("dists", {}).items():
        if now.version(dist) != version:
            return f"{dist} {version} is now {now.version(dist)}"
    for path, sha in stamp.get("files", {}).items():
        if now.sha(path) != sha:
            return f"{path} changed"
    for path, digest in stamp.get("dirs", {}).items():
        if listing_digest(path) != digest:
            return f"the files in {path} changed"
    for path, m in stamp.get("modules", {}).items():
        if m.get("code") is None:
            return f"{path} changed while the page was executed"
        if now.sha(path) == m.get("sha256"):
            continue
        try:
            code = used_code(Path(path).read_bytes(), m.get("leave_out", ()))
        except (OSError, SyntaxError, ValueError):
            code = None
        if code != m["code"]:
            return f"the code it ran in {path} changed"
    return None


# --- before and after the build --------------------------------------------------------------------

def _read_stamps(store: PageStore) -> dict[str, Any]:
    try:
        data = json.loads(store.stamps.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _page(uri: str, book: Path) -> str:
    """The page (docname) of a cache record's notebook path (relative paths are the build's, from the root)."""
    p = Path(uri) if Path(uri).is_absolute() else book.parent / uri
    p = p.resolve()
    try:
        return p.relative_to(book.resolve()).with_suffix("").as_posix()
    except ValueError:
        return p.with_suffix("").as_posix()


def _records(store: PageStore) -> list[Any]:
    from jupyter_cache import get_cache

    if not store.cache.is_dir():
        return []
    return list(get_cache(str(store.cache)).list_cache_records())


def create_cache(store: PageStore) -> None:
    """The build's jupyter-cache, with its database, made now if it is not there."""
    from jupyter_cache import get_cache

    get_cache(str(store.cache)).list_cache_records()


def record_keys(store: PageStore) -> set[tuple[int, str]]:
    """(pk, hashkey) of every cache record now."""
    return {(r.pk, r.hashkey) for r in _records(store)}


@dataclass(frozen=True)
class Invalidation:
    """What :func:`invalidate` decided: the pages kept and the pages to execute, with the reason."""

    kept: tuple[str, ...]
    stale: dict[str, str]


def invalidate(store: PageStore, book: Path, pages: Iterable[str], env: dict[str, str | None],
               log: Log = None) -> Invalidation:
    """Remove the cache record of every page whose stamp does not hold; list the pages to read again."""
    from jupyter_cache import get_cache

    pages = list(pages)
    stamps = _read_stamps(store)
    kept: dict[str, Any] = {}
    stale: dict[str, str] = {}
    now = _Now()
    records = _records(store)
    cache = get_cache(str(store.cache)) if records else None
    for rec in records:
        page = _page(rec.uri, book)
        stamp = stamps.get(str(rec.pk))
        why = "no stamp of its execution" if not isinstance(stamp, dict) or stamp.get("hashkey") != rec.hashkey \
            else why_stale(stamp, env, now)
        if why is None:
            kept[str(rec.pk)] = stamp
            continue
        stale.setdefault(page, why)
        try:
            assert cache is not None
            cache.remove_cache(rec.pk)
        except KeyError:  # a damaged cache: start it again
            shutil.rmtree(store.cache, ignore_errors=True)
            kept.clear()
            stale.update({p: "the execution cache was damaged" for p in pages if p not in stale})
            break
    valid = {s["page"] for s in kept.values()}
    for p in pages:
        if p not in valid and p not in stale:
            stale[p] = "not executed yet"
    shutil.rmtree(store.pending, ignore_errors=True)
    store.folder.mkdir(parents=True, exist_ok=True)
    write_json_atomic(store.stamps, kept)
    write_json_atomic(store.reread, sorted(stale))
    kept_pages = tuple(sorted(valid - set(stale)))
    say(f"pages: {len(kept_pages)} reused, {len(stale)} to execute" +
        "".join(f"\n  {p}: {why}" for p, why in sorted(stale.items()) if why != "not executed yet"), log)
    return Invalidation(kept_pages, stale)


def adopt(store: PageStore, book: Path, before: set[tuple[int, str]], root: Path, log: Log = None) -> list[str]:
    """Stamp the cache records made by this build with their pending stamps; the pages executed."""
    stamps = _read_stamps(store)
    executed = []
    seconds: dict[str, float] = {}
    for rec in _records(store):
        if (rec.pk, rec.hashkey) in before:
            continue
        page = _page(rec.uri, book)
        executed.append(page)
        if isinstance(rec.data, dict) and isinstance(rec.data.get("execution_seconds"), (int, float)):
            seconds[page] = float(rec.data["execution_seconds"])
        try:
            pending = json.loads((store.pending / f"{page.replace('/', '__')}.json").read_text())
        except (OSError, ValueError):
            pending = {"error": "the kernel wrote no stamp"}
        if "error" in pending or pending.get("page") != page:
            say(f"  {page} was executed without a stamp ({pending.get('error', 'another page')}); "
                "it will be executed again next time", log)
            continue
        stamps[str(rec.pk)] = finish(pending, rec.hashkey, root)
    live = {str(r.pk) for r in _records(store)}
    write_json_atomic(store.stamps, {k: v for k, v in stamps.items() if k in live})
    shutil.rmtree(store.pending, ignore_errors=True)
    reading.record_seconds(store.folder, seconds)
    return sorted(executed)


def toc_pages(book: Path) -> list[str]:
    """The pages of the table of contents (every one a notebook)."""
    import yaml

    try:
        toc = yaml.safe_load((book / "_toc.yml").read_text())
        return [toc["root"], *(c["file"] for part in toc.get("parts", []) for c in part["chapters"])]
    except (OSError, KeyError, TypeError, yaml.YAMLError) as exc:
        raise ReproInputError(f"cannot read the table of contents {book / '_toc.yml'} ({exc})") from None
