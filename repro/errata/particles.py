"""Errata of the particle side (eqs. SDEhol, litSDE2, kern), with executable evidence from the
particle solvers of ``repro.particles``."""

from __future__ import annotations

import numpy as np

from ..particles.coefficients import CosineTarget, sample
from ..particles.ensemble import SphereCells, cell_masses, chi2_test, l1_distance, regular_cells, sampling_floor
from ..particles.hybrid import HybridConfig, simulate_hybrid
from ..particles.kde import normalization
from ..particles.rng import Streams
from ..particles.sde import SDEConfig, simulate
from ..semilinear.reactions import PaperLinear
from ..spaces import get_space
from ..targets import brockett_balls
from . import erratum


def _streams(tag: str) -> Streams:
    return Streams(2024, ("errata-particles", tag))


@erratum("particles-conormal-reflection", location="l.172-176 (eq. SDEhol) and l.348 (eq. litSDE2)",
         title="Zero flux belongs to reflection along D n, not along the normal n",
         claim="The reflected SDE has the term n(Z) d psi with n the normal to the boundary; its density solves the "
               "PDE with zero-flux boundary conditions.",
         finding="The zero-flux condition sum_i (X_i . n) X_i(a y) = 0 of the weak form is the boundary condition of "
                 "reflection along the conormal D n, D = sum_i X_i X_i^T.  For the Brockett fields D n differs from n on "
                 "every face (on x1 = const it is (1, 0, -x2), on x3 = const (-x2, x1, x1^2 + x2^2)).  With a = b = 1 "
                 "the uniform law is stationary under conormal reflection and is not under normal reflection.  The normal "
                 "mirror at x1 = const drops the x3-shift -2 W_1 x2 of the conormal one (at x2 = const the shift "
                 "2 W_2 x1), so every reflection there moves agents vertically with the wrong sign: the stationary law "
                 "is sheared, x3 correlates with x2 - x1, and a 4^3 histogram ranges from {hmin:.2g} to {hmax:.2g} "
                 "times uniform (against {cmin:.2g} to {cmax:.2g} under conormal reflection, N = {N:,}); its x1- and "
                 "x3-marginals alone look uniform.",
         values={"hmin": ("normal", "4^3 histogram / uniform: min, max", 0),
                 "hmax": ("normal", "4^3 histogram / uniform: min, max", 1),
                 "cmin": ("conormal", "4^3 histogram / uniform: min, max", 0),
                 "cmax": ("conormal", "4^3 histogram / uniform: min, max", 1), "N": "N"})
def conormal_reflection() -> dict:
    space = get_space("heisenberg")
    st = _streams("reflection")
    N = 40_000
    x0 = space.sample_uniform(st.generator("x0"), N)
    cells = regular_cells(space.lo, space.hi, (8, 8, 8))
    p = cell_masses(cells, None)
    out = {"box": f"{space.lo} - {space.hi}", "N": N, "T": 1.0, "dt": 2e-3,
           "L1 floor (N i.i.d. uniform)": sampling_floor(p, N).mean}
    edges = np.linspace(0.0, 1.0, 9)
    for boundary in ("conormal", "normal"):
        X = simulate(space, x0, [1.0], SDEConfig(dt=2e-3, boundary=boundary), None, st.child(boundary)).positions[-1]
        counts = cells.counts(X)
        u = (X - np.asarray(space.lo)) / (np.asarray(space.hi) - np.asarray(space.lo))
        H = np.histogramdd(u, bins=(4, 4, 4), range=[(0.0, 1.0)] * 3)[0] / (N / 64)
        out[boundary] = {
            "chi2 p-value (uniform)": chi2_test(counts, p).pvalue,
            "L1 to uniform": l1_distance(counts, p),
            "corr(x3, x1), corr(x3, x2)": (float(np.corrcoef(u[:, 2], u[:, 0])[0, 1]), float(np.corrcoef(u[:, 2], u[:, 1])[0, 1])),
            "4^3 histogram / uniform: min, max": (float(H.min()), float(H.max())),
            "x1 marginal (8 equal slabs, density / uniform)": list(np.round(np.histogram(u[:, 0], edges)[0] / (N / 8), 3)),
            "x3 marginal (8 equal layers, density / uniform)": list(np.round(np.histogram(u[:, 2], edges)[0] / (N / 8), 3)),
        }
    return out


@erratum("particles-ito-stratonovich", location="l.172, l.221-226 (eq. diffgena)",
         title="v = 1/f must be read in the Stratonovich sense; the Ito reading settles to f^2",
         claim="With u_i = 0, v_i = 1/f the generator is div(a grad_H(a .)) (eq. diffgena), whose equilibrium is f.",
         finding="Correct in the Stratonovich reading (stepper: Heun value of v).  Read in the Ito sense (v taken at the "
                 "start of each step) the forward operator is sum_i X_i^2 (v^2 y), whose equilibrium is f^2 / int f^2: "
                 "the swarm over-concentrates where f is large.  The Ito reading is the one of the holonomic work cited "
                 "at l.226 and gives div(grad_H(a .)) only with v = sqrt(a) (b = 1).",
         status="fine")
def ito_stratonovich() -> dict:
    space = get_space("heisenberg")
    target = CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0))
    st = _streams("ito")
    # f varies in x1, x2 only: 8 x 8 x 2 cells with N = 10^4 agents have the L1 floor of 8^3 cells with
    # 4 10^4 (it grows as sqrt(cells / N)), against an L1 distance 0.21 between f and f^2 / int f^2
    N, T, dt = 10_000, 2.0, 2e-3
    x0 = sample(target, space, st.generator("x0"), N)
    cells = regular_cells(space.lo, space.hi, (8, 8, 2))
    pf = cell_masses(cells, target)
    # cell masses of f^2 / int f^2 (midpoint quadrature on a fine sub-grid of each cell)
    fine = regular_cells(space.lo, space.hi, (64, 64, 2))
    f2 = target(fine.graph.points) ** 2 * fine.volumes
    p2 = np.bincount(cells.node_of(fine.graph.points), weights=f2, minlength=cells.n)
    p2 /= p2.sum()
    out = {"target": "f = (1 + 0.6 cos(pi x1) cos(pi x2)) / |Omega| on the Heisenberg box", "N": N, "T": T,
           "dt": dt, "cells": "8 x 8 x 2", "L1 floor": sampling_floor(pf, N).mean, "L1 between f and f^2/int f^2":
           float(np.abs(pf - p2).sum())}
    for scheme in ("heun", "ito"):
        X = simulate(space, x0, [T], SDEConfig(dt=dt, D=1.0 / space.volume, scheme=scheme), target,
                     st.child(scheme)).positions[-1]
        c = cells.counts(X)
        out[scheme] = {"L1 to f": l1_distance(c, pf), "L1 to f^2/int f^2": l1_distance(c, p2),
                       "chi2 p-value against f": chi2_test(c, pf).pvalue}
    return out


_OWN = "own term (Brockett, N_p = 1000)"
_KDE_TIMES = (0.6, 1.2, 2.4)
_KDE_RUNS = "S^2 runs (N = 1000, eps = 0.3, k = 2000 |S^2| / 4 pi, T = 2.4)"


def _last(ev: dict, name: str) -> float:
    return ev[_KDE_RUNS][name]["moving fraction at t = 0.6, 1.2, 2.4"][-1]


@erratum("particles-kde-agents", location="l.1036-1043 (eq. kern) against l.407 (K_i(y) = F_i(y_2))",
         title="Which agents the kernel estimate sums over, and the agent's own term",
         claim="The agents use rho~ = c(eps) (1/N_p) sum_{i=1}^{N_p} K_eps(x, x_i(t)), a sum over all agents, in "
               "q_i = r_i(rho~ - y^d).",
         finding="The analysed feedback is K_i(y) = F_i(y_2): the density of the stopped agents.  Summing over all agents "
                 "estimates y_1 + y_2 instead, so moving agents keep others from stopping: in the S^2 example below, "
                 "with the own term counted as well, about half of the agents ({lit:.1%}) are still moving at T = "
                 "{T:g} against a few percent for the stopped-agent estimate ({a:.1%} without, {b:.1%} with the own "
                 "term).  The literal sum also counts the agent itself: a stopped agent always sees c(eps) e^{{-1}} / "
                 "N_p.  With the Section V Brockett values (N_p = 1000, y^d = c in the balls) that own term is "
                 "{r5:.2f} y^d at eps = 5 and about {r01} times y^d at eps = 0.1, so at eps = 0.1 every stopped agent "
                 "restarts at once: this alone explains 'eps = 0.1 did not converge'.  "
                 "The package's default is the stopped agents without the own term; both literal readings are options.",
         values={"lit": lambda ev: _last(ev, "all agents, own term counted (literal eq. kern)"),
                 "a": lambda ev: _last(ev, "stopped agents, own term left out (default)"),
                 "b": lambda ev: _last(ev, "stopped agents, own term counted"),
                 "T": lambda ev: _KDE_TIMES[-1],
                 "r5": (_OWN, "eps = 5.0", "ratio to y^d in the balls"),
                 "r01": lambda ev: f"{ev[_OWN]['eps = 0.1']['ratio to y^d in the balls']:.1e}".replace("e+0", "e")},
         literals={"N_p = 1000": "the paper's number of agents (a parameter)",
                   "eps = 5": "the paper's kernel width", "eps = 0.1": "the paper's kernel width"})
def kde_agents() -> dict:
    yd = brockett_balls(floor=0.0)
    Np = 1000
    own = {f"eps = {e}": {"own term c(eps) e^-1 / N_p": normalization(e) * np.exp(-1.0) / Np,
                          "ratio to y^d in the balls": normalization(e) * np.exp(-1.0) / Np / yd.c}
           for e in (0.1, 1.0, 5.0)}
    space = get_space("sphere")
    target = lambda x: (1.0 + 0.5 * np.atleast_2d(x)[:, 2]) / space.volume  # noqa: E731
    cells = SphereCells(8, 16)
    p = cells.masses(target, space.volume)
    N = 1000  # the paper's N_p; the moving fractions differ by about 30 binomial standard deviations
    x0 = space.sample_uniform(_streams("kde").generator("x0"), N)
    runs = {}
    for name, opts in (("stopped agents, own term left out (default)", {}),
                       ("stopped agents, own term counted", {"self_count": True}),
                       ("all agents, own term counted (literal eq. kern)", {"density_from": "all", "self_count": True})):
        k = 2000.0 * space.volume / (4.0 * np.pi)  # k max y^d dt = 0.48 for either normalization of the area
        cfg = HybridConfig(dt=2e-3, eps=0.3, r1=PaperLinear("left", k=k), r2=PaperLinear("right", k=k), **opts)
        run = simulate_hybrid(space, target, x0, np.ones(N, bool), _KDE_TIMES, cfg, _streams("kde").child(name))
        runs[name] = {"moving fraction at t = 0.6, 1.2, 2.4": [float(m.mean()) for m in run.moving],
                      "L1 of the state to (0, y^d) at T": l1_distance(cells.counts(run.stopped_positions()), p, N),
                      "restarts / stops": float(run.switches[:, 1].sum() / max(run.switches[:, 0].sum(), 1))}
    return {_OWN: own, "y^d in the balls (no floor)": yd.c, _KDE_RUNS: runs,
            "L1 floor (N i.i.d. draws)": sampling_floor(p / p.sum(), N).mean}
