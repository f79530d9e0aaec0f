"""The Heisenberg nilmanifold Gamma\\H (repro/spaces/nilmanifold.py, repro/grid/nilmanifold.py,
repro/particles/nilmanifold.py): group law and reduction mod Gamma, flows, the lattice, the exact
spectrum against the grid, and the particles."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
import sympy as sp
from scipy.stats import chisquare

from repro.grid.nilmanifold import lattice_spectrum, nilmanifold_lattice
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.numerics import loglog_slope
from repro.spaces import get_space
from repro.spaces.nilmanifold import Nilmanifold, reduce_mod_gamma, sub_laplacian_eigenvalues

SPACE = Nilmanifold()
GENERATORS = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def rng(tag: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([1414, tag]))


def assert_same_points(x: np.ndarray, y: np.ndarray, atol: float = 1e-12) -> None:
    """x and y are the same points of M: x . y^-1 in Gamma = Z^3 (to ``atol``)."""
    defect = float(SPACE.distance_mod_gamma(x, y).max())
    assert defect <= atol, defect


def test_registered_and_compact():
    s = get_space("nilmanifold")
    assert isinstance(s, Nilmanifold) and s.code == "nilmanifold" and not s.has_boundary
    status = {h.name: h.status for h in s.hypotheses()}
    assert status["asmp1(2)"] == status["asmp2(2)"] == status["chow"] == "holds"


# --- group law, fields, Gamma ------------------------------------------------------------------

def test_group_law_is_associative_with_inverse_and_gamma_a_subgroup():
    x, y, z = (rng(k).uniform(-3, 3, (50, 3)) for k in (1, 2, 3))
    P = SPACE.group_product
    np.testing.assert_allclose(P(P(x, y), z), P(x, P(y, z)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(P(x, SPACE.group_inverse(x)), 0.0, atol=1e-15)
    a, b = rng(4).integers(-5, 6, (50, 3)), rng(5).integers(-5, 6, (50, 3))
    ab = P(a, b)
    assert ab.dtype.kind == "i" and np.array_equal(ab[:, 2], a[:, 2] + b[:, 2] + a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    g1, g2, g3 = GENERATORS[:1], GENERATORS[1:2], GENERATORS[2:]
    comm = P(P(g1, g2), P(SPACE.group_inverse(g1), SPACE.group_inverse(g2)))
    np.testing.assert_array_equal(comm, 2 * g3)  # [g1, g2] = g3^2


def test_fields_are_left_invariant_and_bracket_to_2_d3():
    x1, x2, x3, a1, a2, a3, t = sp.symbols("x1 x2 x3 a1 a2 a3 t", real=True)
    X = SPACE.symbolic_fields()
    coords = SPACE.coords
    for i, Xi in enumerate(X):  # X_i(x) = d/dt x . (t e_i)
        e = [0, 0, 0]
        e[i] = t
        prod = sp.Matrix([coords[0] + e[0], coords[1] + e[1], coords[2] + e[2] + coords[0] * e[1] - coords[1] * e[0]])
        assert sp.simplify(prod.diff(t).subs(t, 0) - Xi) == sp.zeros(3, 1)
        # left invariance: d(L_a) X_i(x) = X_i(a . x), L_a(x) = a . x
        ax = sp.Matrix([a1 + coords[0], a2 + coords[1], a3 + coords[2] + a1 * coords[1] - a2 * coords[0]])
        lhs = ax.jacobian(coords) * Xi
        rhs = Xi.subs({coords[0]: ax[0], coords[1]: ax[1], coords[2]: ax[2]}, simultaneous=True)
        assert sp.simplify(lhs - rhs) == sp.zeros(3, 1)
    assert list(SPACE.symbolic_bracket()) == [0, 0, 2]
    assert SPACE.divergences() == [0, 0]


def test_identification_rules_are_left_multiplication_by_the_generators():
    x = rng(6).random((20, 3))
    g = lambda v: np.broadcast_to(v, x.shape)  # noqa: E731
    P = SPACE.group_product
    np.testing.assert_allclose(P(g(GENERATORS[0]), x), x + np.c_[np.ones(20), 0 * x[:, 0], x[:, 1]], atol=1e-15)
    np.testing.assert_allclose(P(g(GENERATORS[1]), x), x + np.c_[0 * x[:, 0], np.ones(20), -x[:, 0]], atol=1e-15)
    np.testing.assert_allclose(P(g(GENERATORS[2]), x), x + np.c_[0 * x[:, :2], np.ones(20)], atol=1e-15)


def test_reduction_is_idempotent_lands_in_the_domain_and_stays_in_the_orbit():
    x = rng(7).uniform(-40, 40, (2000, 3))
    r = reduce_mod_gamma(x)
    assert SPACE.contains(r).all()
    assert_same_points(r, x, atol=1e-12 * 40**2)
    np.testing.assert_array_equal(reduce_mod_gamma(r), r)
    inside = rng(8).random((500, 3))
    np.testing.assert_array_equal(reduce_mod_gamma(inside), inside)
    # every point of the orbit Gamma x has the same representative
    gam = rng(9).integers(-6, 7, (2000, 3)).astype(float)
    np.testing.assert_allclose(reduce_mod_gamma(SPACE.group_product(gam, x)), r, rtol=0, atol=1e-11)
    # integer arithmetic in lattice units is exact: delta_n Gamma on [0, n)^2 x [0, n^2)
    q = rng(10).integers(-50, 50, (2000, 3))
    rq = reduce_mod_gamma(q, scale=6)
    assert rq.dtype.kind == "i" and rq.min() >= 0 and (rq[:, :2] < 6).all() and (rq[:, 2] < 36).all()
    assert np.array_equal(reduce_mod_gamma(rq, scale=6), rq)


def test_boundary_rounding_stays_in_the_domain():
    x = np.array([[-1e-18, 0.3, 0.2], [0.4, -1e-18, 0.7], [0.1, 0.2, -1e-18], [1.0, 1.0, 1.0]])
    r = SPACE.reduce(x)
    assert SPACE.contains(r).all()
    assert_same_points(r, x)


def test_flow_commutes_with_gamma_and_is_the_cover_flow():
    x = rng(11).random((500, 3))
    c = rng(12).normal(0, 2, (500, 2))
    gam = rng(13).integers(-4, 5, (500, 3)).astype(float)
    y = SPACE.flow(x, c)
    assert SPACE.contains(y).all()
    assert_same_points(SPACE.flow(SPACE.group_product(gam, x), c), y, atol=1e-11)
    cover = SPACE.group_product(x, np.c_[c, np.zeros(500)])  # right multiplication by (c1, c2, 0)
    assert_same_points(y, cover)
    assert_same_points(SPACE.flow(y, -c), x, atol=1e-12)  # the flow of -Y inverts that of Y
    np.testing.assert_allclose(SPACE.flow(SPACE.flow(x, 0.3 * c), 0.7 * c), y, rtol=0, atol=1e-12)


# --- the lattice ----------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [4, 5, 6])
def test_lattice_is_symmetric_mass_conserving_haar_and_flow_built(n):
    g = nilmanifold_lattice(SPACE, n)
    assert g.n == n**4 and g.components[0] == 1
    assert abs(g.w.sum() - 1.0) <= 1e-12 and np.all(g.w == g.w[0])
    assert abs(g.C - g.C.T).max() == 0.0
    op = assemble(g, a=lambda x: 1.5 + np.cos(2 * np.pi * x[:, 0]) * 0.4, b=2.0)
    u = rng(14).random(g.n)
    assert abs(g.integrate(op @ u)) <= 1e-12 * g.integrate(np.abs(op @ u))
    # every edge is the exact flow of +-h Y, Y in {X1, X2, X1 + X2, X1 - X2}, reduced mod Gamma
    h = 1.0 / n
    r, cidx = g.C.nonzero()
    moves = np.array([[1, 0], [0, 1], [1, 1], [1, -1]]) * h
    landed = np.zeros(r.size, bool)
    for c in np.vstack([moves, -moves]):
        end = SPACE.flow(g.points[r], c[None, :])
        landed |= SPACE.distance_mod_gamma(end, g.points[cidx]) <= 1e-12
    assert landed.all()


def test_degenerate_lattices():
    n = 6
    assert nilmanifold_lattice(SPACE, n, edges="two").components[0] == 2  # parity of l + i j
    assert nilmanifold_lattice(SPACE, 5, edges="two").components[0] == 1  # odd n: l mod n^2 breaks it
    assert nilmanifold_lattice(SPACE, n, edges="first").components[0] > 2


# --- the exact spectrum --------------------------------------------------------------------------

def test_exact_spectrum_formula():
    lam = sub_laplacian_eigenvalues(40)
    pi = np.pi
    want = [0.0] + [4 * pi] * 4 + [8 * pi] * 8 + [12 * pi] * 16 + [4 * pi**2] * 4 + [16 * pi] * 7
    np.testing.assert_allclose(lam, want, rtol=1e-15)
    many = sub_laplacian_eigenvalues(60_000)
    assert np.all(np.diff(many) >= 0)
    top = many[-1]
    assert abs((many <= top).sum() / (top**2 / 64) - 1) < 0.05  # Weyl: N(lambda) ~ lambda^2 / 64


def test_block_spectrum_is_the_graph_spectrum():
    for n in (4, 6):
        direct = low_spectrum(assemble(nilmanifold_lattice(SPACE, n)), k=48).values[:40]
        np.testing.assert_allclose(lattice_spectrum(SPACE, n, 40), direct, rtol=0, atol=1e-10 * direct[-1])


#: the 32 lowest nonzero eigenvalues (clusters 4 pi x4, 8 pi x8, 12 pi x16, 4 pi^2 x4)
K = 32
LADDER = (6, 8, 12, 16)


@lru_cache(maxsize=None)
def grid_spectrum(n: int) -> np.ndarray:
    return lattice_spectrum(SPACE, n, K + 1)


def test_grid_spectrum_converges_at_second_order():
    """Measured: max relative error 0.172, 0.102, 0.047, 0.027 at n = 6, 8, 12, 16 (pairwise orders
    1.80, 1.90, 1.95); the fitted order 1.88 is asserted in [1.75, 2.1]."""
    exact = sub_laplacian_eigenvalues(K + 1)[1:]
    errs = []
    for n in LADDER:
        lam = grid_spectrum(n)
        assert abs(lam[0]) <= 1e-9 * lam[-1]
        errs.append(float(np.max(np.abs(lam[1:] - exact) / exact)))
    assert all(e1 < e0 for e0, e1 in zip(errs, errs[1:])), errs
    order = loglog_slope(1.0 / np.asarray(LADDER), np.asarray(errs))
    assert 1.75 <= order <= 2.1, (order, errs)
    assert errs[-1] < 0.03, errs


def test_grid_multiplicities_are_the_landau_multiplicities():
    """At n = 16 the lowest clusters have sizes 1, 4, 8, then 12 (k = +-3) + 4 (k = +-1, j = 1), 4 (torus)."""
    lam = grid_spectrum(16)
    gaps = np.flatnonzero(np.diff(lam) > 1e-8 * lam[-1]) + 1
    sizes = np.diff(np.concatenate([[0], gaps, [K + 1]]))
    assert list(sizes) == [1, 4, 8, 12, 4, 4], sizes


# --- particles -------------------------------------------------------------------------------------

def test_particle_step_is_the_space_flow():
    from repro.particles.nilmanifold import translate

    x = rng(15).random((300, 3))
    c = rng(16).normal(0, 1.5, (300, 2))
    got = np.empty_like(x)
    for i in range(len(x)):
        translate(x[i], c[i, 0], c[i, 1], got[i])
    np.testing.assert_allclose(got, SPACE.flow(x, c), rtol=0, atol=1e-13)


def test_particles_stay_in_the_domain_and_their_law_is_uniform():
    """From a point mass, the swarm at t = 1.5 (gap 4 pi: e^{-4 pi t} ~ 1e-8) on 4^3 cells passes the
    chi-square test of uniformity at level 1e-3, so the test fails falsely once in 1000 seeds; the seed
    is fixed (measured p = 0.31 for this seed; at t = 0.25 the same test gives p = 1.4e-10)."""
    from repro.particles.codes import stepper
    from repro.particles.rng import Streams
    from repro.particles.sde import SDEConfig, simulate

    assert stepper(SPACE).family == "group"  # found by its code, the module loaded on demand
    N = 12_800
    run = simulate(SPACE, np.tile([[0.5, 0.5, 0.5]], (N, 1)), [0.25, 1.5], SDEConfig(dt=0.01),
                   streams=Streams(3, ("nilmanifold-uniform",)))
    assert SPACE.contains(run.positions.reshape(-1, 3)).all()
    counts, _ = np.histogramdd(run.positions[-1], bins=(4, 4, 4), range=[(0, 1)] * 3)
    p = chisquare(counts.ravel()).pvalue
    assert p > 1e-3, p
    early, _ = np.histogramdd(run.positions[0], bins=(4, 4, 4), range=[(0, 1)] * 3)
    assert chisquare(early.ravel()).pvalue < 1e-3  # the test has power: at t = 0.25 (e^{-pi}) it rejects
