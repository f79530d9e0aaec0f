"""Corrected figures of the errata, the audit and the docstrings, each computed here."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.sparse.csgraph import connected_components

from repro.errata import load_all as load_errata
from repro.grid.builders import heisenberg_lattice
from repro.spaces import get_space
from repro.targets import brockett_balls


def test_brockett_ball_mass_is_c_times_one_plus_floor_times_the_ball_volume():
    """E-brockett-constants: in the balls the target is c (1 + floor), so they carry c (1 + floor) |balls|."""
    t = brockett_balls(0.001)
    centres = np.asarray(t.centers, float)
    inside = float(t(centres[:1])[0])  # the target's value in a ball
    mass = inside * len(centres) * 4.0 / 3.0 * np.pi * t.radius**3
    e = load_errata()["E-brockett-constants"]
    ev = e.evidence()
    assert ev["mass in the balls with floor, c (1 + floor) |balls|"] == pytest.approx(mass, rel=1e-12)
    assert f"{mass:.5f}" in e.finding and "%" not in e.finding


@pytest.mark.parametrize("r", [8, 12, 16])
def test_two_edge_lattice_components_are_those_of_the_docstring(r):
    """heisenberg_lattice(edges="two"): connected with boundary="clamp"; with "drop" two parity classes
    of equal size plus 1/h small pieces, the counts its docstring states."""
    box = get_space("heisenberg")
    clamp = heisenberg_lattice(box, 1 / r, edges="two", boundary="clamp")
    assert connected_components(clamp.C, directed=False)[0] == 1
    drop = heisenberg_lattice(box, 1 / r, edges="two", boundary="drop")
    n, labels = connected_components(drop.C, directed=False)
    sizes = np.sort(np.bincount(labels))[::-1]
    assert sizes[0] == sizes[1] and sizes[:2].sum() > 0.9 * drop.n
    assert n == 2 + r
    doc = " ".join(heisenberg_lattice.__doc__.split())
    stated = re.search(r"\((\d+), (\d+), (\d+) components at h = 1/8, 1/12, 1/16\)", doc)
    assert stated and int(stated.group((8, 12, 16).index(r) + 1)) == n


def test_sphere_audit_states_the_sign_of_asmp2():
    """The sphere-interacting audit entry reads A = sum X_i^* X_i (E-asmp2-sign): A_1^1 >= 0 on the S^2 grid."""
    from repro.audit import entries

    (entry,) = [e for e in entries("sphere-interacting") if e.hypothesis.startswith("asmp2(2)")]
    assert "-A" not in entry.hypothesis.split("(the paper")[0] and "A = sum X_i^* X_i" in entry.hypothesis
    ev = entry.evidence()
    assert ev["sign of A = sum X_i^* X_i"] == 1
    assert ev["min <u, A u> / <u, u> over 20 random u on the S^2 grid (n = 8)"] > 0
    assert load_errata()["E-asmp2-sign"].evidence()["largest eigenvalue of A_1^1 (= sum X_i^* X_i >= 0)"] > 0


def test_the_ito_reading_settles_to_f_squared_and_the_stratonovich_reading_to_f():
    """particles-ito-stratonovich: the Heun (Stratonovich) swarm is within the sampling floor of f and far
    from f^2 / int f^2; the Ito swarm the other way round.  Fixed seeds (the evidence's own streams).
    False-failure rate for N i.i.d. draws from the stated law: P(L1 > 1.25 floor) = 1e-4 (2 10^4
    multinomial samples of these 128 cells: L1 sd 0.006 about the floor 0.089), P(chi2 p < 1e-3) =
    1e-3; family-wise about 1.2e-3."""
    ev = load_errata()["particles-ito-stratonovich"].evidence()
    floor, gap = ev["L1 floor"], ev["L1 between f and f^2/int f^2"]
    assert gap > 2 * floor  # the two laws are told apart at this N
    heun, ito = ev["heun"], ev["ito"]
    assert heun["L1 to f"] < 1.25 * floor < heun["L1 to f^2/int f^2"]
    assert ito["L1 to f^2/int f^2"] < 1.25 * floor < ito["L1 to f"]
    assert heun["chi2 p-value against f"] > 1e-3 > 1e-10 > ito["chi2 p-value against f"]


def test_the_literal_kernel_sum_keeps_about_half_the_agents_moving():
    """particles-kde-agents: with the sum over all agents about half the swarm still moves at T = 2.4,
    against a few percent for the stopped-agent estimate; the own-term ratios are the finding's.
    Fixed seeds; the bounds are 12, 7 and 5 binomial standard deviations (N = 1000) from the measured
    fractions 0.545, 0.024 and 0.032, so the false-failure rate is below 1e-6."""
    e = load_errata()["particles-kde-agents"]
    ev = e.evidence()
    (runs,) = [v for k, v in ev.items() if k.startswith("S^2 runs")]
    last = {k: v["moving fraction at t = 0.6, 1.2, 2.4"][-1] for k, v in runs.items()}
    assert last["all agents, own term counted (literal eq. kern)"] > 0.35
    assert max(last["stopped agents, own term left out (default)"], last["stopped agents, own term counted"]) < 0.06
    own = ev["own term (Brockett, N_p = 1000)"]
    assert f"{own['eps = 5.0']['ratio to y^d in the balls']:.2f} y^d at eps = 5" in e.finding
    assert f"about {own['eps = 0.1']['ratio to y^d in the balls']:.1e}".replace("e+0", "e") in e.finding


@pytest.mark.parametrize("hi", [(1.0, 1.0, 0.25), (100.0, 100.0, 100.0)])
def test_edge_modes_keep_bounded_rayleigh_quotients_on_the_brockett_boxes(hi):
    """E-spectrum-not-discrete: on [0,1]^2 x [0,1/4] and the paper's [0,100]^3 the edge modes have
    X1 u = 0, disjoint supports inside the box and Rayleigh quotients that do not grow as their
    supports shrink 4x per step (so no compact embedding); with the coordinate fields of a Euclidean box
    (the control: Rellich's compact embedding) the same family's quotients grow 16x per step."""
    from repro.spaces import EuclideanBox, HeisenbergBox
    from repro.spaces.edge_modes import edge_modes

    e = edge_modes(HeisenbergBox(hi=hi))
    assert e.supports_disjoint and e.inside_box and e.x1_derivative_max == 0.0
    assert max(e.rayleigh) / min(e.rayleigh) < 1 + 1e-9 and np.isfinite(e.bound)
    c = edge_modes(EuclideanBox(hi=hi), count=4)
    assert all(b / a > 15 for a, b in zip(c.rayleigh, c.rayleigh[1:]))


def test_the_spectrum_erratum_and_the_asmp1_audit_compute_their_evidence():
    """The Ritz values above lambda_1 fall under every refinement, lambda_1 (the gap) is positive, and the
    audit of asmp1 on the Brockett example says 'violated' from the edge modes of both boxes."""
    from repro.audit import entries

    ev = load_errata()["E-spectrum-not-discrete"].evidence()
    assert ev["every lambda_k (k >= 2) decreases under every refinement"] is True
    assert ev["gap positive (limit - 3 x uncertainty > 0)"] is True
    assert ev["edge modes on [0,100]^3"]["max_k R_k"] > 0
    (entry,) = [e for e in entries("brockett") if e.hypothesis.startswith("asmp1")]
    assert entry.status == "violated"
    out = entry.evidence()
    assert out["statuses"]["asmp1(1)"].startswith("violated")
    assert out["edge modes on [0,100]^3: bounded (max R_k / min R_k)"] < 1 + 1e-9


# --- the texts are rendered from the evidence ---------------------------------------------------

_OPEN, _CLOSE = "\x00", "\x01"


def _unexplained_numbers(template, values, literals, evidence):
    """The numbers of the rendered text that neither a placeholder produced nor ``literals`` explain."""
    from repro.errata import literal_numbers, placeholders, render_template

    assert set(placeholders(template)) <= set(values), "a placeholder without a declared value"
    marked = render_template(template, values, evidence, wrap=(_OPEN, _CLOSE))
    bare = re.sub(f"{_OPEN}[^{_CLOSE}]*{_CLOSE}", " ", marked)
    unused = [lit for lit in literals if lit not in marked]
    assert not unused, f"literals declared but not in the text: {unused}"
    assert not set(values) - set(placeholders(template)), "values declared but not used by the template"
    return literal_numbers(bare, literals)


@pytest.fixture(scope="module")
def errata_evidence():
    return {k: e.computed() for k, e in load_errata().items()}


@pytest.mark.parametrize("eid", sorted(load_errata()))
def test_every_number_of_a_finding_comes_from_its_evidence(eid, errata_evidence):
    """Each finding renders with its evidence, every placeholder resolves, and no number remains
    that is not filled from the evidence or declared literal (with a reason) by the entry."""
    e = load_errata()[eid]
    ev = errata_evidence[eid]
    assert _unexplained_numbers(e.template, e.values, e.literals, ev) == []
    assert all(isinstance(r, str) and r for r in e.literals.values())
    assert e.render(ev) == e.finding  # the property renders the same text
    assert not re.search(r"\{(%s)(:[^{}]*)?\}" % "|".join(map(re.escape, e.values)), e.render(ev)) if e.values else True


@pytest.fixture(scope="module")
def audit_evidence():
    from repro.audit import AUDIT

    return [a.evidence() for a in AUDIT]


def test_every_number_of_the_audit_comes_from_its_evidence(audit_evidence):
    from repro.audit import AUDIT

    for a, ev in zip(AUDIT, audit_evidence):
        assert _unexplained_numbers(a.template, a.values, a.literals, ev) == [], a.hypothesis


def test_a_hard_coded_number_is_caught_and_a_placeholder_follows_the_evidence():
    """The check fails for a number typed into the text, and a rendered text changes with its evidence."""
    from repro.errata import Erratum

    e = Erratum("x", "l.1", "t", "c", "the mean is {m:.1f}, not 955", lambda: {"mean": 956.3}, values={"m": "mean"})
    assert _unexplained_numbers(e.template, e.values, e.literals, e.evidence()) == ["955"]
    assert e.render({"mean": 41.8}) == "the mean is 41.8, not 955"
    with pytest.raises(KeyError):
        Erratum("y", "l.1", "t", "c", "{undeclared:g}", dict).render({})


def test_the_stale_section5_numbers_are_now_those_of_the_tables(errata_evidence):
    """E-40-moving, E-62-moving and E-L1-comparison state the reference tables' means and sds."""
    from repro import provenance
    from repro.errata.section5 import reference_numbers

    runs = provenance.read_csv(reference_numbers()).set_index("setting")
    E = load_errata()
    forty = E["E-40-moving"].render(errata_evidence["E-40-moving"])
    for k in ("brockett-interacting: as stated (probability densities in the rates)",
              "brockett-interacting: densities in agents per unit volume, D = 20"):
        assert f"{runs.moving_mean[k]:.1f} +- {runs.moving_sd[k]:.1f}" in forty
    sixty = E["E-62-moving"].render(errata_evidence["E-62-moving"])
    assert f"{runs.moving_mean['sphere-interacting']:.1f} +- {runs.moving_sd['sphere-interacting']:.1f}" in sixty
    l1 = E["E-L1-comparison"].render(errata_evidence["E-L1-comparison"])
    for k in ("brockett-interacting: densities in agents per unit volume, D = 20",
              "brockett at the interacting example's N", "brockett at the paper's N"):
        assert f"{runs.l1_mean[k]:.3f}" in l1


def test_the_asmp2_sign_evidence_is_the_symmetric_pencil_spectrum(errata_evidence):
    """E-asmp2-sign: its extreme eigenvalues are those of W^-1/2 L W^-1/2 and its PSD flag follows them."""
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla

    from repro.errata.section3 import _small_operator
    from repro.grid.operator import assemble

    ev = errata_evidence["E-asmp2-sign"]
    g, _, _ = _small_operator()
    L, w = assemble(g).pencil()
    S = sps.diags(w**-0.5) @ L @ sps.diags(w**-0.5)
    top = spla.eigsh(S, k=1, which="LA", return_eigenvectors=False)[0]
    assert ev["largest eigenvalue of A_1^1 (= sum X_i^* X_i >= 0)"] == pytest.approx(top, rel=1e-8)
    tol = ev["rounding tolerance (1e-10 max |lambda|)"]
    assert ev["A_1^1 is positive semidefinite"] is (ev["smallest eigenvalue of A_1^1"] >= -tol)
    two = errata_evidence["E-A-two-uses"]
    assert two["they are opposite"] and two["A_1^1 form positive"]


def test_textual_slips_quote_the_paper_and_say_so(errata_evidence):
    from repro.errata import TEXTUAL_SLIP

    for eid in ("E-epsdel", "E-domain-wording", "E-labels-so3", "E-WH1a-index", "E-radius", "so3-e3-typo"):
        ev = errata_evidence[eid]
        assert ev["kind"] == TEXTUAL_SLIP and ev["quoted text"], eid
    assert errata_evidence["E-labels-so3"]["labels used twice"] == ["eq:genma"]
    ev = errata_evidence["E-WH1a-index"]
    assert ev["n (its dimension)"] > ev["m (control fields of the Brockett space)"]


def test_the_euclidean_box_asmp2_1_follows_its_own_evidence():
    """The box's corners are not C^{1,1}, so asmp2(1) is 'violated', as its evidence says."""
    (h,) = [h for h in get_space("euclidean").hypotheses() if h.name == "asmp2(1)"]
    assert h.status == "violated" and "not C^{1,1}" in h.evidence
