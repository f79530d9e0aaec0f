"""Remark rmk:noLaSa (difficulty with LaSalle's principle): A acts on y_1 only, so nothing
regularizes y_2; its trajectory need not be precompact in L^2 (not in a Sobolev space).

Discrete H^1 seminorm |u|_1 = (sum_{i<j} c_ij (u_i - u_j)^2)^(1/2) of A_1^1:
* ``no-decay``: for jump data, |y_2(T)|_1 / |y_2(0)|_1 >= 0.5 at T = 0.1 on every refinement
  (only the pointwise reaction changes y_2; it moves y_2 towards y^d, so over long times the
  seminorm tends to that of y^d, not to 0).  Control: the same measurement on y_1, whose jump
  the diffusion removes (the ratio falls like (h^2 / T)^{1/4} under refinement).
* ``refinement``: y_2(0) and y_1(0) both jump across the plane u_1 = 1/2 (y^d a smooth bump);
  at T = 0.1 the growth exponent s of |y_2(T)|_1 ~ h^{-s}, h = (|Omega|/n)^{1/d}, over the case's
  refinements is >= 0.25 (a jump in 3-d gives s = 1/2; a smooth field s = 0).  Control: the
  same measurement on y_1, which the diffusion smooths.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from repro.grid.operator import assemble
from repro.numerics import loglog_slope
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import PaperLinear
from repro.semilinear.solver import solve

from .cases import Case
from .registry import Outcome, register
from .semilinear_inputs import h1_seminorm

LABEL = "rmk:noLaSa"
TITLE = "No regularization of y_2: its H1 seminorm does not decay and grows under refinement"
H = ("r_i admissible (eq. reacp)", "asmp2")


@lru_cache(maxsize=16)
def _jump_run(case: Case, resolution: int) -> tuple[float, float, float, float, float]:
    """(h, |y_1(T)|_1, |y_2(T)|_1, |y_1(0)|_1, |y_2(0)|_1), T = 0.1, for the jump data on the grid
    of ``resolution``.

    Coordinates are scaled by the finest grid's bounding box (the same map on every level);
    y^d is a smooth bump about the finest grid's node nearest the middle (so every jump comes from
    the data), r_i = min(0.3 |z|, 100), dt = 0.05.
    The run is cached: the check and its control read the two components of the same run."""
    g = case.grid(resolution)
    ref = case.grid(case.refinements[-1]).points
    lo, hi = ref.min(axis=0), ref.max(axis=0)
    u = (g.points - lo) / np.where(hi > lo, hi - lo, 1.0)
    uref = (ref - lo) / np.where(hi > lo, hi - lo, 1.0)
    center = uref[np.argmin(np.sum((uref - 0.5) ** 2, axis=1))]  # the finest grid's node nearest the middle
    radius = 0.6 * np.sqrt(np.max(np.sum((uref - center) ** 2, axis=1)))
    yd = np.maximum(1.0 - np.sum((u - center) ** 2, axis=1) / radius**2, 0.0) ** 2
    left = (u[:, 0] < 0.5).astype(float)
    y2, y1 = 0.5 * left + 0.1, 0.5 * (1.0 - left) + 0.1
    mass = g.integrate(y1 + y2)
    model = ClosedLoop(g, yd / g.integrate(yd), PaperLinear("left", 0.3, 100.0), PaperLinear("right", 0.3, 100.0))
    tr = solve(model, y1 / mass, y2 / mass, [0.1], 0.05)
    op = assemble(g)
    h = (g.total_volume / g.n) ** (1.0 / u.shape[1])
    return h, h1_seminorm(op, tr.y1[-1]), h1_seminorm(op, tr.y2[-1]), h1_seminorm(op, y1 / mass), h1_seminorm(op, y2 / mass)


@register(LABEL, "no-decay", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="The H1 seminorm of y_2 does not decay in time: the jump of y_2(0) keeps its H1 seminorm, "
                    "|y_2(T)|_1 / |y_2(0)|_1 >= 0.5 on every refinement (only the pointwise reaction changes y_2).",
          quantity="min over the case's refinements of |y_2(T)|_1 / |y_2(0)|_1 at T = 0.1 (jump data)",
          control="the same measurement on y_1 (the diffusing component)")
def no_decay(case: Case, control: bool) -> Outcome:
    runs = [_jump_run(case, r) for r in case.refinements]
    ratio = [(r[1] / r[3]) if control else (r[2] / r[4]) for r in runs]
    return Outcome(float(min(ratio)), 0.5, {"ratios": ratio, "ratios_y1": [r[1] / r[3] for r in runs],
                                            "ratios_y2": [r[2] / r[4] for r in runs], "resolutions": list(case.refinements)})


@register(LABEL, "refinement", title=TITLE, hypotheses=H, assumptions=("asmp2",), sense=">=",
          statement="A jump in y_2(0) survives: |y_2(T)|_1 grows under refinement like h^{-s}, s > 0.",
          quantity="fitted exponent s of |y_2(T)|_1 ~ h^{-s} over the case's refinements (T = 0.1)",
          control="the same measurement on y_1 (smoothed by the diffusion)")
def refinement(case: Case, control: bool) -> Outcome:
    runs = [_jump_run(case, r) for r in case.refinements]
    h = np.array([r[0] for r in runs])
    v = np.array([r[1] if control else r[2] for r in runs])
    s = -loglog_slope(h, v)
    return Outcome(s, 0.25, {"h": h.tolist(), "h1": v.tolist(), "h1_y1": [r[1] for r in runs], "h1_y2": [r[2] for r in runs],
                             "resolutions": list(case.refinements)})
