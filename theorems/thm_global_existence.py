"""Theorem "global existence and uniqueness" (unlabeled; stable name thm:global-existence): for
y^0 in L^inf the closed loop eq. clpPDEdsicon has a unique global mild solution.

* ``picard-contraction``: the Picard map Gamma of the proof (eq. eq12; a_i = F_i(v_2) in
  eq. vareq1, applied exactly piece by piece on 8 pieces) is a contraction on a short interval.
  Its Lipschitz constant L(T) on C([0,T]; L^2 x L^2) is estimated from below by perturbations
  v_2 + delta p (random, one-signed; delta = 1e-3 and 1e-6 of max y^d) around v_2 = y_2^0, at
  T = T* {4, 2, 1, 1/2} with T* = 1/(K ||y^0||_inf + 2c) from the proof's constants (K the
  Lipschitz constant and c the bound of r_i).  Measured: L(T*/2) (< 1); reported: L(T) and the
  fitted exponent of L ~ T^q (the proof gives q = 1).  Inputs put y_2 = y^d on a random node set.
  Control: r_i = min(k sqrt|z|, beta), bounded but not Lipschitz at 0.
* ``dt-order``: Strang solutions with dt = T/8 ... T/64 (T = min(4 / max A_ii, 0.02)) form a Cauchy
  sequence at the scheme's order: fitted order of successive differences in C([0,T]; L^2) in
  [1.8, 2.2].  Control: Lie splitting (first order) measured the same way.
* ``h-order``: on the case's refinements, functionals of y(T) (||y - y^d||_1, int y_1, the first
  moments of y_1 and int u_1 y_2; T = 0.05, a smooth target with a zero region) converge: observed
  order p = log(d_1/d_2)/log(h_1/h_2) of the vector of functionals from the three finest levels >= 0.75
  (per-functional orders reported; a single functional can change sign between levels; the coarse
  SO(3) levels 4, 6, 8 are pre-asymptotic, with p ~ 0.9).
  Control: conductances scaled by 1/4 on the middle of the three levels (no common limit).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from hypothesis import strategies as st

from repro.grid.norms import sup_norm
from repro.numerics import loglog_slope
from repro.semilinear.linear_nonauto import picard_map
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import PaperLinear, SquareRoot
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import ReactionSpec, SplitSpec, TargetSpec, closed_loop_inputs, reactions, realize, targets
from .strategies import DensitySpec, densities, explore, unit_floats

LABEL = "thm:global-existence"
TITLE = "Global existence and uniqueness of the mild solution"
H = ("y^0 in L^inf", "r_i bounded and globally Lipschitz (eq. reacp)", "asmp2")
PIECES = 8


def _at_target_inputs():
    sp = st.builds(SplitSpec, density=densities(), kind=st.just("at-target"), theta=unit_floats(), seed=st.integers(0, 2**32 - 1))
    return st.tuples(targets(), sp, reactions(5.0, 50.0, kinds=("linear",)))


def picard_lipschitz(model: ClosedLoop, y1, y2, T: float, seed: int) -> float:
    """Lower estimate of the Lipschitz constant of Gamma on [0, T] (perturbations of v_2 around y_2^0)."""
    g = model.graph
    tg = np.linspace(0.0, T, PIECES + 1)
    v2 = np.repeat(y2[None, :], tg.size, axis=0)
    base1, base2 = picard_map(model, y1, y2, tg, v2)
    rng = np.random.default_rng(seed)
    p = rng.standard_normal(v2.shape)
    worst = 0.0
    for direction in (p, np.abs(p), -np.abs(p)):
        for delta in (1e-3, 1e-6):
            dv = delta * model.yd.max() * direction / np.abs(direction).max()
            w = np.maximum(v2 + dv, 0.0) if direction is not p else v2 + dv
            w1, w2 = picard_map(model, y1, y2, tg, w, method="expm_multiply")
            b1, b2 = base1, base2
            den = sup_norm(g, np.zeros_like(w), w - v2)
            if den > 0:  # a one-signed perturbation can vanish where it is clipped at 0
                worst = max(worst, sup_norm(g, w1 - b1, w2 - b2) / den)
    return worst


@register(LABEL, "picard-contraction", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="<=",
          statement="The Picard map Gamma of the existence proof is a contraction on C([0,T]; L^2 x L^2) for T small enough.",
          quantity="max over drawn inputs of the estimated Lipschitz constant of Gamma at T = T*/2, "
                   "T* = 1/(K ||y^0||_inf + 2c)",
          control="r_i = min(k sqrt|z|, beta) (bounded, not Lipschitz at 0)")
def picard_contraction(case: Case, control: bool) -> Outcome:
    g = case.graph
    rows = []

    def measure(x):
        model, y1, y2 = realize(g, x)
        K = max(model.r1.lipschitz, model.r2.lipschitz)
        c = model.rate_bound
        Tstar = 1.0 / (K * max(y1.max(), y2.max()) + 2.0 * c)
        if control:
            model = ClosedLoop(g, model.yd, SquareRoot("left", model.r1.lipschitz, model.r1.bound),
                               SquareRoot("right", model.r2.lipschitz, model.r2.bound))
        Ts = [4 * Tstar, 2 * Tstar, Tstar, 0.5 * Tstar]
        L = [picard_lipschitz(model, y1, y2, T, x[1].seed) for T in Ts]
        rows.append({"T": Ts, "L": L, "exponent_q": loglog_slope(Ts, L), "K": K, "c": c})
        return L[-1]

    # the control's counterexample: half the nodes exactly at y^d (z = 0, where sqrt is not Lipschitz)
    at_target = (TargetSpec(3, 2, 0.3), SplitSpec(DensitySpec("smooth", 0, (0.5, 0.5, 0.5), 0.4), "at-target", 0.4, 1),
                 ReactionSpec("linear", 20.0, 20.0, 5.0, 5.0))
    ex = explore(_at_target_inputs(), measure, examples=3, explicit=(at_target,) if control else ())
    return Outcome(ex.worst, 1.0, {"runs": rows, "worst_example": repr(ex.example)})


@register(LABEL, "dt-order", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense="in",
          statement="The Strang solutions for dt -> 0 converge to one solution at order 2 (uniqueness up to the measured order).",
          quantity="fitted order of sup_t ||y_dt - y_dt/2||_{L^2 x L^2} over dt = T/8, T/16, T/32 (T = min(4 / max A_ii, 0.02)), "
                   "worst over drawn inputs (inputs whose solutions agree to rounding at every dt are reported, not fitted)",
          control="Lie splitting (first order) measured the same way")
def dt_order(case: Case, control: bool) -> Outcome:
    g = case.graph
    rows = []

    def measure(x):
        model, y1, y2 = realize(g, x)
        T = min(4.0 / model.operator.rate, 0.02)
        levels = (8, 16, 32, 64)
        sols = [solve(model, y1, y2, np.linspace(0.0, T, 5), T / N, scheme="lie" if control else "strang") for N in levels]
        d = [sup_norm(g, a.y1 - b.y1, a.y2 - b.y2) for a, b in zip(sols[:-1], sols[1:])]
        if d[0] <= 1e-11 * sup_norm(g, sols[-1].y1, sols[-1].y2):  # every dt gives the same state to rounding
            rows.append({"differences": d, "order": None, "resolved_to_rounding": True})
            return 0.0
        order = loglog_slope([T / N for N in levels[:-1]], d)
        rows.append({"differences": d, "order": order, "resolved_to_rounding": False})
        return abs(order - 2.0)

    ex = explore(closed_loop_inputs(5.0, 50.0), measure, examples=3)
    informative = [r for r in rows if r["order"] is not None]
    worst = max(informative, key=lambda r: abs(r["order"] - 2.0)) if informative else {"order": float("nan")}
    return Outcome(worst["order"], (1.8, 2.2), {"runs": rows, "worst_example": repr(ex.example)})


#: the bumps of y^d and the Gaussian of y^0 sit at the finest grid's nodes nearest these points
_CENTRES = (np.array([0.3, 0.4, 0.5, 0.5]), np.array([0.75, 0.7, 0.6, 0.5]), np.array([0.6, 0.3, 0.4, 0.5]))


def _bump(u: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    return np.maximum(1.0 - np.sum((u - center) ** 2, axis=1) / radius**2, 0.0) ** 2


@lru_cache(maxsize=32)
def level_functionals(case: Case, res: int, seed: int, k: float, scale: float) -> tuple[float, tuple[float, ...]]:
    """(h, Q) on the refinement ``res`` with conductances times ``scale``:
    Q = (||y(T) - y^d||_1, int y_1, int u_1 y_1, int u_2 y_1, int u_1 y_2) at T = 0.05, for y^d = two smooth
    bumps (zero elsewhere) and y^0 a Gaussian, centred near fixed nodes of the finest grid (shifted by
    0.05 N(0, 1) per drawn seed).  Cached: the control reuses the check's unscaled levels."""
    ref = case.grid(case.refinements[-1]).points
    lo, hi = ref.min(axis=0), ref.max(axis=0)
    d = ref.shape[1]
    rng = np.random.default_rng(seed)
    uref = (ref - lo) / np.where(hi > lo, hi - lo, 1.0)
    near = [uref[np.argmin(np.sum((uref - p[:d]) ** 2, axis=1))] for p in _CENTRES]  # nodes of the finest grid
    c1, c2, c0 = (c + 0.05 * rng.standard_normal(d) for c in near)
    g = case.grid(res)
    if scale != 1.0:
        g = g.with_conductances(g.C * scale)
    u = (g.points - lo) / np.where(hi > lo, hi - lo, 1.0)
    yd = _bump(u, c1, 0.35) + _bump(u, c2, 0.25)
    y = np.exp(-np.sum((u - c0) ** 2, axis=1) / 0.08)
    model = ClosedLoop(g, yd / g.integrate(yd), PaperLinear("left", k, 10 * k), PaperLinear("right", k, 10 * k))
    y = y / g.integrate(y)
    a, b = solve(model, 0.5 * y, 0.5 * y, [0.05], 0.05 / 8).final
    Q = (model.distance(a, b), g.integrate(a), g.integrate(a * u[:, 0]), g.integrate(a * u[:, 1]), g.integrate(b * u[:, 0]))
    return (g.total_volume / g.n) ** (1.0 / d), Q


@register(LABEL, "h-order", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="The grid solutions converge under refinement (uniqueness of the limit up to the measured order in h).",
          quantity="observed order p = log(d_1/d_2)/log(h_1/h_2) of the vector of functionals, three finest refinements",
          control="conductances scaled by 1/4 on the middle refinement (an inconsistent sequence: no common limit)")
def h_order(case: Case, control: bool) -> Outcome:
    rows = []

    def measure(x):
        seed, k = x
        levels = case.refinements[-3:]
        runs = [level_functionals(case, r, seed, k, 0.25 if control and j == 1 else 1.0) for j, r in enumerate(levels)]
        h, Q = np.array([r[0] for r in runs]), np.array([r[1] for r in runs])
        d1, d2 = np.linalg.norm(Q[0] - Q[1]), np.linalg.norm(Q[1] - Q[2])
        p = float(np.log(d1 / d2) / np.log(h[0] / h[1]))
        each = np.log(np.abs(Q[0] - Q[1]) / np.abs(Q[1] - Q[2])) / np.log(h[0] / h[1])
        rows.append({"h": h.tolist(), "Q": Q.tolist(), "order": p, "orders_per_functional": each.tolist()})
        return p

    ex = explore(st.tuples(st.integers(0, 2**32 - 1), unit_floats(5.0, 20.0)), measure, examples=1, sense=">=")
    return Outcome(ex.worst, 0.75, {"runs": rows, "worst_example": repr(ex.example)})
