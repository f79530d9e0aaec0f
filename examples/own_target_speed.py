"""Agent-steps per second of your own (grid-interpolated) target beside the built-in ball target.

The Section V Brockett box [0, 100]^3, 20,000 agents, 200 steps of dt = 0.05 (Section V's step; the
agents reflect about twice a step) and of dt = 0.001 (fewer reflections, so the target's cost shows
more), the Heun scheme and the law b = a (u = 0, v = D / y^d, D = c (1 + floor): v = 1 in the
balls), after a warm-up call:

* ``UnionTarget``: the eight balls of radius 12.5 with floor 0.1 (the compiled ball lookup);
* ``FunctionTarget(balls)``: the same function as a callable, sampled once on 65^3 nodes and
  interpolated in the kernel (the same speeds v, so the same reflections);
* ``FunctionTarget(two bumps)``: a Gaussian mixture on the same box.

Run: python examples/own_target_speed.py  (best of three runs each; the machine's load shows).
"""

from __future__ import annotations

import time

import numpy as np

from repro.examples.run import BOX
from repro.particles.coefficients import sample
from repro.particles.rng import Streams
from repro.particles.sde import SDEConfig, simulate
from repro.targets import FunctionTarget, brockett_balls

N, STEPS = 20_000, 200


def two_bumps(x: np.ndarray) -> np.ndarray:
    m = np.array([[30.0, 30.0, 35.0], [70.0, 65.0, 65.0]])
    return 0.2 + sum(np.exp(-0.5 * (((x - c) / 15.0) ** 2).sum(axis=1)) for c in m)


def rate(target, D: float, dt: float, x0: np.ndarray, reps: int = 3) -> tuple[float, dict]:
    cfg = SDEConfig(dt=dt, D=D, scheme="heun")
    simulate(BOX, x0, [5 * dt], cfg, target, Streams(0, ("warm-up",)))
    best, stats = np.inf, {}
    for r in range(reps):
        t0 = time.perf_counter()
        run = simulate(BOX, x0, [STEPS * dt], cfg, target, Streams(r, ("speed",)))
        wall = time.perf_counter() - t0
        if wall < best:
            best, stats = wall, run.stats
    return N * STEPS / best, stats


def main() -> None:
    balls = brockett_balls(floor=0.1)
    D = balls.c * (1.0 + balls.floor)
    x0 = sample(balls, BOX, np.random.default_rng(0), N)
    own = FunctionTarget(balls, BOX)
    bumps = FunctionTarget(two_bumps, BOX)
    for dt in (0.05, 0.001):
        for name, target, d in (("UnionTarget (balls)", balls, D), ("FunctionTarget (balls, 65^3 grid)", own, D),
                                ("FunctionTarget (two bumps, 65^3 grid)", bumps, bumps(x0).max())):
            r, st = rate(target, d, dt, x0)
            print(f"dt = {dt:<6g} {name:38s} {r:.3e} agent-steps/s  (mirrors per agent-step "
                  f"{st['mirrors'] / (N * STEPS):.2f})")


if __name__ == "__main__":
    main()
