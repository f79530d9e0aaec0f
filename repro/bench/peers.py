"""Peer comparison at equal accuracy: degenerate diffusion u_t = div(D grad u), D = sum X_i X_i^T
of the Brockett fields, on [-1, 1]^3, zero flux, an indicator initial condition, to t = 0.5
(:mod:`repro.bench.workprecision` defines the problem, the figures and the reference).

Each method runs over a sequence of resolutions; every run's error in <x3^2> and in L1 (the
density averaged over the 8^3 cubes of side 1/4) is measured against a converged reference, and
its wall time is the minimum of repeats, after one untimed run of each method's cheapest
configuration.  The figure is the time to reach the same error (work-precision): a peer's time
at each of its runs over this package's time at that error, log-log interpolated along this
package's front.

Configurations, each the method's best documented one for this problem:

* repro: the Brockett lattice (h, h, h^2) with the exact uniformization step (no time error, mass
  kept to rounding, positive entrywise); resolutions h = 1/4, 1/8, 1/12, 1/16.
* FiPy: implicit (backward Euler) finite volumes on n^3 cells with the anisotropic tensor; scipy
  ``LinearPCGSolver`` (conjugate gradients: the matrix FiPy assembles is symmetric, its tensor
  cross terms go to the right-hand side) without preconditioner at relative tolerance 1e-8,
  below every discretization error compared and still mass-conserving to 1e-8, and BLAS on one
  thread.  Its default solver (LinearLUSolver, a sparse LU per step) is about 70x slower at
  n = 32; its Jacobi preconditioner applies the diagonal through a sparse LU solve and makes a
  step 5x slower than none; its ILU preconditioner is not symmetric and stalls CG; a threaded
  BLAS on these 2 shared cores makes a step ~10x slower.  Zero flux as FiPy documents it: no diffusion
  across exterior faces (its natural condition, zero normal gradient, lets the cross terms carry
  1% of the mass out).  Backward Euler is first order in time, so the time step is part of the
  resolution: several (n, steps) pairs are run and FiPy is credited with its front, the fastest
  pair at each error.
* py-pde: its finite differences of X1^2 + X2^2 on n^3 cells (Neumann faces) with its adaptive
  explicit Runge-Kutta stepper (embedded error control) on the numba backend.  Its implicit
  steppers (``implicit``, ``crank-nicolson``) solve each step by fixed-point iteration, which
  converges only for dt |L| < 1, the explicit stability bound, so they cannot take longer steps
  on this stiff problem; an adaptive explicit step is the fastest route it documents.  Its numba
  compilation (once per grid) is recorded, not timed.

FiPy and py-pde are optional (extra ``peers``); without them the record says so.  Every run is
measured against the independent finite-element reference (``peers_reference.json``, written by
``repro reference`` from Q2 hexahedra and Crank-Nicolson, :mod:`repro.bench.reference`); in quick
mode only the coarse resolutions run.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import BenchRecord, benchmark
from . import workprecision as wp

#: lattice spacings (the first three also give the lattice's own extrapolation, reported beside the reference)
LATTICE = (1 / 4, 1 / 8, 1 / 16, 1 / 12)
LATTICE_QUICK = (1 / 4, 1 / 8)
#: FiPy (n, implicit steps to t = 0.5)
FIPY = ((16, 12), (16, 25), (16, 50), (24, 25), (24, 50), (32, 25), (32, 50), (32, 100), (40, 50), (40, 100))
FIPY_QUICK = ((16, 12), (16, 25))
#: py-pde grids (n^3 cells)
PYPDE = (16, 24, 32)
REFERENCE_FILE = Path(__file__).with_name("peers_reference.json")
GOAL = ">= 20x faster at equal error, mass drift <= 1e-12, no negative values"


def _available(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def saved_reference() -> dict[str, Any] | None:
    """The finite-element reference (``repro reference`` writes it): x3, bins and how they were made;
    None if there is none."""
    try:
        return json.loads(REFERENCE_FILE.read_text())
    except (OSError, ValueError):
        return None


def fem_reference() -> tuple[wp.Reference | None, dict[str, Any]]:
    """The reference every run is measured against: the independent finite-element solution
    (:mod:`repro.bench.reference`, Q2 hexahedra and Crank-Nicolson, extrapolated), never this
    package's own lattice.  (None, why) when it is missing or was made otherwise."""
    saved = saved_reference()
    if saved is None or saved.get("method") != "fem":
        return None, {"reference": "missing: run `repro reference` (the finite-element reference)"}
    ref = wp.Reference(float(saved["x3"]), np.asarray(saved["bins"], dtype=np.float64), saved.get("order_x3"),
                       saved.get("order_bins"), [])
    return ref, {"reference": "finite elements (repro reference)", "x3_uncertainty": saved.get("x3_uncertainty"),
                 "x3_relative_uncertainty": saved.get("x3_relative_uncertainty"),
                 "bins_l1_change_last_refinement": saved.get("bins_l1_change_last_refinement"),
                 "meshes": saved.get("meshes"), "summary_sha256": saved.get("summary_sha256")}


def lattice_extrapolation(levels: list[wp.Run]) -> dict[str, Any]:
    """The lattice's own Richardson limit of its three first levels, reported beside the FEM
    reference (no longer the reference: a method is not measured against itself)."""
    own = wp.Reference.from_levels(levels[:3])
    return {"x3": own.x3, "order_x3": own.order_x3, "order_bins": own.order_bins}


def _runs(make: Callable[..., wp.Run], configs, repeat: int) -> list[wp.Run]:
    """The timed runs of one method, after one untimed run of its first (cheapest) configuration:
    imports, compiled kernels loaded from numba's cache and first-call set-up are paid once by every
    method and timed by none (cold, the coarsest lattice took 0.275 s against 0.0066 s warm, FiPy's
    n = 16 run 0.42 s against 0.38 s)."""
    args = [np.atleast_1d(c).tolist() for c in configs]
    if args:
        make(*args[0], repeat=1)
    return [make(*a, repeat=repeat) for a in args]


def equal_error(ours: list[wp.Run], theirs: list[wp.Run], ref: wp.Reference) -> dict[str, Any]:
    """For each error measure: every peer run's time over ours at its error, and the peer's front."""
    out: dict[str, Any] = {}
    for key in ("x3_error", "l1_error"):
        mine = [(r.wall, ref.errors(r)[key]) for r in ours]
        rows = []
        for r in theirs:
            e = ref.errors(r)[key]
            t, inside = wp.time_at_error(mine, e)
            rows.append({"label": r.label, "error": e, "wall": r.wall, "repro_wall_at_error": t,
                         "ratio": r.wall / t, "interpolated": inside})
        best = wp.front([(r.wall, ref.errors(r)[key]) for r in theirs])
        out[key] = {"runs": rows, "peer_front": best,
                    "cost_exponent": {"repro": cost_exponent(mine), "peer": cost_exponent(best)}}
    return out


def cost_exponent(points: list[tuple[float, float]]) -> float | None:
    """s in wall ~ error^-s, fitted over the front of ``points`` (how fast the cost of accuracy grows)."""
    f = wp.front(points)
    if len(f) < 2:
        return None
    w, e = np.log([p[0] for p in f]), np.log([p[1] for p in f])
    return float(-np.polyfit(e, w, 1)[0])


def _headline(table: dict[str, Any]) -> tuple[float, float, dict[str, Any]]:
    """(peer time, our time, row) at the peer's most accurate run that our front reaches (interpolated),
    else its most accurate run; over the L1 error."""
    rows = table["l1_error"]["runs"]
    inside = [r for r in rows if r["interpolated"]] or rows
    row = min(inside, key=lambda r: r["error"])
    # the fastest peer run at least as accurate as that one (its front at that error)
    row = min((r for r in inside if r["error"] <= row["error"]), key=lambda r: r["ratio"])
    return row["wall"], row["repro_wall_at_error"], row


def _why(table: dict[str, Any], name: str) -> str:
    s = table["l1_error"]["cost_exponent"]
    return (f"cost of accuracy, wall ~ (L1 error)^-s: s = {s['repro']} for repro (nodes ~ h^-4 with the x3 spacing "
            f"h^2, uniformization products ~ q t ~ h^-2, error ~ h^p) against s = {s['peer']} for {name}")


@benchmark("peers")
def peer_benchmarks(quick: bool = False) -> list[BenchRecord]:
    repeat = 1 if quick else 3
    load_before = [round(x, 2) for x in os.getloadavg()]
    ref, check = fem_reference()
    if ref is None:
        return [BenchRecord("peers: repro lattice", float("nan"), "s", None, None, "", GOAL,
                            {"peers": f"not run: the reference is {check['reference']}"})]
    ours = _runs(wp.lattice, LATTICE_QUICK if quick else LATTICE, repeat)
    if not quick:
        check["lattice_own_extrapolation"] = lattice_extrapolation(ours)
    peers: dict[str, list[wp.Run]] = {}
    missing = []
    if _available("fipy"):
        peers["fipy"] = _runs(wp.fipy, FIPY_QUICK if quick else FIPY, repeat)
    else:
        missing.append("FiPy")
    if _available("pde") and not quick:
        peers["py-pde"] = _runs(wp.pypde, PYPDE, repeat)
    elif not _available("pde"):
        missing.append("py-pde")
    notes: dict[str, Any] = {
        "reference": {**ref.to_json(), **check}, "load_before": load_before,
        "load_after": [round(x, 2) for x in os.getloadavg()],
        "runs": {"repro": [r.to_json(ref) for r in ours]},
        "not_run": [f"{m} not installed (pip install '.[peers]')" for m in missing]
        + (["py-pde: not in quick mode (its numba compilation takes minutes per grid)"]
           if quick and "py-pde" not in missing else []),
    }
    if not peers:
        return [BenchRecord("peers: repro lattice", ours[-1].wall, "s", None, None, "", GOAL,
                            {**notes, "peers": "not run: " + "; ".join(notes["not_run"])})]
    records = []
    for name, runs in peers.items():
        table = equal_error(ours, runs, ref)
        theirs_t, ours_t, row = _headline(table)
        ratio = theirs_t / ours_t
        verdict = "met" if ratio >= 20 else f"not met: {ratio:.3g}x, {20 / ratio:.3g}x short of 20x"
        records.append(BenchRecord(f"peers: time at equal L1 error vs {name}", ours_t, "s", theirs_t, ratio,
                                   f"{name} at {row['label']} (L1 error {row['error']:.3g})", GOAL,
                                   {**notes, "runs": {**notes["runs"], name: [r.to_json(ref) for r in runs]},
                                    "peer": name, "equal_error": table, "goal": verdict,
                                    "why": _why(table, name),
                                    "mass_drift": {"repro": max(r.mass_drift for r in ours),
                                                   name: max(r.mass_drift for r in runs)},
                                    "min_over_max0": {"repro": min(r.min_over_max0 for r in ours),
                                                      name: min(r.min_over_max0 for r in runs)}}))
    return records
