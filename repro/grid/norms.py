"""Weighted norms on a grid: L1, L-infinity and L^2_a (Section II)."""

from __future__ import annotations

import numpy as np

from .graph import WeightedGraph


def l1(graph: WeightedGraph, u: np.ndarray) -> float:
    """||u||_1 = sum_i w_i |u_i|."""
    return float(np.dot(graph.w, np.abs(u)))


def linf(u: np.ndarray) -> float:
    """||u||_inf = max_i |u_i|."""
    return float(np.max(np.abs(u)))


def inner_a(graph: WeightedGraph, a: np.ndarray, u: np.ndarray, v: np.ndarray) -> float:
    """<u, v>_a = sum_i w_i a_i u_i v_i."""
    return float(np.dot(graph.w * a, u * v))


def l2a(graph: WeightedGraph, a: np.ndarray, u: np.ndarray) -> float:
    """||u||_a = <u, u>_a^{1/2}."""
    return float(np.sqrt(max(inner_a(graph, a, u, u), 0.0)))
