"""Eq. (Clpgenform1hol): A_a^b is the operator of the form omega_a^b in L^2_a:
omega_a^b(u, phi) = <A_a^b u, phi>_a for all u, phi."""

from __future__ import annotations

from hypothesis import strategies as st

from repro.grid.operator import assemble

from .cases import Case
from .registry import Outcome, register
from .strategies import coefficients, explore, signed_vectors


@register("eq:Clpgenform1hol", "form-operator", title="A_a^b is the weak form of sum X_i^*(b X_i(a .))",
          statement="omega_a^b(u, phi) = <A_a^b u, phi>_a for random u, phi on the grid.",
          hypotheses=("a, b >= c > 0",), assumptions=(), sense="<=",
          quantity="max |omega(u,phi) - <Au,phi>_a| / (omega(u,u)^(1/2) omega(phi,phi)^(1/2))",
          control="the unweighted inner product <Au, phi> in place of <Au, phi>_a")
def form_operator(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, us, ps = x
        op = assemble(g, pa.realize(g), pb.realize(g))
        u, phi = us.realize(g), ps.realize(g)
        Au = op.matrix @ u
        rhs = float((g.w * Au) @ phi) if control else op.inner(Au, phi)
        return abs(op.form(u, phi) - rhs) / (op.form(u, u) * op.form(phi, phi)) ** 0.5

    nonconst = coefficients().filter(lambda c: c.kind != "constant" and c.hi - c.lo > 0.5)
    ex = explore(st.tuples(nonconst, coefficients(), signed_vectors(), signed_vectors()), measure, examples=15)
    return Outcome(ex.worst, 1e-12, {"worst_example": repr(ex.example)})
