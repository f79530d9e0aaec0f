"""Tests that kill mutants of tests/mutants.toml the rest of the suite let through (fast, exact or
with a stated false-failure rate).

* the equilibrium of A_a^b is 1/a normalized: A f = 0 and int f = 1, for a non-constant a;
* the Haar product rule of SO(3) is a probability rule, exact on a known moment;
* the hybrid stepper's switching: with constant rates, the stops and restarts of one step are
  binomial with the exact probabilities 1 - exp(-q dt) of each state's own rate;
* the compiled reaction pair kernel (the path of pairs that are not one-sided) keeps the cap
  beta of the paper's reaction: it matches an accurate ODE solve of the pair's own formulas;
* the comparison of the linear and semilinear models: the linear run starts at the uniform
  density and ends at its floor-limited error f_delta (it converges to f_delta, not to another law);
* the Euclidean mirror at a face, exactly;
* every chunk of agents draws from its own stream;
* Pearson's chi^2 of the ensembles: its statistic, degrees of freedom and p-value on a worked example;
* a ball target's value just inside and just outside its balls;
* a record names an input only after verifying it against its own sidecar;
* a cached task record whose configuration is not its task's, or whose artifact has another
  byte of the same size, is not trusted.

Statistical tests: fixed seeds; this module's family-wise false-failure rate is FAMILY_ALPHA,
split equally (Bonferroni) over its N_TESTS binomial tests.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy import integrate, stats

from repro import provenance
from repro.grid.builders import euclidean_box_graph
from repro.grid.norms import l1
from repro.grid.operator import assemble
from repro.particles.ensemble import chi2_test
from repro.particles.hybrid import HybridConfig, simulate_hybrid
from repro.particles.reflection import advance
from repro.particles.rng import CHUNK, Streams
from repro.semilinear.compare import ComparisonConfig, comparison_table
from repro.semilinear.reactions import ConstantRate, PaperLinear, TwoSided, pair_flow
from repro.spaces import get_space
from repro.spaces.so3 import as_matrices, haar_rule
from repro.sweep.cache import TaskCache
from repro.sweep.keys import TaskSpec
from repro.targets import UnionTarget, brockett_balls

FAMILY_ALPHA = 1e-4
N_TESTS = 2
ALPHA = FAMILY_ALPHA / N_TESTS


def test_the_equilibrium_is_one_over_a_normalized_and_in_the_kernel():
    g = euclidean_box_graph(get_space("euclidean"), 5)
    a = 1.0 + 0.5 * np.cos(3.0 * g.points[:, 0]) * g.points[:, 1]
    op = assemble(g, a, 2.0 - g.points[:, 2])
    f = op.equilibrium
    assert g.integrate(f) == pytest.approx(1.0, rel=1e-14)
    np.testing.assert_allclose(f * a, (f * a)[0], rtol=1e-13)  # f is proportional to 1/a
    assert np.abs(op.matrix @ f).max() <= 1e-12 * np.abs(op.matrix).max() * f.max()


def test_the_haar_rule_is_a_probability_rule_exact_on_a_moment():
    """sum w = 1 and E[A_11^2] = 1/3 under Haar measure (degree 2, within the rule's exactness)."""
    pts, w = haar_rule(4)
    assert w.sum() == pytest.approx(1.0, rel=1e-14)
    assert float(w @ as_matrices(pts)[:, 0, 0] ** 2) == pytest.approx(1.0 / 3.0, rel=1e-13)


def test_hybrid_switches_with_the_exact_probability_of_each_states_rate():
    """Half the agents move, half are stopped; with r_1 = 4 and r_2 = 1 (constant), one step of dt
    stops Bin(N/2, 1 - exp(-4 dt)) movers and restarts Bin(N/2, 1 - exp(-dt)) stopped agents."""
    space = get_space("euclidean")
    N, dt, q1, q2 = 20_000, 0.05, 4.0, 1.0
    x0 = space.sample_uniform(np.random.default_rng(3), N)
    moving0 = np.arange(N) % 2 == 0
    cfg = HybridConfig(dt=dt, eps=0.1, r1=ConstantRate("left", q1), r2=ConstantRate("right", q2))
    run = simulate_hybrid(space, lambda x: np.zeros(len(x)), x0, moving0, [dt], cfg, Streams(8, ("switch",)),
                          progress=False)
    stops, starts = (int(v) for v in run.switches[0])
    for count, rate in ((stops, q1), (starts, q2)):
        p = stats.binomtest(count, N // 2, -np.expm1(-rate * dt)).pvalue
        assert p >= ALPHA, f"{count} of {N // 2} switched at rate {rate} (p = {p:.3g})"


def test_the_pair_kernel_matches_an_ode_solve_with_the_caps_active():
    """pair_flow for a pair that is not one-sided (PaperLinear with a finite cap, TwoSided) against
    solve_ivp of y_2' = r_1(z)(m - y_2) - r_2(z) y_2, z = y_2 - y^d, from the reactions' own formulas."""
    r1, r2 = PaperLinear("left", k=8.0, beta=2.0), TwoSided("right", k=3.0, beta=1.5)
    y1 = np.array([1.5, 0.2, 2.0, 0.7])
    y2 = np.array([0.1, 1.8, 0.3, 0.9])
    yd = np.array([1.0, 0.4, 1.6, 0.2])
    t = 0.3
    new1, new2 = pair_flow(r1, r2, y1, y2, yd, t)
    for i in range(len(y1)):
        m = y1[i] + y2[i]

        def rhs(_, v):
            z = np.array([v[0] - yd[i]])
            return [r1(z)[0] * (m - v[0]) - r2(z)[0] * v[0]]

        with np.errstate(under="ignore"):  # the error estimate's tiny terms underflow harmlessly
            ref = integrate.solve_ivp(rhs, (0.0, t), [y2[i]], method="DOP853", rtol=1e-12, atol=1e-14).y[0, -1]
        # 1e-7: the kernel is at 1e-8 where the solution crosses a kink of min(k|z|, beta), 1e-11 elsewhere
        assert new2[i] == pytest.approx(ref, rel=1e-7, abs=1e-10), i
        assert new1[i] + new2[i] == pytest.approx(m, rel=1e-14)


def test_the_linear_comparison_starts_at_the_uniform_density_and_ends_at_its_floor():
    cfg = ComparisonConfig(resolution=4, floors=(0.1,), times=(0.0, 60.0), dt=0.5)
    table = comparison_table(cfg)
    lin = table[table.model == "linear"].sort_values("t")
    box = get_space("euclidean")
    g = euclidean_box_graph(box, cfg.resolution)
    yd = UnionTarget(cfg.centers, cfg.radius, 0.0, box.volume).normalize_on(g.w, g.points)
    f = UnionTarget(cfg.centers, cfg.radius, 0.1, box.volume).normalize_on(g.w, g.points)
    assert lin.l1_error.iloc[0] == pytest.approx(l1(g, 1.0 / g.total_volume - yd), rel=1e-9)
    assert lin.floor_limited_error.iloc[0] == pytest.approx(l1(g, f - yd), rel=1e-12)
    assert lin.l1_error.iloc[-1] == pytest.approx(lin.floor_limited_error.iloc[-1], rel=1e-6)


def test_the_euclidean_mirror_reverses_the_normal_part_of_the_step():
    lo, hi = np.zeros(3), np.ones(3)
    x, W = np.array([0.9, 0.5, 0.5]), np.array([0.3, 0.1, 0.0])
    stats_ = np.zeros(3, np.int64)
    advance(0, 0, x, W, 1.0, lo, hi, np.empty(3), stats_)
    np.testing.assert_allclose(x, [0.8, 0.6, 0.5], rtol=0, atol=1e-15)
    np.testing.assert_allclose(W, [-0.3, 0.1, 0.0], rtol=0, atol=0)
    assert stats_[0] == 1


def test_every_chunk_of_agents_has_its_own_stream():
    gens = Streams(2, ("chunks",)).chunk_generators(3 * CHUNK, "steps")
    draws = [g.standard_normal(8) for g in gens]
    assert len(draws) == 3
    assert not np.array_equal(draws[0], draws[1]) and not np.array_equal(draws[1], draws[2])


def test_pearson_chi2_has_k_minus_one_degrees_of_freedom():
    """Counts (10, 20, 30) against equal masses: E = 20, chi^2 = (100 + 0 + 100) / 20 = 10, 2 dof."""
    res = chi2_test(np.array([10.0, 20.0, 30.0]), np.ones(3))
    assert (res.statistic, res.dof, res.bins) == (10.0, 2, 3)
    assert res.pvalue == pytest.approx(np.exp(-5.0), rel=1e-12)  # chi^2_2 survival: exp(-x / 2)


def test_a_ball_target_is_c_one_plus_floor_inside_and_c_floor_outside():
    tgt = brockett_balls()
    centre, r = np.asarray(tgt.centers[0]), tgt.radius
    pts = centre + np.array([[0.99 * r, 0.0, 0.0], [0.0, -0.6 * r, 0.6 * r], [1.01 * r, 0.0, 0.0]])
    np.testing.assert_allclose(tgt(pts), tgt.c * np.array([1 + tgt.floor, 1 + tgt.floor, tgt.floor]), rtol=1e-15)


def test_an_input_is_named_only_after_it_is_verified(tmp_path):
    src = provenance.write_csv(tmp_path / "a.csv", pd.DataFrame({"x": [1.0, 2.0]}), config={"mode": "quick"})
    assert provenance.inputs_of([src], tmp_path)[0]["sha256"] == provenance.read(src)["file"]["sha256"]
    src.write_text(src.read_text().replace("2", "3"))  # same size, another byte
    with pytest.raises(provenance.IntegrityError, match="SHA-256"):
        provenance.inputs_of([src], tmp_path)


def test_a_task_record_with_another_configuration_is_not_trusted(tmp_path):
    spec = TaskSpec("t", "m", "1", (("a", 1.0),))
    cache = TaskCache(tmp_path)
    path = cache.store(spec, {"outputs": {"x": 1.0}}, {})
    assert cache.load(spec)["outputs"] == {"x": 1.0}
    rec = json.loads(path.read_text())
    rec["config"]["params"]["a"] = 2.0  # the key is kept
    path.write_text(json.dumps(rec))
    with pytest.raises(ValueError, match="does not hold the record"):
        cache.load(spec)


def test_a_cached_artifact_with_a_changed_byte_is_not_trusted(tmp_path):
    spec = TaskSpec("t", "m", "1", (("a", 1.0),))
    cache = TaskCache(tmp_path)
    cache.store(spec, {"outputs": {"x": 1.0}, "artifact": bytes(range(64))}, {})
    assert cache.artifact(spec) == bytes(range(64))
    art = cache.artifact_path(spec.key)
    data = bytearray(art.read_bytes())
    data[10] ^= 1
    art.write_bytes(bytes(data))  # same size
    with pytest.raises(ValueError, match="differs from the hash"):
        cache.load(spec)
