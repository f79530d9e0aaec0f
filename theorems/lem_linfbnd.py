"""Lemma lem:linfbnd: for measurable a_1, a_2 >= 0 with ||a_i(t)||_inf <= c, eq. vareq1 has a
solution, the limit of the solutions for piecewise-constant approximations a^N (proof), and
||y(t)||_inf <= e^{ct} ||y^0||_inf (eq. linfgrores).

Coefficients that are not piecewise constant: a_i(x, t) = c s_i(x) (1 + sin(omega_i(x) t + phi_i(x)))/2
with drawn rate fields s_i and node-wise frequencies up to 20.  a^N is the piecewise average
over N equal pieces (the L^2(0,T) projection of the proof).
* ``bound``: each a^N (N = 8, 32) obeys the bound with c = sup a.  Control: a_2 exceeds c
  (a_2 = 3c on [0, T/8], c kept as the nominal bound).
* ``approximation``: ||y^N - y^ref||_{C([0,T]; L^2)} against N_ref = 128 decays; fitted order over
  N = 4 ... 32 >= 0.8.  Control: approximations on a frozen 4-piece partition (a^N does not
  converge to a)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.norms import sup_norm
from repro.grid.operator import assemble
from repro.numerics import loglog_slope
from repro.semilinear.linear_nonauto import PiecewiseConstant, solve_coupled

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import growth_bound, growth_ratios, magnitudes, pairs, rates
from .strategies import explore

LABEL = "lem:linfbnd"
TITLE = "Existence and the e^{ct} L-infinity bound for measurable rates a_i(x, t) >= 0"
H = ("a_1, a_2 >= 0 measurable with ||a_i(t)||_inf <= c", "y^0 in L^inf x L^inf", "asmp2")
T_END = 1.0


def coefficient(case: Case, pa, seed: int, c: float, spike: bool = False):
    """t -> a(., t) = c s(x) (1 + sin(omega(x) t + phi(x))) / 2 (and 3c on [0, T/8] if ``spike``)."""
    g = case.graph
    s = pa.realize(g, 1.0)
    rng = np.random.default_rng(seed)
    om, ph = 20.0 * rng.random(g.n), 2 * np.pi * rng.random(g.n)

    def a(t: float) -> np.ndarray:
        v = c * s * 0.5 * (1.0 + np.sin(om * t + ph))
        return np.full(g.n, 3.0 * c) if spike and t < T_END / 8 else v

    return a


def _averages(case: Case, a1, a2, N: int) -> tuple[PiecewiseConstant, PiecewiseConstant]:
    """a_1^N, a_2^N: the piecewise averages of a_1, a_2 over N equal pieces of [0, T]."""
    n = case.graph.n
    return PiecewiseConstant.from_function(a1, T_END, N, n), PiecewiseConstant.from_function(a2, T_END, N, n)


def _strategy():
    return st.tuples(rates(), rates(), pairs(), magnitudes(0.1, 10.0), st.integers(0, 2**32 - 1))


@register(LABEL, "bound", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||y(t)||_inf <= e^{ct} ||y^0||_inf on [0, T] for the piecewise-average approximations of "
                    "rates that are not piecewise constant.",
          quantity="max over drawn rates, y^0, N in {8, 32} and records t of ||y(t)||_inf / (e^{ct} ||y^0||_inf)",
          control="a_2 = 3c on [0, T/8] with c kept as the nominal bound (a exceeds c)")
def bound(case: Case, control: bool) -> Outcome:
    g = case.graph
    op = assemble(g)
    times = np.concatenate([[0.0], np.geomspace(1e-3, 1.0, 8) * T_END])

    def measure(x):
        pa1, pa2, pair, c, seed = x
        a1 = coefficient(case, pa1, seed, c)
        a2 = coefficient(case, pa2, seed + 1, c, spike=control)
        worst, expos = 0.0, []
        for N in (8, 32):
            A1, A2 = _averages(case, a1, a2, N)
            for y1, y2 in (pair.realize(g), (np.ones(g.n), np.ones(g.n))):  # drawn data and the constant (1, 1)
                Y1, Y2 = solve_coupled(op, A1, A2, y1, y2, times)
                r, e = growth_ratios(times, Y1, Y2, c, y1, y2)
                worst = max(worst, r)
                expos.append(e)
        return worst, expos

    return growth_bound(_strategy(), measure, examples=3)


@register(LABEL, "approximation", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="The solutions for piecewise-constant approximations a^N converge in C([0,T]; L^2) (the construction "
                    "of the proof).",
          quantity="min over drawn rates of the fitted order of ||y^N - y^128||_{C([0,T]; L^2)} over N = 4, 8, 16, 32",
          control="approximations on a frozen 4-piece partition for every N (a^N does not converge to a)")
def approximation(case: Case, control: bool) -> Outcome:
    g = case.graph
    op = assemble(g)
    times = np.linspace(0.0, T_END, 9)
    rows = []

    def measure(x):
        pa1, pa2, pair, c, seed = x
        a1, a2 = coefficient(case, pa1, seed, c), coefficient(case, pa2, seed + 1, c)
        y1, y2 = pair.realize(g)

        def run(N):
            return solve_coupled(op, *_averages(case, a1, a2, N), y1, y2, times)

        R1, R2 = run(128)
        levels = (4, 8, 16, 32)
        err = []
        for N in levels:
            Y1, Y2 = run(4 if control else N)
            err.append(sup_norm(g, Y1 - R1, Y2 - R2) / sup_norm(g, R1, R2))
        order = -loglog_slope(levels, err)
        rows.append({"errors": err, "order": order, "c": c})
        return order

    ex = explore(_strategy(), measure, examples=2, sense=">=")
    return Outcome(ex.worst, 0.8, {"runs": rows, "worst_example": repr(ex.example)})
