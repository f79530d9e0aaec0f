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
from ..progress import progress_bar
from ..semilinear.reactions import Reaction, _signed_rate
from ..spaces import Space
from ..targets import UnionTarget
from ..timegrid import time_grid, whole_steps
from .codes import EUCLIDEAN, HEISENBERG, STEPPERS, stepper
from .coefficients import compile_target, f_value
from .compiling import compile_notice
from .kde import cell_list, cell_sums, normalization, search_radius
from .reflection import REFLECTIONS, velocity
from .rng import Streams, chunk_bounds
from .sde import displace, require_normalized_target, require_run_size, rotate_point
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
            if r._CODE == 0:
                raise ReproInputError(f"{name} ({type(r).__name__}) has no compiled formula r(z); the switching "
                                      "diffusion takes the reactions of repro.semilinear.reactions")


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
def _switch_and_move(space, mode, D, dt, X, moving, alive, q, lo, hi, rng_states, bounds, yd, yd_at, flips, stats):
    """Steps (2) and (3): switch with probability 1 - exp(-q dt), then move the moving agents one
    exact-flow step; y^d at a moved agent is re-evaluated when the kernels can (``yd[0] >= 0``)."""
    N, d = X.shape
    sq = D * np.sqrt(2.0 * dt)
    kind, params, centers, lut, scale = yd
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
            if kind >= 0:
                yd_at[a] = f_value(kind, params, centers, lut, X[a]) * scale
        flips[ch, 0] = stops
        flips[ch, 1] = starts
        stats[ch, 0] += st[0]
        stats[ch, 1] += st[1]


@nb.njit(cache=True)
def _density(X, moving, alive, from_all, self_count, r, eps, sphere, weight, scale, out):
    """Step (1): out = scale (weight sum_j K_eps(X_a, X_j)) at every agent (eq. kern, weight = c(eps) / N_p),
    over the stopped alive agents (or all alive ones), leaving out each agent's own term unless
    ``self_count``."""
    N = X.shape[0]
    idx = np.empty(N, np.int64)
    m = 0
    for a in range(N):
        if alive[a] and (from_all or not moving[a]):
            idx[m] = a
            m += 1
    if m == 0:
        out[:] = 0.0
        return
    src = np.empty((m, 3))
    exclude = np.full(N, -1, np.int64)
    for j in range(m):
        for k in range(3):
            src[j, k] = X[idx[j], k]
        if not self_count:
            exclude[idx[j]] = j
    sums = np.empty(N)
    # m == N: the queries are the sources
    cell_sums(cell_list(src, r, sphere), X, exclude, m == N, eps, sphere, sums)
    for a in range(N):
        out[a] = scale * (weight * sums[a])


@nb.njit(cache=True)
def _advance(steps, first, space, mode, D, dt, X, moving, alive, lo, hi, yd, yd_at, density, r1, r2, rng_states,
             bounds, flips, stats, counts, switches):
    """``steps`` Lie-splitting steps (module docstring), numbered from ``first``: step n records its
    stops and restarts in ``switches[n]`` and the moving count after it in ``counts[n + 1]``.
    Returns -1, or the number of the step whose rates r_i(rho~ - y^d) were negative or not finite
    (before it moved anything)."""
    N = X.shape[0]
    from_all, self_count, r, eps, sphere, weight, scale = density
    code1, p1 = r1
    code2, p2 = r2
    rho = np.empty(N)
    q = np.empty(N)
    for s in range(steps):
        _density(X, moving, alive, from_all, self_count, r, eps, sphere, weight, scale, rho)
        for a in range(N):
            z = rho[a] - yd_at[a]
            q[a] = _signed_rate(code1, z, p1) if moving[a] else _signed_rate(code2, z, p2)
            if not (np.isfinite(q[a]) and q[a] >= 0.0):
                return first + s
        _switch_and_move(space, mode, D, dt, X, moving, alive, q, lo, hi, rng_states, bounds, yd, yd_at, flips, stats)
        n = first + s
        switches[n, 0] = flips[:, 0].sum()
        switches[n, 1] = flips[:, 1].sum()
        cnt = 0
        for a in range(N):
            cnt += moving[a]
        counts[n + 1] = cnt
    return -1


def _rate_formula(r: Reaction) -> tuple[int, np.ndarray]:
    """(code, parameters) of r(z) for the compiled ``_signed_rate``."""
    return r._CODE, r._signed_params()


def _density_args(config: HybridConfig, geometry: str, n_agents: int, scale: float) -> tuple:
    """The arguments of ``_density``: sources, self term, search radius, eps, geometry, c(eps) / N_p, scale."""
    return (config.density_from == "all", config.self_count, search_radius(config.eps, geometry), config.eps,
            geometry == "sphere", normalization(config.eps, geometry) / n_agents, float(scale))


def _compiled_yd(yd, lo: np.ndarray, hi: np.ndarray) -> tuple:
    """y^d as the kernels evaluate it: (kind, params, centers, lut, scale) for a UnionTarget (balls or
    caps) or an object whose ``compiled_form()`` gives (a UnionTarget, scale); kind -1 (a Python
    function, evaluated between steps) otherwise."""
    scale = 1.0
    form = getattr(yd, "compiled_form", None)
    if callable(form):
        yd, scale = form()
    if isinstance(yd, UnionTarget):
        t = compile_target(yd, lo, hi, bounded_below=False)
        return t.kind, t.params, t.centers, t.lut, float(scale)
    return -1, np.zeros(1), np.zeros((0, 3)), np.zeros((1, 1), np.int32), 1.0


def estimate_density(X: np.ndarray, moving: np.ndarray, config: HybridConfig, geometry: str,
                     alive: np.ndarray | None = None) -> np.ndarray:
    """rho~ at every agent (eq. kern) from the stopped agents (default) or all agents (N_p = N)."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    N = len(X)
    alive = np.ones(N, dtype=np.bool_) if alive is None else np.asarray(alive, dtype=np.bool_)
    out = np.empty(N)
    with threads_for(N * 32):
        _density(X, np.asarray(moving, dtype=np.bool_), alive, *_density_args(config, geometry, N, 1.0), out)
    return out


def simulate_hybrid(space: Space, yd, x0, moving0, times, config: HybridConfig, streams: Streams | None = None,
                    progress: bool | None = None) -> HybridRun:
    """Run the switching diffusion from positions ``x0`` (N, d) and states ``moving0`` (N,) bool.

    ``yd`` is the target density, a function of points (e.g. a repro.targets.UnionTarget) with
    values for the space's reference measure (Lebesgue on the boxes; on S^2 the area or the
    normalized area, as ``space.volume`` says).  A target the kernels can evaluate (see
    ``_compiled_yd``) lets every step between two snapshot times run in one compiled call; any
    other function of points is called after every step.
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
    # the positions and states at every snapshot, the moving count and switches of every step, and per agent the
    # kernel estimate's scratch (sources, cells, sums, rates)
    require_run_size("simulate_hybrid", len(X), float(steps[-1]), ts.size, d, per_agent=256.0,
                     extra_bytes=24.0 * float(steps[-1]))
    require_normalized_target(yd, space, "the target y^d")
    yd_at = _target(yd, X)
    if step.family == "box":
        lo, hi = np.asarray(space.lo, float), np.asarray(space.hi, float)
    else:
        lo = hi = np.zeros(3)
    yd_c = _compiled_yd(yd, lo, hi)
    N = len(X)
    density = _density_args(config, geometry, N, scale)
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
    rates = _rate_formula(config.r1), _rate_formula(config.r2)
    done = 0
    compile_notice("hybrid", (_advance,), show=progress is not False)
    with progress_bar(total * N, "hybrid agent-steps", progress) as bar:
        for s, target_step in enumerate(steps):
            while done < target_step:
                n = target_step - done if yd_c[0] >= 0 else 1
                with threads_for(N * 32):
                    bad = _advance(n, done, step.kernel, mode, config.D, config.dt, X, moving, alive, lo, hi, yd_c,
                                   yd_at, density, *rates, rng_states, bounds, flips, stats, counts, switches)
                if bad >= 0:
                    raise ReproInputError(f"the switching rates r_i(rho~ - y^d) must be finite and >= 0; "
                                          f"they are not at step {bad} (t = {bad * config.dt:g})")
                if yd_c[0] < 0 and moving.any():
                    yd_at = np.where(moving, _target(yd, X), yd_at)
                done += n
                bar.update(n * N)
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
