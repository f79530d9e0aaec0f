"""Section IV statements on particles: the hybrid switching diffusion with kernel feedback.

The particle system is eq. (litSDE2) with the rates q_i = r_i(rho~ - y^d) of Section V, rho~ the
bump-kernel estimate from the stopped agents (``repro.particles.hybrid``).  The theorems are about
the mean-field PDE (eq. clpPDEdsicon); the particle system follows it up to the kernel
estimate's noise and smoothing, so the tolerances below are stated as allowances for them.

Setting.  S^2 (the case's reference measure, total |S^2|), where asmp2(2) holds and the kernel
loses no mass at a boundary; the smooth target y^d = (1 + x_3/2)/|S^2|; N = 2000 agents, all moving and uniform at t = 0;
eps = 0.3 (about 45 neighbours per agent); r_i the paper's piecewise-linear rates with
k = 2000 |S^2| / (4 pi) (k max y^d dt = 0.48 whatever the normalization of the measure);
dt = 0.002; T = 2.4.  Histograms: 8 x 4 equal-area cells (the sampling floor of 2000 agents on
them is about 0.1).
thm:solpo is checked on the boxes, where a boundary can leak.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from repro.particles.ensemble import SphereCells, l1_distance, sampling_floor
from repro.particles.hybrid import HybridConfig, simulate_hybrid
from repro.semilinear.reactions import PaperLinear, TwoSided
from repro.targets import UnionTarget

from .cases import Case
from .particles_common import kept, streams, uniform_start
from .registry import Outcome, register

N, EPS, K, DT, T = 2000, 0.3, 2000.0, 2e-3, 2.4
TIMES = (0.3, 0.6, 1.2, 2.4)
#: declared allowances for the kernel estimate's noise (finite N at fixed eps)
MOVING_ALLOWANCE = 0.05
RESTART_ALLOWANCE = 0.25


def sphere_target(x: np.ndarray, volume: float) -> np.ndarray:
    return (1.0 + 0.5 * np.atleast_2d(x)[:, 2]) / volume


_RUNS: dict = {}


def _run(case: Case, variant: str):
    """The hybrid run on the sphere: ``main`` or a negative-control variant (cached per process)."""
    key = (case.name, variant)
    if key in _RUNS:
        return _RUNS[key]
    space = case.space
    k = K * space.volume / (4.0 * np.pi)
    r1, r2 = PaperLinear("left", k=k), PaperLinear("right", k=k)
    if variant == "two-sided":
        r1, r2 = TwoSided("left", k=k, beta=1e6), TwoSided("right", k=k, beta=1e6)
    mass = 0.8 if variant == "mass-0.8" else 1.0
    target = lambda x: mass * sphere_target(x, space.volume)  # noqa: E731
    literal = {"density_from": "all", "self_count": True} if variant == "all-agents" else {}
    cfg = HybridConfig(dt=DT, eps=EPS, r1=r1, r2=r2, D=1.0, **literal)
    st, x0 = uniform_start(case, "hybrid-sphere", N, variant)
    run = simulate_hybrid(space, target, x0, np.ones(N, bool), TIMES, cfg, st)
    _RUNS[key] = run
    return run


def _cells_and_mass(space):
    cells = SphereCells(8, 4)
    return cells, cells.masses(lambda x: sphere_target(x, space.volume), space.volume)


H4 = ("y^d >= 0 with integral 1", "r_1, r_2 one-sided, Lipschitz", "asmp2")
#: what the three sphere checks share
SPHERE = dict(hypotheses=H4, assumptions=("asmp2",), spaces=("sphere",), sense="<=", slow=True, statistical=True)


@register("lem:linfconvpos", "particles-moving-fraction", title="The moving fraction of the switching diffusion vanishes",
          statement=f"The fraction of moving agents, ||y_1||_1 in the particle system, falls to the kernel-noise level: "
                    f"at T = {T} it is below {MOVING_ALLOWANCE} + 3 sqrt({MOVING_ALLOWANCE}/N) (the declared allowance for "
                    "restarts triggered by the noise of rho~, plus its binomial spread).",
          quantity="fraction of moving agents at T",
          control="a target of mass 0.8 (0.8 y^d): at least 20% of the agents can never stop", **SPHERE)
def moving_fraction(case: Case, control: bool) -> Outcome:
    run = _run(case, "mass-0.8" if control else "main")
    frac = [float(run.moving[s].mean()) for s in range(len(TIMES))]
    bound = MOVING_ALLOWANCE + 3.0 * np.sqrt(MOVING_ALLOWANCE / N)
    # p-value: P(Bin(N, allowance) >= the moving count); effect size: the moving fraction over the allowance
    k = int(run.moving[-1].sum())
    return Outcome(frac[-1], float(bound), {"times": list(TIMES), "moving_fraction": frac, "N": N, "eps": run.config.eps,
                                            "p_value": float(stats.binom.sf(k - 1, N, MOVING_ALLOWANCE)),
                                            "effect_size": frac[-1] / MOVING_ALLOWANCE})


@register("thm:L1-GAS", "particles-L1", title="The switching diffusion converges to y^d in L1",
          statement=f"||y_1||_1 + ||y_2 - y^d||_1, estimated by the moving fraction plus the L1 distance of the stopped "
                    f"agents' histogram (cell masses over all N agents) to y^d, is at T = {T} no larger than the sampling "
                    "floor: the mean L1 of N i.i.d. draws from y^d plus 3 of its standard deviations.",
          quantity="L1 distance of the particle state to (0, y^d) at T",
          control="the feedback of the text's literal sum over all agents, own term included (an estimate of "
                  "y_1 + y_2, not of y_2 as K_i(y) = F_i(y_2) requires)", **SPHERE)
def particles_L1(case: Case, control: bool) -> Outcome:
    run = _run(case, "all-agents" if control else "main")
    cells, p = _cells_and_mass(case.space)
    L1 = [l1_distance(cells.counts(run.stopped_positions(s)), p, N) + 0.0 for s in range(len(TIMES))]
    fl = sampling_floor(p / p.sum(), N, streams("hybrid-floor", case.name).generator("floor"), reps=400)
    # p-value: the normal tail of (L1 - floor mean) / floor sd; effect size: the relative excess over the floor
    return Outcome(L1[-1], fl.mean + 3.0 * fl.sd, {"times": list(TIMES), "L1": L1, "floor_mean": fl.mean,
                                                   "floor_sd": fl.sd, "moving_fraction": float(run.moving[-1].mean()),
                                                   "p_value": float(stats.norm.sf((L1[-1] - fl.mean) / fl.sd)),
                                                   "effect_size": float(L1[-1] / fl.mean - 1.0)})


@register("prop:monprop", "particles-monotone", title="The stopped density moves monotonically towards y^d",
          statement="From y_2(0) = 0 < y^d the mean field never restarts an agent (y_2 <= y^d, so r_2 = 0 throughout); in "
                    "the particle system restarts come only from the kernel noise: they are at most "
                    f"{RESTART_ALLOWANCE} of the stops over [0, T] (declared allowance).",
          quantity="restarts / stops over [0, T]",
          control="r_1 = r_2 = k |z| supported on both sides: agents restart wherever rho~ differs from y^d", **SPHERE)
def particles_monotone(case: Case, control: bool) -> Outcome:
    run = _run(case, "two-sided" if control else "main")
    stops, starts = run.switches.sum(axis=0)
    # p-value: P(Bin(stops, allowance) >= restarts); effect size: restarts / stops over the allowance
    ratio = float(starts) / max(float(stops), 1.0)
    return Outcome(ratio, RESTART_ALLOWANCE, {"stops": int(stops), "restarts": int(starts), "N": N,
                                              "p_value": float(stats.binom.sf(int(starts) - 1, max(int(stops), 1), RESTART_ALLOWANCE)),
                                              "effect_size": ratio / RESTART_ALLOWANCE})


@register("thm:solpo", "particles-positivity", title="The switching diffusion keeps its mass and its counts nonnegative",
          statement="Counts of moving and stopped agents are nonnegative by construction; the measured figure is the mass "
                    "defect: moving + stopped agents in Omega make up all N = 1000 agents at every snapshot (exactly).",
          hypotheses=("y0 >= 0", "zero flux"), assumptions=("asmp2",), spaces=("euclidean", "heisenberg"), sense="<=",
          quantity="max over snapshots of |(#moving + #stopped in Omega) / N - 1| (+1 if a count is negative)",
          control="an absorbing boundary for the moving agents (the particle twin of a leaky boundary)")
def particles_positivity(case: Case, control: bool) -> Outcome:
    space = case.space
    lo, hi = np.asarray(space.lo), np.asarray(space.hi)
    c = tuple(0.5 * (lo + hi))
    target = UnionTarget((c,), 0.25 * float(np.min(hi - lo)), 0.0, space.volume, "ball")
    n = 1000
    cfg = HybridConfig(dt=1e-3, eps=0.1 * float(np.min(hi - lo)), r1=PaperLinear("left", k=5.0 / target.c),
                       r2=PaperLinear("right", k=5.0 / target.c), boundary="absorb" if control else "conormal")
    st, x0 = uniform_start(case, "hybrid-solpo", n)
    run = simulate_hybrid(space, target, x0, np.ones(n, bool), (0.05, 0.1, 0.2), cfg, st)
    worst = 0.0
    for s in range(len(run.times)):
        ok = kept(space, run, s)
        moving, stopped = int((ok & run.moving[s]).sum()), int((ok & ~run.moving[s]).sum())
        worst = max(worst, abs((moving + stopped) / n - 1.0) + (1.0 if min(moving, stopped) < 0 else 0.0))
    return Outcome(worst, 0.0, {"N": n, "moving_fraction": [float(m.mean()) for m in run.moving]})
