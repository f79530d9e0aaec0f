"""Weighted norms on a grid: L1, L-infinity, L^2, L^2_a and the C([0, T]; L^2 x L^2) norm (Section II).

The one home of the norms: ``GeneratorA.inner`` / ``GeneratorA.norm`` and the semilinear
solvers call these.
"""

from __future__ import annotations

import numpy as np

from .graph import WeightedGraph


def l1(graph: WeightedGraph, u: np.ndarray) -> float:
    """||u||_1 = sum_i w_i |u_i|."""
    return float(np.dot(graph.w, np.abs(u)))


def linf(u: np.ndarray) -> float:
    """||u||_inf = max_i |u_i|."""
    return float(np.max(np.abs(u)))


def l2(graph: WeightedGraph, u: np.ndarray) -> float:
    """||u||_2 = (sum_i w_i u_i^2)^(1/2)."""
    with np.errstate(under="ignore"):
        return float(np.sqrt(np.dot(graph.w, u * u)))


def inner_a(graph: WeightedGraph, a: np.ndarray, u: np.ndarray, v: np.ndarray) -> float:
    """<u, v>_a = sum_i w_i a_i u_i v_i."""
    return float(np.dot(graph.w * a, u * v))


def l2a(graph: WeightedGraph, a: np.ndarray, u: np.ndarray) -> float:
    """||u||_a = <u, u>_a^{1/2}."""
    return float(np.sqrt(max(inner_a(graph, a, u, u), 0.0)))


def sup_norm(graph: WeightedGraph, v1: np.ndarray, v2: np.ndarray) -> float:
    """sup_t (||v_1(t)||_2 + ||v_2(t)||_2): the norm of C([0,T]; L^2 x L^2) in the existence proof."""
    return max(l2(graph, a) + l2(graph, b) for a, b in zip(v1, v2))
