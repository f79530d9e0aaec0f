"""Lemma opprop1hol: A_a^b is self-adjoint in L^2_a with a purely discrete spectrum in
[0, inf); -A_a^b generates a positive contraction semigroup.

The checks are statements about the graph operator (a matrix: its spectrum is finite).  Part (2)
of the lemma, as a claim about the continuous operator, fails on the Brockett box
(repro.errata E-spectrum-not-discrete: edge modes with bounded Rayleigh quotients), and the
"spectrum" record says so."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.grid.stepping import expm_action

from .cases import Case
from .controls import negative_couplings, one_sided_mean
from .registry import Outcome, register
from .strategies import coefficients, densities, explore

H = ("a, b in L^inf with a, b >= c > 0", "asmp1")
LABEL = "opprop1hol"
TITLE = "A_a^b is self-adjoint, with discrete spectrum in [0, inf); -A_a^b generates a positive contraction semigroup"
#: what every record of this lemma says of its scope (the continuous claim (2) fails on the Brockett box)
SCOPE = (" A statement about the graph operator, whose spectrum is finite: on the Brockett box the continuous "
         "operator's spectrum is not purely discrete (erratum E-spectrum-not-discrete).")


def trajectory(A, y, rate: float, decades: int = 3):
    """T(t) y at t = 10^k / rate, k = 0..decades, by scipy's expm_multiply (``expm_action``: the norms of
    -A estimated once for the four steps)."""
    out, t_prev, y_t = [], 0.0, y
    minus_a = (-A).tocsr()
    with np.errstate(under="ignore"):
        for k in range(decades + 1):
            t = 10.0**k / rate
            y_t = expm_action(minus_a, y_t, t - t_prev)
            out.append(y_t)
            t_prev = t
    return np.array(out)


def _op(case: Case, pa, pb):
    g = case.graph
    return assemble(g, pa.realize(g), pb.realize(g))


@register(LABEL, "self-adjoint", title=TITLE, hypotheses=H, assumptions=("asmp1",), sense="<=",
          statement="<A u, v>_a = <u, A v>_a for all u, v: the discrete operator is symmetric in the weighted inner product.",
          quantity="max |<Au,v>_a - <u,Av>_a| / (||Au||_a ||v||_a + ||u||_a ||Av||_a)",
          control="one-sided edge coefficient b_ij = b_i instead of a symmetric mean")
def self_adjoint(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, seed = x
        op = _op(case, pa, pb)
        A = one_sided_mean(op) if control else op.matrix
        rng = np.random.default_rng(seed)
        u, v = rng.standard_normal((2, g.n))
        Au, Av = A @ u, A @ v
        gap = abs(op.inner(Au, v) - op.inner(u, Av))
        return gap / (op.norm(Au) * op.norm(v) + op.norm(u) * op.norm(Av))

    ex = explore(st.tuples(coefficients(), coefficients(), st.integers(0, 2**32 - 1)), measure, examples=10)
    return Outcome(ex.worst, 1e-12, {"worst_example": repr(ex.example), "examples": len(ex.values)})


@register(LABEL, "spectrum", title=TITLE, hypotheses=H, assumptions=("asmp1",), sense="<=",
          statement="The spectrum of A_a^b is real and nonnegative (full dense spectrum of the nonsymmetric matrix "
                    "on the coarsest grid of the space)." + SCOPE,
          quantity="max(max |Im lam|, -min Re lam) / max |lam|",
          control="negative two-step couplings (gamma = 0.5): a non-Metzler 'higher-order' stencil")
def spectrum(case: Case, control: bool) -> Outcome:
    g = case.grid(case.refinements[0])

    def measure(x):
        pa, pb = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        A = negative_couplings(op, 0.5).matrix if control else op.matrix
        lam = sla.eigvals(A.toarray())
        scale = np.abs(lam).max()
        return max(np.abs(lam.imag).max(), -lam.real.min(), 0.0) / scale

    ex = explore(st.tuples(coefficients(), coefficients()), measure, examples=4)
    return Outcome(ex.worst, 1e-10, {"worst_example": repr(ex.example)})


@register(LABEL, "positive", title=TITLE, hypotheses=H, assumptions=("asmp1",), sense=">=",
          statement="y0 >= 0 implies T(t) y0 >= 0 (computed with scipy's expm_multiply, which does not build positivity in).",
          quantity="min_t min_i (T(t) y0)_i / max y0",
          control="negative two-step couplings (gamma = 0.1)")
def positive(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, y0 = x
        op = _op(case, pa, pb)
        A = negative_couplings(op, 0.1).matrix if control else op.matrix
        y = y0.realize(g)
        return float(min(trajectory(A, y, op.rate).min(), 0.0) / y.max())

    ex = explore(st.tuples(coefficients(), coefficients(), densities()), measure, examples=10, sense=">=")
    return Outcome(ex.worst, -1e-12, {"worst_example": repr(ex.example)})


@register(LABEL, "contraction", title=TITLE, hypotheses=H, assumptions=("asmp1",), sense="<=",
          statement="||T(t) u||_a <= ||u||_a for every (signed) u and t >= 0.",
          quantity="max_t ||T(t)u||_a / ||u||_a",
          control="negative two-step couplings (gamma = 0.5): part of the spectrum is negative")
def contraction(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, seed = x
        op = _op(case, pa, pb)
        A = negative_couplings(op, 0.5).matrix if control else op.matrix
        u = np.random.default_rng(seed).standard_normal(g.n)
        return max(op.norm(y) for y in trajectory(A, u, op.rate)) / op.norm(u)

    ex = explore(st.tuples(coefficients(), coefficients(), st.integers(0, 2**32 - 1)), measure, examples=10)
    return Outcome(ex.worst, 1.0 + 1e-12, {"worst_example": repr(ex.example)})
