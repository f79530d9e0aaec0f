"""The hypotheses audit: for each Section V example and each hypothesis of the theorem it
illustrates, whether it holds, with a function that computes the evidence.

``how_the_example_copes`` is a template like an erratum's finding (``repro.errata``): its numbers
are placeholders filled from the evidence through ``values``; numbers kept literal are listed in
``literals`` with their reasons.  An entry about the paper's wording quotes it as its evidence
(``repro.errata.quotation``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from .errors import require_choice


@dataclass(frozen=True)
class AuditEntry:
    example: str
    theorem: str
    hypothesis: str
    status: str  # "holds", "violated", "not checkable"
    evidence: Callable[[], dict[str, Any]]
    how_the_example_copes: str = ""  # a template of the evidence when ``values`` is given, else plain text
    values: Mapping[str, Any] = field(default_factory=dict)  # placeholder -> quantity (see repro.errata.Value)
    literals: Mapping[str, str] = field(default_factory=dict)  # number left literal in the text -> why

    @property
    def template(self) -> str:
        """``how_the_example_copes`` as a format template (plain text has its braces escaped)."""
        text = self.how_the_example_copes
        return text if self.values else text.replace("{", "{{").replace("}", "}}")

    def copes(self, evidence: Mapping[str, Any] | None = None) -> str:
        """How the example copes, with its numbers filled from ``evidence`` (computed when not given)."""
        from .errata import render_template

        return render_template(self.template, self.values, self.evidence() if evidence is None else evidence)


def _box_space_status(name: str) -> dict:
    from .spaces import get_space

    sp = get_space(name)
    return {h.name: f"{h.status}: {h.evidence}" for h in sp.hypotheses()}


def _box_asmp1() -> dict:
    """asmp1 on the Brockett boxes: the space's statuses and the edge modes' Rayleigh quotients
    (bounded on disjoint supports: no compact embedding, so no eps-delta domain)."""
    from .spaces import HeisenbergBox, get_space
    from .spaces.edge_modes import edge_modes

    out: dict = {"statuses": _box_space_status("heisenberg")}
    for name, box in (("[0,100]^3", HeisenbergBox(hi=(100.0, 100.0, 100.0))), ("[0,1]^2 x [0,1/4]", get_space("heisenberg"))):
        e = edge_modes(box)
        out[f"edge modes on {name}: R_k"] = list(e.rayleigh)
        out[f"edge modes on {name}: disjoint supports inside the box"] = e.supports_disjoint and e.inside_box
        out[f"edge modes on {name}: bounded (max R_k / min R_k)"] = max(e.rayleigh) / min(e.rayleigh)
    return out


def _brockett_bracket() -> dict:
    from .spaces import HeisenbergBox

    box = HeisenbergBox(hi=(100.0, 100.0, 100.0))
    pts = box.sample_uniform(np.random.default_rng(0), 100)
    return {"[X1, X2]": str(list(box.symbolic_bracket())), "min rank of {X1, X2, [X1, X2]}": int(box.bracket_rank(pts).min()),
            f"rank of {{X1, X2}} (span V = TM needs {len(box.coords)})": int(box.bracket_rank(pts, depth=0).max()),
            "div X_i (Lebesgue)": [str(d) for d in box.divergences()]}


def _brockett_target_bounds(floor: float) -> dict:
    from .spaces import HeisenbergBox
    from .targets import brockett_balls

    t = brockett_balls(floor=floor)
    box = HeisenbergBox(hi=(100.0, 100.0, 100.0))
    lo, hi = np.asarray(box.lo, float), np.asarray(box.hi, float)
    C = np.asarray(t.centers, float)
    return {"floor": floor, "c": t.c, "min y^d": t.c * floor, "max y^d": t.c * (1 + floor),
            "contrast max y^d / min y^d": (1 + floor) / floor if floor > 0 else float("inf"), "a = 1/f ranges over":
            [1 / (t.c * (1 + floor)), (1 / (t.c * floor)) if floor > 0 else float("inf")],
            "balls disjoint": bool(min(np.linalg.norm(np.subtract(p, q)) for i, p in enumerate(t.centers)
                                       for q in t.centers[i + 1:]) > 2 * t.radius),
            "balls inside the box": bool(np.all(C - t.radius >= lo) and np.all(C + t.radius <= hi))}


def _brockett_jumps() -> dict:
    """The target's jump at the ball surfaces and its difference quotients (errata E-brockett-target-jumps)."""
    from .errata.section5 import brockett_target_jumps

    return {**_brockett_target_bounds(0.001), **brockett_target_jumps()}


def _reflection() -> dict:
    from .errata import quotation
    from .spaces import HeisenbergBox

    box = HeisenbergBox(hi=(100.0, 100.0, 100.0))
    out = quotation(r"(l.173) +~\mathbf{n}(\mathbf{Z}(t))d\psi(t) ... (l.176) $\mathbf{n}(\mathbf{x})$ is the normal "
                    r"to the boundary at $\mathbf{x} \in \partial \Omega$")
    for name, x, n in (("x1 = 0 at (0, 60, 30)", [0.0, 60.0, 30.0], [-1.0, 0.0, 0.0]),
                       ("x3 = 0 at (30, 60, 0)", [30.0, 60.0, 0.0], [0.0, 0.0, -1.0])):
        Dn = box.conormal(np.array([x]), np.array(n))[0]
        cos = float(np.dot(Dn, n) / np.linalg.norm(Dn))
        out[f"face {name}: zero-flux direction D n"] = Dn.tolist()
        out[f"face {name}: angle between D n and n (deg)"] = float(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return out


def _so3_compact() -> dict:
    from .spaces import get_space

    so3 = get_space("so3")
    A = so3.sample_uniform(np.random.default_rng(2), 2000).reshape(-1, 3, 3)
    return {"has a boundary": bool(so3.has_boundary),
            "max |A^T A - I| over 2000 Haar samples (closed in R^9)": float(np.abs(
                np.einsum("nki,nkj->nij", A, A) - np.eye(3)).max()),
            "max |A_ij| (bounded in R^9)": float(np.abs(A).max()),
            "min det A": float(np.linalg.det(A).min()),
            "asmp1(2) status of the space": {h.name: h.status for h in so3.hypotheses()}["asmp1(2)"]}


def _so3_skew() -> dict:
    import sympy as sp

    from .spaces import get_space

    so3 = get_space("so3")
    div = [str(sp.simplify(sum(sp.diff(X[k], so3.coords[k]) for k in range(len(so3.coords)))))
           for X in so3.symbolic_fields()]
    pts = so3.sample_uniform(np.random.default_rng(3), 100)
    return {"ambient divergence of A -> B_i A (Haar measure is their invariant measure)": div,
            "min rank of {X1, X2, [X1, X2]} at 100 Haar samples": int(so3.bracket_rank(pts).min()),
            "dimension of SO(3)": int(so3.dim)}


def _sphere_target() -> dict:
    from .errata.manifolds import s2_target_empty

    ev = s2_target_empty()
    keys = ("max over S^2 of min_i x_i^2 (numerical maximization)", "uniform points meeting 'for all i'",
            "uniform points", "fraction meeting 'for some i' (Monte Carlo)", "cap angular radius (deg), arccos(sqrt(0.75))")
    return {k: ev[k] for k in keys}


def _not_checkable() -> dict:
    from .errata import quotation

    return quotation(r"(l.417) further analysis is required to establish a rigorous connection between the two "
                     r"systems \eqref{eq:vecpdeini} and \eqref{eq:clpPDEdsicon}. Such an analysis is beyond the scope "
                     r"of this articl[e]")


def _so3_zeros() -> dict:
    from .spaces.so3 import paper_target

    axes = np.array([[sx, sy, sz] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)]) / np.sqrt(3)
    vals = []
    for n in axes:
        K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
        R = np.eye(3) + np.sin(2 * np.pi / 3) * K + (1 - np.cos(2 * np.pi / 3)) * K @ K
        vals.append(float(paper_target(R.reshape(1, 9))[0]))
    from .spaces import get_space

    A = get_space("so3").sample_uniform(np.random.default_rng(1), 200_000)
    mean_dev = float(np.abs(1.0 - paper_target(A)).mean())
    delta = 0.02
    return {"floor delta of the run": delta,"y^d at the 8 rotations by 120 deg about (+-1,+-1,+-1)/sqrt 3": vals,
            "consequence": "f is not bounded below: a = 1/f and v = D/y^d are unbounded",
            _SO3_L1: delta / (1 + delta) * mean_dev}


_SO3_L1 = "L1 distance of the floored target (y^d + delta)/(1 + delta) to y^d (Monte Carlo, 2e5 Haar samples)"


def _sphere_rank() -> dict:
    from .grid.manifold_builders import sphere_grid
    from .grid.operator import assemble
    from .spaces import get_space

    sp = get_space("sphere")
    pts = sp.sample_uniform(np.random.default_rng(0), 2000)
    ranks = sp.bracket_rank(pts)
    # the sign of A = A_1^1 = sum X_i^* X_i: its quadratic form on the S^2 grid at random functions
    op = assemble(sphere_grid(sp, 8))
    u = np.random.default_rng(1).standard_normal((op.graph.n, 20))
    forms = np.array([op.inner(op.matrix @ u[:, k], u[:, k]) for k in range(u.shape[1])])
    return {"min rank of {X1, X2, [X1, X2]} at 2000 points": int(ranks.min()),
            "min <u, A u> / <u, u> over 20 random u on the S^2 grid (n = 8)":
                float(min(f / op.inner(u[:, k], u[:, k]) for k, f in enumerate(forms))),
            "sign of A = sum X_i^* X_i": int(np.sign(forms.min())),
            "hypotheses": {h.name: h.status for h in sp.hypotheses()}}


def _reactions_bounded() -> dict:
    from .semilinear.reactions import PaperLinear

    r = PaperLinear("right", k=500.0)
    r1 = PaperLinear("left", k=500.0)
    z = np.linspace(-10.0, 10.0, 201)
    return {"r_2(z) at z = 1, 10, 100": [float(v) for v in r(np.array([1.0, 10.0, 100.0]))],
            "bounded": bool(np.isfinite(r.bound)),
            "r_1 > 0 only for z < 0": bool(np.all((r1(z) > 0) == (z < 0))),
            "r_2 > 0 only for z > 0": bool(np.all((r(z) > 0) == (z > 0)))}


def _reachability() -> dict:
    from .examples.reachability import brockett_as_stated

    return brockett_as_stated().to_dict()


AUDIT: tuple[AuditEntry, ...] = (
    AuditEntry("brockett", "thm:stablin", "asmp1 (one of: eps-delta domain in R^n; compact M; C^1 boundary with span V = TM)",
               "violated", _box_asmp1,
               "(2) and (3) fail, and so does (1): the edge modes (computed in the evidence, on [0,100]^3 and on "
               "[0,1]^2 x [0,1/4]) show that WH^1 is not compactly embedded in L^2, which every eps-delta domain "
               "would give (errata E-spectrum-not-discrete); exponential stability still holds with a positive "
               "spectral gap, which the finite-element reference measures; the grid checks run on the box and "
               "report it"),
    AuditEntry("brockett", "thm:stablin", "bracket generating fields, X_i skew-adjoint", "holds", _brockett_bracket),
    AuditEntry("brockett", "thm:stablin", "a, b bounded above and below (f >= c > 0)", "holds",
               lambda: _brockett_target_bounds(0.001),
               "the floor {floor:g} keeps f >= {fmin:.2g} > 0; v = D/y^d has contrast {contrast:.4g} between the "
               "floor region and the balls",
               values={"floor": "floor", "fmin": "min y^d", "contrast": "contrast max y^d / min y^d"}),
    AuditEntry("brockett", "eq. (Mainsys1hol2)", "f in W^{1,inf} (for the drift law u_i = X_i f / f)", "violated",
               _brockett_jumps,
               "the example uses the diffusion law b = a, which needs only a, b in L^inf; the jumps of v at the ball "
               "surfaces are crossed exactly by the particle scheme"),
    AuditEntry("brockett", "eq. (SDEhol)", "reflection that realizes the zero-flux condition", "violated",
               _reflection,
               "we reflect along D n, which makes an angle of {angle1:.3g} deg with n on the face x1 = 0 and "
               "{angle3:.2g} deg on the face x3 = 0 at the evidence's points (errata: normal reflection shears the "
               "stationary law)",
               values={"angle1": "face x1 = 0 at (0, 60, 30): angle between D n and n (deg)",
                       "angle3": "face x3 = 0 at (30, 60, 0): angle between D n and n (deg)"}),
    AuditEntry("so3", "thm:stablin", "asmp1(2): M compact without boundary", "holds",
               _so3_compact),
    AuditEntry("so3", "thm:stablin", "f bounded below by a positive constant", "violated", _so3_zeros,
               "the run uses (y^d + {delta:g})/{one_plus:g}, bounded below by {low:.3g}, so v <= {vmax:.3g} D; its "
               "L1 distance to y^d is {l1:.2g} (Monte Carlo, in the evidence)",
               values={"delta": "floor delta of the run", "one_plus": lambda ev: 1 + ev["floor delta of the run"],
                       "low": lambda ev: ev["floor delta of the run"] / (1 + ev["floor delta of the run"]),
                       "vmax": lambda ev: (1 + ev["floor delta of the run"]) / ev["floor delta of the run"],
                       "l1": _SO3_L1}),
    AuditEntry("so3", "thm:stablin", "X_i skew-adjoint for Haar measure, bracket generating", "holds",
               _so3_skew),
    AuditEntry("brockett-interacting", "Section IV theorems", "asmp2 (Laplacian on a C^{1,1} chain domain, or a compact M "
               "without boundary)", "violated", lambda: _box_space_status("heisenberg"),
               "the Section IV checks run on the Heisenberg box and are reported as out of hypothesis"),
    AuditEntry("brockett-interacting", "eq. (reacp)", "r_i : R -> [0, beta] bounded and Lipschitz", "violated",
               _reactions_bounded, "eq. (reac) is unbounded; in the run the rates stay finite, so a cap beta would "
               "never act"),
    AuditEntry("brockett-interacting", "Section IV", "the particle system converges to the PDE (McKean-Vlasov)",
               "not checkable", _not_checkable,
               "the report of 40 moving agents is not reachable as stated (the next entry)",
               literals={"40 moving agents": "the paper's report (l.1105)"}),
    AuditEntry("brockett-interacting", "Section V", "the reported count is reachable with the stated k and units",
               "violated", _reachability, "densities counted in agents per unit volume reach it"),
    AuditEntry("nilmanifold", "thm:stablin", "asmp1(2): M compact without boundary (the Brockett fields on "
               "Gamma\\H, the quotient of the Heisenberg group by its integer lattice)", "holds",
               lambda: _box_space_status("nilmanifold"),
               "not an example of the paper: the space on which the Brockett-field statements apply literally "
               "(the checks run on it; the Heisenberg box keeps its boundary)"),
    AuditEntry("nilmanifold", "Section IV theorems", "asmp2(2): compact manifold without boundary, A = sum X_i^* X_i",
               "holds", lambda: _box_space_status("nilmanifold")),
    AuditEntry("sphere-interacting", "Section IV theorems", "asmp2(2): compact manifold without boundary, A = sum X_i^* X_i "
               "(the paper's -A is the sign slip of E-asmp2-sign)", "holds", _sphere_rank),
    AuditEntry("sphere-interacting", "Section V", "the target is a nonempty density", "violated",
               _sphere_target,
               "we use the six caps of {deg:.3g} deg ({frac:.1%} of the sphere): read literally no point qualifies "
               "(min_i x_i^2 <= {maxmin:.4g} < 0.75; {hits} of {n:,} uniform points meet it)",
               values={"deg": "cap angular radius (deg), arccos(sqrt(0.75))",
                       "frac": "fraction meeting 'for some i' (Monte Carlo)",
                       "maxmin": "max over S^2 of min_i x_i^2 (numerical maximization)",
                       "hits": "uniform points meeting 'for all i'", "n": "uniform points"},
               literals={"0.75": "the paper's threshold (quoted)"}),
)


def audit_table(run_evidence: bool = True):
    """The audit as a pandas DataFrame (evidence computed when ``run_evidence``)."""
    import pandas as pd

    rows = []
    for e in AUDIT:
        row = {"example": e.example, "theorem": e.theorem, "hypothesis": e.hypothesis, "status": e.status,
               "how the example copes": e.how_the_example_copes}
        if run_evidence:
            row["evidence"] = e.evidence()
            row["how the example copes"] = e.copes(row["evidence"])
        rows.append(row)
    return pd.DataFrame(rows)


def entries(example: str | None = None) -> list[AuditEntry]:
    if example is not None:
        require_choice("example", example, {e.example for e in AUDIT})
    return [e for e in AUDIT if example is None or e.example == example]
