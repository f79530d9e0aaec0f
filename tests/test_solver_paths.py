"""Every particle solver path against the path it specializes.

* The scalar fast paths of the box stepper (law b = a with a Heun, midpoint or Ito step; the
  in-ball shortcut of the exact scheme) against the general steps ``step_box`` / ``step_exact``
  (``simulate(..., fast_paths=False)``), from the same draws: equal to rounding.
* The hybrid stepper of eqs. (litSDE2), (ch2marko) with zero switching rates is the SDE of eq.
  (SDEhol) with v = D: its displacement has variance 2 D^2 t in each driven direction (chi^2 test of
  the sum of squares), and its law on the time grid of ``simulate`` is that of ``simulate``
  (two-sample chi^2 test of the histograms).

Statistical tests: fixed seeds; this module's family-wise false-failure rate is FAMILY_ALPHA,
split equally (Bonferroni) over its N_TESTS tests.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from repro.particles import coefficients as co
from repro.particles.ensemble import SphereCells, regular_cells
from repro.particles.hybrid import HybridConfig, simulate_hybrid
from repro.particles.rng import Streams
from repro.particles.sde import SDEConfig, simulate
from repro.semilinear.reactions import PaperLinear
from repro.spaces import EuclideanBox, HeisenbergBox, get_space
from repro.targets import UnionTarget

VARIANCE_CASES = [("euclidean", 0), ("euclidean", 1), ("euclidean", 2), ("heisenberg", 0), ("heisenberg", 1)]
LAW_CASES = ["euclidean", "heisenberg", "sphere"]
FAMILY_ALPHA = 1e-3
N_TESTS = len(VARIANCE_CASES) + len(LAW_CASES)
ALPHA = FAMILY_ALPHA / N_TESTS


# ------------------------------------------------------------ box fast paths ----

def _box_targets(space):
    lo, hi = np.asarray(space.lo), np.asarray(space.hi)
    ball = UnionTarget((tuple(0.5 * (lo + hi)),), 0.3 * float(np.min(hi - lo)), 0.25, space.volume, "ball")
    return {"uniform": None, "cosine": co.CosineTarget(space.lo, space.hi, 0.6, (1, 1, 0)), "balls": ball}


@pytest.mark.parametrize("space_name", ["euclidean", "heisenberg"])
@pytest.mark.parametrize("scheme,target_name,fields", [
    ("heun", "uniform", "all"), ("heun", "cosine", "all"), ("heun", "balls", "all"), ("midpoint", "cosine", "all"),
    ("midpoint", "balls", "all"), ("ito", "cosine", "all"), ("exact", "balls", "all"),
    ("heun", "cosine", "first"), ("ito", "uniform", "first")])
def test_box_fast_path_equals_the_general_step(space_name, scheme, target_name, fields):
    """``fields="first"`` (only X_1 driven: the negative control of thm:stablin's particle check) too."""
    space = get_space(space_name)
    target = _box_targets(space)[target_name]
    D = 1.0 / space.volume if target is None else 1.0 / (space.volume * 2.0)
    x0 = space.sample_uniform(np.random.default_rng(21), 3000)
    cfg = SDEConfig(dt=2e-3, D=D, scheme=scheme, fields=fields)
    runs = [simulate(space, x0, [2e-3, 6e-3], cfg, target, Streams(4, ("fast", space_name)), progress=False,
                     fast_paths=fast) for fast in (True, False)]
    assert runs[0].stats["mirrors"] > 100  # the faces are in play
    np.testing.assert_allclose(runs[0].positions, runs[1].positions, rtol=1e-12, atol=1e-12)
    assert runs[0].stats["mirrors"] == runs[1].stats["mirrors"]


# ------------------------------------------------------- hybrid with zero rates ----

def _still(space, x0, times, D, dt, seed):
    """The hybrid run with zero switching rates: y^d = 0 and no stopped agent, so rho~ - y^d = 0."""
    cfg = HybridConfig(dt=dt, eps=0.1, r1=PaperLinear("left"), r2=PaperLinear("right"), D=D)
    run = simulate_hybrid(space, lambda x: np.zeros(len(x)), x0, np.ones(len(x0), bool), times, cfg,
                          Streams(seed, ("hybrid-still",)), progress=False)
    assert run.moving.all() and run.switches.sum() == 0
    return run


@pytest.mark.statistical
@pytest.mark.parametrize("space_name,k", VARIANCE_CASES)
def test_hybrid_with_zero_rates_has_the_sde_variance(space_name, k):
    """Far from the faces the displacement in a driven direction is N(0, 2 D^2 t): sum d^2 / (2 D^2 t)
    is chi^2 with N degrees of freedom (two-sided test at ALPHA)."""
    cls = EuclideanBox if space_name == "euclidean" else HeisenbergBox
    space = cls(lo=(-50.0, -50.0, -50.0), hi=(50.0, 50.0, 50.0))
    N, D, dt, t = 4000, 1.3, 0.01, 0.2
    run = _still(space, np.zeros((N, 3)), [t], D, dt, 7 + k)
    d = run.positions[-1][:, k]
    s = float(np.sum(d**2) / (2.0 * D * D * t))
    p = 2.0 * min(stats.chi2.cdf(s, N), stats.chi2.sf(s, N))
    assert p >= ALPHA, f"variance {np.mean(d ** 2):.5g} vs 2 D^2 t = {2 * D * D * t:.5g} (p = {p:.3g})"


@pytest.mark.statistical
@pytest.mark.parametrize("space_name", LAW_CASES)
def test_hybrid_with_zero_rates_follows_simulate(space_name):
    """From a concentrated start, on the same time grid, the hybrid swarm and the SDE swarm (f = 1,
    v = D) have the same histogram: two-sample chi^2 (cells with >= 10 agents in all) at ALPHA."""
    space = get_space(space_name)
    N, D, dt, times = 6000, 0.8, 2e-3, [0.02, 0.04]
    rng = np.random.default_rng(31)
    if space_name == "sphere":
        times = [0.1, 0.2]
        x0 = np.tile([0.0, 0.6, 0.8], (N, 1))
        cells = SphereCells(8, 8)
    else:
        lo, hi = np.asarray(space.lo), np.asarray(space.hi)
        x0 = lo + (hi - lo) * (0.2 + 0.1 * rng.random((N, 3)))
        cells = regular_cells(space.lo, space.hi, (6, 6, 6))
    hyb = _still(space, x0, times, D, dt, 11)
    sde = simulate(space, x0, times, SDEConfig(dt=dt, D=D), None, Streams(12, ("sde-twin",)), progress=False)
    table = np.stack([cells.counts(hyb.positions[-1]), cells.counts(sde.positions[-1])])
    table = table[:, table.sum(axis=0) >= 10]
    assert table.shape[1] >= 20  # the swarm has spread over many cells
    p = stats.chi2_contingency(table, correction=False).pvalue
    assert p >= ALPHA, f"hybrid and SDE histograms differ (p = {p:.3g})"


def test_a_stepper_with_its_own_runner_gets_a_free_kernel_integer():
    """register_stepper allocates the next free integer to a stepper that brings its own runner and names
    none, refuses None for the built-in families, keeps integers unique, and is idempotent on re-registration."""
    from repro.particles import codes
    from repro.particles.nilmanifold import STEPPER, run_nilmanifold

    taken = {s.kernel for c, s in codes.STEPPERS.items() if c != "nilmanifold"}
    assert STEPPER.kernel is not None and STEPPER.kernel not in taken
    assert codes.register_stepper("nilmanifold", codes.Stepper(None, "group", run=run_nilmanifold)) is STEPPER
    with pytest.raises(ValueError, match="needs its kernel constant"):
        codes.register_stepper("a-box", codes.Stepper(None, "box"))
    with pytest.raises(ValueError, match="is taken by"):
        codes.register_stepper("a-clash", codes.Stepper(codes.SPHERE, "rotation"))
    own = codes.register_stepper("test-own-runner", codes.Stepper(None, "group", run=run_nilmanifold))
    try:
        assert own.kernel == 1 + max(s.kernel for c, s in codes.STEPPERS.items() if c != "test-own-runner")
        assert len({s.kernel for s in codes.STEPPERS.values()}) == len(codes.STEPPERS)
    finally:
        codes.STEPPERS.pop("test-own-runner", None)
