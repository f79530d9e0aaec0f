"""eq. (SDEhol) against eq. (Mainsysan) in time: the agents' law is the grid's solution at every time.

The forward equation of the reflected Stratonovich SDE with v = D / f (b = a = 1/f) is
y_t = -D^2 A_a^a y with zero flux, so the law of N agents started i.i.d. from y0 is, at every SDE
time t, the grid's solution exp(-D^2 t A) y0 up to the grid's discretization error and the SDE's
time-step bias.  Both solvers are read on the same 4^3 cells (``repro.particles.comparison``): at
each snapshot the agents' histogram is tested against the grid's cell masses by Pearson's chi^2;
the check's figure is the Bonferroni-corrected smallest p-value over the snapshots,
min(1, K min_k p_k), to be >= alpha() (the registry's statistical family).  A grid whose edge
coefficients are wrong, a wrong time scale (s = D t instead of D^2 t), or an SDE read in another
sense than its forward equation, drifts off the grid's curve and is rejected.

Two targets on each box: a smooth one (the cosine target, Heun scheme, from the one-ball law)
and a piecewise-constant one (one ball with floor 1/4, v jumps by 5 at its surface; the exact
crossing scheme, from the uniform law).  The control of both is the Ito reading of v (v held at
its start value over the step), whose forward equation is another one.
"""

from __future__ import annotations

import numpy as np

from repro.particles.comparison import ComparisonConfig, compare_solvers
from repro.particles.ensemble import chi2_test
from repro.targets import CosineTarget

from .cases import Case
from .particles_common import streams
from .particles_sdehol import ball_target
from .registry import Outcome, alpha, register

LABEL = "eq:SDEhol"
TITLE = "The law of the reflected SDE follows the grid's solution of its forward equation in time"
H = ("u = 0, v = D / f, f >= c > 0", "Stratonovich reading", "zero flux on the box faces", "asmp1")
#: 20,000 agents, 4^3 cells (>= 60 expected agents in every cell)
N_AGENTS, CELLS = 20_000, 4
#: the snapshots, in SDE time over |Omega|^2 (v = D / f is of order 1 in both checks), and the steps to the last
TIMES, STEPS = (0.02, 0.1, 0.3, 1.0), 1000


def transient_outcome(case: Case, target, initial, D: float, scheme: str, key: str) -> Outcome:
    """chi^2 of the agents' 4^3 histogram against the grid's cell masses at each snapshot (module docstring)."""
    scale = case.space.volume**2
    dt = TIMES[-1] * scale / STEPS
    times = tuple(float(np.round(t * scale / dt) * dt) for t in TIMES)
    config = ComparisonConfig(times=times, dt=dt, D=D, scheme=scheme, n_agents=N_AGENTS, cells=CELLS,
                              resolution=case.check_resolution)
    r = compare_solvers(case.space, target, config, initial=initial, progress=False,
                        streams=streams(key, case.name))
    p = [chi2_test(r.counts[k], r.grid_masses[k] / r.grid_masses[k].sum()).pvalue for k in range(len(times))]
    worst = int(np.argmin(p))
    a = alpha()
    return Outcome(min(1.0, len(p) * p[worst]), a, {
        "alpha": a, "p_value": min(1.0, len(p) * p[worst]), "p_values": p, "worst_snapshot_t": times[worst],
        "effect_size": float(r.between_l1[worst] - r.between_floor[worst]), "between_L1": r.between_l1.tolist(),
        "between_floor": r.between_floor.tolist(), "grid_L1": r.grid_l1.tolist(), "particle_L1": r.particle_l1.tolist(),
        "times": list(times), "grid_times": r.grid_times.tolist(), "D": D, "dt": dt, "scheme": scheme,
        "grid_nodes": r.meta["grid_nodes"], "mean": r.meta["mean"]})


#: what the two checks share: the spaces, the statistical family, the figure and the control
TRANSIENT_CHECK = dict(title=TITLE, assumptions=("asmp1",), spaces=("euclidean", "heisenberg"), sense=">=",
                       statistical=True, quantity="Bonferroni-corrected smallest chi^2 p-value over the snapshots")


@register(LABEL, "particles-grid-transient", hypotheses=H, **TRANSIENT_CHECK,
          statement="For the smooth target f = (1 + 0.6 cos(pi x1/L1) cos(pi x2/L2)) / |Omega| and v = D / f (D = "
                    "1/|Omega|), 20000 agents started from the one-ball law (radius 0.45 of the smallest side, floor "
                    "1/4) and run by the Heun scheme follow the grid's solution exp(-D^2 t A_a^a) y0 from the same "
                    "law: at SDE times t = |Omega|^2 (0.02, 0.1, 0.3, 1) (1000 steps) their 4^3 histogram passes "
                    "Pearson's chi^2 against the grid's cell masses (Bonferroni over the snapshots, level alpha).",
          control="the Ito reading of v (v held at its start value): its law leaves the grid's curve")
def grid_transient(case: Case, control: bool) -> Outcome:
    space = case.space
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0))
    D = 1.0 / space.volume
    return transient_outcome(case, target, ball_target(space), D, "ito" if control else "heun", "grid-transient")


@register(LABEL, "particles-grid-transient-exact", hypotheses=H[1:] + ("target discontinuous at the ball surface",),
          **TRANSIENT_CHECK,
          statement="For y^d = c (1_B + 1/4) (one ball at the centre of the case's box, radius 0.45 of the smallest "
                    "side) and v = D / y^d with D = c (5/4) (v = 1 in the ball, 5 outside), 20000 agents started "
                    "uniform and run by the exact crossing scheme follow the grid's solution exp(-D^2 t A_a^a) y0 "
                    "with y^d and y0 read as their exact cell averages: at SDE times t = |Omega|^2 (0.02, 0.1, 0.3, "
                    "1) (1000 steps) their 4^3 histogram passes Pearson's chi^2 against the grid's cell masses "
                    "(Bonferroni over the snapshots, level alpha).",
          control="the Ito reading of v (v held at its start value over the step, blind to the surface)")
def grid_transient_exact(case: Case, control: bool) -> Outcome:
    target = ball_target(case.space)
    D = target.c * (1.0 + target.floor)
    return transient_outcome(case, target, None, D, "ito" if control else "exact", "grid-transient-exact")
