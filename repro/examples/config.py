"""The four examples of Section V as typed configurations, and the parameter table.

Every parameter the paper states is taken as stated; every parameter it leaves out is chosen,
with the reason, in :data:`PARAMETERS` (one row per parameter).  ``quick`` configurations keep
the paper's models and shrink only N, the number of seeds and (where said) the horizon.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

from ..errors import require_choice

NAMES = ("brockett", "so3", "brockett-interacting", "sphere-interacting")
#: the kernel groups of ``repro.precompile`` the runners of the examples call (Dask workers compile them first)
KERNELS = ("box-sde", "manifold-sde", "hybrid")
SNAPSHOTS = (0.0, 10.0, 100.0)


@dataclass(frozen=True)
class ExampleConfig:
    """One example: space, agents, law, time grid, and (for interacting agents) the switching."""

    name: str
    title: str
    figures: tuple[str, ...]
    n_agents: int
    horizon: float = 100.0
    snapshots: tuple[float, ...] = SNAPSHOTS
    #: times at which the L1 curve and the moving count are recorded
    curve_every: float = 1.0
    dt: float = 0.05
    D: float = 1.0
    seeds: int = 10
    initial: str = "uniform"
    #: interacting examples: reaction gain k, cap beta, kernel width eps, density units
    k: float | None = None
    beta: float = float("inf")
    eps: float | None = None
    density_units: str = "probability"  # or "agents": rho~ and y^d multiplied by N in the rates
    density_from: str = "stopped"
    self_count: bool = False
    scheme: str = "exact"
    #: L1 estimator: cells per side on the boxes, equal-area cells on S^2
    l1_cells: int = 10
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def interacting(self) -> bool:
        return self.k is not None

    def with_(self, **changes) -> "ExampleConfig":
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["beta"] = str(self.beta) if self.beta == float("inf") else self.beta
        return d


FULL: dict[str, ExampleConfig] = {
    "brockett": ExampleConfig(
        "brockett", "Brockett integrator without interaction (Example V.1)", ("BI1", "L1nonin"),
        n_agents=10_000, dt=0.05, D=1.0),
    "so3": ExampleConfig(
        "so3", "Nonholonomic system on SO(3) (Example V.2)", ("SO31", "SO32"),
        n_agents=5_000, dt=0.01, D=0.25, extra={"target_floor": 0.02}),
    "brockett-interacting": ExampleConfig(
        "brockett-interacting", "Brockett integrator with interaction (Example V.3)", ("brockettint", "L1inin"),
        n_agents=1_000, dt=0.025, D=20.0, k=500.0, eps=5.0, density_units="agents"),
    "sphere-interacting": ExampleConfig(
        "sphere-interacting", "Underactuated system on S^2 with interaction (Example V.4)", ("S2",),
        n_agents=1_000, dt=0.01, D=0.3, k=0.1, eps=0.1, scheme="heun", l1_cells=12),
}

#: Example V.3 read literally: densities as probability densities in the rates
AS_STATED = {"brockett-interacting": {"density_units": "probability", "D": 3.0, "dt": 0.05}}


def config(name: str, quick: bool = False) -> ExampleConfig:
    """The configuration of example ``name``.

    Quick mode keeps every model parameter; without interaction it divides N by 5, with
    interaction it keeps N (the rates depend on N when densities count agents) and uses 3 seeds.
    """
    require_choice("example", name, FULL)
    c = FULL[name]
    if quick:
        c = c.with_(seeds=3) if c.interacting else c.with_(n_agents=c.n_agents // 5, seeds=1)
    return c


@dataclass(frozen=True)
class Parameter:
    example: str
    parameter: str
    paper: str
    ours: str
    why: str


NOT_GIVEN = "not given"

PARAMETERS: tuple[Parameter, ...] = (
    Parameter("all", "SDE scheme", "Wong-Zakai approximation; step and smoothing scale not given",
              "exact flows with v held at a Stratonovich-consistent value (Heun; exact surface crossings for the "
              "Brockett balls)", "the Wong-Zakai limit without ODE error; the Ito reading settles to f^2, not f"),
    Parameter("all", "reflection on the box", "normal n (eq. SDEhol)", "conormal, along D n, D = sum X_i X_i^T",
              "the PDE's zero-flux condition; normal reflection shears the stationary law (errata)"),
    Parameter("all", "initial positions", NOT_GIVEN, "uniform on the space (i.i.d.)", "the most neutral choice"),
    Parameter("all", "random seeds", NOT_GIVEN, "SeedSequence keyed by (example, seed); seeds 0..9",
              "results independent of thread and worker counts"),
    Parameter("all", "L1 estimator", NOT_GIVEN,
              "histogram: 10^3 cubes of side 10 on the box; 12 x 24 (S^2) / 8 x 16 (SO(3) marginals) equal-area "
              "cells; exact cell masses of y^d; normalized by N",
              "exact target masses avoid a second estimator; the sampling floor is computed for the same cells"),
    Parameter("brockett", "grid solution beside the L1 curves", NOT_GIVEN, "none (particles only)",
              "not feasible: the flow lattice's X1 edge at height x2 shifts x3 by x2 h, up to 100 h on [0, 100]^3; "
              "keeping that shift below a tenth of a ball's diameter needs h <= 0.025, i.e. 4000^2 x 160,000 nodes. "
              "At h = 2.5 (24,800 nodes) the edges leave the box and the grid relaxes in 1 s, a lattice artefact"),
    Parameter("brockett", "N_p", "10,000", "10,000 (quick: 2,000)", "as stated"),
    Parameter("brockett", "target", "c [sum 1_B(x_i, 12.5) + 0.001], c not given",
              "c = 1/(8 (4/3) pi 12.5^3 + 0.001 * 100^3) = 1.5049e-5", "normalization (exact; the balls are "
              "disjoint and inside the box)"),
    Parameter("brockett", "feedback law", "v_i = 0, u_i = D/y_d (text)", "u_i = 0, v_i = D / y^d (b = a)",
              "the stated law is a deterministic transport whose L1 distance to y^d cannot decrease; "
              "the diffusion law gives eq. (diffgena) (errata)"),
    Parameter("brockett", "D", NOT_GIVEN, "D = 1 * c: v = 1 inside the balls, 1000 in the floor region",
              "in-ball diffusion mixes a ball (radius 12.5) in about 100 s, as the figures suggest"),
    Parameter("brockett", "time step", NOT_GIVEN, "dt = 0.05 s", "exact crossing scheme: y^d dx is invariant "
              "for every dt; dt only sets the reflection cost"),
    Parameter("so3", "N_p", "5,000", "5,000 (quick: 1,000)", "as stated"),
    Parameter("so3", "convention", "f(e^{tB} x), called left-invariant", "A -> e^{tB} A (the displayed formula)",
              "the displayed formula; these fields are right-invariant, and [X1, X2] = +X3 (errata)"),
    Parameter("so3", "target floor", "none: y^d = c (A11^2 + A22^2 + A33^2)",
              "(y^d + 0.02)/(1 + 0.02)", "y^d vanishes at 8 rotations, where v = D / y^d is unbounded; the floor "
              "keeps v <= 51 D (hypotheses audit)"),
    Parameter("so3", "D and dt", NOT_GIVEN, "D = 0.25, dt = 0.01 s", "mixing by 100 s; v dt^(1/2) <= 1.8 rad "
              "at the floor"),
    Parameter("brockett-interacting", "N_p, k, eps", "1,000, 500, 5", "1,000, 500, 5", "as stated"),
    Parameter("brockett-interacting", "units of the densities in the rates", NOT_GIVEN,
              "agents per unit volume (N rho~ and N y^d); as stated, probability densities, reported too",
              "with probability densities q_1 <= k max y^d = 0.0076/s, so >= 466 of 1000 agents still move at "
              "100 s with certainty (reachability); the paper's 40 needs counts"),
    Parameter("brockett-interacting", "D (speed of moving agents)", NOT_GIVEN, "D = 20 (dt = 0.025 s)",
              "with agent-count densities, D between 10 and 30 brackets the reported count (161 and 9 moving)"),
    Parameter("brockett-interacting", "truncation beta", "r_i bounded by beta (Sec. IV); eq. reac unbounded",
              "beta = inf (never active: k |rho~ - y^d| stays finite)", "the cap of the theory is not needed in "
              "the simulation; the grid checks use a finite beta"),
    Parameter("brockett-interacting", "KDE", "sum over all agents, eq. (kern)", "stopped agents, own term "
              "excluded (K_i(y) = F_i(y_2)); the literal sum is an option (eps study)",
              "the feedback of Section IV; the literal sum with the self term explains 'eps = 0.1 does not "
              "converge'"),
    Parameter("brockett-interacting", "Y(0)", NOT_GIVEN, "all agents moving", "the natural start"),
    Parameter("sphere-interacting", "k", NOT_GIVEN, "k = 0.1 (densities for the normalized area)",
              "the k sweep: 0.03 -> 235, 0.1 -> 59, 1 (counts) -> 0 moving; 0.1 is the round value nearest 62"),
    Parameter("sphere-interacting", "target", "c if x_i^2 >= 0.75 for i in {1,2,3} (empty as written)",
              "six caps of 30 deg at +-e_i ('for some i'); c = 2.488 for the normalized area",
              "the literal reading is empty (errata)"),
    Parameter("sphere-interacting", "measure", "Haar measure", "normalized area", "S^2 is not a group; the "
              "rotation-invariant probability measure"),
    Parameter("sphere-interacting", "D and dt", NOT_GIVEN, "D = 0.3, dt = 0.01 s", "moving agents reach a cap "
              "within seconds"),
)


def parameter_table():
    import pandas as pd

    return pd.DataFrame([p.__dict__ for p in PARAMETERS])
