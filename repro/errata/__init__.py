"""Errata of the paper, each with executable evidence.

Each entry is registered with :func:`erratum` on a function that *computes* the evidence and
returns a dict (numbers, expressions as strings).  The book's errata chapter runs them.
Modules of this package (one per area) are imported by :func:`load_all`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..registry import Registry


@dataclass(frozen=True)
class Erratum:
    id: str
    location: str  # e.g. "l.243, eq. (Mainsysan)"
    title: str
    claim: str  # what the paper says
    finding: str  # what is true, in words
    evidence: Callable[[], dict[str, Any]]
    status: str = "erratum"  # "erratum" or "fine" (a place examined and found correct)


ERRATA: Registry[Erratum] = Registry("erratum")


def erratum(id: str, *, location: str, title: str, claim: str, finding: str, status: str = "erratum"):
    """Register the evidence function below as the erratum ``id``."""

    def make(fn: Callable[[], dict[str, Any]]) -> Erratum:
        return Erratum(id, location, title, " ".join(claim.split()), " ".join(finding.split()), fn, status)

    return ERRATA.entry(id, make)


def load_all() -> dict[str, Erratum]:
    """Every erratum (the modules of this package are imported once)."""
    return ERRATA.load("repro.errata")
