"""Reference reproducibility package for Elamvazhuthi and Berman, "Density Stabilization
Strategies for Nonholonomic Agents on Compact Manifolds".

Subpackages: ``spaces`` (fields, flows, measure, brackets), ``grid`` (weighted graphs and the
structure-preserving operator A_a^b), ``feedback`` (the laws of Section III), ``particles`` (the
SDE and the switching diffusion); the theorem checks live in the top-level ``theorems`` package.

The public API (``repro.api``: spaces, targets, feedback laws, the grid and particle solvers and
their comparison on the same cells) is importable from here, ``from repro import get_space,
FunctionTarget, compare_solvers``; each name is loaded on first use, so ``import repro`` imports
neither numba nor scipy.
"""

from ._version import __version__
from .api import __all__ as _API

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    """A name of the public API (``repro.api``), imported from its module on first use."""
    if name in _API:
        from . import api

        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
