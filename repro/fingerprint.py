"""Code fingerprints: the hash of the package's modules that a computation can reach.

A cached result is reused only while the code that made it is unchanged.  Hashing the whole
package would redo every run after any edit (a figure's colour, a docstring of the book); so a
fingerprint covers the *import closure* of the module that does the work: every module of
``repro`` it imports, at module level or inside a function, transitively, read from the
sources (:mod:`ast`), not from what happens to be imported in this process.  What is hashed is
each module's syntax tree without its docstrings, so an edit of a comment or a docstring keeps
the cache, and any change of the code does not.
"""

from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Iterator

PACKAGE = "repro"


@lru_cache(maxsize=1)
def _sources() -> dict[str, Path]:
    """Every module of the package: dotted name -> file."""
    root = Path(str(resources.files(PACKAGE)))
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = list(p.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([PACKAGE, *parts])] = p
    return out


def _statements(body: list) -> Iterator[ast.stmt]:
    """The statements of a statement list and of every statement list nested in it (imports,
    classes and functions are statements, so no expression needs to be visited)."""
    for node in body:
        yield node
        for field in ("body", "orelse", "finalbody", "handlers", "cases"):
            sub = getattr(node, field, None)
            if isinstance(sub, list):
                yield from _statements(sub)


def _is_docstring(node: ast.stmt) -> bool:
    return isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)


def code_tree(path: Path) -> ast.Module:
    """The module's syntax tree without its docstrings (comments are not in the tree either), parsed
    once per version of the file (its modification time and size name the version).  Shared: read it,
    do not change it."""
    st = path.stat()
    return _code_tree(path, st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=None)
def _code_tree(path: Path, mtime_ns: int, size: int) -> ast.Module:
    tree = ast.parse(path.read_bytes())
    for node in [tree, *_statements(tree.body)]:
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body \
                and _is_docstring(node.body[0]):
            node.body = node.body[1:] or [ast.Pass()]
    return tree


def imported(path: Path, name: str) -> frozenset[str]:
    """What the module ``name`` (source ``path``) imports anywhere in its source, as absolute dotted
    names: each imported module, and ``module.attr`` for ``from module import attr`` (attr may be a
    submodule)."""
    here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found: set[str] = set()
    for node in _statements(code_tree(path).body):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = here[: len(here) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else [])) if node.level else (node.module or "")
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    return frozenset(found)


def with_parents(dotted: str) -> list[str]:
    """``a.b.c`` and its parent packages ``a.b`` and ``a`` (importing a module loads its parents)."""
    parts = dotted.split(".")
    return [".".join(parts[:i]) for i in range(len(parts), 0, -1)]


def _imports(name: str, path: Path) -> set[str]:
    """Modules of the package that ``name`` imports anywhere in its source (absolute or relative)."""
    mods = _sources()
    found = {c for t in imported(path, name) for c in with_parents(t) if c in mods}
    found.discard(name)
    return found


@lru_cache(maxsize=None)
def closure(module: str) -> tuple[str, ...]:
    """``module`` and every package module it can import, sorted."""
    mods = _sources()
    if module not in mods:
        raise KeyError(f"{module} is not a module of {PACKAGE}")
    seen, todo = {module}, [module]
    while todo:
        m = todo.pop()
        for dep in _imports(m, mods[m]):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return tuple(sorted(seen))


def code_text(path: Path) -> str:
    """The module's syntax tree without docstrings (:func:`code_tree`), as text."""
    st = path.stat()
    return _code_text(path, st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=None)
def _code_text(path: Path, mtime_ns: int, size: int) -> str:
    return ast.dump(_code_tree(path, mtime_ns, size), include_attributes=False)


@lru_cache(maxsize=None)
def fingerprint(*modules: str) -> str:
    """SHA-256 (16 hex digits) of the code (:func:`code_text`) of the import closure of ``modules``."""
    mods = _sources()
    h = hashlib.sha256()
    for m in sorted({x for mod in modules for x in closure(mod)}):
        h.update(m.encode() + b"\0" + code_text(mods[m]).encode() + b"\0")
    return h.hexdigest()[:16]
