"""Definition (mild solution, Section II): u(t) = u0 + G int_0^t u(s) ds for the generator G.

Here G = -A_a^b.  The exponential solution satisfies the identity to quadrature accuracy
(Gauss-Legendre with 16 nodes); a time-rescaled trajectory does not."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.operator import assemble
from repro.grid.spectrum import low_spectrum
from repro.grid.stepping import exp_step

from .cases import Case
from .registry import Outcome, register
from .strategies import coefficients, densities, explore


@register("def:mild-solution", "identity", title="The semigroup solution is a mild solution",
          statement="u(t) = u0 - A int_0^t u(s) ds for u(t) = T(t) u0 (generator -A_a^b).",
          hypotheses=("a, b >= c > 0",), assumptions=("asmp1",), sense="<=",
          quantity="||u(t) - u0 + A Q[u]||_a / ||u0||_a, Q composite 8-point Gauss-Legendre on a graded mesh of [0, t], t = 1/lambda_1",
          control="a time-rescaled trajectory u(2s) in place of u(s)")
def identity(case: Case, control: bool) -> Outcome:
    g = case.graph
    x, w = np.polynomial.legendre.leggauss(8)

    def nodes(t: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """Composite Gauss-Legendre on the graded mesh [0, tau], [tau, 2 tau], [2 tau, 4 tau], ..., t."""
        edges = [0.0, tau]
        while edges[-1] < t:
            edges.append(min(2 * edges[-1], t))
        pts, wts = [], []
        for a, b in zip(edges[:-1], edges[1:]):
            pts.append(a + 0.5 * (b - a) * (x + 1.0))
            wts.append(0.5 * (b - a) * w)
        return np.concatenate(pts), np.concatenate(wts)

    def measure(z):
        pa, pb, y0s = z
        op = assemble(g, pa.realize(g), pb.realize(g))
        t = 1.0 / low_spectrum(op, k=2).values[1]
        u0 = y0s.realize(g)
        speed = 2.0 if control else 1.0
        s, ws = nodes(t, 1.0 / op.rate)
        integral, u, prev = np.zeros(g.n), u0, 0.0
        for sk, wk in zip(s, ws):  # march the trajectory through the sorted quadrature nodes
            u = exp_step(op, u, speed * (sk - prev))
            prev = sk
            integral += wk * u
        ut = exp_step(op, u, speed * (t - prev))
        return op.norm(ut - u0 + op.matrix @ integral) / op.norm(u0)

    ex = explore(st.tuples(coefficients(), coefficients(), densities()), measure, examples=3)
    return Outcome(ex.worst, 1e-8, {"worst_example": repr(ex.example)})
