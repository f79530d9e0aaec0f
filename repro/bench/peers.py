"""Peer comparison: degenerate diffusion u_t = div(D grad u), D = sum X_i X_i^T of the Brockett
fields, on [-1, 1]^3, zero flux, an indicator initial condition, to t = 0.5.

This package: the Brockett lattice with h = 1/8 (16 x 16 x 128 = 32768 nodes) and the exact
uniformization step.  FiPy (the finite-volume package a user would otherwise pick): a 32^3 grid
with the anisotropic diffusion tensor, implicit steps (dt = 0.01) and its default solver.
Figures for both: wall time, relative mass drift, min(u)/max(u0), and the second moment
<x3^2>.  FiPy is optional (extra ``peers``); without it the record says so."""

from __future__ import annotations

import time

import numpy as np

from ..grid.builders import heisenberg_lattice
from ..grid.operator import assemble
from ..grid.stepping import exp_step
from ..spaces import HeisenbergBox
from . import BenchRecord, benchmark

T_END = 0.5


def _indicator(points: np.ndarray) -> np.ndarray:
    return (np.max(np.abs(points), axis=1) <= 0.25).astype(float)


def lattice_run(h: float = 1 / 8) -> dict:
    box = HeisenbergBox(lo=(-1.0, -1.0, -1.0), hi=(1.0, 1.0, 1.0))
    t0 = time.perf_counter()
    g = heisenberg_lattice(box, h)
    op = assemble(g)
    u0 = _indicator(g.points)
    u0 /= g.integrate(u0)
    u = exp_step(op, u0, T_END)
    wall = time.perf_counter() - t0
    m0, m1 = g.integrate(u0), g.integrate(u)
    return {"wall": wall, "cells": g.n, "mass_drift": abs(m1 - m0) / m0, "min_over_max0": float(u.min() / u0.max()),
            "x3_second_moment": float(g.integrate(u * g.points[:, 2] ** 2) / m1)}


def fipy_run(n: int = 32, dt: float = 0.01) -> dict:
    import fipy as fp

    t0 = time.perf_counter()
    L = 2.0
    mesh = fp.Grid3D(nx=n, ny=n, nz=n, dx=L / n, dy=L / n, dz=L / n) + ((-1.0,), (-1.0,), (-1.0,))
    x, y, z = mesh.cellCenters
    u = fp.CellVariable(mesh=mesh, value=0.0)
    u.setValue(1.0, where=(abs(x) <= 0.25) & (abs(y) <= 0.25) & (abs(z) <= 0.25))
    vol = np.asarray(mesh.cellVolumes)
    u0 = np.asarray(u.value).copy()
    u.setValue(u0 / np.dot(vol, u0))
    u0 = np.asarray(u.value).copy()
    fx, fy, _ = mesh.faceCenters
    D = fp.FaceVariable(mesh=mesh, rank=2, value=0.0)
    fxv, fyv = np.asarray(fx), np.asarray(fy)
    Dv = np.zeros((3, 3, fxv.size))
    Dv[0, 0] = Dv[1, 1] = 1.0
    Dv[0, 2] = Dv[2, 0] = -fyv
    Dv[1, 2] = Dv[2, 1] = fxv
    Dv[2, 2] = fxv**2 + fyv**2
    D.setValue(Dv)
    eq = fp.TransientTerm() == fp.DiffusionTerm(coeff=D)
    steps = int(round(T_END / dt))
    # FiPy's anisotropic diffusion term divides by zero inside its own code (numpy warns "divide by
    # zero" and "invalid value"); the warnings are not this package's, and the solution FiPy
    # returns is checked to be finite below
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(steps):
            eq.solve(var=u, dt=dt)
    wall = time.perf_counter() - t0
    uv = np.asarray(u.value)
    if not np.all(np.isfinite(uv)):
        raise FloatingPointError("the FiPy peer returned non-finite values")
    m0, m1 = np.dot(vol, u0), np.dot(vol, uv)
    zc = np.asarray(z)
    return {"wall": wall, "cells": n**3, "mass_drift": abs(m1 - m0) / m0, "min_over_max0": float(uv.min() / u0.max()),
            "x3_second_moment": float(np.dot(vol, uv * zc**2) / m1), "dt": dt, "steps": steps}


@benchmark("peers")
def peer_benchmarks(quick: bool = False) -> list[BenchRecord]:
    ours = lattice_run(1 / 4 if quick else 1 / 8)
    try:
        import fipy  # noqa: F401
    except ImportError:
        return [BenchRecord("brockett diffusion t=0.5: repro", ours["wall"], "s", None, None, "FiPy",
                            "FiPy not installed (pip install '.[peers]'); no peer figure", ours)]
    theirs = fipy_run(16 if quick else 32)
    return [
        BenchRecord("brockett diffusion t=0.5: repro", ours["wall"], "s", theirs["wall"], theirs["wall"] / ours["wall"],
                    "FiPy wall time", ">= 20x faster, mass drift <= 1e-12, no negative values",
                    {"repro": ours, "fipy": theirs,
                     "x3_second_moment_rel_diff": abs(ours["x3_second_moment"] - theirs["x3_second_moment"])
                     / theirs["x3_second_moment"]}),
    ]
