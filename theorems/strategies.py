"""Hypothesis strategies for admissible inputs, and ``explore`` to find the worst case.

Large arrays are not drawn entry by entry: a strategy draws a small *spec* (kind, seed,
centre, width, ...) and the spec is realized on a grid.  Examples therefore shrink and print
readably, and a failing example is reproducible from its spec alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from hypothesis import Phase, example, given, settings, target
from hypothesis import strategies as st

from repro.grid.graph import WeightedGraph

from .profiles import SCALE, active


def _unit(points: np.ndarray) -> np.ndarray:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return (points - lo) / np.where(hi > lo, hi - lo, 1.0)


@dataclass(frozen=True)
class DensitySpec:
    """A nonnegative density of unit mass: a near point mass at a corner, an indicator, rough or smooth."""

    kind: str
    seed: int
    center: tuple[float, ...]
    width: float

    def realize(self, graph: WeightedGraph) -> np.ndarray:
        u = _unit(graph.points)
        rng = np.random.default_rng(self.seed)
        c = np.resize(np.asarray(self.center), u.shape[1])
        r2 = np.sum((u - c) ** 2, axis=1)
        if self.kind == "corner":
            corner = np.round(c)  # the box corner nearest the centre
            d2 = np.sum((u - corner) ** 2, axis=1)
            y = np.zeros(graph.n)
            y[np.argsort(d2, kind="stable")[: 1 + int(self.width * 4)]] = 1.0
        elif self.kind == "indicator":
            y = (r2 <= self.width**2).astype(float)
            if not y.any():
                y[np.argmin(r2)] = 1.0
        elif self.kind == "rough":
            y = rng.exponential(size=graph.n) * (rng.random(graph.n) < 0.5 + 0.5 * self.width)
            if not y.any():
                y[rng.integers(graph.n)] = 1.0
        else:  # smooth
            with np.errstate(under="ignore"):
                y = np.exp(-r2 / (2 * (0.05 + self.width) ** 2)) + 0.1 * self.width
        return y / graph.integrate(y)


@dataclass(frozen=True)
class CoefficientSpec:
    """A coefficient with values in [lo, hi] (lo > 0): constant, smooth, rough or piecewise constant."""

    kind: str
    seed: int
    lo: float
    hi: float

    def realize(self, graph: WeightedGraph) -> np.ndarray:
        u = _unit(graph.points)
        rng = np.random.default_rng(self.seed)
        if self.kind == "constant":
            s = np.full(graph.n, 0.5)
        elif self.kind == "rough":
            s = rng.random(graph.n)
        elif self.kind == "jump":
            s = (u[:, 0] > rng.random()).astype(float)
        else:
            k = rng.integers(1, 4, size=u.shape[1])
            ph = rng.random(u.shape[1])
            s = 0.5 + 0.5 * np.prod(np.cos(np.pi * (k * u + ph)), axis=1)
        return self.lo + (self.hi - self.lo) * s


def unit_floats(lo: float = 0.0, hi: float = 1.0) -> st.SearchStrategy[float]:
    """Floats in [lo, hi] on a 1e-6 grid (no subnormals, whose squares underflow)."""
    return st.integers(0, 10**6).map(lambda k: lo + (hi - lo) * k / 10**6)


def densities(dim: int = 3) -> st.SearchStrategy[DensitySpec]:
    return st.builds(DensitySpec, kind=st.sampled_from(["corner", "indicator", "rough", "smooth"]),
                     seed=st.integers(0, 2**32 - 1), center=st.tuples(*[unit_floats()] * dim),
                     width=unit_floats(0.0, 0.5))


def coefficients(lo: float = 0.2, hi: float = 5.0) -> st.SearchStrategy[CoefficientSpec]:
    """Coefficients bounded below by a drawn floor in [lo, 1] and above by a drawn cap in [1, hi]."""
    return st.builds(CoefficientSpec, kind=st.sampled_from(["constant", "smooth", "rough", "jump"]),
                     seed=st.integers(0, 2**32 - 1), lo=unit_floats(lo, 1.0), hi=unit_floats(1.0, hi))


@dataclass(frozen=True)
class SignedSpec:
    """A signed test vector: white noise, a plane wave of drawn direction and frequency, or a
    period-4 sign pattern in the graph's hop distance (opposite signs two edges apart)."""

    kind: str
    seed: int
    frequency: float
    shift: float

    def realize(self, graph: WeightedGraph) -> np.ndarray:
        rng = np.random.default_rng(self.seed)
        if self.kind == "noise":
            return rng.standard_normal(graph.n) + self.shift
        if self.kind == "hops":  # sign pattern + - - + + - - + in the hop distance from a random node
            from scipy.sparse.csgraph import shortest_path

            hops = shortest_path(graph.C, directed=False, unweighted=True, indices=int(rng.integers(graph.n)))
            hops = np.where(np.isfinite(hops), hops, 0.0)
            return np.sign(np.cos(np.pi * hops / 2 + np.pi / 4)) * (1.0 + rng.random(graph.n)) + self.shift
        u = _unit(graph.points)
        direction = rng.standard_normal(u.shape[1])
        direction /= np.linalg.norm(direction)
        per_side = graph.n ** (1.0 / u.shape[1])
        return np.cos(np.pi * self.frequency * per_side * (u @ direction) + 2 * np.pi * rng.random()) + self.shift


def signed_vectors() -> st.SearchStrategy[SignedSpec]:
    """Signed test vectors: noise or waves up to the grid's Nyquist frequency, with an offset."""
    return st.builds(SignedSpec, kind=st.sampled_from(["noise", "wave", "hops"]), seed=st.integers(0, 2**32 - 1),
                     frequency=st.sampled_from([1.0, 0.5, 0.25, 0.1, 0.02]), shift=st.sampled_from([0.0, 0.5, -1.0]))


@dataclass
class Exploration:
    worst: float
    example: Any
    values: list[float]


def explore(strategy: st.SearchStrategy, fn: Callable[[Any], float], *, examples: int, sense: str = "<=",
            explicit: tuple = ()) -> Exploration:
    """Run ``fn`` on hypothesis-drawn examples and return the worst value for ``sense``.

    ``hypothesis.target`` steers the search toward the worst case; the profile sets the scale.
    ``explicit`` examples (values of the strategy) always run first, before the drawn ones: a
    negative control passes the counterexample that exhibits its defect, so that being caught
    never depends on the draws.
    """
    seen: list[tuple[float, Any]] = []

    # no shrinking: the worst value is what is reported, and a crash is reported as it happens
    @settings(max_examples=max(1, examples * SCALE[active()]),
              phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target])
    @given(strategy)
    def _run(x):
        v = float(fn(x))
        if not np.isfinite(v):
            raise FloatingPointError(f"non-finite measurement {v} for example {x!r}")
        seen.append((v, x))
        target(v if sense == "<=" else -v)

    for x in reversed(explicit):
        _run = example(x)(_run)
    _run()
    worst = max(seen, key=lambda p: p[0]) if sense == "<=" else min(seen, key=lambda p: p[0])
    return Exploration(worst[0], worst[1], [v for v, _ in seen])
