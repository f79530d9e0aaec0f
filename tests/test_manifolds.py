"""S^2 and SO(3): flows, brackets, Haar invariance, sampling, push-forward, grids, bad input.

Statistical tests use fixed seeds; each is a Kolmogorov-Smirnov test at alpha = 1e-3, and the
file has 4 of them: a family-wise false-failure rate <= 4e-3 were the seeds redrawn (they are not).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats as st
import sympy as sp

from repro.errors import ReproInputError
from repro.grid.manifold_builders import so3_grid, so3_grid_spectrum, sphere_grid
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.spaces import get_space
from repro.spaces.so3 import (SO3, as_matrices, flatten, haar_rule, log_rotation, marginal_density, paper_target,
                              paper_target_marginal, push_forward)
from repro.spaces.sphere import B1, B2, B3, Sphere, sub_laplacian_eigenvalues
from repro.spaces.testing import (assert_close_points, assert_on_sphere, assert_rotations, assert_tangent,
                                  random_rotations, random_sphere_points, rng_for)
from theorems.spectral_reference import galerkin_spectrum

ALPHA = 1e-3


def test_registered():
    assert isinstance(get_space("sphere"), Sphere) and isinstance(get_space("so3"), SO3)


# --- flows ------------------------------------------------------------------------------------------

def test_sphere_flow_stays_and_composes():
    s = Sphere()
    x = random_sphere_points("flow-s2", 200)
    c = rng_for("flow-s2-c").standard_normal((200, 2)) * 3
    y = s.flow(x, c)
    assert_on_sphere(y)
    assert_close_points(s.flow(y, -c), x)  # exp(-cB) exp(cB) = I
    # a small step agrees with the field to second order
    t = 1e-5
    d = (s.flow(x, np.array([[t, 0.0]])) - x) / t
    assert_close_points(d, s.fields(x)[0], atol=1e-4)
    assert_tangent(s, x, s.fields(x)[1])


@pytest.mark.parametrize("conv", ["right-invariant", "left-invariant"])
def test_so3_flow_stays_and_matches_expm(conv):
    from scipy.linalg import expm

    g = SO3(conv)
    A = random_rotations(("flow-so3", conv == "right-invariant"), 50)
    c = rng_for(("flow-so3-c", 1)).standard_normal((50, 2)) * 2
    Y = g.flow(A, c)
    assert_rotations(Y)
    for a, ci, y in zip(as_matrices(A)[:5], c[:5], as_matrices(Y)[:5]):
        E = expm(ci[0] * B1 + ci[1] * B2)
        assert_close_points(y, E @ a if conv == "right-invariant" else a @ E)
    assert_tangent(g, A, g.fields(A)[0])


# --- brackets ----------------------------------------------------------------------------------------

def test_brackets():
    s = Sphere()
    assert sp.simplify(s.symbolic_bracket() - s.bracket_field()) == sp.zeros(3, 1)  # [X~1, X~2] = X~3
    assert SO3("right-invariant").bracket_sign() == 1 and SO3("left-invariant").bracket_sign() == -1
    # the matrix commutator itself: [B1, B2] = B1 B2 - B2 B1 = -B3
    assert np.array_equal(B1 @ B2 - B2 @ B1, -B3)


def test_ranks():
    s = Sphere()
    x = random_sphere_points("rank", 100)
    assert np.all(s.bracket_rank(x) == 2) and np.all(s.bracket_rank(x, depth=0) == 2)
    t = np.linspace(0, 2 * np.pi, 7)
    circle = np.stack([0 * t, np.cos(t), np.sin(t)], axis=1)
    assert np.all(s.bracket_rank(circle, depth=0) == 1) and np.all(s.bracket_rank(circle) == 2)
    g = SO3()
    A = random_rotations("rank-so3", 30)
    assert np.all(g.bracket_rank(A) == 3) and np.all(g.bracket_rank(A, nfields=1) == 1)


# --- measure ----------------------------------------------------------------------------------------

def test_skew_adjoint_and_invariance():
    assert Sphere().skew_adjointness_defect(rng_for("skew-s2")) < 1e-13
    for conv in ("right-invariant", "left-invariant"):
        assert SO3(conv).skew_adjointness_defect(rng_for(("skew-so3", len(conv)))) < 1e-13
    right_inv, left_inv = SO3("right-invariant"), SO3("left-invariant")
    assert right_inv.invariance_defect("right") < 1e-14 < right_inv.invariance_defect("left")
    assert left_inv.invariance_defect("left") < 1e-14 < left_inv.invariance_defect("right")


def test_haar_invariance_by_quadrature():
    """int f(e^{tB} A) dA = int f(A) dA = int f(A e^{tB}) dA for a polynomial f of degree 4."""
    pts, w = haar_rule(4)
    A = as_matrices(pts)
    rng = rng_for("haar-inv")
    C = rng.standard_normal((3, 3))

    def f(M):
        return np.einsum("ij,nij->n", C, M) ** 2 * M[:, 0, 0] ** 2

    base = np.dot(w, f(A))
    for g in as_matrices(random_rotations("haar-inv-g", 3)):
        assert abs(np.dot(w, f(g @ A)) - base) < 1e-12 * abs(base)
        assert abs(np.dot(w, f(A @ g)) - base) < 1e-12 * abs(base)


def test_sampling_uniform_sphere():
    """Archimedes: x . e is uniform on [-1, 1] for uniform x (KS, alpha = 1e-3)."""
    x = random_sphere_points("uniform-s2", 20_000)
    assert st.kstest(x @ np.array([0.6, 0.0, 0.8]), "uniform", args=(-1, 2)).pvalue > ALPHA


def test_sampling_uniform_so3():
    """The rotation angle of a Haar rotation has density (1 - cos t)/pi on [0, pi] (KS, alpha = 1e-3)."""
    A = as_matrices(random_rotations("uniform-so3", 20_000))
    t = np.arccos(np.clip((np.trace(A, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert st.kstest(t, lambda s: (s - np.sin(s)) / np.pi).pvalue > ALPHA
    # and the first column is uniform on S^2
    assert st.kstest(A[:, 2, 0], "uniform", args=(-1, 2)).pvalue > ALPHA


# --- push-forward ------------------------------------------------------------------------------------

def test_log_rotation_inverts_exp():
    A = random_rotations("log", 500)
    assert_close_points(as_matrices(log_rotation(A)), as_matrices(A))
    w = log_rotation(A)
    assert np.linalg.norm(w, axis=1).max() <= np.pi + 1e-12
    # angles near pi and 0
    for t in (np.pi, np.pi - 1e-9, 1e-13, 0.0):
        v = np.array([[0.6 * t, 0.0, 0.8 * t]])
        assert_close_points(as_matrices(log_rotation(as_matrices(v))), as_matrices(v))


def test_push_forward_and_marginals():
    A = random_rotations("push", 10)
    for j in range(3):
        assert_close_points(push_forward(A, np.eye(3)[j]), as_matrices(A)[:, :, j])
    n = random_sphere_points("push-n", 20)
    for j in range(3):
        assert np.abs(marginal_density(paper_target, np.eye(3)[j], n) - paper_target_marginal(n, j)).max() < 1e-12
    # the marginal of the uniform law is uniform (density 1 for normalized area)
    assert np.abs(marginal_density(lambda x: np.ones(len(x)), np.array([0.0, 0.6, 0.8]), n) - 1).max() < 1e-14
    # the push-forward of Haar samples under -e2 is uniform on S^2 (KS on a coordinate, alpha = 1e-3)
    y = push_forward(random_rotations("push-ks", 20_000), np.array([0.0, -1.0, 0.0]))
    assert st.kstest(y[:, 1], "uniform", args=(-1, 2)).pvalue > ALPHA


# --- the exact reference -----------------------------------------------------------------------------

def test_reference_by_irreps():
    """J^2 - J_x^2 in the spin-l irrep has eigenvalues l(l+1) - m^2 (J_x built from J_+, J_-)."""
    for l in range(6):
        m = np.arange(-l, l + 1)
        jp = np.diag(np.sqrt(l * (l + 1) - m[:-1] * (m[:-1] + 1)), -1)  # J_+ |m> = c |m+1>
        jx = (jp + jp.T) / 2
        lam = np.linalg.eigvalsh(l * (l + 1) * np.eye(2 * l + 1) - jx @ jx)
        assert np.allclose(lam, np.sort(l * (l + 1) - m**2.0), atol=1e-10)


def test_reference_by_galerkin():
    """Polynomials of degree <= L carry exactly the (l, m) with l <= L."""
    def upto(L, mult):
        return np.sort([l * (l + 1) - m * m for l in range(L + 1) for m in range(-l, l + 1) for _ in range(mult(l))])

    assert np.allclose(galerkin_spectrum(Sphere(), 4), upto(4, lambda l: 1), atol=1e-9)
    assert np.allclose(galerkin_spectrum(SO3(), 2), upto(2, lambda l: 2 * l + 1), atol=1e-9)
    # and the formula's lowest values agree with it where l <= L covers them
    assert np.allclose(sub_laplacian_eigenvalues(6), upto(4, lambda l: 1)[:6])


# --- grids ------------------------------------------------------------------------------------------

def test_sphere_grid_structure():
    g = sphere_grid(Sphere(normalized=False), 8)
    assert g.n == 2 + 6 * 16 and abs(g.total_volume - 4 * np.pi) < 1e-12 and g.meta["landing_error"] < 1e-12
    assert g.components[0] == 1
    assert sphere_grid(Sphere(), 8, variant="latitude").components[0] == 6 + 2
    gn = sphere_grid(Sphere(), 8)
    assert abs(gn.total_volume - 1) < 1e-12
    op, opn = assemble(g), assemble(gn)
    assert abs(op.matrix - opn.matrix).max() < 1e-12  # A does not depend on the normalization
    assert np.abs(op.matrix @ np.ones(g.n)).max() < 1e-12  # A 1 = 0
    assert abs(g.w @ (op.matrix @ rng_for("mass").random(g.n))) < 1e-12  # mass


def test_so3_grid_structure_and_block_spectrum():
    for conv in ("right-invariant", "left-invariant"):
        g = so3_grid(SO3(conv), 4)
        assert g.n == 1024 and abs(g.total_volume - 1) < 1e-12 and g.meta["landing_error"] < 1e-12
        assert_rotations(g.points)  # rotation vectors, read back as matrices
        A = as_matrices(g.points)
        assert_close_points(as_matrices(log_rotation(A)), A)
        assert g.components[0] == 1
    assert so3_grid(SO3(), 4, variant="meridian").components[0] == 8 * 32
    direct = low_spectrum(assemble(g), k=40).values[:28]
    assert np.abs(direct - so3_grid_spectrum(SO3(), 4, 28)).max() < 1e-10


def test_refinement_converges():
    """Error of the lowest eigenvalues falls by ~4 per halving of h (full order checks: theorems)."""
    ex = sub_laplacian_eigenvalues(14)[1:]
    e1, e2 = (np.abs(low_spectrum(assemble(sphere_grid(Sphere(), n)), k=24).values[1:14] - ex).max() for n in (16, 32))
    assert 3.0 < e1 / e2 < 5.0
    ex = sub_laplacian_eigenvalues(20, "2l+1")[1:]
    e1, e2 = (np.abs(so3_grid_spectrum(SO3(), n, 20)[1:] - ex).max() for n in (8, 16))
    assert 3.0 < e1 / e2 < 5.0


@pytest.mark.slow
def test_so3_block_spectrum_matches_graph_n8():
    g = so3_grid(SO3(), 8)
    assert np.abs(low_spectrum(assemble(g), k=40).values[:30] - so3_grid_spectrum(SO3(), 8, 30)).max() < 1e-9


# --- bad input ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("call", [
    lambda: Sphere().flow(np.zeros((2, 3)), np.zeros((2, 3))),
    lambda: Sphere().fields(np.zeros((2, 4))),
    lambda: SO3("middle"),
    lambda: SO3("left"),  # the old name of "right-invariant"
    lambda: SO3("right"),
    lambda: SO3().fields(np.zeros((2, 8))),
    lambda: SO3().flow(flatten(np.eye(3)), np.zeros((2, 2))),
    lambda: push_forward(flatten(np.eye(3)), [1.0, 1.0, 0.0]),
    lambda: push_forward(flatten(np.eye(3)), [1.0, 0.0]),
    lambda: sphere_grid(Sphere(), 2),
    lambda: sphere_grid(Sphere(), 8, variant="wrong"),
    lambda: sphere_grid(SO3(), 8),
    lambda: so3_grid(SO3(), 5),
    lambda: so3_grid(SO3(), 4, M=0),
    lambda: so3_grid(Sphere(), 4),
    lambda: Sphere().sample_uniform(np.random.default_rng(0), 0),
    lambda: sub_laplacian_eigenvalues(0),
    lambda: marginal_density(paper_target, [0, 0, 1], np.zeros((2, 3)), nodes=1),
])
def test_bad_input(call):
    with pytest.raises(ReproInputError) as exc:
        call()
    assert "\n" not in str(exc.value)


def test_conventions_are_named_by_the_invariance_of_the_fields():
    """X_i(A) = B_i A (the paper's formula) is right-invariant; the old side names are refused."""
    assert SO3().convention == "right-invariant" and SO3().code == "so3-right-invariant"
    with pytest.raises(ReproInputError, match="'left' is now called 'right-invariant'"):
        SO3("left")
    with pytest.raises(ReproInputError, match="'right' is now called 'left-invariant'"):
        SO3("right")


def test_unnormalized_volumes():
    assert Sphere().unnormalized_volume == 4 * np.pi and Sphere(normalized=False).volume == 4 * np.pi
    assert SO3().unnormalized_volume == 8 * np.pi**2 and SO3().volume == 1.0
