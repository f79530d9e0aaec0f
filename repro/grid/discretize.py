"""``discretize(space, resolution)``: the grid of a space, one signature for every space.

Each registered space has a :class:`Discretization` (keyed by ``Space.name``): a builder
``(space, resolution) -> WeightedGraph`` whose edges are exact flows of the fields (docs/architecture.md,
"Grids"), its degenerate twin (fields that do not bracket-generate: the negative control of
``chow``), and the resolutions the checks use.  ``resolution`` is one integer; the grid spacing
is h ~ 1/resolution.  Its meaning per space:

========== =================================================================================
euclidean  cells per side: n^3 cell-centred finite volumes, h = L/n (``euclidean_box_graph``)
heisenberg 1/h: the Brockett lattice (i h, j h, k h^2), four flow edges, clamped x3-faces
           (``heisenberg_lattice(box, 1/resolution)``)
sphere     theta-rows n of the polar grid about e1 (2n phi-columns, polar caps), h = pi/n
           (``sphere_grid``)
so3        beta-rows n (even) of the Euler-angle grid, 2n gamma-columns, 2n^2 alpha-nodes
           (M = n), h = pi/n (``so3_grid``)
========== =================================================================================

A new space registers its discretization with :func:`register_discretization` in its own grid
module ``repro/grid/<name>.py``; the modules of ``repro.grid`` are imported when a space's
discretization is not registered yet.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import scipy.sparse as sps

from ..registry import Registry
from ..spaces.base import Space
from ..spaces.boxes import EuclideanBox
from .builders import euclidean_box_graph, heisenberg_lattice
from .graph import WeightedGraph
from .manifold_builders import so3_grid, sphere_grid

Builder = Callable[[Any, int], WeightedGraph]


@dataclass(frozen=True)
class Discretization:
    """How one space is discretized (module docstring).

    Parameters
    ----------
    resolution : str
        What ``resolution`` counts, in words.
    build : callable
        ``(space, resolution) -> WeightedGraph``, every edge an exact flow of a field.
    degenerate : callable
        ``(space, resolution) -> WeightedGraph`` of fields that do not bracket-generate.
    check_resolution : int
        The resolution of the checks.
    refinements : tuple of int
        The checks' refinement ladder, ascending.
    spectral_ladder : tuple of int, optional
        The ladder of the check ``consistency/eigen-order`` against ``Space.exact_spectrum`` (empty:
        the space is not in that check).
    spectrum : callable, optional
        ``(space, resolution, k, degenerate) ->`` the k lowest eigenvalues of A_1^1 on that grid
        (None: :func:`low_spectrum`).
    """

    #: what ``resolution`` counts, in words
    resolution: str
    #: (space, resolution) -> its grid; every edge an exact flow of a field
    build: Builder
    #: (space, resolution) -> a grid of fields that do not bracket-generate (disconnected)
    degenerate: Builder
    #: the resolution of the checks, and a refinement ladder (ascending)
    check_resolution: int
    refinements: tuple[int, ...]
    #: the ladder (ascending) of the check ``consistency/eigen-order`` against ``Space.exact_spectrum``
    #: (empty: the space is not in that check), and optionally a solver (space, resolution, k,
    #: degenerate) -> the k lowest eigenvalues of A_1^1 on that grid (default: ``low_spectrum``)
    spectral_ladder: tuple[int, ...] = ()
    spectrum: Callable[[Any, int, int, bool], np.ndarray] | None = None


DISCRETIZATIONS: Registry[Discretization] = Registry("discretization")

def register_discretization(name: str, discretization: Discretization) -> None:
    """Register the discretization of the space called ``name`` (``Space.name``).

    Parameters
    ----------
    name : str
        The space's name, as given to :func:`register_space`.
    discretization : Discretization
        Its builders and resolutions; a name already taken by another discretization is refused.
    """
    DISCRETIZATIONS.add(name, discretization)


def discretization(space: Space) -> Discretization:
    """The :class:`Discretization` of ``space``."""
    if space.name not in DISCRETIZATIONS:
        DISCRETIZATIONS.load("repro.grid")
    return DISCRETIZATIONS.lookup(space.name)


def discretize(space: Space, resolution: int | None = None, degenerate: bool = False) -> WeightedGraph:
    """The grid of ``space`` at ``resolution`` (default: the checks' resolution); ``degenerate=True``
    gives the grid of non-bracket-generating fields (module docstring for what resolution means).

    Parameters
    ----------
    space : Space
        A space whose discretization is registered (every space of :func:`get_space`).
    resolution : int, optional
        One integer, h ~ 1/resolution: cells per side on the Euclidean box, 1/h on the Heisenberg box
        and the nilmanifold, theta-rows on S^2, beta-rows on SO(3).  None: the checks' resolution.
    degenerate : bool, optional
        The grid of fields that do not bracket-generate (a negative control).

    Returns
    -------
    WeightedGraph
        Node volumes ``w``, node positions ``points`` and symmetric conductances ``C``; every edge is
        an exact flow of a control field.
    """
    d = discretization(space)
    r = d.check_resolution if resolution is None else resolution
    return (d.degenerate if degenerate else d.build)(space, r)


def _x1_only(space: EuclideanBox, n: int) -> WeightedGraph:
    """The Euclidean grid with the edges along x1 only (X_1 alone: not bracket-generating)."""
    g = euclidean_box_graph(space, n)
    r, c = g.C.nonzero()
    d = np.abs(g.points[r] - g.points[c])
    along_x1 = (d[:, 1] < 1e-12) & (d[:, 2] < 1e-12)
    C = sps.csr_matrix((np.asarray(g.C[r, c]).ravel() * along_x1, (r, c)), shape=g.C.shape)
    return g.with_conductances(C, name=g.name + "-x1-only")


register_discretization("euclidean", Discretization(
    "cells per side", euclidean_box_graph, _x1_only, 8, (6, 12, 24)))
register_discretization("heisenberg", Discretization(
    "1/h (lattice spacing h in x1, x2; h^2 in x3)", lambda box, r: heisenberg_lattice(box, 1.0 / r),
    lambda box, r: heisenberg_lattice(box, 1.0 / r, edges="two", boundary="drop"), 8, (6, 12, 24)))
register_discretization("sphere", Discretization(
    "theta-rows of the polar grid (2n phi-columns)", sphere_grid,
    lambda s, n: sphere_grid(s, n, variant="latitude"), 16, (8, 16, 32, 64)))
register_discretization("so3", Discretization(
    "beta-rows n (even) of the Euler-angle grid (2n gamma-columns, 2n^2 alpha-nodes)", so3_grid,
    lambda s, n: so3_grid(s, n, variant="meridian"), 4, (4, 6, 8)))

__all__ = ["Discretization", "DISCRETIZATIONS", "register_discretization", "discretization", "discretize"]
