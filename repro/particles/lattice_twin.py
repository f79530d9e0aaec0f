"""The lattice twin: a continuous-time jump process on a grid graph whose law is the grid model.

**Linear model.**  For y_t = -A y with (A y)_i = (1/w_i) sum_j K_ij (a_i y_i - a_j y_j)
(K_ij = c_ij b_ij, ``repro.grid.operator``), let P_i = w_i y_i.  Then

    dP_i/dt = -sum_j (K_ij a_i / w_i) P_i + sum_j (K_ji a_j / w_j) P_j,

the master equation of the Markov chain that jumps i -> j at rate K_ij a_i / w_i.  So an agent
started from P(0) = w y(0) is at node i at time t with probability w_i (exp(-tA) y(0))_i,
exactly: it waits an Exp(A_ii) time at i (A_ii = a_i sum_j K_ij / w_i) and then jumps to j with
probability K_ij / sum_k K_ik.  The occupation density is y_i = P(i) / w_i.

**Semilinear model.**  The split solver of ``repro.semilinear.solver`` alternates the diffusion
D(t) = exp(-t A_1^1) on y_1 with the per-node reaction R(t).  The twin does the same with
agents: in D(t) the moving agents jump as above (a = b = 1) for time t, the stopped ones stay;
in R(t), at a node where y_2 < y^d only r_1 acts and a moving agent stops with probability
(y_2' - y_2) / y_1, where (y_1', y_2') = R(t)(y_1, y_2); where y_2 > y^d only r_2 acts and a
stopped agent restarts with probability (y_2 - y_2') / y_2.  With ``mean_field="grid"`` the
(y_1, y_2) fed to R are the grid solution's, and then each agent's law is exactly the grid
model's (the agents are i.i.d. copies of the nonlinear Markov process); with
``mean_field="empirical"`` they are the agents' own histogram, an interacting N-agent system
that tends to the grid model as N grows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
import scipy.sparse as sps

from ..errors import (
    ReproInputError,
    as_float_array,
    require_choice,
    require_count,
    require_density,
    require_memory,
    require_steps,
    require_time_steps,
)
from ..grid.operator import GeneratorA
from ..progress import progress_bar
from ..timegrid import time_grid
from .rng import Streams, chunk_bounds
from .xoshiro import uniform

RATES = ("exact", "ignore-a")


@dataclass(frozen=True, eq=False)
class JumpChain:
    """Exit rates q_i and the CSR jump distribution (cumulative) of the chain of A_a^b."""

    q: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    cumprob: np.ndarray

    @classmethod
    def of(cls, op: GeneratorA, rates: str = "exact") -> "JumpChain":
        """``rates="exact"``: i -> j at K_ij a_i / w_i.  ``"ignore-a"``: at K_ij / w_i (the chain of
        A_1^b, a negative control when a is not constant)."""
        require_choice("jump rates", rates, RATES)
        K = sps.csr_matrix(op.K)
        K.sort_indices()
        row = np.asarray(K.sum(axis=1)).ravel()
        a = op.a if rates == "exact" else np.ones_like(op.a)
        q = a * row / op.graph.w
        cum = np.empty_like(K.data)
        for i in range(K.shape[0]):
            s, e = K.indptr[i], K.indptr[i + 1]
            if e > s:
                cum[s:e] = np.cumsum(K.data[s:e]) / row[i]
                cum[e - 1] = 1.0
        return cls(q, K.indptr.astype(np.int64), K.indices.astype(np.int64), cum)


@nb.njit(cache=True, inline="always")
def _jump_for(node, t, q, indptr, indices, cum, rs):
    """Run the chain from ``node`` for time t; returns the node reached."""
    while True:
        qi = q[node]
        if qi <= 0.0:
            return node
        tau = -np.log(1.0 - uniform(rs)) / qi
        if tau > t:
            return node
        t -= tau
        u = uniform(rs)
        s = indptr[node]
        e = indptr[node + 1]
        k = s
        while k < e - 1 and cum[k] < u:
            k += 1
        node = indices[k]


@nb.njit(parallel=True, cache=True)
def _run_chain(nodes, active, t, q, indptr, indices, cum, rng_states, bounds):
    for ch in nb.prange(bounds.shape[0] - 1):
        rs = rng_states[ch]
        for a in range(bounds[ch], bounds[ch + 1]):
            if active[a]:
                nodes[a] = _jump_for(nodes[a], t, q, indptr, indices, cum, rs)


@nb.njit(parallel=True, cache=True)
def _switch(nodes, moving, p_stop, p_start, rng_states, bounds):
    for ch in nb.prange(bounds.shape[0] - 1):
        rs = rng_states[ch]
        for a in range(bounds[ch], bounds[ch + 1]):
            u = uniform(rs)
            i = nodes[a]
            if moving[a]:
                if u < p_stop[i]:
                    moving[a] = False
            elif u < p_start[i]:
                moving[a] = True


@dataclass
class TwinRun:
    """Node counts of the agents at the snapshot times (``moving`` only for the semilinear twin)."""

    times: np.ndarray
    counts: np.ndarray  # (snapshots, n): all agents (linear) or moving agents (semilinear)
    stopped: np.ndarray | None = None  # (snapshots, n), semilinear only
    n_agents: int = 0

    def density(self, w: np.ndarray, s: int = -1, which: str = "counts") -> np.ndarray:
        """Histogram density counts / (N w) at snapshot s."""
        c = self.counts if which == "counts" else self.stopped
        return c[s] / (self.n_agents * w)


def _initial_nodes(rng: np.random.Generator, P: np.ndarray, n: int) -> np.ndarray:
    return rng.choice(P.size, size=n, p=P / P.sum()).astype(np.int64)


def _times(times) -> np.ndarray:
    return time_grid(times, "snapshot times", strict=False)


def linear_twin(op: GeneratorA, y0, times, n_agents: int, streams: Streams | None = None, rates: str = "exact",
                progress: bool | None = None) -> TwinRun:
    """N agents of the chain of A_a^b started i.i.d. from w y0; node counts at each time."""
    g = op.graph
    y0 = require_density("initial density y0", y0, g.w)
    n = require_count("number of agents", n_agents)
    ts = _times(times)
    # an agent makes about (largest exit rate) x t jumps: the chain's work, counted before it runs
    require_steps(f"linear_twin: {n} agents to t = {float(ts[-1]):g} at exit rates up to {op.rate:.3g}",
                  n * (op.rate * float(ts[-1]) + 1.0), "take fewer agents or a shorter time", unit="agent-jumps")
    require_memory(f"linear_twin: {n} agents, {ts.size} records of {g.n} node counts",
                   8.0 * ts.size * g.n + 48.0 * n, "take fewer agents or fewer records")
    streams = streams or Streams(0, ("lattice-twin",))
    chain = JumpChain.of(op, rates)
    nodes = _initial_nodes(streams.generator("initial"), g.w * y0, n)
    rng_states = streams.chunk_states(n, "jumps")
    bounds = chunk_bounds(n)
    active = np.ones(n, dtype=np.bool_)
    out = np.empty((ts.size, g.n), dtype=np.int64)
    now = 0.0
    with progress_bar(ts.size, "lattice twin", progress) as bar:
        for s, t in enumerate(ts):
            if t > now:
                _run_chain(nodes, active, t - now, chain.q, chain.indptr, chain.indices, chain.cumprob, rng_states,
                           bounds)
                now = float(t)
            out[s] = np.bincount(nodes, minlength=g.n)
            bar.update(1)
    return TwinRun(ts, out, None, n)


def _substeps(scheme: str, span: float, nsteps: int) -> list[tuple[str, float]]:
    """The sub-step sequence of repro.semilinear.solver for one record interval."""
    h = span / nsteps
    if scheme == "lie":
        return [s for _ in range(nsteps) for s in (("R", h), ("D", h))]
    seq = [("R", 0.5 * h)]
    for j in range(nsteps):
        seq += [("D", h), ("R", h if j < nsteps - 1 else 0.5 * h)]
    return seq


def semilinear_twin(model, y1_0, y2_0, times, dt: float, n_agents: int, streams: Streams | None = None,
                    scheme: str = "lie", mean_field: str = "grid", switching: str = "exact", jumps: bool = True,
                    progress: bool | None = None) -> TwinRun:
    """N agents of the split closed loop eq. (clpPDEdsicon) on ``model.graph`` (a ClosedLoop).

    Counts of moving (``counts``) and stopped (``stopped``) agents at each time.  ``switching=
    "euler"`` uses the first-order probabilities F_i(y_2) t of a reaction step of length t instead
    of the exact fractions, and ``jumps=False`` freezes the moving agents (negative controls:
    their laws are not the grid model's).
    """
    from math import ceil

    from ..semilinear.solver import diffusion_flow, reaction_flow

    require_choice("splitting scheme", scheme, ("lie", "strang"))
    require_choice("mean field", mean_field, ("grid", "empirical"))
    require_choice("switching probabilities", switching, ("exact", "euler"))
    if not model.one_sided:
        raise ReproInputError("the twin's switching probabilities need one-sided reactions r_1, r_2")
    g = model.graph
    y1 = as_float_array("y_1(0)", y1_0, (g.n,)).copy()
    y2 = as_float_array("y_2(0)", y2_0, (g.n,)).copy()
    if y1.min() < 0 or y2.min() < 0:
        raise ReproInputError("initial densities y_1, y_2 must be nonnegative")
    mass = g.integrate(y1) + g.integrate(y2)
    if abs(mass - 1.0) > 1e-9:
        raise ReproInputError(f"initial densities must have total mass 1; got {mass:.12g}")
    from ..errors import require_positive_scalar

    dt = require_positive_scalar("dt", dt)
    n = require_count("number of agents", n_agents)
    ts = _times(times)
    nsteps = float(ts.size) + float(ts[-1]) / dt  # a Python float: inf, not an error, on overflow
    require_time_steps(f"semilinear_twin: times up to {float(ts[-1]):g} with dt = {dt:g}", nsteps, "take a larger dt")
    require_steps(f"semilinear_twin: {n} agents x {nsteps:.3g} time steps", n * nsteps,
                  "take fewer agents or a larger dt")
    require_memory(f"semilinear_twin: {n} agents, {ts.size} records of {g.n} node counts",
                   16.0 * ts.size * g.n + 64.0 * n, "take fewer agents or fewer records")
    streams = streams or Streams(0, ("semilinear-twin",))
    rng0 = streams.generator("initial")
    P = np.concatenate([g.w * y1, g.w * y2])
    start = rng0.choice(P.size, size=n, p=P / P.sum())
    nodes = (start % g.n).astype(np.int64)
    moving = start < g.n
    rng_jumps = streams.chunk_states(n, "jumps")
    rng_switch = streams.chunk_states(n, "switch")
    bounds = chunk_bounds(n)
    chain = JumpChain.of(model.operator)
    out1 = np.empty((ts.size, g.n), dtype=np.int64)
    out2 = np.empty((ts.size, g.n), dtype=np.int64)
    now = 0.0
    with progress_bar(ts.size, "semilinear twin", progress) as bar:
        for s, t in enumerate(ts):
            span = float(t - now)
            if span > 0:
                for kind, h in _substeps(scheme, span, max(1, int(ceil(span / dt * (1 - 1e-12))))):
                    if kind == "D":
                        if jumps:
                            _run_chain(nodes, moving, h, chain.q, chain.indptr, chain.indices, chain.cumprob, rng_jumps,
                                       bounds)
                        y1 = diffusion_flow(model, y1, h)
                        continue
                    if mean_field == "empirical":
                        y1 = np.bincount(nodes[moving], minlength=g.n) / (n * g.w)
                        y2 = np.bincount(nodes[~moving], minlength=g.n) / (n * g.w)
                    z1, z2 = reaction_flow(model, y1, y2, h)
                    if switching == "euler":
                        p_stop, p_start = model.F1(y2) * h, model.F2(y2) * h
                    else:
                        with np.errstate(divide="ignore", invalid="ignore"):
                            p_stop = np.where((z2 > y2) & (y1 > 0), (z2 - y2) / y1, 0.0)
                            p_start = np.where((z2 < y2) & (y2 > 0), (y2 - z2) / y2, 0.0)
                    _switch(nodes, moving, np.clip(p_stop, 0.0, 1.0), np.clip(p_start, 0.0, 1.0), rng_switch, bounds)
                    y1, y2 = z1, z2
                now = float(t)
            out1[s] = np.bincount(nodes[moving], minlength=g.n)
            out2[s] = np.bincount(nodes[~moving], minlength=g.n)
            bar.update(1)
    return TwinRun(ts, out1, out2, n)


__all__ = ["JumpChain", "TwinRun", "linear_twin", "semilinear_twin", "RATES"]
