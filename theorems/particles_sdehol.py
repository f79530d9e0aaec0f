"""eq. (SDEhol) on particles: the stationary law of the reflected Stratonovich SDE.

The forward equation of eq. (SDEhol) with u = 0 and v = D / f is y_t = -D^2 A_a^a y (a = 1/f)
with zero flux, whose equilibrium is f.  Particle statements:

* a = b = 1 (f = 1): the uniform law is stationary; it is reached only with the conormal
  reflection (the zero-flux condition), not with the paper's normal n;
* v = D / f for a smooth f bounded below: f is stationary under every Stratonovich scheme of
  ``repro.particles.sde`` (Heun, midpoint, explicit drift) on every space where they are offered
  (the boxes, S^2, SO(3)); the Ito reading settles to f^2 / int f^2 instead (the control of each);
* a piecewise-constant f (one ball in the case's box): f is stationary under the exact crossing
  scheme (``scheme="exact"``), and (slow) so is the discontinuous Brockett target of Section V.

Each runs agents from the claimed stationary law (sampled exactly) for a time T of several
relaxation times and tests a histogram with Pearson's chi^2 at level alpha() (the registry's
statistical family, ``theorems.particles_common``).  A law that is not stationary drifts away and
is rejected.  The Ito control run is shared by the scheme checks of one space (cached).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from repro.particles.coefficients import CosineTarget, So3DiagonalTarget, ZonalTarget, sample
from repro.particles.ensemble import SphereCells
from repro.particles.sde import SDEConfig, simulate
from repro.spaces import EuclideanBox, HeisenbergBox
from repro.targets import UnionTarget, brockett_balls

from .cases import Case
from .particles_common import box_masses, chi2_outcome, streams, uniform_start
from .registry import Outcome, register

LABEL = "eq:SDEhol"
TITLE = "The reflected Stratonovich SDE has the equilibrium of its forward equation as stationary law"
H = ("u = 0, v = D / f, f >= c > 0", "Stratonovich reading", "zero flux on the box faces", "asmp1")
#: the spaces every Stratonovich scheme (Heun, midpoint, drift) is offered on
SCHEME_SPACES = ("euclidean", "heisenberg", "so3", "sphere")


def _box_outcome(space, target, run, extra: dict) -> Outcome:
    """chi^2 of the 8^3 histogram at T against the cell masses of ``target`` (None: uniform)."""
    cells, p = box_masses(space, target)
    return chi2_outcome(cells.counts(run.positions[-1]), p, {
        "T": float(run.times[-1]), "mirrors_per_step": run.stats["mirrors"] / max(run.stats["agent_steps"], 1), **extra})


def _from_target(space, st, target, N: int, T: float, **config):
    """N agents drawn from ``target`` (the claimed stationary law) and run to T with ``SDEConfig(**config)``."""
    x0 = sample(target, space, st.generator("x0"), N)
    return simulate(space, x0, [T], SDEConfig(**config), target, st)


@register(LABEL, "particles-stationary-uniform", title=TITLE, hypotheses=H[2:], assumptions=("asmp1",),
          spaces=("euclidean", "heisenberg"), sense=">=", statistical=True,
          statement="With a = b = 1 (u = 0, v = 1) and reflection along the conormal D n, D = sum X_i X_i^T, the "
                    "uniform law is stationary: 40000 agents started uniform are still uniform at T (chi^2 test of an "
                    "8^3 histogram at level alpha).",
          quantity="chi^2 p-value of the histogram at T against the uniform law",
          control="reflection along a direction other than the conormal: the paper's normal n (Heisenberg box); "
                  "n + e_{k+1}/2 (Euclidean box, whose conormal is n)")
def stationary_uniform(case: Case, control: bool) -> Outcome:
    space = case.space
    N, dt, T = 40_000, 2e-3, 1.0
    st, x0 = uniform_start(case, "stationary-uniform", N)
    boundary = ("normal" if isinstance(space, HeisenbergBox) else "tilted") if control else "conormal"
    run = simulate(space, x0, [T], SDEConfig(dt=dt, boundary=boundary), None, st)
    return _box_outcome(space, None, run, {"boundary": boundary, "dt": dt})


@lru_cache(maxsize=None)
def _so3_reference() -> tuple[np.ndarray, np.ndarray]:
    """Bin edges of A11^2 + A22^2 + A33^2 and the masses of the SO(3) target in them (4 10^6 Haar draws)."""
    from repro.spaces import get_space

    target = So3DiagonalTarget(0.5)
    edges = np.linspace(0.0, 3.0, 21)
    H = get_space("so3").sample_uniform(streams("stationary-target", "so3").generator("reference"), 4_000_000)
    p = np.histogram(H[:, 0] ** 2 + H[:, 4] ** 2 + H[:, 8] ** 2, edges, weights=target(H))[0]
    return edges, p / p.sum()


def smooth_stationary(case: Case, scheme: str, key: str) -> Outcome:
    """Agents drawn from the space's smooth target f, run with ``scheme``, tested against f.

    Boxes: f = (1 + 0.6 cos(pi x1/L1) cos(pi x2/L2)) / |Omega|, 8^3 histogram.  SO(3): f = (A11^2 +
    A22^2 + A33^2 + 1/2) / (3/2), histogram of A11^2 + A22^2 + A33^2 in 20 bins; dt = 0.01, halved for
    the drift scheme, whose weak error is the largest at the steps v sqrt(2 dt) ~ 0.4 rad there.  S^2:
    f = (1 + 0.6 x3) / |S^2|, 8 x 4 equal-area cells.
    """
    space = case.space
    st = streams(key, case.name)
    if case.name == "so3":
        N, dt, T = 20_000, (0.005 if scheme == "drift" else 0.01), 1.0
        run = _from_target(space, st, So3DiagonalTarget(0.5), N, T, dt=dt, scheme=scheme)
        edges, p = _so3_reference()
        A = run.positions[-1]
        counts = np.histogram(A[:, 0] ** 2 + A[:, 4] ** 2 + A[:, 8] ** 2, edges)[0]
        return chi2_outcome(counts, p, {"T": T, "dt": dt, "scheme": scheme, "statistic": "A11^2 + A22^2 + A33^2, 20 bins"})
    if case.name == "sphere":
        N, dt, T = 20_000, 0.01, 1.0
        target = ZonalTarget(0.6, volume=space.volume)
        run = _from_target(space, st, target, N, T, dt=dt, D=1.0 / space.volume, scheme=scheme)
        cells = SphereCells(8, 4)
        return chi2_outcome(cells.counts(run.positions[-1]), cells.masses(target, space.volume),
                            {"T": T, "dt": dt, "scheme": scheme, "statistic": "8 x 4 equal-area cells"})
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0))
    N, dt, T = 20_000, 1e-3, 0.5
    run = _from_target(space, st, target, N, T, dt=dt, D=1.0 / space.volume, scheme=scheme)
    return _box_outcome(space, target, run, {"scheme": scheme, "dt": dt})


_ITO: dict = {}


def _ito_control(case: Case) -> Outcome:
    """The shared negative control of the scheme checks: the Ito reading (cached per space)."""
    if case.name not in _ITO:
        _ITO[case.name] = smooth_stationary(case, "ito", "stationary-target")
    return _ITO[case.name]


SCHEME_CHECK = dict(title=TITLE, hypotheses=H, assumptions=("asmp1",), spaces=SCHEME_SPACES, sense=">=",
                    statistical=True, quantity="chi^2 p-value of the histogram at T against f",
                    control="the Ito reading of v (v held at its start value): its stationary law is f^2 / int f^2")
SETTING = ("20000 agents drawn from f still follow f at T (chi^2 test at level alpha).  Boxes: f = (1 + 0.6 "
           "cos(pi x1/L1) cos(pi x2/L2)) / |Omega|, 8^3 histogram.  SO(3): f = (A11^2 + A22^2 + A33^2 + 1/2) / (3/2) "
           "for Haar measure (dt = 0.01; 0.005 for the drift scheme), histogram of A11^2 + A22^2 + A33^2 in 20 bins "
           "against reference masses from 4 10^6 Haar draws weighted by f.  S^2: f = (1 + 0.6 x3) / |S^2|, 8 x 4 equal-area cells.")


@register(LABEL, "particles-stationary-target", **SCHEME_CHECK,
          statement="With u = 0 and v = D / f (b = a) for a smooth target f, read in the Stratonovich sense by the Heun "
                    "scheme (v* the mean of v at the start and at the end of the predictor step), f is stationary: "
                    + SETTING)
def stationary_target(case: Case, control: bool) -> Outcome:
    return _ito_control(case) if control else smooth_stationary(case, "heun", "stationary-target")


@register(LABEL, "particles-stationary-midpoint", **SCHEME_CHECK,
          statement="With u = 0 and v = D / f (b = a) for a smooth target f, read in the Stratonovich sense by the "
                    "midpoint scheme (v* = v at the end of a half predictor step), f is stationary: " + SETTING)
def stationary_midpoint(case: Case, control: bool) -> Outcome:
    return _ito_control(case) if control else smooth_stationary(case, "midpoint", "stationary-midpoint")


@register(LABEL, "particles-stationary-drift", **SCHEME_CHECK,
          statement="With u = 0 and v = D / f (b = a) for a smooth target f, read in the Stratonovich sense by the "
                    "explicit drift (v* = v at the start plus the drift dt v X_i v in control i), f is stationary: "
                    + SETTING)
def stationary_drift(case: Case, control: bool) -> Outcome:
    return _ito_control(case) if control else smooth_stationary(case, "drift", "stationary-drift")


def ball_target(space) -> UnionTarget:
    """One ball at the centre of the box, radius 0.45 of the smallest side, floor 1/4 (v jumps by 5)."""
    lo, hi = np.asarray(space.lo), np.asarray(space.hi)
    return UnionTarget((tuple(0.5 * (lo + hi)),), 0.45 * float(np.min(hi - lo)), 0.25, space.volume, "ball")


@register(LABEL, "particles-stationary-exact", title=TITLE, hypotheses=H[1:] + ("target discontinuous at the ball surface",),
          assumptions=("asmp1",), spaces=("euclidean", "heisenberg"), sense=">=", statistical=True,
          statement="For y^d = c (1_B + 1/4) on the case's box (one ball at the centre, radius 0.45 of the "
                    "smallest side) and v = D / y^d with D = c (5/4) (v = 1 in the ball, 5 outside), the exact crossing scheme "
                    "(v constant on each piece of a step between crossings of the surface) leaves y^d stationary: "
                    "20000 agents drawn from y^d still follow it at T = 0.5 (chi^2 of an 8^3 histogram at level alpha).",
          quantity="chi^2 p-value of the histogram at T against y^d",
          control="the Ito reading of v (v held at its start value over the step, blind to the surface)")
def stationary_exact(case: Case, control: bool) -> Outcome:
    space = case.space
    st = streams("stationary-exact", case.name)
    target = ball_target(space)
    D = target.c * (1.0 + target.floor)
    N, dt, T = 20_000, 2e-3, 0.5
    scheme = "ito" if control else "exact"
    run = _from_target(space, st, target, N, T, dt=dt, D=D, scheme=scheme)
    return _box_outcome(space, target, run, {"scheme": scheme, "dt": dt, "D": D,
                                             "ball_fraction": float(target.indicator(run.positions[-1]).mean()),
                                             "ball_fraction_target": target.support_mass})


def paper_box(case: Case):
    """The Section V box [0, 100]^3 with the case's fields."""
    cls = HeisenbergBox if isinstance(case.space, HeisenbergBox) else EuclideanBox
    return cls(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))


@register(LABEL, "particles-stationary-brockett", title=TITLE, hypotheses=H[1:] + ("target discontinuous at the ball surfaces",),
          assumptions=("asmp1",), spaces=("euclidean", "heisenberg"), sense=">=", slow=True, statistical=True,
          statement="For the Section V target y^d = c (sum_i 1_{B_i} + 0.001) on [0, 100]^3 (eight balls of radius 12.5) "
                    "and v = D / y^d, with the ball surfaces crossed exactly (v constant on each piece of a step between "
                    "crossings, which leaves y^d dx invariant in the interior for every dt), y^d is stationary: 20000 "
                    "agents drawn from y^d still follow it at T (chi^2 of an 8^3 histogram at level alpha).  D makes "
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
    return _box_outcome(space, target, run, {"scheme": scheme, "dt": dt, "D": D, "ball_fraction": inside,
                                             "ball_fraction_target": target.support_mass,
                                             "surface_crossings_per_step": run.stats["surface_crossings"] / run.stats["agent_steps"],
                                             "clipped_steps": run.stats["clipped_steps"]})


