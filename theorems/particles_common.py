"""Shared settings of the particle checks: random streams, the statistical budget, histogram cells.

**False-failure budget.**  The registry owns it (``theorems.registry``): a check registered with
``statistical=True`` spends ``alpha() = FAMILY_ALPHA / len(statistical_pairs())``, the family-wise
rate split equally over the (statistical check, space) pairs registered, slow ones included.  A
check whose hypothesis holds therefore fails with probability at most alpha() over the seeds; the
seeds are fixed (``streams``), so every run gives the same verdict.  ``chi2_outcome`` reports the
p-value and the effect size (Cohen's w = sqrt(chi^2 / N)) of a chi^2 test.
"""

from __future__ import annotations

import numpy as np

from repro.particles.ensemble import GridCells, cell_masses, chi2_test, l1_distance, regular_cells, sampling_floor
from repro.particles.rng import Streams

from .registry import FAMILY_ALPHA, Outcome, alpha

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


def chi2_outcome(counts: np.ndarray, p: np.ndarray, extra: dict) -> Outcome:
    """Pearson's chi^2 of ``counts`` against the cell masses ``p``: the p-value, to be >= alpha(), with
    the statistic, the effect size w = sqrt(chi^2 / N) and the L1 distance to p beside its sampling floor."""
    chi = chi2_test(counts, p)
    n = int(np.sum(counts))
    a = alpha()
    return Outcome(chi.pvalue, a, {"chi2": chi.statistic, "dof": chi.dof, "N": n, "alpha": a, "p_value": chi.pvalue,
                                   "effect_size": float(np.sqrt(chi.statistic / n)), "L1": l1_distance(counts, p),
                                   "L1_floor": sampling_floor(p / p.sum(), n).mean, **extra})




def slope_test(x, y, nominal: float) -> dict:
    """The least-squares slope of log y on log x against its nominal value: the two-sided p-value of
    the t statistic (slope - nominal) / stderr (len(x) - 2 degrees of freedom) and the effect size
    slope - nominal."""
    from scipy import stats

    fit = stats.linregress(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)))
    t = (fit.slope - nominal) / fit.stderr if fit.stderr > 0 else np.inf
    return {"p_value": float(2.0 * stats.t.sf(abs(t), len(x) - 2)), "effect_size": float(fit.slope - nominal)}


__all__ = ["FAMILY_ALPHA", "alpha", "streams", "uniform_start", "box_cells", "box_masses", "kept", "chi2_outcome",
           "slope_test"]
