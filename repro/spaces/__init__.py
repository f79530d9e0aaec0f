"""State spaces: fields, exact flows, measure, sampling and brackets."""

from __future__ import annotations

from typing import Callable

from ..errors import require_choice
from .base import HypothesisStatus, Space
from .boxes import CoordinateBox, EuclideanBox, HeisenbergBox
from .so3 import SO3
from .sphere import Sphere

#: Factories of the default instance of each named space (the ones the checks run on).
SPACES: dict[str, Callable[[], Space]] = {
    "euclidean": lambda: EuclideanBox(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0)),
    "heisenberg": lambda: HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 0.25)),
}


def register_space(name: str, factory: Callable[[], Space]) -> None:
    """Make a space available by name (used by the sphere and SO(3) modules)."""
    SPACES[name] = factory


def get_space(name: str) -> Space:
    """The default instance of the space called ``name``."""
    require_choice("space", name, SPACES)
    return SPACES[name]()


register_space("sphere", Sphere)
register_space("so3", SO3)

__all__ = ["Sphere", "SO3", "Space", "HypothesisStatus", "CoordinateBox", "EuclideanBox", "HeisenbergBox", "SPACES", "get_space", "register_space"]
