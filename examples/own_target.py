"""Your own swarm: a two-bump target of your own, on the grid solver and on the particle SDE.

The target is a Gaussian mixture (two bumps over a floor) on the Brockett box [0, 1]^2 x [0, 1/4]
(``get_space("heisenberg")``), given as a plain vectorized function f(x) of points (n, 3).
``FunctionTarget`` normalizes it by the space's quadrature; the grid solver reads its cell averages,
the compiled SDE kernel its grid form (f sampled once on 65^3 nodes; the L1 error that adds is
printed).  Both solve y_t = -A_a^b y with a = b = 1/f (law "diffusion": u = 0, v = D / f) from the
same bump in a corner; the SDE at time t is the grid at s = D^2 t.  ``compare_solvers`` reads both on
the same 6^3 cells and prints the L1 curves: both fall from 1.66 toward the target, the particles'
to the sampling floor of 20,000 i.i.d. draws.

Run: python examples/own_target.py [--figure own_target.png]   (about 30 s once compiled)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from repro.particles.comparison import ComparisonConfig, compare_solvers
from repro.spaces import get_space
from repro.targets import FunctionTarget

SPACE = get_space("heisenberg")  # the Brockett box [0, 1]^2 x [0, 1/4]
CENTERS = np.array([[0.3, 0.3, 0.08], [0.7, 0.65, 0.17]])
WIDTHS = np.array([0.12, 0.12, 0.04])


def two_bumps(x: np.ndarray) -> np.ndarray:
    """The density up to its constant: 0.5 + two Gaussian bumps (f > 0, so v = D / f is bounded)."""
    return 0.5 + sum(np.exp(-0.5 * (((x - c) / WIDTHS) ** 2).sum(axis=1)) for c in CENTERS)


def corner_bump(x: np.ndarray) -> np.ndarray:
    """The initial density up to its constant: one bump near the corner (0, 1, 1/8)."""
    return np.exp(-0.5 * (((x - np.array([0.15, 0.85, 0.125])) / 0.1) ** 2).sum(axis=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", help="also draw the curves into this PNG file")
    args = parser.parse_args()
    start = time.perf_counter()
    target = FunctionTarget(two_bumps, SPACE)
    initial = FunctionTarget(corner_bump, SPACE)
    print(f"target: int f = {target.mass:.6g}; its 65^3 grid form is off by {target.interpolation_error:.2e} in L1")
    config = ComparisonConfig(times=tuple(np.round(np.linspace(0.0, 4.8, 13), 6)), dt=1e-3, D=4.0, n_agents=20_000,
                              resolution=16, cells=6, seed=0)
    result = compare_solvers(SPACE, target, config, initial=initial)
    print(result.table())
    m = result.meta
    print(f"grid: {m['grid_nodes']} nodes, {m['grid_seconds']:.1f} s; SDE: {config.n_agents} agents, dt = {config.dt}, "
          f"{m['sde_seconds']:.1f} s; L1 on {m['cells']} cells; sampling floor {result.floor:.4f}")
    print(f"at t = {result.times[-1]:g}: particles {result.particle_l1[-1]:.4f} (floor {result.floor:.4f}), grid "
          f"{result.grid_l1[-1]:.4f}; total {time.perf_counter() - start:.0f} s")
    if args.figure:
        from repro.plotting import style
        from repro.plotting.figures import solver_comparison

        with style():
            solver_comparison(result).savefig(args.figure)
        print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
