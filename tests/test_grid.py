"""Unit tests of the grid core: builders, the operator A_a^b, norms, spectra and time steppers."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from repro.errors import ReproInputError
from repro.grid.builders import euclidean_box_graph, heisenberg_lattice
from repro.grid.kernels import CSRMatVec
from repro.grid.norms import l1, l2a, linf
from repro.grid.operator import MEANS, assemble
from repro.grid.spectrum import low_spectrum
from repro.grid.stepping import ImplicitEuler, exp_step
from repro.spaces import EuclideanBox, HeisenbergBox

BOX = HeisenbergBox(hi=(1.0, 1.0, 0.25))


def _coeffs(g):
    a = 1.0 + 0.5 * np.cos(3 * g.points[:, 0])
    b = 0.5 + g.points[:, 1] ** 2
    return a, b


@pytest.fixture(scope="module")
def lattice():
    return heisenberg_lattice(BOX, 1 / 8)


def test_lattice_edges_are_exact_flows():
    """Every edge joins p to an exact time-h flow e^{+-hY}p, Y in {X1, X2, X1+X2, X1-X2} (away from the
    x3-faces, where clamping moves the endpoint by at most (|x1| + |x2|) h <= 2h)."""
    cube = HeisenbergBox(hi=(1.0, 1.0, 1.0))
    g = heisenberg_lattice(cube, 1 / 8)
    h = g.meta["h"]
    i, j, _ = g.edges
    p, q = g.points[i], g.points[j]
    flows = [cube.flow(p, np.tile(c, (len(p), 1))) for c in ([h, 0], [0, h], [h, h], [h, -h])]
    flows += [cube.flow(p, np.tile(c, (len(p), 1))) for c in ([-h, 0], [0, -h], [-h, -h], [-h, h])]
    hit = np.zeros(len(p), bool)
    for fp in flows:
        hit |= np.all(np.abs(fp - q) < 1e-12, axis=1)
    interior = (p[:, 2] > 2 * h) & (p[:, 2] < cube.hi[2] - 2 * h)
    assert hit[interior].all()
    assert interior.sum() > 0.3 * len(p)


def test_lattice_volume_exact_and_connected(lattice):
    assert abs(lattice.total_volume - BOX.volume) < 1e-14 * BOX.volume
    rep = lattice.report()
    assert rep["components"] == 1 and rep["isolated_nodes"] == 0


def test_two_edge_lattice_splits_by_parity():
    g = heisenberg_lattice(BOX, 1 / 8, edges="two", boundary="drop")
    assert g.components[0] >= 2


def test_drop_boundary_has_spurious_low_modes():
    """The 'drop' face treatment loses modes near the box edges: lambda_1 falls under refinement."""
    lam = [low_spectrum(assemble(heisenberg_lattice(BOX, h, boundary="drop")), k=2).values[1] for h in (1 / 8, 1 / 16)]
    lam_clamp = [low_spectrum(assemble(heisenberg_lattice(BOX, h)), k=2).values[1] for h in (1 / 8, 1 / 16)]
    assert lam[1] < 0.75 * lam[0] and lam[1] < 0.2 * lam_clamp[1]


@pytest.mark.parametrize("mean", sorted(MEANS))
def test_operator_exact_properties(lattice, mean):
    g = lattice
    a, b = _coeffs(g)
    op = assemble(g, a, b, mean=mean)
    A = op.matrix
    rng = np.random.default_rng(1)
    u, v = rng.standard_normal((2, g.n))
    scale = np.abs(A).max() * np.abs(u).max()
    assert abs(g.integrate(A @ u)) <= 1e-13 * scale * g.total_volume
    assert np.abs(A @ (1.0 / a)).max() <= 1e-13 * scale
    off = A.copy()
    off.setdiag(0.0)
    assert off.data.max() <= 0.0
    lhs, rhs = op.inner(A @ u, v), op.inner(u, A @ v)
    assert abs(lhs - rhs) <= 1e-13 * (abs(lhs) + abs(rhs))
    assert abs(op.form(u, v) - lhs) <= 1e-12 * abs(lhs)


def test_euclidean_graph_is_the_neumann_laplacian():
    g = euclidean_box_graph(EuclideanBox(lo=(0.0,), hi=(1.0,)), 10)
    A = assemble(g).matrix.toarray()
    h = 0.1
    ref = (np.diag([1.0] + [2.0] * 8 + [1.0]) - np.diag(np.ones(9), 1) - np.diag(np.ones(9), -1)) / h**2
    assert np.allclose(A, ref, rtol=1e-13, atol=0)


def test_norms(lattice):
    g = lattice
    u = np.cos(g.points[:, 0])
    a = np.full(g.n, 2.0)
    assert l1(g, u) == pytest.approx(float(np.dot(g.w, np.abs(u))), rel=1e-15)
    assert linf(-u) == pytest.approx(np.abs(u).max())
    assert l2a(g, a, u) == pytest.approx(np.sqrt(2 * np.dot(g.w, u**2)), rel=1e-14)


def test_low_spectrum_matches_dense(lattice):
    op = assemble(lattice, *_coeffs(lattice))
    dense = np.sort(sla.eigvals(op.matrix.toarray()).real)[:6]
    for method in ("dense", "shift-invert", "lobpcg"):
        spec = low_spectrum(op, k=6, method=method, tol=1e-10)
        assert np.allclose(spec.values, dense, rtol=1e-6, atol=1e-9), method
        # eigenvectors are L^2_a-orthonormal and satisfy A phi = lam phi
        V = spec.vectors
        G = V.T @ ((lattice.w * op.a)[:, None] * V)
        assert np.allclose(G, np.eye(6), atol=1e-6)


def test_shift_invert_converges_when_the_coefficients_span_six_orders():
    """The operator of the thm:stablin/gap control at delta = 1e-3 (diffusion law, two target balls on
    the nilmanifold, 2401 nodes): its diagonal spans 0.34 to 3.5e5 and a cluster of hundreds of
    eigenvalues sits at 0.3447.  The shift-invert solve of the gap (k = 2, as ``gap_of``; the shift from
    the smallest diagonal entry) gives the dense solve's lambda_0, lambda_1; with the old shift (from
    the median entry) ARPACK did not converge (24 010 restarts, minutes; now an error after 1000)."""
    from theorems.cases import get_case
    from theorems.thm_stablin import pair, two_ball_target

    case = get_case("nilmanifold")
    p = pair("diffusion", two_ball_target(case, 1e-3))
    op = assemble(case.graph, p.a, p.b)
    dense = low_spectrum(op, k=2, method="dense").values
    fast = low_spectrum(op, k=2, method="shift-invert").values
    assert np.abs(fast - dense).max() <= 1e-8 * dense[1], (fast, dense)


STEPPERS = {
    "uniformization": lambda op, y, t: exp_step(op, y, t),
    "expm_multiply": lambda op, y, t: exp_step(op, y, t, method="expm_multiply"),
    "implicit-euler-cg": lambda op, y, t: ImplicitEuler(op, t / 200).advance(y, t),
    "implicit-euler-amg": lambda op, y, t: ImplicitEuler(op, t / 200, solver="amg").advance(y, t),
}


@pytest.mark.parametrize("name", sorted(STEPPERS))
def test_every_stepper(lattice, name):
    """One test for every time stepper: accuracy against the dense exponential, mass, positivity."""
    op = assemble(lattice, *_coeffs(lattice))
    y0 = np.zeros(lattice.n)
    y0[5] = 1.0 / lattice.w[5]
    t = 20.0 / op.rate
    ref = sla.expm(-t * op.matrix.toarray()) @ y0
    y = STEPPERS[name](op, y0, t)
    rel = np.abs(y - ref).max() / np.abs(ref).max()
    tol = 1e-12 if name in ("uniformization", "expm_multiply") else 5e-2  # implicit Euler is first order
    assert rel <= tol, (name, rel)
    assert abs(lattice.integrate(y) - 1.0) <= 1e-12
    assert y.min() >= -1e-12 * y.max()


def test_implicit_euler_first_order(lattice):
    op = assemble(lattice)
    y0 = np.cos(np.pi * lattice.points[:, 0]) + 1.5
    t = 10.0 / op.rate
    ref = exp_step(op, y0, t)
    errs = [np.abs(ImplicitEuler(op, t / n).advance(y0, t) - ref).max() for n in (20, 40, 80)]
    order = np.polyfit(np.log([1 / 20, 1 / 40, 1 / 80]), np.log(errs), 1)[0]
    assert 0.9 <= order <= 1.1


def test_uniformization_is_exactly_positive(lattice):
    op = assemble(lattice, *_coeffs(lattice))
    y0 = np.zeros(lattice.n)
    y0[-1] = 1.0
    assert exp_step(op, y0, 3.0 / op.rate).min() >= 0.0


def test_csr_matvec_matches_scipy(lattice):
    op = assemble(lattice, *_coeffs(lattice))
    x = np.random.default_rng(0).standard_normal(lattice.n)
    assert np.allclose(CSRMatVec(op.matrix)(x), op.matrix @ x, rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("bad", [
    lambda g: assemble(g, a=-1.0),
    lambda g: assemble(g, a=np.zeros(g.n)),
    lambda g: assemble(g, b=np.full(g.n, np.nan)),
    lambda g: assemble(g, a=np.ones(g.n + 1)),
    lambda g: assemble(g, mean="median"),
    lambda g: exp_step(assemble(g), np.ones(3), 1.0),
    lambda g: exp_step(assemble(g), np.ones(g.n), -1.0),
    lambda g: ImplicitEuler(assemble(g), dt=0.0),
    lambda g: low_spectrum(assemble(g), k=0),
    lambda g: heisenberg_lattice(BOX, 0.3),
    lambda g: heisenberg_lattice(BOX, -1.0),
    lambda g: heisenberg_lattice(BOX, 1 / 8, edges="three"),
    lambda g: euclidean_box_graph(EuclideanBox(), 1),
    lambda g: HeisenbergBox(lo=(0, 0, 0), hi=(1, 1, -1)),
])
def test_bad_input_is_one_line(lattice, bad):
    with pytest.raises(ReproInputError) as exc:
        bad(lattice)
    msg = str(exc.value)
    assert msg and "\n" not in msg


def test_threaded_csr_matvec_is_scipy_bit_for_bit_for_any_thread_count():
    """The parallel path (>= PARALLEL_MIN_NNZ nonzeros): rows summed in index order, as scipy does."""
    import numba
    import scipy.sparse as sps

    from repro.grid.kernels import PARALLEL_MIN_NNZ

    rng = np.random.default_rng(3)
    M = sps.random(60_000, 60_000, density=6e-5, format="csr", random_state=rng) + sps.identity(60_000, format="csr")
    M.sort_indices()
    assert M.nnz >= PARALLEL_MIN_NNZ
    x = rng.standard_normal(60_000)
    ref = M @ x
    old = numba.get_num_threads()
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):  # (a pytest-xdist worker runs on 1)
            numba.set_num_threads(threads)
            assert np.array_equal(CSRMatVec(M)(x), ref)
    finally:
        numba.set_num_threads(old)


def test_sliced_rows_product_is_the_csr_product_bit_for_bit():
    """The sliced layout of the compiled series (8 rows side by side, sorted by length, padded): on
    rows of 0 to 40 entries, n not a multiple of 8, x of both signs with zeros and subnormals, every
    row's sum is scipy's CSR sum bit for bit; the lanes hold every row once, and a slice is padded
    only to its own longest row."""
    import scipy.sparse as sps

    from repro.grid.kernels import SLICE, SlicedRows, _sliced_product

    rng = np.random.default_rng(11)
    n = 8 * 12 + 5
    lengths = rng.integers(0, 41, n)
    lengths[rng.choice(n, 9, replace=False)] = 0
    rows = np.repeat(np.arange(n), lengths)
    cols = np.concatenate([np.sort(rng.choice(n, k, replace=False)) for k in lengths])
    M = sps.csr_matrix((rng.standard_normal(rows.size) * 10.0 ** rng.integers(-8, 9, rows.size), (rows, cols)),
                       shape=(n, n))
    L = SlicedRows(M)
    assert sorted(L.rows) == list(range(L.slots)) and L.slots == SLICE * -(-n // SLICE)
    held = np.zeros(L.slots, int)
    held[:n] = lengths
    assert np.array_equal(L.width, held[L.rows].reshape(-1, SLICE).max(axis=1))
    assert np.all(np.diff(L.width) <= 0) and L.data.size == SLICE * L.width.sum()
    for x in (rng.standard_normal(n), np.where(rng.random(n) < 0.3, 0.0, -rng.random(n)),
              np.full(n, 5e-324) * rng.integers(-3, 4, n)):
        out = np.full(L.slots, np.nan)
        _sliced_product(*L.arrays(), x, out)
        assert np.array_equal(out[:n], M @ x)
        assert np.array_equal(np.signbit(out[:n]), np.signbit(M @ x))


@pytest.mark.parametrize("scale", [0.05, 1.0, 7.0])
def test_expm_action_is_scipys_expm_multiply_bit_for_bit(scale):
    """The compiled Taylor loop of expm_action replays scipy's expm_multiply operation for operation,
    with scipy's degree and step choices (also for a signed, non-Metzler matrix)."""
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla

    from repro.grid.stepping import expm_action

    op = assemble(heisenberg_lattice(HeisenbergBox(), 1 / 6), a=1.5)
    rng = np.random.default_rng(3)
    y = rng.random(op.graph.n)
    signed = (op.matrix + sps.random(op.graph.n, op.graph.n, density=0.01, random_state=4, format="csr")).tocsr()
    for A in (-scale / op.rate * op.matrix, scale / op.rate * signed):
        A = A.tocsr()
        np.random.seed(5)
        ours = expm_action(A, y)
        np.random.seed(5)
        np.testing.assert_array_equal(ours, spla.expm_multiply(A, y))


def test_expm_action_estimates_the_norms_once_per_matrix_and_scales_them_by_t(monkeypatch):
    """A trajectory of steps with one matrix (rebuilt equal or not) estimates the norms of its powers
    once; each step is scipy's expm_multiply of t A to rounding (5e-14 relative: the two round differently,
    by about s eps after s Taylor steps), over five decades of t."""
    import scipy.sparse.linalg as spla
    import scipy.sparse.linalg._expm_multiply as scipy_expm

    import repro.grid.stepping as stepping

    op = assemble(heisenberg_lattice(HeisenbergBox(), 1 / 6), a=1.5)
    y = np.random.default_rng(3).random(op.graph.n)
    estimates = []
    real = scipy_expm._onenormest_matrix_power
    monkeypatch.setattr(scipy_expm, "_onenormest_matrix_power", lambda *a, **k: estimates.append(1) or real(*a, **k))
    stepping._shifted_cache.clear()
    times = [10.0**k for k in range(-1, 4)]  # for a matrix of 1-norm about 2: t ||A|| from 0.2 to 2000

    def minus_a():  # a new, equal matrix each time
        return (-op.matrix / op.rate).tocsr()

    with np.errstate(under="ignore"):
        ours = [stepping.expm_action(minus_a(), y, t) for t in times]
        first = len(estimates)
        again = [stepping.expm_action(minus_a(), y, t) for t in times]
        second = len(estimates)
        theirs = [spla.expm_multiply(t * minus_a(), y) for t in times]
    assert first > 0 and second == first  # the second round estimated nothing
    assert len(estimates) - second >= first  # scipy itself estimates at every step
    assert len(stepping._shifted_cache) == 1
    for o, a, r in zip(ours, again, theirs):
        np.testing.assert_array_equal(o, a)
        np.testing.assert_allclose(o, r, rtol=5e-14, atol=0.0)  # 1.1e-14 seen at t ||A|| = 2000


def test_expm_action_calls_with_one_matrix_do_not_share_a_scale(monkeypatch):
    """A call that starts while another one with the same matrix is choosing its steps (another
    thread, here a nested call) leaves that choice alone: each call scales norms of its own."""
    import repro.grid.stepping as stepping

    op = assemble(heisenberg_lattice(HeisenbergBox(), 1 / 6), a=1.5)
    y = np.random.default_rng(3).random(op.graph.n)
    minus_a = (-op.matrix / op.rate).tocsr()
    stepping._shifted_cache.clear()
    with np.errstate(under="ignore"):
        alone = stepping.expm_action(minus_a, y, 1000.0)
        parts = list(stepping._SCIPY_EXPM)
        choose = parts[4]
        nested: list = []

        def interleaved(info, *args, **kwargs):
            if not nested:  # the first choice: another call, at a small t, runs in between
                nested.append(None)
                nested[0] = stepping.expm_action(minus_a, y, 0.1)
            return choose(info, *args, **kwargs)

        monkeypatch.setattr(stepping, "_SCIPY_EXPM", (*parts[:4], interleaved))
        both = stepping.expm_action(minus_a, y, 1000.0)
    assert nested[0] is not None and np.array_equal(both, alone)


@pytest.mark.parametrize("lattice", ["euclidean", "heisenberg"])
def test_uniformization_compiled_loop_equals_the_python_loop(lattice):
    """exp_step's one-call Poisson series (small grids, sliced rows) and its block loop (CSR rows) give
    the same bits, also on the Heisenberg lattice, whose rows hold 1 to 28 entries."""
    import repro.grid.stepping as stepping

    box = lattice == "euclidean"
    op = assemble(euclidean_box_graph(EuclideanBox(), 9) if box else heisenberg_lattice(HeisenbergBox(), 1 / 6), a=2.0)
    y = np.random.default_rng(6).random(op.graph.n)
    fast = exp_step(op, y, 3.0 / op.rate)
    old = stepping.PARALLEL_MIN_NNZ
    try:
        stepping.PARALLEL_MIN_NNZ = 0  # every grid takes the block loop
        slow = exp_step(op, y, 3.0 / op.rate)
    finally:
        stepping.PARALLEL_MIN_NNZ = old
    np.testing.assert_array_equal(fast, slow)


def test_exp_step_shows_progress_on_a_long_step_and_gives_the_same_result(capsys, monkeypatch):
    """A step of the Python loop (a matrix above PARALLEL_MIN_NNZ entries) shows a bar of its products
    when asked (or when it costs PROGRESS_WORK entry updates), and the bar changes no bit of the result."""
    from repro.grid import stepping
    from repro.grid.discretize import discretize
    from repro.grid.kernels import PARALLEL_MIN_NNZ
    from repro.spaces import get_space

    g = discretize(get_space("euclidean"), 48)
    op = assemble(g)
    assert op.matrix.nnz >= PARALLEL_MIN_NNZ
    y = 1.0 + g.points[:, 0]
    y /= g.integrate(y)
    quiet = exp_step(op, y, 0.01, progress=False)
    assert capsys.readouterr().err == ""
    shown = exp_step(op, y, 0.01, progress=True)
    err = capsys.readouterr().err
    assert "exp_step products" in err and "product" in err
    assert np.array_equal(quiet, shown)
    monkeypatch.setattr(stepping, "PROGRESS_WORK", 1.0)  # every step counts as long: the default shows it
    assert np.array_equal(exp_step(op, y, 0.01), quiet)
    assert "exp_step products" in capsys.readouterr().err
