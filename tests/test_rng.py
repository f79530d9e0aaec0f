"""Tests of the particle kernels' random streams (repro.particles.rng, repro.particles.xoshiro).

* the generator is xoshiro256++: the reference code's outputs from the state (0, 0, 0, 1), and a
  plain-Python transcription of its step from another state;
* the uniform draw is the top 53 bits of one output times 2^-53;
* streams are keyed by SeedSequence per task and chunk: chunk k's state is
  SeedSequence(seed, spawn_key=key + parts + (k,)).generate_state(4, uint64); the same key gives
  the same numbers; other chunks, parts, keys and seeds give other streams; no state is all zero;
* the kernels draw from those streams, agent by agent (one random-number path);
* simulate on the Brockett box, S^2, SO(3) and the nilmanifold, and the hybrid stepper, give
  bit-identical results on one and on two threads;
* the ziggurat's layers all have the area V and close at the top;
* the normal draws: mean, second moment, skewness and excess kurtosis within their bounds, a
  Kolmogorov-Smirnov test against N(0, 1), and the fractions beyond |z| > 3 and |z| > 4 against
  2 Phi(-z) (binomial tests); the uniforms: a Kolmogorov-Smirnov test against U(0, 1); draws of
  neighbouring chunks are uncorrelated;
* negative controls: the same normal test rejects a sampler whose tail is dropped and one built
  on the tables of a wrong base abscissa r.

Statistical tests: fixed seeds; this module's family-wise false-failure rate is FAMILY_ALPHA = 1e-3,
split equally (Bonferroni) over its N_TESTS = 9 tests (the seven of ``normal_rejections``, the
uniforms' KS test, the correlation test), each two-sided at ALPHA.  The moment bounds use the
statistics' large-sample normal laws (n = 2^22: the standard errors n^-1/2, (6/n)^1/2 and
(24/n)^1/2 of the mean, skewness and kurtosis); the second moment sum z^2 is exactly chi^2_n.
The negative controls must be rejected; with their fixed seeds that is a fixed outcome, not a
false-failure risk.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy import stats

from repro.particles import coefficients as co
from repro.particles.hybrid import HybridConfig, simulate_hybrid
from repro.particles.rng import CHUNK, Streams, chunk_bounds
from repro.particles.sde import SDEConfig, simulate
from repro.particles.xoshiro import NONZERO, R, Xoshiro256, layer_area, layer_edges, seed_state, ziggurat_tables
from repro.semilinear.reactions import PaperLinear
from repro.spaces import SO3, HeisenbergBox, get_space

FAMILY_ALPHA = 1e-3
N_TESTS = 9
ALPHA = FAMILY_ALPHA / N_TESTS
#: normal draws per distribution test (8 chunk streams of 2^19)
N_NORMAL = 1 << 22
MASK = (1 << 64) - 1


def _threads(n: int) -> int:
    old = numba.get_num_threads()
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    return old


def _on_threads(n: int, run):
    old = _threads(n)
    try:
        return run()
    finally:
        numba.set_num_threads(old)


# ------------------------------------------------------------------ the generator ----

#: outputs 1..10 of the reference xoshiro256++ from the state (s0, s1, s2, s3) = (0, 0, 0, 1)
REFERENCE_0001 = [0x0000000000800000, 0x0000000000800011, 0x0002200000800011, 0x0002200044000020,
                  0x00022000448008A1, 0x01102100802208A0, 0x0114002284200880, 0x0402896644A64095,
                  0x8A14A0A244ACC891, 0x8C88BA4680B20495]


def _reference_outputs(state, n):
    """xoshiro256++ (Blackman and Vigna) on Python integers."""
    s = [int(v) for v in state]
    rotl = lambda x, k: ((x << k) | (x >> (64 - k))) & MASK  # noqa: E731
    out = []
    for _ in range(n):
        out.append((rotl((s[0] + s[3]) & MASK, 23) + s[0]) & MASK)
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
    return out, s


def test_the_generator_is_xoshiro256_plus_plus():
    g = Xoshiro256(np.array([0, 0, 0, 1], np.uint64))
    assert [int(v) for v in g.integers(10)] == REFERENCE_0001
    state = np.random.SeedSequence(7).generate_state(4, np.uint64)
    ref, end = _reference_outputs(state, 1000)
    g = Xoshiro256(state.copy())
    assert [int(v) for v in g.integers(1000)] == ref
    assert [int(v) for v in g.state] == end  # the state row advanced in place


def test_the_uniform_is_the_top_53_bits():
    state = np.random.SeedSequence(8).generate_state(4, np.uint64)
    bits = Xoshiro256(state.copy()).integers(1000)
    u = Xoshiro256(state.copy()).random(1000)
    np.testing.assert_array_equal(u, (bits >> np.uint64(11)).astype(np.float64) * 2.0**-53)
    assert u.min() >= 0.0 and u.max() < 1.0


def test_the_all_zero_state_is_never_used():
    class Zeros:
        def generate_state(self, n, dtype):
            return np.zeros(n, dtype)

    np.testing.assert_array_equal(seed_state(Zeros()), NONZERO)
    assert NONZERO.any()
    with pytest.raises(ValueError):
        Xoshiro256(np.zeros(4, np.uint64))


# ------------------------------------------------------------------ the streams ----

def test_chunk_streams_are_keyed_by_seed_sequence_per_task_and_chunk():
    st = Streams(11, ("sde", "keyed"))
    n = 3 * CHUNK + 5
    rows = st.chunk_states(n, "steps")
    assert rows.shape == (4, 4) and rows.dtype == np.uint64
    words = st.words + Streams(0, ("steps",)).words
    for k in range(4):
        ref = np.random.SeedSequence(11, spawn_key=words + (k,)).generate_state(4, np.uint64)
        np.testing.assert_array_equal(rows[k], ref)
    np.testing.assert_array_equal(st.chunk_states(n, "steps"), rows)  # the same key, the same numbers
    others = [st.chunk_states(n, "jumps"), Streams(11, ("sde", "other")).chunk_states(n, "steps"),
              Streams(12, ("sde", "keyed")).chunk_states(n, "steps")]
    every = np.vstack([rows] + others)
    assert len({tuple(r) for r in every}) == len(every)  # every chunk of every key its own stream
    draws = [g.standard_normal(16) for g in st.chunk_generators(n, "steps")]
    assert len({tuple(d) for d in draws}) == 4


def test_the_kernels_draw_from_the_chunk_streams_agent_by_agent():
    """One step of the a = b = 1 Brockett flow far from the faces: x += sqrt(2 dt) D (g0, g1, x1 g1 - x2 g0),
    with (g0, g1) the next two normals of the agent's chunk stream."""
    box = HeisenbergBox(lo=(-1e3, -1e3, -1e3), hi=(1e3, 1e3, 1e3))
    N, dt, D = 2 * CHUNK + 9, 1e-3, 1.7
    x0 = np.random.default_rng(3).uniform(-1.0, 1.0, (N, 3))
    st = Streams(4, ("draws",))
    run = simulate(box, x0, [dt], SDEConfig(dt=dt, D=D), None, st, progress=False)
    b = chunk_bounds(N)
    g = np.concatenate([s.standard_normal(2 * (b[k + 1] - b[k])).reshape(-1, 2)
                        for k, s in enumerate(st.chunk_generators(N, "steps"))])
    s = D * np.sqrt(2.0 * dt)
    W = np.stack([s * g[:, 0], s * g[:, 1], s * (x0[:, 0] * g[:, 1] - x0[:, 1] * g[:, 0])], axis=1)
    np.testing.assert_allclose(run.positions[-1], x0 + W, rtol=1e-14, atol=0)


def _box_case():
    box = HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))
    return box, box.sample_uniform(np.random.default_rng(1), 8 * CHUNK + 17), SDEConfig(dt=1e-3), None, 0.1


def _sphere_case():
    sp = get_space("sphere")
    return (sp, sp.sample_uniform(np.random.default_rng(2), 8 * CHUNK + 17), SDEConfig(dt=0.01),
            co.ZonalTarget(0.6, (0.6, 0.0, 0.8), sp.volume), 1.0)


def _so3_case():
    sp = SO3("right-invariant")
    return (sp, sp.sample_uniform(np.random.default_rng(3), 8 * CHUNK + 17), SDEConfig(dt=0.01, scheme="midpoint"),
            co.So3DiagonalTarget(0.2), 1.0)


def _nil_case():
    sp = get_space("nilmanifold")
    return sp, sp.sample_uniform(np.random.default_rng(4), 8 * CHUNK + 17), SDEConfig(dt=1e-3), None, 0.1


@pytest.mark.parametrize("case", [_box_case, _sphere_case, _so3_case, _nil_case],
                         ids=["brockett-box", "sphere", "so3", "nilmanifold"])
def test_simulate_is_the_same_on_one_and_two_threads(case):
    """8 CHUNK + 17 agents (a partial chunk) and 50 steps per call: >= SERIAL_WORK agent-steps, so the two-thread
    run runs in parallel."""
    space, x0, cfg, target, t = case()
    runs = [_on_threads(n, lambda: simulate(space, x0, [t / 2, t], cfg, target, Streams(6, ("threads",)),
                                            progress=False)) for n in (1, 2)]
    np.testing.assert_array_equal(runs[0].positions, runs[1].positions)
    assert not np.array_equal(runs[0].positions[0], runs[0].positions[1])
    other = simulate(space, x0, [t / 2, t], cfg, target, Streams(6, ("threads", "other")), progress=False)
    assert not np.array_equal(other.positions[-1], runs[0].positions[-1])


def test_the_hybrid_stepper_is_the_same_on_one_and_two_threads():
    """N >= SERIAL_WORK agents, so that each switching step runs in parallel; a few stopped agents
    feed the kernel estimate and the moving ones stop at the rate k y^d."""
    space = get_space("euclidean")
    target = co.UnionTarget(((0.5, 0.5, 0.5),), 0.3, 0.1, 1.0, "ball")
    N = 400 * CHUNK + 17
    x0 = space.sample_uniform(np.random.default_rng(5), N)
    moving0 = np.random.default_rng(6).random(N) > 0.01
    cfg = HybridConfig(dt=1e-3, eps=0.05, r1=PaperLinear("left", k=20.0), r2=PaperLinear("right", k=20.0))
    runs = [_on_threads(n, lambda: simulate_hybrid(space, target, x0, moving0, [2e-3, 3e-3], cfg,
                                                   Streams(7, ("hybrid-threads",)), progress=False)) for n in (1, 2)]
    assert runs[0].switches.sum() > 1000
    np.testing.assert_array_equal(runs[0].positions, runs[1].positions)
    np.testing.assert_array_equal(runs[0].moving, runs[1].moving)
    np.testing.assert_array_equal(runs[0].switches, runs[1].switches)


# ------------------------------------------------------------ the distributions ----

def test_the_ziggurat_layers_have_equal_areas_and_close():
    x = layer_edges()
    f = np.exp(-0.5 * x * x)
    v = layer_area()
    assert x[-1] == R and np.all(np.diff(x[1:]) > 0)
    areas = x[2:] * (f[1:-1] - f[2:])  # layers 2 .. 255: [0, x_i] x [f(x_i), f(x_{i-1})]
    np.testing.assert_allclose(areas, v, rtol=1e-9)
    assert x[1] * (1.0 - f[1]) == pytest.approx(v, rel=1e-9)  # the top layer reaches y = 1
    assert x[0] * f[-1] == pytest.approx(v, rel=1e-15)  # the base: rectangle [0, x_0] of height f(r)
    assert 0.99 < math.sqrt(math.pi / 2.0) / (256 * v) < 1.0  # the layers cover int_0^inf f with 0.7% to spare


def normal_rejections(z: np.ndarray, alpha: float) -> list[str]:
    """The statistics of the sample ``z`` that reject N(0, 1), each two-sided at level ``alpha``."""
    n = z.size
    zc = stats.norm.isf(alpha / 2.0)
    out = []
    if abs(z.mean()) > zc / math.sqrt(n):
        out.append("mean")
    q = float(np.dot(z, z))
    if 2.0 * min(stats.chi2.cdf(q, n), stats.chi2.sf(q, n)) < alpha:
        out.append("second moment")
    c = z - z.mean()
    m2 = float(np.mean(c * c))
    if abs(float(np.mean(c**3)) / m2**1.5) > zc * math.sqrt(6.0 / n):
        out.append("skewness")
    if abs(float(np.mean(c**4)) / m2**2 - 3.0) > zc * math.sqrt(24.0 / n):
        out.append("kurtosis")
    if stats.kstest(z, "norm").pvalue < alpha:
        out.append("ks")
    for t in (3.0, 4.0):
        k = int(np.count_nonzero(np.abs(z) > t))
        if stats.binomtest(k, n, 2.0 * stats.norm.sf(t)).pvalue < alpha:
            out.append(f"tail {t:g}")
    return out


def _normals(tables=None, seed: int = 2026) -> np.ndarray:
    gens = Streams(seed, ("rng-test",)).chunk_generators(8 * CHUNK, "normal")
    return np.concatenate([g.standard_normal(N_NORMAL // 8, tables) for g in gens])


@pytest.mark.statistical
def test_the_normal_draws_are_standard_normal():
    z = _normals()
    assert np.isfinite(z).all() and np.abs(z).max() > 4.5  # the tail is reached
    assert normal_rejections(z, ALPHA) == []


@pytest.mark.statistical
def test_the_uniform_draws_are_uniform_and_neighbouring_chunks_uncorrelated():
    gens = Streams(2027, ("rng-test",)).chunk_generators(8 * CHUNK, "uniform")
    u = np.concatenate([g.random(1 << 19) for g in gens])
    assert stats.kstest(u, "uniform").pvalue >= ALPHA
    a, b = [g.standard_normal(1 << 20) for g in Streams(2028, ("rng-test",)).chunk_generators(2 * CHUNK, "pair")]
    assert stats.pearsonr(a, b).pvalue >= ALPHA


def test_the_normal_test_rejects_a_sampler_without_its_tail():
    z = _normals(seed=2029)
    assert "tail 4" in normal_rejections(z[np.abs(z) <= R], ALPHA)


def test_the_normal_test_rejects_a_sampler_with_a_wrong_layer_table():
    """The tables of the base abscissa 3.66 instead of R = 3.6542: the 255 layers below the top no longer
    reach y = 1, and the top layer, drawn as often as any other, is about 8 times too large."""
    rej = normal_rejections(_normals(ziggurat_tables(3.66), seed=2030), ALPHA)
    assert rej, rej
