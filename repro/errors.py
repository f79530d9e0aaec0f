"""User-input errors: one line saying what is wrong and what would be right.

Every public entry point validates its inputs with the helpers below and raises
:class:`ReproInputError`; the command line prints its message without a traceback.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np


class ReproInputError(ValueError):
    """A user error; ``str(err)`` is a single line meant for the user."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(message.split()))


def as_float_array(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float64 array, checking finiteness and (optionally) shape."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ReproInputError(f"{name} must be numeric; got {type(value).__name__} ({exc})") from None
    if shape is not None and arr.shape != tuple(shape):
        raise ReproInputError(f"{name} has shape {arr.shape}; expected {tuple(shape)}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise ReproInputError(f"{name} has {bad} non-finite value(s); all values must be finite")
    return arr


def require_positive(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Array of strictly positive, finite values (e.g. the coefficients a, b of A_a^b)."""
    arr = as_float_array(name, value, shape)
    if arr.size and arr.min() <= 0.0:
        raise ReproInputError(
            f"{name} must be > 0 everywhere (the theory needs it bounded below); "
            f"its minimum is {arr.min():.6g}"
        )
    return arr


def require_positive_scalar(name: str, value) -> float:
    """A strictly positive finite scalar (eps, dt, h, a time ...)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ReproInputError(f"{name} must be a positive number; got {value!r}") from None
    if not np.isfinite(x) or x <= 0.0:
        raise ReproInputError(f"{name} must be a positive finite number; got {value!r}")
    return x


def require_count(name: str, value, minimum: int = 1) -> int:
    """An integer count >= minimum (agents, nodes, seeds ...)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (
        isinstance(value, float) and float(value).is_integer()
    ):
        raise ReproInputError(f"{name} must be an integer >= {minimum}; got {value!r}")
    n = int(value)
    if n < minimum:
        raise ReproInputError(f"{name} must be an integer >= {minimum}; got {n}")
    return n


def require_density(name: str, y, volumes: np.ndarray, *, rtol: float = 1e-9, normalize: bool = False) -> np.ndarray:
    """A nonnegative node density with sum(w * y) = 1 (or normalizable to 1 if ``normalize``).

    ``volumes`` are the node volumes w_i of the grid; the integral of y is sum_i w_i y_i.
    """
    arr = as_float_array(name, y, shape=np.shape(volumes))
    if arr.size and arr.min() < 0.0:
        raise ReproInputError(
            f"{name} must be nonnegative (a density); its minimum is {arr.min():.6g} at node {int(arr.argmin())}"
        )
    mass = float(np.dot(volumes, arr))
    if not np.isfinite(mass) or mass <= 0.0:
        raise ReproInputError(f"{name} has integral {mass:.6g}; a density needs a positive finite integral")
    if normalize:
        return arr / mass
    if abs(mass - 1.0) > rtol:
        raise ReproInputError(
            f"{name} integrates to {mass:.12g}, not 1; normalize it (divide by its integral) or pass normalize=True"
        )
    return arr


def require_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """One of a fixed set of names (a space, an example, a label ...)."""
    options = sorted(choices)
    if value not in options:
        raise ReproInputError(f"unknown {name} {value!r}; choose one of: {', '.join(options)}")
    return value
