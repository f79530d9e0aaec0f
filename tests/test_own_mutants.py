"""Behaviour tests of the mutants in the least-tested code (the last section of tests/mutants.toml).

Each test checks a property, an exact law or an independent computation of what the mutated code
computes, not the mutated line itself.  The statistical tests (the lattice twin) use fixed seeds,
so they are deterministic; their stated false-failure rate is the rate over seeds of a correct
implementation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
import sympy as sp

from repro.grid.builders import euclidean_box_graph
from repro.grid.norms import l2, sup_norm
from repro.grid.operator import assemble
from repro.grid.stepping import exp_step
from repro.lie import adjoint_field, apply_field, divergence, forward_operator
from repro.particles.ensemble import chi2_test
from repro.particles.lattice_twin import linear_twin, semilinear_twin
from repro.particles.rng import Streams
from repro.semilinear.model import ClosedLoop
from repro.semilinear.reactions import PaperLinear
from repro.semilinear.solver import solve
from repro.spaces import get_space
from theorems.particles_lattice_twin import closed_loop_problem

#: per-test level of the chi^2 tests of the lattice twin (each test makes at most four)
CHI2_LEVEL = 1e-6


def _unit_box_graph(n: int):
    box = get_space("euclidean")
    g = euclidean_box_graph(box, n)
    u = (g.points - np.asarray(box.lo)) / box.lengths
    return g, u


# ------------------------------------------------------------------------------- repro/lie.py ----


def test_the_adjoint_field_obeys_the_lagrange_identity_for_a_field_with_divergence():
    """(X f) g - f (X* g) = div(f g X) for the Lebesgue adjoint X* g = -div(g X): an exact identity
    for every smooth field, checked for one whose divergence is not zero (the fields of the spaces are
    all divergence-free, so they cannot see the divergence term)."""
    x = sp.symbols("x1:4", real=True)
    X = sp.Matrix([x[0] * x[1], sp.sin(x[2]) + x[0] ** 2, x[2] ** 2 - x[1]])
    assert sp.simplify(divergence(X, x)) != 0
    f = sp.exp(x[0] - x[2]) * x[1] + x[0] ** 2
    g = sp.cos(x[0] * x[1]) + x[2] ** 3
    lhs = apply_field(X, f, x) * g - f * adjoint_field(X, g, x)
    rhs = sum(sp.diff(f * g * X[k], x[k]) for k in range(3))
    assert sp.simplify(sp.expand(lhs - rhs)) == 0


def test_the_forward_operator_is_the_adjoint_of_the_generator_on_the_circle():
    """int (L phi) y dx = int phi (L* y) dx on the circle for L = (v X)^2 + u X with X = (1 + sin(x)/2) d/dx,
    whose divergence is cos(x)/2: the trapezoidal rule on a periodic grid is exact to rounding for these
    trigonometric integrands."""
    x = sp.Symbol("x", real=True)
    X = sp.Matrix([1 + sp.sin(x) / 2])
    v = 1 + sp.cos(x) * sp.Rational(3, 10)
    u = sp.sin(2 * x) / 5
    phi = sp.cos(x) + sp.sin(3 * x) / 2
    y = 1 + sp.sin(x) / 3 + sp.cos(2 * x) / 4
    L_phi = v * apply_field(X, v * apply_field(X, phi, (x,)), (x,)) + u * apply_field(X, phi, (x,))
    Lstar_y = forward_operator([X], (x,), y, v, [u])
    grid = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
    f_num = sp.lambdify(x, L_phi * y, "numpy")
    g_num = sp.lambdify(x, phi * Lstar_y, "numpy")
    left = float(np.mean(f_num(grid))) * 2 * np.pi
    right = float(np.mean(g_num(grid))) * 2 * np.pi
    assert abs(left) > 0.1  # not a trivially zero pairing
    assert right == pytest.approx(left, rel=1e-12, abs=1e-12)


# --------------------------------------------------------------------------- lattice twin ----


def test_the_linear_twin_has_the_grid_law_at_every_record_time():
    """The twin's node counts at each of several record times follow w exp(-t A) y0 (chi^2 at level 1e-6
    per time: false-failure rate <= 3e-6 for this test); the law also moves between the records, so a
    twin recording the wrong times is caught."""
    g, u = _unit_box_graph(5)
    f = 1.0 + 0.5 * np.cos(np.pi * u[:, 0])
    f /= g.integrate(f)
    op = assemble(g, 1.0 / f, 1.0 / f)
    y0 = (u[:, 0] < 0.3).astype(float)
    y0 /= g.integrate(y0)
    times = [0.01, 0.02, 0.04]
    run = linear_twin(op, y0, times, 100_000, Streams(7, ("own-mutants", "linear-twin")), progress=False)
    masses = [g.w * exp_step(op, y0, t) for t in times]
    for s, P in enumerate(masses):
        assert run.counts[s].sum() == 100_000
        assert chi2_test(run.counts[s], P).pvalue >= CHI2_LEVEL, f"record {s} (t = {times[s]})"
    # the records are far apart in law: the test can tell them apart
    assert chi2_test(run.counts[1], masses[2]).pvalue < CHI2_LEVEL


def _strang_problem():
    """The lattice-twin check's closed-loop problem (``closed_loop_problem``) on a 4^3 box graph."""
    return closed_loop_problem(*_unit_box_graph(4))


def test_the_strang_twin_has_the_law_of_the_strang_grid_solution():
    """With mean_field="grid" every agent of the Strang-split twin has the law (w y_1, w y_2) of the
    Strang-split grid solution at each record (chi^2 at level 1e-6 per record: false-failure rate
    <= 4e-6 for this test)."""
    model, y1, y2 = _strang_problem()
    g = model.graph
    rate = model.operator.rate
    dt = 2.0 / rate
    times = [k * 4.0 / rate for k in (1, 2, 3, 4)]
    n = 200_000
    run = semilinear_twin(
        model, y1, y2, times, dt, n, Streams(11, ("own-mutants", "strang-twin")), scheme="strang", progress=False
    )
    traj = solve(model, y1, y2, times, dt, scheme="strang")
    for s in range(len(times)):
        P = np.concatenate([g.w * traj.y1[s], g.w * traj.y2[s]])
        counts = np.concatenate([run.counts[s], run.stopped[s]])
        assert chi2_test(counts, P).pvalue >= CHI2_LEVEL, f"record {s} (t = {times[s]:.3g})"


# ------------------------------------------------------------------- repro/section5/studies.py ----


def _decaying_run(seed: int, N: int, tau: float):
    """A synthetic run: N exp(-t / tau) agents moving (rounded), curve times 0, 0.5, ..., 200."""
    from repro.examples.results import ExampleResult

    times = np.arange(0.0, 200.5, 0.5)
    moving = np.rint(N * np.exp(-times / tau))
    l1 = 0.5 * np.exp(-times / 50.0) + 0.01 * seed
    return ExampleResult(
        "synthetic", seed, {"n_agents": N}, times, l1, 0.02, np.array([0.0]), np.zeros((1, N, 3)), moving=moving
    )


def test_the_numbers_summary_reads_the_time_to_ninety_percent_stopped():
    """For moving(t) = N exp(-t / tau), 90% have stopped at t = tau ln 10 (to the curve's spacing 0.5);
    the summary's moving count and L1 at t = 100 are read off the same curves."""
    from repro.section5.studies import summary

    N, tau = 1000, 10.0
    runs = [_decaying_run(s, N, tau) for s in range(3)]
    out = summary(runs, t=100.0)
    assert out["runs"] == 3 and out["N"] == N and out["t90_reached"] == 3
    assert abs(out["t90_mean"] - tau * math.log(10.0)) <= 0.5
    assert out["moving_mean"] == pytest.approx(np.rint(N * math.exp(-100.0 / tau)), abs=1e-12)
    assert out["l1_mean"] == pytest.approx(0.5 * math.exp(-2.0) + 0.01, rel=1e-12)
    assert out["l1_sd"] == pytest.approx(0.01, rel=1e-9)


# ------------------------------------------------------------------------- repro/semilinear/model.py ----


def _closed_loop(beta1: float = math.inf, beta2: float = math.inf):
    g, u = _unit_box_graph(6)
    yd = 1.0 + 0.8 * np.cos(np.pi * u[:, 0]) * np.cos(np.pi * u[:, 2])
    yd /= g.integrate(yd)
    return ClosedLoop(g, yd, PaperLinear("left", k=30.0, beta=beta1), PaperLinear("right", k=30.0, beta=beta2)), u


def test_the_pair_distance_is_twice_the_deficit_for_unit_mass():
    """For y_1 >= 0 and int (y_1 + y_2) = 1: ||y - y^d||_1 = ||y_1||_1 + ||y_2 - y^d||_1 = 2 ||(y^d - y_2)_+||_1
    (int y_1 = D - E, thm:L1-lyapunov), on random states and along a solution; and it vanishes only at (0, y^d)."""
    model, u = _closed_loop()
    g = model.graph
    rng = np.random.default_rng(3)
    states = []
    for _ in range(5):
        a, b = rng.random(g.n) * (u[:, 1] < 0.5), rng.random(g.n) * model.yd
        s = g.integrate(a) + g.integrate(b)
        states.append((a / s, b / s))
    y1 = (u[:, 0] < 0.4).astype(float)
    y1 /= g.integrate(y1)
    tr = solve(model, y1, np.zeros(g.n), [0.01, 0.05, 0.2], 0.002)
    states += list(zip(tr.y1, tr.y2))
    for a, b in states:
        deficit = g.integrate(model.deficit(b))
        assert deficit > 1e-3
        assert model.distance(a, b) == pytest.approx(2.0 * deficit, rel=1e-9)
    # moving mass exactly filling the deficit is still far from the target (0, y^d)
    a = model.yd * (u[:, 0] < 0.5)
    b = model.yd - a
    assert model.distance(a, b) == pytest.approx(2.0 * g.integrate(a), rel=1e-12)
    assert model.distance(*model.equilibrium) == 0.0


def test_the_rate_bound_bounds_both_rates_along_the_orbit():
    """lem:linfbnd: a_i = F_i(y_2(t)) satisfy ||a_i||_inf <= c = max(sup r_1, sup r_2) for all t; with caps 1 and 4
    and a start with a large excess both caps are reached, so c must be 4 (the larger cap)."""
    model, u = _closed_loop(beta1=1.0, beta2=4.0)
    g = model.graph
    z = np.linspace(-10.0, 10.0, 20001)
    assert model.rate_bound == pytest.approx(max(model.r1(z).max(), model.r2(z).max()), rel=1e-12)
    y1 = (u[:, 0] < 0.5).astype(float)
    y2 = (u[:, 0] >= 0.5).astype(float)
    s = g.integrate(y1) + g.integrate(y2)
    tr = solve(model, y1 / s, y2 / s, [0.0, 0.001, 0.01, 0.05], 0.001)
    worst = [max(model.F1(b).max(), model.F2(b).max()) for b in tr.y2]
    assert max(worst) <= model.rate_bound * (1 + 1e-12)
    assert model.F1(tr.y2[0]).max() == pytest.approx(1.0) and model.F2(tr.y2[0]).max() == pytest.approx(4.0)


# ----------------------------------------------------------------------------- repro/grid/norms.py ----


def test_the_sup_norm_is_a_norm_of_the_pair():
    """sup_t (||v_1(t)||_2 + ||v_2(t)||_2): positive on every nonzero pair (also v_2 = -v_1), blind to the
    sign of each component, equal to sup_t of the two L^2 norms computed by quadrature, and >= each component's."""
    g, u = _unit_box_graph(5)
    rng = np.random.default_rng(5)
    v1 = rng.standard_normal((6, g.n))
    v2 = rng.standard_normal((6, g.n)) * (u[:, 2] < 0.5)
    quad = lambda v: np.sqrt((g.w[None, :] * v**2).sum(axis=1))  # noqa: E731
    assert sup_norm(g, v1, v2) == pytest.approx(float(np.max(quad(v1) + quad(v2))), rel=1e-12)
    assert sup_norm(g, v1, -v1) == pytest.approx(2.0 * float(np.max(quad(v1))), rel=1e-12)
    assert sup_norm(g, v1, -v2) == pytest.approx(sup_norm(g, v1, v2), rel=1e-12)
    zero = np.zeros_like(v1)
    assert sup_norm(g, v1, v2) >= max(sup_norm(g, v1, zero), sup_norm(g, zero, v2))
    assert sup_norm(g, zero, zero) == 0.0 and sup_norm(g, zero, v2) == pytest.approx(max(l2(g, b) for b in v2))


# ---------------------------------------------------------------------------- repro/sweep/linear.py ----


@pytest.mark.parametrize("space,law", [("euclidean", "diffusion"), ("heisenberg", "drift")])
def test_the_linear_decay_margin_is_the_spectral_one(space, law):
    """The task's distances and margin against an eigendecomposition of A_a^b (self-adjoint for <., .>_a):
    with c_k the coefficients of y_0 - f, ||y_T - f||_a^2 = sum_k c_k^2 exp(-2 lambda_k T) and the margin
    log(||y_T - f||_a / ||y_0 - f||_a) + lambda_1 T = log(sqrt(sum c_k^2 exp(-2 (lambda_k - lambda_1) T)) / ||c||),
    which lies in [log(|c_1| / ||c||), 0]."""
    from repro.sweep.linear import linear_decay, linear_operator

    params = {"space": space, "cells": 6, "law": law, "delta": 0.1, "T": 0.05}
    seed = np.random.SeedSequence(2024)
    out = linear_decay(params, seed)
    op, _ = linear_operator(params)
    g = op.graph
    u = np.random.default_rng(np.random.SeedSequence(2024)).random(g.n)
    e0 = u / g.integrate(u) - op.equilibrium
    d = np.sqrt(g.w * op.a)
    S = (op.matrix.toarray() * d[:, None]) / d[None, :]  # D^(1/2) A D^(-1/2), symmetric
    lam, Q = sla.eigh(0.5 * (S + S.T))
    c = Q.T @ (d * e0)
    assert abs(lam[0]) <= 1e-9 * lam[-1] and abs(c[0]) <= 1e-9 * np.linalg.norm(c)  # the kernel: no mass defect
    k = np.arange(1, lam.size)
    T = params["T"]
    eT = math.sqrt(float(np.sum(c[k] ** 2 * np.exp(-2 * lam[k] * T))))
    assert out["gap"] == pytest.approx(lam[1], rel=1e-8)
    assert out["l2a_0"] == pytest.approx(float(np.linalg.norm(c)), rel=1e-10)
    assert out["l2a_T"] == pytest.approx(eT, rel=1e-8)
    margin = 0.5 * math.log(float(np.sum(c[k] ** 2 * np.exp(-2 * (lam[k] - lam[1]) * T)) / np.sum(c**2)))
    assert out["log_margin"] == pytest.approx(margin, abs=1e-8)
    assert math.log(abs(c[1]) / np.linalg.norm(c)) - 1e-8 <= out["log_margin"] <= 1e-12
