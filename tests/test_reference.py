"""The finite-element reference (repro.bench.reference): its forms, its convergence on the
Euclidean sanity case, the Ritz bounds, the extrapolation, the peer solver's exactness, and (slow)
the lattice's lambda_1 against it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

skfem = pytest.importorskip("skfem")

from repro.bench import reference as ref  # noqa: E402
from repro.numerics import loglog_slope  # noqa: E402
from repro.spaces import EuclideanBox, get_space  # noqa: E402

BOX = get_space("heisenberg")
EUCLID = EuclideanBox(lo=tuple(BOX.lo), hi=tuple(BOX.hi))


def test_the_stiffness_form_is_the_brockett_form_on_linear_functions():
    """u^T K v = int X_i u X_i v exactly for linear u, v (Q2 interpolates them): u = x1 gives
    X1 u = 1, u = x3 gives X1 u = -x2, X2 u = x1, so K(x1, x1) = |box| = 1/4, K(x3, x3) =
    int x1^2 + x2^2 = 1/6, K(x1, x3) = -int x2 = -1/8; the mass of 1/a = f is int f = 1."""
    for grading in (1.0, 2.0):
        K, M, bas = ref.pencil(BOX, ref.Level(4, "hex2", grading))
        x1, x3 = (bas.project(lambda x, k=k: x[k]) for k in (0, 2))
        got = [x1 @ K @ x1, x3 @ K @ x3, x1 @ K @ x3, np.ones(K.shape[0]) @ M @ np.ones(K.shape[0])]
        assert got == pytest.approx([0.25, 1 / 6, -1 / 8, 0.25], rel=1e-12, abs=0.0)
    a, b = ref.pair_functions(BOX, "cosine")
    _, M, _ = ref.pencil(BOX, ref.Level(4, "hex2", 2.0), a, b)
    one = np.ones(M.shape[0])
    # int f over the box is 1; the 6-point Gauss rule on 4 x 4 x 2 cells integrates cos(pi x) to ~1e-11
    assert one @ M @ one == pytest.approx(1.0, rel=1e-9, abs=0.0)


def test_q2_converges_at_fourth_order_to_the_euclidean_neumann_spectrum_from_above():
    """The sanity case: Q2 Ritz values of the Laplacian on [0,1]^2 x [0,1/4] lie above pi^2 (k1, k2)
    and their error falls like N^-4 (2p for degree p = 2); Q1 (the control) converges at order 2."""
    exact = EUCLID.exact_spectrum(4)[1:]
    ns = (2, 4, 6, 8)
    orders = {}
    for element in ("hex2", "hex1"):
        errs = []
        for n in ns:
            lam = ref.neumann_eigenvalues(EUCLID, ref.Level(n, element, 1.0), k=3).eigenvalues
            assert np.all(np.asarray(lam) >= exact * (1 - 1e-12))
            errs.append(lam[0] - exact[0])
        orders[element] = -loglog_slope(ns, errs)
    assert 3.6 <= orders["hex2"] <= 4.4
    assert not 3.6 <= orders["hex1"] <= 4.4 and 1.7 <= orders["hex1"] <= 2.3


def test_nested_refinement_lowers_every_ritz_value_of_the_brockett_box():
    """Graded meshes at N and 2N are nested, so the Ritz values can only fall (min-max); an
    eigenvalue that rose would mean a non-conforming or mis-assembled space."""
    coarse = ref.neumann_eigenvalues(BOX, ref.Level(4, "hex2", 2.0)).eigenvalues
    fine = ref.neumann_eigenvalues(BOX, ref.Level(8, "hex2", 2.0)).eigenvalues
    assert np.all(np.asarray(fine) <= np.asarray(coarse) * (1 + 1e-12))
    assert fine[0] < coarse[0] * (1 - 1e-3)
    # the eigenvalue 0 (the constants) is kept out of the list and found to rounding
    e = ref.neumann_eigenvalues(BOX, ref.Level(4, "hex2", 2.0))
    assert abs(e.zero) < 1e-10


def test_extrapolation_recovers_a_known_limit_and_order():
    ns = [8, 12, 16, 24, 32]
    e = ref.extrapolate(ns, [2.0 + 3.0 * n**-1.5 for n in ns])
    assert e.value == pytest.approx(2.0, rel=1e-10) and e.order == pytest.approx(1.5, rel=1e-8)
    # the model is exact, so the two extrapolations agree and the uncertainty is the safety margin
    assert e.previous == pytest.approx(2.0, rel=1e-10)
    assert e.uncertainty == pytest.approx(0.25 * (e.finest - 2.0), rel=1e-8)
    # the uncertainty covers the truth when the model is only asymptotic (a second term)
    vals = [1.25 + 0.5 * n**-1.1 + 2.0 * n**-2 for n in ns]
    e2 = ref.extrapolate(ns, vals)
    assert abs(e2.value - 1.25) <= e2.uncertainty < 0.25 * abs(vals[-1] - 1.25) + abs(e2.value - e2.previous) + 1e-15
    # a sequence that is not monotone has no order: its last steps are the uncertainty
    e3 = ref.extrapolate(ns, [1.0, 1.1, 1.05, 1.06, 1.055])
    assert math.isnan(e3.order) and e3.value == 1.055 and e3.uncertainty == pytest.approx(0.02)
    with pytest.raises(ValueError, match="at least 4 levels"):
        ref.extrapolate(ns[:3], vals[:3])


def test_the_peer_solver_keeps_mass_and_matches_the_saved_reference():
    """Crank-Nicolson with the Rannacher start conserves mass to rounding (the constants are in the
    kernel of K) and its direct and CG solves agree; the coarse run is close to the saved FEM value."""
    a = ref.peer_run(8, 20)
    b = ref.peer_run(8, 20, cg_above=0)
    assert a.mass_drift < 1e-13 and b.mass_drift < 1e-12
    assert a.x3 == pytest.approx(b.x3, rel=1e-12)
    assert sum(a.bins) == pytest.approx(1.0, rel=1e-13) and min(a.bins) > 0
    from repro.bench import peers

    saved = peers.saved_reference()
    assert saved is not None and saved["method"] == "fem"
    # 20 Crank-Nicolson steps on 8^3 cells: time error 6e-4 relative (measured), space 1e-4
    assert a.x3 == pytest.approx(saved["x3"], rel=1.5e-3)
    with pytest.raises(ValueError, match="multiple of 8"):
        ref.peer_run(12, 4)


def test_the_saved_peer_reference_meets_the_issue_accuracy():
    """The reference the peer benchmark reads: made by the FEM, <x3^2> with a relative uncertainty of
    at most 5e-4, 512 bin masses summing to 1."""
    from repro.bench import peers

    saved = peers.saved_reference()
    assert saved["method"] == "fem" and saved["x3_relative_uncertainty"] <= 5e-4
    assert len(saved["bins"]) == 512 and sum(saved["bins"]) == pytest.approx(1.0, rel=1e-12)


def test_reference_data_state_lambda_1_within_half_a_percent():
    from repro import provenance
    from repro._checkout import source_checkout

    root = source_checkout()
    if root is None:
        pytest.skip("an installed package has no data/")
    path = root / "data" / "reference_summary.json"
    provenance.verify(path)
    summ = json.loads(path.read_text())
    lam1 = summ["lambda_1"]["uniform"]
    assert lam1["relative_uncertainty"] <= 5e-3 and summ["lambda_1"]["cosine"]["relative_uncertainty"] <= 5e-3
    # at least one independent family agrees within the stated uncertainty, and the bound holds
    assert lam1["families_used"] and lam1["cross_family_spread"] <= lam1["uncertainty"]
    assert lam1["limit"] <= lam1["upper_bound"]
    # every independent family's finest Ritz value lies above the limit (upper bounds) and within
    # reach of it
    for name, fam in summ["eigenvalues"].items():
        if name.startswith("heisenberg-uniform"):
            assert fam["lambda_1"]["values"][-1] >= lam1["limit"] - 3 * lam1["uncertainty"]
    assert summ["peer"]["x3_extrapolation"]["relative_uncertainty"] <= 5e-4


def _lattice_table():
    from repro import provenance
    from repro._checkout import source_checkout

    root = source_checkout()
    if root is None or not (root / "data" / "lattice_gap.csv").exists():
        pytest.skip("no lattice table (repro reference --lattice --finest 64) in this tree")
    summ = json.loads((root / "data" / "reference_summary.json").read_text())
    return provenance.read_csv(root / "data" / "lattice_gap.csv"), summ


@pytest.mark.slow
@pytest.mark.parametrize("pair", ["uniform", "cosine"])
def test_the_lattice_gap_table_is_what_the_lattice_computes(pair):
    """data/lattice_gap.csv holds what the current lattice computes: its levels up to h = 1/24 are
    recomputed (LOBPCG + AMG, constants deflated) and must agree to 1e-6 relative, so a lattice
    change that is not tabulated again fails here."""
    from repro.bench.lattice_gap import lattice_gaps

    table, _ = _lattice_table()
    rows = table[(table["pair"] == pair) & (table["inverse_h"] <= 24)].sort_values("inverse_h")
    fresh = lattice_gaps(tuple(int(r) for r in rows["inverse_h"]), pairs=(pair,))
    assert [r["lambda_1"] for r in fresh] == pytest.approx(list(rows["lambda_1"]), rel=1e-6)


def _meet(pair: str) -> tuple[bool, dict]:
    table, summ = _lattice_table()
    rows = table[table["pair"] == pair].sort_values("inverse_h")
    lat = ref.extrapolate(list(rows["inverse_h"]), list(rows["lambda_1"]))
    fem = summ["lambda_1"][pair]
    band = 2.0 * math.hypot(lat.uncertainty, fem["uncertainty"])
    return abs(lat.value - fem["limit"]) <= band, {"lattice": lat, "fem": fem, "band": band}


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the default lattice's lambda_1 (1/h = 8 .. 64: 1.7030, 1.4811, 1.3922, 1.3247, "
                   "1.3009, 1.2800) extrapolates to 1.2743 +- 0.0043 (order 2.2), above the FEM's rigorous upper bound "
                   "1.2638 and 1.4% above its limit 1.2568 +- 0.0020: the x3-face layer is not consistent "
                   "(test_heisenberg_x3_faces_are_weakly_consistent)")
def test_the_lattice_lambda_1_and_the_fem_converge_to_the_same_value_for_a_b_one():
    """Item 3 of the reference issue: the default lattice's lambda_1 under refinement, extrapolated
    with its own uncertainty, against the FEM limit: they must meet within twice the combined
    uncertainty (k = 2 on the root sum of squares)."""
    ok, why = _meet("uniform")
    assert ok, why


@pytest.mark.slow
def test_the_lattice_lambda_1_and_the_fem_meet_for_the_cosine_pair():
    """The same for the diffusion law of the cosine target (lattice levels up to 1/32: 0.08839 +- 0.00078
    against 0.088822 +- 0.000049).  They meet, but with the lattice's wide band at these levels; the
    pair a = b = 1 also met at 1/32 and parted only with the level 1/64."""
    ok, why = _meet("cosine")
    assert ok, why


def test_the_reference_figures_read_the_tables_only():
    """lambda1_convergence draws one panel per pair from the tables (the band at the stated limit);
    work_precision draws nothing without peer runs."""
    import pandas as pd

    from repro.plotting.reference import lambda1_convergence, work_precision

    eigen = pd.DataFrame([{"problem": f"heisenberg-{p}", "element": "hex2", "grading": 2.0, "n": n,
                           "lambda_1": v + 1.0 / n} for p, v in (("uniform", 1.25), ("cosine", 0.09)) for n in (8, 16)])
    lattice = pd.DataFrame([{"pair": "uniform", "inverse_h": 16, "lambda_1": 1.4}])
    summ = {"lambda_1": {p: {"limit": v, "uncertainty": 0.01 * v} for p, v in (("uniform", 1.25), ("cosine", 0.09))}}
    fig = lambda1_convergence(eigen, lattice, summ)
    assert len(fig.axes) == 2
    lo, hi = fig.axes[0].get_ylim()
    assert lo < 1.25 * 0.99 and hi >= 1.4
    assert work_precision([{"name": "peers: x", "notes": {}}]) is None
    rec = {"name": "peers: x", "notes": {"runs": {"repro": [{"wall": 1.0, "l1_error": 0.1, "x3_error": 0.01},
                                                            {"wall": 2.0, "l1_error": 0.05, "x3_error": 0.005}]}}}
    assert len(work_precision([rec]).axes) == 2


def test_the_stiffness_carries_b_exactly():
    """With b = 1 + x1 and u = x3 (X1 u = -x2, X2 u = x1): u^T K u = int (1 + x1)(x1^2 + x2^2) = 13/48 over
    the box, exact for Q2 with the 6-point rule; b = 1 would give 1/6."""
    K, _, bas = ref.pencil(BOX, ref.Level(4, "hex2", 2.0), b=lambda x: 1.0 + x[:, 0])
    x3 = bas.project(lambda x: x[2])
    assert x3 @ K @ x3 == pytest.approx(13 / 48, rel=1e-12, abs=0.0)


def test_spectral_gap_is_the_exact_first_nonzero_eigenvalue_of_a_neumann_box_graph():
    """LOBPCG with AMG and the constants deflated on the cell-centred Neumann Laplacian of the unit cube
    with n cells per side: its lowest nonzero eigenvalue is 4 n^2 sin^2(pi / 2n) (three times) exactly."""
    from repro.grid.builders import euclidean_box_graph
    from repro.grid.operator import assemble
    from repro.grid.spectrum import spectral_gap

    n = 6
    lam = spectral_gap(assemble(euclidean_box_graph(EUCLID_CUBE, n)), k=3, tol=1e-9)
    exact = 4 * n**2 * math.sin(math.pi / (2 * n)) ** 2
    assert lam == pytest.approx([exact] * 3, rel=1e-9, abs=0.0)


EUCLID_CUBE = EuclideanBox(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0))
