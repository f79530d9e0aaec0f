"""Unit tests of the semilinear model (Section IV): reactions, the splitting solver, the
non-autonomous linear system and the comparison table.  Performance is measured in
``repro bench`` (repro/bench/semilinear.py), not here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from repro.errors import ReproInputError
from repro.grid.builders import euclidean_box_graph
from repro.grid.norms import l1
from repro.grid.operator import assemble
from repro import provenance
from repro.provenance import read as read_provenance
from repro.semilinear.compare import ComparisonConfig, comparison_table
from repro.semilinear.linear_nonauto import (PiecewiseConstant, picard_solve, solve_coupled, solve_forced,
                                             sup_norm)
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import (_DP_A, _DP_C, _DP_E, PaperLinear, ShiftedLinear, SmoothSaturating, SquareRoot,
                                        TwoSided, dead_zone, measure_admissibility)
from repro.semilinear.solver import reaction_flow, solve
from repro.spaces import get_space
from repro.targets import UnionTarget

DATA = Path(__file__).resolve().parent.parent / "data" / "semilinear_vs_linear.csv"


def _rng(tag: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([3, 4, tag]))


def _box(n: int):
    return euclidean_box_graph(get_space("euclidean"), n)


def _bump(points: np.ndarray, center, radius: float) -> np.ndarray:
    return np.maximum(1.0 - np.sum((points - np.asarray(center)) ** 2, axis=1) / radius**2, 0.0) ** 2


def _model(g, k: float = 10.0, kind: str = "linear", smooth_target: bool = False) -> ClosedLoop:
    if smooth_target:
        yd = _bump(g.points, (0.3, 0.35, 0.4), 0.3) + _bump(g.points, (0.75, 0.7, 0.65), 0.22)
        yd /= g.integrate(yd)
    else:
        yd = UnionTarget(((0.3, 0.3, 0.3), (0.72, 0.7, 0.68)), 0.22, 0.0, 1.0).normalize_on(g.w, g.points)
    if kind == "linear":
        return ClosedLoop(g, yd, PaperLinear("left", k, 10 * k), PaperLinear("right", k, 10 * k))
    return ClosedLoop(g, yd, SmoothSaturating("left", k, 20.0), SmoothSaturating("right", k, 20.0))


def _initial(g, tag: int = 0):
    rng = _rng(tag)
    y = np.exp(-np.sum((g.points - np.array([0.6, 0.3, 0.5])) ** 2, axis=1) / 0.05) + 0.2 * rng.random(g.n)
    y /= g.integrate(y)
    th = rng.random(g.n)
    return th * y, (1 - th) * y


# ---------------------------------------------------------------- reactions


def _ode_distance(r, u0: float, s: float, t: float) -> float:
    with np.errstate(under="ignore"):  # scipy's step control underflows near t = 0
        sol = solve_ivp(lambda _, u: -r.rho(np.maximum(u, 0.0)) * (s + u), (0.0, t), [u0], method="LSODA",
                        rtol=1e-13, atol=1e-16 * max(u0, 1e-300))
    return float(sol.y[0, -1])


@pytest.mark.parametrize("r,tol", [(PaperLinear("left", 50.0, 3.0), 1e-11), (PaperLinear("right", 20.0), 1e-11),
                                   (dead_zone("right", 10.0, 5.0, 0.1), 1e-11), (SmoothSaturating("left", 30.0, 2.0), 1e-8),
                                   (SmoothSaturating("right", 300.0, 20.0), 1e-8)])
def test_reaction_flow_matches_high_accuracy_ode(r, tol):
    """The per-node flow u' = -rho(u)(s + u) (closed form, or the compiled log-RK4) against LSODA at rtol 1e-13."""
    rng = _rng(1)
    worst = 0.0
    for _ in range(12):
        u0 = rng.exponential() * rng.choice([0.01, 1.0, 10.0, 300.0])
        s = max(rng.normal() * rng.choice([0.1, 2.0, 100.0]), -u0)
        t = rng.exponential() * 0.3
        got = r.distance_flow(np.array([u0]), np.array([s]), t)[0]
        worst = max(worst, abs(got - _ode_distance(r, u0, s, t)) / u0)
    assert worst <= tol, f"{type(r).__name__}: relative error {worst:.3g}"


def _fixed_step(b: np.ndarray, h: float, y0: float = 0.3, t: float = 2.0) -> float:
    """y' = cos y by the pair kernel's tableau (_DP_A, weights b) at a fixed step h."""
    y = y0
    for _ in range(int(round(t / h))):
        k = np.zeros(7)
        for j in range(7):
            k[j] = np.cos(y + h * (_DP_A[j, :j] @ k[:j]))
        y += h * (b @ k)
    return y


def test_the_pair_kernels_tableau_is_dormand_prince_of_orders_5_and_4():
    """The adaptive pair kernel's tableau (the controls' per-node flow): each stage's row sums to its
    node c_i, and at fixed steps the 5th-order and the embedded solutions converge at measured orders
    5 and 4 on y' = cos y (exact: y = 2 atan(tanh((t + C) / 2)))."""
    assert np.abs(_DP_A.sum(axis=1) - _DP_C).max() <= 1e-15
    assert abs(_DP_E.sum()) <= 1e-16
    c = 2.0 * np.arctanh(np.tan(0.15))
    exact = 2.0 * np.arctan(np.tanh((2.0 + c) / 2.0))
    hs = np.array([0.4, 0.2, 0.1, 0.05])
    b5 = np.append(_DP_A[6, :6], 0.0)
    for b, band in ((b5, (4.6, 5.4)), (b5 - _DP_E, (3.8, 4.5))):
        errors = [abs(_fixed_step(b, h) - exact) for h in hs]
        slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
        assert band[0] <= slope <= band[1], f"order {slope:.2f}, expected in {band}"


def test_reaction_properties_and_derivatives():
    r2 = PaperLinear("right", 5.0, 2.0)
    assert np.allclose(r2(np.array([-1.0, 0.0, 0.1, 3.0])), [0.0, 0.0, 0.5, 2.0])
    assert r2.derivative(0.0, 1) == 5.0 and r2.derivative(0.0, -1) == 0.0  # one-sided slope k at 0 (rmk:noexp)
    s2 = SmoothSaturating("right", 5.0, 2.0)
    assert s2.derivative(0.0, 1) == 0.0 and s2.derivative(0.0, -1) == 0.0
    for r in (PaperLinear("left", 5.0, 2.0), s2):
        v = measure_admissibility(r, 5.0).violations(r.bound, r.lipschitz)
        assert max(v.values()) <= 1e-9, v
    assert measure_admissibility(dead_zone("left", 5.0, 2.0, 0.2), 5.0).violations(2.0, 5.0)["support_own_side"] == 1.0
    assert TwoSided("right", 3.0, 1.0).derivative(0.0, -1) == 3.0 and not TwoSided("right", 3.0, 1.0).one_sided
    assert SquareRoot("left", 1.0, 1.0).lipschitz == np.inf


def test_reaction_step_is_monotone_positive_and_local():
    """R(t) at k = 500 on wild data: y >= 0 exactly, y_2 moves towards y^d and never crosses it,
    y_1 + y_2 is kept at every node to rounding."""
    g = _box(6)
    rng = _rng(2)
    for kind in ("linear", "smooth"):
        model = _model(g, 500.0 if kind == "linear" else 50.0, kind)
        y1 = rng.exponential(size=g.n) * rng.choice([0.0, 1.0, 100.0], size=g.n)
        y2 = rng.exponential(size=g.n) * rng.choice([0.0, 1.0, 100.0], size=g.n)
        z0 = y2 - model.yd
        for t in (1e-4, 0.01, 1.0, 100.0):
            a, b = reaction_flow(model, y1, y2, t)
            assert a.min() >= 0.0 and b.min() >= 0.0
            assert np.max(np.abs(a + b - y1 - y2) / np.maximum(y1 + y2, 1e-300)) <= 1e-14
            z = b - model.yd
            assert np.all(z * np.sign(z0) >= -1e-14 * np.maximum(np.abs(model.yd), 1.0))  # no crossing
            assert np.all(np.abs(z) <= np.abs(z0) * (1 + 1e-14) + 1e-300)  # monotone towards y^d


# ---------------------------------------------------------------- solver


def _strang_dt_differences(scheme: str):
    g = _box(8)
    model = _model(g, 10.0)
    y1, y2 = _initial(g)
    T = 4.0 / model.operator.rate
    levels = (8, 16, 32, 64)
    sols = [solve(model, y1, y2, np.linspace(0.0, T, 5), T / N, scheme=scheme) for N in levels]
    d = [sup_norm(g, a.y1 - b.y1, a.y2 - b.y2) for a, b in zip(sols[:-1], sols[1:])]
    return np.array([T / N for N in levels[:-1]]), np.array(d)


@pytest.mark.parametrize("scheme,band", [("strang", (1.9, 2.1)), ("lie", (0.85, 1.15))])
def test_order_in_dt(scheme, band):
    dt, d = _strang_dt_differences(scheme)
    slope = np.polyfit(np.log(dt), np.log(d), 1)[0]
    assert band[0] <= slope <= band[1], f"{scheme}: observed order {slope:.3f}, differences {d}"
    assert d[-1] <= (1e-4 if scheme == "strang" else 1e-2)


def _restrict(fine: np.ndarray, n: int) -> np.ndarray:
    """Average the 8 children of every coarse cell (cell-centred grids, 2:1 nesting)."""
    f = fine.reshape(2 * n, 2 * n, 2 * n)
    return f.reshape(n, 2, n, 2, n, 2).mean(axis=(1, 3, 5)).ravel()


def test_order_in_h():
    """Cell-centred Euclidean box, smooth target with zero region, smooth data: the error against the
    restricted finer solution decays at second order in h."""
    levels = (6, 12, 24, 48)
    finals = []
    for n in levels:
        g = _box(n)
        model = _model(g, 10.0, smooth_target=True)
        y = np.exp(-np.sum((g.points - np.array([0.6, 0.3, 0.5])) ** 2, axis=1) / 0.08)
        y /= g.integrate(y)
        finals.append((g, solve(model, 0.5 * y, 0.5 * y, [0.05], 0.05 / 8).final))
    err = []
    for (g, (a, b)), (_, (A, B)), n in zip(finals[:-1], finals[1:], levels[:-1]):
        err.append(l1(g, a - _restrict(A, n)) + l1(g, b - _restrict(B, n)))
    h = 1.0 / np.array(levels[:-1])
    slope = np.polyfit(np.log(h), np.log(err), 1)[0]
    assert 1.7 <= slope <= 2.5, f"observed order in h {slope:.3f}, errors {err}"


def test_mass_and_positivity_over_a_long_run():
    g = _box(8)
    model = _model(g, 50.0)
    y1, y2 = _initial(g, 3)
    tr = solve(model, y1, y2, np.linspace(0.0, 20.0, 41), 0.1)
    mass = np.array([model.mass(a, b) for a, b in zip(tr.y1, tr.y2)])
    assert np.max(np.abs(mass - 1.0)) <= 1e-12
    assert tr.y1.min() >= 0.0 and tr.y2.min() >= 0.0


def test_explicit_euler_overshoots_at_k500():
    g = _box(6)
    model = _model(g, 500.0)
    y1, y2 = _initial(g, 4)
    tr = solve(model, y1, y2, np.linspace(0.0, 0.01, 6), 0.5 / model.operator.rate, scheme="euler")
    assert min(tr.y1.min(), tr.y2.min()) < 0.0


def test_picard_fixed_point_agrees_with_strang():
    """Two independent methods (exact exponentials with midpoint coefficients, Strang) converge to
    one solution: their difference decays at second order."""
    g = _box(6)
    model = _model(g, 10.0)
    y1, y2 = _initial(g, 5)
    T = 0.05
    diffs = []
    for N in (5, 10, 20):
        tg = np.linspace(0.0, T, N + 1)
        v1, v2, it = picard_solve(model, y1, y2, tg)
        assert it[-1] <= 1e-12 * sup_norm(g, v1, v2)
        tr = solve(model, y1, y2, tg, T / N)
        diffs.append(sup_norm(g, v1 - tr.y1, v2 - tr.y2))
    slope = np.log(diffs[0] / diffs[-1]) / np.log(4.0)
    assert 1.6 <= slope <= 2.4, f"observed order {slope:.3f}, differences {diffs}"


# ---------------------------------------------------------------- the non-autonomous linear system


def test_coupled_solution_is_the_product_of_exact_semigroups():
    g = _box(4)
    op = assemble(g)
    rng = _rng(6)
    knots = np.array([0.0, 0.02, 0.05, 0.1])
    a1 = PiecewiseConstant(knots, rng.random((3, g.n)) * 5)
    a2 = PiecewiseConstant(knots, rng.random((3, g.n)) * 5)
    y1, y2 = rng.random(g.n), rng.standard_normal(g.n)
    Y1, Y2 = solve_coupled(op, a1, a2, y1, y2, [0.0, 0.05, 0.1])
    A = op.matrix.toarray()
    y = np.concatenate([y1, y2])
    for j in range(3):
        D1, D2 = np.diag(a1.values[j]), np.diag(a2.values[j])
        C = np.block([[-A - D1, D2], [D1, -D2]])
        y = sla.expm((knots[j + 1] - knots[j]) * C) @ y
        if j == 1:
            assert np.allclose(np.concatenate([Y1[1], Y2[1]]), y, rtol=1e-11, atol=1e-13)
    assert np.allclose(np.concatenate([Y1[2], Y2[2]]), y, rtol=1e-11, atol=1e-13)


def test_forced_solution_matches_duhamel():
    g = _box(4)
    op = assemble(g)
    rng = _rng(7)
    a, f, y0 = rng.random(g.n), rng.random(g.n), rng.random(g.n)
    knots = np.array([0.0, 0.1])
    y = solve_forced(op, PiecewiseConstant(knots, a[None]), PiecewiseConstant(knots, f[None]), y0, [0.1])[0]
    M = -op.matrix.toarray() - np.diag(a)
    exact = sla.expm(0.1 * M) @ y0 + np.linalg.solve(M, (sla.expm(0.1 * M) - np.eye(g.n)) @ f)
    assert np.allclose(y, exact, rtol=1e-11, atol=1e-13)


# ---------------------------------------------------------------- bad input


def test_bad_inputs_raise_one_line_errors():
    g = _box(4)
    yd = np.full(g.n, 1.0)
    r1, r2 = PaperLinear("left", 1.0, 1.0), PaperLinear("right", 1.0, 1.0)
    model = ClosedLoop(g, yd, r1, r2)
    cases = [
        lambda: ClosedLoop(g, yd, r2, r2),  # r_1 on the wrong side
        lambda: ClosedLoop(g, -yd, r1, r2),  # negative target
        lambda: ClosedLoop(g, 2 * yd, r1, r2),  # not a probability density
        lambda: ClosedLoop(g, yd[:-1], r1, r2),  # wrong shape
        lambda: ClosedLoop(g, yd, r1, "k|z|"),  # not a reaction
        lambda: PaperLinear("left", 0.0),
        lambda: PaperLinear("left", -1.0, 1.0),
        lambda: PaperLinear("left", float("nan"), 1.0),
        lambda: PaperLinear("middle", 1.0, 1.0),
        lambda: SmoothSaturating("left", 1.0, float("inf")),
        lambda: dead_zone("left", 1.0, 1.0, 0.0),
        lambda: ShiftedLinear("left", 1.0, 1.0, float("nan")),
        lambda: solve(model, yd, yd, [1.0], 0.0),
        lambda: solve(model, yd, yd, [1.0], -0.1),
        lambda: solve(model, -yd, yd, [1.0], 0.1),
        lambda: solve(model, yd, yd, [1.0, 0.5], 0.1),
        lambda: solve(model, yd, yd, [1.0], 0.1, scheme="rk4"),
        lambda: solve(model, yd[:-1], yd, [1.0], 0.1),
        lambda: PiecewiseConstant(np.array([0.0, 0.0]), np.zeros((1, g.n))),
        lambda: PiecewiseConstant(np.array([0.0, 1.0]), -np.ones((1, g.n))),
        lambda: PiecewiseConstant(np.array([0.0, 1.0]), np.ones((2, g.n))),
        lambda: solve_forced(assemble(g), PiecewiseConstant(np.array([0.0, 1.0]), np.ones((1, g.n))),
                             PiecewiseConstant(np.array([0.0, 1.0]), -np.ones((1, g.n)), nonnegative=False), yd, [1.0]),
        lambda: ComparisonConfig(floors=(0.0,)),
        lambda: ComparisonConfig(times=(1.0, 0.5)),
        lambda: TwoSided("right", 1.0, 1.0).distance_flow(np.ones(2), np.ones(2), 1.0),
    ]
    for make in cases:
        with pytest.raises(ReproInputError) as info:
            make()
        assert "\n" not in str(info.value)


# ---------------------------------------------------------------- the comparison table


def test_comparison_table_reads_and_regenerates():
    table = provenance.read_csv(DATA)  # verified against its sidecar first
    assert list(table.columns) == ["model", "floor", "t", "l1_error", "pair_distance", "moving_fraction", "floor_limited_error"]
    prov = read_provenance(DATA)
    cfg = ComparisonConfig(**{k: (tuple(tuple(c) for c in v) if k == "centers" else tuple(v) if isinstance(v, list) else v)
                              for k, v in prov["config"].items()})
    lin = table[table.model == "linear"]
    semi = table[table.model == "semilinear"].sort_values("t")
    # The linear rows come from a dense eigendecomposition of a pencil whose stiffness ratio is ~1e8
    # at the smallest floor (rate 4.6e6): LAPACK on another CPU, or the uniformized exponential
    # instead of the pencil, moves l1_error by up to 2.5e-8 relative (measured at t = 2 against the
    # stored run, made on another machine). The semilinear rows and the floor-limited errors are well
    # conditioned and agree to 1e-12.
    rtol = {"linear": 1e-7, "semilinear": 1e-9}
    # the linear model does not get below its floor-limited error (to the accuracy of its rows: at
    # t >= 10 it sits on that error, within 2e-9 relative on this table); the semilinear one does,
    # and stops moving
    assert np.all(lin.l1_error >= lin.floor_limited_error * (1 - rtol["linear"]))
    assert semi.l1_error.iloc[-1] < lin.floor_limited_error.min()
    assert np.all(np.diff(semi.moving_fraction.to_numpy()) <= 0) and semi.moving_fraction.iloc[-1] < 0.01
    # regenerate a small version (first three times, smallest floor) with the stored configuration
    small = ComparisonConfig(**{**cfg.__dict__, "times": cfg.times[:3], "floors": (min(cfg.floors),)})
    fresh = comparison_table(small)
    ref = table[((table.model == "linear") & (table.floor == min(cfg.floors)) | (table.model == "semilinear"))
                & table.t.isin(small.times)]
    merged = fresh.merge(ref, on=["model", "t"], suffixes=("", "_stored"))
    assert len(merged) == len(fresh) == 2 * len(small.times)
    for model, rows in merged.groupby("model"):
        for col in ("l1_error", "moving_fraction", "floor_limited_error"):
            tol = rtol[model] if col == "l1_error" else 1e-9
            assert np.allclose(rows[col], rows[col + "_stored"], rtol=tol, atol=1e-12), (model, col)


def test_bordered_generators_equal_the_block_assembly():
    """coupled_generator and forced_generator build their CSR directly: the same matrix as sps.bmat,
    entry for entry, zero rates included."""
    import scipy.sparse as sps

    from repro.semilinear.linear_nonauto import coupled_generator, forced_generator
    from repro.spaces import EuclideanBox

    op = assemble(euclidean_box_graph(EuclideanBox(), 5))
    n = op.graph.n
    rng = np.random.default_rng(7)
    a1, a2, f = rng.random(n), rng.random(n), rng.random(n)
    a1[::3] = 0.0
    f[::4] = 0.0
    D1, D2 = sps.diags(a1), sps.diags(a2)
    ref = sps.bmat([[-op.matrix - D1, D2], [D1, -D2]], format="csr")
    ref_f = sps.bmat([[-op.matrix - sps.diags(a1), sps.csr_matrix(f.reshape(n, 1))],
                      [sps.csr_matrix((1, n)), sps.csr_matrix((1, 1))]], format="csr")
    for got, want in ((coupled_generator(op, a1, a2), ref), (forced_generator(op, a1, f), ref_f)):
        want.eliminate_zeros()
        got.eliminate_zeros()
        assert got.shape == want.shape and abs(got - want).max() == 0.0
        np.testing.assert_array_equal(got.toarray(), want.toarray())
