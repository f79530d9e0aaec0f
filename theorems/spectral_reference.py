"""The exact spectrum of the sub-Laplacian on S^2 and SO(3), and the grids' convergence to it.

With a = b = 1, -(X1^2 + X2^2) = J^2 - J_x^2 (J_x the angular momentum about e1, the axis of
B3 = [X1, X2] up to sign), so its eigenvalues are l(l+1) - m^2, l >= 0, |m| <= l: once per (l, m)
on S^2 and 2l+1 times on SO(3) (Peter-Weyl); the gap is 1.  See docs/architecture.md, "Grids".

* ``spec:sub-laplacian/reference``: the formula checked independently of it and of the grids, by
  a Galerkin computation on the polynomials of degree <= L restricted to the manifold (an
  invariant space: the fields are linear), with the actual fields of the space and an exact
  quadrature of the area / Haar measure.
* ``consistency/<space>-eigen-order`` and ``-eigen-error``: the lowest K nonzero eigenvalues of the
  grid operator A_1^1 (multiplicities included) against the formula over >= 3 refinements: the
  fitted order in h (the angular spacing) within a band, and the finest-level error under a cap.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from repro.grid.manifold_builders import so3_grid, so3_grid_spectrum, sphere_grid
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.numerics import loglog_slope
from repro.spaces.so3 import haar_rule
from repro.spaces.sphere import Sphere, gauss_sphere_rule

from .cases import Case
from .registry import Outcome, register

REF_TITLE = "Exact spectrum of -(X1^2 + X2^2) on S^2 and SO(3): l(l+1) - m^2 (x1 on S^2, x(2l+1) on SO(3))"


def _monomials(x: np.ndarray, degree: int):
    """Values (n, p) and gradients (n, p, d) of all monomials of total degree <= degree."""
    d = x.shape[1]
    exps = np.array([e for e in np.ndindex(*(degree + 1,) * d) if sum(e) <= degree])
    vals = np.prod(x[:, None, :] ** exps[None, :, :], axis=2)
    grads = np.zeros(vals.shape + (d,))
    for k in range(d):
        ek = exps.copy()
        ek[:, k] = np.maximum(ek[:, k] - 1, 0)
        grads[:, :, k] = exps[:, k] * np.prod(x[:, None, :] ** ek[None, :, :], axis=2)
    return vals, grads


def galerkin_spectrum(space, degree: int, fields: np.ndarray | None = None) -> np.ndarray:
    """Eigenvalues of sum_i <X_i f, X_i g> against <f, g> on the polynomials of degree <= ``degree``
    restricted to the manifold (exact quadrature; null directions of the Gram matrix removed)."""
    if isinstance(space, Sphere):
        pts, w = gauss_sphere_rule(degree + 2)
    else:
        pts, w = haar_rule(degree + 2)
    vals, grads = _monomials(pts, degree)
    F = space.fields(pts) if fields is None else fields(pts)
    G = vals.T @ (w[:, None] * vals)
    s, U = np.linalg.eigh(G)
    keep = s > 1e-10 * s.max()
    T = U[:, keep] / np.sqrt(s[keep])  # orthonormal basis of the restricted polynomials
    K = np.zeros((vals.shape[1],) * 2)
    for Fi in F:
        Xf = np.einsum("npd,nd->np", grads, Fi)
        K += Xf.T @ (w[:, None] * Xf)
    return np.sort(np.linalg.eigvalsh(T.T @ K @ T))


def _reference(space, degree: int) -> np.ndarray:
    """l(l+1) - m^2 for l <= degree with the space's multiplicity (all of them)."""
    mult = (lambda l: 1) if isinstance(space, Sphere) else (lambda l: 2 * l + 1)
    return np.sort([l * (l + 1) - m * m for l in range(degree + 1) for m in range(-l, l + 1) for _ in range(mult(l))])


@register("spec:sub-laplacian", "reference", title=REF_TITLE, hypotheses=("a = b = 1",), assumptions=("asmp2",),
          spaces=("sphere", "so3"), sense="<=",
          statement="On the polynomials of degree <= L (L = 4 on S^2, 2 on SO(3)), an invariant space, the "
                    "Galerkin eigenvalues of -(X1^2 + X2^2) built from the space's own fields and an exact "
                    "quadrature are exactly {l(l+1) - m^2 : l <= L} with multiplicity 1 (S^2) or 2l+1 (SO(3)).",
          quantity="max |lambda_Galerkin - (l(l+1) - m^2)| (also requires equal counts)",
          control="all three fields X1, X2, X3 (the Laplace-Beltrami operator, spectrum l(l+1))")
def reference(case: Case, control: bool) -> Outcome:
    space = case.space
    degree = 4 if isinstance(space, Sphere) else 2
    lam = galerkin_spectrum(space, degree, space.all_fields if control else None)
    ref = _reference(space, degree)
    if lam.size != ref.size:
        return Outcome(float("inf"), 1e-9, {"count": int(lam.size), "expected_count": int(ref.size)})
    return Outcome(float(np.abs(lam - ref).max()), 1e-9,
                   {"degree": degree, "count": int(lam.size), "lowest": np.round(lam[:12], 12)})


# --- observed order of the grids ------------------------------------------------------------------

#: K nonzero eigenvalues compared (ends at a cluster boundary): S^2 1,1,2,2,2,3,3,4,4,5,5,5,5;
#: SO(3) 1 (x6), 2 (x13)
LOWEST = {"sphere": 13, "so3": 19}
#: the expected order in h is 2 (second-order truncation; on SO(3) the fibre spreading is at most
#: ~ 1/(2M) ~ h^2 with M = n); the band allows the pre-asymptotic drift of the fit
ORDER_BAND = (1.6, 2.6)
#: finest-level caps on max_k |lam_k,h - lam_k| / lam_k
ERROR_CAP = {"sphere": 0.01, "so3": 0.01}


#: refinement levels n: S^2 rows (nodes 2 n^2); SO(3) beta-rows (nodes 4 n^4, solved by blocks)
LEVELS = {"sphere": (8, 16, 32, 64), "so3": (4, 6, 8, 12, 16)}
#: SO(3) levels on which the block spectrum is compared with low_spectrum of the assembled graph
CROSS_CHECK = (4, 6)


def _grid_eigenvalues(space_name: str, space, n: int, variant: str, K: int) -> tuple[np.ndarray, int, float, dict]:
    """Lowest K+1 eigenvalues of A_1^1 on the grid of level n, its node count, h, and cross-check data."""
    extra = {}
    if space_name == "sphere":
        g = sphere_grid(space, n, variant=variant)
        # ask for more pairs than needed: shift-invert Lanczos can drop copies in a degenerate cluster
        return low_spectrum(assemble(g), k=min(K + 12, g.n - 1)).values[:K + 1], g.n, g.meta["h"], extra
    lam = so3_grid_spectrum(space, n, K + 1, variant=variant)
    nodes, h = 4 * n**3 * (1 if variant == "fixed-fibre" else n), np.pi / n
    if n in CROSS_CHECK:
        g = so3_grid(space, n, variant=variant)
        direct = low_spectrum(assemble(g), k=min(K + 12, g.n - 1)).values[:K + 1]
        extra["block_vs_graph"] = float(np.abs(direct - lam).max())
        nodes = g.n
    return lam, nodes, h, extra


@lru_cache(maxsize=None)
def eigen_errors(space_name: str, control: bool) -> dict:
    """Relative errors of the lowest K nonzero eigenvalues at each refinement level."""
    from .cases import get_case

    case = get_case(space_name)
    K = LOWEST[space_name]
    exact = case.exact_eigenvalues(K + 1)[1:]
    variant = {"sphere": "laplacian", "so3": "fixed-fibre"}[space_name] if control else "sub-laplacian"
    hs, errs, nodes, worst, cross = [], [], [], [], []
    for n in LEVELS[space_name]:
        lam, nn, h, extra = _grid_eigenvalues(space_name, case.space, n, variant, K)
        rel = np.abs(lam[1:] - exact) / exact
        hs.append(h)
        errs.append(float(rel.max()))
        worst.append(int(rel.argmax()))
        nodes.append(nn)
        if "block_vs_graph" in extra:
            cross.append(extra["block_vs_graph"])
    slope = loglog_slope(hs, errs)
    pair = [float(np.log(errs[i] / errs[i + 1]) / np.log(hs[i] / hs[i + 1])) for i in range(len(hs) - 1)]
    rec = {"levels": list(LEVELS[space_name]), "nodes": nodes, "h": hs, "max_rel_error": errs, "order_fit": slope,
           "order_pairwise": pair, "worst_index": worst, "K": K, "variant": variant}
    if cross:
        rec["block_vs_graph_max_diff"] = max(cross)
        if max(cross) > 1e-9:  # the block solver must reproduce the assembled graph's spectrum
            rec["order_fit"], rec["max_rel_error"][-1] = float("nan"), float("inf")
    return rec


def _order(space_name: str):
    def run(case: Case, control: bool) -> Outcome:
        rec = eigen_errors(space_name, control)
        return Outcome(rec["order_fit"], ORDER_BAND, rec)

    return run


def _error(space_name: str):
    def run(case: Case, control: bool) -> Outcome:
        rec = eigen_errors(space_name, control)
        return Outcome(rec["max_rel_error"][-1], ERROR_CAP[space_name], rec)

    return run


_CONTROLS = {"sphere": "latitude conductance cos^2(theta) replaced by 1 (D ignores the rank drop: Laplace-Beltrami)",
             "so3": "fibre not refined (M = 1): the interpolation spreading stays O(1) (a wrong limit operator)"}
_GRIDS = {"sphere": "polar grid about e1 (n = 8, 16, 32, 64 rows)",
          "so3": "Euler-angle grid (n = 4, 6, 8, 12, 16 beta-rows, fibre M = n; up to 262,144 nodes, "
                 "spectrum by exact block diagonalization, cross-checked on the assembled graph for n = 4, 6)"}

for _name in ("sphere", "so3"):
    register("consistency", f"{_name}-eigen-order", title=f"Grid A_1^1 on {_name}: observed order of the low spectrum",
             hypotheses=("a = b = 1",), assumptions=("asmp2",), spaces=(_name,), sense="in",
             statement=f"The lowest {LOWEST[_name]} nonzero eigenvalues (with multiplicity) of the {_GRIDS[_name]} "
                       "converge to l(l+1) - m^2; the order fitted to max relative error ~ h^p lies in the band.",
             quantity="fitted order p of max_k |lam_k,h - lam_k| / lam_k ~ h^p", control=_CONTROLS[_name])(_order(_name))
    register("consistency", f"{_name}-eigen-error", title=f"Grid A_1^1 on {_name}: finest-level eigenvalue error",
             hypotheses=("a = b = 1",), assumptions=("asmp2",), spaces=(_name,), sense="<=",
             statement=f"At the finest level the lowest {LOWEST[_name]} nonzero eigenvalues are within the cap "
                       "(relative) of l(l+1) - m^2.",
             quantity="max_k |lam_k,h - lam_k| / lam_k at the finest level", control=_CONTROLS[_name])(_error(_name))
