"""Graph builders on the compact manifolds S^2 and SO(3) (docs/architecture.md, "Grids").

Every edge is an exact flow of a horizontal field; its endpoint is carried to mesh nodes with
nonnegative weights, and the conductances are symmetrized, c_ij = (w_i Q_ij + w_j Q_ji)/2 with
Q_ij = (interpolation weight) / step^2.  Node volumes are the exact measures of the cells.
Hence every exact structural property of A_a^b (repro.grid.operator) holds; consistency with
-(X1^2 + X2^2) is measured against its exact spectrum (theorems/spectral_reference.py).

S^2 (:func:`sphere_grid`)
    Polar grid about e1, the axis of [X~1, X~2] = X~3: n rows in the angle theta from e1
    (x1 = cos theta), 2n columns in the angle phi about e1, nodes at the cell centres; the first
    and last rows are single polar cap cells with their node at +-e1 (D = I there), which keeps
    the largest exit rate ~ 1/dtheta^2 instead of ~ 1/(dtheta dphi)^2 for a ring of tiny cells.
    In the orthonormal frame (e_theta, e_phi), D = X~1 X~1^T + X~2 X~2^T = diag(1, cos^2 theta): the
    grid is D-orthogonal.
    * theta-edges: the exact flow of the constant control c = (cos phi, -sin phi) dtheta, the
      rotation about the horizontal axis (0, -sin phi, cos phi): it moves along the meridian and
      lands on the next node exactly (weight 1).  Conductance sin(theta_f) dphi / dtheta.
    * phi-edges: the exact flow of X~3 (rotation about e1 by dphi), node to node, carrying the
      e_phi component cos^2 theta of D.  Conductance cos^2(theta) dtheta / (sin(theta) dphi).
    Variants: ``"laplacian"`` replaces cos^2 theta by 1 (the Laplace-Beltrami operator, whose
    spectrum l(l+1) is *not* the reference; a negative control), ``"latitude"`` keeps only the
    phi-edges: the single horizontal field cos(theta) e_phi, whose orbits are the latitude circles
    (not bracket generating: n - 2 rings and 2 isolated caps).

SO(3) (:func:`so3_grid`, ``convention="right-invariant"``: X_i(A) = B_i A)
    Euler angles A = R1(alpha) R2(beta) R1(gamma) (R1 about e1, R2 about e2): n rows in beta,
    2n columns in gamma, 2n M nodes in alpha.  X3 = d/dalpha (left multiplication by e^{t B3}) is
    the vertical direction; the horizontal orthonormal frame is d/dbeta and Y / sin(beta) with
    Y = d/dgamma - cos(beta) d/dalpha, and -(X1^2 + X2^2) = -(1/sin b) d_b (sin b d_b) - Y^2 / sin^2 b.
    * beta-edges: the exact flow of the constant control c = (sin alpha, cos alpha) dbeta (left
      multiplication by the rotation about R1(alpha) e2), node to node.
    * Y-edges: the exact flow A -> R1(-cos(beta) dgamma) A R1(dgamma) (left and right rotations
      about e1 commute).  It lands on the next gamma column at alpha - cos(beta) dgamma, between
      two alpha nodes: carried to them with the linear weights (1 - f, f).  This spreading adds a
      vertical diffusion f(1 - f)(dalpha/dgamma)^2 / sin^2(beta) <= 1/(4 M^2 sin^2 beta), so M must grow
      with n.  Near the poles f(1 - f) ~ M beta^2 / 2 and the term is ~ 1/(2M): M = ceil(n/2) leaves
      the l = 2, |m| = 2 cluster (fibre modes concentrated at the poles) converging at first
      order (relative errors 0.051, 0.048 at n = 6, 8), while the default M = n gives second order
      in h = pi/n (nodes 4 n^4).  With a fixed M the grid converges to a wrong operator
      (``"fixed-fibre"``, M = 1: a negative control).
    ``"meridian"`` keeps only the beta-edges (one field: disconnected).
    For ``convention="left-invariant"`` the node matrices are transposed: (e^{tB} A)^T = A^T e^{-tB}, so
    the same graph carries the right-multiplication flows.  Node positions are stored as rotation
    vectors (n, 3) (repro.spaces.so3.as_matrices turns them into matrices).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sps

from ..errors import ReproInputError, require_choice, require_count, require_memory, require_steps
from ..spaces.so3 import SO3, euler_matrices, flatten, log_rotation
from ..spaces.sphere import Sphere, rotate, rotation
from .graph import WeightedGraph, require_build_memory

#: tolerance for "the flow endpoint is this node" (unit vectors / rotation entries)
_EXACT = 1e-10


def _symmetric(n: int, rows: list[np.ndarray], cols: list[np.ndarray], vals: list[np.ndarray]) -> sps.csr_matrix:
    """C = (Q + Q^T)/2 for the one-sided couplings Q (w_i-weighted), summed over duplicates."""
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    Q = sps.csr_matrix((v, (r, c)), shape=(n, n))
    return ((Q + Q.T) * 0.5).tocsr()


def _check_landing(name: str, endpoints: np.ndarray, nodes: np.ndarray) -> float:
    err = float(np.abs(endpoints - nodes).max()) if len(nodes) else 0.0
    if err > _EXACT:
        raise AssertionError(f"{name}: flow endpoints miss their nodes by {err:.3g}")  # a builder bug
    return err


def sphere_grid(space: Sphere, n: int, variant: str = "sub-laplacian") -> WeightedGraph:
    """The polar grid about e1 with n theta-rows (the first and last are polar cap cells, one node
    each at +-e1) and 2n phi-columns (module docstring)."""
    if not isinstance(space, Sphere):
        raise ReproInputError(f"sphere_grid needs the sphere space; got {type(space).__name__}")
    n = require_count("rows of the sphere grid", n, 3)
    require_choice("sphere grid variant", variant, ("sub-laplacian", "laplacian", "latitude"))
    require_build_memory(f"sphere_grid: n = {n} rows", 2.0 + (n - 2.0) * 2.0 * n, "take fewer rows")
    nt, nphi = n, 2 * n
    dth, dph = math.pi / nt, 2 * math.pi / nphi
    tf = np.linspace(0.0, math.pi, nt + 1)
    tc = 0.5 * (tf[1:] + tf[:-1])[1:-1]  # ring rows 1 .. n-2
    ph = (np.arange(nphi) + 0.5) * dph
    T, P = np.meshgrid(tc, ph, indexing="ij")
    ring = np.stack([np.cos(T), np.sin(T) * np.cos(P), np.sin(T) * np.sin(P)], axis=-1).reshape(-1, 3)
    pts = np.vstack([[1.0, 0.0, 0.0], ring, [-1.0, 0.0, 0.0]])
    nr = nt - 2
    index = 1 + np.arange(nr * nphi).reshape(nr, nphi)
    north, south = 0, len(pts) - 1
    scale = space.volume / space.unnormalized_volume  # normalized area scales volumes and conductances alike
    cap = 2 * math.pi * (1 - math.cos(dth))
    w = np.concatenate([[cap], np.repeat((np.cos(tf[1:-2]) - np.cos(tf[2:-1])) * dph, nphi), [cap]]) * scale

    rows, cols, vals = [], [], []
    err = 0.0
    # theta-edges: exact flow of the constant control (cos phi, -sin phi) dtheta along the meridian at phi
    src = np.concatenate([np.full(nphi, north), index[:-1].ravel(), index[-1]])
    dst = np.concatenate([index[0], index[1:].ravel(), np.full(nphi, south)])
    phis = np.concatenate([ph, P[:-1].ravel(), ph])
    step = np.concatenate([np.full(nphi, tc[0]), np.full((nr - 1) * nphi, dth), np.full(nphi, math.pi - tc[-1])])
    c = np.stack([np.cos(phis), -np.sin(phis)], axis=1) * step[:, None]
    if variant != "latitude":
        err = _check_landing("sphere theta-edges", space.flow(pts[src], c), pts[dst])
        # face at theta_f (length sin(theta_f) dphi) over the distance between the two nodes
        faces = np.concatenate([np.full(nphi, math.sin(tf[1]) / tc[0]), np.repeat(np.sin(tf[2:-2]) / dth, nphi),
                                np.full(nphi, math.sin(tf[-2]) / (math.pi - tc[-1]))])
        cond = faces * dph * scale
        rows += [src, dst]
        cols += [dst, src]
        vals += [cond, cond]
    # phi-edges (ring rows): exact flow of X~3 = rotation about e1 by dphi, carrying D_phiphi
    src = index.ravel()
    dst = np.roll(index, -1, axis=1).ravel()
    end = rotate(pts[src], np.broadcast_to(np.array([dph, 0.0, 0.0]), (src.size, 3)))
    err = max(err, _check_landing("sphere phi-edges", end, pts[dst]))
    d_phiphi = np.ones(nr) if variant == "laplacian" else np.cos(tc) ** 2
    cond = np.repeat(d_phiphi * dth / (np.sin(tc) * dph), nphi) * scale
    rows += [src, dst]
    cols += [dst, src]
    vals += [cond, cond]
    C = _symmetric(w.size, rows, cols, vals)
    return WeightedGraph(w, pts, C, name=f"sphere-{variant}-n{n}",
                         meta={"h": dth, "rows": nt, "columns": nphi, "variant": variant, "kind": "sphere",
                               "landing_error": err})


def _so3_layout(space: SO3, n: int, M: int | None, variant: str) -> dict:
    """Row data of the SO(3) grid, shared by the builder and :func:`so3_grid_spectrum`: cell volume,
    beta-face conductance, and per row the alpha-shift s0 + f of the Y-flow and its weight q."""
    if not isinstance(space, SO3):
        raise ReproInputError(f"the SO(3) grid needs the SO(3) space; got {type(space).__name__}")
    n = require_count("rows of the SO(3) grid", n, 2)
    require_choice("SO(3) grid variant", variant, ("sub-laplacian", "fixed-fibre", "meridian"))
    if n % 2:
        raise ReproInputError(f"the SO(3) grid needs an even number of beta-rows (an odd n puts a row on beta = pi/2, "
                              f"where the Y-flow has no alpha-shift and fibre-oscillating modes become nearly free); "
                              f"got n = {n}")
    if M is None:
        M = 1 if variant == "fixed-fibre" else n
    M = require_count("alpha nodes per gamma step (M)", M, 1)
    nb, ng = n, 2 * n
    na = ng * M
    db, dg, da = math.pi / nb, 2 * math.pi / ng, 2 * math.pi / na
    bf = np.linspace(0.0, math.pi, nb + 1)
    bc = 0.5 * (bf[1:] + bf[:-1])
    haar = space.volume / (8 * math.pi**2)  # normalized Haar: sin(beta) dalpha dbeta dgamma / (8 pi^2)
    cell = (np.cos(bf[:-1]) - np.cos(bf[1:])) * dg * da * haar
    face = np.sin(bf[1:-1]) * dg * da * haar / db
    shift = -np.cos(bc) * dg / da  # alpha-shift of the Y-flow endpoint, in alpha steps
    s0 = np.floor(shift).astype(np.int64)
    f = shift - s0
    q = cell / (np.sin(bc) ** 2 * dg**2)
    return {"n": n, "M": M, "nb": nb, "ng": ng, "na": na, "db": db, "dg": dg, "da": da, "bf": bf, "bc": bc,
            "cell": cell, "face": face, "s0": s0, "f": f, "q": q, "variant": variant}


def so3_grid(space: SO3, n: int, M: int | None = None, variant: str = "sub-laplacian") -> WeightedGraph:
    """The Euler-angle grid with n (even) beta-rows, 2n gamma-columns and 2nM alpha-nodes (default
    M = n; module docstring)."""
    lay = _so3_layout(space, n, M, variant)
    require_build_memory(f"so3_grid: n = {lay['n']} rows, M = {lay['M']}", 4.0 * float(lay["n"]) ** 3 * lay["M"],
                         "take fewer rows or a smaller M")
    nb, ng, na, dg, da, bc = lay["nb"], lay["ng"], lay["na"], lay["dg"], lay["da"], lay["bc"]
    ga = (np.arange(ng) + 0.5) * dg
    al = np.arange(na) * da
    Bi, Gj, Ak = np.meshgrid(bc, ga, al, indexing="ij")
    A = euler_matrices(Ak, Bi, Gj)  # node (i, j, k), row-major over (beta, gamma, alpha)
    N = A.shape[0]
    index = np.arange(N).reshape(nb, ng, na)
    w = np.repeat(lay["cell"], ng * na)
    right_invariant = SO3("right-invariant")
    flatA = flatten(A)

    rows, cols, vals = [], [], []
    # beta-edges: exact flow of the constant control (sin alpha, cos alpha) dbeta
    src = index[:-1].ravel()
    dst = index[1:].ravel()
    c = np.stack([np.sin(Ak[:-1]).ravel(), np.cos(Ak[:-1]).ravel()], axis=1) * lay["db"]
    err = _check_landing("SO(3) beta-edges", right_invariant.flow(flatA[src], c), flatA[dst])
    cond = np.repeat(lay["face"], ng * na)
    rows += [src, dst]
    cols += [dst, src]
    vals += [cond, cond]
    if variant != "meridian":
        # Y-edges: A -> R1(-cos(beta) dgamma) A R1(dgamma), carried to the two alpha nodes around it
        e1 = np.array([1.0, 0.0, 0.0])
        J, K = np.meshgrid(np.arange(ng), np.arange(na), indexing="ij")
        jn, kk = (J.ravel() + 1) % ng, K.ravel()
        yr, yc, yv = [], [], []
        for i in range(nb):
            src = index[i].ravel()
            end = rotate_left_right(A[src], -math.cos(bc[i]) * dg, dg, e1)
            # the endpoint is R1(alpha_k + shift da) R2(beta_i) R1(gamma_{j+1}), between two alpha nodes
            exact = euler_matrices(al[kk] - math.cos(bc[i]) * dg, np.full(src.size, bc[i]), ga[jn])
            err = max(err, _check_landing("SO(3) Y-edges", flatten(end), flatten(exact)))
            for off, wt in ((lay["s0"][i], 1.0 - lay["f"][i]), (lay["s0"][i] + 1, lay["f"][i])):
                if wt > 1e-14:
                    yr.append(src)
                    yc.append(index[i, jn, (kk + off) % na])
                    yv.append(np.full(src.size, lay["q"][i] * wt))
        # each node carries its forward endpoint; C = (Q + Q^T)/2 then holds the backward flows too,
        # since the grid is invariant under the alpha and gamma shifts
        rows += yr + yc
        cols += yc + yr
        vals += yv + yv
    C = _symmetric(N, rows, cols, vals)
    # node positions as rotation vectors (so3.as_matrices reads them back); see repro.spaces.so3
    pts = log_rotation(A if space.convention == "right-invariant" else np.transpose(A, (0, 2, 1)))
    return WeightedGraph(w, pts, C, name=f"so3-{variant}-n{n}-M{lay['M']}",
                         meta={"h": lay["db"], "rows": nb, "columns": ng, "fibre": na, "M": lay["M"],
                               "variant": variant, "kind": "so3", "convention": space.convention,
                               "landing_error": err})


def so3_grid_spectrum(space: SO3, n: int, k: int, M: int | None = None, variant: str = "sub-laplacian") -> np.ndarray:
    """The k smallest eigenvalues of A_1^1 on :func:`so3_grid` (same parameters), exactly, by block
    diagonalization: the grid is invariant under the gamma- and alpha-shifts, so each discrete
    Fourier pair (q, p) leaves an n x n symmetric tridiagonal block in beta,
        diag_i = [face_{i-1} + face_i + 2 q_i ((1-f_i)(1 - cos(t_q + s0_i t_p)) + f_i (1 - cos(t_q + (s0_i+1) t_p)))] / w_i,
        off_i = -face_i / sqrt(w_i w_{i+1}),  t_q = 2 pi q / n_gamma,  t_p = 2 pi p / n_alpha.
    Cost O(n^5 M) instead of a sparse factorization; the theorem checks compare it with
    repro.grid.spectrum.low_spectrum on the assembled graph."""
    if not isinstance(space, SO3):
        raise ReproInputError(f"the SO(3) grid needs the SO(3) space; got {type(space).__name__}")
    n = require_count("rows of the SO(3) grid", n, 2)
    M = require_count("alpha nodes per gamma step (M)", M if M is not None else (1 if variant == "fixed-fibre" else n), 1)
    k = require_count("number of eigenvalues", k, 1)
    blocks = 4.0 * n * n * M  # (gamma, alpha) Fourier pairs, one n x n block each
    if k > blocks * n:
        raise ReproInputError(f"number of eigenvalues k = {k} is above the {blocks * n:.0f} nodes of the SO(3) grid "
                              f"(n = {n}, M = {M}); ask for k <= {blocks * n:.0f}")
    require_memory(f"so3_grid_spectrum: n = {n} rows, M = {M} ({blocks:.3g} blocks of {n} x {n})",
                   3.0 * 8.0 * blocks * n * n, "take fewer rows or a smaller M")
    require_steps(f"so3_grid_spectrum: n = {n} rows, M = {M} ({blocks:.3g} blocks of {n} x {n})", blocks * float(n) ** 3,
                  "take fewer rows or a smaller M", unit="operations (block size^3 per block)")
    lay = _so3_layout(space, n, M, variant)
    nb, ng, na = lay["nb"], lay["ng"], lay["na"]
    w, face = lay["cell"], lay["face"]
    tq = 2 * np.pi * np.arange(ng) / ng
    tp = 2 * np.pi * np.arange(na) / na
    TQ, TP = np.meshgrid(tq, tp, indexing="ij")
    TQ, TP = TQ.ravel(), TP.ravel()
    fb = np.zeros(nb)
    fb[:-1] += face
    fb[1:] += face
    diag = np.broadcast_to(fb, (TQ.size, nb)).copy()
    if variant != "meridian":
        s0, f, q = lay["s0"], lay["f"], lay["q"]
        ph0 = TQ[:, None] + s0[None, :] * TP[:, None]
        ph1 = TQ[:, None] + (s0[None, :] + 1) * TP[:, None]
        diag += 2 * q[None, :] * ((1 - f[None, :]) * (1 - np.cos(ph0)) + f[None, :] * (1 - np.cos(ph1)))
    T = np.zeros((TQ.size, nb, nb))
    ii = np.arange(nb)
    T[:, ii, ii] = diag / w[None, :]
    off = -face / np.sqrt(w[:-1] * w[1:])
    T[:, ii[:-1], ii[1:]] = off
    T[:, ii[1:], ii[:-1]] = off
    vals = np.linalg.eigvalsh(T).ravel()
    return np.sort(np.maximum(vals, 0.0))[:k]


def rotate_left_right(A: np.ndarray, t_left: float, t_right: float, axis: np.ndarray) -> np.ndarray:
    """R(t_left) A R(t_right) for rotations R about ``axis`` (A (n, 3, 3))."""
    L = rotation((t_left * axis)[None, :])[0]
    R = rotation((t_right * axis)[None, :])[0]
    return L @ A @ R


def refinements(space_name: str, levels: int, base: int | None = None) -> list[int]:
    """Resolutions n of successive refinements: doubling on S^2, +1 row on SO(3) (nodes 4 n^4)."""
    levels = require_count("refinement levels", levels, 1)
    require_choice("manifold", space_name, ("sphere", "so3"))
    if space_name == "sphere":
        b = base or 8
        return [b * 2**k for k in range(levels)]
    b = base or 4
    return [b + k for k in range(levels)]


__all__ = ["sphere_grid", "so3_grid", "so3_grid_spectrum", "refinements", "rotate_left_right"]
