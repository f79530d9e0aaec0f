"""One step of every SDE scheme of eq. (SDEhol) against a plain NumPy reference, on every space.

The compiled steps (``repro.particles.sde.step_box``, ``step_manifold``, ``step_exact``) are fed
fixed normals xi; the reference recomputes the scheme's value v* of v = D / f from the space's own
exact flow (``Space.flow``) and the target's NumPy formula:

* heun: v* = (v(x) + v(x~)) / 2, x~ the end of the predictor step with v(x);
* midpoint: v* = v(x^), x^ the end of the half predictor step;
* drift: v* = v(x), plus dt v(x) v'(f) X_i f in control i;
* ito: v* = v(x);
* exact (boxes, one ball): v held at its value in each piece of the straight line between
  crossings of the ball surface.

The step is then the exact flow of sum_i c_i X_i, c_i = v* sqrt(2 dt) xi_i (+ the drift); exact
discrete identities, asserted to 1e-12 relative.
"""

from __future__ import annotations

import numpy as np
import pytest

from repro.particles import coefficients as co
from repro.particles.sde import SCHEMES, space_code, step_box, step_exact, step_manifold
from repro.spaces import SO3, get_space
from repro.targets import UnionTarget

SMOOTH = ("heun", "midpoint", "drift", "ito")
DT = 1e-4


def _target(space):
    """A smooth target bounded below on each space, with its NumPy value and gradient."""
    if space.name == "so3":
        t = co.So3DiagonalTarget(0.5)

        def grad(x):
            g = np.zeros_like(x)
            g[:, [0, 4, 8]] = 2.0 * x[:, [0, 4, 8]] / (1.0 + t.floor)
            return g

        return t, grad
    if space.name == "sphere":
        t = co.ZonalTarget(0.6, (0.6, 0.0, 0.8), space.volume)
        return t, t.gradient
    t = co.CosineTarget(space.lo, space.hi, 0.6, (1, 1, 1))
    return t, t.gradient


def _points(space, n, rng):
    if space.name in ("sphere", "so3"):
        return space.sample_uniform(rng, n)
    lo, hi = np.asarray(space.lo), np.asarray(space.hi)
    return lo + (0.3 + 0.4 * rng.random((n, 3))) * (hi - lo)  # well inside: no face within a step


def reference_controls(scheme, space, target, grad, D, dt, x, xi):
    """The controls c (m,) of one step of ``scheme`` from x, computed from the space's exact flow."""
    v = lambda p: D / target(p[None])[0]  # noqa: E731
    sq = np.sqrt(2.0 * dt)
    v0 = v(x)
    if scheme == "heun":
        vs = 0.5 * (v0 + v(space.flow(x[None], (v0 * sq * xi)[None])[0]))
    elif scheme == "midpoint":
        vs = v(space.flow(x[None], (0.5 * v0 * sq * xi)[None])[0])
    else:
        vs = v0
    c = vs * sq * xi
    if scheme == "drift":
        f = target(x[None])[0]
        Xf = space.fields(x[None])[:, 0, :] @ grad(x[None])[0]
        c = c + dt * v0 * (-D / f**2) * Xf
    return c


SPACES = [get_space("euclidean"), get_space("heisenberg"), get_space("sphere"), SO3("right-invariant"),
          SO3("left-invariant")]
IDS = [s.code for s in SPACES]


@pytest.mark.parametrize("scheme", SMOOTH)
@pytest.mark.parametrize("space", SPACES, ids=IDS)
def test_one_step_matches_the_numpy_reference(space, scheme):
    target, grad = _target(space)
    boxed = space.name in ("euclidean", "heisenberg")
    lo = np.asarray(space.lo, float) if boxed else np.zeros(3)
    hi = np.asarray(space.hi, float) if boxed else np.zeros(3)
    ct = co.compile_target(target, lo, hi)
    code, d, m = space_code(space), space.ambient_dim, space.m
    D = 1.0 / space.volume
    rng = np.random.default_rng(np.random.SeedSequence([13, IDS[SPACES.index(space)].__hash__() % 2**31, len(scheme)]))
    X = _points(space, 20, rng)
    XI = rng.standard_normal((20, m))
    for x, xi in zip(X, XI):
        c_ref = reference_controls(scheme, space, target, grad, D, DT, x, xi)
        want = space.flow(x[None], c_ref[None])[0]
        c, grad_buf = np.empty(m), np.empty(d)
        if boxed:
            W, tmp = np.empty(d), np.empty(d)
            step_box(SCHEMES[scheme], code, 0, 0, D, DT, x.copy(), xi, c, W, tmp, grad_buf, ct.kind, ct.params,
                     ct.centers, ct.lut, lo, hi, np.zeros(3, np.int64))
            got = x + W
        else:
            got = np.empty(d)
            step_manifold(SCHEMES[scheme], code, 0, D, DT, x.copy(), xi, c, got, grad_buf, np.empty((3, 3)), ct.kind,
                          ct.params, ct.centers, ct.lut)
        np.testing.assert_allclose(c, c_ref, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


def reference_exact(x, V, centre, R, v_in, v_out):
    """The end of the exact Wong-Zakai step x' = v(x) V along the straight line x + tau V, v = v_in in
    the ball and v_out outside, for unit time (no face in reach)."""
    x = x.astype(float).copy()
    budget = 1.0
    inside = np.sum((x - centre) ** 2) < R * R
    for _ in range(8):
        v = v_in if inside else v_out
        lim = budget * v
        a, b, cc = V @ V, (x - centre) @ V, np.sum((x - centre) ** 2) - R * R
        disc = b * b - a * cc
        tau = np.inf
        if disc > 0:
            roots = ((-b + np.sqrt(disc)) / a,) if inside else ((-b - np.sqrt(disc)) / a,)
            tau = roots[0] if roots[0] > 0 else np.inf
        if tau >= lim:
            return x + lim * V, inside
        x = x + tau * V
        budget -= tau / v
        inside = not inside
    raise AssertionError("too many crossings")


@pytest.mark.parametrize("space", SPACES[:2], ids=IDS[:2])
def test_exact_step_matches_the_numpy_reference(space):
    lo, hi = np.asarray(space.lo, float), np.asarray(space.hi, float)
    centre = 0.5 * (lo + hi)
    R = 0.25 * float(np.min(hi - lo))
    target = UnionTarget((tuple(centre),), R, 0.25, space.volume, "ball")
    ct = co.compile_target(target, lo, hi)
    D = target.c * (1.0 + target.floor)
    v_in, v_out = D / (target.c * (1.0 + target.floor)), D / (target.c * target.floor)
    code = space_code(space)
    rng = np.random.default_rng(17)
    crossings = 0
    for _ in range(200):
        # a start near the surface, a displacement across it (in, out, or in and out again)
        u = rng.standard_normal(3)
        x = centre + (R * (0.6 + 0.8 * rng.random())) * u / np.linalg.norm(u) * np.array([1, 1, 0.5])
        c = rng.standard_normal(space.m) * 0.5 * R
        V = space.flow(x[None], c[None])[0] - x
        want, inside = reference_exact(x, V, centre, R, v_in, v_out)
        if not (np.all(want > lo) and np.all(want < hi)):
            continue
        start_region = 0 if np.sum((x - centre) ** 2) < R * R else -1
        got, stats = x.copy(), np.zeros(3, np.int64)
        region = step_exact(code, 0, D, got, c, np.empty(3), start_region, lo, hi, ct.params, ct.centers, np.empty(3),
                            stats)
        crossings += int(stats[2])
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
        assert (region == 0) == inside
    assert crossings >= 10  # the sample exercises the surface


def test_a_long_particle_step_warns_with_the_measured_threshold():
    """simulate warns (StepBiasWarning) when v_max sqrt(2 dt) / L exceeds STEP_RATIO_WARN = 0.4, naming the
    ratio and a dt that would not warn; that dt, and every step of the stationarity checks, runs silently."""
    import warnings

    from repro.particles.coefficients import compile_target
    from repro.particles.rng import Streams
    from repro.particles.sde import STEP_RATIO_WARN, SDEConfig, StepBiasWarning, simulate, warn_if_steps_are_long
    from repro.spaces import get_space
    from repro.targets import CosineTarget

    space = get_space("euclidean")
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0))
    x0 = space.sample_uniform(np.random.default_rng(3), 50)
    tgt = compile_target(target, np.asarray(space.lo), np.asarray(space.hi))
    # v_max = D / f_min = 1 / 0.4 on the unit cube: r = 2.5 sqrt(2 dt)
    assert warn_if_steps_are_long(space, SDEConfig(dt=1e-3), 0, tgt, x0) == pytest.approx(2.5 * np.sqrt(2e-3), rel=0.02)
    with pytest.warns(StepBiasWarning, match=r"is 1\.\d\d of the euclidean space's scale L = 1; above 0\.4") as rec:
        simulate(space, x0, [0.125], SDEConfig(dt=0.125), target, Streams(0, ("warn",)))
    safe = float(str(rec[0].message).rsplit("dt <= ", 1)[1])
    assert 2.5 * np.sqrt(2 * safe) <= STEP_RATIO_WARN * 1.001
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepBiasWarning)
        simulate(space, x0, [safe], SDEConfig(dt=safe), target, Streams(0, ("warn",)))
        simulate(space, x0, [0.5], SDEConfig(dt=1e-3, D=1.0), target, Streams(0, ("warn",)))
