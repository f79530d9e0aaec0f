"""Where this package runs from: a source checkout (or an unpacked sdist), or an installed wheel.

Files the commands read at run time are package data, found with :mod:`importlib.resources`
(the pinned matplotlibrc of :mod:`repro.plotting`).  A few commands work on the repository
itself rather than on the package: ``repro book`` builds the book from ``book/``, and
``repro reproduce --refresh-data`` rewrites the reference tables in ``data/``.  They call
:func:`require_checkout` before any work, so that an installed package refuses them at once,
in one line.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from .errors import ReproInputError

#: the distribution name that a checkout's pyproject.toml declares
PROJECT = "repro-density-stabilization"
#: what a checkout holds beside the packages (the sdist holds the same)
MARKERS = ("pyproject.toml", "data", "book/_config.yml", "tests")


def source_checkout() -> Path | None:
    """The root of the source tree this package is imported from, or None for an installed package.

    A root is the folder above ``repro/`` when it holds :data:`MARKERS` and a pyproject.toml that
    names this project (so a wheel installed into a venv inside some other repository is not
    taken for a checkout).
    """
    pkg = resources.files("repro")
    if not isinstance(pkg, Path):  # imported from a zip: never a checkout
        return None
    root = pkg.resolve().parent
    if not all((root / m).exists() for m in MARKERS):
        return None
    try:
        name = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))["project"]["name"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return root if name == PROJECT else None


def require_checkout(what: str) -> Path:
    """The checkout's root, or a one-line :class:`ReproInputError` saying that ``what`` needs one."""
    root = source_checkout()
    if root is None:
        raise ReproInputError(f"{what} needs a source checkout of the repository (or an unpacked sdist), "
                              "not an installed package: run it from there after 'pip install -e .'")
    return root


__all__ = ["source_checkout", "require_checkout", "PROJECT", "MARKERS"]
