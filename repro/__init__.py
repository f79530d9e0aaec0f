"""Reference reproducibility package for Elamvazhuthi and Berman, "Density Stabilization
Strategies for Nonholonomic Agents on Compact Manifolds".

Subpackages: ``spaces`` (fields, flows, measure, brackets), ``grid`` (weighted graphs and the
structure-preserving operator A_a^b), ``feedback`` (the laws of Section III); the theorem
checks live in the top-level ``theorems`` package.
"""

from ._version import __version__

__all__ = ["__version__"]
