"""Your own target (repro.targets: GridTarget, FunctionTarget) on the grid and on the particles.

Each property is tested together with a case that violates it (so that the test can fail): the
normalization and every bad input (one-line messages), the multilinear interpolation (exact on
multilinear functions, not on others), the compiled kernel with a grid target (equal to the kernel
with the built-in constant target, different for another target), the exact cell averages, the
projection of a grid solution onto other cells, the time convention of the solver comparison, and
its figure.
"""

from __future__ import annotations

import numpy as np
import pytest

from repro.errors import ReproInputError
from repro.grid.discretize import discretize
from repro.grid.operator import assemble
from repro.particles import coefficients as co
from repro.particles.comparison import ComparisonConfig, compare_curves, compare_solvers
from repro.particles.ensemble import (
    GridCells,
    SphereCells,
    ball_box_volume,
    cell_average,
    cell_masses,
    chi2_test,
    project_onto_cells,
    regular_cells,
    sampling_floor,
)
from repro.particles.rng import Streams
from repro.particles.sde import SDEConfig, simulate
from repro.spaces import get_space
from repro.targets import (
    CosineTarget,
    FunctionTarget,
    GridTarget,
    So3DiagonalTarget,
    SphereCapsTarget,
    UnionTarget,
    ZonalTarget,
)

BOX = get_space("heisenberg")  # [0, 1]^2 x [0, 1/4], volume 1/4 (a power of 2: D / f is exact)
RNG = np.random.default_rng(20240611)


def _bump(x: np.ndarray) -> np.ndarray:
    return 0.3 + np.exp(-0.5 * (((x - np.array([0.4, 0.6, 0.1])) / np.array([0.2, 0.2, 0.06])) ** 2).sum(axis=1))


def _grid_of(fn, shape, lo=BOX.lo, hi=BOX.hi) -> GridTarget:
    axes = [np.linspace(a, b, n) for a, b, n in zip(lo, hi, shape)]
    nodes = np.stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")], axis=1)
    return GridTarget(fn(nodes).reshape(shape), lo, hi)


def _inside(n: int) -> np.ndarray:
    return BOX.sample_uniform(RNG, n)


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and msg == " ".join(msg.split())
    return msg


# --------------------------------------------------------------------- A: one home for targets ----

def test_every_target_type_lives_in_repro_targets_and_the_old_imports_still_work():
    import repro.examples.run as run
    import repro.targets as T

    for name in ("UnionTarget", "CosineTarget", "ZonalTarget", "So3DiagonalTarget", "SphereCapsTarget", "GridTarget",
                 "FunctionTarget"):
        assert getattr(T, name).__module__ == "repro.targets", name
    assert co.CosineTarget is CosineTarget and co.ZonalTarget is ZonalTarget
    assert co.So3DiagonalTarget is So3DiagonalTarget
    assert run.SphereCapsTarget is SphereCapsTarget


def test_unknown_target_type_lists_every_accepted_type():
    with pytest.raises(ReproInputError) as e:
        simulate(BOX, _inside(4), [0.01], SDEConfig(dt=0.01), target=object())
    msg = _one_line(e)
    for name in ("None", "UnionTarget", "caps", "balls", "CosineTarget", "GridTarget", "FunctionTarget", "ZonalTarget",
                 "So3DiagonalTarget"):
        assert name in msg, name
    assert "unknown target type object" in msg


# --------------------------------------------------------------------------- normalization ----

def test_function_target_is_normalized_by_the_space_quadrature():
    f = FunctionTarget(lambda x: 1.0 + x[:, 0] + 2.0 * x[:, 2], BOX, resolution=9)
    assert f.mass == pytest.approx(BOX.volume * (1.0 + 0.5 + 2.0 * 0.125), rel=1e-13)  # int over the box, exactly
    X, W = BOX.quadrature(6)
    assert np.dot(W, f(X)) == pytest.approx(1.0, rel=1e-13)
    assert np.dot(W, f.f(X)) != pytest.approx(1.0, rel=1e-3)  # the raw f is not normalized: the test can fail
    # a multilinear f is its own grid form: the interpolation error is rounding
    assert f.interpolation_error < 1e-13


def test_grid_target_is_normalized_exactly_and_its_interpolation_error_is_measured():
    g = _grid_of(_bump, (9, 7, 5))
    assert g.mass > 0 and g.box_masses(np.array([[BOX.lo, BOX.hi]]))[0] == pytest.approx(1.0, rel=1e-14)
    assert g.max_value == pytest.approx(g(g.nodes()).max(), rel=1e-15)
    coarse, fine = (FunctionTarget(_bump, BOX, resolution=r) for r in (17, 33))
    ratio = coarse.interpolation_error / fine.interpolation_error
    assert 3.0 < ratio < 5.0  # O(h^2): halving h divides it by about 4
    assert fine.interpolation_error < 2e-3
    assert np.dot(fine.grid.values.ravel(), np.ones(fine.grid.values.size)) > 0  # stored normalized, read-only
    with pytest.raises(ValueError):
        fine.grid.values[0, 0, 0] = 1.0


BAD_FUNCTIONS = [
    ("negative", lambda x: x[:, 0] - 0.5, "negative"),
    ("non-finite", lambda x: np.where(x[:, 0] > 0.5, np.nan, 1.0), "non-finite"),
    ("zero mass", lambda x: np.zeros(len(x)), "integral 0"),
    ("wrong shape", lambda x: x, "one value per point"),
    ("wrong dimension", lambda x: x[:, 3], "raised IndexError"),
    ("not callable", 3.0, "must be a callable"),
]


@pytest.mark.parametrize("f,says", [b[1:] for b in BAD_FUNCTIONS], ids=[b[0] for b in BAD_FUNCTIONS])
def test_function_target_bad_input_one_line(f, says):
    with pytest.raises(ReproInputError) as e:
        FunctionTarget(f, BOX)
    assert says in _one_line(e)


def test_function_target_good_input_passes_the_same_checks():
    FunctionTarget(lambda x: x[:, 0] + 0.5, BOX)  # the negative cases above, made right


BAD_GRIDS = [
    ("negative", dict(values=-np.ones((2, 2, 2))), "must be >= 0"),
    ("non-finite", dict(values=np.full((2, 2, 2), np.inf)), "non-finite"),
    ("zero mass", dict(values=np.zeros((2, 2, 2))), "has mass 0"),
    ("wrong dimension", dict(values=np.ones((2, 2))), "2 axes"),
    ("one node", dict(values=np.ones((2, 1, 2))), ">= 2 nodes"),
    ("gradients", dict(values=np.ones((2, 2, 2)), gradients=np.ones((2, 2, 2, 2))), "one gradient of 3"),
    ("box", dict(values=np.ones((2, 2, 2)), hi=(1.0, 0.0, 1.0)), "lo < hi"),
]


@pytest.mark.parametrize("kw,says", [b[1:] for b in BAD_GRIDS], ids=[b[0] for b in BAD_GRIDS])
def test_grid_target_bad_input_one_line(kw, says):
    args = dict(lo=BOX.lo, hi=BOX.hi) | kw
    with pytest.raises(ReproInputError) as e:
        GridTarget(**args)
    assert says in _one_line(e)


def test_solvers_refuse_a_target_they_cannot_use_in_one_line():
    x0, cfg = _inside(4), SDEConfig(dt=0.01)
    cases = [
        (GridTarget(np.ones((2, 2, 2)), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)), cfg, "not the box"),
        (GridTarget(np.ones((2, 2)), (0.0, 0.0), (1.0, 1.0)), cfg, "3-d boxes"),
        (FunctionTarget(lambda x: x[:, 0], BOX), cfg, "bounded below"),
        (FunctionTarget(_bump, BOX), SDEConfig(dt=0.01, law="ito"), "grad="),
    ]
    for target, c, says in cases:
        with pytest.raises(ReproInputError) as e:
            simulate(BOX, x0, [0.01], c, target)
        assert says in _one_line(e), says
    so3 = get_space("so3")
    with pytest.raises(ReproInputError) as e:
        simulate(so3, so3.sample_uniform(RNG, 4), [0.01], cfg, FunctionTarget(lambda x: 1 + x[:, 0] ** 2, so3))
    assert "box spaces" in _one_line(e) and "So3DiagonalTarget" in str(e.value)
    sphere = get_space("sphere")
    with pytest.raises(ReproInputError) as e:
        shell = _grid_of(_bump, (3, 3, 3), (-1.1,) * 3, (1.1,) * 3)
        simulate(sphere, sphere.sample_uniform(RNG, 4), [0.01], cfg, shell)
    assert "FunctionTarget also on S^2" in _one_line(e)
    with pytest.raises(ReproInputError) as e:
        FunctionTarget(_bump, BOX).gradient(x0)
    assert "grad=" in _one_line(e)
    # the same targets, made right, run
    grad = FunctionTarget(_bump, BOX, grad=lambda x: np.zeros_like(x), resolution=5)
    simulate(BOX, x0, [0.01], SDEConfig(dt=0.01, law="ito"), grad)


# -------------------------------------------------------------------------- interpolation ----

def _multilinear(c):
    def f(x):
        return (c[0] + c[1] * x[:, 0] + c[2] * x[:, 1] + c[3] * x[:, 2] + c[4] * x[:, 0] * x[:, 1]
                + c[5] * x[:, 1] * x[:, 2] + c[6] * x[:, 0] * x[:, 2] + c[7] * x[:, 0] * x[:, 1] * x[:, 2])

    def grad(x):
        return np.stack([c[1] + c[4] * x[:, 1] + c[6] * x[:, 2] + c[7] * x[:, 1] * x[:, 2],
                         c[2] + c[4] * x[:, 0] + c[5] * x[:, 2] + c[7] * x[:, 0] * x[:, 2],
                         c[3] + c[5] * x[:, 1] + c[6] * x[:, 0] + c[7] * x[:, 0] * x[:, 1]], axis=1)
    return f, grad


def test_grid_interpolation_is_exact_on_multilinear_functions():
    f, grad = _multilinear(np.array([3.0, 0.4, -0.7, 1.3, 0.25, -0.6, 0.9, 0.8]))
    g = _grid_of(f, (5, 4, 6))
    x = np.concatenate([_inside(2000), g.nodes()])
    scale = np.abs(f(x)).max()
    assert np.abs(g(x) * g.mass - f(x)).max() <= 1e-12 * scale
    assert np.abs(g.gradient(x) * g.mass - grad(x)).max() <= 1e-12 * np.abs(grad(x)).max()
    z, w = np.polynomial.legendre.leggauss(2)  # 2 Gauss nodes per axis integrate a multilinear f exactly
    box = np.array([[0.13, 0.31, 0.02], [0.77, 0.52, 0.2]])
    pts = [a + (z + 1) / 2 * (b - a) for a, b in box.T]
    wts = [w * (b - a) / 2 for a, b in box.T]
    P = np.stack([m.ravel() for m in np.meshgrid(*pts, indexing="ij")], axis=1)
    Wq = np.prod(np.stack([m.ravel() for m in np.meshgrid(*wts, indexing="ij")], axis=1), axis=1)
    assert g.box_masses(box[None])[0] * g.mass == pytest.approx(np.dot(Wq, f(P)), rel=1e-13)
    # a quadratic is not multilinear: the same grid misses it, so the test can fail
    q = _grid_of(lambda x: 1.0 + x[:, 0] ** 2, (5, 4, 6))
    assert np.abs(q(x) * q.mass - (1.0 + x[:, 0] ** 2)).max() > 1e-3


def test_grid_target_of_fewer_coordinates_and_given_gradients():
    g2 = GridTarget(np.arange(1.0, 13.0).reshape(3, 4), (0.0, 0.0), (1.0, 2.0))  # 1 + 8 x_1 + 1.5 x_2, mass 13
    assert g2.mass == pytest.approx(13.0, rel=1e-14)
    np.testing.assert_allclose(g2.gradient(np.array([[0.3, 1.1]])), [[8.0 / 13, 1.5 / 13]], rtol=1e-13)
    f, grad = _multilinear(np.array([3.0, 0.4, -0.7, 1.3, 0.25, -0.6, 0.9, 0.8]))
    own = FunctionTarget(f, BOX, grad=grad, resolution=(3, 4, 5))
    x = _inside(500)
    np.testing.assert_allclose(own.grid.gradient(x), own.gradient(x), rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------------- compiled kernel ----

@pytest.mark.parametrize("law,factor,scheme", [("diffusion", 4.0, "heun"), ("diffusion", 4.0, "midpoint"),
                                               ("ito", 2.0, "heun"), ("drift", 1.0, "drift")])
def test_kernel_with_a_constant_grid_target_is_the_kernel_with_the_uniform_target(law, factor, scheme):
    """f = 1/|box| = 4 on a grid: v = D' / 4 (diffusion), D' / 2 (ito), D' (drift) equals v = D for f = 1
    when D' = factor D, so the paths are the same to the last bit (the draws are the same)."""
    x0, times = _inside(700), [0.01, 0.03]
    base = simulate(BOX, x0, times, SDEConfig(dt=1e-3, D=0.7, law=law, scheme=scheme), None, Streams(3, ("k",)))
    scaled = SDEConfig(dt=1e-3, D=0.7 * factor, law=law, scheme=scheme)
    flat = GridTarget(np.ones((5, 3, 5)), BOX.lo, BOX.hi)  # spacings 1/4, 1/2, 1/16: its mass is exactly 1/4
    same = simulate(BOX, x0, times, scaled, flat, Streams(3, ("k",)))
    np.testing.assert_array_equal(same.positions, base.positions)
    tilted = _grid_of(lambda x: 1.0 + 0.5 * x[:, 0], (5, 3, 5))
    other = simulate(BOX, x0, times, scaled, tilted, Streams(3, ("k",)))
    assert np.abs(other.positions - base.positions).max() > 1e-6  # another target moves them otherwise


def test_kernel_fast_path_and_general_step_agree_for_a_grid_target():
    own = FunctionTarget(_bump, BOX, resolution=17)
    x0 = co.sample(own.grid, BOX, RNG, 600)
    cfg = SDEConfig(dt=1e-3, D=1.0)
    fast = simulate(BOX, x0, [0.02], cfg, own, Streams(4, ("f",)))
    slow = simulate(BOX, x0, [0.02], cfg, own, Streams(4, ("f",)), fast_paths=False)
    np.testing.assert_allclose(fast.positions, slow.positions, rtol=0, atol=1e-12)
    assert fast.stats["target"] == "function"
    t = co.compile_target(own, BOX.lo, BOX.hi)
    x = _inside(50)
    np.testing.assert_array_equal(t.density(x), own.grid(x))  # the kernels' f is the grid form
    assert t.meta["interpolation_error"] == own.interpolation_error


def test_compiled_target_functions_evaluate_the_grid_target():
    own = FunctionTarget(_bump, BOX, resolution=9)
    t = co.compile_target(own, BOX.lo, BOX.hi)
    x = _inside(200)
    f = np.array([co.f_value(t.kind, t.params, t.centers, t.lut, xi) for xi in x])
    np.testing.assert_allclose(f, own.grid(x), rtol=1e-14)
    g = np.empty(3)
    grads = []
    for xi in x:
        co.f_gradient(t.kind, t.params, xi, g)
        grads.append(g.copy())
    np.testing.assert_allclose(grads, own.grid.gradient(x), rtol=1e-13, atol=1e-13)
    assert np.abs(f - own(x)).max() > 1e-6  # the grid form is not f itself (9 nodes per axis)


ALPHA = 1e-3  # the level of the statistical test below: fixed seed, so a reproducible verdict


def test_sde_keeps_a_grid_target_stationary():
    """Agents drawn i.i.d. from a grid target stay so under the SDE with v = D / f (Heun): the chi^2
    test of their 4^3 histogram at t = 0.5 against the exact cell masses passes at level ALPHA (a
    correct kernel fails it with probability ALPHA over seeds).  The Ito reading (v held at its start
    value: the law drifts toward f^2 / int f^2) fails the same test."""
    own = FunctionTarget(_bump, BOX, resolution=33)
    cells = regular_cells(BOX.lo, BOX.hi, (4, 4, 4))
    p = cell_masses(cells, own.grid)
    st = Streams(11, ("stationary",))
    x0 = co.sample(own.grid, BOX, st.generator("x0"), 10_000)
    pvalue = {}
    for scheme in ("heun", "ito"):
        run = simulate(BOX, x0, [0.5], SDEConfig(dt=1e-3, D=4.0, scheme=scheme), own, st.child("sde"))
        pvalue[scheme] = chi2_test(cells.counts(run.positions[-1]), p).pvalue
    assert pvalue["heun"] >= ALPHA
    assert pvalue["ito"] < ALPHA


@pytest.mark.parametrize("name", ["sphere", "nilmanifold"])
def test_sde_keeps_a_function_target_stationary_on_a_closed_manifold(name):
    """A FunctionTarget on S^2 (f = 1 + 0.6 x3, the zonal target) and on the nilmanifold (f = 1 + 0.5
    cos(2 pi x1), invariant under Gamma) runs on the particle kernels through its grid form (f at
    x / |x| on a grid around the sphere; at the reduction mod Gamma of each node of [0, 1]^3): agents
    drawn from the target stay so under the Heun scheme (chi^2 at level ALPHA against the exact cell
    masses: 8 x 4 equal-area cells of the sphere, 4^3 cells of the fundamental domain), and the Ito
    reading fails the same test."""
    space = get_space(name)
    if name == "sphere":
        own = FunctionTarget(lambda x: 1.0 + 0.6 * x[:, 2], space)
        exact = ZonalTarget(0.6, volume=space.volume)
        cells = SphereCells(8, 4)
        p, dt = cells.masses(exact, space.volume), 0.01
        x = space.sample_uniform(RNG, 100)
        np.testing.assert_allclose(own(x), exact(x), rtol=1e-12)  # the same density, normalized by quadrature
    else:
        own = FunctionTarget(lambda x: 1.0 + 0.5 * np.cos(2.0 * np.pi * x[:, 0]), space)
        exact = own
        cells = regular_cells((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (4, 4, 4))
        p, dt = cell_masses(cells, own), 0.005
    assert own.interpolation_error < 1e-3
    st = Streams(12, ("stationary-manifold", name))
    x0 = co.sample(exact, space, st.generator("x0"), 20_000)
    pvalue = {}
    for scheme in ("heun", "ito"):
        run = simulate(space, x0, [1.0], SDEConfig(dt=dt, D=1.0 / space.volume, scheme=scheme), own, st.child("sde"))
        pvalue[scheme] = chi2_test(cells.counts(run.positions[-1]), p).pvalue
    assert pvalue["heun"] >= ALPHA
    assert pvalue["ito"] < ALPHA


# --------------------------------------------------------------------------- cells ----

@pytest.fixture(scope="module")
def lattice():
    g = discretize(BOX, 8)
    return g, GridCells(g, BOX.lo, BOX.hi)


def test_cell_average_is_exact_for_balls(lattice):
    g, cells = lattice
    ball = UnionTarget(((0.45, 0.5, 0.125), (0.8, 0.2, 0.12)), 0.11, 0.05, BOX.volume)
    y = cell_average(ball, g, BOX)
    assert np.dot(g.w, y) == pytest.approx(1.0, rel=1e-12)
    boxes = np.array([[[e[0] for e in b], [e[1] for e in b]] for b in _some_cell_boxes(cells)])
    for i, (lo, hi) in zip(_some_cells(cells), boxes):
        exact = ball.c * (sum(ball_box_volume(c, ball.radius, lo, hi) for c in ball.centers) + ball.floor * g.w[i])
        assert y[i] * g.w[i] == pytest.approx(exact, rel=1e-12)
    nodal = ball.normalize_on(g.w, g.points)  # sampling at the nodes is another thing: the test can fail
    assert np.abs(g.w * (nodal - y)).sum() > 1e-2


def _some_cells(cells):
    col = cells.x3_edges
    return [int(cells._node[cells._off[c] + 1]) for c in (0, len(col) // 2, len(col) - 1)]


def _some_cell_boxes(cells):
    from repro.particles.ensemble import _cell_boxes

    b = _cell_boxes(cells)
    return [list(zip(b[i, 0], b[i, 1])) for i in _some_cells(cells)]


def test_cell_average_of_grid_and_function_targets(lattice):
    g, cells = lattice
    own = FunctionTarget(_bump, BOX, resolution=33)
    exact = cell_average(own.grid, cells)  # the interpolant's exact cell integrals
    assert np.dot(g.w, exact) == pytest.approx(1.0, rel=1e-12)
    quad = cell_average(own, g, BOX, order=4)  # f itself, by Gauss-Legendre in each cell
    assert np.dot(g.w, quad) == pytest.approx(1.0, rel=1e-12)
    assert np.abs(g.w * (quad - exact)).sum() <= 2 * own.interpolation_error
    cos = CosineTarget(BOX.lo, BOX.hi, 0.6, (1, 1, 0))
    np.testing.assert_allclose(cell_average(cos, cells), cell_average(lambda x: cos(x), cells, order=6), rtol=1e-10)
    sphere = get_space("sphere")
    sg = discretize(sphere, 6)
    z = cell_average(ZonalTarget(0.5, volume=sphere.volume), sg, sphere)  # no cells on S^2: the nodal rule
    assert np.dot(sg.w, z) == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ReproInputError) as e:
        cell_average(own, g)
    assert "space" in _one_line(e)


def test_projection_onto_other_cells_keeps_each_cells_mass(lattice):
    g, cells = lattice
    y = cell_average(FunctionTarget(_bump, BOX, resolution=9), cells)
    np.testing.assert_allclose(project_onto_cells(y, cells, cells), g.w * y, rtol=1e-12)
    L1 = regular_cells(BOX.lo, BOX.hi, (3, 4, 5))
    P = project_onto_cells(y, cells, L1)
    assert P.sum() == pytest.approx(1.0, rel=1e-12)
    uniform = project_onto_cells(np.full(g.n, 1.0 / BOX.volume), cells, L1)
    np.testing.assert_allclose(uniform, L1.volumes / BOX.volume, rtol=1e-12)  # a constant projects exactly
    assert np.abs(P - L1.volumes / BOX.volume).sum() > 0.05  # and a bump does not look uniform
    with pytest.raises(ReproInputError) as e:
        project_onto_cells(y, cells, regular_cells((0, 0, 0), (1, 1, 1), (2, 2, 2)))
    assert "same box" in _one_line(e)


# ---------------------------------------------------------------------- the comparison ----

def test_compare_curves_on_a_tiny_problem():
    p = np.array([0.5, 0.25, 0.25])
    grid = np.array([[1.0, 0.0, 0.0], [0.5, 0.25, 0.25]])
    counts = np.array([[4, 0, 0], [2, 1, 1]])
    c = compare_curves([0.0, 1.0], 2.0, p, grid, counts)
    np.testing.assert_allclose(c.grid_l1, [1.0, 0.0])
    np.testing.assert_allclose(c.particle_l1, [1.0, 0.0])
    np.testing.assert_allclose(c.between_l1, [0.0, 0.0])
    np.testing.assert_allclose(c.grid_times, [0.0, 4.0])
    assert c.floor == pytest.approx(sampling_floor(p, 4).mean)
    with pytest.raises(ReproInputError) as e:
        compare_curves([0.0, 1.0], 1.0, p, grid, np.array([[4, 0, 0], [2, 1, 0]]))
    assert "same N" in _one_line(e)


def test_compare_solvers_matches_time_by_d_squared(lattice):
    """The SDE at time t is the grid at D^2 t: (D = 2, t) and (D = 1, 4 t) give the same grid masses,
    (D = 1, t) others; the particles start from the same initial law on the same cells."""
    g, _ = lattice
    own = FunctionTarget(_bump, BOX, resolution=9)
    start = CosineTarget(BOX.lo, BOX.hi, 0.8, (1, 0, 0))
    run = {}
    for D, T in ((2.0, 0.01), (1.0, 0.04), (1.0, 0.01)):
        cfg = ComparisonConfig(times=(0.0, T), dt=T / 4, D=D, n_agents=400, cells=3)
        run[D, T] = compare_solvers(BOX, own, cfg, initial=start, graph=g)
    np.testing.assert_allclose(run[2.0, 0.01].grid_masses, run[1.0, 0.04].grid_masses, rtol=1e-10)
    assert np.abs(run[1.0, 0.01].grid_masses[1] - run[1.0, 0.04].grid_masses[1]).sum() > 1e-3
    c = run[2.0, 0.01]
    assert c.grid_l1[1] < c.grid_l1[0] and c.counts.sum(axis=1).tolist() == [400, 400]
    assert c.meta["interpolation_error"] == own.interpolation_error and c.meta["grid_nodes"] == g.n


def test_solver_comparison_figure_reads_results_only(monkeypatch):
    import repro.grid.stepping as stepping
    import repro.particles.sde as sde
    from repro.plotting.figures import solver_comparison

    c = compare_curves([0.0, 1.0, 2.0], 1.0, np.array([0.5, 0.5]), np.array([[1.0, 0.0], [0.6, 0.4], [0.5, 0.5]]),
                       np.array([[9, 1], [6, 4], [5, 5]]), {"space": "heisenberg", "cells": 2})

    def fail(*_, **__):
        raise AssertionError("a figure ran a solver")

    monkeypatch.setattr(sde, "simulate", fail)
    monkeypatch.setattr(stepping, "exp_step", fail)
    fig = solver_comparison(c)
    ax = fig.axes[0]
    assert len(ax.get_lines()) == 4 and ax.get_yscale() == "log"
    np.testing.assert_allclose(ax.get_lines()[1].get_ydata(), np.where(c.particle_l1 > 0, c.particle_l1, np.nan))
    with pytest.raises(ReproInputError) as e:
        solver_comparison({"grid_l1": [1.0]})
    assert "SolverComparison" in _one_line(e)


def test_compare_solvers_assembles_the_grid_with_the_edge_mean_it_is_given():
    """ComparisonConfig(mean=...) reaches the grid: on a ball target (b jumps by 5) the harmonic and the
    arithmetic grids give other cell masses, each that of exp_step with assemble(..., mean=...) itself."""
    from repro.grid.operator import DEFAULT_MEAN, MEANS
    from repro.grid.stepping import exp_step
    from theorems.particles_sdehol import ball_target

    target = ball_target(BOX)
    g = discretize(BOX, 8)
    grid, cells = GridCells(g, BOX.lo, BOX.hi), regular_cells(BOX.lo, BOX.hi, (4, 4, 4))
    f = cell_average(target, grid)
    masses = {}
    for mean in MEANS:
        cfg = ComparisonConfig(times=(0.01,), dt=0.01, D=1.0, scheme="exact", n_agents=10, cells=4, resolution=8,
                               mean=mean)
        r = compare_solvers(BOX, target, cfg, graph=g)
        assert r.meta["mean"] == mean
        y = exp_step(assemble(g, 1.0 / f, 1.0 / f, mean=mean), cell_average(None, grid), 0.01)
        np.testing.assert_allclose(r.grid_masses[0], project_onto_cells(y, grid, cells), rtol=1e-13, atol=1e-15)
        masses[mean] = r.grid_masses[0]
    assert np.abs(masses["harmonic"] - masses["arithmetic"]).sum() > 1e-4
    assert ComparisonConfig(times=(0.01,), dt=0.01).mean == DEFAULT_MEAN
