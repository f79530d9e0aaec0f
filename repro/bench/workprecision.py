"""Work-precision runs of the peer problem: each method at a sequence of resolutions, its error
against a converged reference and its wall time.

The problem (:mod:`repro.bench.peers`): u_t = X1^2 u + X2^2 u = div(D grad u) on [-1, 1]^3 with
X1 = d1 - x2 d3, X2 = d2 + x1 d3, zero flux, u0 the normalized indicator of |x|_inf <= 1/4, to
t = 1/2.  Every run is reduced to the same two figures:

* ``x3``: the second moment <x3^2> = int x3^2 u / int u;
* ``bins``: the mass in each cube of the 8^3 grid of side 1/4 (the indicator's support is 2^3
  of them), normalized to sum 1.  The L1 error of a run is sum |bins - bins_ref|, the L1
  distance of the two densities averaged over those cubes.  Finite-volume cells of the peers
  (n a multiple of 8) tile the cubes exactly; a lattice cell is assigned to the cube holding its
  node (cell heights h^2 in x3, so that assignment errs by O(h^2)).

The reference is the independent finite-element solution of :mod:`repro.bench.reference` (Q2
hexahedra, Crank-Nicolson, extrapolated; ``repro reference``); :func:`richardson` still gives the
lattice's own limit, reported beside it.  All arithmetic is float64.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

T_END = 0.5
#: cubes per axis of the comparison grid
BINS = 8
#: half-width of the indicator's support
HALF = 0.25


@dataclass
class Run:
    """One method at one resolution: its figures, wall time (minimum of repeats) and exactness."""

    method: str
    label: str
    cells: int
    wall: float
    mass_drift: float
    min_over_max0: float
    x3: float
    bins: np.ndarray
    config: dict[str, Any] = field(default_factory=dict)
    walls: list[float] = field(default_factory=list)

    def to_json(self, ref: "Reference | None" = None) -> dict[str, Any]:
        out = {k: v for k, v in asdict(self).items() if k != "bins"}
        if ref is not None:
            out.update(ref.errors(self))
        return out


#: repeats of a run stop once they have taken this long (s); a run is always done once
BUDGET = 60.0


def min_wall(fn: Callable[[], Any], repeat: int, budget: float = BUDGET) -> tuple[float, list[float], Any]:
    """(minimum wall time, every wall time, last result) of up to ``repeat`` calls of ``fn``,
    stopping early once they have taken ``budget`` seconds."""
    walls: list[float] = []
    out = None
    while len(walls) < max(1, repeat) and (not walls or sum(walls) < budget):
        t0 = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
    return min(walls), walls, out


def bin_masses(points: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Mass fractions in the BINS^3 cubes of [-1, 1]^3 (flattened, C order)."""
    hist, _ = np.histogramdd(points, bins=(BINS,) * 3, range=((-1.0, 1.0),) * 3, weights=mass)
    return hist.ravel() / hist.sum()


def _figures(method: str, label: str, points: np.ndarray, vol: np.ndarray, u0: np.ndarray, u: np.ndarray,
             wall: float, walls: list[float], config: dict[str, Any]) -> Run:
    m0, m1 = float(np.dot(vol, u0)), float(np.dot(vol, u))
    return Run(method, label, int(u.size), wall, abs(m1 - m0) / m0, float(u.min() / u0.max()),
               float(np.dot(vol, u * points[:, 2] ** 2) / m1), bin_masses(points, vol * u), config, walls)


def indicator(points: np.ndarray) -> np.ndarray:
    """The initial condition before normalization: 1 on |x|_inf <= 1/4, else 0."""
    return (np.max(np.abs(points), axis=1) <= HALF + 1e-12).astype(np.float64)


def lattice(h: float, repeat: int = 1) -> Run:
    """This package: the Brockett lattice (spacing h, h, h^2) and exact uniformization to T_END."""
    from ..grid.builders import heisenberg_lattice
    from ..grid.operator import assemble
    from ..grid.stepping import MAX_WORK, _products, exp_step
    from ..spaces import HeisenbergBox

    box = HeisenbergBox(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0))

    def run():
        g = heisenberg_lattice(box, h)
        op = assemble(g)
        u0 = indicator(g.points)
        u0 /= g.integrate(u0)
        # T(t) = T(t/k)^k exactly: split a step above exp_step's work bound into k equal ones
        k = int(np.ceil(_products(op.rate * T_END) * (op.matrix.nnz + g.n) / (0.9 * MAX_WORK)))
        u = u0
        for _ in range(max(1, k)):
            u = exp_step(op, u, T_END / max(1, k))
        return g, u0, u, k

    wall, walls, (g, u0, u, k) = min_wall(run, repeat)
    return _figures("repro", f"h=1/{round(1 / h)}", g.points, g.w, u0, u, wall, walls,
                    {"h": h, "steps": k, "scheme": "uniformization (exact in time, Poisson tail < 1e-16)"})


def _fipy_problem(n: int):
    import fipy as fp  # type: ignore[import-untyped]

    mesh = fp.Grid3D(nx=n, ny=n, nz=n, dx=2.0 / n, dy=2.0 / n, dz=2.0 / n) + ((-1.0,), (-1.0,), (-1.0,))
    centers = np.asarray(mesh.cellCenters).T.copy()
    vol = np.asarray(mesh.cellVolumes)
    u0 = indicator(centers)
    u0 /= np.dot(vol, u0)
    u = fp.CellVariable(mesh=mesh, value=u0.copy(), hasOld=True)
    fx, fy, _ = (np.asarray(c) for c in mesh.faceCenters)
    Dv = np.zeros((3, 3, fx.size))
    Dv[0, 0] = Dv[1, 1] = 1.0
    Dv[0, 2] = Dv[2, 0] = -fy
    Dv[1, 2] = Dv[2, 1] = fx
    Dv[2, 2] = fx**2 + fy**2
    # zero flux through the boundary, as FiPy documents it: no diffusion across exterior faces (its
    # default there, zero normal gradient, lets the tensor's cross terms carry mass out)
    D = fp.FaceVariable(mesh=mesh, rank=2, value=Dv * np.asarray(mesh.interiorFaces, dtype=np.float64))
    eq = fp.TransientTerm() == fp.DiffusionTerm(coeff=D)
    return u, eq, centers, vol, u0


def fipy(n: int, steps: int, tolerance: float = 1e-8, precon: str = "none", repeat: int = 1) -> Run:
    """FiPy: n^3 cells, ``steps`` implicit Euler steps, scipy CG (``precon``: none, jacobi or ilu),
    with BLAS on one thread (on 2 shared cores a threaded BLAS makes each CG step ~10x slower)."""
    from fipy.solvers.scipy import (  # type: ignore[import-untyped]
        ILUPreconditioner,
        JacobiPreconditioner,
        LinearPCGSolver,
    )
    from threadpoolctl import threadpool_limits

    pre = {"jacobi": JacobiPreconditioner, "ilu": ILUPreconditioner, "none": lambda: None}[precon]()
    dt = T_END / steps

    def run():
        u, eq, centers, vol, u0 = _fipy_problem(n)
        solver = LinearPCGSolver(tolerance=tolerance, iterations=10_000, precon=pre)
        # FiPy's anisotropic diffusion term divides by zero inside its own code (numpy warns "divide
        # by zero" and "invalid value"); the solution is checked to be finite below
        with np.errstate(divide="ignore", invalid="ignore"), threadpool_limits(limits=1):
            for _ in range(steps):
                u.updateOld()
                eq.solve(var=u, dt=dt, solver=solver)
        return centers, vol, u0, np.asarray(u.value).copy()

    wall, walls, (centers, vol, u0, uv) = min_wall(run, repeat)
    if not np.all(np.isfinite(uv)):
        raise FloatingPointError("the FiPy peer returned non-finite values")
    return _figures("fipy", f"n={n}, {steps} steps", centers, vol, u0, uv, wall, walls,
                    {"n": n, "dt": dt, "steps": steps, "solver": "LinearPCGSolver (scipy)", "precon": precon,
                     "tolerance": tolerance})


#: the operator in py-pde's expression language (X1^2 + X2^2 expanded; d3 x1 = d3 x2 = 0)
PYPDE_RHS = "d2_dx2(u) + d2_dy2(u) + (x**2 + y**2) * d2_dz2(u) - 2 * y * d_dx(d_dz(u)) + 2 * x * d_dy(d_dz(u))"


def pypde(n: int, tolerance: float = 1e-6, repeat: int = 1) -> Run:
    """py-pde: n^3 cells, adaptive explicit Runge-Kutta (error-controlled), numba backend.

    The wall time is that of the stepping; the numba compilation of the stepper (once per grid,
    tens of seconds) is recorded as ``compile`` and not counted, as this package's own compiled
    kernels are warm when timed."""
    import pde
    from pde.solvers import RungeKuttaSolver

    grid = pde.CartesianGrid([(-1.0, 1.0)] * 3, [n] * 3)
    centers = grid.cell_coords.reshape(-1, 3)
    vol = np.full(n**3, (2.0 / n) ** 3)
    u0 = indicator(centers)
    u0 /= np.dot(vol, u0)
    state = pde.ScalarField(grid, u0.reshape(n, n, n))
    eq = pde.PDE({"u": PYPDE_RHS}, bc={"derivative": 0})
    t0 = time.perf_counter()
    solver = RungeKuttaSolver(eq, adaptive=True, tolerance=tolerance, backend="numba")
    stepper = solver.make_stepper(state, dt=1e-4)
    compile_wall = time.perf_counter() - t0

    def run():
        s = state.copy()
        steps0 = solver.info.get("steps", 0)
        stepper(s, 0.0, T_END)
        return s.data.ravel().copy(), solver.info.get("steps", 0) - steps0

    wall, walls, (u, steps) = min_wall(run, repeat)
    if not np.all(np.isfinite(u)):
        raise FloatingPointError("the py-pde peer returned non-finite values")
    return _figures("py-pde", f"n={n}", centers, vol, u0, u, wall, walls,
                    {"n": n, "solver": "RungeKuttaSolver (adaptive)", "tolerance": tolerance, "backend": "numba",
                     "steps": int(steps), "compile": compile_wall})


def richardson(hs: Sequence[float], qs: Sequence[np.ndarray | float]) -> tuple[np.ndarray, float]:
    """Extrapolate q(h) = q* + C h^p from three levels h1 > h2 > h3; returns (q*, p).

    p solves ||q1 - q2|| / ||q2 - q3|| = (h1^p - h2^p) / (h2^p - h3^p) (L1 norm for arrays)."""
    h1, h2, h3 = (float(h) for h in hs)
    q1, q2, q3 = (np.asarray(q, dtype=np.float64) for q in qs)
    r = float(np.abs(q1 - q2).sum() / np.abs(q2 - q3).sum())

    def ratio(p: float) -> float:
        return (h1**p - h2**p) / (h2**p - h3**p)

    lo, hi = 0.05, 8.0  # ratio(p) increases with p
    if not ratio(lo) <= r <= ratio(hi):
        raise ValueError(f"the three levels do not converge monotonically (ratio {r:.3g})")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratio(mid) < r else (lo, mid)
    p = 0.5 * (lo + hi)
    return q3 + (q3 - q2) * h3**p / (h2**p - h3**p), p


@dataclass
class Reference:
    """The converged figures: the finite-element reference, or (``from_levels``) a method's own
    Richardson limit of three levels."""

    x3: float
    bins: np.ndarray
    order_x3: float
    order_bins: float
    levels: list[Run]

    @classmethod
    def from_levels(cls, levels: list[Run]) -> "Reference":
        hs = [r.config["h"] for r in levels]
        x3, p3 = richardson(hs, [r.x3 for r in levels])
        bins, pb = richardson(hs, [r.bins for r in levels])
        return cls(float(x3), bins, p3, pb, levels)

    def errors(self, run: Run) -> dict[str, float]:
        """Relative error in <x3^2> and L1 error of the cube-averaged density."""
        return {"x3_error": abs(run.x3 - self.x3) / self.x3, "l1_error": float(np.abs(run.bins - self.bins).sum())}

    def to_json(self) -> dict[str, Any]:
        pairs = list(zip(self.levels, self.levels[1:]))
        return {"x3": self.x3, "order_x3": self.order_x3, "order_bins": self.order_bins,
                "bins_min": float(self.bins.min()), "levels": [r.to_json() for r in self.levels],
                "level_steps": {"x3": [abs(a.x3 - b.x3) for a, b in pairs],
                                "l1": [float(np.abs(a.bins - b.bins).sum()) for a, b in pairs]}}


def front(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The Pareto front of (wall, error) points: fastest first, each more accurate than the last."""
    out: list[tuple[float, float]] = []
    for w, e in sorted(points):
        if not out or e < out[-1][1]:
            out.append((w, e))
    return out


def time_at_error(points: list[tuple[float, float]], err: float) -> tuple[float, bool]:
    """Wall time to reach ``err`` on the front of ``points``, log-log interpolated between its points;
    beyond the front it is extended along its last segment.  Returns (time, interpolated?)."""
    f = front(points)
    if len(f) == 1:
        return f[0][0], bool(abs(np.log(err / f[0][1])) < 1e-12)
    lw = np.log([w for w, _ in f])
    le = np.log([e for _, e in f])
    x = np.log(err)
    inside = bool(le[-1] <= x <= le[0])
    i = int(np.clip(np.searchsorted(-le, -x) - 1, 0, len(f) - 2))
    s = (x - le[i]) / (le[i + 1] - le[i])
    return float(np.exp(lw[i] + s * (lw[i + 1] - lw[i]))), inside
