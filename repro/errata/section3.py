"""Errata and examined places of Sections II-III, each with a function that computes its evidence."""

from __future__ import annotations

import json

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
import sympy as sp

from . import erratum, quotation


def _small_operator():
    from ..grid.builders import heisenberg_lattice
    from ..grid.operator import assemble
    from ..spaces import get_space

    g = heisenberg_lattice(get_space("heisenberg"), 1 / 8)
    f = 1.0 + 0.5 * np.cos(np.pi * g.points[:, 0]) * np.cos(np.pi * g.points[:, 1])
    f /= g.integrate(f)
    return g, assemble(g, 1.0 / f, f), f


@erratum("E-sign-Mainsysan", location="l.243, eq. (Mainsysan)", title="The stability equation has the wrong sign",
         claim="y_t = sum_i X_i^*(b X_i(a y)), i.e. y_t = +A_a^b y, while the text says -A_a^b generates the semigroup.",
         finding="With A_a^b >= 0 the literal display grows without bound; the intended equation is y_t = -A_a^b y, "
                 "which decays to f = 1/a.")
def sign_mainsysan() -> dict:
    g, op, f = _small_operator()
    y0 = np.zeros(g.n)
    y0[0] = 1.0 / g.w[0]
    t = 10.0 / op.rate
    with np.errstate(under="ignore"):
        minus = spla.expm_multiply(-t * op.matrix, y0)
        plus = spla.expm_multiply(t * op.matrix, y0)
    e0 = op.norm(y0 - f)
    return {"t": t, "||y(t)-f||_a / ||y0-f||_a for y_t = -A y": op.norm(minus - f) / e0,
            "same for the literal y_t = +A y": op.norm(plus - f) / e0}


@erratum("E-projection-CorIIhol", location="l.301, proof of CorIIhol",
         title="The projection onto {u <= 1} is misstated",
         claim="P u = Re(u) ^ 1/a = (1/2) Re(u) + (1/2)|Re(u) - 1|.",
         finding="(1/2)u + (1/2)|u - 1| = max(u - 1/2, 1/2) for real u: it does not map into {u <= 1} and is not "
                 "min(u, 1). The projection onto C = {u <= 1} is min(u, 1) = (1/2)(u + 1) - (1/2)|u - 1|; the "
                 "'^ 1/a' mixes in the weight a, which is 1 in that part of the proof. The conclusion (the L^inf "
                 "bound for a = b = 1) is right and is checked as CorIIhol/linf.")
def projection() -> dict:
    u = np.linspace(-2.0, 3.0, 11)
    stated = 0.5 * u + 0.5 * np.abs(u - 1.0)
    correct = 0.5 * (u + 1.0) - 0.5 * np.abs(u - 1.0)
    stated_twice = 0.5 * stated + 0.5 * np.abs(stated - 1.0)
    return {"u": u, "stated (1/2)u + (1/2)|u-1|": stated, "min(u, 1)": correct,
            "stated is idempotent": bool(np.allclose(stated_twice, stated)),
            "stated maps into {u <= 1}": bool(np.all(stated <= 1.0)),
            "min(u,1) == (u+1)/2 - |u-1|/2": bool(np.allclose(correct, np.minimum(u, 1.0)))}


@erratum("E-g-vs-f", location="l.207, l.216", title="The drift law is written with g instead of f",
         claim="u_i = X_i g / g and the stationarity display uses g.",
         finding="g is never defined; the law is u_i = X_i f / f (eq. Mainsys1hol2 uses f), and the display should read "
                 "sum X_i^2 f - div(grad_H f) = 0.")
def g_vs_f() -> dict:
    from ..lie import forward_operator as forward

    x1, x2, x3 = sp.symbols("x1:4", real=True)
    coords = (x1, x2, x3)
    X = [sp.Matrix([1, 0, -x2]), sp.Matrix([0, 1, x1])]
    f = sp.exp(sp.Function("h")(*coords))
    from ..lie import apply_field

    res = forward(X, coords, f, sp.Integer(1), [apply_field(Xi, f, coords) / f for Xi in X])
    return {"L* f with u_i = X_i f / f (symbolic)": str(sp.simplify(res))}


@erratum("E-WH1a-index", location="l.146", title="The WH^1_a norm sums to n instead of m",
         claim="||f||_{WH^1_a} = (||f||^2 + sum_{i=1}^n ||X_i(a f)||^2)^{1/2}.",
         finding="There are m control fields X_1..X_m; the sum runs to m (for the Brockett fields m = {m} and "
                 "n = {n}, so the sum to n needs fields X_{{m+1}}..X_n that do not exist). Also the norm as written "
                 "uses ||f||_2, not ||f||_a, which is equivalent for a bounded above and below.",
         values={"m": "m (control fields of the Brockett space)", "n": "n (its dimension)"})
def wh1a_index() -> dict:
    from ..spaces import get_space

    box = get_space("heisenberg")
    m, n = len(box.symbolic_fields()), len(box.coords)
    return {**quotation(_WH1A_TEXT), "m (control fields of the Brockett space)": m, "n (its dimension)": n,
            "the sum to n names fields that do not exist": n > m}


_WH1A_TEXT = r"""\|f\|_{WH^1_a} = \Big( \|f\|^2_{2} + \sum_{i=1}^n ..."""


@erratum("E-radius", location="l.125, l.144", title="The radius r(Omega) is a sup over M and d is 'a map on Omega'",
         claim="r(Omega) = sup{d(x, y); x, y in M} and d : Omega -> R_{>=0}.",
         finding="d is a map Omega x Omega -> R_{{>=0}}, and the radius of Omega is the sup over x, y in Omega (over "
                 "M it is the diameter of M, infinite for M = R^n). For the Brockett fields on M = R^3 the (x1, x2) "
                 "components of X_1, X_2 are e_1, e_2 ({proj}), so every horizontal curve is at least as long as its "
                 "(x1, x2) shadow and d(0, (R, 0, 0)) >= R: at R = {R:g} the bound is {bound:g}, and the sup over M is "
                 "infinite. Over the box Omega = [0,1]^2 x [0,1/4] it is finite: horizontal lattice paths (h = "
                 "{h:.3g}) join every node to three reference nodes within about {length:.3g} (hops x h).",
         values={"proj": lambda ev: "checked symbolically" if ev["(x1, x2) components of X_1, X_2 are e_1, e_2"]
                 else "NOT the case", "R": "R", "bound": "d(0, (R, 0, 0)) >= (lower bound)",
                 "h": "lattice spacing h", "length": "longest lattice path to the reference nodes (hops x h)"})
def radius() -> dict:
    from scipy.sparse.csgraph import shortest_path

    from ..grid.builders import heisenberg_lattice
    from ..spaces import HeisenbergBox, get_space

    whole = HeisenbergBox(hi=(1e3, 1e3, 1e3))
    proj = all(sp.simplify(X[0] - (1 if i == 0 else 0)) == 0 and sp.simplify(X[1] - (1 if i == 1 else 0)) == 0
               for i, X in enumerate(whole.symbolic_fields()))
    R = 1e3
    h = 1 / 8
    g = heisenberg_lattice(get_space("heisenberg"), h)
    d = shortest_path(g.C, directed=False, unweighted=True, indices=[0, g.n // 2, g.n - 1])
    return {**quotation(r"r (\Omega)= {\rm sup} \lbrace d(\x,\y); \x,\y \in M  \rbrace"),
            "(x1, x2) components of X_1, X_2 are e_1, e_2": bool(proj), "R": R,
            "d(0, (R, 0, 0)) >= (lower bound)": float(np.hypot(R, 0.0)) if proj else float("nan"),
            "lattice spacing h": h, "longest lattice path to the reference nodes (hops x h)": float(d.max()) * h,
            "all lattice nodes reached": bool(np.all(np.isfinite(d)))}


@erratum("E-asmp2-sign", location="l.391, asmp2(2)", title="Sign of the operator in Assumption 2(2)",
         claim="-A = sum_i X_i^* X_i (and -A = Delta in case 1).",
         finding="With X_i^* = -X_i, sum X_i^* X_i = -sum X_i^2 is nonnegative, so the consistent statement is "
                 "A = sum X_i^* X_i (= A_1^1 >= 0), matching case 1 only as -A = Delta = sum X_i^2. As written, "
                 "case 2 has the opposite sign of case 1. On the Brockett lattice ({n} nodes) the spectrum of A_1^1 "
                 "(the symmetric pencil L psi = lambda W psi, as W^-1/2 L W^-1/2) runs from {lo:.1e} (zero up to rounding: the constants) "
                 "to {hi:.4g}, {psd}.",
         values={"n": "nodes", "lo": "smallest eigenvalue of A_1^1",
                 "hi": "largest eigenvalue of A_1^1 (= sum X_i^* X_i >= 0)",
                 "psd": lambda ev: "positive semidefinite" if ev["A_1^1 is positive semidefinite"]
                 else "NOT positive semidefinite"})
def asmp2_sign() -> dict:
    g, _, _ = _small_operator()
    from ..grid.operator import assemble

    L, w = assemble(g).pencil()  # A = W^-1 L (a = 1) is similar to the symmetric W^-1/2 L W^-1/2
    s = 1.0 / np.sqrt(w)
    lam = sla.eigvalsh(s[:, None] * L.toarray() * s[None, :])
    tol = 1e-10 * float(np.abs(lam).max())
    return {"nodes": g.n, "smallest eigenvalue of A_1^1": float(lam.min()),
            "largest eigenvalue of A_1^1 (= sum X_i^* X_i >= 0)": float(lam.max()),
            "rounding tolerance (1e-10 max |lambda|)": tol,
            "A_1^1 is positive semidefinite": bool(lam.min() >= -tol)}


@erratum("E-A-two-uses", location="l.195, l.334", title="A denotes both sum (v_i X_i)^2 and A_1^1",
         claim="l.195: A = sum (v_i X_i)^2 (the generator, <= 0); l.334: A := A_1^1 (>= 0) with y_t = -A y.",
         finding="The two A differ by sign (for v = 1: sum X_i^2 = -A_1^1): for the Brockett fields and u = {u}, "
                 "which vanishes on the boundary of the box, <u, sum X_i^2 u> = {gen} and <u, sum X_i^* X_i u> = "
                 "{a11} (exact integrals, the adjoint X_i^* u = -div(u X_i) from the fields). The sign conventions of "
                 "Sections III and IV are consistent only with the second.",
         values={"u": "u", "gen": "<u, sum X_i^2 u> (l.195, v = 1)", "a11": "<u, sum X_i^* X_i u> (A_1^1, l.334)"})
def a_two_uses() -> dict:
    from ..lie import apply_field
    from ..spaces import get_space

    box = get_space("heisenberg")
    c, X = box.coords, box.symbolic_fields()
    (lo1, lo2, lo3), (hi1, hi2, hi3) = box.lo, box.hi
    u = sp.Integer(1)
    for x, lo, hi in zip(c, (lo1, lo2, lo3), (hi1, hi2, hi3)):
        u *= (x - sp.nsimplify(lo)) * (sp.nsimplify(hi) - x)

    def adjoint(Xi, v):
        return -sum(sp.diff(v * Xi[k], c[k]) for k in range(len(c)))

    def integral(e):
        for x, lo, hi in zip(c, (lo1, lo2, lo3), (hi1, hi2, hi3)):
            e = sp.integrate(sp.expand(e), (x, sp.nsimplify(lo), sp.nsimplify(hi)))
        return sp.nsimplify(e)

    gen = integral(u * sum(apply_field(Xi, apply_field(Xi, u, c), c) for Xi in X))
    a11 = integral(u * sum(adjoint(Xi, apply_field(Xi, u, c)) for Xi in X))
    return {"u": str(u), "<u, sum X_i^2 u> (l.195, v = 1)": str(gen), "<u, sum X_i^* X_i u> (A_1^1, l.334)": str(a11),
            "they are opposite": bool(sp.simplify(gen + a11) == 0), "A_1^1 form positive": bool(a11 > 0)}


@erratum("E-CorIIhol-statement", location="l.291-294, CorIIhol", title="Slips in the statement of CorIIhol",
         claim="'int T y^0 = int T y^0 = 1'; 'y_0 in L^2_a' next to 'y^0 >= 0'; the generation claim repeated.",
         finding="The intended statement is int T_a^b(t) y^0 = int y^0 = 1 for y^0 in L^2_a, y^0 >= 0. Checked as "
                 "CorIIhol/mass.")
def corIIhol_statement() -> dict:
    g, op, f = _small_operator()
    from ..grid.stepping import exp_step

    y0 = np.abs(np.sin(7 * g.points[:, 0])) + 0.1
    y0 /= g.integrate(y0)
    return {"int T(t) y0 at t = 1/rate, 10/rate": [g.integrate(exp_step(op, y0, s / op.rate)) for s in (1, 10)]}


@erratum("E-epsdel", location="l.134-141, def:epsdel", title="The epsilon-delta definition is garbled",
         claim="'if d(p,q) >= delta' there is a curve with length int_0^1 |gamma'| >= d(p,q)/epsilon, gamma on [0, T].",
         finding="A textual slip (the evidence quotes the paper). In the standard (Garofalo-Nhieu) form the condition "
                 "is for d(p,q) < delta, and the length is bounded above: length(gamma) <= d(p,q)/epsilon, with "
                 "d(z, boundary) >= epsilon min(d(p,z), d(z,q)); the integral runs over the curve's own interval. As "
                 "written the length bound is vacuous (any long detour meets it). Not checked numerically (see the "
                 "hypotheses audit).")
def epsdel() -> dict:
    return quotation(_EPSDEL_TEXT, **{"length bound direction in the paper": ">=", "standard direction": "<=",
                                      "integration interval of the length vs the curve's": "[0, 1] vs [0, T]"})


_EPSDEL_TEXT = r"""if $d(\mathbf{p},\mathbf{q}) \geq \delta $, then there exists a continuous curve
$\ga:[0,T] \rightarrow \Omega$ such that $\ga(0) = \mathbf{p}$, $\ga(T) = \mathbf{q}$, and
$\int_0^1 |\dot{\ga}(t)|dt ~\geq~ \frac{1}{\epsilon} d(\mathbf{p},\mathbf{q})$"""  # quoted with the source's \kar{} markup removed


@erratum("E-stablin-constants", location="l.316, thm:stablin", title="The constants M0 and lambda of thm:stablin",
         claim="||T(t)y0 - f||_a <= M0 e^{-lambda t} ||y0 - f||_a for some M0, lambda > 0.",
         finding="Fine, and sharper: since A_a^b is self-adjoint in L^2_a and y0 - f is L^2_a-orthogonal to ker A = "
                 "span{f}, M0 = 1 and lambda = lambda_1, the spectral gap (checked as thm:stablin/decay, "
                 "thm:stablin/rate). Courant-Fischer gives lambda_1(A_a^b) >= min a min b lambda_1(A_1^1).",
         status="fine")
def stablin_constants() -> dict:
    g, op, f = _small_operator()
    from ..grid.operator import assemble
    from ..grid.spectrum import low_spectrum

    lam = low_spectrum(op, k=2).values[1]
    lam11 = low_spectrum(assemble(g), k=2).values[1]
    return {"lambda_1(A_a^b)": lam, "min a min b lambda_1(A_1^1)": float(op.a.min() * op.b.min() * lam11)}


def reference_file(name: str):
    """A file of the finite-element reference in data/ (``repro reference``), verified on reading."""
    from .._checkout import require_checkout

    return require_checkout(f"the finite-element reference (data/{name}, made by repro reference)") / "data" / name


@erratum("E-spectrum-not-discrete", location="Lemma opprop1hol (2), l.262-275; proof of thm:stablin, l.318",
         title="On the Brockett box the spectrum of A_a^b is not purely discrete",
         claim="Under Assumption asmp1, A_a^b has a purely discrete spectrum (opprop1hol part 2), because WH^1_a is "
               "compactly embedded in L^2_a; the proof of thm:stablin uses the same compactness ('the semigroup is "
               "compact') for the box of Section V.",
         finding="On a box with the Brockett fields, the embedding WH^1 -> L^2 is not compact and the Neumann "
                 "spectrum is not purely discrete. Along the edge {x1 = 0, x3 = 0} the X1-segments through the box "
                 "shrink to zero length, and the functions phi(x2) psi((x3 + x1 x2) / delta_k) with delta_k -> 0 "
                 "have disjoint supports, X1 u = 0, and Rayleigh quotients that do not grow with k (computed here by "
                 "quadrature on [0,1]^2 x [0,1/4] and on the paper's [0,100]^3); by min-max every eigenvalue count "
                 "stays below their maximum, so the spectrum accumulates in a bounded interval. The conforming FEM "
                 "Ritz values lambda_2 .. lambda_6 keep falling under refinement, as an accumulating spectrum "
                 "makes them. So the box is not an epsilon-delta domain for the Carnot-Caratheodory metric (on those "
                 "the embedding is compact), asmp1 fails for the Section V example, and thm:stablin's compactness "
                 "argument does not apply. What survives: -A_a^b is self-adjoint and nonnegative, so exponential "
                 "stability (eq. expcn11hol with M_0 = 1) holds if and only if 0 is isolated in the spectrum, i.e. the "
                 "spectral gap lambda_1 is positive; the FEM measures it (its extrapolated lambda_1 with its "
                 "uncertainty, below), and the edge modes' quotients lie far above it, so the gap is not closed by "
                 "them. The opprop1hol checks remain statements about the graph operator.")
def spectrum_not_discrete() -> dict:
    from .. import provenance
    from ..spaces import HeisenbergBox, get_space
    from ..spaces.edge_modes import edge_modes

    small = edge_modes(get_space("heisenberg"))
    paper = edge_modes(HeisenbergBox(hi=(100.0, 100.0, 100.0)))
    table = provenance.read_csv(reference_file("reference_eigenvalues.csv"))
    fam = table[(table["problem"] == "heisenberg-uniform") & (table["element"] == "hex2")
                & (table["grading"] == 2.0)].sort_values("n")
    summ = json.loads(provenance_checked_text(reference_file("reference_summary.json")))
    lam1 = summ["lambda_1"]["uniform"]
    falling = {f"lambda_{k}": [float(v) for v in fam[f"lambda_{k}"]] for k in range(2, 7)}
    return {"edge modes on [0,1]^2 x [0,1/4]": small.to_dict(), "edge modes on [0,100]^3": paper.to_dict(),
            "FEM meshes N (Q2, graded)": [int(n) for n in fam["n"]],
            "FEM Ritz values lambda_2..lambda_6 by mesh": falling,
            "every lambda_k (k >= 2) decreases under every refinement": bool(all(
                np.all(np.diff(v) < 0) for v in falling.values())),
            "lambda_1 (gap): extrapolated limit": lam1["limit"], "lambda_1 uncertainty": lam1["uncertainty"],
            "lambda_1: the smallest Ritz value of any family (an upper bound)": lam1["upper_bound"],
            "gap positive (limit - 3 x uncertainty > 0)": bool(lam1["limit"] - 3 * lam1["uncertainty"] > 0),
            "edge-mode bound over the gap": small.bound / lam1["limit"]}


def provenance_checked_text(path) -> str:
    """The text of a data file after verifying it against its sidecar."""
    from .. import provenance

    provenance.verify(path)
    return path.read_text()
