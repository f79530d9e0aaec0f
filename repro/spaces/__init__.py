"""State spaces: fields, exact flows, measure, sampling and brackets (the contract: ``base.Space``)."""

from __future__ import annotations

from typing import Callable

from ..registry import Registry
from .base import ASSUMPTIONS, HypothesisStatus, Space
from .boxes import CoordinateBox, EuclideanBox, HeisenbergBox
from .nilmanifold import Nilmanifold
from .so3 import SO3
from .sphere import Sphere

#: Factories of the default instance of each named space (the ones the checks run on).
SPACES: Registry[Callable[[], Space]] = Registry("space")


def euclidean_unit_box() -> EuclideanBox:
    """The unit cube [0, 1]^3 with the coordinate fields."""
    return EuclideanBox(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0))


def heisenberg_box() -> HeisenbergBox:
    """The Brockett box [0, 1]^2 x [0, 1/4]."""
    return HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 0.25))


def register_space(name: str, factory: Callable[[], Space]) -> None:
    """Make a space available by name: ``get_space(name)`` returns ``factory()``, and every
    contract test and check registered for all spaces runs on it.

    Parameters
    ----------
    name : str
        The space's name (its ``Space.name``); a name already taken by another factory is refused.
    factory : callable
        Makes the space's default instance, ``factory() -> Space``.
    """
    SPACES.add(name, factory)


def get_space(name: str) -> Space:
    """The default instance of the space called ``name``.

    Parameters
    ----------
    name : str
        A registered name: ``"euclidean"`` (the unit cube), ``"heisenberg"`` (the Brockett box
        [0, 1]^2 x [0, 1/4]), ``"sphere"``, ``"so3"``, ``"nilmanifold"``, or one added with
        :func:`register_space`.

    Returns
    -------
    Space
        The space: its fields, exact flows, reference measure, quadrature and sampling.
    """
    return SPACES.lookup(name)()


register_space("euclidean", euclidean_unit_box)
register_space("heisenberg", heisenberg_box)
register_space("sphere", Sphere)
register_space("so3", SO3)
register_space("nilmanifold", Nilmanifold)

__all__ = ["Sphere", "SO3", "Space", "HypothesisStatus", "ASSUMPTIONS", "CoordinateBox", "EuclideanBox",
           "HeisenbergBox", "SPACES", "get_space", "register_space"]
