"""Benchmarks of the particle solvers, each against a baseline timed in the same run.

* ``particles-sde``: agent-steps per second of the Brockett linear model (Section V, Example
  "Brockett integrator": [0, 100]^3, the eight-ball target with floor 0.001, v = D / y^d, D such
  that v = 1 in the balls), 10^4 agents drawn from y^d, dt = 10^-3, with the exact scheme for the
  ball surfaces; the baseline is the same step written as vectorized NumPy (events processed in
  masked rounds).  Also the RNG-bound case a = b = 1 (v = 1) against its NumPy step, and the
  kernels' normal draws (``repro.particles.xoshiro``, one thread) against numpy's Generator
  (PCG64, ziggurat) called draw by draw from compiled code, as kernels would call it.
* ``particles-kde``: the kernel estimate at all N = 10^5 agents uniform in [0, 100]^3 with
  eps = 5 (build + query) against the fastest of three scipy.spatial.cKDTree routes (tree build
  included), and at N = 10^4 against NumPy brute force.
"""

from __future__ import annotations

import time

import numba as nb
import numpy as np

from ..particles.coefficients import sample
from ..particles.kde import BumpKDE, brute_force
from ..particles.rng import Streams
from ..particles.sde import SDEConfig, simulate
from ..spaces import HeisenbergBox
from ..targets import brockett_balls
from . import BenchRecord, benchmark, best_time

BOX = HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))


# ------------------------------------------------------------- NumPy baselines ----

def _mirror_np(x, W, k):
    """Conormal mirror of W at the face normal to e_k (Brockett fields), rows of x, W."""
    if k == 0:
        g = np.stack([np.ones(len(x)), np.zeros(len(x)), -x[:, 1]], axis=1)
    elif k == 1:
        g = np.stack([np.zeros(len(x)), np.ones(len(x)), x[:, 0]], axis=1)
    else:
        g = np.stack([-x[:, 1], x[:, 0], x[:, 0] ** 2 + x[:, 1] ** 2], axis=1)
    gkk = g[:, k]
    s = np.where(gkk > 1e-300, 2.0 * W[:, k] / np.where(gkk > 1e-300, gkk, 1.0), 0.0)
    out = W - s[:, None] * g
    out[gkk <= 1e-300] = -W[gkk <= 1e-300]
    return out


def _faces_np(x, W, lim, lo, hi):
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(W > 0, (hi - x) / W, np.where(W < 0, (lo - x) / W, np.inf))
    k = np.argmin(t, axis=1)
    tf = np.maximum(t[np.arange(len(x)), k], 0.0)
    return np.where(tf < lim, tf, np.inf), k


def _to_faces_np(X, V, i, x, W, tf, kf, lo, hi):
    """Agents i (rows x, W) move by tf W onto their first face kf, and V[i] is mirrored there."""
    xf = x + tf[:, None] * W
    for k in range(3):
        sel = kf == k
        xf[sel, k] = np.where(W[sel, k] > 0, hi[k], lo[k])
        V[i[sel]] = _mirror_np(xf[sel], W[sel], k)
    X[i] = np.clip(xf, lo, hi)


def numpy_exact_step(X, region, rng, dt, D, target, lo, hi):
    """One exact Wong-Zakai step (balls crossed exactly, conormal mirrors) for all agents, in NumPy."""
    C = np.asarray(target.centers)
    R2 = target.radius**2
    vin, vout = D / (target.c * (1 + target.floor)), D / (target.c * target.floor)
    c = np.sqrt(2 * dt) * rng.standard_normal((len(X), 2))
    V = np.stack([c[:, 0], c[:, 1], X[:, 0] * c[:, 1] - X[:, 1] * c[:, 0]], axis=1)
    budget = np.ones(len(X))
    last = np.full(len(X), -1)
    act = np.arange(len(X))
    while act.size:
        x, W, reg, b = X[act], V[act], region[act], budget[act]
        v = np.where(reg >= 0, vin, vout)
        lim = b * v
        a = (W * W).sum(1)
        tb = np.full(act.size, np.inf)
        jb = np.full(act.size, -1)
        ins = reg >= 0
        if ins.any():  # exit from the own ball
            p = x[ins] - C[reg[ins]]
            bb, cc = (p * W[ins]).sum(1), np.minimum((p * p).sum(1) - R2, 0.0)
            disc = np.sqrt(bb * bb - a[ins] * cc)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(bb > 0, -cc / (bb + disc), (disc - bb) / a[ins])
            tb[ins], jb[ins] = t, reg[ins]
        out = ~ins
        if out.any():  # entry into another ball
            P = x[out][:, None, :] - C[None, :, :]
            bb = (P * W[out][:, None, :]).sum(2)
            cc = (P * P).sum(2) - R2
            disc = bb * bb - a[out][:, None] * cc
            ok = (bb < 0) & (disc > 0) & (np.arange(len(C))[None, :] != last[act][out][:, None])
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(ok, np.where(cc > 0, cc / (np.sqrt(np.maximum(disc, 0)) - bb), 0.0), np.inf)
            j = np.argmin(t, axis=1)
            tb[out], jb[out] = t[np.arange(out.sum()), j], j
        tf, kf = _faces_np(x, W, lim, lo, hi)
        done = (tb >= lim) & (tf >= lim)
        X[act[done]] = x[done] + lim[done, None] * W[done]
        face = ~done & (tf <= tb)
        ball = ~done & ~face
        if face.any():
            i = act[face]
            _to_faces_np(X, V, i, x[face], W[face], tf[face], kf[face], lo, hi)
            budget[i] -= tf[face] / v[face]
            last[i] = -1
        if ball.any():
            i = act[ball]
            X[i] = x[ball] + tb[ball, None] * W[ball]
            budget[i] -= tb[ball] / v[ball]
            was = region[i] >= 0
            last[i] = np.where(was, region[i], -1)
            region[i] = np.where(was, -1, jb[ball])
        act = act[~done & (budget[act] > 0)]
    return X


def numpy_heun_uniform_step(X, rng, dt, lo, hi):
    """One a = b = 1 step (v = 1) with conormal mirrors, in NumPy."""
    c = np.sqrt(2 * dt) * rng.standard_normal((len(X), 2))
    W = np.stack([c[:, 0], c[:, 1], X[:, 0] * c[:, 1] - X[:, 1] * c[:, 0]], axis=1)
    rem = np.ones(len(X))
    act = np.arange(len(X))
    while act.size:
        x, w, r = X[act], W[act], rem[act]
        tf, kf = _faces_np(x, w, r, lo, hi)
        done = ~np.isfinite(tf)
        X[act[done]] = x[done] + r[done, None] * w[done]
        hit = ~done
        i = act[hit]
        _to_faces_np(X, W, i, x[hit], w[hit], tf[hit], kf[hit], lo, hi)
        rem[i] = r[hit] - tf[hit]
        act = i
    return X


@nb.njit(cache=True)
def _numpy_normals(gen, out):
    """out[:] = normal draws of a numpy Generator, one call per draw from compiled code."""
    for i in range(out.shape[0]):
        out[i] = gen.standard_normal()


def _normal_rates(n: int) -> tuple[float, float]:
    """Normal draws per second: the kernels' sampler and numpy's Generator, both from compiled code."""
    ours = Streams(0, ("bench",)).chunk_generators(1, "normals")[0]
    gen = np.random.default_rng(0)
    out = np.empty(n)
    t_ours = best_time(lambda: ours.standard_normal(n, out=out), repeat=3, min_time=0.2)
    t_np = best_time(lambda: _numpy_normals(gen, out), repeat=3, min_time=0.2)
    return n / t_ours, n / t_np


# ------------------------------------------------------------------- benchmarks ----

@benchmark("particles-sde")
def bench_sde(quick: bool = False) -> list[BenchRecord]:
    target = brockett_balls()
    D = target.c * (1.0 + target.floor)
    N, dt = 10_000, 1e-3
    steps = 50 if quick else 400
    rng = np.random.default_rng(0)
    x0 = sample(target, BOX, rng, N)
    lo, hi = np.asarray(BOX.lo), np.asarray(BOX.hi)
    records = []
    for name, cfg, tgt, np_step in [
        ("particles-sde/brockett-linear-exact", SDEConfig(dt=dt, D=D, scheme="exact"), target,
         lambda X, reg, g: numpy_exact_step(X, reg, g, dt, D, target, lo, hi)),
        ("particles-sde/brockett-uniform", SDEConfig(dt=dt), None,
         lambda X, reg, g: numpy_heun_uniform_step(X, g, dt, lo, hi)),
    ]:
        run = lambda: simulate(BOX, x0, [steps * dt], cfg, tgt, Streams(0, ("bench",)))  # noqa: E731
        t_nb = best_time(run, repeat=3, min_time=0.5)
        rate = N * steps / t_nb
        np_steps = max(2, steps // 20)

        def numpy_run():
            X = x0.copy()
            reg = np.array([int(np.flatnonzero(((target.centers - p) ** 2).sum(1) < target.radius**2)[0])
                            if target.indicator(p[None])[0] else -1 for p in X]) if tgt is not None else None
            g = np.random.default_rng(1)
            t0 = time.perf_counter()
            for _ in range(np_steps):
                np_step(X, reg, g)
            return time.perf_counter() - t0

        numpy_run()
        t_np = min(numpy_run() for _ in range(2))
        base = N * np_steps / t_np
        records.append(BenchRecord(name, rate, "agent-steps/s", base, rate / base, "vectorized NumPy, same step",
                                   ">= 1.5e8 agent-steps/s and >= 6x NumPy",
                                   {"agents": N, "steps": steps, "dt": dt, "numba_seconds": t_nb, "numpy_seconds": t_np,
                                    "numpy_steps": np_steps}))
    n = 1_000_000 if quick else 10_000_000
    ours, theirs = _normal_rates(n)
    records.append(BenchRecord("particles-sde/normals", ours, "draws/s", theirs, ours / theirs,
                               "numpy Generator (PCG64) draw by draw from compiled code", ">= 2x",
                               {"draws": n, "threads": 1}))
    return records


def _ckdtree_routes(X: np.ndarray, eps: float) -> dict:
    """Kernel sums by three cKDTree routes (tree build included); returns seconds per route."""
    from scipy.spatial import cKDTree

    def kernel(d):
        u = (d / eps) ** 2
        with np.errstate(under="ignore"):
            return np.exp(-1.0 / (1.0 - np.minimum(u, 1 - 1e-16)))

    def pairs():
        t = cKDTree(X)
        P = t.query_pairs(eps, output_type="ndarray")
        d = np.linalg.norm(X[P[:, 0]] - X[P[:, 1]], axis=1)
        k = kernel(d)
        return np.bincount(P[:, 0], k, len(X)) + np.bincount(P[:, 1], k, len(X)) + np.exp(-1.0)

    def sparse():
        t = cKDTree(X)
        M = t.sparse_distance_matrix(t, eps, output_type="coo_matrix")
        return np.bincount(M.row, kernel(M.data), len(X))

    def ball():
        t = cKDTree(X)
        nb = t.query_ball_point(X, eps, workers=-1, return_sorted=False)
        lens = np.fromiter((len(n) for n in nb), count=len(nb), dtype=np.int64)
        idx = np.concatenate(nb)
        rows = np.repeat(np.arange(len(X)), lens)
        d = np.linalg.norm(X[rows] - X[idx], axis=1)
        return np.bincount(rows, kernel(d), len(X))

    return {name: best_time(fn, repeat=2, min_time=0.2) for name, fn in
            (("query_pairs", pairs), ("sparse_distance_matrix", sparse), ("query_ball_point", ball))}


@benchmark("particles-kde")
def bench_kde(quick: bool = False) -> list[BenchRecord]:
    rng = np.random.default_rng(0)
    eps = 5.0
    N = 20_000 if quick else 100_000
    X = rng.random((N, 3)) * 100.0
    t_ours = best_time(lambda: BumpKDE(X, eps, N)(X), repeat=5, min_time=0.3)
    routes = _ckdtree_routes(X, eps)
    best = min(routes, key=routes.get)
    out = [BenchRecord("particles-kde/all-agents", t_ours, "s", routes[best], routes[best] / t_ours,
                       f"cKDTree {best} (fastest of 3 routes)", "<= 0.1 s at N = 1e5, eps = 5, ratio >= 2",
                       {"N": N, "eps": eps, "ckdtree_seconds": routes})]
    n_bf = 2_000 if quick else 10_000
    Y = X[:n_bf]
    t_small = best_time(lambda: BumpKDE(Y, eps, n_bf)(Y), repeat=5, min_time=0.2)
    t_bf = best_time(lambda: brute_force(Y, Y, eps), repeat=1, min_time=0.0)
    out.append(BenchRecord("particles-kde/brute-force", t_small, "s", t_bf, t_bf / t_small, "NumPy brute force",
                           ">= 1000x at N = 1e4", {"N": n_bf, "eps": eps}))
    return out
