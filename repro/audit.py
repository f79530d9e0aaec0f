"""The hypotheses audit: for each Section V example and each hypothesis of the theorem it
illustrates, whether it holds, with a function that computes the evidence."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .errors import require_choice


@dataclass(frozen=True)
class AuditEntry:
    example: str
    theorem: str
    hypothesis: str
    status: str  # "holds", "violated", "not checkable"
    evidence: Callable[[], dict[str, Any]]
    how_the_example_copes: str = ""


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
            "rank of {X1, X2} (span V = TM needs 3)": 2, "div X_i (Lebesgue)": [str(d) for d in box.divergences()]}


def _brockett_target_bounds(floor: float) -> dict:
    from .targets import brockett_balls

    t = brockett_balls(floor=floor)
    return {"c": t.c, "min y^d": t.c * floor, "max y^d": t.c * (1 + floor), "a = 1/f ranges over":
            [1 / (t.c * (1 + floor)), (1 / (t.c * floor)) if floor > 0 else float("inf")],
            "balls disjoint": bool(min(np.linalg.norm(np.subtract(p, q)) for i, p in enumerate(t.centers)
                                       for q in t.centers[i + 1:]) > 2 * t.radius),
            "balls inside the box": bool(all(12.5 <= c <= 87.5 for p in t.centers for c in p))}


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
    return {"y^d at the 8 rotations by 120 deg about (+-1,+-1,+-1)/sqrt 3": vals,
            "consequence": "f is not bounded below: a = 1/f and v = D/y^d are unbounded",
            "L1 distance of the floored target (y^d + 0.02)/1.02 to y^d (Monte Carlo, 2e5 Haar samples)":
                delta / (1 + delta) * mean_dev}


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
    return {"r_2(z) at z = 1, 10, 100": [float(v) for v in r(np.array([1.0, 10.0, 100.0]))],
            "bounded": bool(np.isfinite(r.bound)), "supports": "r_1 on (-inf, 0], r_2 on [0, inf)"}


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
               "the floor 0.001 keeps f >= 1.5e-8 > 0; v = D/y^d has contrast 1000 between the floor region and the balls"),
    AuditEntry("brockett", "eq. (Mainsys1hol2)", "f in W^{1,inf} (for the drift law u_i = X_i f / f)", "violated",
               lambda: _brockett_target_bounds(0.001),
               "the example uses the diffusion law b = a, which needs only a, b in L^inf; the jumps of v at the ball "
               "surfaces are crossed exactly by the particle scheme"),
    AuditEntry("brockett", "eq. (SDEhol)", "reflection that realizes the zero-flux condition", "violated",
               lambda: {"paper": "normal n", "zero flux": "conormal D n"},
               "we reflect along D n (errata: normal reflection shears the stationary law)"),
    AuditEntry("so3", "thm:stablin", "asmp1(2): M compact without boundary", "holds",
               lambda: {"SO(3)": "compact Lie group, no boundary"}),
    AuditEntry("so3", "thm:stablin", "f bounded below by a positive constant", "violated", _so3_zeros,
               "the run uses (y^d + 0.02)/1.02, bounded below by 0.0196, so v <= 51 D; its L1 distance to y^d "
               "(computed in the evidence) is below the sampling floor of 5,000 agents"),
    AuditEntry("so3", "thm:stablin", "X_i skew-adjoint for Haar measure, bracket generating", "holds",
               lambda: {"unimodular": True, "note": "see repro.errata.manifolds (bracket sign)"}),
    AuditEntry("brockett-interacting", "Section IV theorems", "asmp2 (Laplacian on a C^{1,1} chain domain, or a compact M "
               "without boundary)", "violated", lambda: _box_space_status("heisenberg"),
               "the Section IV checks run on the Heisenberg box and are reported as out of hypothesis"),
    AuditEntry("brockett-interacting", "eq. (reacp)", "r_i : R -> [0, beta] bounded and Lipschitz", "violated",
               _reactions_bounded, "eq. (reac) is unbounded; in the run the rates stay finite, so a cap beta would "
               "never act"),
    AuditEntry("brockett-interacting", "Section IV", "the particle system converges to the PDE (McKean-Vlasov)",
               "not checkable", lambda: {"paper": "left for future work (l.417)"},
               "the report of 40 moving agents is not reachable as stated", ),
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
               lambda: {"literal": "x_i^2 >= 0.75 for all i: empty (sum x_i^2 = 1 < 2.25)",
                        "read as": "for some i: six caps of 30 deg"},
               "we use the six caps"),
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
        rows.append(row)
    return pd.DataFrame(rows)


def entries(example: str | None = None) -> list[AuditEntry]:
    if example is not None:
        require_choice("example", example, {e.example for e in AUDIT})
    return [e for e in AUDIT if example is None or e.example == example]
