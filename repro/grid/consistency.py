"""Local consistency of the grid operator A_h with A_a^b by manufactured solutions.

The exact operator of eq. (Mainsysan) is

    A_a^b phi = sum_i X_i^*(b X_i(a phi)) = -sum_i X_i(b X_i(a phi)),

since every X_i of every space is skew-adjoint for its measure (its ``Space.divergences`` are
zero).  It is computed with sympy from the space's own ``symbolic_fields`` in ambient coordinates
(R^3 for the boxes and S^2, the nine matrix entries for SO(3)): the fields are tangent, so
ambient derivatives along them are the intrinsic ones.  The truncation error at node i is

    tau_i = (A_h phi_h)_i - (A_a^b phi)(x_i),      phi_h = phi at the nodes,

and it is measured separately on each class of nodes (:func:`node_classes`): the interior, the
faces, edges and corners of the boxes, the clamped x3-faces of the Heisenberg lattice, the polar
caps, their first rings, the seam and the rank-drop circle x1 = 0 of the S^2 chart, and the
gimbal-lock rows beta ~ 0, pi and the seams of the SO(3) Euler chart.  Two norms per class: the
largest |tau_i| and the volume-weighted L1 contribution sum_{i in class} w_i |tau_i| / |M|
(repro.grid.norms.l1 on the class).  A class may be inconsistent pointwise (tau = O(1) or
O(h^-1)) yet contribute o(1) to the mean, because its volume fraction vanishes.

The weak measure is the form of eq. (Clpgenform1hol): the discrete omega_h(phi_h, psi_h) =
<A_h phi_h, psi_h>_a against omega_a^b(phi, psi) = int b X(a phi) . X(a psi), by an exact
(or spectrally accurate) quadrature.  It converges whether or not phi meets the zero-flux
condition, while <A_h phi_h, psi_h>_a -> <A phi, psi>_a only when it does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable

import numpy as np
import sympy as sp

from ..errors import ReproInputError
from ..lie import apply_field
from ..numerics import loglog_slope
from ..spaces.base import Space
from ..spaces.boxes import CoordinateBox, EuclideanBox, HeisenbergBox
from ..spaces.so3 import SO3, as_matrices
from ..spaces.sphere import Sphere
from .graph import WeightedGraph
from .norms import l1
from .operator import assemble

#: an endpoint within this of an x3-face is on it (lattice heights are multiples of h^2 >= 1e-8)
_ON_FACE = 1e-12

#: classes of nodes, in the order the reports list them
CLASSES = ("interior", "bulk", "face", "edge", "corner", "side", "x3-face", "side-x3", "polar-zone", "pole",
           "pole-ring", "rank-drop", "seam", "chart-pole")


def exact_operator(space: Space, phi: sp.Expr, a: sp.Expr, b: sp.Expr) -> sp.Expr:
    """A_a^b phi = -sum_i X_i(b X_i(a phi)) (eq. Mainsysan) from the space's symbolic fields."""
    x = space.coords
    return -sum(apply_field(X, b * apply_field(X, a * phi, x), x) for X in space.symbolic_fields())


def exact_form(space: Space, phi: sp.Expr, psi: sp.Expr, a: sp.Expr, b: sp.Expr) -> sp.Expr:
    """The integrand b sum_i X_i(a phi) X_i(a psi) of omega_a^b (eq. Clpgenform1hol)."""
    x = space.coords
    return b * sum(apply_field(X, a * phi, x) * apply_field(X, a * psi, x) for X in space.symbolic_fields())


def _numeric(space: Space, expr: sp.Expr) -> Callable[[np.ndarray], np.ndarray]:
    fn = sp.lambdify(list(space.coords), expr, modules="numpy", cse=True)

    def f(x: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(fn(*x.T), dtype=np.float64), (x.shape[0],)).copy()

    return f


@dataclass(frozen=True, eq=False)
class Manufactured:
    """A smooth phi with its exact A_a^b phi on ``space``; ``psi`` is the test function of the weak measure.

    ``zero_flux`` records whether a phi meets the conormal condition sum_i (X_i . n) b X_i(a phi) = 0
    on the boundary (always true on S^2 and SO(3))."""

    space: Space
    phi: sp.Expr
    a: sp.Expr
    b: sp.Expr
    psi: sp.Expr
    zero_flux: bool
    name: str = ""
    _fns: dict = field(default_factory=dict, repr=False)

    @cached_property
    def A_phi(self) -> sp.Expr:
        return exact_operator(self.space, self.phi, self.a, self.b)

    def numeric(self, key: str) -> Callable[[np.ndarray], np.ndarray]:
        """phi, a, b, psi, A_phi or form (the omega integrand) as a function of ambient points."""
        if key not in self._fns:
            expr = exact_form(self.space, self.phi, self.psi, self.a, self.b) if key == "form" else getattr(self, key)
            self._fns[key] = _numeric(self.space, expr)
        return self._fns[key]

    def exact_omega(self, order: int = 24) -> float:
        """omega_a^b(phi, psi) by the space's quadrature (``Space.quadrature``)."""
        x, w = self.space.quadrature(order)
        return float(np.dot(w, self.numeric("form")(x)))


def truncation_error(graph: WeightedGraph, mms: Manufactured) -> np.ndarray:
    """tau = A_h phi_h - (A_a^b phi)_h at every node (A_h with the arithmetic edge mean of b)."""
    x = mms.space.as_coords(graph.points)
    op = assemble(graph, mms.numeric("a")(x), mms.numeric("b")(x))
    return op.apply(mms.numeric("phi")(x)) - mms.numeric("A_phi")(x)


def form_error(graph: WeightedGraph, mms: Manufactured, omega: float | None = None) -> float:
    """|omega_h(phi_h, psi_h) - omega_a^b(phi, psi)|, the weak consistency of eq. (Clpgenform1hol)."""
    x = mms.space.as_coords(graph.points)
    op = assemble(graph, mms.numeric("a")(x), mms.numeric("b")(x))
    exact = mms.exact_omega() if omega is None else omega
    return abs(op.form(mms.numeric("phi")(x), mms.numeric("psi")(x)) - exact)


# --- node classes ---------------------------------------------------------------------------------

def _box_classes(graph: WeightedGraph, box: CoordinateBox) -> dict[str, np.ndarray]:
    """Cell-centred box: the number of coordinate directions in which a node is an end cell (1 face,
    2 edge, 3 corner); nodes with none are ``interior`` in the fixed middle box, else ``bulk``."""
    counts = np.asarray(graph.meta["cells"])
    h = box.lengths / counts
    idx = np.rint((graph.points - np.asarray(box.lo)) / h - 0.5).astype(np.int64)
    k = ((idx == 0) | (idx == counts - 1)).sum(axis=1)
    d = box.ambient_dim
    names = {1: "face", 2: "edge", 3: "corner"} if d == 3 else {1: "face", d: "corner"}
    out = {names[j]: k == j for j in range(1, d + 1) if j in names}
    inner = _fixed_inner(graph.points, np.asarray(box.lo), np.asarray(box.hi))
    return {"interior": (k == 0) & inner, "bulk": (k == 0) & ~inner, **out}


def _heisenberg_classes(graph: WeightedGraph, box: HeisenbergBox) -> dict[str, np.ndarray]:
    """Lattice nodes by where the time-h flows of X1, X2, X1 +- X2 (both signs) end: inside (interior),
    out through an x1- or x2-face only (side), through or onto an x3-face only (x3-face, where ``clamp``
    redirects the edge; the end cells of each column, stretched to the face, are counted here too),
    or both (side-x3: the box edges where the x3-faces meet the sides).  The boundary layer is
    O(h) thick, which is most of a thin box at coarse h, so ``interior`` is the fixed middle box
    (:func:`_fixed_inner`) and the other flow-interior nodes are ``bulk``."""
    h = float(graph.meta["h"])
    p = graph.points
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    side = np.zeros(graph.n, dtype=bool)
    top = np.zeros(graph.n, dtype=bool)
    for c in ((1, 0), (0, 1), (1, 1), (1, -1)):
        for s in (1.0, -1.0):
            e = box.flow(p, s * h * np.asarray(c, dtype=np.float64)[None, :])
            side |= np.any((e[:, :2] < lo[:2]) | (e[:, :2] > hi[:2]), axis=1)
            # nodes lie strictly inside the slab: an endpoint on an x3-face has no node either
            top |= (e[:, 2] <= lo[2] + _ON_FACE) | (e[:, 2] >= hi[2] - _ON_FACE)
    column = np.rint((p[:, :2] - lo[:2]) / h - 0.5).astype(np.int64)
    key = column[:, 0] * (column[:, 1].max() + 1) + column[:, 1]
    zmin = np.full(key.max() + 1, np.inf)
    zmax = np.full(key.max() + 1, -np.inf)
    np.minimum.at(zmin, key, p[:, 2])
    np.maximum.at(zmax, key, p[:, 2])
    top |= (p[:, 2] == zmin[key]) | (p[:, 2] == zmax[key])
    inner = _fixed_inner(p, lo, hi)
    free = ~side & ~top
    return {"interior": free & inner, "bulk": free & ~inner, "side": side & ~top, "x3-face": top & ~side,
            "side-x3": side & top}


def _fixed_inner(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Nodes at least a quarter of the box length from every face: a fixed compact set K."""
    q = (p - lo) / (hi - lo)
    return np.all((q >= 0.25) & (q <= 0.75), axis=1)


def _sphere_classes(graph: WeightedGraph) -> dict[str, np.ndarray]:
    """S^2 polar grid about e1: the two cap nodes at +-e1 (pole), the rings next to them (pole-ring),
    the two rings nearest the rank-drop circle x1 = 0 (rank-drop), the first and last phi-columns
    where the phi-edges wrap (seam, inside the band below), the other nodes within pi/4 of a pole
    (polar-zone: the chart's truncation error grows towards the poles like h^2 / sin(theta)), and
    the rest (interior, the fixed band |theta - pi/2| <= pi/4)."""
    x = graph.points
    dth = float(graph.meta["h"])
    theta = np.arccos(np.clip(x[:, 0], -1.0, 1.0))
    phi = np.mod(np.arctan2(x[:, 2], x[:, 1]), 2 * np.pi)
    dph = 2 * np.pi / int(graph.meta["columns"])
    pole = np.abs(np.abs(x[:, 0]) - 1.0) < 1e-12
    ring = ~pole & ((theta < 2 * dth) | (theta > np.pi - 2 * dth))
    drop = ~pole & ~ring & (np.abs(theta - np.pi / 2) < dth)
    polar = ~(pole | ring | drop) & (np.abs(theta - np.pi / 2) > np.pi / 4)
    seam = ~(pole | ring | drop | polar) & ((phi < dph) | (phi > 2 * np.pi - dph))
    return {"interior": ~(pole | ring | drop | seam | polar), "polar-zone": polar, "pole": pole, "pole-ring": ring,
            "rank-drop": drop, "seam": seam}


def _so3_classes(graph: WeightedGraph, space: SO3) -> dict[str, np.ndarray]:
    """SO(3) Euler chart A = R1(alpha) R2(beta) R1(gamma): the first and last beta-rows, next to the
    gimbal lock beta = 0, pi (chart-pole); the nodes on the first or last gamma-column or alpha-node,
    where the chart wraps (seam, inside the band below); the other nodes within pi/4 of beta = 0, pi
    (polar-zone: the fibre interpolation adds ~ h^2 / sin^2(beta), ~ 1/(2M) nearest the poles); the
    rest (interior, |beta - pi/2| <= pi/4).  beta = arccos A11, gamma = atan2(A12, A13),
    alpha = atan2(A21, -A31)."""
    A = as_matrices(graph.points)
    if space.convention == "left-invariant":
        A = np.transpose(A, (0, 2, 1))
    db = float(graph.meta["h"])
    beta = np.arccos(np.clip(A[:, 0, 0], -1.0, 1.0))
    gamma = np.mod(np.arctan2(A[:, 0, 1], A[:, 0, 2]), 2 * np.pi)
    alpha = np.mod(np.arctan2(A[:, 1, 0], -A[:, 2, 0]), 2 * np.pi)
    dg = 2 * np.pi / int(graph.meta["columns"])
    da = 2 * np.pi / int(graph.meta["fibre"])
    pole = (beta < db) | (beta > np.pi - db)
    polar = ~pole & (np.abs(beta - np.pi / 2) > np.pi / 4)
    wrap = (gamma < dg) | (gamma > 2 * np.pi - dg) | (alpha < 0.5 * da) | (alpha > 2 * np.pi - 1.5 * da)
    seam = ~(pole | polar) & wrap
    return {"interior": ~(pole | seam | polar), "polar-zone": polar, "chart-pole": pole, "seam": seam}


def node_classes(graph: WeightedGraph, space: Space) -> dict[str, np.ndarray]:
    """A partition of the nodes into the classes of the module docstring (boolean masks)."""
    if isinstance(space, HeisenbergBox):
        out = _heisenberg_classes(graph, space)
    elif isinstance(space, EuclideanBox):
        out = _box_classes(graph, space)
    elif isinstance(space, Sphere):
        out = _sphere_classes(graph)
    elif isinstance(space, SO3):
        out = _so3_classes(graph, space)
    else:
        raise ReproInputError(f"no node classes for the space {type(space).__name__}")
    total = np.sum([m.astype(int) for m in out.values()], axis=0)
    if not np.all(total == 1):  # a builder or classifier bug, never a user error
        raise AssertionError("node classes do not partition the nodes")
    return {k: v for k, v in out.items() if v.any()}


def pole_defect(graph: WeightedGraph, factor: float = 1.5) -> WeightedGraph:
    """The S^2 grid with the conductances of the theta-edges at the pole +e1 multiplied by ``factor``:
    a local defect that keeps every exact property of A_h (the negative control of the pole classes)."""
    north = int(np.flatnonzero(np.abs(graph.points[:, 0] - 1.0) < 1e-12)[0])
    C = graph.C.tolil()
    for j in graph.C[north].indices:
        C[north, j] = C[j, north] = factor * graph.C[north, j]
    return graph.with_conductances(C.tocsr(), name=graph.name + "-pole-defect")


# --- per-class errors and orders ------------------------------------------------------------------

def class_errors(graph: WeightedGraph, classes: dict[str, np.ndarray], tau: np.ndarray) -> dict[str, dict[str, float]]:
    """Per class: max |tau|, the volume-weighted L1 contribution sum_class w |tau| / |M|, and the
    class's volume fraction."""
    vol = graph.total_volume
    out = {}
    for name, mask in classes.items():
        sub = np.where(mask, tau, 0.0)
        out[name] = {"max": float(np.abs(tau[mask]).max()), "l1": l1(graph, sub) / vol,
                     "volume": float(graph.w[mask].sum()) / vol, "nodes": int(mask.sum())}
    return out


@dataclass(frozen=True)
class Ladder:
    """Truncation errors per class over a resolution ladder, and the fitted orders."""

    h: tuple[float, ...]
    errors: tuple[dict[str, dict[str, float]], ...]
    form: tuple[float, ...]

    def order(self, cls: str, norm: str = "max") -> float:
        """Least-squares slope of log error against log h (positive: the error decays like h^order)."""
        return loglog_slope(self.h, [e[cls][norm] for e in self.errors])

    @property
    def classes(self) -> tuple[str, ...]:
        """The classes present at every level (a class can be empty on a coarse grid)."""
        return tuple(c for c in CLASSES if all(c in e for e in self.errors))

    def form_order(self) -> float:
        return loglog_slope(self.h, self.form)

    def table(self) -> list[dict[str, float | str]]:
        """One row per class: the orders in max and L1 and the finest-level errors."""
        return [{"class": c, "order_max": self.order(c, "max"), "order_l1": self.order(c, "l1"),
                 "finest_max": self.errors[-1][c]["max"], "finest_l1": self.errors[-1][c]["l1"],
                 "volume_fraction": self.errors[-1][c]["volume"]} for c in self.classes]


def ladder(build: Callable[[int], WeightedGraph], mms: Manufactured, resolutions: tuple[int, ...],
           perturb: Callable[[WeightedGraph], WeightedGraph] | None = None) -> Ladder:
    """Per-class truncation errors of ``build(r)`` (optionally passed through ``perturb``, the
    negative controls) for each r, with h = graph.meta["h"]."""
    omega = mms.exact_omega()
    hs, errs, forms = [], [], []
    for r in resolutions:
        g = build(r)
        classes = node_classes(g, mms.space)
        if perturb is not None:
            g = perturb(g)
        hs.append(float(g.meta["h"]))
        errs.append(class_errors(g, classes, truncation_error(g, mms)))
        forms.append(form_error(g, mms, omega))
    return Ladder(tuple(hs), tuple(errs), tuple(forms))


# --- the manufactured solutions of the checks ------------------------------------------------------

def manufactured(space: Space, zero_flux: bool = True) -> Manufactured:
    """The test functions of the checks: smooth phi, a = 1/f and b non-constant and positive.

    On the boxes the zero-flux phi makes a phi meet the conormal condition (t = unit coordinates).
    Euclidean box: cos(pi t_k) terms (even about each face: face error O(h^2)) and
    t1^2 (1 - t1)^2 cos(pi t3) (third normal derivative nonzero: face error O(h)).  Heisenberg box
    (lo1 = lo2 = 0): a radial (1 - r^2/R^2)_+^6, R = min(hi1, hi2) (C^5; its rotation derivative
    -x2 d1 + x1 d2 and d3 vanish, and d1, d2 vanish where r >= R), plus
    sin^2(pi t1) sin^2(pi t2) t3^2 (1 - t3)^2, which vanishes to second order on every face and
    varies slowly in x3 (the box is thin).  ``zero_flux=False`` gives an exponential that does not
    meet it."""
    x = space.coords
    if isinstance(space, Sphere):
        return Manufactured(space, sp.exp(0.6 * x[0] - 0.4 * x[1] + 0.3 * x[2]) + x[0] * x[1],
                            sp.exp(0.2 * (x[1] - x[2])), 1 + sp.Rational(3, 10) * x[0] ** 2,
                            sp.cos(x[0] + 2 * x[2]), True, "sphere")
    if isinstance(space, SO3):
        A = sp.Matrix(3, 3, x)
        return Manufactured(space, sp.exp(A[0, 0] / 2 - sp.Rational(3, 10) * A[1, 2] + A[2, 1] / 5) + A[0, 1] * A[1, 0],
                            sp.exp((A[1, 1] - A[0, 2]) / 5), 1 + A[2, 2] ** 2 / 4, sp.cos(A[0, 0] + A[1, 2]), True,
                            "so3")
    if not isinstance(space, CoordinateBox):
        raise ReproInputError(f"no manufactured solution for the space {type(space).__name__}")
    lo, L = space.lo, space.lengths
    t = [(x[k] - lo[k]) / float(L[k]) for k in range(space.ambient_dim)]
    a = sp.exp((x[0] - 2 * x[1]) / 5)
    b = 1 + (x[0] + x[2]) ** 2 / 4
    psi = sp.exp(sp.Rational(1, 2) * t[0] + t[1] / 3 - t[2] / 4)
    if not zero_flux:
        return Manufactured(space, sp.exp(t[0] / 2 - t[1] / 3 + t[2] / 4) / a, a, b, psi, False,
                            f"{space.name}-exp")
    if isinstance(space, HeisenbergBox):
        if lo[0] != 0.0 or lo[1] != 0.0:
            raise ReproInputError("the zero-flux Heisenberg test function needs lo1 = lo2 = 0 "
                                  "(its radial part is about x1 = x2 = 0)")
        r2 = (x[0] ** 2 + x[1] ** 2) / min(space.hi[0], space.hi[1]) ** 2
        flat = sp.sin(sp.pi * t[0]) ** 2 * sp.sin(sp.pi * t[1]) ** 2 * (t[2] * (1 - t[2])) ** 2
        g = sp.Piecewise(((1 - r2) ** 6, r2 < 1), (0, True)) + flat * (1 + t[0] - t[1] / 2 + t[2] / 3) + 1
    else:
        c = [sp.cos(sp.pi * tk) for tk in t]
        g = 2 + c[0] + c[1] * c[2] + c[0] * c[1] / 2 + 4 * (t[0] * (1 - t[0])) ** 2 * c[2]
    return Manufactured(space, g / a, a, b, psi, True, f"{space.name}-zero-flux")


__all__ = ["exact_operator", "exact_form", "Manufactured", "truncation_error", "form_error",
           "node_classes", "pole_defect", "class_errors", "Ladder", "ladder", "manufactured", "CLASSES"]
