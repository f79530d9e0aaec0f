"""The weak order in dt of the SDE stepper against the grid model (eq. SDEhol, Heun scheme).

Setting: the default Heisenberg box [0, 1]^2 x [0, 1/4]; u = 0, v = D/f (b = a) for the smooth
target f = (1 + cos(pi x1) cos(pi x2) / 2) / |Omega|, D = 1/|Omega|; agents drawn from f.  The
grid solution started from f is f for all t (A_a^b (1/a) = 0 exactly), and its observable
sum_i w_i f_i phi_i tends to int f phi = 1/8 for phi = cos(pi x1) cos(pi x2) as h -> 0.  The SDE
observable E phi(Z_T) at the fixed horizon T = 0.256 from N = 1.5 10^6 agents deviates by the
accumulated weak error of the step.  The error is fitted against dt = 0.032 .. 0.004 on a log-log
scale; its slope must lie in [0.6, 1.4] (weak order 1) and every error must exceed 3 Monte Carlo
standard deviations (else the fit would measure noise).

**Detectable effect.**  The Monte Carlo standard deviation of the fitted slope is
sigma_s = sqrt(sum_k w_k^2 (sd_k / e_k)^2) (delta method; w_k the least-squares weights of
log dt_k, e_k the errors, sd_k their standard deviations), recorded as ``slope_mc_sd``.  With
z = Phi^{-1}(1 - alpha()) the check fails with probability >= 1 - alpha() for a stepper whose
expected fitted slope lies outside [0.6 - z sigma_s, 1.4 + z sigma_s] (``detected_outside``):
with sigma_s = 0.037 and z = 4.0, a weak order off 1 by more than 0.4 + z sigma_s = 0.55 is
detected at the family's false-failure rate.  In the mean of the observable, each error
|E phi(Z_T) - int f phi| is measured to +- z sd_k = 1.6e-3 at that rate (``mean_resolution``),
against errors of 4.8e-3 (dt = 0.004) to 2.5e-2 (dt = 0.032).
The horizon was T = 1.024 with 10^6 agents (sigma_s = 0.048): the error at T = 0.256 is about
0.9 of the error at T = 1.024 (the start law f relaxes towards the stepper's invariant law), and
1.5 10^6 agents give a smaller sigma_s with a quarter of the steps per agent (3/8 of the work).
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from repro.grid.builders import heisenberg_lattice
from repro.numerics import loglog_slope
from repro.particles.coefficients import CosineTarget, sample
from repro.particles.sde import SDEConfig, simulate

from .cases import Case
from .particles_common import slope_test, streams
from .registry import Outcome, alpha, register

DTS = (0.032, 0.016, 0.008, 0.004)
BAND = (0.6, 1.4)
N, T = 1_500_000, 0.256


def slope_mc_sd(x, errors, sds) -> float:
    """Monte Carlo standard deviation of the least-squares slope of log errors on log x (delta method)."""
    lx = np.log(np.asarray(x, dtype=np.float64))
    w = (lx - lx.mean()) / np.sum((lx - lx.mean()) ** 2)
    return float(np.sqrt(np.sum(w**2 * (np.asarray(sds) / np.asarray(errors)) ** 2)))


@register("eq:SDEhol", "particles-weak-order", title="The exact-flow Heun stepper has weak order 1 against the grid model",
          statement="|E phi(Z_T) - int f phi| at T = 0.256 for the Heun stepper (v held at the Heun value, exact flows, "
                    "conormal reflection) falls like dt: the fitted slope over dt = 0.032, 0.016, 0.008, 0.004 lies in "
                    "[0.6, 1.4], with every error above 3 Monte Carlo standard deviations.",
          hypotheses=("f smooth, f >= c > 0", "Stratonovich reading"), assumptions=("asmp1",), spaces=("heisenberg",),
          sense="in", slow=True, statistical=True, quantity="fitted slope of log |error| against log dt",
          control="the Ito reading of v: its error tends to the f^2-bias, not to 0 (slope <= 0)")
def weak_order(case: Case, control: bool) -> Outcome:
    space = case.space
    target = CosineTarget(space.lo, space.hi, 0.5, (1, 1, 0))
    exact = 0.5 / 4.0  # int f cos(pi x1) cos(pi x2) over the box
    g = heisenberg_lattice(space, 1.0 / case.check_resolution)
    x1, x2 = g.points[:, 0], g.points[:, 1]
    h = 1.0 / case.check_resolution
    phi_cells = ((np.sin(np.pi * (x1 + h / 2)) - np.sin(np.pi * (x1 - h / 2))) / (np.pi * h)
                 * (np.sin(np.pi * (x2 + h / 2)) - np.sin(np.pi * (x2 - h / 2))) / (np.pi * h))
    f_nodes = target(g.points) / g.integrate(target(g.points))
    grid_value = g.integrate(f_nodes * phi_cells)
    errs, sds = [], []
    for dt in DTS:
        st = streams("weak-order", case.name, str(dt), "ito" if control else "heun")
        x0 = sample(target, space, st.generator("x0"), N)
        run = simulate(space, x0, [T], SDEConfig(dt=dt, D=1.0 / space.volume, scheme="ito" if control else "heun"),
                       target, st)
        X = run.positions[-1]
        phi = np.cos(np.pi * X[:, 0]) * np.cos(np.pi * X[:, 1])
        errs.append(abs(float(phi.mean()) - exact))
        sds.append(float(phi.std(ddof=1) / np.sqrt(N)))
    resolved = all(e > 3 * s for e, s in zip(errs, sds))
    order = loglog_slope(DTS, errs) if resolved else float("nan")
    sigma = slope_mc_sd(DTS, errs, sds)
    z = float(stats.norm.isf(alpha()))
    return Outcome(order, BAND, {"dt": list(DTS), "errors": errs, "mc_sd": sds, "all_errors_resolved": resolved,
                                 "exact": exact, "grid_value_h": grid_value, "N": N, "T": T, "slope_mc_sd": sigma,
                                 "z": z, "detected_outside": [BAND[0] - z * sigma, BAND[1] + z * sigma],
                                 "mean_resolution": [z * s for s in sds], **slope_test(DTS, errs, 1.0)})
