"""Theorem thm:stablin: 0 is a simple eigenvalue of -A_a^b with eigenvector f = 1/a, and
||T(t) y0 - f||_a <= M0 e^{-lam t} ||y0 - f||_a for densities y0 of unit mass.

On a graph A_a^b is self-adjoint in L^2_a and y0 - f is L^2_a-orthogonal to its kernel, so the
bound holds with M0 = 1 and lam = lambda_1 (the spectral gap).  Courant-Fischer gives the
quantitative gap lambda_1(A_a^b) >= min(a) min(b) lambda_1(A_1^1): bounded coefficients keep the
gap open, and a target with a vanishing floor closes it."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.feedback import LAWS, pair
from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.grid.stepping import exp_step
from repro.numerics import loglog_slope

from .cases import Case
from .registry import Outcome, register
from .strategies import CoefficientSpec, DensitySpec, coefficients, densities, explore

LABEL = "thm:stablin"
TITLE = "Exponential stability: 0 is a simple eigenvalue with eigenvector f = 1/a; exponential decay to f"
H = ("a, b bounded above and below by positive constants", "bracket generating fields", "y0 >= 0, integral 1", "asmp1")
#: the coefficient class of the drawn inputs: a, b in [CLASS_LO, 5]
CLASS_LO = 0.2


def two_ball_target(case: Case, floor: float) -> np.ndarray:
    """f = c (1_{B1} + 1_{B2} + floor) with two disjoint graph balls (in hop distance) around two
    far-apart nodes p, q, of radius a quarter of d(p, q): intrinsic to any grid."""
    from scipy.sparse.csgraph import shortest_path

    g = case.graph
    d0 = shortest_path(g.C, directed=False, unweighted=True, indices=0)
    p = int(np.argmax(d0))
    dp = shortest_path(g.C, directed=False, unweighted=True, indices=p)
    q = int(np.argmax(dp))
    dq = shortest_path(g.C, directed=False, unweighted=True, indices=q)
    r = dp[q] / 4.0
    y = ((dp <= r) | (dq <= r)).astype(float) + floor
    return y / g.integrate(y)


def gap_of(op) -> float:
    return low_spectrum(op, k=2).values[1]


@register(LABEL, "kernel", title=TITLE, hypotheses=H, assumptions=("asmp1", "chow"), sense="in",
          statement="The kernel of A_a^b is one-dimensional (0 is a simple eigenvalue), spanned by f = 1/a.",
          quantity="number of eigenvalues below 1e-9 lambda_max (and ||A f||_a / (rate ||f||_a) in details)",
          control="a grid of fields that do not bracket-generate (one field, or the two-edge Brockett lattice)")
def kernel(case: Case, control: bool) -> Outcome:
    g = case.degenerate() if control else case.graph

    def measure(x):
        pa, pb = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        spec = low_spectrum(op, k=min(12, g.n - 1))
        lam_max = 4.0 * op.rate
        dim = int(np.sum(spec.values < 1e-9 * lam_max))
        residual = op.norm(op.matrix @ op.equilibrium) / (op.rate * op.norm(op.equilibrium))
        details.setdefault("residual_Af", []).append(residual)
        return dim

    details: dict = {}
    ex = explore(st.tuples(coefficients(CLASS_LO), coefficients(CLASS_LO)), measure, examples=5)
    details["max_residual_Af"] = max(details.pop("residual_Af"))
    details["kernel_dimensions"] = sorted(set(ex.values))
    return Outcome(max(ex.values) if max(ex.values) != 1 else min(ex.values), (1, 1), details)


@register(LABEL, "gap", title=TITLE, hypotheses=H, assumptions=("asmp1", "chow"), sense=">=",
          statement="For a, b in [0.2, 5] the spectral gap obeys lambda_1(A_a^b) >= 0.2^2 lambda_1(A_1^1) (Courant-Fischer): the gap is uniform over the bounded class.",
          quantity="min lambda_1(A_a^b) / lambda_1(A_1^1) over drawn a, b",
          control="target f = c(1_B1 + 1_B2 + delta) with delta = 1e-6 under the drift law b = 1/a (f not bounded below)")
def gap(case: Case, control: bool) -> Outcome:
    g = case.graph
    lam11 = gap_of(assemble(g))
    if control:
        sweep = {}
        for law in LAWS:
            deltas = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
            lams = []
            for d in deltas:
                p = pair(law, two_ball_target(case, d))
                lams.append(gap_of(assemble(g, p.a, p.b)) / lam11)
            slope = loglog_slope(deltas[2:], lams[2:])
            sweep[law] = {"delta": deltas, "lambda1_over_lambda1_11": lams, "exponent": slope}
        return Outcome(sweep["drift"]["lambda1_over_lambda1_11"][-1], CLASS_LO**2,
                       {"sweep": sweep, "note": "lambda_1 ~ delta^exponent; exponent > 0 means the gap closes as delta -> 0"})

    def measure(x):
        pa, pb = x
        return gap_of(assemble(g, pa.realize(g), pb.realize(g))) / lam11

    ex = explore(st.tuples(coefficients(CLASS_LO), coefficients(CLASS_LO)), measure, examples=8, sense=">=")
    return Outcome(ex.worst, CLASS_LO**2, {"lambda1_A11": lam11, "worst_example": repr(ex.example)})


def _decay(op, y0: np.ndarray, times: list[float]) -> list[float]:
    f = op.equilibrium
    return [op.norm(exp_step(op, y0, t) - f) for t in times]


@register(LABEL, "decay", title=TITLE, hypotheses=H, assumptions=("asmp1", "chow"), sense="<=",
          statement="||T(t) y0 - f||_a <= e^{-lambda_1 t} ||y0 - f||_a (M0 = 1) for y0 >= 0 of unit mass.",
          quantity="max_t ||T(t)y0 - f||_a / (e^{-lambda_1 t} ||y0 - f||_a)",
          control="y0 of mass 2 (the hypothesis int y0 = int f is dropped)")
def decay(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, y0s = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        lam1 = gap_of(op)
        y0 = y0s.realize(g) * (2.0 if control else 1.0)
        times = [0.1 / lam1, 1.0 / lam1, 3.0 / lam1, 10.0 / lam1]
        e0 = op.norm(y0 - op.equilibrium)
        return max(e / (np.exp(-lam1 * t) * e0) for e, t in zip(_decay(op, y0, times), times))

    ex = explore(st.tuples(coefficients(CLASS_LO), coefficients(CLASS_LO), densities()), measure, examples=8)
    return Outcome(ex.worst, 1.0 + 1e-9, {"worst_example": repr(ex.example)})


def _without_kernel(op, e: np.ndarray) -> np.ndarray:
    """The L^2_a-projection of e onto the complement of ker A_a^b = span{f}: e - (int e / int f) f.

    y0 - f has zero mass exactly; in floating point a residue of ~1e-16 ||f|| stays in the kernel
    direction and never decays, while the decaying part can fall below it (a y0 within 1e-7 of f
    decayed by e^-20 does), and the Rayleigh quotient then measures rounding, not the rate."""
    g = op.graph
    return e - (g.integrate(e) / g.integrate(op.equilibrium)) * op.equilibrium


#: a y0 within 5e-7 of f (a bump far from the sphere on a constant floor): without the kernel
#: projection its rounding residue dominates e(t1) and the measured rate is 0.36 off
NEAR_EQUILIBRIUM = (CoefficientSpec("constant", 10844, 0.2034712, 1.016056),
                    CoefficientSpec("jump", 1945, 0.2004264, 1.263252),
                    DensitySpec("smooth", 809825, (0.003712, 0.004751, 0.013845), 0.0075295))


@register(LABEL, "rate", title=TITLE, hypotheses=H, assumptions=("asmp1", "chow"), sense="<=",
          statement="The observed decay rate of a random y0 is the measured gap lambda_1 (to within the width of the "
                    "lowest eigenvalue cluster, which non-constant coefficients split).",
          quantity="(R(t1) - lambda_1) / lambda_1 - cluster width, R(t) = omega(e,e)/||e||_a^2, e = T(t)(y0 - f) with its rounding residue along ker A = span{f} removed, "
                   "t1 = 12/(first eigenvalue beyond the cluster - lambda_1)",
          control="y0 with its lowest-cluster component removed (its rate is the next eigenvalue)")
def rate(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, y0s = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        spec = low_spectrum(op, k=12)
        lam = spec.values
        lam1 = lam[1]
        cluster = (lam >= lam1) & (lam <= 1.5 * lam1)
        width = (lam[cluster].max() - lam1) / lam1
        lam_next = lam[lam > 1.5 * lam1][0]
        e0 = _without_kernel(op, y0s.realize(g) - op.equilibrium)
        if control:
            V = spec.vectors[:, cluster]
            e0 = e0 - V @ (V.T @ (g.w * op.a * e0))
        t1 = min(12.0 / (lam_next - lam1), 25.0 / lam1)
        e = _without_kernel(op, exp_step(op, e0, t1))
        R = op.form(e, e) / op.inner(e, e)
        widths.append(width)
        return abs(R / lam1 - 1.0) - width

    widths: list[float] = []
    ex = explore(st.tuples(coefficients(CLASS_LO), coefficients(CLASS_LO), densities()), measure, examples=6,
                 explicit=() if control else (NEAR_EQUILIBRIUM,))
    return Outcome(ex.worst, 1e-3, {"worst_example": repr(ex.example), "max_cluster_width": max(widths)})
