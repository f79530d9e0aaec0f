"""The particle steppers, keyed by the named code each space declares (``Space.code``).

The compiled kernels take the stepper as an integer; the integers appear here only, as the
module constants the kernels compare with (numba freezes them at compile time).  A
:class:`Stepper` says which family of kernels moves the agents:

* ``"box"``: exact flows of constant controls are straight segments, reflected at the faces
  (``repro.particles.reflection``; ``_run_box`` of ``repro.particles.sde``);
* ``"rotation"``: the flow is exp(sum_i c_i B_i) acting on S^2 (x -> R x) or SO(3) (A -> R A
  or A -> A R) (``_run_manifold``);
* any other family brings its own compiled runner ``run`` with the signature of ``_run_manifold``
  without the leading stepper argument.

``kde`` is the geometry of the kernel density estimate of the hybrid diffusion
(``repro.particles.kde``), or None when the switching diffusion does not run on that space.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

from ..errors import ReproInputError
from ..registry import Registry
from ..spaces.base import Space

#: the kernels' integer constants, one per stepper
EUCLIDEAN = 0
HEISENBERG = 1
SPHERE = 2
SO3_RIGHT_INVARIANT = 3  # A -> R A: X_i(A) = B_i A, the paper's displayed formula
SO3_LEFT_INVARIANT = 4  # A -> A R: X_i(A) = A B_i


#: the families whose compiled kernels compare the stepper's integer (the others bring their own ``run``)
BUILT_IN_FAMILIES = ("box", "rotation")


@dataclass(frozen=True)
class Stepper:
    """The compiled stepper of one space code (module docstring).

    ``kernel`` is the integer the box and rotation kernels compare with (one of the constants above);
    a stepper with its own ``run`` may leave it None, and ``register_stepper`` gives it the next free
    integer."""

    kernel: int | None
    family: str
    kde: str | None = None
    run: Callable | None = None


STEPPERS: Registry[Stepper] = Registry("particle stepper")


def register_stepper(code: str, stepper: Stepper) -> Stepper:
    """Register the stepper of the space code ``code`` and return it; kernel integers are unique, and a
    stepper with its own runner and ``kernel=None`` gets the next free one."""
    if stepper.kernel is None:
        if stepper.family in BUILT_IN_FAMILIES or stepper.run is None:
            raise ValueError(f"stepper {code!r}: the {stepper.family!r} family needs its kernel constant (a stepper "
                             "without one brings its own compiled run)")
        known = STEPPERS[code] if code in STEPPERS else None
        if known is not None and replace(known, kernel=None) == stepper:
            return known  # registered again (a module reloaded): the same stepper
        stepper = replace(stepper, kernel=1 + max((s.kernel for s in STEPPERS.values() if s.kernel is not None),
                                                  default=SO3_LEFT_INVARIANT))
    clash = [c for c, s in STEPPERS.items() if s.kernel == stepper.kernel and c != code]
    if clash:
        raise ValueError(f"stepper {code!r}: kernel constant {stepper.kernel} is taken by {clash[0]!r}")
    STEPPERS.add(code, stepper, same=lambda a, b: a == b)
    return stepper


def stepper(space: Space) -> Stepper:
    """The stepper of ``space`` (by ``space.code``), with a one-line error if there is none; the
    modules of ``repro.particles`` are imported when the code is not registered yet."""
    if space.code not in STEPPERS:
        STEPPERS.load("repro.particles")
    if space.code not in STEPPERS:
        raise ReproInputError(f"no particle stepper for the space {space.name!r} (code {space.code!r}); "
                              f"there are steppers for: {', '.join(sorted(STEPPERS))}")
    return STEPPERS[space.code]


register_stepper("euclidean", Stepper(EUCLIDEAN, "box", kde="euclidean"))
register_stepper("heisenberg", Stepper(HEISENBERG, "box", kde="euclidean"))
register_stepper("sphere", Stepper(SPHERE, "rotation", kde="sphere"))
register_stepper("so3-right-invariant", Stepper(SO3_RIGHT_INVARIANT, "rotation"))
register_stepper("so3-left-invariant", Stepper(SO3_LEFT_INVARIANT, "rotation"))

__all__ = ["Stepper", "STEPPERS", "BUILT_IN_FAMILIES", "register_stepper", "stepper", "EUCLIDEAN", "HEISENBERG",
           "SPHERE", "SO3_RIGHT_INVARIANT", "SO3_LEFT_INVARIANT"]
