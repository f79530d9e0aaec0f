"""Remark rmk:noexp (lack of exponential stability): the derivative of F_i at y^d is 0, so the
linearization at (0, y^d) is (y~_1)_t = -A y~_1, (y~_2)_t = 0, whose generator has infinitely
many zero eigenvalues; the closed loop cannot be locally exponentially stable.

Two checks on the discrete right-hand side:
* ``jacobian-kernel``: one-sided finite-difference Jacobians J_+ and J_- of eq. clpPDEdsicon at
  (0, y^d) (steps +-1e-10 max y^d along the y_2 coordinates).  Exhibited kernel: the constant y_1 mode and
  every y_2 coordinate direction e_j with ||J e_j|| <= 1e-6 ||J||; its dimension is a lower bound
  for the multiplicity of the eigenvalue 0.  Measured: min over J_+-, J_- of (dimension)/n >= 1.
  In hypothesis: r_i with r_i'(0) = 0 (the smooth variant).  Control: the paper's
  r_2 = k max(z, 0), whose one-sided derivative at 0 is k (erratum rmk-noexp-frechet): J_+ has
  -k y^d_j on the y_2 diagonal, so only the nodes where y^d = 0 stay in the kernel.
* ``algebraic-decay``: the local rate rho(t) = -d/dt log ||y(t) - y^d||_1 at 4 t against t = 10 f,
  f = max(1, 3/lambda_1) the time unit of the long-time checks (ratio 1/4 for a power law t^{-p},
  1 for an exponential); the exponent p between the two and the local t rho(t) are reported.  A
  run above 1/2 at t = 10 f is measured again at t = 20 f, then 40 f (:data:`WINDOWS`): a rate
  tending to 0 is a statement about the tail, and a slow input (most agents stopped in a corner,
  far from y^d) is still redistributing its mass at 10 f.  An exponential stays near 1 at every t.
  Control: constant switching rates q_1 = q_2 = 0.02 (the open loop eq. vecpdeini, linear, whose
  convergence to its own equilibrium is exponential), measured against that equilibrium.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.norms import l1
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import ConstantRate, PaperLinear
from repro.semilinear.solver import Trajectory

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import (
    DT_LONG,
    SLOW_INPUT,
    TargetSpec,
    continued,
    long_horizon,
    long_time_inputs,
    reactions,
    realize,
    targets,
)
from .strategies import explore

LABEL = "rmk:noexp"
TITLE = "Lack of exponential stability: zero linearization of F_i at y^d, algebraic decay"
H = ("r_i admissible (eq. reacp)", "for the zero derivative: r_i'(0) = 0 on both sides", "asmp2")


def one_sided_jacobian(model: ClosedLoop, sign: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Finite-difference Jacobian data at x* = (0, y^d): the y_2 columns (rhs(x* + h e_j) - rhs(x*)) / h
    with h = sign 1e-10 max y^d, the image of the constant y_1 mode, and the largest y_1 column sum
    (the scale of J; the right-hand side is linear in y_1)."""
    n = model.n
    y1, y2 = model.equilibrium
    f0 = np.concatenate(model.rhs(y1, y2))
    h = sign * 1e-10 * model.yd.max()
    cols = np.empty((2 * n, n))
    for j in range(n):
        b = y2.copy()
        b[j] += h
        cols[:, j] = (np.concatenate(model.rhs(y1, b)) - f0) / h
    ones = np.concatenate(model.rhs(np.ones(n), y2)) - f0
    scale = float(np.abs(model.operator.matrix).sum(axis=0).max() + model.rate_bound)
    return cols, ones, scale


def exhibited_kernel(cols: np.ndarray, ones: np.ndarray, scale: float) -> int:
    """1 (the constant y_1 mode, if in the kernel) + the y_2 coordinate directions in the kernel."""
    n = cols.shape[1]
    k0 = int(np.abs(ones).max() <= 1e-6 * scale * n)
    return k0 + int(np.count_nonzero(np.abs(cols).sum(axis=0) <= 1e-6 * scale))


@register(LABEL, "jacobian-kernel", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="The Jacobian of the discrete right-hand side at (0, y^d) has the eigenvalue 0 with multiplicity >= n "
                    "(the number of nodes), for r_i with r_i'(0) = 0.",
          quantity="min over drawn targets, r_i and the two one-sided Jacobians of (dimension of the exhibited kernel) / n",
          control="the paper's r_2 = min(k max(z, 0), beta) (one-sided derivative k at 0)")
def jacobian_kernel(case: Case, control: bool) -> Outcome:
    g = case.graph
    dims = []

    def measure(x):
        tspec, rspec = x
        r1, r2 = rspec.realize()
        if control:
            r2 = PaperLinear("right", rspec.k2, rspec.cap2 * rspec.k2)
        model = ClosedLoop(g, tspec.realize(g), r1, r2)
        d = [exhibited_kernel(*one_sided_jacobian(model, s)) for s in (1.0, -1.0)]
        dims.append({"J_plus": d[0], "J_minus": d[1], "n": g.n, "zero_nodes_of_yd": int(np.count_nonzero(model.yd == 0))})
        return min(d) / g.n

    ex = explore(st.tuples(targets(), reactions(kinds=("smooth",))), measure, examples=3, sense=">=")
    return Outcome(ex.worst, 1.0, {"kernels": dims, "worst_example": repr(ex.example)})


#: a slow input of the default class (as ``SLOW_INPUT``, another target ball): on the Heisenberg box
#: rho(40 f) / rho(10 f) = 0.54 while its mass is still being redistributed, 0.10 at (20 f, 80 f)
SLOW_TAIL = (TargetSpec(46732, 1, 0.25383835), *SLOW_INPUT[1:])

#: the windows t / f at which rho(4 t) / rho(t) is measured, in turn while it is above 1/2: a run whose
#: mass is still being redistributed at 10 f (most agents stopped far from y^d) has not reached its tail
WINDOWS = (10.0, 20.0, 40.0)


#: the record times of a window w, as multiples c w of the time unit f
WINDOW_POINTS = (0.9, 1.0, 1.1, 3.6, 4.0, 4.4)


def _at(c: float, w: float) -> float:
    return round(c * w, 9)


def window_ratio(dist: dict[float, float], w: float, f: float) -> tuple[float, float, float]:
    """(rho(w f), rho(4 w f), the power-law exponent between them) from the distances at 0.9, 1, 1.1 times
    w f and 4 w f (rho = -d/dt log ||y - y_inf||_1 by centred differences; ``dist`` keyed by t / f)."""
    with np.errstate(divide="ignore"):  # a distance of exactly 0 gives an infinite rate, reported as such
        d = {c: np.log(dist[_at(c, w)]) for c in WINDOW_POINTS}
    r1 = -(d[1.1] - d[0.9]) / (0.2 * w * f)
    r4 = -(d[4.4] - d[3.6]) / (0.8 * w * f)
    p = -(d[4.0] - d[1.0]) / np.log(4.0)
    return float(r1), float(r4), float(p)


@register(LABEL, "algebraic-decay", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="The convergence to (0, y^d) is slower than any exponential: the local rate -d/dt log ||y - y^d||_1 "
                    "tends to 0 (rho(4 t) / rho(t) <= 1/2 at t = 10 f, else at t = 20 f or 40 f, f = max(1, 3/lambda_1)).",
          quantity="max over drawn inputs of rho(4 t) / rho(t) at the first window t in (10 f, 20 f, 40 f) where it is <= 1/2 "
                   "(else at 40 f), rho = -d/dt log ||y(t) - y_inf||_1",
          control="constant switching rates q_1 = q_2 = 0.02 (open loop, linear): exponential convergence to its equilibrium")
def algebraic_decay(case: Case, control: bool) -> Outcome:
    g = case.graph
    rows = []
    f = long_horizon(g, 1.0)

    def measure(x):
        model, y1, y2 = realize(g, x)
        e1, e2 = model.equilibrium
        if control:
            q = 0.02
            model = ClosedLoop(g, model.yd, ConstantRate("left", q), ConstantRate("right", q))
            c = 1.0 / (2.0 * g.total_volume)  # stationary: y_1 = y_2 = const (q_1 = q_2), unit mass
            e1, e2 = np.full(g.n, c), np.full(g.n, c)
        tr = Trajectory(np.zeros(1), y1[None, :], y2[None, :])
        early = {_at(c, v) for v in WINDOWS for c in WINDOW_POINTS[:3]}  # every window's t points (<= 4.4 WINDOWS[0])
        for w in WINDOWS:  # the run goes on only as far as the windows it needs
            new = sorted({_at(c, w) for c in WINDOW_POINTS} | (early if w == WINDOWS[0] else set()))
            tr = continued(model, tr, f * np.array([t for t in new if t > round(tr.t[-1] / f, 9)]), DT_LONG * f)
            dist = {round(t / f, 9): l1(g, a - e1) + l1(g, b - e2) for t, a, b in zip(tr.t, tr.y1, tr.y2)}
            r1, r4, p = window_ratio(dist, w, f)
            if r4 / r1 <= 0.5:
                break
        rows.append({"distance": {str(t): d for t, d in sorted(dist.items())}, "window": w, "rate_t": r1, "rate_4t": r4,
                     "power_law_exponent": p, "local_exponent_t_rho_4t": 4.0 * w * f * r4, "time_unit": f,
                     "kind": x[2].kind, "k": [x[2].k1, x[2].k2]})
        return float(r4 / r1)

    ex = explore(long_time_inputs(), measure, examples=2, explicit=() if control else (SLOW_TAIL,))
    return Outcome(ex.worst, 0.5, {"runs": rows, "worst_example": repr(ex.example)})
