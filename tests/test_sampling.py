"""``repro.particles.coefficients.sample`` draws from the normalized target, for every target type.

Each test draws 200,000 points at a fixed seed and tests their histogram against the target's
exact cell masses (``cell_masses``) with Pearson's chi^2 at level ALPHA; the ball mixture is also
tested on its mass in the balls, c (1 + floor) |balls| (``UnionTarget.support_mass``), by a
binomial test.  Family-wise false-failure rate: at most len(CASES) * 2 * ALPHA = 1.2e-5 over
seeds; the seeds are fixed, so the verdict is the same on every run.  The control of each: the
same sample tested against a target whose mass sits elsewhere (the mixture a ball-floor sampler
draws if it forgets the floor inside the balls) is rejected.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from repro.particles.coefficients import sample
from repro.particles.ensemble import cell_masses, chi2_test, regular_cells
from repro.spaces import get_space
from repro.targets import CosineTarget, UnionTarget

ALPHA = 1e-6
N = 200_000


def _ball(space, floor: float) -> UnionTarget:
    lo, hi = np.asarray(space.lo), np.asarray(space.hi)
    return UnionTarget((tuple(0.5 * (lo + hi)),), 0.45 * float(np.min(hi - lo)), floor, space.volume)


def _two_balls(space, floor: float) -> UnionTarget:
    """Two balls of radius 0.1 in the Brockett box, as in the grid-against-particles study."""
    return UnionTarget(((0.3, 0.3, 0.125), (0.7, 0.7, 0.125)), 0.1, floor, space.volume)


CASES = [("euclidean", "ball", 0.25), ("euclidean", "ball", 1.0), ("heisenberg", "ball", 0.25),
         ("heisenberg", "two-balls", 0.01), ("euclidean", "ball", 0.0), ("heisenberg", "cosine", 0.6)]


def _target(space, kind: str, parameter: float):
    if kind == "ball":
        return _ball(space, parameter)
    if kind == "two-balls":
        return _two_balls(space, parameter)
    return CosineTarget(space.lo, space.hi, parameter, (1, 1, 0))


def _draw(name: str, kind: str, parameter: float):
    space = get_space(name)
    target = _target(space, kind, parameter)
    x = sample(target, space, np.random.default_rng([20261225, CASES.index((name, kind, parameter))]), N)
    cells = regular_cells(space.lo, space.hi, (6, 6, 6))
    return space, target, x, cells


@pytest.mark.parametrize("name,kind,parameter", CASES)
def test_sample_follows_the_target(name, kind, parameter):
    space, target, x, cells = _draw(name, kind, parameter)
    assert np.all(space.contains(x)) and x.shape == (N, 3)
    counts = cells.counts(x)
    assert chi2_test(counts, cell_masses(cells, target)).pvalue >= ALPHA
    if isinstance(target, UnionTarget):
        k = int(target.indicator(x).sum())
        assert stats.binomtest(k, N, target.support_mass).pvalue >= ALPHA
        # the control: a mixture that puts c |balls| (not c (1 + floor) |balls|) in the balls
        if target.floor > 0:
            assert stats.binomtest(k, N, target.c * target.support_volume).pvalue < ALPHA


@pytest.mark.parametrize("name,kind,parameter", [c for c in CASES if c[1] != "cosine"])
def test_the_sampling_test_rejects_another_target(name, kind, parameter):
    """The control: the sample is rejected against a target with another floor (another split of the mass)."""
    space, target, x, cells = _draw(name, kind, parameter)
    other = _target(space, kind, 4.0 * parameter + 0.5)
    assert chi2_test(cells.counts(x), cell_masses(cells, other)).pvalue < ALPHA


def test_support_mass_is_the_mass_in_the_pieces():
    """c (1 + floor) |union| + c floor (|space| - |union|) = 1, and the exact cell masses agree."""
    space = get_space("heisenberg")
    t = _two_balls(space, 0.01)
    assert t.support_mass + t.c * t.floor * (space.volume - t.support_volume) == pytest.approx(1.0, rel=1e-14)
    one = regular_cells(space.lo, space.hi, (2, 2, 2))
    assert cell_masses(one, t).sum() == pytest.approx(1.0, rel=1e-12)
