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
* ``algebraic-decay``: the local rate rho(t) = -d/dt log ||y(t) - y^d||_1 at t = 40 f against t = 10 f,
  f = max(1, 3/lambda_1) the time unit of the long-time checks (ratio 1/4 for a power law t^{-p},
  1 for an exponential); the exponent p between the two and the local t rho(t) are reported.
  Control: constant switching rates q_1 = q_2 = 0.02 (the open loop eq. vecpdeini, linear, whose
  convergence to its own equilibrium is exponential), measured against that equilibrium.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.norms import l1
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import ConstantRate, PaperLinear
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import DT_LONG, long_horizon, long_time_inputs, reactions, realize, targets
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


def local_rates(times: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """-d log(dist) / dt by centred differences on the records (interior points)."""
    ld = np.log(dist)
    return -(ld[2:] - ld[:-2]) / (times[2:] - times[:-2])


@register(LABEL, "algebraic-decay", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="The convergence to (0, y^d) is slower than any exponential: the local rate -d/dt log ||y - y^d||_1 "
                    "tends to 0 (measured at t = 40 f against t = 10 f, f = max(1, 3/lambda_1)).",
          quantity="max over drawn inputs of rho(40 f) / rho(10 f), rho = -d/dt log ||y(t) - y_inf||_1",
          control="constant switching rates q_1 = q_2 = 0.02 (open loop, linear): exponential convergence to its equilibrium")
def algebraic_decay(case: Case, control: bool) -> Outcome:
    g = case.graph
    rows = []
    f = long_horizon(g, 1.0)
    times = f * np.array([0.0, 9.0, 10.0, 11.0, 36.0, 40.0, 44.0])

    def measure(x):
        model, y1, y2 = realize(g, x)
        e1, e2 = model.equilibrium
        if control:
            q = 0.02
            model = ClosedLoop(g, model.yd, ConstantRate("left", q), ConstantRate("right", q))
            c = 1.0 / (2.0 * g.total_volume)  # stationary: y_1 = y_2 = const (q_1 = q_2), unit mass
            e1, e2 = np.full(g.n, c), np.full(g.n, c)
        tr = solve(model, y1, y2, times, DT_LONG * f)
        dist = np.array([l1(g, a - e1) + l1(g, b - e2) for a, b in zip(tr.y1, tr.y2)])
        with np.errstate(divide="ignore"):
            r10 = -(np.log(dist[3]) - np.log(dist[1])) / (2.0 * f)
            r40 = -(np.log(dist[6]) - np.log(dist[4])) / (8.0 * f)
            p = -(np.log(dist[5]) - np.log(dist[2])) / np.log(4.0)
        rows.append({"distance": dist.tolist(), "rate_10": r10, "rate_40": r40, "power_law_exponent_10_40": p,
                     "local_exponent_t_rho_40": 40.0 * f * r40, "time_unit": f,
                     "kind": x[2].kind, "k": [x[2].k1, x[2].k2]})
        return float(r40 / r10)

    ex = explore(long_time_inputs(), measure, examples=2)
    return Outcome(ex.worst, 0.5, {"runs": rows, "worst_example": repr(ex.example)})

