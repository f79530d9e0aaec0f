"""One validator for every list of times the solvers take.

Two kinds of time lists, with different rules:

* **Record times** of the particle solvers (``repro.particles.sde.simulate``, ``.hybrid``,
  ``.lattice_twin``): *non-decreasing*.  The state is copied out at each requested time, so a
  repeated time is a repeated copy, which is harmless.
* **Partitions** and the record times of the PDE solvers (``repro.semilinear``: the knots of a
  piecewise-constant coefficient, the Picard time grid, the records of ``solve``,
  ``solve_coupled``, ``solve_forced``): *strictly increasing*.  Knots and Picard grids cut
  [0, T] into pieces that must have positive length, and ``solve_coupled`` records once per
  distinct time, so a repeated time would lose a record; ``solve`` follows the same rule so
  that the PDE layer has one.
"""

from __future__ import annotations

import numpy as np

from .errors import ReproInputError, as_float_array, require_time_steps


def time_grid(times, name: str = "times", *, strict: bool, nonnegative: bool = True, start: float | None = None,
              min_size: int = 1) -> np.ndarray:
    """``times`` as a 1-d float64 array, checked: at least ``min_size`` entries, >= 0 (``nonnegative``),
    first entry ``start`` (if given), strictly increasing (``strict``) or non-decreasing."""
    ts = np.atleast_1d(as_float_array(name, times))
    order = "increasing" if strict else "non-decreasing"
    rules = [f"a non-empty {order} array" if min_size <= 1 else f"an {order} array of at least {min_size} times"]
    if nonnegative:
        rules.append("of times >= 0")
    if start is not None:
        rules.append(f"starting at {start:g}")
    steps = np.diff(ts) if ts.ndim == 1 else np.zeros(0)
    bad = (ts.ndim != 1 or ts.size < max(min_size, 1) or (nonnegative and ts[0] < 0)
           or (start is not None and ts[0] != start) or bool(np.any(steps <= 0 if strict else steps < 0)))
    if bad:
        raise ReproInputError(f"{name} must be {' '.join(rules)}; got {np.array2string(ts, threshold=8)}")
    return ts


def whole_steps(times: np.ndarray, dt: float, name: str = "snapshot time") -> list[int]:
    """The number of steps dt to each time; a time that is not a whole number of steps is an error, and
    so is a last time of more than REPRO_MAX_TIME_STEPS steps (checked before anything is counted)."""
    ts = np.asarray(times, dtype=np.float64)
    if ts.size:
        last = float(np.max(np.abs(ts))) / dt  # a Python float: inf, not an error, when it overflows
        require_time_steps(f"{name} = {float(np.max(ts)):g} with dt = {dt:g}", last,
                           "take a shorter horizon or a larger dt")
    out = []
    for t in ts:
        n = int(round(t / dt))
        if n < 0 or abs(n * dt - t) > 1e-9 * max(1.0, abs(t)):
            raise ReproInputError(f"{name} = {t:g} is not a whole number of steps dt = {dt:g}")
        out.append(n)
    return out


__all__ = ["time_grid", "whole_steps"]
