"""Unit tests of the particle solvers (repro.particles): streams and determinism, exact flows,
reflection, the kernel estimate, the lattice twin's rates, estimators, and bad input."""

from __future__ import annotations

import numba
import numpy as np
import pytest
import scipy.sparse as sps

from repro.errors import ReproInputError
from repro.feedback import controls as feedback_controls
from repro.grid.builders import heisenberg_lattice
from repro.grid.operator import assemble
from repro.particles import coefficients as co
from repro.particles.codes import STEPPERS, stepper
from repro.particles.ensemble import (GridCells, SphereCells, ball_box_volume, binomial_mad, cell_masses, chi2_test,
                                      l1_distance, regular_cells, sampling_floor)
from repro.particles.hybrid import HybridConfig, estimate_density, simulate_hybrid
from repro.particles.kde import BumpKDE, brute_force, normalization
from repro.particles.lattice_twin import JumpChain, linear_twin, semilinear_twin
from repro.particles.reflection import mirror
from repro.particles.rng import CHUNK, Streams
from repro.particles.sde import SDEConfig, rotate_point, simulate
from repro.semilinear.reactions import PaperLinear
from repro.spaces import SO3, EuclideanBox, HeisenbergBox, get_space
from repro.targets import brockett_balls

BROCKETT_BOX = HeisenbergBox(lo=(0.0, 0.0, 0.0), hi=(100.0, 100.0, 100.0))


def _threads(n: int):
    old = numba.get_num_threads()
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    return old


# ------------------------------------------------------------------ determinism ----

@pytest.mark.parametrize("scheme", ["heun", "exact"])
def test_sde_same_for_any_thread_count_and_blocking(scheme):
    target = brockett_balls()
    D = target.c * (1 + target.floor)
    rng = np.random.default_rng(1)
    x0 = co.sample(target, BROCKETT_BOX, rng, 3 * CHUNK + 17)  # several chunks, a partial one
    cfg = SDEConfig(dt=1e-3, D=D, scheme=scheme)
    out = []
    for n in (1, 2):
        old = _threads(n)
        try:
            out.append(simulate(BROCKETT_BOX, x0, [0.2], cfg, target, Streams(5, ("det",))).positions[-1])
        finally:
            numba.set_num_threads(old)
    np.testing.assert_array_equal(out[0], out[1])
    split = simulate(BROCKETT_BOX, x0, [0.05, 0.1, 0.2], cfg, target, Streams(5, ("det",))).positions[-1]
    np.testing.assert_array_equal(out[0], split)


def test_other_streams_differ():
    space = get_space("heisenberg")
    x0 = space.sample_uniform(np.random.default_rng(0), 100)
    a = simulate(space, x0, [0.01], SDEConfig(dt=1e-3), None, Streams(1, ("a",))).positions[-1]
    b = simulate(space, x0, [0.01], SDEConfig(dt=1e-3), None, Streams(1, ("b",))).positions[-1]
    assert not np.array_equal(a, b)


def test_hybrid_and_twin_same_for_any_thread_count():
    space = get_space("euclidean")
    target = co.UnionTarget(((0.5, 0.5, 0.5),), 0.3, 0.0, 1.0, "ball")
    x0 = space.sample_uniform(np.random.default_rng(2), 1500)
    cfg = HybridConfig(dt=1e-3, eps=0.1, r1=PaperLinear("left", k=2.0), r2=PaperLinear("right", k=2.0))
    g = heisenberg_lattice(get_space("heisenberg"), 1 / 8)
    op = assemble(g)
    y0 = np.ones(g.n) / g.total_volume
    res = []
    for n in (1, 2):
        old = _threads(n)
        try:
            h = simulate_hybrid(space, target, x0, np.ones(len(x0), bool), [0.02], cfg, Streams(3, ("h",)))
            t = linear_twin(op, y0, [0.01], 300_000, Streams(3, ("t",)))
            k = BumpKDE(x0, 0.1, len(x0))(space.sample_uniform(np.random.default_rng(9), 200_000))
            y = space.sample_uniform(np.random.default_rng(10), 20_000)
            k_self = BumpKDE(y, 0.05, len(y))(y)  # the queries are the sources (their own cell order)
            res.append((h.positions[-1], h.moving[-1], t.counts[-1], k, k_self))
        finally:
            numba.set_num_threads(old)
    for a, b in zip(*res):
        np.testing.assert_array_equal(a, b)


# ------------------------------------------------------------------ exact flows ----

def test_brockett_step_is_the_exact_flow():
    """With no face in reach one step is the exact flow x3 += x1 c2 - x2 c1 of c1 X1 + c2 X2."""
    from repro.particles.reflection import velocity

    @numba.njit
    def step(x, c):
        W = np.empty(3)
        velocity(1, x, c, W)
        return x + W

    rng = np.random.default_rng(0)
    box = HeisenbergBox(lo=(-10, -10, -10), hi=(10, 10, 10))
    for _ in range(20):
        x, c = rng.uniform(-1, 1, 3), rng.normal(size=2)
        np.testing.assert_allclose(step(x, c), box.flow(x[None], c[None])[0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("space", [get_space("sphere"), SO3("right-invariant"), SO3("left-invariant")],
                         ids=["sphere", "so3-right-invariant", "so3-left-invariant"])
def test_rotation_step_is_the_exact_flow(space):
    code = stepper(space).kernel

    @numba.njit
    def step(c, x):
        R = np.empty((3, 3))
        out = np.empty(x.shape[0])
        rotate_point(code, c, x, R, out)
        return out

    rng = np.random.default_rng(1)
    x = space.sample_uniform(rng, 10)
    c = rng.normal(size=(10, 2))
    got = np.array([step(c[i], x[i]) for i in range(10)])
    np.testing.assert_allclose(got, space.flow(x, c), atol=1e-14)
    assert space.contains(got).all()


def test_steppers_are_named_by_space_codes_with_unique_kernel_constants():
    kernels = [s.kernel for s in STEPPERS.values()]
    assert len(set(kernels)) == len(kernels)
    for space in (get_space("euclidean"), get_space("heisenberg"), get_space("sphere"), SO3("right-invariant"),
                  SO3("left-invariant")):
        assert stepper(space) is STEPPERS[space.code]
    assert stepper(SO3("right-invariant")).kernel != stepper(SO3("left-invariant")).kernel


def test_hybrid_refuses_a_space_without_a_kernel_estimate():
    space = SO3()
    cfg = HybridConfig(dt=1e-2, eps=0.1, r1=PaperLinear("left"), r2=PaperLinear("right"))
    with pytest.raises(ReproInputError, match="switching diffusion runs on euclidean, heisenberg, sphere"):
        simulate_hybrid(space, lambda x: np.ones(len(x)), space.sample_uniform(np.random.default_rng(0), 4),
                        np.ones(4, bool), [0.01], cfg)


def test_so3_target_runs_and_stays_on_so3():
    space = SO3("right-invariant")
    x0 = space.sample_uniform(np.random.default_rng(3), 300)
    run = simulate(space, x0, [0.05], SDEConfig(dt=0.01), co.So3DiagonalTarget(0.2), Streams(0, ("so3",)))
    assert space.contains(run.positions[-1], atol=1e-10).all()


# ------------------------------------------------------------------- reflection ----

def test_conormal_mirror_keeps_steps_horizontal_and_is_D_orthogonal():
    @numba.njit
    def refl(x, k, W):
        W = W.copy()
        mirror(1, 0, x, k, W)
        return W

    rng = np.random.default_rng(4)
    for _ in range(30):
        x = rng.uniform(0.1, 1, 3)
        c = rng.normal(size=2)
        W = np.array([c[0], c[1], x[0] * c[1] - x[1] * c[0]])
        for k in range(3):
            Wr = refl(x, k, W)
            assert Wr[2] == pytest.approx(x[0] * Wr[1] - x[1] * Wr[0], abs=1e-12)  # horizontal at x
            assert Wr[k] == pytest.approx(-W[k], abs=1e-12)  # the normal rate flips
            X = np.array([[1, 0, -x[1]], [0, 1, x[0]]])
            Dm = X.T @ X
            n = np.eye(3)[k]
            M = np.eye(3) - 2 * np.outer(Dm @ n, n) / (n @ Dm @ n)
            np.testing.assert_allclose(M @ Dm @ M.T, Dm, atol=1e-12)  # the step's covariance is kept


@pytest.mark.parametrize("boundary", ["conormal", "normal", "tilted"])
def test_reflection_keeps_agents_inside_even_with_huge_steps(boundary):
    for space in (get_space("heisenberg"), get_space("euclidean")):
        x0 = space.sample_uniform(np.random.default_rng(5), 2000)
        x0[:10] = space.lo  # corners
        x0[10:20] = space.hi
        run = simulate(space, x0, [0.5, 1.0], SDEConfig(dt=0.1, boundary=boundary), None, Streams(0, ("r",)))
        for s in range(2):
            assert space.contains(run.positions[s]).all()
        assert run.stats["clipped_steps"] == 0


def test_absorbing_boundary_loses_agents():
    space = get_space("euclidean")
    x0 = space.sample_uniform(np.random.default_rng(6), 500)
    run = simulate(space, x0, [0.5], SDEConfig(dt=0.01, boundary="absorb"), None, Streams(0, ("abs",)))
    assert run.alive[-1].mean() < 0.1


# ------------------------------------------------------------ kernel estimate ----

@pytest.mark.parametrize("geometry", ["euclidean", "sphere", "narrow"])
def test_kde_matches_brute_force(geometry):
    """Cell-list sums equal all-pairs sums; "narrow" is eps = 0.1 in a box of side 100, where the
    cell count is capped (coarse cells, same sums)."""
    rng = np.random.default_rng(7)
    if geometry == "narrow":
        src = rng.random((1500, 3)) * 100
        src[:500] = src[0] + 0.05 * rng.standard_normal((500, 3))  # a cluster: neighbours within eps
        qry = np.vstack([src[:200] + 0.02, rng.random((200, 3)) * 100])
        kde = BumpKDE(src, 0.1, 1500)
        assert np.prod(kde._grid[2]) <= 2 * 8 * 1500  # capped, not (100 / 0.1)^3
        np.testing.assert_allclose(kde.kernel_sums(qry), brute_force(src, qry, 0.1), rtol=1e-12, atol=1e-14)
        return
    if geometry == "sphere":
        src = get_space("sphere").sample_uniform(rng, 1500)
        qry = get_space("sphere").sample_uniform(rng, 400)
        eps = 0.25
    else:
        src = rng.random((1500, 3)) * 10
        qry = rng.random((400, 3)) * 12 - 1  # some queries outside the sources' bounding box
        eps = 1.5
    kde = BumpKDE(src, eps, 1500, geometry)
    np.testing.assert_allclose(kde.kernel_sums(qry), brute_force(src, qry, eps, geometry), rtol=1e-12, atol=1e-14)
    own = kde.kernel_sums(src, np.arange(1500))
    np.testing.assert_allclose(kde.kernel_sums(src) - own, np.exp(-1.0), rtol=1e-12)
    # the queries are the sources: they are taken in the sources' cell order, and the sums are the same
    np.testing.assert_allclose(kde.kernel_sums(src), brute_force(src, src, eps, geometry), rtol=1e-12, atol=1e-14)
    perm = rng.permutation(len(src))  # the same points in another order take the general path: the same sums
    np.testing.assert_array_equal(kde.kernel_sums(src[perm]), kde.kernel_sums(src)[perm])


def test_kernel_normalization_integrates_to_one():
    import math

    from scipy import integrate

    eps = 0.7
    bump = lambda s: math.exp(-1 / (1 - s * s)) if abs(s) < 1 else 0.0  # noqa: E731
    val, _ = integrate.quad(lambda r: bump(r / eps) * 4 * np.pi * r * r, 0, eps)
    assert normalization(eps) * val == pytest.approx(1.0, rel=1e-10)
    eps = 0.4  # S^2: int over the cap of the geodesic kernel, in polar coordinates about the centre
    val, _ = integrate.quad(lambda t: bump(t / eps) * 2 * np.pi * np.sin(t), 0, eps)
    assert normalization(eps, "sphere") * val == pytest.approx(1.0, rel=1e-10)
    # and the estimate of a uniform sample on S^2 is close to 1 / (4 pi)
    x = get_space("sphere").sample_uniform(np.random.default_rng(8), 20000)
    assert BumpKDE(x, 0.3, len(x), "sphere")(x[:2000], np.arange(2000)).mean() == pytest.approx(1 / (4 * np.pi), rel=0.03)


def test_density_from_stopped_and_self_count():
    rng = np.random.default_rng(10)
    X = rng.random((400, 3))
    moving = rng.random(400) < 0.5
    r = PaperLinear("left", k=1.0), PaperLinear("right", k=1.0)
    base = estimate_density(X, moving, HybridConfig(1e-3, 0.3, *r), "euclidean")
    ref = BumpKDE(X[~moving], 0.3, 400).kernel_sums(X) * normalization(0.3) / 400
    own = np.where(~moving, normalization(0.3) * np.exp(-1.0) / 400, 0.0)
    np.testing.assert_allclose(base, ref - own, rtol=1e-12, atol=1e-15)
    selfc = estimate_density(X, moving, HybridConfig(1e-3, 0.3, *r, self_count=True), "euclidean")
    np.testing.assert_allclose(selfc, ref, rtol=1e-12)
    every = estimate_density(X, moving, HybridConfig(1e-3, 0.3, *r, density_from="all"), "euclidean")
    np.testing.assert_allclose(every, BumpKDE(X, 0.3, 400)(X, np.arange(400)), rtol=1e-12)


@pytest.mark.parametrize("where", ["box", "sphere"])
def test_a_compiled_target_steps_as_the_same_target_called_from_python(where):
    """The hybrid stepper runs all steps between snapshots in one compiled call when it can evaluate
    y^d itself (a UnionTarget, or SphereCapsTarget through ``compiled_form``); a plain function of
    points is called from Python after every step.  Both give the same run bit for bit, and the
    moving count of every step agrees with the states at the snapshots."""
    from repro.examples.run import SphereCapsTarget

    if where == "box":
        space, yd, eps, k = BROCKETT_BOX, brockett_balls(floor=0.0), 5.0, 500.0 * 400
    else:
        space, yd, eps, k = get_space("sphere"), SphereCapsTarget(), 0.1, 0.1
    x0 = space.sample_uniform(np.random.default_rng(12), 400)
    cfg = HybridConfig(0.02, eps, PaperLinear("left", k=k), PaperLinear("right", k=k), D=20.0 if where == "box" else 0.3)
    times = [0.4, 1.0, 2.0]
    compiled = simulate_hybrid(space, yd, x0, np.ones(400, bool), times, cfg, Streams(5, ("c",)))
    called = simulate_hybrid(space, lambda x: yd(x), x0, np.ones(400, bool), times, cfg, Streams(5, ("c",)))
    assert 0 < compiled.switches[:, 0].sum() and 0 < compiled.moving_count[-1] < 400  # agents stop, some still move
    for name in ("positions", "moving", "alive", "moving_count", "switches"):
        np.testing.assert_array_equal(getattr(compiled, name), getattr(called, name), err_msg=name)
    steps = np.round(np.asarray(times) / cfg.dt).astype(int)
    np.testing.assert_array_equal(compiled.moving_count[steps], compiled.moving.sum(axis=1))
    np.testing.assert_array_equal(np.diff(compiled.moving_count), compiled.switches[:, 1] - compiled.switches[:, 0])



# --------------------------------------------------------------- lattice twin ----

def test_twin_rates_give_the_master_equation_of_A():
    """With P = w y: dP/dt = Q^T P for the chain's generator Q must equal -W A W^{-1} P."""
    g = heisenberg_lattice(get_space("heisenberg"), 1 / 6)
    rng = np.random.default_rng(11)
    a, b = rng.uniform(0.5, 2, g.n), rng.uniform(0.5, 2, g.n)
    op = assemble(g, a, b)
    ch = JumpChain.of(op)
    rows = np.repeat(np.arange(g.n), np.diff(ch.indptr))
    prob = np.diff(np.concatenate([[0.0], ch.cumprob]))
    starts = np.zeros(len(ch.cumprob), bool)
    starts[ch.indptr[:-1][np.diff(ch.indptr) > 0]] = True
    prob[starts] = ch.cumprob[starts]
    Q = sps.csr_matrix((ch.q[rows] * prob, (rows, ch.indices)), shape=(g.n, g.n)) - sps.diags(ch.q)
    W = sps.diags(g.w)
    ref = -(W @ op.matrix @ sps.diags(1 / g.w))
    assert abs(Q.T - ref).max() <= 1e-12 * abs(ref).max()


def test_semilinear_twin_conserves_agents():
    from repro.semilinear.model import ClosedLoop

    g = heisenberg_lattice(get_space("heisenberg"), 1 / 6)
    yd = np.ones(g.n) / g.total_volume
    model = ClosedLoop(g, yd, PaperLinear("left", k=10.0), PaperLinear("right", k=10.0))
    run = semilinear_twin(model, yd, np.zeros(g.n), [0.01, 0.02], 0.005, 5000, Streams(0, ("s",)))
    assert (run.counts.sum(axis=1) + run.stopped.sum(axis=1) == 5000).all()


# ----------------------------------------------------------------- estimators ----

def test_binomial_mad_is_exact():
    from scipy import stats

    for n, p in [(10, 0.3), (57, 0.02), (200, 0.5)]:
        k = np.arange(n + 1)
        exact = float(np.sum(stats.binom.pmf(k, n, p) * np.abs(k - n * p)))
        assert binomial_mad(n, np.array([p]))[0] == pytest.approx(exact, rel=1e-10)


def test_grid_cells_bin_nodes_to_themselves():
    box = get_space("heisenberg")
    g = heisenberg_lattice(box, 1 / 8)
    cells = GridCells(g, box.lo, box.hi)
    np.testing.assert_array_equal(cells.node_of(g.points), np.arange(g.n))
    x = box.sample_uniform(np.random.default_rng(12), 200_000)
    # the fraction in each cell estimates its volume
    frac = cells.counts(x) / len(x)
    assert l1_distance(cells.counts(x), g.w / g.total_volume) < 2 * sampling_floor(g.w / g.total_volume, len(x)).mean


def test_ball_box_volume_meets_the_closed_forms_to_rounding():
    """The quadrature of ``ball_box_volume`` (Gauss-Legendre between the kinks, smoothed at each) against
    closed forms, to 3e-14 relative (measured: 6e-15 at most): caps cut off by one face, whose slices meet the face's edges (kinks
    in x_1), pi h^2 (3 r - h) / 3; and a ball inside a box split into 6 x 5 x 4 uneven cells, whose
    volumes, each with its own kinks, add up to 4 pi r^3 / 3."""
    r = 0.7
    for h in (0.05, 0.3, 0.7, 1.1, 1.4):
        cap = ball_box_volume((0.1, 0.2, 0.3), r, (-1.0, 0.2 + r - h, -1.0), (1.2, 1.2, 1.3))
        assert cap == pytest.approx(np.pi * h * h * (3 * r - h) / 3, rel=3e-14, abs=0.0), h
    rng = np.random.default_rng(3)
    edges = [np.sort(np.r_[-1.0, rng.uniform(-0.8, 0.8, k), 1.0]) for k in (5, 4, 3)]
    total = sum(ball_box_volume((0.05, -0.1, 0.15), r, (x0, y0, z0), (x1, y1, z1))
                for x0, x1 in zip(edges[0][:-1], edges[0][1:]) for y0, y1 in zip(edges[1][:-1], edges[1][1:])
                for z0, z1 in zip(edges[2][:-1], edges[2][1:]))
    assert total == pytest.approx(4 * np.pi * r**3 / 3, rel=3e-14, abs=0.0)


def test_cell_masses_of_targets():
    cells = regular_cells((0, 0, 0), (100, 100, 100), (8, 8, 8))
    p = cell_masses(cells, brockett_balls())
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert ball_box_volume((0, 0, 0), 2.0, (0, 0, 0), (5, 5, 5)) == pytest.approx(np.pi / 6 * 8, rel=1e-10)
    tgt = co.CosineTarget((0, 0, 0), (1, 1, 0.25), 0.6, (1, 1, 0))
    q = cell_masses(regular_cells((0, 0, 0), (1, 1, 0.25), (4, 4, 2)), tgt)
    assert q.sum() == pytest.approx(1.0, abs=1e-12) and q.min() > 0
    sc = SphereCells(4, 8)
    assert sc.masses(lambda x: np.full(len(x), 1 / (4 * np.pi))).sum() == pytest.approx(1.0, abs=1e-12)


def test_chi2_pools_small_bins():
    rng = np.random.default_rng(13)
    p = np.concatenate([np.full(10, 0.0999), np.full(10, 0.0001)])
    counts = rng.multinomial(500, p / p.sum())
    res = chi2_test(counts, p)
    assert res.bins < 20 and np.isfinite(res.statistic)


def test_controls_follow_the_feedback_laws():
    box = get_space("heisenberg")
    tgt = co.CosineTarget(box.lo, box.hi, 0.5, (1, 1, 0))
    ct = co.compile_target(tgt, box.lo, box.hi)
    x = box.sample_uniform(np.random.default_rng(14), 50)
    for law in ("diffusion", "ito", "drift"):
        u, v = co.controls_numpy(law, 1.0, ct, box.fields, x)
        fu = feedback_controls(law, lambda p: 1 / tgt(p), lambda p: -tgt.gradient(p) / tgt(p)[:, None] ** 2, box.fields)
        u_ref, v_ref = fu(x)
        np.testing.assert_allclose(v, v_ref, rtol=1e-12)
        np.testing.assert_allclose(u, u_ref, rtol=1e-10, atol=1e-12)


def test_exact_sampling_of_the_ball_target():
    tgt = brockett_balls()
    x = co.sample(tgt, BROCKETT_BOX, np.random.default_rng(15), 50_000)
    cells = regular_cells((0, 0, 0), (100, 100, 100), (8, 8, 8))
    assert chi2_test(cells.counts(x), cell_masses(cells, tgt)).pvalue > 1e-4


# ------------------------------------------------------------------- bad input ----

@pytest.mark.parametrize("call", [
    lambda: Streams(0, ("x",)).chunk_generators(-5),
    lambda: linear_twin(assemble(heisenberg_lattice(get_space("heisenberg"), 1 / 6)),
                        np.ones(heisenberg_lattice(get_space("heisenberg"), 1 / 6).n) * 4, [0.1], -1),
    lambda: sampling_floor(np.array([0.5, 0.5]), 0),
    lambda: BumpKDE(np.zeros((3, 3)), 0.0, 3),
    lambda: BumpKDE(np.zeros((3, 3)), -1.0, 3),
    lambda: normalization(-0.1),
    lambda: HybridConfig(dt=1e-3, eps=0.0, r1=PaperLinear("left"), r2=PaperLinear("right")),
    lambda: HybridConfig(dt=0.0, eps=0.1, r1=PaperLinear("left"), r2=PaperLinear("right")),
    lambda: SDEConfig(dt=-1e-3),
    lambda: SDEConfig(dt=0.0),
    lambda: SDEConfig(dt=1e-3, scheme="euler"),
    lambda: simulate(get_space("heisenberg"), np.full((4, 3), 5.0), [0.1], SDEConfig(dt=1e-2)),
    lambda: simulate(get_space("heisenberg"), np.zeros((4, 3)), [0.015], SDEConfig(dt=1e-2)),
    lambda: linear_twin(assemble(heisenberg_lattice(get_space("heisenberg"), 1 / 6)),
                        -np.ones(heisenberg_lattice(get_space("heisenberg"), 1 / 6).n), [0.1], 10),
    lambda: linear_twin(assemble(heisenberg_lattice(get_space("heisenberg"), 1 / 6)),
                        np.ones(heisenberg_lattice(get_space("heisenberg"), 1 / 6).n), [0.1], 10),
    lambda: sampling_floor(np.array([0.7, 0.5]), 10),
    lambda: simulate_hybrid(get_space("euclidean"), lambda x: -np.ones(len(x)), np.full((3, 3), 0.5), np.ones(3, bool),
                            [0.01], HybridConfig(1e-2, 0.1, PaperLinear("left"), PaperLinear("right"))),
    lambda: co.compile_target(co.UnionTarget(((50, 50, 50),), 10.0, 0.0, 1e6, "ball"), (0, 0, 0), (100, 100, 100)),
    lambda: simulate(EuclideanBox(lo=(0, 0), hi=(1, 1)), np.full((2, 2), 0.5), [0.01], SDEConfig(dt=1e-2)),
], ids=["agents<0 streams", "agents<0 twin", "agents=0 floor", "eps=0", "eps<0", "eps<0 c(eps)", "eps=0 hybrid",
        "dt=0 hybrid", "dt<0", "dt=0", "unknown scheme", "outside box", "not whole steps", "negative density",
        "density of mass 1/4", "masses not summing to 1", "negative target", "target with no floor", "2-d box"])
def test_bad_input_gives_one_line_error(call):
    with pytest.raises(ReproInputError) as err:
        call()
    assert "\n" not in str(err.value) and str(err.value)
