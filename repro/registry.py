"""One registry helper for every table of named entries (spaces, discretizations, particle
steppers, checks, tasks, benchmarks, errata).

A :class:`Registry` is a ``dict`` from names to entries with three additions: :meth:`add` (and
the decorator :meth:`entry`) refuses a second, different entry under a taken name; :meth:`lookup`
fails with the one-line error of ``repro.errors.require_choice``; and :meth:`load` imports the
modules of a package so that their decorators run.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Callable, Iterable, TypeVar

from .errors import require_choice

T = TypeVar("T")
F = TypeVar("F", bound=Callable)


class Registry(dict[str, T]):
    """Named entries of one ``kind`` (the word used in errors: "space", "check", "task" ...)."""

    def __init__(self, kind: str) -> None:
        super().__init__()
        self.kind = kind

    def add(self, name: str, entry: T, same: Callable[[T, T], bool] | None = None) -> T:
        """Register ``entry`` under ``name``; registering the same entry again is a no-op (a module
        imported twice), another entry under a taken name is an error.  ``same(old, new)`` says when
        two entries are the same (default: identity)."""
        if name in self:
            old = self[name]
            if not (old is entry or (same is not None and same(old, entry))):
                raise ValueError(f"{self.kind} {name!r} registered twice")
        self[name] = entry
        return entry

    def entry(self, name: str, make: Callable[[F], T] | None = None) -> Callable[[F], F]:
        """Decorator: register ``make(fn)`` (default ``fn`` itself) under ``name``; returns ``fn``."""

        def deco(fn: F) -> F:
            self.add(name, make(fn) if make is not None else fn)  # type: ignore[arg-type]
            return fn

        return deco

    def lookup(self, name: str) -> T:
        """The entry called ``name``; an unknown name is a one-line error listing the choices."""
        require_choice(self.kind, name, self)
        return self[name]

    def load(self, package: str, skip: Iterable[str] = ()) -> Registry[T]:
        """Import every module of ``package`` (except ``skip``) so that their registrations run."""
        pkg = importlib.import_module(package)
        skipped = set(skip)
        for m in pkgutil.iter_modules(pkg.__path__):
            if m.name not in skipped:
                importlib.import_module(f"{package}.{m.name}")
        return self


__all__ = ["Registry"]
