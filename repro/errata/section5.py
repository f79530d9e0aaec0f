"""Errata and examined places of Section V (the simulations), with executable evidence."""

from __future__ import annotations

from .. import provenance

import numpy as np
import sympy as sp

from . import erratum, quotation


@erratum("E-simulation-law", location="l.875, Section V.A", title="The simulated law is written 'v_i = 0, u_i = D/y_d'",
         claim="We simulate the SDE with v_i = 0 and u_i = D/y_d; its generator is eq. (diffgena).",
         finding="With v_i = 0 there is no noise: the agents follow the ODE x' = (D/y_d)(X_1 + X_2)(x), whose forward "
                 "equation y_t = -div((D/y_d) sum X_i y) is first order. y_d is stationary for it, but a transport "
                 "that keeps y_d dx invariant keeps ||y(t) - y_d||_1 = int |y/y_d - 1| y_d dx constant: the L1 curve "
                 "of Fig. L1nonin cannot decrease. The law that gives eq. (diffgena) and a decreasing curve is "
                 "u_i = 0, v_i = D/y_d (Stratonovich): its forward operator is D^2 div(a grad_H(a .)), a = 1/y_d.")
def simulation_law() -> dict:
    from ..lie import forward_operator as forward

    x1, x2, x3 = sp.symbols("x1:4", real=True)
    c = (x1, x2, x3)
    X = [sp.Matrix([1, 0, -x2]), sp.Matrix([0, 1, x1])]
    yd = sp.exp(sp.Function("g")(*c))
    D = sp.Symbol("D", positive=True)
    y = sp.Function("y")(*c)
    stated = forward(X, c, y, sp.Integer(0), [D / yd, D / yd])
    second_derivatives = [d for d in stated.atoms(sp.Derivative) if sum(n for _, n in d.variable_count) >= 2]
    diffusion = forward(X, c, y, D / yd, [0, 0])
    return {"stated law: forward operator has second derivatives": bool(second_derivatives),
            "stated law: y_d stationary": str(sp.simplify(forward(X, c, yd, sp.Integer(0), [D / yd, D / yd]))),
            "diffusion law u = 0, v = D/y_d: y_d stationary": str(sp.simplify(forward(X, c, yd, D / yd, [0, 0]))),
            "diffusion law: highest derivatives present": bool([d for d in diffusion.atoms(sp.Derivative)
                                                                if sum(n for _, n in d.variable_count) >= 2])}


@erratum("E-D-factor", location="l.875, Section V.A", title="How the diffusion coefficient D enters",
         claim="u_i = D/y_d with D a diffusion coefficient; the generator is eq. (diffgena).",
         finding="For v = D/y_d (Stratonovich) the forward operator is D^2 sum X_i(a X_i(a .)) with a = 1/y_d, so D "
                 "sets the time scale quadratically, and D must carry the units of y_d (a probability density: "
                 "y_d = {c:.2g} in the balls, so v = D/y_d is {inv:.2g} D there). The reproduction sets D = c so "
                 "that v = 1 in the balls.",
         values={"c": "c of the Brockett target (probability density in the balls)",
                 "inv": lambda ev: 1.0 / ev["c of the Brockett target (probability density in the balls)"]})
def d_factor() -> dict:
    from ..lie import apply_field
    from ..lie import forward_operator as forward

    x1, x2, x3 = sp.symbols("x1:4", real=True)
    c = (x1, x2, x3)
    X = [sp.Matrix([1, 0, -x2]), sp.Matrix([0, 1, x1])]
    a = sp.exp(sp.Function("h")(*c))
    y = sp.Function("y")(*c)
    D = sp.Symbol("D", positive=True)
    lhs = forward(X, c, y, D * a, [0, 0])
    rhs = D**2 * sum(apply_field(Xi, a * apply_field(Xi, a * y, c), c) for Xi in X)
    from ..targets import brockett_balls

    return {"forward(v = D a) - D^2 div(a grad_H(a y)) == 0": bool(sp.simplify(lhs - rhs) == 0),
            "c of the Brockett target (probability density in the balls)": brockett_balls().c}


_MOVING = "moving at t = 100 s in the reference runs (data/), mean, sd, seeds"
_AS_STATED = "brockett-interacting: as stated (probability densities in the rates)"
_AGENTS = "brockett-interacting: densities in agents per unit volume, D = 20"


def _runs(ev: dict, setting: str) -> list:
    return ev[_MOVING][setting]


@erratum("E-40-moving", location="l.1105 (and k = 500, l.1063)", title="40 agents moving at t = 100 s is not reachable as stated",
         claim="At t = 100 s there are only 40 agents in the state of motion (N_p = 1000, k = 500, eps = 5).",
         finding="With probability densities in the rates, q_1 <= k max y^d = {q1:.2g}/s, so each agent is still moving "
                 "at {T:g} s with probability >= {p:.3f} whatever the others do; P(moving <= {reported}) <= {tail:.0e}. "
                 "The count is reached when the densities in the rates count agents per unit volume (N rho~, N y^d) "
                 "and the moving agents are fast enough (in the D study of the Section V chapter, not recomputed "
                 "here, D between 10 and 30 brackets 40). Reference runs ({seeds} seeds, N = {N}): {m1:.1f} +- "
                 "{s1:.1f} moving as stated; {m2:.1f} +- {s2:.1f} with agent counts and D = 20.",
         values={"q1": lambda ev: ev["probability densities"]["k"] * ev["probability densities"]["max_yd"],
                 "T": ("probability densities", "T"), "p": ("probability densities", "P(still moving) >="),
                 "reported": ("probability densities", "reported"),
                 "tail": ("probability densities", "P(moving <= reported) <="),
                 "seeds": lambda ev: _runs(ev, _AS_STATED)[2], "N": ("probability densities", "N"),
                 "m1": lambda ev: _runs(ev, _AS_STATED)[0], "s1": lambda ev: _runs(ev, _AS_STATED)[1],
                 "m2": lambda ev: _runs(ev, _AGENTS)[0], "s2": lambda ev: _runs(ev, _AGENTS)[1]},
         literals={"D between 10 and 30 brackets 40": "a result of the D study of the Section V chapter, cited",
                   "D = 20": "the parameter of the reference run (its setting's name)"})
def forty_moving() -> dict:
    from ..examples.reachability import brockett_as_stated


    runs = provenance.read_csv(reference_numbers()).set_index("setting")
    return {"probability densities": brockett_as_stated().to_dict(),
            "agent counts per volume": brockett_as_stated("agents").to_dict(),
            _MOVING:
                {k: [float(runs.moving_mean[k]), float(runs.moving_sd[k]), int(runs.runs[k])]
                 for k in runs.index if k.startswith("brockett-interacting")}}


_SPHERE_MOVING = "moving at t = 100 s in the reference runs (k = 0.1), mean, sd, seeds"


@erratum("E-62-moving", location="l.1165", title="62 agents moving on S^2: k is not given",
         claim="Only 62 agents are in motion at t = 100 s (N_p = 1000, eps = 0.1).",
         finding="k is not stated. 62 of 1000 still moving requires k >= {k_norm:.2g} for densities of the "
                 "normalized area ({k_area:.2g} for the area, {k_agents:.2g} for agent counts). Reference runs at "
                 "k = 0.1 (normalized area, {seeds} seeds): {m:.1f} +- {s:.1f} moving.",
         status="erratum",
         values={"k_norm": "minimal k, normalized area", "k_area": "minimal k, area",
                 "k_agents": "minimal k, agent counts (normalized area)",
                 "m": (_SPHERE_MOVING, 0), "s": (_SPHERE_MOVING, 1), "seeds": (_SPHERE_MOVING, 2)},
         literals={"62 of 1000": "the paper's report (l.1165) and its N_p",
                   "k = 0.1": "the rate constant of the reference runs (a parameter)"})
def sixty_two() -> dict:
    from ..examples.reachability import sphere_minimal_k


    runs = provenance.read_csv(reference_numbers()).set_index("setting")
    return {"minimal k, normalized area": sphere_minimal_k("normalized area"), "minimal k, area": sphere_minimal_k("area"),
            "minimal k, agent counts (normalized area)": sphere_minimal_k("normalized area") / 1000,
            _SPHERE_MOVING:
                [float(runs.moving_mean["sphere-interacting"]), float(runs.moving_sd["sphere-interacting"]),
                 int(runs.runs["sphere-interacting"])]}


_FLOOR = "sampling floor of the 10^3-cell L1 estimator (target floor -> N -> floor)"
_L1 = "L1 at t = 100 s in the reference runs (data/), mean, sd, seeds, N"
_L1_KEYS = ("brockett-interacting: densities in agents per unit volume, D = 20", "brockett at the interacting example's N",
            "brockett at the paper's N")


@erratum("E-L1-comparison", location="l.1106", title="'The L1 norm at 100 s is smaller with interaction': not like for like",
         claim="The L1 norm at t = 100 s is smaller with agent interactions (Fig. L1inin) than without (Fig. L1nonin).",
         finding="The figures compare N = 1,000 stopped agents with N = 10,000 moving agents against different targets "
                 "(no floor vs floor 0.001). The histogram L1 of N i.i.d. draws from the target (the sampling floor) "
                 "scales like N^{{-1/2}}, so the comparison is dominated by N. Under the 10^3-cell estimator the claim is "
                 "not reproduced: at equal N = {N1:,} the two L1 values at 100 s agree within about one seed-to-seed "
                 "sd ({a:.3f} +- {sa:.3f} with interaction, stopped agents counted out of N; {b:.3f} +- {sb:.3f} "
                 "without; {na} and {nb} seeds), and at the paper's sizes it is reversed ({c:.3f} without, N = "
                 "{N2:,}), as the floors predict (sampling floors: {fa:.3f} without the target floor and {fb:.3f} with it at N = "
                 "{N1:,}, {fc:.3f} with it at N = {N2:,}).",
         values={"N1": (_L1, _L1_KEYS[0], 3), "a": (_L1, _L1_KEYS[0], 0), "sa": (_L1, _L1_KEYS[0], 1),
                 "na": (_L1, _L1_KEYS[0], 2), "b": (_L1, _L1_KEYS[1], 0), "sb": (_L1, _L1_KEYS[1], 1),
                 "nb": (_L1, _L1_KEYS[1], 2), "c": (_L1, _L1_KEYS[2], 0), "N2": (_L1, _L1_KEYS[2], 3),
                 "fa": (_FLOOR, "floor 0.0", 1000), "fb": (_FLOOR, "floor 0.001", 1000),
                 "fc": (_FLOOR, "floor 0.001", 10_000)},
         literals={"N = 1,000 stopped agents with N = 10,000 moving agents": "the sizes of the paper's figures",
                   "floor 0.001": "the targets' floors as the paper states them", "10^3-cell": "the estimator's "
                   "definition (10 cells a side)", "100 s": "the time of the paper's comparison"})
def l1_comparison() -> dict:

    from ..particles.ensemble import cell_masses, regular_cells, sampling_floor
    from ..targets import brockett_balls

    cells = regular_cells((0, 0, 0), (100, 100, 100), 10)
    out = {}
    for floor in (0.001, 0.0):
        p = cell_masses(cells, brockett_balls(floor=floor))
        out[f"floor {floor}"] = {N: sampling_floor(p, N).mean for N in (1000, 10_000)}
    runs = provenance.read_csv(reference_numbers()).set_index("setting")
    return {_FLOOR: out,
            _L1: {k: [float(runs.l1_mean[k]), float(runs.l1_sd[k]), int(runs.runs[k]), int(runs.N[k])] for k in _L1_KEYS}}


def reference_numbers():
    """The reference summaries of the Section V runs in data/ (full mode when present, else quick)."""
    from .._checkout import require_checkout

    data = require_checkout("the errata's reference runs (data/section5_numbers_*.csv)") / "data"
    full = data / "section5_numbers_full.csv"
    return full if full.exists() else data / "section5_numbers_quick.csv"


_EPS_L1 = "eps study (data/): mean L1 at t = 100 s by eps"


@erratum("E-eps-self-term", location="l.1111", title="'eps = 0.1: the agents did not converge but remained in motion'",
         claim="For eps = 0.1 the agents kept moving because the kernel sum is a poor density estimate.",
         finding="A stopped agent's own kernel term c(eps) K_eps(x, x) / N_p = c(eps) e^{{-1}} / N_p exceeds y^d by orders "
                 "of magnitude at eps = 0.1, so with the all-agent sum of eq. (kern) including the agent itself, q_2 > 0 "
                 "at every stopped agent and it restarts at once: the agents remain in motion. Estimating y_2 from the other "
                 "stopped agents (the feedback F_i(y_2) of Section IV) lets them stop, but at eps = 0.1 an agent in "
                 "the balls expects {nb:.1g} neighbours within eps ({ns:.2g} on the S^2 caps), so rho~ = 0 and agents "
                 "stop blindly inside the balls: the L1 distance at 100 s stays well above that of eps = 5 (eps "
                 "study: {l1a:.2f} at eps = 0.1 against {l1b:.2f} at eps = 5, means over {seeds} seeds; the own term "
                 "is {own:.2g} y^d at eps = 0.1).",
         values={"nb": "expected neighbours within eps = 0.1, Brockett balls",
                 "ns": "expected neighbours within eps = 0.1, S^2 caps (geodesic disc)",
                 "l1a": (_EPS_L1, 0.1), "l1b": (_EPS_L1, 5.0), "seeds": "eps study: seeds",
                 "own": "eps = 0.1: own term / y^d (probability units, N = 1000)"},
         literals={"eps = 0.1": "the paper's kernel width", "eps = 5": "the paper's kernel width",
                   "100 s": "the paper's final time"})
def eps_self_term() -> dict:
    from ..particles.kde import normalization
    from ..targets import brockett_balls

    yd = brockett_balls(floor=0.0).c
    out = {f"eps = {e}: own term / y^d (probability units, N = 1000)": normalization(e) * np.exp(-1.0) / 1000 / yd
           for e in (0.1, 5.0, 20.0)}
    # expected neighbours within eps of an agent at the target density (N = 1000)
    caps = 6 * 2 * np.pi * (1 - np.cos(np.pi / 6))
    out["expected neighbours within eps = 0.1, Brockett balls"] = 1000 * yd * 4 / 3 * np.pi * 0.1**3
    out["expected neighbours within eps = 0.1, S^2 caps (geodesic disc)"] = 1000 / caps * 2 * np.pi * (1 - np.cos(0.1))
    study = provenance.read_csv(_eps_study())
    study = study[study["estimate"] == study["estimate"].iloc[0]]  # the default estimate (stopped agents)
    out[_EPS_L1] = {float(e): float(v) for e, v in study.groupby("eps")["l1_at_100"].mean().items()}
    out["eps study: seeds"] = int(study.groupby("eps")["seed"].nunique().min())
    out["eps study: estimate"] = str(study["estimate"].iloc[0])
    return out


def _eps_study():
    from .._checkout import require_checkout

    data = require_checkout("the eps study of Section V (data/section5_eps_study_*.csv)") / "data"
    full = data / "section5_eps_study_full.csv"
    return full if full.exists() else data / "section5_eps_study_quick.csv"


@erratum("E-brockett-constants", location="l.896, l.1060", title="The Brockett targets' constants (examined)",
         claim="y^d = c [sum 1_B + 0.001] and y^d = c sum 1_B, balls of radius 12.5 at {25, 75}^3, c not given.",
         finding="Fine: the balls are disjoint (smallest centre distance {dist:g} > {diam:g}) and inside "
                 "[0,100]^3; c = {ca:.4e} with the floor and {cb:.4e} without; with the floor the target is c (1 + "
                 "{floor:g}) in the balls, which carry a mass c (1 + {floor:g}) |balls| = {mass:.5f}.", status="fine",
         values={"dist": "smallest distance between ball centres", "diam": "ball diameter", "ca": "c with floor",
                 "cb": "c without floor", "floor": "floor",
                 "mass": "mass in the balls with floor, c (1 + floor) |balls|"})
def brockett_constants() -> dict:
    from ..targets import brockett_balls

    a, b = brockett_balls(0.001), brockett_balls(0.0)
    C = np.asarray(a.centers, float)
    dist = min(float(np.linalg.norm(p - q)) for i, p in enumerate(C) for q in C[i + 1:])
    return {"smallest distance between ball centres": dist, "ball diameter": 2 * a.radius, "floor": a.floor,
            "balls inside [0,100]^3": bool(np.all(C - a.radius >= 0) and np.all(C + a.radius <= 100)),
            "c with floor": a.c, "c without floor": b.c,
            "mass in the balls with floor, c (1 + floor) |balls|": a.support_mass}


@erratum("E-neumann-sub-laplacian", location="l.341, l.414", title="n . grad y_1 = 0 for a sub-Laplacian",
         claim="The boundary condition of eqs. (vecpdeini), (clpPDEdsicon) is n . grad y_1 = 0.",
         finding="For A = -sum X_i^2 the natural (zero-flux) condition of the weak form is sum_i (X_i . n) X_i y_1 = "
                 "(D n) . grad y_1 = 0, D = sum X_i X_i^T; n . grad y_1 = 0 is that condition only where D n is "
                 "parallel to n (the Laplacian). On the x3-faces of the Brockett box D n = (-x2, x1, x1^2 + x2^2).")
def neumann() -> dict:
    from ..spaces import HeisenbergBox

    box = HeisenbergBox(hi=(100.0, 100.0, 100.0))
    x = np.array([[30.0, 60.0, 0.0]])
    return {"D n on the face x3 = 0 at (30, 60, 0)": box.conormal(x, np.array([0.0, 0.0, 1.0])).tolist()}


@erratum("E-domain-wording", location="l.899, l.1088", title="'Over the sphere' and 'coverage of R^3' in the Brockett examples",
         claim="'the distribution of the swarm over the sphere is close to the target' (Brockett); 'Stochastic coverage "
               "of R^3' (Fig. brockettint).",
         finding="A textual slip (the evidence quotes the paper). Both Brockett examples live in the box [0,100]^3; "
                 "'sphere' and 'R^3' are left over from other examples.")
def domain_wording() -> dict:
    from ..spaces import get_space

    return {**quotation(_DOMAIN_TEXT),
            "domain of the Brockett examples (eq. egbini)": "[0, 100]^3",
            "fields of the Brockett examples live on": f"R^{len(get_space('heisenberg').coords)} restricted to the box"}


_DOMAIN_TEXT = """(l.899) the distribution of the swarm over the sphere is close to the target density.
(l.1088) Stochastic coverage of $\\mathbb{R}^3$ by $N= 1,000$ agents"""


@erratum("E-labels-so3", location="l.410/415, l.938, l.940, l.1120", title="Labels and typesetting slips",
         claim="Two \\label{} on one display (eq:clpPDEdsicon and eq:vecpde); 'tangent space of SO(3) at the origin'; "
               "'det B = 1 }}'; eq:genma defined in the SO(3) and the S^2 examples.",
         finding="A textual slip (the evidence quotes the paper). One display, one label; the Lie algebra is the "
                 "tangent space at the identity; a stray brace; the second eq:genma duplicates the first label (the "
                 "S^2 example reuses B_1, B_2, B_3).")
def labels() -> dict:
    import re

    labels_quoted = re.findall(r"\\label\{([^}]*)\}", _LABELS_TEXT)
    return {**quotation(_LABELS_TEXT), "labels in the quotation": labels_quoted,
            "labels used twice": sorted({x for x in labels_quoted if labels_quoted.count(x) > 1}),
            "braces in the SO(3) definition: opening, closing": (_SO3_SET.count("{"), _SO3_SET.count("}"))}


_SO3_SET = r"SO(3) = \{ \mathbf{B} \in \mathbb{R}^{3 \times 3} ; \mathbf{B}^T\mathbf{B} = \mathbf{I},~\det{\mathbf{B} = 1} \}\}"
_LABELS_TEXT = ("(l.410) \\label{eq:clpPDEdsicon} ... (l.415) \\label{eq:vecpde} [one eqnarray]; (l.938) " + _SO3_SET +
                ". The tangent space of $SO(3)$ at the origin, the Lie algebra ...; (l.940) \\label{eq:genma}; "
                "(l.1120) \\label{eq:genma}")


@erratum("E-exclusive-assumptions", location="l.254, l.386", title="'Only one of the following conditions holds'",
         claim="Assumptions asmp1 and asmp2 ask that only one of their conditions holds.",
         finding="Read as a disjunction (at least one) this is fine; read as exclusive it would exclude, e.g., a smooth "
                 "bounded Euclidean domain (both asmp1(1) and asmp1(3) hold: for the unit ball the coordinate fields "
                 "have rank {rank} and the boundary's defining function has gradient at least {grad:.3g}). On the "
                 "package's spaces at most {most} condition of an assumption holds at a time, so both readings agree "
                 "there. The checks read it as 'at least one'.",
         values={"rank": "unit ball: rank of the coordinate fields",
                 "grad": "unit ball: min |grad(|x|^2 - 1)| on the boundary (1000 points)",
                 "most": "most conditions of one assumption holding together on a package space"},
         status="fine")
def exclusive() -> dict:
    from ..spaces import get_space

    spaces = ("euclidean", "heisenberg", "sphere", "so3", "nilmanifold")
    held = {}
    for name in spaces:
        st = {h.name: h.status for h in get_space(name).hypotheses()}
        held[name] = {a: [k for k, v in st.items() if k.startswith(a + "(") and v == "holds"] for a in ("asmp1", "asmp2")}
    # a smooth bounded Euclidean domain, the unit ball: the coordinate fields span R^3 (asmp1(3), and asmp1(1):
    # a smooth bounded domain is uniform), and its boundary {|x|^2 = 1} is C^1 (the gradient 2x does not vanish)
    x = get_space("sphere").sample_uniform(np.random.default_rng(0), 1000)
    euclid = get_space("euclidean")
    rank = int(np.linalg.matrix_rank(euclid.fields(euclid.sample_uniform(np.random.default_rng(1), 50)).transpose(1, 2, 0)).min())
    return {"conditions that hold, by space and assumption": held,
            "most conditions of one assumption holding together on a package space":
                max(len(v) for d in held.values() for v in d.values()),
            "unit ball: rank of the coordinate fields": rank,
            "unit ball: min |grad(|x|^2 - 1)| on the boundary (1000 points)": float(np.linalg.norm(2 * x, axis=1).min()),
            "reading of the checks": "at least one condition"}


@erratum("E-brockett-target-jumps", location="l.207, l.893", title="The Brockett target jumps at the ball surfaces",
         claim="The feedback laws of Section III take f in W^{1,inf} (the drift law u_i = X_i f / f needs X_i f); "
               "eg:egbini uses y^d = c [sum 1_B + 0.001].",
         values={"ratio": "jump ratio inside/outside"},
         finding="y^d is piecewise constant with a jump of ratio {ratio:g} at every ball surface, so it is not in "
                 "W^{{1,inf}}: "
                 "X_i y^d is a surface measure and the drift law's u_i = X_i f / f is undefined on the surfaces (its "
                 "difference quotients grow like 1/h). The diffusion law b = a, which the example uses, needs only "
                 "a = 1/f, b in L^inf, and the particle scheme crosses the jumps exactly.")
def brockett_target_jumps() -> dict:
    from ..spaces import HeisenbergBox
    from ..targets import brockett_balls

    yd = brockett_balls(floor=0.001)
    box = HeisenbergBox(hi=(100.0, 100.0, 100.0))
    x = np.array([25.0, 25.0, 25.0 + 12.5])  # top of the ball at (25, 25, 25); X1 = (1, 0, -25) crosses it
    X1 = box.fields(x[None, :])[0, 0]  # X1 at that point
    quotients = {}
    for h in (1e-1, 1e-2, 1e-3):
        quotients[h] = float(abs(yd(x[None, :] + h * X1) - yd(x[None, :] - h * X1))[0] / (2 * h) / yd.c)
    inside = float(yd(np.array([[25.0, 25.0, 25.0]]))[0])
    outside = float(yd(np.array([[50.0, 50.0, 50.0]]))[0])
    return {"jump ratio inside/outside": inside / outside,
            "|X1 y^d| / c by central differences across the surface, h -> value": quotients}


@erratum("E-asmp1-coverage", location="l.252, l.893; l.386", title="Which condition of asmp1 covers eg:egbini",
         claim="The Brockett example in [0,100]^3 illustrates thm:stablin, proved under asmp1.",
         finding="asmp1(2) (compact manifold without boundary) fails: the box has a boundary; asmp1(3) (C^1 boundary "
                 "and span{X_1, X_2} = TM) fails: the fields span a plane, rank 2 < 3; asmp1(1) (an eps-delta domain "
                 "for the Carnot-Caratheodory metric) is not shown in the paper, and the x3-faces of the box have "
                 "characteristic points (x1 = x2 = 0, where X_1, X_2 are tangent to the face). The example is outside "
                 "the proven setting unless (1) is established. S^2 and SO(3) satisfy asmp1(2) and asmp2(2).")
def asmp1_coverage() -> dict:
    from ..spaces import get_space

    out = {}
    for name in ("heisenberg", "sphere", "so3"):
        out[name] = {h.name: h.status for h in get_space(name).hypotheses()}
    box = get_space("heisenberg")
    pts = box.sample_uniform(np.random.default_rng(0), 500)
    out["rank of {X1, X2} on the box (max over 500 points)"] = int(np.linalg.matrix_rank(
        box.fields(pts).transpose(1, 2, 0)).max())
    return out


@erratum("E-skew-adjoint", location="l.207, l.882, l.962, l.1142", title="Skew-adjointness of the fields (examined)",
         claim="The control fields are skew-adjoint for the measure of each example (div X_i = 0).",
         finding="Fine: div X_i = 0 for Lebesgue measure (Brockett, X1 = d1 - x2 d3, X2 = d2 + x1 d3), for the area of "
                 "S^2 (X~_i = B_i x, B_i skew) and for Haar measure on SO(3) (A -> B_i A: ambient divergence 3 tr B_i "
                 "= 0, and the flows are translations, which preserve Haar measure).", status="fine")
def skew_adjoint() -> dict:
    from ..spaces import get_space

    so3 = get_space("so3")
    amb = []
    for X in so3.symbolic_fields():
        amb.append(str(sp.simplify(sum(sp.diff(X[k], so3.coords[k]) for k in range(9)))))
    return {"Brockett (Lebesgue)": [str(d) for d in get_space("heisenberg").divergences()],
            "S^2 (area)": [str(d) for d in get_space("sphere").divergences()],
            "SO(3) (ambient divergence of A -> B_i A)": amb}
