"""Structure-preserving time stepping of the closed loop eq. (clpPDEdsicon).

Strang splitting  R(dt/2) D(dt) R(dt/2)  (second order), or Lie splitting R(dt) D(dt):

* D(t): y_1 <- exp(-t A) y_1 by :func:`repro.grid.stepping.exp_step` (uniformization: exact
  positivity, mass to rounding); y_2 is stopped and does not move.
* R(t): the reaction, per node.  y_1 + y_2 is constant at each node and, for one-sided r_i,
  the distance u = |y_2 - y^d| solves u' = -rho(u)(s + u) (see :mod:`.reactions`), which is
  solved exactly (closed form for the paper's r_i).  The amount switched, d = u_0 - u(t) >= 0,
  is moved between y_1 and y_2 and clipped to the available mass, so y_1, y_2 >= 0 exactly,
  y_2 moves monotonically towards y^d and never crosses it, and y_1 + y_2 is kept to rounding.
  Reactions that are not one-sided (negative controls) fall back to adaptive Dormand-Prince on y_2, with no such
  guarantee.

Consecutive half reactions are merged (the exact reaction flow is a semigroup).
:func:`explicit_euler_step` is the naive stepper used as a negative control: at k = 500 it
overshoots y^d.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import ceil

import numpy as np

from ..errors import (
    ReproInputError,
    as_float_array,
    require_choice,
    require_memory,
    require_positive_scalar,
    require_steps,
    require_time_steps,
    require_unit_mass,
)
from ..grid.stepping import exp_step
from ..timegrid import time_grid
from .model import ClosedLoop
from .reactions import pair_flow

SCHEMES = ("strang", "lie", "euler")


def _state(model: ClosedLoop, y1, y2) -> tuple[np.ndarray, np.ndarray]:
    y1 = as_float_array("y_1", y1, (model.n,)).copy()
    y2 = as_float_array("y_2", y2, (model.n,)).copy()
    return y1, y2


def reaction_flow(model: ClosedLoop, y1: np.ndarray, y2: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """R(t): the per-node reaction y_1' = -q, y_2' = q, q = F_1(y_2) y_1 - F_2(y_2) y_2, over time t."""
    y1, y2 = np.array(y1, dtype=np.float64), np.array(y2, dtype=np.float64)
    if t <= 0:
        return y1, y2
    if not model.one_sided:
        return _pair_reaction(model, y1, y2, t)
    yd = model.yd
    dn = np.flatnonzero(y2 < yd)  # deficit nodes: r_1 acts, r_2 = 0
    ex = np.flatnonzero(y2 > yd)  # excess nodes: r_2 acts, r_1 = 0
    if dn.size:
        u0 = yd[dn] - y2[dn]
        u = model.r1.distance_flow(u0, y1[dn] - u0, t)
        d = np.minimum(u0 - u, y1[dn])
        y2[dn] += d
        y1[dn] -= d
    if ex.size:
        u0 = y2[ex] - yd[ex]
        u = model.r2.distance_flow(u0, yd[ex], t)
        d = np.minimum(u0 - u, y2[ex])
        y2[ex] -= d
        y1[ex] += d
    return y1, y2


def _pair_reaction(model: ClosedLoop, y1: np.ndarray, y2: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-node adaptive Dormand-Prince for y_2' = r_1(z)(m - y_2) - r_2(z) y_2, m = y_1 + y_2 (any r_i)."""
    return pair_flow(model.r1, model.r2, y1, y2, model.yd, t)


def diffusion_flow(model: ClosedLoop, y1: np.ndarray, t: float) -> np.ndarray:
    """D(t): y_1 <- exp(-t A) y_1 (exact positivity, mass to rounding)."""
    return exp_step(model.operator, y1, t)


class NonFiniteState(ArithmeticError):
    """The explicit Euler control stepper blew up (its state is no longer finite)."""


def explicit_euler_step(model: ClosedLoop, y1: np.ndarray, y2: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """y <- y + dt * rhs(y): the naive stepper (a negative control; not positivity preserving)."""
    with np.errstate(over="ignore", invalid="ignore"):
        q = model.F1(y2) * y1 - model.F2(y2) * y2
        z1 = y1 + dt * (-(model.operator.matrix @ y1) - q)
        z2 = y2 + dt * q
    if not (np.all(np.isfinite(z1)) and np.all(np.isfinite(z2))):
        raise NonFiniteState("explicit Euler produced non-finite values")
    return z1, z2


def _advance(model: ClosedLoop, y1, y2, t: float, nsteps: int, scheme: str):
    h = t / nsteps
    if scheme == "euler":
        for _ in range(nsteps):
            y1, y2 = explicit_euler_step(model, y1, y2, h)
        return y1, y2
    if scheme == "lie":
        for _ in range(nsteps):
            y1, y2 = reaction_flow(model, y1, y2, h)
            y1 = diffusion_flow(model, y1, h)
        return y1, y2
    y1, y2 = reaction_flow(model, y1, y2, 0.5 * h)
    for j in range(nsteps):
        y1 = diffusion_flow(model, y1, h)
        y1, y2 = reaction_flow(model, y1, y2, h if j < nsteps - 1 else 0.5 * h)
    return y1, y2


@dataclass(frozen=True)
class Trajectory:
    """Recorded states: times t (k,), y1 and y2 (k, n).  ``complete`` is False when the
    explicit Euler control blew up and the records stop at the last finite state."""

    t: np.ndarray
    y1: np.ndarray
    y2: np.ndarray
    complete: bool = True

    @property
    def final(self) -> tuple[np.ndarray, np.ndarray]:
        return self.y1[-1], self.y2[-1]


def solve(model: ClosedLoop, y1_0, y2_0, times, dt: float, scheme: str = "strang") -> Trajectory:
    """Integrate eq. clpPDEdsicon from (y1_0, y2_0) and record the state at ``times``.

    ``times`` is a final time or an increasing array starting at t >= 0 (the state at 0 is the
    initial one); between records the step is the largest one <= ``dt`` that fits exactly.
    Only the explicit Euler control can blow up; its records then stop at the last finite state.
    """
    require_choice("time scheme", scheme, SCHEMES)
    dt = require_positive_scalar("dt", dt)
    ts = time_grid(times, "times", strict=True)
    y1, y2 = _state(model, y1_0, y2_0)
    if y1.min() < 0 or y2.min() < 0:
        raise ReproInputError("initial densities y_1, y_2 must be nonnegative")
    if model.unit_mass:  # the equilibrium (0, y^d) has mass 1, and the loop keeps the mass
        require_unit_mass("the initial state y_1 + y_2", model.mass(y1, y2), rtol=1e-8, what="the grid")
    # the steps of every record interval (the largest step <= dt that fits), counted before any is taken
    nsteps = float(ts.size) + float(ts[-1]) / dt  # a Python float: inf, not an error, when it overflows
    require_time_steps(f"solve: times up to {float(ts[-1]):g} with dt = {dt:g}", nsteps, "take a larger dt")
    require_steps(
        f"solve: times up to {float(ts[-1]):g} with dt = {dt:g} on {model.n} nodes",
        nsteps * model.n,
        "take a larger dt or a coarser grid",
        unit="node-steps",
    )
    require_memory(
        f"solve: {ts.size} records of the {model.n}-node state", 16.0 * ts.size * model.n, "record fewer times"
    )
    out1, out2, now = [], [], 0.0
    for t in ts:
        span = float(t - now)
        if span > 0:
            try:
                y1, y2 = _advance(model, y1, y2, span, max(1, int(ceil(span / dt * (1 - 1e-12)))), scheme)
            except NonFiniteState:
                k = len(out1)
                return Trajectory(ts[:k].copy(), np.array(out1), np.array(out2), complete=False)
        now = float(t)
        out1.append(y1.copy())
        out2.append(y2.copy())
    return Trajectory(ts.copy(), np.array(out1), np.array(out2))
