"""Test helpers for S^2 and SO(3): random points and rotations, and assertions with stated tolerances.

Random streams come from numpy SeedSequence keyed by the caller's task, so every helper is
reproducible: ``random_rotations(("my-test", 3), 10)``.
"""

from __future__ import annotations

from typing import Hashable, Iterable

import numpy as np

from .so3 import SO3, as_matrices
from .sphere import Sphere


def rng_for(key: Hashable | Iterable[int]) -> np.random.Generator:
    """A generator keyed by ``key`` (an int, a tuple of ints, or anything with a stable str)."""
    entropy: list[int]
    if isinstance(key, int):
        entropy = [key]
    elif isinstance(key, str) or not isinstance(key, Iterable) or not all(
            isinstance(k, (int, np.integer)) for k in key):
        entropy = [ord(c) for c in str(key)]
    else:
        entropy = [int(k) for k in key]
    return np.random.default_rng(np.random.SeedSequence(entropy))


def random_sphere_points(key, n: int) -> np.ndarray:
    """n uniform points of S^2 (n, 3)."""
    return Sphere().sample_uniform(rng_for(key), n)


def random_rotations(key, n: int) -> np.ndarray:
    """n Haar-uniform rotations, flat (n, 9)."""
    return SO3().sample_uniform(rng_for(key), n)


def assert_on_sphere(x: np.ndarray, atol: float = 1e-12) -> None:
    """Every row is a unit vector to ``atol``."""
    x = np.atleast_2d(x)
    dev = float(np.abs(np.linalg.norm(x, axis=1) - 1.0).max())
    assert dev <= atol, f"points leave S^2: max | |x| - 1 | = {dev:.3g} > {atol:.1g}"


def assert_rotations(x: np.ndarray, atol: float = 1e-12) -> None:
    """Every point is orthogonal with determinant 1, to ``atol``."""
    A = as_matrices(x)
    orth = float(np.abs(np.einsum("nki,nkj->nij", A, A) - np.eye(3)).max())
    det = float(np.abs(np.linalg.det(A) - 1.0).max())
    assert orth <= atol and det <= atol, f"points leave SO(3): |A^T A - I| = {orth:.3g}, |det A - 1| = {det:.3g}"


def assert_tangent(space, x: np.ndarray, v: np.ndarray, atol: float = 1e-12) -> None:
    """v (n, ambient) is tangent at x: x . v = 0 on S^2, A^T V skew on SO(3)."""
    if isinstance(space, Sphere):
        dev = float(np.abs(np.einsum("nd,nd->n", np.atleast_2d(x), np.atleast_2d(v))).max())
    else:
        A, V = as_matrices(x), as_matrices(v)
        S = np.einsum("nki,nkj->nij", A, V)
        dev = float(np.abs(S + np.transpose(S, (0, 2, 1))).max())
    assert dev <= atol, f"vectors are not tangent: defect {dev:.3g} > {atol:.1g}"


def assert_close_points(x: np.ndarray, y: np.ndarray, atol: float = 1e-12) -> None:
    """Row-wise equality of two point arrays to ``atol`` (max norm)."""
    d = float(np.abs(np.asarray(x) - np.asarray(y)).max())
    assert d <= atol, f"points differ by {d:.3g} > {atol:.1g}"


__all__ = ["rng_for", "random_sphere_points", "random_rotations", "assert_on_sphere", "assert_rotations",
           "assert_tangent", "assert_close_points"]
