"""Shared settings of the particle checks: random streams, the statistical budget, histogram cells.

**False-failure budget.**  Every statistical particle check is listed in ``STATISTICAL``.  The
family-wise false-failure rate of all of them together (default and slow) is ``FAMILY_ALPHA``,
split equally (Bonferroni): each test rejects at level ``ALPHA = FAMILY_ALPHA / len(STATISTICAL)``.
A check whose hypothesis holds therefore fails with probability at most ALPHA over the seeds;
the seeds are fixed (``streams``), so every run gives the same verdict.
"""

from __future__ import annotations

import numpy as np

from repro.particles.ensemble import GridCells, cell_masses, regular_cells
from repro.particles.rng import Streams

#: family-wise false-failure rate of all statistical particle checks
FAMILY_ALPHA = 1e-3

#: the statistical particle checks (label/part), each of which spends ALPHA
STATISTICAL = (
    "eq:SDEhol/particles-stationary-uniform",
    "eq:SDEhol/particles-stationary-target",
    "eq:SDEhol/particles-stationary-brockett",
    "eq:SDEhol/particles-weak-order",
    "eq:Mainsysan/particles-lattice-twin-law",
    "eq:Mainsysan/particles-lattice-twin-rate",
    "eq:clpPDEdsicon/particles-lattice-twin-law",
    "eq:clpPDEdsicon/particles-lattice-twin-rate",
    "CorIIhol/particles-linf",
    "thm:stablin/particles-L1-decay",
    "lem:linfconvpos/particles-moving-fraction",
    "thm:L1-GAS/particles-L1",
    "prop:monprop/particles-monotone",
)
#: the level of each statistical test (spaces count separately: at most 3 spaces per check)
ALPHA = FAMILY_ALPHA / (3 * len(STATISTICAL))

SEED = 20240611


def streams(key: str, space: str, *more) -> Streams:
    """The fixed random streams of one check on one space."""
    return Streams(SEED, (key, space) + tuple(more))


def uniform_start(case, key: str, n: int, *more) -> tuple[Streams, np.ndarray]:
    """The fixed streams of one check on the case's space, and n agents drawn uniformly from them."""
    st = streams(key, case.name, *more)
    return st, case.space.sample_uniform(st.generator("x0"), n)


def box_cells(space, n: int = 8) -> GridCells:
    """An n^3 histogram of the space's box."""
    return regular_cells(space.lo, space.hi, (n, n, n))


def box_masses(space, target) -> tuple[GridCells, np.ndarray]:
    """The 8^3 histogram of the space's box and the exact masses of ``target`` (None: uniform) in its cells."""
    cells = box_cells(space)
    return cells, cell_masses(cells, target)


def kept(space, run, s: int) -> np.ndarray:
    """The agents of a run that are alive and in the space at snapshot s."""
    return run.alive[s] & space.contains(run.positions[s])
