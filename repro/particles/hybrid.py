"""The hybrid switching diffusion of eqs. (litSDE2), (ch2marko) with kernel-density feedback.

Each agent has a position Z and a state Y in {0 (moving), 1 (stopped)}.  Moving agents follow
dZ = sqrt(2) D sum_i X_i o dW_i with reflection (v = D constant, so every Stratonovich scheme
coincides with the exact flow; ``repro.particles.sde`` and ``.reflection``); stopped agents
stay put.  The switching rates are the feedback of Section V,

    q_1 = r_1(rho~(Z) - y^d(Z))  (moving -> stopped),   q_2 = r_2(rho~(Z) - y^d(Z))  (stopped -> moving),

with r_i from ``repro.semilinear.reactions`` and rho~ the bump-kernel estimate of eq. (kern)
(``repro.particles.kde``), normalized by the total number of agents N_p:

* ``density_from="stopped"`` (default): rho~ sums over the stopped agents, an estimate of y_2,
  as the feedback K_i(y) = F_i(y_2) of Section IV says;
* ``density_from="all"``: the sum over all agents written in eq. (kern) (an estimate of
  y_1 + y_2);
* ``self_count=False`` (default) leaves each agent's own term out of the sum at its position;
  ``True`` keeps it, as the literal formula does (a stopped agent then always sees at least
  c(eps) e^{-1} / N_p).

**A step of length dt** (Lie splitting): (1) rho~ from the current positions and states, (2)
every agent switches with probability 1 - exp(-q dt), the exact probability of at least one
event of a Poisson clock of rate q frozen over the step, (3) the agents that are then moving
take one exact-flow step.  Each chunk of agents has its own random stream, so the run does not
depend on the thread count.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np

from ..errors import ReproInputError, as_float_array, require_choice, require_positive_scalar
from ..semilinear.reactions import Reaction
from ..spaces import Space
from ..timegrid import time_grid, whole_steps
from .codes import EUCLIDEAN, HEISENBERG, STEPPERS, stepper
from .ensemble import progress_bar
from .kde import BumpKDE
from .reflection import REFLECTIONS, velocity
from .rng import Streams, chunk_bounds
from .sde import displace, rotate_point
from .threads import threads_for
from .xoshiro import normal, uniform

DENSITY_FROM = ("stopped", "all")
#: the reflection rules, plus ``"absorb"``: moving agents that leave the box are lost (a negative control)
BOUNDARIES = {**REFLECTIONS, "absorb": 3}


@dataclass(frozen=True)
class HybridConfig:
    """Step, kernel width, the reactions r_1 (side "left") and r_2 (side "right"), and options."""

    dt: float
    eps: float
    r1: Reaction
    r2: Reaction
    D: float = 1.0
    density_from: str = "stopped"
    self_count: bool = False
    boundary: str = "conormal"

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", require_positive_scalar("dt", self.dt))
        object.__setattr__(self, "eps", require_positive_scalar("kernel width eps", self.eps))
        object.__setattr__(self, "D", require_positive_scalar("diffusion scale D", self.D))
        require_choice("density source", self.density_from, DENSITY_FROM)
        require_choice("boundary rule", self.boundary, BOUNDARIES)
        for name, r, side in (("r_1", self.r1, "left"), ("r_2", self.r2, "right")):
            if not isinstance(r, Reaction):
                raise ReproInputError(f"{name} must be a repro.semilinear.reactions.Reaction; got {type(r).__name__}")
            if r.side != side:
                raise ReproInputError(f"{name} must act on the {side} half-line; got side={r.side!r}")


@dataclass
class HybridRun:
    """Positions and states at the snapshot times, plus the moving count after every step."""

    times: np.ndarray
    positions: np.ndarray  # (snapshots, N, d)
    moving: np.ndarray  # (snapshots, N) bool
    alive: np.ndarray  # (snapshots, N) bool: False for agents lost through an absorbing boundary
    moving_count: np.ndarray  # (steps + 1,) number of moving agents after each step
    switches: np.ndarray  # (steps, 2): stops and restarts in each step
    config: HybridConfig
    stats: dict = field(default_factory=dict)

    @property
    def n_agents(self) -> int:
        return self.positions.shape[1]

    def stopped_positions(self, s: int = -1) -> np.ndarray:
        return self.positions[s][~self.moving[s] & self.alive[s]]


@nb.njit(parallel=True, cache=True)
def _hybrid_step(space, mode, D, dt, X, moving, alive, q, lo, hi, rng_states, bounds, flips, stats):
    """Switch with probability 1 - exp(-q dt), then move the moving agents one exact-flow step."""
    N, d = X.shape
    sq = D * np.sqrt(2.0 * dt)
    for ch in nb.prange(bounds.shape[0] - 1):
        rs = rng_states[ch]
        x = np.empty(d)
        xp = np.empty(d)
        W = np.empty(d)
        tmp = np.empty(d)
        c = np.empty(d if space == EUCLIDEAN else 2)
        R = np.empty((3, 3))
        st = np.zeros(3, np.int64)
        stops = 0
        starts = 0
        for a in range(bounds[ch], bounds[ch + 1]):
            if not alive[a]:
                continue
            u = uniform(rs)
            if u < -np.expm1(-q[a] * dt):
                if moving[a]:
                    stops += 1
                else:
                    starts += 1
                moving[a] = not moving[a]
            if not moving[a]:
                continue
            for k in range(d):
                x[k] = X[a, k]
            for i in range(c.shape[0]):
                c[i] = sq * normal(rs)
            if space == EUCLIDEAN or space == HEISENBERG:
                velocity(space, x, c, W)
                if displace(space, mode, x, W, lo, hi, tmp, st):
                    alive[a] = False
                    moving[a] = False
                    continue
                for k in range(d):
                    X[a, k] = x[k]
            else:
                rotate_point(space, c, x, R, xp)
                nrm = np.sqrt(xp[0] * xp[0] + xp[1] * xp[1] + xp[2] * xp[2])
                for k in range(d):
                    X[a, k] = xp[k] / nrm
        flips[ch, 0] = stops
        flips[ch, 1] = starts
        stats[ch, 0] += st[0]
        stats[ch, 1] += st[1]


def estimate_density(X: np.ndarray, moving: np.ndarray, config: HybridConfig, geometry: str,
                     alive: np.ndarray | None = None) -> np.ndarray:
    """rho~ at every agent (eq. kern) from the stopped agents (default) or all agents (N_p = N)."""
    N = len(X)
    alive = np.ones(N, dtype=bool) if alive is None else alive
    src_mask = (~moving & alive) if config.density_from == "stopped" else alive
    src_idx = np.flatnonzero(src_mask)
    if src_idx.size == 0:
        return np.zeros(N)
    kde = BumpKDE(X[src_idx], config.eps, N, geometry)
    exclude = np.full(N, -1, dtype=np.int64)
    if not config.self_count:
        pos = np.full(N, -1, dtype=np.int64)
        pos[src_idx] = np.arange(src_idx.size)
        exclude = pos
    return kde(X, exclude)


def simulate_hybrid(space: Space, yd, x0, moving0, times, config: HybridConfig, streams: Streams | None = None,
                    progress: bool | None = None) -> HybridRun:
    """Run the switching diffusion from positions ``x0`` (N, d) and states ``moving0`` (N,) bool.

    ``yd`` is the target density, a function of points (e.g. a repro.targets.UnionTarget) with
    values for the space's reference measure (Lebesgue on the boxes; on S^2 the area or the
    normalized area, as ``space.volume`` says).
    """
    step = stepper(space)
    if step.kde is None or step.family not in ("box", "rotation"):
        runs_on = sorted(c for c, s in STEPPERS.items() if s.kde is not None)
        raise ReproInputError(f"the switching diffusion runs on {', '.join(runs_on)}; got {space.name!r}")
    geometry = step.kde
    # rho~ is a density for the space's reference measure: the kernel is normalized for the unnormalized
    # measure (the area on S^2), so it is scaled by 4 pi / |S^2| on the sphere (by 1 on the boxes)
    scale = space.unnormalized_volume / space.volume
    d = space.ambient_dim
    if d != 3:
        raise ReproInputError(f"the kernel estimate works in 3 coordinates; the space has {d}")
    X = np.ascontiguousarray(as_float_array("initial positions", x0).copy())
    if X.ndim != 2 or X.shape[1] != d or len(X) < 1:
        raise ReproInputError(f"initial positions must have shape (N, {d}) with N >= 1; got {X.shape}")
    if not np.all(space.contains(X)):
        raise ReproInputError(f"{int((~space.contains(X)).sum())} initial position(s) lie outside the space")
    moving = np.array(moving0, dtype=np.bool_).reshape(-1)
    if moving.shape != (len(X),):
        raise ReproInputError(f"initial states must have one entry per agent; got shape {moving.shape}")
    ts = time_grid(times, "snapshot times", strict=False)
    steps = whole_steps(ts, config.dt)
    yd_at = _target(yd, X)
    if step.family == "box":
        lo, hi = np.asarray(space.lo, float), np.asarray(space.hi, float)
    else:
        lo = hi = np.zeros(3)
    N = len(X)
    streams = streams or Streams(0, ("hybrid",))
    rng_states = streams.chunk_states(N, "hybrid")
    bounds = chunk_bounds(N)
    flips = np.zeros((bounds.size - 1, 2), dtype=np.int64)
    stats = np.zeros((bounds.size - 1, 2), dtype=np.int64)
    mode = BOUNDARIES[config.boundary]
    alive = np.ones(N, dtype=np.bool_)
    total = steps[-1]
    out = np.empty((ts.size, N, d))
    out_m = np.empty((ts.size, N), dtype=bool)
    out_a = np.empty((ts.size, N), dtype=bool)
    counts = np.empty(total + 1, dtype=np.int64)
    switches = np.zeros((total, 2), dtype=np.int64)
    counts[0] = int(moving.sum())
    done = 0
    with progress_bar(total * N, "hybrid agent-steps", progress) as bar:
        for s, target_step in enumerate(steps):
            while done < target_step:
                with np.errstate(under="ignore"):  # kernel tails near the support edge underflow harmlessly
                    rho = scale * estimate_density(X, moving, config, geometry, alive)
                z = rho - yd_at
                q = np.where(moving, config.r1(z), config.r2(z))
                if not np.all(np.isfinite(q)) or q.min() < 0:
                    raise ReproInputError("the switching rates r_i(rho~ - y^d) must be finite and >= 0")
                with threads_for(N):
                    _hybrid_step(step.kernel, mode, config.D, config.dt, X, moving, alive,
                                 np.ascontiguousarray(q, dtype=np.float64), lo, hi, rng_states, bounds, flips, stats)
                switches[done] = flips.sum(axis=0)
                yd_at = np.where(moving, _target(yd, X), yd_at) if moving.any() else yd_at
                done += 1
                counts[done] = int(moving.sum())
                bar.update(N)
            out[s] = X
            out_m[s] = moving
            out_a[s] = alive
    st = stats.sum(axis=0)
    return HybridRun(ts, out, out_m, out_a, counts, switches, config,
                     {"mirrors": int(st[0]), "clipped_steps": int(st[1]), "agent_steps": int(total * N)})


def _target(yd, X: np.ndarray) -> np.ndarray:
    if not callable(yd):
        raise ReproInputError(f"the target y^d must be a function of points; got {type(yd).__name__}")
    v = as_float_array("target y^d at the agents", yd(X))
    if v.shape != (len(X),):
        raise ReproInputError(f"the target must give one value per point; got shape {v.shape}")
    if v.min() < 0:
        raise ReproInputError(f"the target y^d must be a density (>= 0); its minimum is {v.min():.6g}")
    return v


__all__ = ["HybridConfig", "HybridRun", "simulate_hybrid", "estimate_density", "DENSITY_FROM"]
