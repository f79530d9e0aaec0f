"""Section III statements on particles (the reflected SDE of eq. SDEhol), beside their grid checks.

* CorIIhol, mass: the number of agents in Omega is conserved (exactly: reflection keeps every
  agent in the box).
* CorIIhol, L^inf bound (a = b = 1): agents started uniform, y0 = 1/|Omega| = M, never pile up
  above M: every cell count n_i of an 8^3 histogram at every time is consistent with
  n_i ~ Bin(N, p_i), p_i <= M w_i (smallest upper-tail p-value >= alpha() / (cells x times)).
* thm:stablin, L1 decay: from a concentrated start the histogram L1 distance to the target f
  decays to the sampling floor, the L1 of N i.i.d. draws from f (z-score of L1(T) against the
  floor's mean and spread <= the one-sided normal quantile at alpha()).

The last two are in the registry's statistical family (level alpha(), ``theorems.registry``).
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from repro.particles.coefficients import CosineTarget
from repro.particles.ensemble import l1_distance, sampling_floor
from repro.particles.sde import SDEConfig, simulate

from .cases import Case
from .particles_common import alpha, box_cells, box_masses, kept, uniform_start
from .registry import Outcome, register


@register("CorIIhol", "particles-mass", title="The SDE conserves the number of agents in Omega",
          statement="With reflection at the faces no agent leaves the box: the fraction of the 10^4 agents inside "
                    "Omega is 1 at every snapshot (exactly; there is no statistical tolerance).",
          hypotheses=("zero flux (reflecting boundary)",), assumptions=("asmp1",), spaces=("euclidean", "heisenberg"),
          sense="<=", quantity="max over snapshots of |#{agents in Omega} / N - 1|",
          control="an absorbing boundary (agents that reach a face are removed): the particle twin of a leaky boundary")
def particles_mass(case: Case, control: bool) -> Outcome:
    space = case.space
    N = 10_000
    st, x0 = uniform_start(case, "mass", N)
    run = simulate(space, x0, [0.1, 0.2, 0.4], SDEConfig(dt=2e-3, boundary="absorb" if control else "conormal"), None, st)
    inside = [float(kept(space, run, s).sum()) / N for s in range(len(run.times))]
    return Outcome(max(abs(v - 1.0) for v in inside), 0.0, {"fraction_inside": inside, "N": N})


@register("CorIIhol", "particles-linf", title="For a = b = 1 the SDE keeps the density below its initial bound",
          statement="With a = b = 1, agents started uniform (y0 = M = 1/|Omega|) stay below density M: at t = 0.25, 0.5, 1 "
                    "every cell count of an 8^3 histogram of 40000 agents is consistent with Bin(N, M w_i) from above "
                    "(Bonferroni over cells and times at level alpha).",
          hypotheses=("a = b = 1", "||y0||_inf <= M"), assumptions=("asmp1",), spaces=("euclidean", "heisenberg"),
          sense=">=", statistical=True, quantity="min over cells and times of P(Bin(N, M w_i) >= n_i), times cells x times",
          control="a = b = 1/f with f = (1 + 0.6 cos cos)/|Omega| (law b = a): the density rises towards max f = 1.6 M")
def particles_linf(case: Case, control: bool) -> Outcome:
    space = case.space
    N = 40_000
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0)) if control else None
    D = 1.0 / space.volume if control else 1.0
    st, x0 = uniform_start(case, "linf", N)
    times = [0.25, 0.5, 1.0]
    run = simulate(space, x0, times, SDEConfig(dt=2e-3, D=D), target, st)
    cells = box_cells(space)
    pmax = cells.volumes / space.volume
    worst, at, excess = 1.0, None, -1.0
    for s in range(len(times)):
        n = cells.counts(run.positions[s])
        tail = stats.binom.sf(n - 1, N, pmax)  # P(Bin >= n)
        excess = max(excess, float(np.max(n / (N * pmax) - 1.0)))
        i = int(np.argmin(tail))
        if tail[i] < worst:
            worst, at = float(tail[i]), (float(times[s]), i, int(n[i]), float(N * pmax[i]))
    tests = cells.n * len(times)
    # p-value: the Bonferroni-adjusted smallest tail; effect size: the largest relative excess over M
    return Outcome(worst * tests, alpha(), {"min_tail": worst, "tests": tests, "worst (t, cell, count, bound*N)": at, "N": N,
                                            "p_value": min(1.0, worst * tests), "effect_size": excess})


@register("thm:stablin", "particles-L1-decay", title="The SDE histogram converges to the target f",
          statement="With u = 0, v = D/f (b = a) for f = (1 + 0.6 cos(pi x1/L1) cos(pi x2/L2))/|Omega|, 10000 agents "
                    "started uniform on {x1 < lo1 + L1/4, x2 < lo2 + L2/4} approach f: the L1 distance of their 8^3 histogram to f decays "
                    "and at T is at the sampling floor (its z-score against the floor of 10000 i.i.d. draws from f is "
                    "below the one-sided normal quantile at alpha).",
          hypotheses=("f >= c > 0", "bracket generating fields", "asmp1"), assumptions=("asmp1", "chow"),
          spaces=("euclidean", "heisenberg"), sense="<=", statistical=True,
          quantity="(L1(T) - mean floor) / sd floor",
          control="only X_1 is driven (its brackets do not span): the x2-distribution never changes")
def particles_L1_decay(case: Case, control: bool) -> Outcome:
    space = case.space
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0))
    N = 10_000
    st, x0 = uniform_start(case, "L1-decay", N)
    lo = np.asarray(space.lo)
    x0[:, :2] = lo[:2] + (x0[:, :2] - lo[:2]) / 4.0
    T = 0.64 if case.name == "euclidean" else 4.8
    times = [T / 8, T / 4, T / 2, T]
    cfg = SDEConfig(dt=2e-3, D=1.0 / space.volume, fields="first" if control else "all")
    run = simulate(space, x0, times, cfg, target, st)
    cells, p = box_masses(space, target)
    L1 = [l1_distance(cells.counts(run.positions[s]), p) for s in range(len(times))]
    fl = sampling_floor(p, N, st.generator("floor"), reps=400)
    z = (L1[-1] - fl.mean) / fl.sd
    # p-value: the normal tail of z; effect size: the relative excess of L1(T) over the floor's mean
    return Outcome(z, float(stats.norm.isf(alpha())), {"times": times, "L1": L1, "floor_mean": fl.mean, "floor_sd": fl.sd,
                                                      "N": N, "dt": cfg.dt, "p_value": float(stats.norm.sf(z)),
                                                      "effect_size": float(L1[-1] / fl.mean - 1.0)})
