"""Local consistency of A_h with A_a^b (eq. Mainsysan) per class of nodes, by manufactured solutions.

Each band is set around the order measured on the ladder below and justified by the theory
written next to it; ``repro.grid.consistency`` defines the classes, the norms and the test
functions (a, b non-constant).  ``max``: the largest |tau| on the class; ``l1``: its
volume-weighted L1 contribution; ``form``: |omega_h(phi_h, psi_h) - omega_a^b(phi, psi)|.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from repro.grid.builders import euclidean_box_graph, heisenberg_lattice
from repro.grid.consistency import Ladder, ladder, manufactured, node_classes, pole_defect, truncation_error
from repro.grid.manifold_builders import so3_grid, sphere_grid
from repro.spaces import get_space

BUILDERS = {
    "euclidean": lambda s: (lambda r: euclidean_box_graph(s, r)),
    "heisenberg": lambda s: (lambda r: heisenberg_lattice(s, 1.0 / r)),
    "sphere": lambda s: (lambda r: sphere_grid(s, r)),
    "so3": lambda s: (lambda r: so3_grid(s, r)),
}
#: resolution ladders (cells per side, 1/h, rows, beta-rows); r even on the lattice (L3 / h^2 whole)
LADDERS = {"euclidean": (16, 32, 64), "heisenberg": (16, 24, 32), "sphere": (16, 32, 64, 128), "so3": (6, 8, 10, 12)}


@lru_cache(maxsize=None)
def measured(space: str, zero_flux: bool = True, defect: bool = False) -> Ladder:
    s = get_space(space)
    return ladder(BUILDERS[space](s), manufactured(s, zero_flux), LADDERS[space], pole_defect if defect else None)


# (space, zero_flux, class, norm, band, measured, why)
BANDS = [
    ("euclidean", True, "interior", "max", (1.8, 2.2), 1.87, "central 7-point differences: O(h^2)"),
    ("euclidean", True, "face", "max", (0.9, 1.2), 1.10,
     "one-sided flux at a Neumann face: O(h) from the third normal derivative"),
    ("euclidean", True, "edge", "max", (0.9, 1.2), 1.10, "two face errors add: O(h)"),
    ("euclidean", True, "corner", "max", (0.85, 1.2), 1.04, "three face errors add: O(h)"),
    ("euclidean", True, "face", "l1", (1.9, 2.3), 2.14, "O(h) on a volume fraction O(h)"),
    ("euclidean", True, "form", "form", (1.9, 2.1), 2.00,
     "midpoint edge sum; the missing half-cells see X_n(a phi) = O(h)"),
    ("euclidean", False, "interior", "max", (1.8, 2.2), 1.97, "interior unaffected by the boundary condition"),
    ("euclidean", False, "face", "max", (-1.2, -0.8), -1.05, "the normal flux d_n(a phi) != 0 is dropped: O(h^-1)"),
    ("euclidean", False, "face", "l1", (-0.4, 0.2), -0.15, "O(h^-1) on a volume O(h): O(1), no convergence to A phi"),
    ("euclidean", False, "edge", "l1", (0.7, 1.1), 0.92, "O(h^-1) on a volume O(h^2)"),
    ("euclidean", False, "corner", "l1", (1.8, 2.2), 1.99, "O(h^-1) on a volume O(h^3)"),
    ("euclidean", False, "form", "form", (0.85, 1.15), 0.99,
     "the omega_h edge sum misses the half-cells at the faces, where X_n(a phi) != 0"),
    ("heisenberg", True, "interior", "max", (1.7, 2.2), 1.79,
     "exact flows, second differences: O(h^2); tau/h^2 = 882, 1003, 1018 is still settling, hence 1.79"),
    ("heisenberg", True, "side", "max", (-0.2, 0.2), 0.03, "dropped X1 +- X2 edges at an x1-/x2-face: O(1)"),
    ("heisenberg", True, "side", "l1", (0.8, 1.2), 0.98, "O(1) on a volume fraction O(h)"),
    ("sphere", True, "interior", "max", (1.8, 2.2), 1.99, "D-orthogonal finite volumes away from the poles: O(h^2)"),
    ("sphere", True, "seam", "max", (1.8, 2.2), 2.00,
     "the grid is invariant under the phi-shift: the seam is interior"),
    ("sphere", True, "rank-drop", "max", (1.9, 2.5), 2.18, "O(h^2); the phi-part carries cos^2 theta -> 0"),
    ("sphere", True, "polar-zone", "max", (0.6, 1.2), 0.75,
     "the phi-difference of the m = 1 mode errs by ~ h^2 / sin theta, O(h) at theta ~ 2h"),
    ("sphere", True, "pole", "max", (-0.2, 0.2), 0.03,
     "the cap face at dtheta is not midway to the ring at 1.5 dtheta: the two-point flux errs by a fixed ratio, O(1)"),
    ("sphere", True, "pole-ring", "max", (-0.2, 0.25), 0.05, "the same cap-face flux: O(1)"),
    ("sphere", True, "pole", "l1", (1.8, 2.2), 2.00, "O(1) on a volume O(h^2)"),
    ("sphere", True, "pole-ring", "l1", (1.8, 2.3), 2.08, "O(1) on a volume O(h^2)"),
    ("sphere", True, "form", "form", (1.8, 2.2), 1.97, "second order in the weak form"),
    ("so3", True, "interior", "max", (1.75, 2.2), 1.92,
     "exact flows; fibre spreading f(1-f)/(M sin beta)^2 = O(h^2) for M = n"),
    ("so3", True, "seam", "max", (1.8, 2.3), 2.02,
     "the grid is invariant under the alpha- and gamma-shifts: the seam is interior"),
    ("so3", True, "chart-pole", "max", (1.0, 1.7), 1.45,
     "fibre spreading ~ 1/(2M) = O(h) next to beta = 0, pi (n <= 12: not yet at 1)"),
    ("so3", True, "chart-pole", "l1", (3.0, 4.0), 3.73, "O(h) or better on a volume O(h^2)"),
    ("so3", True, "form", "form", (1.8, 2.5), 2.26, "second order in the weak form"),
]


def _order(lad: Ladder, cls: str, norm: str) -> float:
    return lad.form_order() if norm == "form" else lad.order(cls, norm)


@pytest.mark.parametrize("space,zero_flux,cls,norm,band,value,why", BANDS,
                         ids=[f"{b[0]}-{'zf' if b[1] else 'flux'}-{b[2]}-{b[3]}" for b in BANDS])
def test_class_order(space, zero_flux, cls, norm, band, value, why):
    lad = measured(space, zero_flux)
    p = _order(lad, cls, norm)
    assert band[0] <= p <= band[1], (f"{space} {cls} ({norm}, zero_flux={zero_flux}): order {p:.3f} outside {band} "
                                     f"(measured {value} when the band was set: {why}); h = {lad.h}")


def test_bands_bracket_their_recorded_values():
    for b in BANDS:
        assert b[4][0] <= b[5] <= b[4][1], b


def test_sphere_pole_defect_fails_the_pole_ring_bands():
    """The local control: one pole's theta-edge conductances x 1.5 (all structure kept) turn the
    pole-ring error from O(1) into O(h^-1) and its L1 order from 2 into 1."""
    lad = measured("sphere", True, defect=True)
    assert lad.order("pole-ring", "max") < -0.6 and lad.order("pole-ring", "l1") < 1.4


def test_classes_partition_and_cover_every_kind():
    seen = set()
    for space, lad in LADDERS.items():
        s = get_space(space)
        g = BUILDERS[space](s)(lad[0])
        cl = node_classes(g, s)
        assert np.sum([m.astype(int) for m in cl.values()], axis=0).min() == 1
        seen |= set(cl)
    assert {"interior", "face", "edge", "corner", "side", "x3-face", "side-x3", "pole", "pole-ring", "rank-drop",
            "seam", "chart-pole"} <= seen


def test_truncation_error_vanishes_on_the_equilibrium():
    """A_h(1/a) = 0 exactly (thm:stablin), and so does A_a^b (1/a): tau = 0 for phi = 1/a."""
    import sympy as sp

    from repro.grid.consistency import Manufactured

    for space in ("sphere", "euclidean"):
        s = get_space(space)
        m = manufactured(s)
        eq = Manufactured(s, 1 / m.a, m.a, m.b, m.psi, True)
        assert sp.simplify(eq.A_phi) == 0
        tau = truncation_error(BUILDERS[space](s)(LADDERS[space][0]), eq)
        assert np.abs(tau).max() < 1e-9


@pytest.mark.xfail(strict=True, reason="clamp redirects the forward flow edges that leave through an x3-face, but "
                                       "a backward flow that leaves has no source node and its edge is dropped: the "
                                       "x3-face layer then is not consistent even in the weak form (form error "
                                       "3.1e-4, 3.7e-4, 4.4e-4 at h = 1/16, 1/24, 1/32)")
def test_heisenberg_x3_faces_are_weakly_consistent():
    assert measured("heisenberg", True).form_order() >= 1.0


@pytest.mark.slow
def test_heisenberg_without_zero_flux():
    lad = measured("heisenberg", False)
    assert 1.6 <= lad.order("interior", "max") <= 2.2  # measured 1.75
    assert -1.5 <= lad.order("side", "max") <= -0.8  # dropped flux X1(a phi) != 0: O(h^-1); measured -1.27
    assert 0.8 <= lad.form_order() <= 1.2  # measured 0.94
