"""Symmetries of the fields and of the grids: a map T of the space is a symmetry of a grid when it
permutes the nodes (T(x_i) = x_{P(i)}) with w_P = w and C_{P,P} = C, so that A_h commutes with the
permutation; it is one of the operator A_1^1 = -sum X_i^2 (eq. Mainsysan) when T_* maps the pair
(X1, X2) to an orthonormal pair of the same span."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from repro.grid.builders import heisenberg_lattice
from repro.grid.consistency import node_classes, pole_defect
from repro.grid.graph import WeightedGraph
from repro.grid.manifold_builders import so3_grid, sphere_grid
from repro.spaces import get_space
from repro.spaces.so3 import as_matrices, flatten
from repro.spaces.sphere import B1, B2, B3, rotation


def permutation(points: np.ndarray, images: np.ndarray, tol: float = 1e-9) -> np.ndarray | None:
    """P with images[i] = points[P[i]], or None when some image is not a node."""
    d, P = cKDTree(points).query(images)
    return P if d.max() < tol and np.unique(P).size == P.size else None


def is_grid_symmetry(g: WeightedGraph, P: np.ndarray | None) -> bool:
    if P is None:
        return False
    diff = abs(g.C[P][:, P] - g.C)
    return bool(np.allclose(g.w[P], g.w, rtol=1e-12) and (diff.nnz == 0 or diff.max() <= 1e-12 * g.C.max()))


def preserves_operator(generators: tuple[np.ndarray, ...], S: np.ndarray) -> bool:
    """S B_i S^T (i = 1, 2) span span{B1, B2} orthonormally (Frobenius inner products)."""
    M = np.array([[np.sum((S @ Bi @ S.T) * Bj) / 2 for Bj in generators] for Bi in generators])
    return bool(np.allclose(M @ M.T, np.eye(2)))


# --- S^2 ----------------------------------------------------------------------------------------

POLE_SWAPS = {"rotation by pi about e2": rotation(np.array([[0.0, np.pi, 0.0]]))[0],
              "rotation by pi about e3": rotation(np.array([[0.0, 0.0, np.pi]]))[0],
              "reflection x1 -> -x1": np.diag([-1.0, 1.0, 1.0])}


@pytest.mark.parametrize("name", POLE_SWAPS)
def test_sphere_pole_swap(name):
    S = POLE_SWAPS[name]
    assert preserves_operator((B1, B2), S)
    g = sphere_grid(get_space("sphere"), 16)
    P = permutation(g.points, g.points @ S.T)
    assert is_grid_symmetry(g, P)
    north, south = np.flatnonzero(np.abs(np.abs(g.points[:, 0]) - 1) < 1e-12)
    assert P[north] == south and P[south] == north
    assert not is_grid_symmetry(pole_defect(g), P)  # the one-pole defect breaks it


def test_sphere_rotations_about_e1_by_the_column_step():
    g = sphere_grid(get_space("sphere"), 16)
    S = rotation(np.array([[2 * np.pi / 32, 0.0, 0.0]]))[0]
    assert preserves_operator((B1, B2), S) and is_grid_symmetry(g, permutation(g.points, g.points @ S.T))
    half = rotation(np.array([[np.pi / 32, 0.0, 0.0]]))[0]  # half a step maps nodes off the grid
    assert permutation(g.points, g.points @ half.T) is None


# --- SO(3) ----------------------------------------------------------------------------------------

def _r(axis: int, t: float) -> np.ndarray:
    w = np.zeros((1, 3))
    w[0, axis] = t
    return rotation(w)[0]


N = 4  # 2n gamma-columns, 2nM alpha-nodes with M = n
DG, DA = 2 * np.pi / (2 * N), 2 * np.pi / (2 * N * N)
#: (side, g, operator symmetry, grid symmetry), found by computation on the n = 4 grid
SO3_MAPS = {
    "right R1(dgamma)": ("right", _r(0, DG), True, True),
    "right R1(dalpha)": ("right", _r(0, DA), True, False),
    "right R2(pi)": ("right", _r(1, np.pi), True, True),
    "right R3(pi)": ("right", _r(2, np.pi), True, True),
    "right R2(dbeta)": ("right", _r(1, np.pi / N), True, False),
    "left R1(dalpha)": ("left", _r(0, DA), True, True),
    "left R1(dalpha/2)": ("left", _r(0, DA / 2), True, False),
    "left R2(pi)": ("left", _r(1, np.pi), True, True),
    "left R3(pi)": ("left", _r(2, np.pi), True, True),
    "left R2(pi/2)": ("left", _r(1, np.pi / 2), False, False),
    "left R3(dalpha)": ("left", _r(2, DA), False, False),
}


@pytest.mark.parametrize("name", SO3_MAPS)
def test_so3_symmetries(name):
    """X_i(A) = B_i A is right-invariant, so every right translation preserves the fields; a left
    translation by g preserves -(X1^2 + X2^2) iff g e1 = +-e1 (g B_i g^T stay in span{B1, B2})."""
    side, G, op_sym, grid_sym = SO3_MAPS[name]
    assert (True if side == "right" else preserves_operator((B1, B2), G)) == op_sym
    space = get_space("so3")
    g = so3_grid(space, N)
    A = as_matrices(g.points)
    img = G @ A if side == "left" else A @ G
    pts, imgs = flatten(A), flatten(img)
    assert is_grid_symmetry(g, permutation(pts, imgs)) == grid_sym
    if side == "right":  # the fields themselves: X_i(A g) = X_i(A) g
        F, FG = space.fields(pts), space.fields(imgs)
        assert np.allclose(as_matrices(FG[0]), as_matrices(F[0]) @ G)
    _ = B3


# --- Heisenberg --------------------------------------------------------------------------------------

@pytest.mark.parametrize("shift", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (2, -1, 3)])
def test_heisenberg_left_translations_in_the_interior(shift):
    """The lattice g0 . {(ih, jh, kh^2)} is invariant under left translation by g0 l g0^-1 with l a
    lattice element, and the fields are left-invariant: the stencil (neighbours and conductances)
    of every flow-interior node is carried to that of its image."""
    box = get_space("heisenberg")
    h = 1.0 / 16
    g = heisenberg_lattice(box, h)
    cl = node_classes(g, box)
    free = cl["interior"] | cl.get("bulk", np.zeros(g.n, bool))
    g0 = np.array([[box.lo[0] + h / 2, box.lo[1] + h / 2, box.lo[2] + h * h / 2]])
    inv = -g0
    ell = np.array([[shift[0] * h, shift[1] * h, shift[2] * h * h]])
    L = box.group_product(box.group_product(g0, ell), inv)
    img = box.group_product(np.broadcast_to(L, g.points.shape), g.points)
    tree = cKDTree(g.points)
    d, P = tree.query(img)
    on = (d < 1e-12) & free
    on &= free[P]
    assert on.sum() > 1000
    checked = 0
    sample = np.flatnonzero(on)[::7]  # every 7th: a spread over the interior, quick
    for i in sample:
        row_i, row_j = g.C[i], g.C[P[i]]
        nb = box.group_product(np.broadcast_to(L, (row_i.indices.size, 3)), g.points[row_i.indices])
        dd, q = tree.query(nb)
        assert dd.max() < 1e-12
        assert sorted(zip(q, np.round(row_i.data, 15))) == sorted(zip(row_j.indices, np.round(row_j.data, 15)))
        assert g.w[i] == g.w[P[i]]
        checked += 1
    assert checked == sample.size


def test_heisenberg_right_translation_is_not_a_lattice_symmetry():
    """The fields are left- but not right-invariant: a right translation moves the x3 heights of
    the stencil by +-h (x1 c2 - x2 c1 changes) and does not carry stencils to stencils."""
    box = get_space("heisenberg")
    h = 1.0 / 8
    g = heisenberg_lattice(box, h)
    x = g.points[g.n // 2:g.n // 2 + 1]
    R = np.array([[h, 0.0, 0.0]])
    c = np.array([[0.0, h]])
    left = box.flow(box.group_product(R, x), c) - box.group_product(R, box.flow(x, c))
    right = box.flow(box.group_product(x, R), c) - box.group_product(box.flow(x, c), R)
    assert np.abs(left).max() < 1e-15 and np.abs(right).max() > h * h
