"""The Space contract (repro/spaces/base.py), checked on every registered space.

The parametrization reads ``repro.spaces.SPACES`` at collection time, so a newly registered
space is checked with no change here; ``VARIANTS`` adds instances other than the defaults that
have their own code (the left-invariant SO(3) fields).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import sympy as sp

from repro.grid.discretize import discretization, discretize
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.lie import apply_field
from repro.spaces import ASSUMPTIONS, SO3, SPACES, Space, get_space

VARIANTS = {"so3-left-invariant": lambda: SO3("left-invariant")}
NAMES = sorted(SPACES) + sorted(VARIANTS)


def _space(name: str) -> Space:
    return VARIANTS[name]() if name in VARIANTS else get_space(name)


def _rng(name: str, tag: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([2718, tag, *map(ord, name)]))


def _numeric(space: Space, expr):
    fn = sp.lambdify(list(space.coords), expr, modules="numpy")

    def f(x: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(fn(*space.as_coords(x).T), dtype=np.float64), (len(x),)).copy()

    return f


@pytest.fixture(params=NAMES)
def space(request) -> Space:
    return _space(request.param)


def test_dimensions_and_identity(space):
    assert isinstance(space, Space) and isinstance(space.code, str) and space.code
    assert 1 <= space.dim <= space.ambient_dim and space.m >= 1
    assert len(space.coords) == space.ambient_dim
    X = space.symbolic_fields()
    assert len(X) == space.m and all(v.shape == (space.ambient_dim, 1) for v in X)
    assert len(space.divergences()) == space.m
    assert space.homogeneous_dimension >= space.dim and space.bracket_depth >= 0
    assert isinstance(space.has_boundary, bool)


def test_codes_are_unique():
    codes = [_space(n).code for n in NAMES]
    assert len(set(codes)) == len(codes), codes


def test_fields_are_the_symbolic_fields(space):
    x = space.sample_uniform(_rng(space.code, 1), 40)
    F = space.fields(x)
    assert F.shape == (space.m, 40, space.ambient_dim) and F.dtype == np.float64
    for i, X in enumerate(space.symbolic_fields()):
        want = np.stack([_numeric(space, X[k])(x) for k in range(space.ambient_dim)], axis=1)
        np.testing.assert_allclose(F[i], want, rtol=0, atol=1e-13)


def test_flow_is_exact_and_follows_the_fields(space):
    """flow(x, 0) = x; flow is a one-parameter group in t for a fixed control (exact); its central
    difference at t = 0 is sum_i c_i X_i(x) (to O(t^2))."""
    rng = _rng(space.code, 2)
    x = space.sample_uniform(rng, 32)
    c = rng.standard_normal((32, space.m)) * 0.3
    np.testing.assert_allclose(space.flow(x, 0 * c), x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(space.flow(space.flow(x, 0.4 * c), 0.6 * c), space.flow(x, c), rtol=0, atol=1e-12)
    t = 1e-5
    diff = (space.flow(x, t * c) - space.flow(x, -t * c)) / (2 * t)
    np.testing.assert_allclose(diff, np.einsum("nm,mnd->nd", c, space.fields(x)), rtol=0, atol=1e-8)


def test_flows_of_a_closed_manifold_stay_on_it(space):
    if space.has_boundary:
        pytest.skip("a flow may leave a domain with a boundary")
    rng = _rng(space.code, 3)
    x = space.sample_uniform(rng, 64)
    assert space.contains(space.flow(x, 3.0 * rng.standard_normal((64, space.m)))).all()


def test_quadrature_is_the_measure(space):
    x, w = space.quadrature(6)
    assert x.shape == (w.size, space.ambient_dim) and np.all(w > 0)
    assert abs(w.sum() - space.volume) <= 1e-12 * space.volume
    assert space.contains(x).all()
    assert space.volume > 0 and space.unnormalized_volume > 0


def test_divergences_are_those_of_the_measure(space):
    """int (X_i f) g + f (X_i g) + div_i f g dmu = 0 for the space's test functions (the weak form
    of div_mu, by its own quadrature): the fields, the divergences and the measure agree."""
    fs = space.test_functions()
    assert len(fs) >= 2
    x, w = space.quadrature(14)
    worst = 0.0
    for X, div in zip(space.symbolic_fields(), space.divergences()):
        for f, g in itertools.product(fs, repeat=2):
            Xf = _numeric(space, apply_field(X, f, space.coords))(x)
            Xg = _numeric(space, apply_field(X, g, space.coords))(x)
            fv, gv, dv = _numeric(space, f)(x), _numeric(space, g)(x), _numeric(space, div)(x)
            scale = np.dot(w, np.abs(Xf * gv) + np.abs(fv * Xg))
            assert scale > 0, "a test function is constant along a field"
            worst = max(worst, abs(np.dot(w, Xf * gv + fv * Xg + dv * fv * gv)) / scale)
    assert worst < 1e-10, worst


def test_samples_are_contained_and_uniform(space):
    """Sample means of the test functions (and their squares) match their means under mu / mu(M)
    within 5 standard errors."""
    n = 40_000
    pts = space.sample_uniform(_rng(space.code, 4), n)
    assert pts.shape == (n, space.ambient_dim) and space.contains(pts).all()
    x, w = space.quadrature(14)
    for f in space.test_functions():
        for expr in (f, f**2):
            fn = _numeric(space, expr)
            vals = fn(pts)
            exact = float(np.dot(w, fn(x))) / space.volume
            assert abs(vals.mean() - exact) <= 5 * vals.std() / np.sqrt(n) + 1e-12, (expr, vals.mean(), exact)


def test_brackets_span_at_the_declared_depth(space):
    x = space.sample_uniform(_rng(space.code, 5), 40)
    full = space.bracket_rank(x, depth=space.bracket_depth)
    assert np.all(full == space.dim), full
    assert np.all(space.bracket_rank(x, depth=space.bracket_depth, nfields=1) == 1)  # [X_1, X_1] = 0
    chow = {h.name: h.status for h in space.hypotheses()}["chow"]
    assert chow == "holds"


def test_hypotheses_cover_every_assumption(space):
    hs = space.hypotheses()
    assert [h.name for h in hs] == list(ASSUMPTIONS)
    assert all(h.status in ("holds", "violated", "not checkable") and h.evidence for h in hs)
    closed = {h.name: h.status for h in hs}["asmp1(2)"]
    assert (closed == "holds") == (not space.has_boundary)


def test_discretize_gives_a_connected_grid_of_the_measure(space):
    d = discretization(space)
    assert d.resolution and list(d.refinements) == sorted(d.refinements)
    g = discretize(space)
    assert abs(g.w.sum() - space.volume) <= 1e-12 * space.volume
    assert g.components[0] == 1 and space.contains(g.points).all()
    assert discretize(space, degenerate=True).components[0] > 1


def test_exact_spectrum_is_the_limit_of_the_grid_spectrum(space):
    """Where the space knows its spectrum: ascending, starting at 0 (the constants), and the grid's
    low eigenvalues converge to it along the refinement ladder."""
    k = 10
    exact = space.exact_spectrum(k)
    if exact is None:
        pytest.skip(f"{space.name}: no closed-form spectrum")
    assert exact.shape == (k,) and exact[0] == 0.0 and np.all(np.diff(exact) >= 0)
    errs = []
    for r in discretization(space).refinements[:2]:
        lam = low_spectrum(assemble(discretize(space, r)), k=k).values[:k]
        errs.append(float(np.max(np.abs(lam[1:] - exact[1:]) / exact[1:])))
    assert errs[1] < errs[0] and errs[1] < 0.2, errs


def test_ambient_box_and_retract(space):
    """Where a space names an ambient box (the grid form of a FunctionTarget reads it), the box holds the
    space's points, ``retract`` sends every point of the box into the space and leaves the space's own
    points where they are; ``lebesgue_box`` says the box's volume is the space's measure."""
    rng = _rng(space.name, 11)
    assert 0.0 < space.step_scale < np.inf  # the length the SDE's long-step warning measures steps against
    box = space.ambient_box
    if box is None:
        assert not space.lebesgue_box
        return
    lo, hi = map(np.asarray, box)
    assert lo.size == hi.size == space.ambient_dim and np.all(lo < hi)
    x = space.sample_uniform(rng, 2000)
    assert np.all((x >= lo - 1e-12) & (x <= hi + 1e-12))
    np.testing.assert_allclose(space.retract(x), x, rtol=0, atol=1e-12)
    z = lo + (hi - lo) * rng.random((2000, lo.size))
    assert np.all(space.contains(space.retract(z)))
    if space.lebesgue_box:
        assert np.prod(hi - lo) == pytest.approx(space.volume, rel=1e-12)
