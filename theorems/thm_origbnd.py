"""Theorem thm:origbnd: T(t) y0 >= C ||y0||_1 for all t >= T, with C, T independent of y0 >= 0.

On a graph with a = b = 1 the heat kernel p_t(x, y) = (T(t) delta_y)(x) is entrywise
nondecreasing in its minimum (maximum principle), so C(t) = min_{x,y} p_t(x, y) > 0 for t >= T
gives the bound for every y0 >= 0 at once.  We measure T for C = |Omega|^{-1} / 2 and then
confirm the bound over drawn y0, including near point masses at corners."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from repro.grid.operator import assemble
from repro.grid.stepping import exp_step

from .cases import Case
from .registry import Outcome, register
from .strategies import densities, explore


class HeatKernel:
    """p_t(x, y) = (exp(-tA) W^{-1})_{xy} for A = A_1^1 from one dense symmetric eigendecomposition."""

    def __init__(self, op) -> None:
        s = 1.0 / np.sqrt(op.graph.w)
        S = (s[:, None] * op.L.toarray()) * s[None, :]
        self.lam, self.V = sla.eigh(S, driver="evd")  # every pair: divide and conquer, 2.5 times evr at n = 2401
        self.s = s

    def min(self, t: float) -> float:
        with np.errstate(under="ignore"):  # the kernel's far tail underflows harmlessly to 0
            P = (self.V * np.exp(-t * np.maximum(self.lam, 0.0))) @ self.V.T
            return float((self.s[:, None] * P * self.s[None, :]).min())


@register("thm:origbnd", "lower-bound", title="Gaussian lower bound: T(t) y0 >= C ||y0||_1 for t >= T",
          statement="There are C > 0 and T > 0, independent of y0 >= 0, with T(t) y0 >= C ||y0||_1 for all t >= T.",
          hypotheses=("asmp2", "y0 >= 0"), assumptions=("asmp2",), sense=">=",
          quantity="min over drawn y0 and t in {T, 2T, 4T} of min_x (T(t) y0)(x) / (C ||y0||_1), C = 1/(2|Omega|)",
          control="a grid split into components (fields that do not bracket-generate)")
def lower_bound(case: Case, control: bool) -> Outcome:
    g = case.degenerate() if control else case.graph
    op = assemble(g)
    C = 0.5 / g.total_volume
    kernel = HeatKernel(op)
    # smallest T on a geometric grid of times with min kernel >= C (monotone for a = b = 1)
    t = 1.0 / op.rate
    T = None
    mins = []
    for _ in range(14):  # t up to 2^14 / rate
        m = kernel.min(t)
        mins.append((t, m))
        if m >= C:
            T = t
            break
        t *= 2.0
    if T is None:
        return Outcome(0.0, 1.0, {"kernel_minima": mins[-5:], "note": "kernel minimum never reached C"})
    times = [T, 2 * T, 4 * T]
    monotone = all(kernel.min(s) >= C for s in times[1:])

    def measure(y0s):
        y0 = y0s.realize(g)
        return min(exp_step(op, y0, s).min() for s in times) / (C * g.integrate(np.abs(y0)))

    ex = explore(densities(), measure, examples=10, sense=">=")
    return Outcome(ex.worst if monotone else 0.0, 1.0,
                   {"C": C, "T": T, "T_times_rate": T * op.rate, "C_times_volume": C * g.total_volume,
                    "kernel_min_at_T": mins[-1][1], "worst_example": repr(ex.example)})
