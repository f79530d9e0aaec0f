"""Drawn inputs and broken ingredients for the Section IV checks (the semilinear model).

Specs are small and realized on a graph (as in :mod:`theorems.strategies`), using only the
graph API, so the checks run on every registered space:

* targets y^d with zero regions and (often) disconnected supports: normalized indicators of
  1-3 balls in the unit-scaled node coordinates, centred at drawn nodes;
* initial data y^0 >= 0 with ||y^0||_1 = 1 and a random split between y_1 and y_2 (a constant
  fraction, a rough per-node fraction, or y_2 = y^d on a random set of nodes);
* admissible r_i: the paper's capped k|z| or the smooth variant, with drawn k and beta;
* rate fields a(x), sources f(x, t) and signed L^inf pairs for the linear lemmas.

Also the broken ingredients of the controls (a grid cut in two, a leaking operator) and the
measurement helpers (discrete H^1 seminorm, wrong-way steps, fitted slopes, the long-time horizon
stretched by the spectral gap).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any, Callable

import numpy as np
import scipy.sparse as sps
from hypothesis import strategies as st

from repro.grid.graph import WeightedGraph
from repro.grid.operator import GeneratorA, assemble
from repro.grid.spectrum import low_spectrum
from repro.semilinear.linear_nonauto import PiecewiseConstant
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import PaperLinear, Reaction, SmoothSaturating
from repro.semilinear.solver import Trajectory, solve
from repro.targets import UnionTarget

from .controls import boundary_nodes, leaky
from .registry import Outcome
from .strategies import DensitySpec, _unit, densities, explore, unit_floats


@dataclass(frozen=True)
class TargetSpec:
    """y^d = normalized indicator of ``pieces`` balls of radius ``radius`` (unit coordinates)."""

    seed: int
    pieces: int
    radius: float

    def realize(self, graph: WeightedGraph) -> np.ndarray:
        u = _unit(graph.points)
        rng = np.random.default_rng(self.seed)
        centers = tuple(tuple(float(c) for c in u[i]) for i in rng.choice(graph.n, self.pieces, replace=False))
        radius = self.radius
        while True:
            yd = UnionTarget(centers, radius, 0.0, 1.0).normalize_on(graph.w, u)
            if np.count_nonzero(yd == 0) >= 0.2 * graph.n:  # keep a zero region
                return yd
            radius *= 0.8


@dataclass(frozen=True)
class SplitSpec:
    """y^0 = (y_1, y_2) >= 0 of unit mass: a density split by a constant or rough fraction,
    or ``"at-target"``: y_2 = y^d on a random node set and the rest of the mass moving."""

    density: DensitySpec
    kind: str
    theta: float
    seed: int

    def realize(self, graph: WeightedGraph, yd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        y = self.density.realize(graph)
        rng = np.random.default_rng(self.seed)
        if self.kind == "constant":
            return self.theta * y, (1.0 - self.theta) * y
        if self.kind == "rough":
            th = rng.random(graph.n) ** (0.25 + 2 * self.theta)
            return th * y, (1.0 - th) * y
        S = rng.random(graph.n) < 0.3 + 0.6 * self.theta
        y2 = np.where(S, yd, 0.0)
        m2 = graph.integrate(y2)
        return y * (1.0 - m2), y2


@dataclass(frozen=True)
class ReactionSpec:
    """r_1, r_2 of one kind ("linear": min(k|z|, beta); "smooth": beta(1 - e^{-k z^2/beta}))."""

    kind: str
    k1: float
    k2: float
    cap1: float  # beta_i = cap_i * k_i * |z|-scale 1 (linear) or beta_i = cap_i (smooth)
    cap2: float

    def realize(self) -> tuple[Reaction, Reaction]:
        if self.kind == "linear":
            return (PaperLinear("left", self.k1, self.cap1 * self.k1), PaperLinear("right", self.k2, self.cap2 * self.k2))
        return SmoothSaturating("left", self.k1, self.cap1 * 4.0), SmoothSaturating("right", self.k2, self.cap2 * 4.0)


def targets() -> st.SearchStrategy[TargetSpec]:
    return st.builds(TargetSpec, seed=st.integers(0, 2**32 - 1), pieces=st.integers(1, 3), radius=unit_floats(0.15, 0.4))


def splits() -> st.SearchStrategy[SplitSpec]:
    return st.builds(SplitSpec, density=densities(), kind=st.sampled_from(["constant", "rough", "at-target"]),
                     theta=unit_floats(), seed=st.integers(0, 2**32 - 1))


def reactions(k_lo: float = 5.0, k_hi: float = 50.0, kinds=("linear", "smooth"), smooth_k_hi: float = 50.0) -> st.SearchStrategy[ReactionSpec]:
    """Admissible r_i: gains in [k_lo, k_hi] ([k_lo, smooth_k_hi] for the smooth kind), caps in
    [1, 10] (linear: beta = cap k, so the cap is active for |z| > cap; smooth: beta = 4 cap)."""
    parts = []
    for kind in kinds:
        hi = min(k_hi, smooth_k_hi) if kind == "smooth" else k_hi
        parts.append(st.builds(ReactionSpec, kind=st.just(kind), k1=unit_floats(k_lo, hi), k2=unit_floats(k_lo, hi),
                               cap1=unit_floats(1.0, 10.0), cap2=unit_floats(1.0, 10.0)))
    return st.one_of(*parts)


def closed_loop_inputs(k_lo: float = 5.0, k_hi: float = 50.0, kinds=("linear", "smooth")):
    """(target, split, reactions) specs."""
    return st.tuples(targets(), splits(), reactions(k_lo, k_hi, kinds))


def realize(graph: WeightedGraph, x) -> tuple[ClosedLoop, np.ndarray, np.ndarray]:
    """The closed loop and its initial data from drawn (target, split, reactions) specs."""
    tspec, sspec, rspec = x
    yd = tspec.realize(graph)
    r1, r2 = rspec.realize()
    y1, y2 = sspec.realize(graph, yd)
    return ClosedLoop(graph, yd, r1, r2), y1, y2


def cut_graph(graph: WeightedGraph) -> WeightedGraph:
    """The graph with every edge across the median of the first unit coordinate removed
    (two components: the negative control of the connectivity that asmp2 provides)."""
    side = _unit(graph.points)[:, 0] >= np.median(_unit(graph.points)[:, 0])
    C = graph.C.tocoo()
    keep = side[C.row] == side[C.col]
    Cc = sps.csr_matrix((C.data[keep], (C.row[keep], C.col[keep])), shape=C.shape)
    return graph.with_conductances(Cc, name=graph.name + "-cut")


@dataclass(frozen=True, eq=False)
class LeakyOperator:
    """A_1^1 plus a Dirichlet-like absorption on the boundary nodes (mass leaks out).

    On a graph without boundary nodes (a closed manifold) the leak is put on the nodes of
    the first unit coordinate's lowest decile.  Provides what exp_step and rhs use."""

    base: GeneratorA
    rate_leak: float

    @property
    def graph(self) -> WeightedGraph:
        return self.base.graph

    @cached_property
    def nodes(self) -> np.ndarray:
        b = boundary_nodes(self.base)
        if b.size == 0:
            u = _unit(self.base.graph.points)[:, 0]
            b = np.flatnonzero(u <= np.quantile(u, 0.1))
        return b

    @cached_property
    def matrix(self) -> sps.csr_matrix:
        M = leaky(self.base.matrix, self.nodes, self.rate_leak)
        M.sort_indices()
        return M

    @cached_property
    def rate(self) -> float:
        return float(self.matrix.diagonal().max())


def h1_seminorm(op: GeneratorA, u: np.ndarray) -> float:
    """Discrete H^1 seminorm |u|_1 = omega_1^1(u, u)^(1/2) = (sum_{i<j} c_ij (u_i - u_j)^2)^(1/2)."""
    with np.errstate(under="ignore"):
        return float(np.sqrt(max(op.form(u, u), 0.0)))


#: Strang step of the checks (the reaction is exact, so large steps keep every structural property)
DT = 0.05


def record_times(T: float, k: int = 16) -> np.ndarray:
    """0 and k geometrically spaced times up to T (early records catch an overshooting stepper)."""
    return np.concatenate([[0.0], np.geomspace(1e-3 * T, T, k)])


def euler_dt(model: ClosedLoop) -> float:
    """The explicit Euler control's step: half the diffusion positivity limit 1/max A_ii."""
    return 0.5 / model.operator.rate


def with_gain(model: ClosedLoop, k: float) -> ClosedLoop:
    """The same loop with the paper's r_i at gain k (uncapped within the data range)."""
    return ClosedLoop(model.graph, model.yd, PaperLinear("left", k, 10.0 * k), PaperLinear("right", k, 10.0 * k), model.operator)


def wrong_way(values: np.ndarray) -> float:
    """max over nodes and record pairs t >= s of values(t) - values(s) (0 for a non-increasing sequence)."""
    return float(np.max(values[1:] - np.minimum.accumulate(values, axis=0)[:-1])) if len(values) > 1 else 0.0


#: splitting step of the long-time checks
DT_LONG = 0.2


@lru_cache(maxsize=16)
def spectral_gap(graph: WeightedGraph) -> float:
    """lambda_1 of A_1^1 on the graph (the diffusion's time unit is 1/lambda_1)."""
    return float(low_spectrum(assemble(graph), 2).values[1])


def long_horizon(graph: WeightedGraph, T0: float) -> float:
    """T0 max(1, 3/lambda_1): the stated horizon of a long-time check, stretched on spaces whose
    spectral gap is below 3 (the sphere and SO(3) have lambda_1 = 1, the Heisenberg box 1.7,
    the unit box pi^2)."""
    return T0 * max(1.0, 3.0 / spectral_gap(graph))


def long_time_inputs(k_lo: float = 20.0):
    """Inputs of the default long-time checks: gains in [k_lo, 100] (smooth <= 50), target balls
    of radius >= 0.25 (support >= ~5% of the volume).  The slow variants widen the class."""
    tg = st.builds(TargetSpec, seed=st.integers(0, 2**32 - 1), pieces=st.integers(1, 3), radius=unit_floats(0.25, 0.4))
    return st.tuples(tg, splits(), reactions(k_lo, 100.0, smooth_k_hi=50.0))


def scaled_target(model: ClosedLoop, mass: float) -> ClosedLoop:
    """The same loop with y^d scaled to integral ``mass`` (a target that is not a probability density)."""
    return ClosedLoop(model.graph, mass * model.yd, model.r1, model.r2, model.operator, unit_mass=False)


#: an input of the default long-time class that is slow on the unit box: almost every agent (1 - 0.0026) stopped
#: in a corner blob of width 1e-4, far from y^d, smooth reactions at k = 20 (||y_1(T)||_1 = 0.067 > 0.05 and
#: ||y(T) - y^d||_1 = 0.13 > 0.1 at the stated T = 20; below both tolerances once T is doubled)
SLOW_INPUT = (TargetSpec(60000, 1, 0.25383835),
              SplitSpec(DensitySpec("corner", 1926, (0.003085, 0.00693, 0.0007), 0.000111), "constant", 0.002629, 3366),
              ReactionSpec("smooth", 20.01311, 20.00342, 1.9, 1.002736))

#: a long-time run above its tolerance at the stated horizon T goes on in doublings of T, up to
#: EXTEND T, unless the last doubling's contraction q (figure after / before) could not bring it below
#: the tolerance in the doublings left (figure q^left > tol: the run is reported as it stands)
EXTEND = 8


def continued(model: ClosedLoop, tr: Trajectory, times: np.ndarray, dt: float) -> Trajectory:
    """``tr`` continued from its last record and recorded at the later (absolute, increasing) ``times`` too."""
    now = float(tr.t[-1])
    more = solve(model, *tr.final, np.asarray(times, dtype=np.float64) - now, dt)
    return Trajectory(np.concatenate([tr.t, now + more.t]), np.concatenate([tr.y1, more.y1]),
                      np.concatenate([tr.y2, more.y2]))


def hopeless_extension(before: float, after: float, doublings_left: int, tol: float) -> bool:
    """True when a run whose figure went from ``before`` to ``after`` over its last doubling of the
    horizon cannot reach ``tol`` in the ``doublings_left`` doublings allowed, were it to keep
    contracting by after / before per doubling (a stalled run, ratio about 1, stops at once)."""
    return after > 0 and after * (after / before) ** doublings_left > tol


def long_time_check(graph: WeightedGraph, control: bool, T0: float, tol: float, k_lo: float, examples: int,
                    times: Callable[[float], Any], measure: Callable[[ClosedLoop, Trajectory, ReactionSpec], tuple[float, dict]],
                    summary: Callable[[list[dict]], dict] | None = None) -> Outcome:
    """A long-time limit at a stated horizon (lem:linfconvpos, thm:L1-GAS), on the drawn inputs and,
    first, on :data:`SLOW_INPUT`.

    Closed loops drawn by ``long_time_inputs(k_lo)`` run to T = long_horizon(graph, T0) with the
    splitting step DT_LONG T / T0 and are recorded at ``times(T)``; the control scales y^d to
    mass 0.8.  ``measure(model, trajectory, reactions)`` gives the figure of one run and its row
    of details.  A run whose figure is above ``tol`` at T goes on in doublings (:data:`EXTEND`): the
    decay can be slow (rmk:noexp), and a limit is a statement about late times, so the check asks
    that every drawn run get below ``tol`` by EXTEND T, and stops a run early only when its observed
    contraction could not get it there.  The outcome is the largest figure against ``tol``, with
    every row (and its horizon) and the entries of ``summary(rows)`` among the details.
    """
    T = long_horizon(graph, T0)
    dt = DT_LONG * T / T0  # 100 steps at T0 = 20, 1500 at T0 = 300
    rows = []

    def run(x):
        model, y1, y2 = realize(graph, x)
        if control:
            model = scaled_target(model, 0.8)
        tr = solve(model, y1, y2, times(T), dt)
        value, row = measure(model, tr, x[2])
        horizon = T
        while value > tol and horizon < EXTEND * T:
            tr = continued(model, tr, horizon + np.asarray(times(horizon))[1:], dt)
            horizon *= 2
            new, row = measure(model, tr, x[2])
            left = int(round(np.log2(EXTEND * T / horizon)))
            value, hopeless = new, hopeless_extension(value, new, left, tol)
            if hopeless:
                break
        rows.append({**row, "horizon": horizon})
        return value

    ex = explore(long_time_inputs(k_lo), run, examples=examples, explicit=(SLOW_INPUT,))
    return Outcome(ex.worst, tol, {"T": T, "dt": dt, "spectral_gap": spectral_gap(graph), "tolerance": tol, "runs": rows,
                                   "worst_example": repr(ex.example), **(summary(rows) if summary else {})})


@dataclass(frozen=True)
class RateSpec:
    """A nonnegative rate field a(x) = c s(x), s in [0, 1]: constant, smooth, rough, a jump,
    or sparse (zero on most nodes)."""

    kind: str
    seed: int

    def realize(self, graph: WeightedGraph, c: float) -> np.ndarray:
        u = _unit(graph.points)
        rng = np.random.default_rng(self.seed)
        if self.kind == "constant":
            s = np.ones(graph.n)
        elif self.kind == "rough":
            s = rng.random(graph.n)
        elif self.kind == "jump":
            s = (u[:, 0] > rng.random()).astype(float)
        elif self.kind == "sparse":
            s = (rng.random(graph.n) < 0.1).astype(float)
        else:
            k = rng.integers(1, 4, size=u.shape[1])
            s = 0.5 + 0.5 * np.prod(np.cos(np.pi * (k * u + rng.random(u.shape[1]))), axis=1)
        return c * s


def rates() -> st.SearchStrategy[RateSpec]:
    return st.builds(RateSpec, kind=st.sampled_from(["constant", "smooth", "rough", "jump", "sparse"]), seed=st.integers(0, 2**32 - 1))


@dataclass(frozen=True)
class PairSpec:
    """L^inf data (y_1, y_2) (signs allowed): two densities, signed noise, or the constant (1, 1)."""

    kind: str
    seed: int
    density: DensitySpec

    def realize(self, graph: WeightedGraph) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(self.seed)
        if self.kind == "constant":
            return np.ones(graph.n), np.ones(graph.n)
        if self.kind == "signed":
            return rng.standard_normal(graph.n), rng.standard_normal(graph.n)
        y = self.density.realize(graph)
        th = rng.random(graph.n)
        return th * y, (1 - th) * y


def pairs() -> st.SearchStrategy[PairSpec]:
    return st.builds(PairSpec, kind=st.sampled_from(["constant", "density", "signed"]), seed=st.integers(0, 2**32 - 1),
                     density=densities())


def linf_pair(y1: np.ndarray, y2: np.ndarray) -> float:
    """||y||_inf = max(||y_1||_inf, ||y_2||_inf) on L^inf x L^inf."""
    return float(max(np.abs(y1).max(), np.abs(y2).max()))


def growth_ratios(times: np.ndarray, Y1: np.ndarray, Y2: np.ndarray, c: float, y1: np.ndarray, y2: np.ndarray) -> tuple[float, float]:
    """(max_t ||y(t)||_inf / (e^{ct} ||y^0||_inf), max_{t>0} log(||y(t)||_inf / ||y^0||_inf) / (c t)):
    the bound of eq. linfgro and how much of the exponent e^{ct} is used."""
    n0 = linf_pair(y1, y2)
    norms = np.array([linf_pair(a, b) for a, b in zip(Y1, Y2)])
    ratio = float(np.max(norms / (np.exp(c * times) * n0)))
    pos = times > 0
    expo = float(np.max(np.log(norms[pos] / n0) / (c * times[pos]))) if np.any(pos) else 0.0
    return ratio, expo


def growth_bound(strategy: st.SearchStrategy, measure: Callable[[Any], tuple[float, list[float]]], examples: int) -> Outcome:
    """The bound ||y(t)||_inf <= e^{ct} ||y^0||_inf (eqs. linfgro, linfgrores) over drawn inputs.

    ``measure(x)`` gives the largest ratio ||y(t)||_inf / (e^{ct} ||y^0||_inf) of one input and
    the fractions of the exponent its runs used (see :func:`growth_ratios`); the outcome is the
    largest ratio against 1 (up to rounding), with the largest fraction used.
    """
    expos = []

    def run(x):
        ratio, used = measure(x)
        expos.extend(used)
        return ratio

    ex = explore(strategy, run, examples=examples)
    return Outcome(ex.worst, 1.0 + 1e-12, {"max_ratio": ex.worst, "max_exponent_fraction": max(expos),
                                           "worst_example": repr(ex.example)})


@dataclass(frozen=True)
class ForcedSpec:
    """Coefficients of e_t = -A e - a e + f on ``pieces`` equal pieces of [0, T]: rate fields a
    (or g) and sources f drawn per piece with sup <= c; ``f_zero`` drops the source."""

    a: RateSpec
    f: RateSpec
    pieces: int
    c: float
    f_zero: bool

    def realize(self, graph: WeightedGraph, T: float) -> tuple[PiecewiseConstant, PiecewiseConstant]:
        rng = np.random.default_rng([self.a.seed, self.f.seed])
        knots = np.linspace(0.0, T, self.pieces + 1)
        scale = np.concatenate([[1.0], rng.random(self.pieces - 1)])
        a = np.array([RateSpec(self.a.kind, (self.a.seed + 7919 * j) % 2**32).realize(graph, self.c * scale[j]) for j in range(self.pieces)])
        f = np.array([RateSpec(self.f.kind, (self.f.seed + 104729 * j) % 2**32).realize(graph, self.c * rng.random()) for j in range(self.pieces)])
        if self.f_zero:
            f[:] = 0.0
        return PiecewiseConstant(knots, a), PiecewiseConstant(knots, f, nonnegative=False)


def magnitudes(lo: float = 0.1, hi: float = 10.0) -> st.SearchStrategy[float]:
    """Rate bounds c spread over decades: a drawn decade in [lo, hi] times a factor in [1, 3]."""
    decades = [lo * 10**k for k in range(int(round(np.log10(hi / lo))))]
    return st.builds(lambda d, f: min(d * f, hi), st.sampled_from(decades), unit_floats(1.0, 3.0))


def forced() -> st.SearchStrategy[ForcedSpec]:
    return st.builds(ForcedSpec, a=rates(), f=rates(), pieces=st.integers(1, 4), c=magnitudes(0.1, 10.0), f_zero=st.booleans())
