"""Targets f and the feedback coefficients (u, v) of eq. (SDEhol) in compiled form.

For a target f > 0 the particle controls of a feedback law (``repro.feedback``) are, with
a = 1/f and a diffusion scale D,

    v = D sqrt(a b),   u_i = D^2 (a X_i b - b X_i a) / 2,

so that the forward operator of the Stratonovich SDE is -D^2 A_a^b (eq. Mainsysan).  Section V
uses b = a: u = 0, v = D a = D / y^d.  The law ``"ito"`` (b = 1) and ``"drift"`` (b = 1/a)
need X_i a and are available for smooth targets only.

Targets (``CompiledTarget``) are arrays a numba kernel can evaluate:

* ``uniform()``: f = 1 (a = b = 1);
* a :class:`repro.targets.UnionTarget` of disjoint balls with a floor > 0 (the Brockett target
  of Section V): piecewise constant; a coarse cell table lists the balls meeting each cell so
  that one evaluation tests at most a few balls;
* :class:`CosineTarget`: f = (1 + alpha prod_k cos(pi n_k (x_k - lo_k) / L_k)) / |Omega|, smooth
  and bounded below, with its exact gradient;
* your own density on the boxes: a :class:`repro.targets.GridTarget` (node values, read as their
  multilinear interpolant: ``repro.targets.grid_interpolate3``, inlined here, with its gradient),
  or a :class:`repro.targets.FunctionTarget`, whose grid form (f sampled once on a regular grid)
  the kernels evaluate: no Python call per step;
* on S^2 a UnionTarget of caps with a floor (piecewise constant), or the smooth
  :class:`ZonalTarget` f = (1 + alpha x . e) / |S^2|; on SO(3) the diagonal target
  :class:`So3DiagonalTarget` f = c (A_11^2 + A_22^2 + A_33^2 + floor) (the Section V target
  with a floor that keeps it bounded below).

Every target type is defined in :mod:`repro.targets` (the smooth ones are imported here too,
where they were first defined).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import pi

import numba as nb
import numpy as np

from ..errors import ReproInputError, require_choice, require_positive_scalar
from ..feedback import LAWS
from ..targets import (
    GRID_HEADER,
    CosineTarget,
    FunctionTarget,
    GridTarget,
    So3DiagonalTarget,
    UnionTarget,
    ZonalTarget,
    accepted_targets,
    grid_gradient3,
    grid_interpolate3,
)

KIND_CONSTANT, KIND_BALLS, KIND_COSINE, KIND_CAPS, KIND_SO3DIAG, KIND_ZONAL, KIND_GRID = 0, 1, 2, 3, 4, 5, 6
LAW_CODES = {"diffusion": 0, "ito": 1, "drift": 2}
assert set(LAW_CODES) == set(LAWS)


@dataclass(frozen=True, eq=False)
class CompiledTarget:
    """A target in arrays: ``kind``, float ``params``, ball ``centers`` and the cell table ``lut``."""

    kind: int
    params: np.ndarray
    centers: np.ndarray
    lut: np.ndarray
    source: object = None
    name: str = "target"
    meta: dict = field(default_factory=dict)

    @property
    def piecewise_constant(self) -> bool:
        return self.kind in (KIND_CONSTANT, KIND_BALLS, KIND_CAPS)

    @property
    def smooth(self) -> bool:
        return self.kind in (KIND_CONSTANT, KIND_COSINE, KIND_SO3DIAG, KIND_ZONAL, KIND_GRID)

    @property
    def has_gradient(self) -> bool:
        """Whether the kernels have grad f (the laws "ito" and "drift" need it)."""
        return not self.piecewise_constant and self.meta.get("gradient", True)

    def density(self, x: np.ndarray) -> np.ndarray:
        """f at points (numpy), the same function the kernels evaluate (normalized when the source is)."""
        x = np.atleast_2d(np.asarray(x, dtype=np.float64))
        if self.kind == KIND_CONSTANT:
            return np.ones(len(x))
        return np.asarray(self.source(x), dtype=np.float64)


def uniform(dim: int = 3) -> CompiledTarget:
    """f = 1: the coefficients a = b = 1."""
    return CompiledTarget(KIND_CONSTANT, np.zeros(1), np.zeros((0, dim)), np.zeros((1, 1), np.int32), None, "uniform")


def _ball_table(centers: np.ndarray, radius: float, lo: np.ndarray, hi: np.ndarray):
    """Cells of side ~ radius over [lo, hi]; row = (count, ball indices...)."""
    n = np.maximum(1, np.ceil((hi - lo) / radius).astype(np.int64))
    h = (hi - lo) / n
    cells = []
    for idx in np.ndindex(*n):
        clo = lo + np.asarray(idx) * h
        chi = clo + h
        nearest = np.clip(centers, clo, chi)
        d2 = np.sum((nearest - centers) ** 2, axis=1)
        cells.append(np.flatnonzero(d2 < radius**2 * (1 + 1e-12)))
    K = max(1, max(len(c) for c in cells))
    lut = np.full((len(cells), K + 1), -1, dtype=np.int32)
    for i, c in enumerate(cells):
        lut[i, 0] = len(c)
        lut[i, 1 : 1 + len(c)] = c
    return lut, n, h


def compile_target(target, lo=None, hi=None, bounded_below: bool = True) -> CompiledTarget:
    """The compiled form of ``target``: None (f = 1), a UnionTarget of balls or caps, a smooth target,
    or your own density (a GridTarget, or a FunctionTarget through its grid); see
    :data:`repro.targets.TARGET_TYPES`.

    ``lo``/``hi`` (the box) size the cell table of a ball target and must be the box of a grid
    target.  ``bounded_below`` (the SDE's v = D / y^d needs it) refuses a target that vanishes
    somewhere (a union target with floor 0, a grid with a zero node); the hybrid diffusion, which
    only evaluates y^d, passes False.
    """
    if target is None or (isinstance(target, str) and target == "uniform"):
        return uniform(3 if lo is None else len(lo))
    if isinstance(target, CompiledTarget):
        return target
    if isinstance(target, FunctionTarget):
        meta = {"gradient": target.grad is not None, "resolution": target.resolution,
                "interpolation_error": target.interpolation_error}
        return _compile_grid(target.grid, lo, hi, bounded_below, "function", meta)
    if isinstance(target, GridTarget):
        return _compile_grid(target, lo, hi, bounded_below, "grid", {"gradient": True, "shape": target.shape})
    if isinstance(target, CosineTarget):
        d = len(target.lo)
        if d != 3:
            raise ReproInputError(f"the particle steppers work on 3-d boxes; the cosine target has {d} coordinates")
        L = np.asarray(target.hi) - np.asarray(target.lo)
        params = np.concatenate([[target.alpha, 1.0 / target.volume], np.asarray(target.modes, float) * pi / L,
                                 np.asarray(target.lo)])
        return CompiledTarget(KIND_COSINE, params, np.zeros((0, d)), np.zeros((1, 1), np.int32), target, "cosine",
                              {"alpha": target.alpha, "modes": target.modes})
    if isinstance(target, So3DiagonalTarget):
        if not target.floor > 0:
            raise ReproInputError("the SDE needs a target bounded below (v = D / y^d); give the SO(3) target a floor > 0")
        return CompiledTarget(KIND_SO3DIAG, np.array([1.0 / (1.0 + target.floor), target.floor]), np.zeros((0, 9)),
                              np.zeros((1, 1), np.int32), target, "so3-diagonal", {"floor": target.floor})
    if isinstance(target, ZonalTarget):
        return CompiledTarget(KIND_ZONAL, np.array([1.0 / target.volume, target.alpha, *target.axis]), np.zeros((0, 3)),
                              np.zeros((1, 1), np.int32), target, "zonal", {"alpha": target.alpha, "axis": target.axis})
    if isinstance(target, UnionTarget) and target.kind == "cap":
        if bounded_below and not target.floor > 0:
            raise ReproInputError("the SDE needs a target bounded below (v = D / y^d); give the cap target a floor > 0")
        C = np.asarray(target.centers, dtype=np.float64)
        cosR = np.cos(target.radius)
        if np.any((C @ C.T - np.eye(len(C)) * 10) > np.cos(2 * target.radius) + 1e-12):
            raise ReproInputError("the caps of the target overlap; the piecewise-constant stepper needs disjoint caps")
        return CompiledTarget(KIND_CAPS, np.array([target.c, target.floor, cosR]), C, np.zeros((1, 1), np.int32), target,
                              "caps", {"radius": target.radius, "floor": target.floor, "c": target.c, "caps": len(C)})
    if isinstance(target, UnionTarget):
        if bounded_below and not target.floor > 0:
            raise ReproInputError("the SDE needs a target bounded below (v = D / y^d); give the ball target a floor > 0")
        C = np.asarray(target.centers, dtype=np.float64)
        R = float(target.radius)
        dist = np.sqrt(((C[:, None, :] - C[None, :, :]) ** 2).sum(axis=2)) + np.eye(len(C)) * 1e300
        if dist.min() < 2 * R:
            raise ReproInputError("the balls of the target overlap; the piecewise-constant stepper needs disjoint balls")
        if lo is None or hi is None:
            lo = C.min(axis=0) - R
            hi = C.max(axis=0) + R
        lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
        if C.shape[1] != 3 or lo_a.size != 3:
            raise ReproInputError("the particle steppers work on 3-d boxes; the ball target must be 3-d")
        lut, n, h = _ball_table(C, R, lo_a, hi_a)
        params = np.array([target.c, target.floor, R, *lo_a, *h, *n.astype(float)])
        return CompiledTarget(KIND_BALLS, params, C, lut, target, "balls",
                              {"radius": R, "floor": target.floor, "c": target.c, "balls": len(C)})
    raise ReproInputError(f"unknown target type {type(target).__name__}; use one of: {accepted_targets()}")


def _compile_grid(grid: GridTarget, lo, hi, bounded_below: bool, name: str, meta: dict) -> CompiledTarget:
    """A grid target's compiled form (its parameter array, copied writable for the kernels)."""
    if grid.dim != 3:
        raise ReproInputError(f"the particle steppers work on 3-d boxes; the grid target has {grid.dim} coordinates")
    if lo is not None and hi is not None:
        grid.require_box(lo, hi, "the space")
    if bounded_below and not grid.values.min() > 0.0:
        at = tuple(float(v) for v in grid.nodes()[int(np.argmin(grid.values))])
        raise ReproInputError(f"the SDE needs a target bounded below (v = D / y^d); the {name} target is 0 at "
                              f"x = {at}; add a floor (e.g. f + 0.01 max f)")
    return CompiledTarget(KIND_GRID, np.array(grid.params), np.zeros((0, 3)), np.zeros((1, 1), np.int32), grid, name,
                          meta)


def sample(target, space, rng: np.random.Generator, n: int) -> np.ndarray:
    """n i.i.d. points from the normalized target on ``space`` (None: the uniform law).

    Balls: the exact mixture (a ball with probability c (1 + floor) |B|, the mass of y^d = c (1_B +
    floor) in the balls, uniform inside; else uniform outside all balls by rejection).  Other
    targets: rejection from the uniform law.
    """
    from ..errors import require_count

    n = require_count("number of points", n)
    if target is None:
        return space.sample_uniform(rng, n)
    if isinstance(target, UnionTarget):
        target.require_inside(space)
    if isinstance(target, UnionTarget) and target.kind == "ball":
        C = np.asarray(target.centers, float)
        p_in = target.support_mass
        k = rng.binomial(n, min(p_in, 1.0))
        which = rng.integers(len(C), size=k)
        g = rng.standard_normal((k, C.shape[1]))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        inside = C[which] + g * target.radius * rng.random(k)[:, None] ** (1.0 / C.shape[1])
        out = [inside]
        need = n - k
        while need > 0:
            cand = space.sample_uniform(rng, max(2 * need, 64))
            cand = cand[target.indicator(cand) == 0][:need]
            out.append(cand)
            need -= len(cand)
        pts = np.concatenate(out)
        return pts[rng.permutation(n)]
    f = target if callable(target) else None
    if f is None:
        raise ReproInputError(f"cannot sample a target of type {type(target).__name__}; use one of: "
                              f"{accepted_targets()}")
    if isinstance(target, GridTarget):
        target.require_box(getattr(space, "lo", ()), getattr(space, "hi", ()), f"the {space.name} space")
    probe = f(space.sample_uniform(rng, 20000))
    bound = 1.25 * float(probe.max())
    if isinstance(target, GridTarget):
        bound = target.max_value  # a multilinear interpolant takes its maximum at a node
    elif isinstance(target, CosineTarget):
        bound = (1.0 + abs(target.alpha)) / target.volume
    elif isinstance(target, So3DiagonalTarget):
        bound = (3.0 + target.floor) / (1.0 + target.floor)
    elif isinstance(target, ZonalTarget):
        bound = (1.0 + abs(target.alpha)) / target.volume
    out, need = [], n
    while need > 0:
        cand = space.sample_uniform(rng, max(2 * need, 256))
        fc = f(cand)
        if fc.max() > bound:  # the probe missed the maximum: start again under a bound above it
            bound, out, need = 1.25 * float(fc.max()), [], n
            continue
        keep = rng.random(len(cand)) * bound < fc
        out.append(cand[keep][:need])
        need -= len(out[-1])
    return np.concatenate(out)


def law_code(law: str, target: CompiledTarget) -> int:
    require_choice("feedback law", law, LAWS)
    if law != "diffusion" and target.piecewise_constant and target.kind != KIND_CONSTANT:
        raise ReproInputError(f"the {law!r} law needs X_i a, which a piecewise-constant target does not have; "
                              "use law='diffusion' (b = a: u = 0, v = D / y^d)")
    if law != "diffusion" and not target.has_gradient and target.kind != KIND_CONSTANT:
        raise ReproInputError(f"the {law!r} law needs X_i a; give the FunctionTarget its gradient, "
                              "FunctionTarget(f, space, grad=...), or use law='diffusion'")
    return LAW_CODES[law]


# ---------------------------------------------------------------- compiled evaluation ---

@nb.njit(cache=True, inline="always")
def _in_ball(centers, b, x0, x1, x2, R2):
    """Whether (x0, x1, x2) lies in the open ball b of squared radius R2."""
    t0 = x0 - centers[b, 0]
    t1 = x1 - centers[b, 1]
    t2 = x2 - centers[b, 2]
    return t0 * t0 + t1 * t1 + t2 * t2 < R2


@nb.njit(cache=True, inline="always")
def ball_index3(params, centers, lut, x0, x1, x2):
    """Index of the ball containing (x0, x1, x2), or -1 (balls are disjoint; 3-d boxes)."""
    R2 = params[2] * params[2]
    j0 = int(np.floor((x0 - params[3]) / params[6]))
    j1 = int(np.floor((x1 - params[4]) / params[7]))
    j2 = int(np.floor((x2 - params[5]) / params[8]))
    n0, n1, n2 = int(params[9]), int(params[10]), int(params[11])
    if 0 <= j0 < n0 and 0 <= j1 < n1 and 0 <= j2 < n2:
        cell = (j0 * n1 + j1) * n2 + j2
        for q in range(lut[cell, 0]):
            b = lut[cell, 1 + q]
            if _in_ball(centers, b, x0, x1, x2, R2):
                return b
        return -1
    for b in range(centers.shape[0]):
        if _in_ball(centers, b, x0, x1, x2, R2):
            return b
    return -1


@nb.njit(cache=True)
def ball_index(params, centers, lut, x):
    return ball_index3(params, centers, lut, x[0], x[1], x[2])


@nb.njit(cache=True, inline="always")
def f3(kind, params, centers, lut, x0, x1, x2):
    """The target f at a point of a 3-d box (kinds constant, balls, cosine, grid)."""
    if kind == 0:
        return 1.0
    if kind == 1:
        if ball_index3(params, centers, lut, x0, x1, x2) >= 0:
            return params[0] * (1.0 + params[1])
        return params[0] * params[1]
    if kind == 6:
        return grid_interpolate3(params, GRID_HEADER, x0, x1, x2)
    p = 1.0
    if params[2] != 0.0:
        p *= np.cos(params[2] * (x0 - params[5]))
    if params[3] != 0.0:
        p *= np.cos(params[3] * (x1 - params[6]))
    if params[4] != 0.0:
        p *= np.cos(params[4] * (x2 - params[7]))
    return params[1] * (1.0 + params[0] * p)


@nb.njit(cache=True)
def f_value(kind, params, centers, lut, x):
    """The target f at x (boxes: 3 coordinates; S^2: 3; SO(3): 9 flat entries)."""
    if kind == 3:
        for b in range(centers.shape[0]):
            if x[0] * centers[b, 0] + x[1] * centers[b, 1] + x[2] * centers[b, 2] >= params[2]:
                return params[0] * (1.0 + params[1])
        return params[0] * params[1]
    if kind == 4:
        return params[0] * (x[0] * x[0] + x[4] * x[4] + x[8] * x[8] + params[1])
    if kind == 5:
        return params[0] * (1.0 + params[1] * (params[2] * x[0] + params[3] * x[1] + params[4] * x[2]))
    return f3(kind, params, centers, lut, x[0], x[1], x[2])


@nb.njit(cache=True)
def f_gradient(kind, params, x, out):
    """grad f at x into ``out`` (zero for piecewise-constant targets)."""
    d = x.shape[0]
    for k in range(d):
        out[k] = 0.0
    if kind == 4:
        out[0] = 2.0 * params[0] * x[0]
        out[4] = 2.0 * params[0] * x[4]
        out[8] = 2.0 * params[0] * x[8]
        return
    if kind == 5:
        for k in range(3):
            out[k] = params[0] * params[1] * params[2 + k]
        return
    if kind == 6:
        grid_gradient3(params, x[0], x[1], x[2], out)
        return
    if kind != 2:
        return
    d = 3
    for j in range(d):
        g = -params[0] * params[1] * params[2 + j] * np.sin(params[2 + j] * (x[j] - params[2 + d + j]))
        for k in range(d):
            if k != j:
                g *= np.cos(params[2 + k] * (x[k] - params[2 + d + k]))
        out[j] = g


@nb.njit(cache=True, inline="always")
def v_of_f(law, D, f):
    """v = D sqrt(a b) with a = 1/f: D/f (b = a), D/sqrt(f) (b = 1), D (b = 1/a)."""
    if law == 0:
        return D / f
    if law == 1:
        return D / np.sqrt(f)
    return D


@nb.njit(cache=True, inline="always")
def dv_df(law, D, f):
    """dv/df for the law (used for X_i v = v'(f) X_i f)."""
    if law == 0:
        return -D / (f * f)
    if law == 1:
        return -0.5 * D / (f * np.sqrt(f))
    return 0.0


@nb.njit(cache=True, inline="always")
def u_factor(law, D, f):
    """u_i = u_factor * X_i f: 0 (b = a), D^2 / (2 f^2) (b = 1), D^2 / f (b = 1/a)."""
    if law == 0:
        return 0.0
    if law == 1:
        return 0.5 * D * D / (f * f)
    return D * D / f


def controls_numpy(law: str, D: float, target: CompiledTarget, fields, x: np.ndarray):
    """(u (m, n), v (n,)) at points x by the formulas above, in numpy (for tests and baselines)."""
    D = require_positive_scalar("diffusion scale D", D)
    code = law_code(law, target)
    x = np.atleast_2d(x)
    f = target.density(x)
    v = np.array([v_of_f(code, D, fi) for fi in f])
    if target.kind in (KIND_COSINE, KIND_SO3DIAG, KIND_ZONAL, KIND_GRID):
        grad = np.zeros_like(x)
        for i in range(len(x)):
            f_gradient(target.kind, target.params, x[i], grad[i])
        Xf = np.einsum("mnd,nd->mn", fields(x), grad)
    else:
        Xf = np.zeros((fields(x).shape[0], len(x)))
    u = np.array([u_factor(code, D, fi) for fi in f])[None, :] * Xf
    return u, v


__all__ = ["CosineTarget", "So3DiagonalTarget", "ZonalTarget", "GridTarget", "FunctionTarget", "CompiledTarget",
           "compile_target", "uniform", "sample", "law_code", "controls_numpy", "KIND_CONSTANT", "KIND_BALLS",
           "KIND_COSINE", "KIND_CAPS", "KIND_SO3DIAG", "KIND_ZONAL", "KIND_GRID", "f3", "f_value", "ball_index3"]
