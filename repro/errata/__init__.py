"""Errata of the paper, each with executable evidence.

Each entry is registered with :func:`erratum` on a function that *computes* the evidence and
returns a dict (numbers, expressions as strings).  The book's errata chapter runs them.
Modules of this package (one per area) are imported by :func:`load_all`.
"""

from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Erratum:
    id: str
    location: str  # e.g. "l.243, eq. (Mainsysan)"
    title: str
    claim: str  # what the paper says
    finding: str  # what is true, in words
    evidence: Callable[[], dict[str, Any]]
    status: str = "erratum"  # "erratum" or "fine" (a place examined and found correct)


ERRATA: dict[str, Erratum] = {}


def erratum(id: str, *, location: str, title: str, claim: str, finding: str, status: str = "erratum"):
    def deco(fn: Callable[[], dict[str, Any]]):
        if id in ERRATA:
            raise ValueError(f"erratum {id} registered twice")
        ERRATA[id] = Erratum(id, location, title, " ".join(claim.split()), " ".join(finding.split()), fn, status)
        return fn

    return deco


def load_all() -> dict[str, Erratum]:
    import repro.errata as pkg

    for m in pkgutil.iter_modules(pkg.__path__):
        importlib.import_module(f"repro.errata.{m.name}")
    return ERRATA
