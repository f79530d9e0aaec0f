"""Errata and examined places of the S^2 and SO(3) examples (Section V), with executable evidence."""

from __future__ import annotations

import re

import numpy as np

from ..spaces.so3 import (PAPER_TARGET_C, SO3, as_matrices, flatten, haar_rule, marginal_density, paper_target,
                          paper_target_marginal, push_forward)
from ..spaces.sphere import Sphere, rotation
from ..targets import cap_area, sphere_caps
from . import erratum, quotation


def _rng(tag: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([2024, 4, tag]))


@erratum("so3-bracket-sign", location="l.962-969, SO(3) example",
         title="Sign of [X1, X2] on SO(3) depends on the side of multiplication",
         claim="(X_i f)(x) = d/dt f(e^{t B_i} x) defines left-invariant fields with [X1, X2] = -X3.",
         finding="With the operator bracket XY - YX, the displayed fields X_i(x) = B_i x give [X1, X2] = +X3; "
                 "[X1, X2] = -X3 holds for X_i(x) = x B_i, i.e. f(x e^{t B_i}), the left-invariant fields. The "
                 "span claim holds under both. The package uses the displayed formula (convention "
                 "'right-invariant').")
def so3_bracket_sign() -> dict:
    right_inv, left_inv = SO3("right-invariant"), SO3("left-invariant")
    return {"[X1,X2] under f(e^{tB}x)": f"{right_inv.bracket_sign():+d} X3",
            "[X1,X2] under f(x e^{tB})": f"{left_inv.bracket_sign():+d} X3",
            "[X1,X2] symbolic (right-invariant), first entries": str(list(right_inv.symbolic_bracket()[:3])),
            "rank span{X1,X2,[X1,X2]} at 50 random points (min)": int(right_inv.bracket_rank(
                right_inv.sample_uniform(_rng(1), 50)).min())}


@erratum("so3-left-invariant", location="l.962, SO(3) example", title="The fields of f(e^{tB}x) are right-invariant",
         claim="Each B_i defines a left-invariant vector field X_i given by f(e^{t B_i} x).",
         finding="X_i(x) = B_i x satisfies X_i(x g) = X_i(x) g (right-invariant) and not X_i(g x) = g X_i(x); the "
                 "left-invariant fields are x B_i. Both are divergence-free for Haar measure, so nothing else changes.")
def so3_left_invariant() -> dict:
    right_inv, left_inv = SO3("right-invariant"), SO3("left-invariant")
    return {"f(e^{tB}x): right-translation defect": right_inv.invariance_defect("right"),
            "f(e^{tB}x): left-translation defect": right_inv.invariance_defect("left"),
            "f(x e^{tB}): left-translation defect": left_inv.invariance_defect("left"),
            "skew-adjointness defect (Haar quadrature), f(e^{tB}x) / f(x e^{tB})": (
                right_inv.skew_adjointness_defect(_rng(2)), left_inv.skew_adjointness_defect(_rng(3)))}


@erratum("s2-bracket", location="l.1142-1144, S^2 example", title="[X~1, X~2] = X~3 on S^2",
         claim="[X~1, X~2](x) = X~3(x) for all x in S^2.",
         finding="Correct for X~_i(x) = B_i x and the bracket XY - YX; each X~_i is divergence-free for the area.",
         status="fine")
def s2_bracket() -> dict:
    s = Sphere()
    return {"[X~1, X~2]": str(list(s.symbolic_bracket())), "X~3": str(list(s.bracket_field())),
            "area divergences": [str(d) for d in s.divergences()],
            "skew-adjointness defect (quadrature)": s.skew_adjointness_defect(_rng(4))}


@erratum("s2-underactuated", location="l.1144, S^2 example", title="'Underactuated because span{...} = TS^2'",
         claim="The system is underactuated because span{X~1, X~2, [X~1, X~2]} = T_x S^2.",
         finding="The bracket condition is controllability (Chow), not underactuation. X~1, X~2 alone span T_x S^2 "
                 "except on the great circle x1 = 0, where their rank drops to 1 (X~1 = e3 x x and X~2 = e2 x x are "
                 "parallel iff x . e1 = 0): the system is fully actuated on an open dense set and degenerate on a "
                 "circle (Grushin type), so asmp1(3) fails but asmp1(2) holds.")
def s2_underactuated() -> dict:
    s = Sphere()
    pts = s.sample_uniform(_rng(5), 2000)
    t = np.linspace(0, 2 * np.pi, 25, endpoint=False)
    circle = np.stack([np.zeros_like(t), np.cos(t), np.sin(t)], axis=1)
    return {"fraction of 2000 uniform points with rank{X~1,X~2} = 2": float(np.mean(s.bracket_rank(pts, depth=0) == 2)),
            "rank{X~1,X~2} on x1 = 0 (25 points)": sorted(set(int(r) for r in s.bracket_rank(circle, depth=0))),
            "rank with the bracket on x1 = 0": sorted(set(int(r) for r in s.bracket_rank(circle))),
            "max | |X~1 x X~2| - |x1| | over the sample": float(np.abs(
                np.linalg.norm(np.cross(*s.fields(pts)), axis=1) - np.abs(pts[:, 0])).max())}


@erratum("s2-target-empty", location="l.1157, S^2 example target", title="The S^2 target read literally is empty",
         claim="y^d(x) = c if x_i^2 >= 0.75 for i in {1, 2, 3}, 0 otherwise.",
         finding="For all i the condition needs |x|^2 >= {need:g} > 1 (min_i x_i^2 is at most {maxmin:.4g} on "
                 "S^2): no point of S^2 meets it ({literal} of {n:,} uniform points do), and no c normalizes y^d. Read "
                 "as 'for some i' it is six disjoint caps of angular radius {deg:g} degrees around +-e_i (|x_i| >= "
                 "sqrt(3)/2), covering {pct:.1f}% of the sphere; c = 1/(6 * 2 pi (1 - sqrt3/2)) = {c:.3f} for the "
                 "area and {cn:.3f} for the normalized area.",
         values={"need": "3 x 0.75 (the literal condition summed over i)",
                 "maxmin": "max over S^2 of min_i x_i^2 (numerical maximization)",
                 "literal": "uniform points meeting 'for all i'", "n": "uniform points",
                 "deg": "cap angular radius (deg), arccos(sqrt(0.75))",
                 "pct": lambda ev: 100 * ev["fraction from the cap areas"], "c": "c for area",
                 "cn": "c for normalized area"})
def s2_target_empty() -> dict:
    pts = Sphere().sample_uniform(_rng(6), 200_000)
    literal = np.all(pts**2 >= 0.75, axis=1)
    some = np.any(pts**2 >= 0.75, axis=1)
    caps = sphere_caps()
    total = 6 * cap_area(np.pi / 6)
    C = np.asarray(caps.centers)
    ang = np.degrees(np.arccos(np.clip(np.abs(C @ C.T)[~np.eye(6, dtype=bool) & (np.abs(C @ C.T) < 0.5)], -1, 1)))
    from scipy.optimize import minimize

    def neg_min(v):
        x = v / np.linalg.norm(v)
        return -float(np.min(x**2))

    best = max(-minimize(neg_min, x0, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14}).fun
               for x0 in _rng(11).standard_normal((8, 3)))
    return {"3 x 0.75 (the literal condition summed over i)": 3 * 0.75,
            "max over S^2 of min_i x_i^2 (numerical maximization)": float(max(best, -neg_min(pts[np.argmax(
                np.min(pts**2, axis=1))]))),
            "cap angular radius (deg), arccos(sqrt(0.75))": float(np.degrees(np.arccos(np.sqrt(0.75)))),
            "uniform points": len(pts), "uniform points meeting 'for all i'": int(literal.sum()),
            "fraction meeting 'for some i' (Monte Carlo)": float(some.mean()),
            "fraction from the cap areas": total / (4 * np.pi),
            "cap area (each)": cap_area(np.pi / 6), "six caps": total,
            "min angle between distinct cap centres (deg), needs > 60": float(ang.min()),
            "c for area": 1 / total, "c for normalized area": 4 * np.pi / total,
            "targets.sphere_caps().c (area)": caps.c,
            "caps indicator agrees with 'for some i' on the sample": bool(np.all(caps.indicator(pts).astype(bool) == some))}


_E3_TEXT = r"$\mathbf{e}_1= [1~~0~~0]^T$, $\mathbf{e}_2= [0~~1~~0]^T$, and $\mathbf{e}_3= [0~~1~~0]^T$ (l.977)"


@erratum("so3-e3-typo", location="l.977, SO(3) example", title="e_3 = [0 1 0]^T",
         claim="e_1 = [1 0 0]^T, e_2 = [0 1 0]^T, and e_3 = [0 1 0]^T.",
         finding="The displayed e_3 equals e_2; the caption of Fig. SO32 uses e_3 = [0 0 1]^T, the intended vector. "
                 "The plotted marginals differ: under A -> A e the density of A e is (1 + 3 (n . e)^2)/2 only for e a "
                 "coordinate vector e_j, with n_j = n . e.")
def so3_e3_typo() -> dict:
    n = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    printed = [int(c) for c in re.search(r"e\}_3= \[(\d)~~(\d)~~(\d)\]", _E3_TEXT).groups()]
    return {**quotation(_E3_TEXT), "e_3 as printed (parsed from the quotation)": printed,
            "e_3 as printed equals e_2": printed == [0, 1, 0], "e_3 in the caption of Fig. SO32": [0, 0, 1],
            "marginal at n = e2 under e=[0,1,0] / [0,0,1]": (float(paper_target_marginal(n[:1], 1)[0]),
                                                             float(paper_target_marginal(n[:1], 2)[0]))}


@erratum("so3-marginal-labels", location="l.978, SO(3) example", title="Labels y_d^1, y_d^2 of the plotted marginals",
         claim="The target densities y_d^1 and y_d^2 are shown in Figs. SO31 and SO32 (images of -e_2 and e_3).",
         finding="The figures show the push-forwards under A -> A(-e_2) and A -> A e_3, i.e. y^d_2(-n) = y^d_2(n) and "
                 "y^d_3(n) in the paper's own notation y^d_i; y^d_1 = (1 + 3 n_1^2)/2 is neither.")
def so3_marginal_labels() -> dict:
    pts = Sphere().sample_uniform(_rng(7), 6)
    y_m2 = marginal_density(paper_target, np.array([0.0, -1.0, 0.0]), pts)
    return {"|push-forward under -e2 - y_2| (quadrature)": float(np.abs(y_m2 - paper_target_marginal(pts, 1)).max()),
            "|push-forward under -e2 - y_1|": float(np.abs(y_m2 - paper_target_marginal(pts, 0)).max())}


@erratum("so3-constant-c", location="l.973, SO(3) example", title="The normalization constant c of the SO(3) target",
         claim="y^d(A) = c (A11^2 + A22^2 + A33^2) with c the normalization constant (value not given).",
         finding="E_Haar[A_ij^2] = 1/3, so the integral of A11^2 + A22^2 + A33^2 is 1 for normalized Haar measure: "
                 "c = 1; for the volume 8 pi^2 of the metric with B_1, B_2, B_3 orthonormal, c = 1/(8 pi^2).",
         status="fine")
def so3_constant_c() -> dict:
    pts, w = haar_rule(4)
    A = as_matrices(pts)
    return {"int (A11^2 + A22^2 + A33^2) dHaar (normalized, exact rule)": float(np.dot(w, paper_target(pts))),
            "E[A_ij^2] (all i, j)": np.round(np.einsum("n,nij->ij", w, A**2), 15).tolist(),
            "c (normalized Haar)": PAPER_TARGET_C["normalized"], "c (volume 8 pi^2)": PAPER_TARGET_C["unnormalized"]}


@erratum("so3-target-zeros", location="l.973, SO(3) example", title="The SO(3) target vanishes on a set",
         claim="y^d(A) = c (A11^2 + A22^2 + A33^2) is a target for the laws of Section III.",
         finding="A_ii = cos t + (1 - cos t) k_i^2 for the rotation by t about k, so y^d = 0 at t = {deg:g} deg "
                 "about (+-1, +-1, +-1)/sqrt3 (eight rotations; computed there: max |y^d| = {at:.1e}): y^d is not "
                 "bounded below by a positive constant, as thm:stablin and the laws u_i = X_i f / f, v_i = 1/f "
                 "require (a = 1/y^d is unbounded).",
         values={"deg": "rotation angle (deg) solving 1 + 2 cos t = 0", "at": "y^d at the 8 rotations"})
def so3_target_zeros() -> dict:
    axes = np.array([[a, b, c] for a in (1, -1) for b in (1, -1) for c in (1, -1)]) / np.sqrt(3)
    # along k = (+-1, +-1, +-1)/sqrt3, sum_i A_ii = 3 cos t + (1 - cos t) = 1 + 2 cos t vanishes at cos t = -1/2
    t = float(np.arccos(-0.5))
    R = rotation(axes * t)
    vals = paper_target(flatten(R))
    pts = SO3().sample_uniform(_rng(8), 100_000)
    return {"rotation angle (deg) solving 1 + 2 cos t = 0": float(np.degrees(t)),
            "y^d at the 8 rotations": float(np.abs(vals).max()),
            "min of y^d over 100000 Haar samples": float(paper_target(pts).min()),
            "max of y^d (attained at the identity)": float(paper_target(flatten(np.eye(3)))[0])}


@erratum("so3-marginals", location="l.977, SO(3) example", title="Sphere marginals of the SO(3) target",
         claim="y^d_i(x) = int_{O e_i = x} y^d(O) dO.",
         finding="y^d_j(n) = (1 + 3 n_j^2)/2 for normalized area (given A e_j = n, A_jj = n_j and the other columns "
                 "are uniform on the circle of n^perp, so E[A_ii^2] = (1 - n_i^2)/2). Confirmed by fibre quadrature "
                 "and by Monte Carlo (rejection sampling of y^d, Kolmogorov-Smirnov on n_j, alpha = 0.001 each).",
         literals={"alpha = 0.001": "the significance level chosen for the tests (a parameter)"},
         status="fine")
def so3_marginals() -> dict:
    from scipy.stats import kstest

    pts = Sphere().sample_uniform(_rng(9), 50)
    quad = max(float(np.abs(marginal_density(paper_target, np.eye(3)[j], pts) - paper_target_marginal(pts, j)).max())
               for j in range(3))
    rng = _rng(10)
    A = SO3().sample_uniform(rng, 60_000)
    keep = rng.random(len(A)) * 3.0 <= paper_target(A)  # y^d <= 3
    acc = A[keep]
    out = {"max |fibre quadrature - closed form| (3 columns, 50 points)": quad, "accepted samples": int(keep.sum())}
    for j, e in ((1, np.array([0.0, -1.0, 0.0])), (2, np.array([0.0, 0.0, 1.0]))):
        t = push_forward(acc, e) @ np.abs(e)  # n_j of A e (the sign of e does not change the law of n_j^2)
        p = kstest(t, lambda s: (s + s**3 + 2.0) / 4.0).pvalue
        p_uniform = kstest(t, lambda s: (s + 1.0) / 2.0).pvalue
        out[f"KS p-value of (A e).e_{j + 1} vs (1 + 3 t^2)/4, e = {e.tolist()}"] = float(p)
        out[f"KS p-value vs the uniform law (must be tiny), e = {e.tolist()}"] = float(p_uniform)
    return out
