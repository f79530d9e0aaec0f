"""The lattice twin against the grid solvers: particles and grids in both directions.

The twin (``repro.particles.lattice_twin``) is a jump process on the grid graph whose law is the
grid model exactly: for the linear model y_t = -A_a^b y (eq. Mainsysan) and for the split closed
loop of eq. (clpPDEdsicon).  Two statistical consequences are checked on every box:

* *law*: N = 10^5 agents; their node counts at t follow the grid's node masses w_i y_i(t)
  (Pearson chi^2 at level alpha(), the registry's statistical family);
* *rate*: the L1 distance sum_i |n_i / N - w_i y_i(t)|, averaged over 4 independent runs, falls
  like N^(-1/2): the fitted slope over N = 1000, 4000, 16000, 64000 lies in [-0.6, -0.4].  (For
  i.i.d. draws the mean L1 is sum_i E|n_i - N p_i| / N, which is ~ N^(-1/2) once N p_i >> 1; the
  band allows the small-N curvature of that law and the Monte Carlo error of the average.)
"""

from __future__ import annotations

import numpy as np

from repro.grid.operator import assemble
from repro.grid.stepping import exp_step
from repro.numerics import loglog_slope
from repro.particles.ensemble import binomial_mad, l1_distance
from repro.particles.lattice_twin import linear_twin, semilinear_twin
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import PaperLinear
from repro.semilinear.solver import solve

from .cases import Case
from .particles_common import chi2_outcome, slope_test, streams
from .registry import Outcome, register
from .strategies import _unit

NS = (1000, 4000, 16000, 64000)
REPS = 4
BAND = (-0.6, -0.4)


def _linear_problem(case: Case):
    g = case.graph
    u = _unit(g.points)
    f = 1.0 + 0.6 * np.cos(np.pi * u[:, 0]) * np.cos(np.pi * u[:, 1])
    f /= g.integrate(f)
    op = assemble(g, 1.0 / f, 1.0 / f)  # the law b = a of Section V
    y0 = (u[:, 0] < 0.3).astype(float)
    y0 /= g.integrate(y0)
    t = 2.0 / op.rate * 10.0
    return op, y0, t, g.w * exp_step(op, y0, t)


def closed_loop_problem(g, u: np.ndarray):
    """The twin's semilinear problem on grid ``g`` with unit-box coordinates ``u`` of its nodes: a disk
    target over the floor 0.2, the paper's linear reactions with k = 200 / max y^d, all agents moving
    from the half x1 < 1/2.  Returns (model, y1, y2)."""
    yd = ((u[:, 0] - 0.7) ** 2 + (u[:, 1] - 0.5) ** 2 < 0.1).astype(float) + 0.2
    yd /= g.integrate(yd)
    k = 200.0 / float(yd.max())
    model = ClosedLoop(g, yd, PaperLinear("left", k=k), PaperLinear("right", k=k))
    y1 = (u[:, 0] < 0.5).astype(float)
    y1 /= g.integrate(y1)
    return model, y1, np.zeros(g.n)


def _semilinear_problem(case: Case):
    g = case.graph
    model, y1, y2 = closed_loop_problem(g, _unit(g.points))
    rate = model.operator.rate
    t, dt = 20.0 / rate, 2.0 / rate
    traj = solve(model, y1, y2, [t], dt, scheme="lie")
    P = np.concatenate([g.w * traj.y1[-1], g.w * traj.y2[-1]])
    return model, y1, y2, t, dt, P


_PROBLEMS: dict = {}


def _problem(kind: str, case: Case):
    key = (kind, case.name)
    if key not in _PROBLEMS:
        _PROBLEMS[key] = _linear_problem(case) if kind == "linear" else _semilinear_problem(case)
    return _PROBLEMS[key]


def _linear_counts(case, control, n, rep):
    op, y0, t, P = _problem("linear", case)
    run = linear_twin(op, y0, [t], n, streams("twin-linear", case.name, n, rep), rates="ignore-a" if control else "exact")
    return run.counts[-1], P


def _semilinear_counts(case, control, n, rep):
    """``control``: False, "euler" (first-order switching) or "frozen" (moving agents do not jump)."""
    model, y1, y2, t, dt, P = _problem("semilinear", case)
    run = semilinear_twin(model, y1, y2, [t], dt, n, streams("twin-semilinear", case.name, n, rep), scheme="lie",
                          switching="euler" if control == "euler" else "exact", jumps=control != "frozen")
    return np.concatenate([run.counts[-1], run.stopped[-1]]), P


def _law(counts_fn, case, control) -> Outcome:
    counts, P = counts_fn(case, control, 100_000, 0)
    return chi2_outcome(counts, P, {"L1_iid_mean": float(binomial_mad(100_000, P).sum() / 1e5)})


def _rate(counts_fn, case, control) -> Outcome:
    errs = []
    for n in NS:
        runs = [counts_fn(case, control, n, r) for r in range(REPS)]
        errs.append(float(np.mean([l1_distance(c, P) for c, P in runs])))
    P = runs[0][1]
    iid = [float(binomial_mad(n, P).sum() / n) for n in NS]
    return Outcome(loglog_slope(NS, errs), BAND, {"N": list(NS), "mean_L1": errs, "iid_mean_L1": iid, "reps": REPS,
                                           **slope_test(NS, errs, -0.5)})


LIN = dict(title="The lattice twin's law is the linear grid model exp(-t A_a^b) y0",
           hypotheses=("a, b > 0", "y0 >= 0 with integral 1"), assumptions=(), spaces=("euclidean", "heisenberg"),
           statistical=True)


@register("eq:Mainsysan", "particles-lattice-twin-law", **LIN, sense=">=",
          statement="Agents jumping i -> j at rate K_ij a_i / w_i from w y0 are at node i at time t with probability "
                    "w_i (exp(-t A_a^b) y0)_i: 10^5 agents' node counts pass a chi^2 test at level alpha (a = b = 1/f).",
          quantity="chi^2 p-value of the twin's node counts against the grid's node masses",
          control="jump rates K_ij / w_i (the chain of A_1^b, which ignores a)")
def twin_linear_law(case: Case, control: bool) -> Outcome:
    return _law(_linear_counts, case, control)


@register("eq:Mainsysan", "particles-lattice-twin-rate", **LIN, sense="in",
          statement="The twin's histogram error against the grid solution falls like N^(-1/2): the slope of the mean L1 "
                    "error over N = 1000 .. 64000 lies in [-0.6, -0.4].",
          quantity="fitted slope of log mean L1 error against log N",
          control="jump rates K_ij / w_i: the error stalls at the bias, slope near 0")
def twin_linear_rate(case: Case, control: bool) -> Outcome:
    return _rate(_linear_counts, case, control)


SEMI = dict(title="The lattice twin's law is the split semilinear grid model of eq. (clpPDEdsicon)",
            hypotheses=("r_1, r_2 one-sided, bounded on the orbit", "y0 >= 0 with total mass 1"), assumptions=(),
            spaces=("euclidean", "heisenberg"), statistical=True)


@register("eq:clpPDEdsicon", "particles-lattice-twin-law", **SEMI, sense=">=",
          statement="Agents that jump with the chain of A_1^1 while moving and switch with the per-node fractions of "
                    "the exact reaction step have, per node and state, the law (w y_1, w y_2) of the Lie-split grid "
                    "solution: 10^5 agents pass a chi^2 test at level alpha.",
          quantity="chi^2 p-value of the (node, state) counts against the grid's masses",
          control="switching with the first-order probabilities F_i(y_2) dt instead of the exact fractions")
def twin_semilinear_law(case: Case, control: bool) -> Outcome:
    return _law(_semilinear_counts, case, "euler" if control else False)


@register("eq:clpPDEdsicon", "particles-lattice-twin-rate", **SEMI, sense="in",
          statement="The semilinear twin's (node, state) histogram error against the grid solution falls like N^(-1/2): "
                    "the slope over N = 1000 .. 64000 lies in [-0.6, -0.4].",
          quantity="fitted slope of log mean L1 error against log N",
          control="moving agents that do not jump (the chain of A_1^1 dropped): the error stalls at the bias")
def twin_semilinear_rate(case: Case, control: bool) -> Outcome:
    return _rate(_semilinear_counts, case, "frozen" if control else False)
