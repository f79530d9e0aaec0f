"""The reflected Stratonovich SDE of eq. (SDEhol) on the box spaces, by exact flows.

    dZ = sum_i u_i(Z) X_i dt + sqrt(2) sum_i v(Z) X_i o dW_i  + reflection,

with (u, v) from a feedback law and a target f (``repro.particles.coefficients``); the forward
operator is -D^2 A_a^b with a = 1/f.  Section V uses b = a: u = 0, v = D / y^d.

**One step** (Wong-Zakai without ODE error).  Draw c_i = sqrt(2 dt) xi_i, xi_i ~ N(0, 1), hold
v constant at a value v*, and follow the exact flow of sum_i (v* c_i + u_i dt) X_i for unit
time.  For the box spaces this flow is a straight segment (Brockett: x_1 += c_1, x_2 += c_2,
x_3 += x_1 c_2 - x_2 c_1 with the old x_1, x_2), reflected at the faces by
``repro.particles.reflection``.  The schemes differ in v*:

* ``"heun"`` (default): v* = (v(x) + v(x~)) / 2, x~ the end of the predictor step with v(x);
* ``"midpoint"``: v* = v(x^), x^ the end of a half predictor step;
  (both predictors follow the reflected path, so v is read where the agent actually goes;)
* ``"drift"``: v* = v(x) plus the explicit Stratonovich drift dt v(x) X_i v(x) in control i;
* ``"exact"`` (piecewise-constant targets, e.g. the Brockett balls): v is held constant on each
  piece of the step between crossings of a ball surface, the crossings being located exactly on
  the straight flow line.  This is the exact solution of the Wong-Zakai ODE
  dx/dt = v(x) sum_i c_i X_i(x).  Since every X_i is divergence-free, the measure f dx = dx / v
  is invariant under that flow for every c (a time change by 1/v of a volume-preserving flow),
  so away from the box faces the step leaves y^d exactly invariant, for any dt.
* ``"ito"``: v* = v(x), the start value.  This is the Ito reading: the drift sum_i v X_i(v) X_i
  is missing and the swarm settles to f^2 / int f^2 instead of f (b = a).  A negative control.

**S^2 and SO(3)** (``repro.spaces.sphere``, ``repro.spaces.so3``): the exact flow of
v* (c_1 X_1 + c_2 X_2) is multiplication by exp(v* (c_1 B_1 + c_2 B_2)), the rotation by the
angle v* |c| about v* (c_1 e_3 + c_2 e_2) (Rodrigues formula); points of S^2 are rotated
(x -> R x), rotations of SO(3) are multiplied on the left (A -> R A, the paper's formula: the
right-invariant fields, ``convention="right-invariant"``) or on the right (A -> A R, the
left-invariant fields).  The stepper is chosen by the space's named code
(``Space.code`` -> ``repro.particles.codes.STEPPERS``).  There is no boundary.  The same schemes
apply (the rotation is exact, so only v* matters); ``"exact"`` is for the boxes only.

The time loop runs inside one compiled call per block of steps; agents are split into chunks
with one random stream each (``repro.particles.rng``) and every chunk advances step by step in a
fixed order, so the same seed gives the same paths for any thread count and any block size.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import numba as nb
import numpy as np

from ..errors import (ReproInputError, as_float_array, require_choice, require_memory, require_positive_scalar,
                      require_steps, require_unit_mass)
from ..spaces import CoordinateBox, Space, Sphere
from ..targets import CosineTarget, FunctionTarget, GridTarget, UnionTarget, accepted_targets
from ..timegrid import time_grid, whole_steps
from .compiling import compile_notice
from .codes import EUCLIDEAN, HEISENBERG, SO3_RIGHT_INVARIANT, SPHERE, Stepper, stepper
from .coefficients import (KIND_BALLS, KIND_CONSTANT, compile_target, dv_df, f3, f_gradient, f_value,
                           law_code, u_factor, v_of_f, ball_index)
from .reflection import (MAX_REFLECTIONS, REFLECTIONS, absorbed, advance, clip, first_face, inside,
                         land_on_face, mirror, velocity)
from .rng import Streams, chunk_bounds
from .threads import threads_for
from .xoshiro import normal, step_normal

SCHEMES = {"heun": 0, "midpoint": 1, "drift": 2, "exact": 3, "ito": 4}
BOUNDARIES = {**REFLECTIONS, "absorb": 3}


#: the step ratio v_max sqrt(2 dt) / L (L: ``Space.step_scale``) above which ``simulate`` warns.
#: Measured with the Heun scheme, 20,000 agents drawn from the smooth target of the stationarity
#: checks and run to T: the L1 distance of their histogram to the target exceeds the sampling
#: floor by 7-14% at r = 0.44-0.63 on the Brockett and Euclidean boxes (by -3 to 5%, the noise, at
#: r <= 0.31), and on S^2 (8 x 4 cells, whose noise is 7-19% at r <= 0.40) by 80% at r = 0.56.
STEP_RATIO_WARN = 0.4


class StepBiasWarning(UserWarning):
    """The particle step is long against the space: the time-step bias is measurable."""


def warn_if_steps_are_long(space: Space, config: "SDEConfig", law: int, tgt, X: np.ndarray) -> float:
    """The step ratio r = v_max sqrt(2 dt) / L, with v_max = v at the smallest f among the agents and
    2000 uniform points; warns (StepBiasWarning) when r > STEP_RATIO_WARN and returns r."""
    probe = np.concatenate([X[:10_000], space.sample_uniform(np.random.default_rng(0), 2000)])
    fmin = float(np.min(tgt.density(probe)))
    vmax = v_of_f(law, config.D, fmin) if fmin > 0 else np.inf
    r = float(vmax * np.sqrt(2.0 * config.dt) / space.step_scale)
    if r > STEP_RATIO_WARN:
        import warnings

        warnings.warn(f"the particle step v sqrt(2 dt) = {vmax * np.sqrt(2.0 * config.dt):.3g} is {r:.2f} of the "
                      f"{space.name} space's scale L = {space.step_scale:.3g}; above {STEP_RATIO_WARN} the time-step "
                      f"bias is measurable: take dt <= {config.dt * (STEP_RATIO_WARN / r) ** 2:.3g}",
                      StepBiasWarning, stacklevel=3)
    return r


@dataclass(frozen=True)
class SDEConfig:
    """Step ``dt``, diffusion scale ``D``, feedback ``law``, ``scheme``, ``boundary`` rule, driven fields."""

    dt: float
    D: float = 1.0
    law: str = "diffusion"
    scheme: str = "heun"
    boundary: str = "conormal"
    #: ``"first"`` drives X_1 only (its brackets do not span: a negative control of thm:stablin)
    fields: str = "all"

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", require_positive_scalar("dt", self.dt))
        object.__setattr__(self, "D", require_positive_scalar("diffusion scale D", self.D))
        require_choice("scheme", self.scheme, SCHEMES)
        require_choice("boundary rule", self.boundary, BOUNDARIES)
        require_choice("driven fields", self.fields, ("all", "first"))


@dataclass
class SDERun:
    """Positions at the snapshot times; ``alive`` is False for agents absorbed at the boundary."""

    times: np.ndarray
    positions: np.ndarray  # (snapshots, N, d)
    alive: np.ndarray  # (snapshots, N) bool
    config: SDEConfig
    stats: dict = field(default_factory=dict)

    @property
    def n_agents(self) -> int:
        return self.positions.shape[1]


def target_mass(target, space: Space) -> float | None:
    """int f dmu over ``space`` for a target whose integral is known exactly, else None.

    Exact for a UnionTarget of disjoint balls on a box (ball-box intersections), of caps on S^2, a
    CosineTarget on a box, and an object whose ``compiled_form()`` gives (one of those, a scale).
    A ball target whose every ball lies outside the box is refused here with its own line.
    """
    scale = 1.0
    form = getattr(target, "compiled_form", None)
    if callable(form):
        target, scale = form()
    if isinstance(target, UnionTarget) and (target.kind == "ball") != isinstance(space, CoordinateBox):
        raise ReproInputError(f"a target of {target.kind}s is not a density on the {space.name} space (balls are for "
                              "the boxes, caps for S^2); give a target made for this space")
    if isinstance(target, UnionTarget) and target.kind == "ball" and isinstance(space, CoordinateBox):
        from .ensemble import ball_box_volume

        if len(target.centers[0]) != space.ambient_dim:
            return None
        inside = [ball_box_volume(c, target.radius, space.lo, space.hi) for c in target.centers]
        if max(inside) == 0.0:
            raise ReproInputError(f"every ball of the target (radius {target.radius:g}, the first at "
                                  f"{tuple(float(v) for v in target.centers[0])}) lies outside the box "
                                  f"{space.lo} to {space.hi}; give a target inside the space")
        return float(scale * target.c * (sum(inside) + target.floor * space.volume))
    if isinstance(target, UnionTarget) and target.kind == "cap" and isinstance(space, Sphere):
        area = target.c * (target.support_volume + target.floor * 4.0 * np.pi)  # for the area measure
        return float(scale * area * space.volume / space.unnormalized_volume)
    if isinstance(target, CosineTarget) and isinstance(space, CoordinateBox) and len(target.lo) == space.ambient_dim:
        tlo, thi = np.asarray(target.lo), np.asarray(target.hi)
        lo, hi = np.asarray(space.lo), np.asarray(space.hi)
        k = np.pi * np.asarray(target.modes) / (thi - tlo)
        prod = 1.0
        for j in range(len(lo)):
            a, b = lo[j] - tlo[j], hi[j] - tlo[j]
            prod *= (b - a) if k[j] == 0 else (np.sin(k[j] * b) - np.sin(k[j] * a)) / k[j]
        return float(scale * (space.volume + target.alpha * prod) / target.volume)
    return None


def require_normalized_target(target, space: Space, name: str = "the target") -> None:
    """Refuse a target of known integral (:func:`target_mass`) whose mass over ``space`` is not 1."""
    mass = target_mass(target, space)
    if mass is not None:
        require_unit_mass(name, mass, rtol=1e-9, what=f"the {space.name} space")


def run_bytes(n_agents: int, snapshots: int, d: int, per_agent: float = 64.0) -> float:
    """Bytes a particle run holds: the positions at each snapshot, the state, and ``per_agent`` of scratch."""
    return float(n_agents) * (8.0 * d * (snapshots + 2) + 2.0 * snapshots + per_agent)


def require_run_size(what: str, n_agents: int, steps: float, snapshots: int, d: int, per_agent: float = 64.0,
                     extra_bytes: float = 0.0) -> None:
    """Refuse a particle run whose agent-steps or memory exceed the budgets (before anything is allocated)."""
    require_steps(f"{what}: {n_agents} agents x {steps:.6g} time steps", float(n_agents) * steps,
                  "take fewer agents or a shorter horizon")
    require_memory(f"{what}: {n_agents} agents x {snapshots} snapshots of {d} coordinates",
                   run_bytes(n_agents, snapshots, d, per_agent) + extra_bytes, "take fewer agents or fewer snapshots")


def space_code(space: Space) -> int:
    """The compiled kernels' constant of the stepper of ``space.code`` (``repro.particles.codes``)."""
    return stepper(space).kernel


# ------------------------------------------------------------------ compiled step ----

@nb.njit(cache=True, inline="always")
def field_dot(space, x, i, g):
    """X_i(x) . g."""
    if space == HEISENBERG:
        if i == 0:
            return g[0] - x[1] * g[2]
        return g[1] + x[0] * g[2]
    return g[i]


@nb.njit(cache=True)
def _exit_time(x, V, ctr, b_idx, R2):
    """Flow parameter at which x + tau V leaves ball b_idx (x inside or on its surface)."""
    a = 0.0
    b = 0.0
    cc = -R2
    for k in range(x.shape[0]):
        p = x[k] - ctr[b_idx, k]
        a += V[k] * V[k]
        b += p * V[k]
        cc += p * p
    if a <= 0.0:
        return np.inf
    if cc > 0.0:
        cc = 0.0
    disc = np.sqrt(b * b - a * cc)
    if b > 0.0:
        return -cc / (b + disc)
    return (disc - b) / a


@nb.njit(cache=True)
def _entry_time(x, V, ctr, skip, R2):
    """(tau, j): first entry of x + tau V into a ball other than ``skip`` (tau = inf if none)."""
    best = np.inf
    jb = -1
    a = 0.0
    for k in range(x.shape[0]):
        a += V[k] * V[k]
    if a <= 0.0:
        return best, jb
    for j in range(ctr.shape[0]):
        if j == skip:
            continue
        b = 0.0
        cc = -R2
        for k in range(x.shape[0]):
            p = x[k] - ctr[j, k]
            b += p * V[k]
            cc += p * p
        if b >= 0.0:
            continue
        disc = b * b - a * cc
        if disc <= 0.0:
            continue
        t = cc / (np.sqrt(disc) - b) if cc > 0.0 else 0.0
        if t < best:
            best = t
            jb = j
    return best, jb


@nb.njit(cache=True)
def step_exact(space, mode, D, x, c, V, region, lo, hi, params, ctr, tmp, stats):
    """One exact Wong-Zakai step for a piecewise-constant v (ball target, law b = a).

    ``region`` is the ball holding x (or -1); returns the new region.  v = D / f is
    D / (c (1 + floor)) inside a ball and D / (c floor) outside.
    """
    d = x.shape[0]
    velocity(space, x, c, V)
    v_in = D / (params[0] * (1.0 + params[1]))
    v_out = D / (params[0] * params[1])
    R2 = params[2] * params[2]
    budget = 1.0
    last = -1
    for _ in range(4 * MAX_REFLECTIONS):
        v = v_in if region >= 0 else v_out
        lim = budget * v
        # ball event
        if region >= 0:
            s = 0.0
            for k in range(d):
                t = x[k] + lim * V[k] - ctr[region, k]
                s += t * t
            tb = np.inf if s < R2 else _exit_time(x, V, ctr, region, R2)
            jb = region
        else:
            tb, jb = _entry_time(x, V, ctr, last, R2)
        # face event
        for k in range(d):
            tmp[k] = x[k] + lim * V[k]
        inb = True
        for k in range(d):
            if tmp[k] < lo[k] or tmp[k] > hi[k]:
                inb = False
        if inb:
            tf, kf = np.inf, -1
        else:
            tf, kf = first_face(x, V, lo, hi, lim)
        if tb >= lim and tf >= lim:
            for k in range(d):
                x[k] = tmp[k]
            return region
        if tf <= tb:
            for k in range(d):
                x[k] += tf * V[k]
            land_on_face(x, V, lo, hi, kf)
            clip(x, lo, hi)
            budget -= tf / v
            mirror(space, mode, x, kf, V)
            stats[0] += 1
            last = -1
        else:
            for k in range(d):
                x[k] += tb * V[k]
            budget -= tb / v
            stats[2] += 1
            if region >= 0:
                last = region
                region = -1
            else:
                region = jb
        if budget <= 0.0:
            return region
    clip(x, lo, hi)
    stats[1] += 1
    return region


@nb.njit(cache=True)
def step_box(scheme, space, mode, law, D, dt, x, xi, c, W, tmp, grad, kind, params, ctr, lut, lo, hi, stats):
    """The displacement W of one step of eq. (SDEhol) from x, given standard normals xi.

    The agent then moves along x + tau W, tau in [0, 1], with the boundary rule.
    """
    d = x.shape[0]
    m = xi.shape[0]
    sq = np.sqrt(2.0 * dt)
    f0 = f_value(kind, params, ctr, lut, x)
    v0 = v_of_f(law, D, f0)
    need_grad = (law != 0) or (scheme == 2)
    uf = u_factor(law, D, f0)
    if need_grad:
        f_gradient(kind, params, x, grad)
    # c holds v* c_i + u_i dt; start with the predictor v(x)
    for i in range(m):
        c[i] = v0 * sq * xi[i]
        if law != 0:
            c[i] += dt * uf * field_dot(space, x, i, grad)
    if scheme == 0 or scheme == 1:
        velocity(space, x, c, W)
        h = 1.0 if scheme == 0 else 0.5
        for k in range(d):
            tmp[k] = x[k] + h * W[k]
        if mode != 3 and not inside(tmp, lo, hi):  # follow the reflected path
            for k in range(d):
                tmp[k] = x[k]
                W[k] *= h
            advance(space, mode, tmp, W, 1.0, lo, hi, grad, stats)
        v1 = v_of_f(law, D, f_value(kind, params, ctr, lut, tmp))
        vs = 0.5 * (v0 + v1) if scheme == 0 else v1
        for i in range(m):
            c[i] += (vs - v0) * sq * xi[i]
    elif scheme == 2:
        dvf = dv_df(law, D, f0)
        for i in range(m):
            c[i] += dt * v0 * dvf * field_dot(space, x, i, grad)
    velocity(space, x, c, W)


@nb.njit(cache=True)
def displace(space, mode, x, W, lo, hi, tmp, stats):
    """Move x along x + tau W, tau in [0, 1], with the boundary rule ``mode``.

    Returns True, x unchanged, when the absorbing rule (mode 3) removes the agent (the segment
    leaves the box); else x is moved (reflected at the faces by ``advance``) and False returned.
    """
    if mode == 3:
        if absorbed(x, W, 1.0, lo, hi, tmp):
            return True
        for k in range(x.shape[0]):
            x[k] += W[k]
    else:
        advance(space, mode, x, W, 1.0, lo, hi, tmp, stats)
    return False


@nb.njit(cache=True)
def _run_box_fast(space, mode, scheme, D, sq, nsteps, X, alive, a0, a1, kind, params, ctr, lut, lo, hi, rs, st,
                  st_pred, nfields):
    """``nsteps`` steps of agents a0 .. a1 - 1 on scalars, the common case of ``_run_box`` (law b = a, a Heun,
    midpoint or Ito step, a reflecting box), with the stream ``rs`` held in registers; the fields from
    ``nfields`` on are not driven (their normals are drawn, as by the general step, and set to 0)."""
    h = 1.0 if scheme == 0 else 0.5
    lo0, lo1, lo2 = lo[0], lo[1], lo[2]
    hi0, hi1, hi2 = hi[0], hi[1], hi[2]
    x = np.empty(3)
    W = np.empty(3)
    tmp = np.empty(3)
    s0, s1, s2, s3 = rs[0], rs[1], rs[2], rs[3]
    for _n in range(nsteps):
        for a in range(a0, a1):
            if not alive[a]:
                continue
            x0 = X[a, 0]
            x1 = X[a, 1]
            x2 = X[a, 2]
            g0, s0, s1, s2, s3 = step_normal(s0, s1, s2, s3)
            g1, s0, s1, s2, s3 = step_normal(s0, s1, s2, s3)
            g2 = 0.0
            if space == EUCLIDEAN:
                g2, s0, s1, s2, s3 = step_normal(s0, s1, s2, s3)
                if nfields < 3:
                    g2 = 0.0
            if nfields < 2:
                g1 = 0.0
            v = v_of_f(0, D, f3(kind, params, ctr, lut, x0, x1, x2)) if kind != 0 else D
            if scheme != 4 and kind != 0:
                s = h * v * sq
                if space == HEISENBERG:
                    p0 = x0 + s * g0
                    p1 = x1 + s * g1
                    p2 = x2 + s * (x0 * g1 - x1 * g0)
                else:
                    p0 = x0 + s * g0
                    p1 = x1 + s * g1
                    p2 = x2 + s * g2
                if not (lo0 <= p0 <= hi0 and lo1 <= p1 <= hi1 and lo2 <= p2 <= hi2):
                    # the predictor follows the reflected path, so v is read where the agent goes
                    x[0] = x0
                    x[1] = x1
                    x[2] = x2
                    W[0] = p0 - x0
                    W[1] = p1 - x1
                    W[2] = p2 - x2
                    advance(space, mode, x, W, 1.0, lo, hi, tmp, st_pred)
                    p0 = x[0]
                    p1 = x[1]
                    p2 = x[2]
                v1 = v_of_f(0, D, f3(kind, params, ctr, lut, p0, p1, p2))
                v = 0.5 * (v + v1) if scheme == 0 else v1
            s = v * sq
            w0 = s * g0
            w1 = s * g1
            w2 = s * (x0 * g1 - x1 * g0) if space == HEISENBERG else s * g2
            y0 = x0 + w0
            y1 = x1 + w1
            y2 = x2 + w2
            if lo0 <= y0 <= hi0 and lo1 <= y1 <= hi1 and lo2 <= y2 <= hi2:
                X[a, 0] = y0
                X[a, 1] = y1
                X[a, 2] = y2
                continue
            x[0] = x0
            x[1] = x1
            x[2] = x2
            W[0] = w0
            W[1] = w1
            W[2] = w2
            advance(space, mode, x, W, 1.0, lo, hi, tmp, st)
            X[a, 0] = x[0]
            X[a, 1] = x[1]
            X[a, 2] = x[2]
    rs[0], rs[1], rs[2], rs[3] = s0, s1, s2, s3


@nb.njit(parallel=True, cache=True)
def _run_box(space, mode, scheme, law, D, dt, nsteps, X, alive, region, lo, hi, kind, params, ctr, lut, rng_states,
             bounds, stats, nfields, fast_paths):
    N, d = X.shape
    m = 2 if space == HEISENBERG else d
    sq = np.sqrt(2.0 * dt)
    # the common case runs on scalars: law b = a, a Heun / midpoint / Ito step, a reflecting box
    fast = fast_paths and law == 0 and (scheme == 0 or scheme == 1 or scheme == 4) and mode != 3
    for ch in nb.prange(bounds.shape[0] - 1):
        rs = rng_states[ch]
        a0 = bounds[ch]
        a1 = bounds[ch + 1]
        x = np.empty(d)
        xi = np.empty(m)
        c = np.empty(m)
        W = np.empty(d)
        tmp = np.empty(d)
        grad = np.empty(d)
        st = np.zeros(3, np.int64)
        st_pred = np.zeros(3, np.int64)
        if fast:
            _run_box_fast(space, mode, scheme, D, sq, nsteps, X, alive, a0, a1, kind, params, ctr, lut, lo, hi, rs, st,
                          st_pred, nfields)
        else:
            for _n in range(nsteps):
                for a in range(a0, a1):
                    if not alive[a]:
                        continue
                    for k in range(d):
                        x[k] = X[a, k]
                    for i in range(m):
                        xi[i] = normal(rs)
                    for i in range(nfields, m):
                        xi[i] = 0.0
                    if scheme == 3:
                        if region[a] == -2:
                            region[a] = ball_index(params, ctr, lut, x) if kind == 1 else -1
                        if kind == 1:
                            for i in range(m):
                                c[i] = sq * xi[i]
                            r = region[a]
                            # inside ball r: accept the step if it ends in the ball and the box
                            if r >= 0 and fast_paths:
                                vin = D / (params[0] * (1.0 + params[1]))
                                velocity(space, x, c, W)
                                e0 = x[0] + vin * W[0] - ctr[r, 0]
                                e1 = x[1] + vin * W[1] - ctr[r, 1]
                                e2 = x[2] + vin * W[2] - ctr[r, 2]
                                if e0 * e0 + e1 * e1 + e2 * e2 < params[2] * params[2]:
                                    for k in range(d):
                                        tmp[k] = x[k] + vin * W[k]
                                    if inside(tmp, lo, hi):
                                        for k in range(d):
                                            X[a, k] = tmp[k]
                                        continue
                            region[a] = step_exact(space, mode, D, x, c, W, region[a], lo, hi, params, ctr, tmp, st)
                        else:
                            for i in range(m):
                                c[i] = D * sq * xi[i]
                            velocity(space, x, c, W)
                            advance(space, mode, x, W, 1.0, lo, hi, tmp, st)
                    else:
                        step_box(scheme, space, mode, law, D, dt, x, xi, c, W, tmp, grad, kind, params, ctr, lut, lo,
                                 hi, st_pred)
                        if displace(space, mode, x, W, lo, hi, tmp, st):
                            alive[a] = False
                            continue
                    for k in range(d):
                        X[a, k] = x[k]
        for j in range(3):
            stats[ch, j] += st[j]


# ----------------------------------------------------------- S^2 and SO(3) steps ----

@nb.njit(cache=True, inline="always")
def rodrigues(w0, w1, w2, R):
    """R = exp([w]_x), the rotation by |w| about w."""
    th = np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if th < 1e-8:
        a = 1.0 - th * th / 6.0
        b = 0.5 - th * th / 24.0
    else:
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / (th * th)
    # K = [w]_x ; R = I + a K + b K^2,  K^2 = w w^T - |w|^2 I
    R[0, 0] = 1.0 + b * (w0 * w0 - th * th)
    R[1, 1] = 1.0 + b * (w1 * w1 - th * th)
    R[2, 2] = 1.0 + b * (w2 * w2 - th * th)
    R[0, 1] = -a * w2 + b * w0 * w1
    R[1, 0] = a * w2 + b * w0 * w1
    R[0, 2] = a * w1 + b * w0 * w2
    R[2, 0] = -a * w1 + b * w0 * w2
    R[1, 2] = -a * w0 + b * w1 * w2
    R[2, 1] = a * w0 + b * w1 * w2


@nb.njit(cache=True, inline="always")
def rotate_point(space, c, x, R, out):
    """out = exp(c_1 B_1 + c_2 B_2) applied to x (S^2: R x; SO(3): R A or A R)."""
    rodrigues(0.0, c[1], c[0], R)  # c_1 B_1 + c_2 B_2 = [c_1 e_3 + c_2 e_2]_x
    if space == SPHERE:
        for i in range(3):
            out[i] = R[i, 0] * x[0] + R[i, 1] * x[1] + R[i, 2] * x[2]
    elif space == SO3_RIGHT_INVARIANT:
        for i in range(3):
            for j in range(3):
                out[3 * i + j] = R[i, 0] * x[j] + R[i, 1] * x[3 + j] + R[i, 2] * x[6 + j]
    else:
        for i in range(3):
            for j in range(3):
                out[3 * i + j] = x[3 * i] * R[0, j] + x[3 * i + 1] * R[1, j] + x[3 * i + 2] * R[2, j]


@nb.njit(cache=True, inline="always")
def manifold_field_dot(space, x, i, g):
    """X_i(x) . g for X_1 = B_1 x, X_2 = B_2 x (S^2) or B_i A / A B_i (SO(3), flat rows)."""
    # B1 = [e3]_x, B2 = [e2]_x as (row, col, value) triples
    s = 0.0
    if space == SPHERE:
        if i == 0:  # B1 x = (-x2, x1, 0)
            return -x[1] * g[0] + x[0] * g[1]
        return x[2] * g[0] - x[0] * g[2]  # B2 x = (x3, 0, -x1)
    for r in range(3):
        for col in range(3):
            if space == SO3_RIGHT_INVARIANT:  # (B A)_{r col} = sum_k B[r,k] A[k,col]
                if i == 0:
                    v = -x[3 + col] if r == 0 else (x[col] if r == 1 else 0.0)
                else:
                    v = x[6 + col] if r == 0 else (-x[col] if r == 2 else 0.0)
            else:  # (A B)_{r col} = sum_k A[r,k] B[k,col]
                if i == 0:
                    v = x[3 * r + 1] if col == 0 else (-x[3 * r] if col == 1 else 0.0)
                else:
                    v = -x[3 * r + 2] if col == 0 else (x[3 * r] if col == 2 else 0.0)
            s += v * g[3 * r + col]
    return s


@nb.njit(cache=True)
def step_manifold(scheme, space, law, D, dt, x, xi, c, xp, grad, R, kind, params, ctr, lut):
    """One step of eq. (SDEhol) on S^2 or SO(3) from x, given standard normals xi: the end point
    xp = exp(sum_i (v* sqrt(2 dt) xi_i + u_i dt) B_i) acting on x, with v* of the scheme."""
    sq = np.sqrt(2.0 * dt)
    f0 = f_value(kind, params, ctr, lut, x)
    v0 = v_of_f(law, D, f0)
    uf = u_factor(law, D, f0)
    if law != 0 or scheme == 2:
        f_gradient(kind, params, x, grad)
    for i in range(2):
        c[i] = v0 * sq * xi[i]
        if law != 0:
            c[i] += dt * uf * manifold_field_dot(space, x, i, grad)
    if scheme == 0 or scheme == 1:
        h = 1.0 if scheme == 0 else 0.5
        c0, c1 = c[0], c[1]
        c[0] = h * c0
        c[1] = h * c1
        rotate_point(space, c, x, R, xp)
        c[0] = c0
        c[1] = c1
        v1 = v_of_f(law, D, f_value(kind, params, ctr, lut, xp))
        vs = 0.5 * (v0 + v1) if scheme == 0 else v1
        for i in range(2):
            c[i] += (vs - v0) * sq * xi[i]
    elif scheme == 2:
        dvf = dv_df(law, D, f0)
        for i in range(2):
            c[i] += dt * v0 * dvf * manifold_field_dot(space, x, i, grad)
    rotate_point(space, c, x, R, xp)
    if space == SPHERE:  # keep |x| = 1 to rounding
        nrm = np.sqrt(xp[0] * xp[0] + xp[1] * xp[1] + xp[2] * xp[2])
        for k in range(3):
            xp[k] /= nrm


@nb.njit(parallel=True, cache=True)
def _run_manifold(space, scheme, law, D, dt, nsteps, X, kind, params, ctr, lut, rng_states, bounds, nfields):
    N, d = X.shape
    for ch in nb.prange(bounds.shape[0] - 1):
        rs = rng_states[ch]
        x = np.empty(d)
        xp = np.empty(d)
        grad = np.empty(d)
        xi = np.empty(2)
        c = np.empty(2)
        R = np.empty((3, 3))
        for _n in range(nsteps):
            for a in range(bounds[ch], bounds[ch + 1]):
                for k in range(d):
                    x[k] = X[a, k]
                xi[0] = normal(rs)
                xi[1] = normal(rs) if nfields > 1 else 0.0
                step_manifold(scheme, space, law, D, dt, x, xi, c, xp, grad, R, kind, params, ctr, lut)
                for k in range(d):
                    X[a, k] = xp[k]


def _advance_block(step: Stepper, mode, scheme, law, config, n, X, alive, region, lo, hi, tgt, rng_states, bounds,
                   stats, fast_paths):
    """n steps of every agent (one compiled call of the stepper's family)."""
    nf = 1 if config.fields == "first" else 1 << 20
    if step.family == "box":
        _run_box(step.kernel, mode, scheme, law, config.D, config.dt, n, X, alive, region, lo, hi, tgt.kind, tgt.params,
                 tgt.centers, tgt.lut, rng_states, bounds, stats, nf, fast_paths)
    elif step.run is None:
        _run_manifold(step.kernel, scheme, law, config.D, config.dt, n, X, tgt.kind, tgt.params, tgt.centers, tgt.lut,
                      rng_states, bounds, nf)
    else:
        step.run(scheme, law, config.D, config.dt, n, X, tgt.kind, tgt.params, tgt.centers, tgt.lut, rng_states, bounds,
                 nf)


def simulate(space: Space, x0, times, config: SDEConfig, target=None, streams: Streams | None = None,
             progress: bool | None = None, fast_paths: bool = True) -> SDERun:
    """Positions of the agents started at ``x0`` (N, d) at each time in ``times`` (multiples of dt).

    ``target`` is None (f = 1, a = b = 1); on the boxes a UnionTarget of balls (Section V), a
    CosineTarget, or your own density: a GridTarget or a FunctionTarget (evaluated in the compiled
    kernel through its grid, ``repro.targets``); on S^2 a UnionTarget of caps or a ZonalTarget; on
    SO(3) a So3DiagonalTarget (all with a floor: v = D / y^d needs y^d > 0).  ``fast_paths=False``
    sends every box agent through the general steps (``step_box``, ``step_exact``) that the scalar
    fast paths specialize, with the same draws.
    """
    from ..progress import progress_bar

    step = stepper(space)
    boxed = step.family == "box"
    X = as_float_array("initial positions", x0)
    d = space.ambient_dim
    if X.ndim != 2 or X.shape[1] != d or X.shape[0] < 1:
        raise ReproInputError(f"initial positions must have shape (N, {d}) with N >= 1; got {X.shape}")
    if not np.all(space.contains(X)):
        raise ReproInputError(f"{int((~space.contains(X)).sum())} initial position(s) lie outside the space")
    if boxed:
        lo = np.asarray(space.lo, dtype=np.float64)
        hi = np.asarray(space.hi, dtype=np.float64)
        if lo.size != 3:
            raise ReproInputError(f"the box steppers work in 3 dimensions; the box has {lo.size}")
        tgt = compile_target(target, lo, hi)
    else:
        if isinstance(target, GridTarget) or (isinstance(target, FunctionTarget) and space.ambient_box is None):
            raise ReproInputError(f"a {type(target).__name__} runs on the box spaces (its grid is over a box; a "
                                  f"FunctionTarget also on S^2 and the nilmanifold); on {space.name} use one of: "
                                  f"{accepted_targets()}")
        lo = hi = np.zeros(d)
        tgt = compile_target(target) if isinstance(target, FunctionTarget) else compile_target(target, lo, hi)
        if config.boundary != "conormal":
            raise ReproInputError(f"{space.name} has no boundary; the boundary rule must be left at 'conormal'")
    if tgt.centers.shape[1] != d:
        raise ReproInputError(f"the target lives in {tgt.centers.shape[1]} coordinates, the space in {d}")
    law = law_code(config.law, tgt)
    scheme = SCHEMES[config.scheme]
    if scheme == SCHEMES["exact"] and (not boxed or tgt.kind not in (KIND_CONSTANT, KIND_BALLS) or law != 0):
        raise ReproInputError("scheme 'exact' needs a box, a piecewise-constant target (uniform or balls) "
                              "and law 'diffusion'")
    if boxed and target is not None:
        require_normalized_target(tgt.source if tgt.source is not None else target, space)
    times = time_grid(times, "snapshot times", strict=False)
    steps = whole_steps(times, config.dt)
    require_run_size("simulate", X.shape[0], float(steps[-1]), times.size, d)
    if steps[-1] > 0 and scheme != SCHEMES["exact"]:  # exact crossings keep y^d invariant for every dt
        warn_if_steps_are_long(space, config, law, tgt, X)
    streams = streams or Streams(0, ("sde",))
    X = np.ascontiguousarray(X.copy())
    N = X.shape[0]
    rng_states = streams.chunk_states(N, "steps")
    bounds = chunk_bounds(N)
    alive = np.ones(N, dtype=np.bool_)
    region = np.full(N, -2, dtype=np.int32)
    stats = np.zeros((bounds.size - 1, 3), dtype=np.int64)
    mode = BOUNDARIES[config.boundary]
    out = np.empty((times.size, N, d))
    alive_out = np.empty((times.size, N), dtype=bool)
    done = 0
    total = steps[-1]
    block = max(1, min(total, max(1, 20_000_000 // N))) if total else 1
    runner, group = ((_run_box, "box-sde") if step.family == "box" else (_run_manifold, "manifold-sde")
                     if step.run is None else (step.run, "nilmanifold-sde"))
    compile_notice(group, (runner,), show=progress is not False)
    with progress_bar(total * N, "SDE agent-steps", progress) as bar:
        for s, target_step in enumerate(steps):
            while done < target_step:
                n = min(block, target_step - done)
                with threads_for(n * N):
                    _advance_block(step, mode, scheme, law, config, n, X, alive, region, lo, hi, tgt, rng_states,
                                   bounds, stats, bool(fast_paths))
                done += n
                bar.update(n * N)
            out[s] = X
            alive_out[s] = alive
    st = stats.sum(axis=0)
    return SDERun(times, out, alive_out, config,
                  {"mirrors": int(st[0]), "clipped_steps": int(st[1]), "surface_crossings": int(st[2]),
                   "agent_steps": int(total * N), "target": tgt.name})


__all__ = ["SDEConfig", "SDERun", "STEP_RATIO_WARN", "StepBiasWarning", "warn_if_steps_are_long",
           "SCHEMES", "BOUNDARIES", "simulate", "target_mass", "require_normalized_target",
           "require_run_size", "step_box", "step_exact",
           "displace", "space_code", "field_dot", "rodrigues", "rotate_point", "manifold_field_dot", "step_manifold"]
