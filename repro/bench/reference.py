"""Independent references for the Brockett box by conforming finite elements (scikit-fem).

Nothing here uses this package's lattice: the meshes, elements, quadrature and solvers are
scikit-fem's and scipy's, and the only package objects read are the problem's definition (the
space's control fields ``fields(x)`` and its box).  Three problems, each over a refinement
ladder of at least four levels:

* **Neumann eigenvalues** lambda_1 .. lambda_6 (above the eigenvalue 0) of A_a^b, eq.
  (Clpgenform1hol), on the Brockett box [0, 1]^2 x [0, 1/4]: the Ritz values of the form
  omega_a^b(u, v) = int b X_i(a u) X_i(a v) against <u, v>_a, computed in w = a u as the pencil
  (int b X_i w X_i psi, int w psi / a) over H^1 (nothing imposed on the boundary: the natural,
  zero-flux condition).  Pairs: a = b = 1, and the diffusion law b = a = 1/f of the smooth target
  f = (1 + cos(pi x1) cos(pi x2) / 2) / |box|.  Conforming Ritz values are upper bounds of the
  min-max values of the form (on H^1); their limit is estimated by Richardson extrapolation
  (:func:`extrapolate`), which gives no rigorous lower bound: the stated uncertainty is the spread
  of the extrapolations, see :func:`extrapolate`; independent families (Q2 graded, Q2 uniform, P2
  tetrahedra) must agree within it.
* The **Euclidean box** of the same size (the Laplacian): the sanity case against pi^2.
* The **peer problem** of :mod:`repro.bench.workprecision` (u_t = X1^2 u + X2^2 u on [-1, 1]^3,
  zero flux, u0 the normalized indicator of |x|_inf <= 1/4, to t = 1/2): <x3^2> and the 8^3 bin
  masses, with Q2 elements in space (the indicator's jumps on element faces, so its L^2
  projection is exact) and Crank-Nicolson in time after four backward-Euler half steps
  (Rannacher's start), the time error removed by Richardson extrapolation in dt.

Elements: ``hex2`` (triquadratic Q2), ``hex1`` (trilinear Q1), ``tet2`` (P2 on the six-tetrahedra
split of each hexahedron).  Meshes are tensor products, graded toward every face
(:func:`graded`, exponent gamma = 2 by default); the eigenfunctions are singular along the box
edges where an X_1- or X_2-segment through the box shrinks to zero length (x1 = 0, x3 = 0 and
its images), and grading toward the faces refines toward every edge.

Eigenvalues come from ARPACK in shift-invert mode with the shifted matrix factored once by
SuperLU in its symmetric mode (:func:`repro.grid.spectrum.symmetric_lu`: minimum degree on
K + K^T), the factorization that keeps 3-d Q2 fill within this machine's memory up to N = 32.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any, Callable, Sequence

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..grid.spectrum import symmetric_lu

ELEMENTS = ("hex2", "hex1", "tet2")
PAIRS = ("uniform", "cosine")
#: the shift of the shift-invert solve (below the eigenvalue 0 of the Neumann pencil)
SIGMA = -0.1


@dataclass(frozen=True)
class Level:
    """One mesh: N cells along x1 and x2 (N // ratio along x3), its element and grading."""

    n: int
    element: str = "hex2"
    grading: float = 2.0
    #: cells along x1 over cells along x3
    ratio: int = 2

    def __post_init__(self) -> None:
        if self.element not in ELEMENTS:
            raise ValueError(f"unknown element {self.element!r}; choose from {', '.join(ELEMENTS)}")
        if self.n < 1 or self.n % self.ratio:
            raise ValueError(f"N must be a positive multiple of {self.ratio}; got {self.n}")
        if not self.grading >= 1.0:
            raise ValueError(f"the grading exponent must be >= 1; got {self.grading}")


def graded(n: int, lo: float, hi: float, gamma: float) -> np.ndarray:
    """n + 1 nodes on [lo, hi], graded toward both ends: s -> s^gamma / 2^(1 - gamma) on each half
    (gamma = 1: uniform)."""
    s = np.linspace(0.0, 1.0, n + 1)
    g = np.where(s <= 0.5, 0.5 * (2.0 * s) ** gamma, 1.0 - 0.5 * (2.0 * (1.0 - s)) ** gamma)
    return lo + (hi - lo) * g


def basis(lo: Sequence[float], hi: Sequence[float], level: Level, intorder: int = 6):
    """The scikit-fem basis of ``level`` on the box [lo, hi] (tensor mesh, N x N x N/ratio cells)."""
    from skfem import Basis, ElementHex1, ElementHex2, ElementTetP2, MeshHex, MeshTet

    nz = level.n // level.ratio
    axes = [graded(level.n, lo[0], hi[0], level.grading), graded(level.n, lo[1], hi[1], level.grading),
            graded(nz, lo[2], hi[2], level.grading)]
    if level.element == "tet2":
        return Basis(MeshTet.init_tensor(*axes), ElementTetP2(), intorder=intorder)
    mesh = MeshHex.init_tensor(*axes)
    return Basis(mesh, ElementHex2() if level.element == "hex2" else ElementHex1(), intorder=intorder)


def _at(fn: Callable[[np.ndarray], np.ndarray], x: np.ndarray) -> np.ndarray:
    """A function of (n, 3) points evaluated at scikit-fem's (3, elements, points) quadrature points."""
    pts = np.moveaxis(np.asarray(x), 0, -1).reshape(-1, 3)
    return np.asarray(fn(pts), dtype=np.float64).reshape(x.shape[1:])


def tensor(space, x: np.ndarray, b: Callable | None = None) -> np.ndarray:
    """D = b sum_i X_i X_i^T at scikit-fem's quadrature points (3, 3, elements, points): the form
    int b X_i u X_i v is int grad u . D grad v."""
    F = _fields_at(space, x)  # (m, 3, elements, points)
    D = np.einsum("iaep,ibep->abep", F, F)
    return D if b is None else D * _at(b, x)[None, None]


def stiffness_form():
    """The form (u, v) -> int grad u . D grad v, with D passed to ``asm`` as the field ``D``."""
    from skfem import BilinearForm
    from skfem.helpers import dot, mul

    @BilinearForm
    def stiffness(u, v, w):
        return dot(mul(w.D, u.grad), v.grad)

    return stiffness


def pencil(space, level: Level, a: Callable | None = None, b: Callable | None = None):
    """(K, M, basis): K = int b X_i w X_i psi, M = int w psi / a, for the space's fields on its box
    (a, b functions of (n, 3) points; None is the constant 1)."""
    from skfem import BilinearForm, asm

    bas = basis(space.lo, space.hi, level)
    x = np.asarray(bas.global_coordinates())

    @BilinearForm
    def mass(u, v, w):
        return u * v * w.inv_a

    inv_a = np.ones(x.shape[1:]) if a is None else 1.0 / _at(a, x)
    return (asm(stiffness_form(), bas, D=tensor(space, x, b)).tocsc(), asm(mass, bas, inv_a=inv_a).tocsc(), bas)


def _fields_at(space, x: np.ndarray) -> np.ndarray:
    """The space's fields at quadrature points: (m, 3, elements, points)."""
    pts = np.moveaxis(np.asarray(x), 0, -1).reshape(-1, 3)
    F = space.fields(pts)  # (m, n, 3)
    return np.moveaxis(F, 2, 1).reshape(F.shape[0], 3, *x.shape[1:])


@dataclass
class EigenLevel:
    """The Ritz values of one level (the eigenvalue 0 left out), with its size and cost."""

    problem: str
    element: str
    grading: float
    n: int
    dofs: int
    eigenvalues: list[float]
    zero: float
    fill: int
    seconds: float

    def row(self) -> dict[str, Any]:
        out = {k: v for k, v in asdict(self).items() if k != "eigenvalues"}
        out.update({f"lambda_{i + 1}": v for i, v in enumerate(self.eigenvalues)})
        return out


def neumann_eigenvalues(space, level: Level, a: Callable | None = None, b: Callable | None = None, k: int = 6,
                        problem: str = "") -> EigenLevel:
    """The k smallest nonzero Ritz values of A_a^b on ``level`` (shift-invert ARPACK, tol 1e-12)."""
    t0 = time.perf_counter()
    K, M, _ = pencil(space, level, a, b)
    lu = symmetric_lu(K - SIGMA * M)
    n = K.shape[0]
    op = spla.LinearOperator((n, n), matvec=lu.solve, dtype=np.float64)
    v0 = 1.0 + 0.1 * np.cos(np.arange(n))  # fixed start: the same values on every run
    vals = np.sort(spla.eigsh(K, k=k + 1, M=M, sigma=SIGMA, OPinv=op, which="LM", v0=v0, tol=1e-12,
                              return_eigenvectors=False))
    return EigenLevel(problem, level.element, level.grading, level.n, n, [float(v) for v in vals[1:]],
                      float(vals[0]), int(lu.L.nnz + lu.U.nnz), time.perf_counter() - t0)


@dataclass(frozen=True)
class Extrapolation:
    """The limit of a sequence v(N) ~ v_inf + C N^-p, its order and its uncertainty."""

    value: float
    order: float
    uncertainty: float
    finest: float
    previous: float | None

    @property
    def relative(self) -> float:
        return self.uncertainty / abs(self.value)


def _three(ns: Sequence[float], vs: Sequence[float]) -> tuple[float, float]:
    """(v_inf, p) of v = v_inf + C N^-p through three points (N increasing), p by bisection."""
    n1, n2, n3 = ns
    v1, v2, v3 = vs
    q = (v1 - v2) / (v2 - v3)

    def gap(p: float) -> float:
        return (n1**-p - n2**-p) / (n2**-p - n3**-p) - q

    lo, hi = 0.05, 12.0
    if gap(lo) * gap(hi) > 0:  # not monotone, or no order in range: no extrapolation
        return math.nan, math.nan
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(lo) * gap(mid) > 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    c = (v2 - v3) / (n2**-p - n3**-p)
    return v3 - c * n3**-p, p


def extrapolate(ns: Sequence[float], vs: Sequence[float]) -> Extrapolation:
    """Richardson extrapolation of the last three levels, with the order fitted from them.

    The uncertainty is the larger of (i) the distance to the extrapolation of the three levels
    before (the model's stability under one refinement) and (ii) a quarter of the distance from the
    finest level to the limit (the safety margin of the grid convergence index, F_s = 1.25).  It is
    an estimate: conforming Ritz values bound the limit from above rigorously, nothing here bounds
    it from below."""
    if len(ns) < 4:
        raise ValueError(f"an extrapolation with an uncertainty needs at least 4 levels; got {len(ns)}")
    ns, vs = [float(n) for n in ns], [float(v) for v in vs]
    v, p = _three(ns[-3:], vs[-3:])
    v_prev, _ = _three(ns[-4:-1], vs[-4:-1])
    if not math.isfinite(v):  # the last three levels are not monotone: converged to their noise
        return Extrapolation(vs[-1], math.nan, 2.0 * max(abs(vs[-1] - vs[-2]), abs(vs[-2] - vs[-3])), vs[-1], None)
    spread = abs(v - v_prev) if math.isfinite(v_prev) else 2.0 * abs(vs[-1] - v)
    u = max(spread, 0.25 * abs(vs[-1] - v))
    return Extrapolation(v, p, u, vs[-1], None if not math.isfinite(v_prev) else v_prev)


# ------------------------------------------------------------------------------ the problems --

def cosine_target(space) -> Callable[[np.ndarray], np.ndarray]:
    """f = (1 + cos(pi x1) cos(pi x2) / 2) / |box| on the unit-square box (integral 1 exactly)."""
    vol = float(np.prod(np.subtract(space.hi, space.lo)))

    def f(x: np.ndarray) -> np.ndarray:
        return (1.0 + 0.5 * np.cos(np.pi * x[:, 0]) * np.cos(np.pi * x[:, 1])) / vol

    return f


def pair_functions(space, pair: str) -> tuple[Callable | None, Callable | None]:
    """(a, b) of a pair: ``uniform`` a = b = 1; ``cosine`` the diffusion law b = a = 1/f."""
    if pair == "uniform":
        return None, None
    if pair == "cosine":
        f = cosine_target(space)
        return (lambda x: 1.0 / f(x)), (lambda x: 1.0 / f(x))
    raise ValueError(f"unknown pair {pair!r}; choose from {', '.join(PAIRS)}")


#: the ladders (N along x1, x2; N/2 along x3) of each eigenvalue problem
LADDERS: dict[str, tuple[int, ...]] = {"full": (8, 12, 16, 24, 32), "quick": (4, 6, 8, 12)}


def eigen_table(quick: bool = False, progress: Callable[[str], None] | None = None) -> list[EigenLevel]:
    """Every eigenvalue level: the Brockett box for both pairs (Q2 graded), with Q1 graded, P2
    graded and Q2 uniform as independent families for a = b = 1, and the Euclidean box (Q2
    uniform)."""
    from ..spaces import EuclideanBox, get_space

    box = get_space("heisenberg")
    euclid = EuclideanBox(lo=tuple(box.lo), hi=tuple(box.hi))
    ladder = LADDERS["quick" if quick else "full"]
    small = ladder[:-1] if not quick else ladder
    plan: list[tuple[str, Any, Level, str]] = []
    for n in ladder:
        plan.append(("heisenberg-uniform", box, Level(n, "hex2", 2.0), "uniform"))
        plan.append(("heisenberg-cosine", box, Level(n, "hex2", 2.0), "cosine"))
        plan.append(("heisenberg-uniform", box, Level(n, "hex1", 2.0), "uniform"))
    for n in small:
        plan.append(("heisenberg-uniform", box, Level(n, "tet2", 2.0), "uniform"))
        plan.append(("heisenberg-uniform", box, Level(n, "hex2", 1.0), "uniform"))
        plan.append(("euclidean", euclid, Level(n, "hex2", 1.0), "uniform"))
    out = []
    for problem, space, level, pair in plan:
        a, b = pair_functions(space, pair)
        out.append(neumann_eigenvalues(space, level, a, b, problem=problem))
        if progress:
            e = out[-1]
            progress(f"{problem} {level.element} gamma={level.grading:g} N={level.n}: lambda_1 = "
                     f"{e.eigenvalues[0]:.6f} ({e.dofs} dofs, {e.seconds:.1f} s)")
    return out


# -------------------------------------------------------------------------- the peer problem --

@dataclass
class PeerLevel:
    """<x3^2>(1/2) and the 8^3 bin masses of one (mesh, time step) run of the peer problem."""

    n: int
    steps: int
    dofs: int
    x3: float
    mass_drift: float
    bins: list[float]
    seconds: float

    def row(self) -> dict[str, Any]:
        return {k: v for k, v in asdict(self).items() if k != "bins"}


def _element_integrals(bas, u: np.ndarray, weight: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    """int_E weight * u_h over every element E (quadrature exact for the Q2 polynomials here)."""
    vals = np.asarray(bas.interpolate(u))  # (elements, points)
    if weight is not None:
        vals = vals * _at(weight, np.asarray(bas.global_coordinates()))
    return np.sum(vals * bas.dx, axis=1)


def peer_run(n: int, steps: int, cg_above: int = 160_000) -> PeerLevel:
    """The peer problem on n^3 Q2 cells with ``steps`` Crank-Nicolson steps to t = 1/2, the first
    two replaced by four backward-Euler half steps (Rannacher's start: the indicator's
    jumps would otherwise leave undamped oscillations).  The shifted mass matrix M + dt/2 K serves
    both (a backward-Euler step of dt/2 and the Crank-Nicolson step of dt): factored once, or
    solved by conjugate gradients with an AMG preconditioner above ``cg_above`` unknowns."""
    from skfem import Basis, BilinearForm, ElementHex2, LinearForm, MeshHex, asm

    from ..spaces import HeisenbergBox
    from . import workprecision as wp

    if n % wp.BINS:
        raise ValueError(f"the peer mesh must tile the {wp.BINS}^3 bins: n a multiple of {wp.BINS}; got {n}")
    t0 = time.perf_counter()
    space = HeisenbergBox(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0))
    axis = np.linspace(-1.0, 1.0, n + 1)
    bas = Basis(MeshHex.init_tensor(axis, axis, axis), ElementHex2(), intorder=6)

    @BilinearForm
    def mass(u, v, w):
        return u * v

    @LinearForm
    def load(v, w):
        return _at(wp.indicator, w.x) * v

    K = asm(stiffness_form(), bas, D=tensor(space, np.asarray(bas.global_coordinates()))).tocsr()
    M = asm(mass, bas).tocsr()
    # L^2 projection of the indicator (its jumps lie on element faces: the quadrature is exact),
    # normalized to mass 1
    rhs = asm(load, bas)
    u, info = spla.cg(M, rhs, rtol=1e-14, atol=0.0, maxiter=5000, M=sps.diags(1.0 / M.diagonal()))
    if info:
        raise RuntimeError(f"CG did not converge in the L^2 projection of the indicator (info {info})")
    u /= float(np.sum(_element_integrals(bas, u)))
    m0 = float(np.sum(_element_integrals(bas, u)))
    dt = wp.T_END / steps
    A = (M + 0.5 * dt * K).tocsc()
    if A.shape[0] <= cg_above:
        solve = symmetric_lu(A).solve
    else:
        import pyamg

        np.random.seed(0)
        ml = pyamg.smoothed_aggregation_solver(A.tocsr())

        def solve(rhs: np.ndarray) -> np.ndarray:
            x, info = spla.cg(A, rhs, rtol=1e-13, atol=0.0, maxiter=2000, M=ml.aspreconditioner())
            if info:
                raise RuntimeError(f"CG did not converge in the peer reference step (info {info})")
            return x

    for _ in range(4):  # Rannacher: four backward-Euler steps of dt/2 for the first two steps
        u = solve(M @ u)
    B = (M - 0.5 * dt * K).tocsr()
    for _ in range(steps - 2):
        u = solve(B @ u)
    m1 = float(np.sum(_element_integrals(bas, u)))
    x3 = float(np.sum(_element_integrals(bas, u, lambda x: x[:, 2] ** 2))) / m1
    # bin masses: elements tile the bins; each element goes to the bin holding its centre
    centres = bas.mesh.p[:, bas.mesh.t].mean(axis=1).T
    bins = wp.bin_masses(centres, _element_integrals(bas, u))
    return PeerLevel(n, steps, int(K.shape[0]), x3, abs(m1 - m0) / m0, [float(v) for v in bins],
                     time.perf_counter() - t0)


#: the peer ladders: meshes n^3 (each run at two step counts, for Richardson in dt)
PEER_LADDERS: dict[str, tuple[int, ...]] = {"full": (8, 16, 24, 32), "quick": (8, 16)}
#: Crank-Nicolson steps to t = 1/2: the coarse and the fine run of each mesh
PEER_STEPS: dict[str, tuple[int, int]] = {"full": (50, 100), "quick": (10, 20)}


def peer_table(quick: bool = False, progress: Callable[[str], None] | None = None) -> list[PeerLevel]:
    """Every peer run: each mesh of the ladder at the two step counts."""
    mode = "quick" if quick else "full"
    out = []
    for n in PEER_LADDERS[mode]:
        for steps in PEER_STEPS[mode]:
            out.append(peer_run(n, steps))
            if progress:
                r = out[-1]
                progress(f"peer n={n} steps={steps}: <x3^2> = {r.x3:.8f} ({r.dofs} dofs, {r.seconds:.1f} s)")
    return out


def time_extrapolated(levels: Sequence[PeerLevel]) -> list[dict[str, Any]]:
    """Per mesh, <x3^2> and the bins with the Crank-Nicolson error removed: v = v_fine + (v_fine -
    v_coarse) / (r^2 - 1), r the ratio of the step counts (second order, checked by ``order_dt``
    where a mesh has three step counts); ``dt_correction`` is the size of that correction."""
    out = []
    for n in sorted({lv.n for lv in levels}):
        runs = sorted((lv for lv in levels if lv.n == n), key=lambda lv: lv.steps)
        coarse, fine = runs[-2], runs[-1]
        r2 = (fine.steps / coarse.steps) ** 2 - 1.0
        x3 = fine.x3 + (fine.x3 - coarse.x3) / r2
        bins = np.asarray(fine.bins) + (np.asarray(fine.bins) - np.asarray(coarse.bins)) / r2
        out.append({"n": n, "x3": x3, "bins": bins, "dt_correction": abs(x3 - fine.x3),
                    "mass_drift": max(lv.mass_drift for lv in runs)})
    return out


def summary(eigen: Sequence[EigenLevel], peer: Sequence[PeerLevel]) -> dict[str, Any]:
    """The references: each eigenvalue family's extrapolated lambda_k with its order and
    uncertainty, the Euclidean sanity case against its exact values, and the peer problem's
    <x3^2>(1/2) and bins (the finest mesh's, time-extrapolated) with the spatial extrapolation."""
    from ..spaces import EuclideanBox, get_space

    fams: dict[str, Any] = {}
    for key in sorted({(e.problem, e.element, e.grading) for e in eigen}):
        rows = sorted((e for e in eigen if (e.problem, e.element, e.grading) == key), key=lambda e: e.n)
        name = f"{key[0]}/{key[1]}/gamma={key[2]:g}"
        fam: dict[str, Any] = {"levels": [e.n for e in rows], "dofs": [e.dofs for e in rows]}
        for k in range(len(rows[0].eigenvalues)):
            vals = [e.eigenvalues[k] for e in rows]
            fam[f"lambda_{k + 1}"] = {"values": vals, **_extrapolation_json(extrapolate([e.n for e in rows], vals)
                                                                          if len(rows) >= 4 else None)}
        if key[0] == "euclidean":
            box = get_space("heisenberg")
            exact = EuclideanBox(lo=tuple(box.lo), hi=tuple(box.hi)).exact_spectrum(len(rows[0].eigenvalues) + 1)[1:]
            fam["exact"] = [float(v) for v in exact]
            fam["finest_relative_error"] = [float(abs(v - x) / x) for v, x in zip(rows[-1].eigenvalues, exact)]
        fams[name] = fam
    out: dict[str, Any] = {"eigenvalues": fams, "lambda_1": consensus(fams)}
    if peer:
        per_mesh = time_extrapolated(peer)
        ns = [m["n"] for m in per_mesh]
        x3 = extrapolate(ns, [m["x3"] for m in per_mesh]) if len(ns) >= 4 else None
        finest = per_mesh[-1]
        bins_change = float(np.abs(finest["bins"] - per_mesh[-2]["bins"]).sum()) if len(per_mesh) > 1 else None
        ex = _extrapolation_json(x3)
        if ex["uncertainty"] is not None:
            # the time error left after Richardson in dt is not measured: a quarter of the correction
            # made on the finest mesh is added (the safety margin of the spatial extrapolation)
            ex["space_uncertainty"] = ex["uncertainty"]
            ex["time_uncertainty"] = 0.25 * finest["dt_correction"]
            ex["uncertainty"] = ex["space_uncertainty"] + ex["time_uncertainty"]
            ex["relative_uncertainty"] = ex["uncertainty"] / abs(ex["limit"])
        out["peer"] = {"meshes": ns, "x3_per_mesh": [m["x3"] for m in per_mesh],
                       "dt_correction": [m["dt_correction"] for m in per_mesh],
                       "mass_drift": max(m["mass_drift"] for m in per_mesh),
                       "x3": x3.value if x3 else finest["x3"],
                       "x3_extrapolation": ex,
                       "bins": [float(v) for v in finest["bins"]],
                       "bins_l1_change_last_refinement": bins_change}
    return out


#: the main family of each pair (Q2 on graded meshes, the finest ladder)
MAIN = {"uniform": "heisenberg-uniform/hex2/gamma=2", "cosine": "heisenberg-cosine/hex2/gamma=2"}
#: a family joins the cross-family spread when its fitted order is within this factor of the main one's
ORDER_MATCH = 0.7


def consensus(fams: dict[str, Any]) -> dict[str, Any]:
    """lambda_1 of each pair: the main family's limit, with an uncertainty that also covers every
    independent family of the same pair that has reached the same convergence regime (fitted order
    at least ORDER_MATCH times the main one's: a family still converging at a lower order, such as
    Q1 here, is pre-asymptotic and reported, not used).  The Ritz value of the finest mesh of any
    family is a rigorous upper bound."""
    out = {}
    for pair, main in MAIN.items():
        if main not in fams or fams[main]["lambda_1"]["limit"] is None:
            continue
        m = fams[main]["lambda_1"]
        others = {name: f["lambda_1"] for name, f in fams.items()
                  if name.startswith(f"heisenberg-{pair}/") and name != main and f["lambda_1"]["limit"] is not None}
        used = {n: e for n, e in others.items() if e["order"] is not None and m["order"] is not None
                and e["order"] >= ORDER_MATCH * m["order"]}
        spread = max((abs(e["limit"] - m["limit"]) for e in used.values()), default=0.0)
        u = max(m["uncertainty"], spread)
        upper = min(min(f["lambda_1"]["values"]) for name, f in fams.items() if name.startswith(f"heisenberg-{pair}/"))
        out[pair] = {"limit": m["limit"], "uncertainty": u, "relative_uncertainty": u / m["limit"],
                     "own_uncertainty": m["uncertainty"], "cross_family_spread": spread,
                     "families_used": {n: {"limit": e["limit"], "order": e["order"]} for n, e in used.items()},
                     "families_not_used": {n: {"limit": e["limit"], "order": e["order"]}
                                           for n, e in others.items() if n not in used},
                     "upper_bound": upper}
    return out


def _extrapolation_json(e: Extrapolation | None) -> dict[str, Any]:
    if e is None:
        return {"limit": None, "order": None, "uncertainty": None, "relative_uncertainty": None}
    return {"limit": e.value, "order": None if math.isnan(e.order) else e.order, "uncertainty": e.uncertainty,
            "relative_uncertainty": e.relative, "finest": e.finest, "previous_limit": e.previous}


# ------------------------------------------------------------------------------ the outputs --

#: the files ``repro reference`` writes into the data folder (each with its provenance sidecar)
FILES = {"eigen": "reference_eigenvalues.csv", "peer": "reference_peer.csv", "summary": "reference_summary.json"}


def peer_reference_json(summ: dict[str, Any], summary_sha256: str) -> dict[str, Any]:
    """The record the peer benchmark reads (``peers_reference.json``): the FEM's <x3^2> and bins."""
    peer = summ["peer"]
    ex = peer["x3_extrapolation"]
    return {"method": "fem", "x3": peer["x3"], "x3_uncertainty": ex["uncertainty"],
            "x3_relative_uncertainty": ex["relative_uncertainty"], "order_x3": ex["order"], "order_bins": None,
            "bins": peer["bins"], "bins_l1_change_last_refinement": peer["bins_l1_change_last_refinement"],
            "meshes": peer["meshes"], "made_by": "repro reference (repro.bench.reference)",
            "summary_file": FILES["summary"], "summary_sha256": summary_sha256}


def write_reference(data_dir, quick: bool = False, progress: Callable[[str], None] | None = None,
                    peers_file=None) -> dict[str, Any]:
    """Compute every reference and write the tables and the summary into ``data_dir``, each with
    its sidecar (the summary names the two tables as its inputs); with ``peers_file``, also the
    record the peer benchmark reads.  Returns the summary."""
    from pathlib import Path

    import pandas as pd

    from .. import provenance

    data_dir = Path(data_dir)
    data_dir.mkdir(parents=True, exist_ok=True)
    mode = "quick" if quick else "full"
    config = {"mode": mode, "ladders": LADDERS[mode], "peer_ladders": PEER_LADDERS[mode],
              "peer_steps": PEER_STEPS[mode], "sigma": SIGMA}
    eigen = eigen_table(quick, progress)
    peer = peer_table(quick, progress)
    rec = provenance.collect(config=config, mode=mode)
    provenance.write_csv(data_dir / FILES["eigen"], pd.DataFrame([e.row() for e in eigen]), float_format=None,
                         record=rec)
    provenance.write_csv(data_dir / FILES["peer"],
                         pd.DataFrame([{**p.row(), **{f"bin_{i}": b for i, b in enumerate(p.bins)}} for p in peer]),
                         float_format=None, record=rec)
    return write_summary(data_dir, peers_file)


def read_tables(data_dir) -> tuple[list[EigenLevel], list[PeerLevel]]:
    """The levels of the two tables in ``data_dir``, each verified against its sidecar."""
    from pathlib import Path

    from .. import provenance

    data_dir = Path(data_dir)
    et = provenance.read_csv(data_dir / FILES["eigen"])
    pt = provenance.read_csv(data_dir / FILES["peer"])
    lam = sorted((c for c in et.columns if c.startswith("lambda_")), key=lambda c: int(c.split("_")[1]))
    eigen = [EigenLevel(r["problem"], r["element"], float(r["grading"]), int(r["n"]), int(r["dofs"]),
                        [float(r[c]) for c in lam], float(r["zero"]), int(r["fill"]), float(r["seconds"]))
             for _, r in et.iterrows()]
    bins = sorted((c for c in pt.columns if c.startswith("bin_")), key=lambda c: int(c.split("_")[1]))
    peer = [PeerLevel(int(r["n"]), int(r["steps"]), int(r["dofs"]), float(r["x3"]), float(r["mass_drift"]),
                      [float(r[c]) for c in bins], float(r["seconds"])) for _, r in pt.iterrows()]
    return eigen, peer


def write_summary(data_dir, peers_file=None) -> dict[str, Any]:
    """The summary of the two verified tables in ``data_dir`` (its sidecar names them as inputs), and
    with ``peers_file`` the record the peer benchmark reads; ``repro reference --from-tables``
    reruns only this step."""
    import json
    from pathlib import Path

    from .. import provenance

    data_dir = Path(data_dir)
    eigen, peer = read_tables(data_dir)
    paths = {k: data_dir / FILES[k] for k in ("eigen", "peer")}
    rec = provenance.collect(config={"summary of": [FILES["eigen"], FILES["peer"]]},
                             mode=provenance.read(paths["eigen"]).get("mode"))
    summ = summary(eigen, peer)
    text = json.dumps(summ, indent=1, sort_keys=True) + "\n"
    spath = data_dir / FILES["summary"]
    provenance.write_file(spath, lambda p: p.write_text(text), rec,
                          provenance.inputs_of([paths["eigen"], paths["peer"]], data_dir))
    if peers_file is not None:
        from ..io import write_text_atomic

        sha = provenance.facts(spath)["sha256"]
        write_text_atomic(Path(peers_file), json.dumps(peer_reference_json(summ, sha), indent=1) + "\n")
    return summ
