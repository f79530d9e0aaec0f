"""The Brockett box's lambda_1 under refinement: the finite-element families of the reference
(``data/reference_eigenvalues.csv``) beside the default lattice (``data/lattice_gap.csv``), with the
reference limit and its uncertainty.  Reads the tables only."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from . import figure as new_figure
from . import style

#: (problem, element, grading) -> legend label
FAMILIES = {("hex2", 2.0): "Q2 graded", ("hex2", 1.0): "Q2 uniform", ("tet2", 2.0): "P2 graded",
            ("hex1", 2.0): "Q1 graded"}


def lambda1_convergence(eigen, lattice, summary: dict[str, Any]) -> Figure:
    """lambda_1 against the number of cells per side (FEM: N; lattice: 1/h), one panel per (a, b)
    pair; the band is the reference limit +- its uncertainty."""
    pairs = [p for p in ("uniform", "cosine") if p in summary.get("lambda_1", {})]
    with style():
        fig = new_figure(figsize=(4.6 * len(pairs), 3.6), layout="constrained")
        axes = fig.subplots(1, len(pairs), squeeze=False)[0]
        for ax, pair in zip(axes, pairs):
            ref = summary["lambda_1"][pair]
            fem = eigen[eigen["problem"] == f"heisenberg-{pair}"]
            for (element, grading), label in FAMILIES.items():
                rows = fem[(fem["element"] == element) & (fem["grading"] == grading)].sort_values("n")
                if len(rows):
                    ax.plot(rows["n"], rows["lambda_1"], "o-", ms=3, label=f"FEM {label}")
            lat = lattice[lattice["pair"] == pair].sort_values("inverse_h") if lattice is not None else None
            if lat is not None and len(lat):
                ax.plot(lat["inverse_h"], lat["lambda_1"], "s--", ms=3, color="k", label="lattice (default)")
            lo, hi = ref["limit"] - ref["uncertainty"], ref["limit"] + ref["uncertainty"]
            ax.axhspan(lo, hi, color="0.85", zorder=0, label="reference limit")
            ax.set_xscale("log")
            ax.set_xlabel("cells per side (FEM: N; lattice: 1/h)")
            ax.set_title(f"a, b: {'a = b = 1' if pair == 'uniform' else 'b = a = 1/f (cosine f)'}")
            # the view: the band and every value from 12 cells per side on
            shown = [fem.loc[fem["n"] >= 12, "lambda_1"].max()]
            if lat is not None and len(lat):
                shown.append(lat.loc[lat["inverse_h"] >= 12, "lambda_1"].max())
            top = float(np.nanmax(shown))
            ax.set_ylim(lo - 0.1 * (top - lo), top + 0.05 * (top - lo))
        axes[0].set_ylabel(r"$\lambda_1$")
        axes[0].legend(fontsize="small")
    return fig


def work_precision(records: list[dict[str, Any]]) -> Figure | None:
    """Error against the finite-element reference versus wall time, one point per run, in L1 and in
    <x3^2>, from the records of ``repro bench peers`` (None when no peer was run)."""
    runs: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        if r["name"].startswith("peers"):
            runs.update(r["notes"].get("runs", {}))
    if not runs:
        return None
    with style():
        fig = new_figure(figsize=(9, 3.6), layout="constrained")
        axes = fig.subplots(1, 2)
        for ax, key, title in zip(axes, ("l1_error", "x3_error"), ("L1 error of the density",
                                                                  "relative error of <x3^2>")):
            for method, rows in runs.items():
                pts = sorted((row["wall"], row[key]) for row in rows)
                ax.loglog(*zip(*pts), "o-" if method == "repro" else "s--", label=method)
            ax.set_xlabel("wall time (s)")
            ax.set_title(title)
        axes[0].set_ylabel("error against the FEM reference")
        axes[0].legend()
    return fig
