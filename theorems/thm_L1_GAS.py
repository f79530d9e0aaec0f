"""Theorem "L^1 global asymptotic stability" (unlabeled; stable name thm:L1-GAS): for y^0 >= 0
with ||y^0||_1 = 1, ||y(t) - y^d||_1 -> 0, also where y^d vanishes on open sets.

Measured at a stated T with a stated tolerance over drawn targets with zero regions and
disconnected supports: T = 20 max(1, 3/lambda_1) (lambda_1 the spectral gap of A_1^1: 20 on
the unit box, 60 on the sphere), tolerance 0.1 for gains k in [20, 100]; slow run: fifteen
times that T, tolerance 0.03 for k in [5, 100] (the decay is algebraic, ~1/(k t)).  A drawn run
still above the tolerance at T goes on in doublings up to 8 T (as in lem:linfconvpos).  Also reported: the largest increase of ||y_2 - y^d||_1
between records (it is non-increasing).  Control: a target of mass 0.8."""

from __future__ import annotations

import numpy as np

from repro.grid.norms import l1

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import long_time_check

LABEL = "thm:L1-GAS"
TITLE = "L1 global asymptotic stability of (0, y^d), also for targets with zero regions"
H = ("y^0 >= 0 in L^inf, ||y^0||_1 = 1", "y^d a probability density", "r_i admissible (eq. reacp)", "asmp2")


def _check(case: Case, control: bool, T0: float, tol: float, k_lo: float, examples: int) -> Outcome:
    g = case.graph

    def measure(model, tr, r):
        dist = [model.distance(a, b) for a, b in zip(tr.y1, tr.y2)]
        d2 = np.array([l1(g, b - model.yd) for b in tr.y2])
        return dist[-1], {"distance": dist, "y2_distance_increase": float(np.max(np.diff(d2))), "kind": r.kind,
                          "k": [r.k1, r.k2], "zero_fraction": float(np.mean(model.yd == 0))}

    return long_time_check(g, control, T0, tol, k_lo, examples, lambda T: np.linspace(0.0, T, 9), measure,
                           lambda rows: {"max_y2_distance_increase": max(r["y2_distance_increase"] for r in rows)})


@register(LABEL, "limit", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="||y(T) - y^d||_1 <= 0.1 by T = 20 max(1, 3/lambda_1), or by one of its doublings up to 8 times that, for "
                    "gains k in [20, 100] (the limit 0, at a stated time and tolerance; lambda_1 the spectral gap of A_1^1).",
          quantity="max over drawn inputs of ||y(T) - y^d||_1 = ||y_1(T)||_1 + ||y_2(T) - y^d||_1 at the end of the run "
                   "(T = 20 max(1, 3/lambda_1), doubled while above 0.1, up to 8 times)",
          control="a target of mass 0.8 (int y^d != int y^0)")
def limit(case: Case, control: bool) -> Outcome:
    return _check(case, control, 20.0, 0.1, 20.0, 3)


@register(LABEL, "limit-long", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=", slow=True,
          statement="||y(T) - y^d||_1 <= 0.03 by T = 300 max(1, 3/lambda_1), or by one of its doublings up to 8 times that, "
                    "for gains k in [5, 100].",
          quantity="max over drawn inputs of ||y(T) - y^d||_1 at the end of the run (T = 300 max(1, 3/lambda_1), doubled "
                   "while above 0.03, up to 8 times)",
          control="a target of mass 0.8 (int y^d != int y^0)")
def limit_long(case: Case, control: bool) -> Outcome:
    return _check(case, control, 300.0, 0.03, 5.0, 6)
