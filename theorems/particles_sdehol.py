"""eq. (SDEhol) on particles: the stationary law of the reflected Stratonovich SDE.

The forward equation of eq. (SDEhol) with u = 0 and v = D / f is y_t = -D^2 A_a^a y (a = 1/f)
with zero flux, whose equilibrium is f.  Three particle statements:

* a = b = 1 (f = 1): the uniform law is stationary; it is reached only with the conormal
  reflection (the zero-flux condition), not with the paper's normal n;
* v = D / f for a smooth f bounded below: f is stationary under the Stratonovich reading;
  the Ito reading settles to f^2 / int f^2 instead;
* the discontinuous Brockett target of Section V (slow): with the ball surfaces handled
  exactly (``scheme="exact"``, see ``repro.particles.sde``), y^d is stationary.

Each runs agents from the claimed stationary law (sampled exactly) for a time T of several
relaxation times and tests the histogram on an 8^3 grid of cells with Pearson's chi^2 at level
ALPHA (``theorems.particles_common``).  A law that is not stationary drifts away and is rejected.
"""

from __future__ import annotations

import numpy as np

from repro.particles.coefficients import CosineTarget, So3DiagonalTarget, sample
from repro.particles.ensemble import chi2_test, l1_distance, sampling_floor
from repro.particles.sde import SDEConfig, simulate
from repro.spaces import EuclideanBox, HeisenbergBox
from repro.targets import brockett_balls

from .cases import Case
from .particles_common import ALPHA, box_masses, streams, uniform_start
from .registry import Outcome, register

LABEL = "eq:SDEhol"
TITLE = "The reflected Stratonovich SDE has the equilibrium of its forward equation as stationary law"
H = ("u = 0, v = D / f, f >= c > 0", "Stratonovich reading", "zero flux on the box faces", "asmp1")


def _chi2_outcome(space, target, run, extra: dict) -> Outcome:
    """Pearson's chi^2 of the 8^3 histogram at T against the cell masses of ``target`` (None: uniform)."""
    cells, p = box_masses(space, target)
    counts = cells.counts(run.positions[-1])
    chi = chi2_test(counts, p)
    n = run.n_agents
    fl = sampling_floor(p, n)
    return Outcome(chi.pvalue, ALPHA, {"chi2": chi.statistic, "dof": chi.dof, "N": n, "T": float(run.times[-1]),
                                       "L1": l1_distance(counts, p), "L1_floor": fl.mean, "alpha": ALPHA,
                                       "mirrors_per_step": run.stats["mirrors"] / max(run.stats["agent_steps"], 1),
                                       **extra})


def _from_target(space, st, target, N: int, T: float, **config):
    """N agents drawn from ``target`` (the claimed stationary law) and run to T with ``SDEConfig(**config)``."""
    x0 = sample(target, space, st.generator("x0"), N)
    return simulate(space, x0, [T], SDEConfig(**config), target, st)


@register(LABEL, "particles-stationary-uniform", title=TITLE, hypotheses=H[2:], assumptions=("asmp1",),
          spaces=("euclidean", "heisenberg"), sense=">=",
          statement="With a = b = 1 (u = 0, v = 1) and reflection along the conormal D n, D = sum X_i X_i^T, the "
                    "uniform law is stationary: 40000 agents started uniform are still uniform at T (chi^2 test of an "
                    "8^3 histogram at level ALPHA).",
          quantity="chi^2 p-value of the histogram at T against the uniform law",
          control="reflection along a direction other than the conormal: the paper's normal n (Heisenberg box); "
                  "n + e_{k+1}/2 (Euclidean box, whose conormal is n)")
def stationary_uniform(case: Case, control: bool) -> Outcome:
    space = case.space
    N, dt, T = 40_000, 2e-3, 1.0
    st, x0 = uniform_start(case, "stationary-uniform", N)
    boundary = ("normal" if isinstance(space, HeisenbergBox) else "tilted") if control else "conormal"
    run = simulate(space, x0, [T], SDEConfig(dt=dt, boundary=boundary), None, st)
    return _chi2_outcome(space, None, run, {"boundary": boundary, "dt": dt})


@register(LABEL, "particles-stationary-target", title=TITLE, hypotheses=H, assumptions=("asmp1",),
          spaces=("euclidean", "heisenberg", "so3"), sense=">=",
          statement="With u = 0 and v = D / f (b = a) for a smooth target f, read in the Stratonovich sense (Heun "
                    "evaluation of v), f is stationary: 20000 agents drawn from f still follow f at T (chi^2 test at "
                    "level ALPHA).  Boxes: f = (1 + 0.6 cos(pi x1/L1) cos(pi x2/L2)) / |Omega|, 8^3 histogram.  SO(3): "
                    "f = (A11^2 + A22^2 + A33^2 + 1/2) / (3/2) for Haar measure, histogram of A11^2 + A22^2 + A33^2 in 20 "
                    "bins against reference masses from 4 10^6 Haar draws weighted by f.",
          quantity="chi^2 p-value of the histogram at T against f",
          control="the Ito reading of v (v held at its start value): its stationary law is f^2 / int f^2")
def stationary_target(case: Case, control: bool) -> Outcome:
    space = case.space
    st = streams("stationary-target", case.name)
    if case.name == "so3":
        return _stationary_so3(space, st, control)
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0))
    N, dt, T = 20_000, 1e-3, 0.5
    scheme = "ito" if control else "heun"
    run = _from_target(space, st, target, N, T, dt=dt, D=1.0 / space.volume, scheme=scheme)
    return _chi2_outcome(space, target, run, {"scheme": scheme, "dt": dt})


def _stationary_so3(space, st, control: bool) -> Outcome:
    target = So3DiagonalTarget(0.5)
    N, dt, T = 20_000, 0.01, 1.0
    scheme = "ito" if control else "heun"
    run = _from_target(space, st, target, N, T, dt=dt, scheme=scheme)
    edges = np.linspace(0.0, 3.0, 21)
    stat = lambda A: A[:, 0] ** 2 + A[:, 4] ** 2 + A[:, 8] ** 2  # noqa: E731
    H = space.sample_uniform(st.generator("reference"), 4_000_000)
    p = np.histogram(stat(H), edges, weights=target(H))[0]
    p = p / p.sum()
    counts = np.histogram(stat(run.positions[-1]), edges)[0]
    chi = chi2_test(counts, p)
    return Outcome(chi.pvalue, ALPHA, {"chi2": chi.statistic, "dof": chi.dof, "N": N, "T": T, "dt": dt, "scheme": scheme,
                                       "alpha": ALPHA, "statistic": "A11^2 + A22^2 + A33^2, 20 bins"})


def paper_box(case: Case):
    """The Section V box [0, 100]^3 with the case's fields."""
    cls = HeisenbergBox if isinstance(case.space, HeisenbergBox) else EuclideanBox
    return cls(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))


@register(LABEL, "particles-stationary-brockett", title=TITLE, hypotheses=H[1:] + ("target discontinuous at the ball surfaces",),
          assumptions=("asmp1",), spaces=("euclidean", "heisenberg"), sense=">=", slow=True,
          statement="For the Section V target y^d = c (sum_i 1_{B_i} + 0.001) on [0, 100]^3 (eight balls of radius 12.5) "
                    "and v = D / y^d, with the ball surfaces crossed exactly (v constant on each piece of a step between "
                    "crossings, which leaves y^d dx invariant in the interior for every dt), y^d is stationary: 20000 "
                    "agents drawn from y^d still follow it at T (chi^2 of an 8^3 histogram at level ALPHA).  D makes "
                    "v = 1 inside the balls.",
          quantity="chi^2 p-value of the histogram at T against y^d",
          control="the Ito reading of v (v held at its start value over the step, blind to the surfaces)")
def stationary_brockett(case: Case, control: bool) -> Outcome:
    space = paper_box(case)
    st = streams("stationary-brockett", case.name)
    target = brockett_balls()
    D = target.c * (1.0 + target.floor)
    N, dt, T = 20_000, 0.02, 20.0
    scheme = "ito" if control else "exact"
    run = _from_target(space, st, target, N, T, dt=dt, D=D, scheme=scheme)
    inside = float(target.indicator(run.positions[-1]).mean())
    return _chi2_outcome(space, target, run, {"scheme": scheme, "dt": dt, "D": D, "ball_fraction": inside,
                                              "ball_fraction_target": float(target.c * target.support_volume),
                                              "surface_crossings_per_step": run.stats["surface_crossings"] / run.stats["agent_steps"],
                                              "clipped_steps": run.stats["clipped_steps"]})


