"""Horizontal curves and the Carnot-Caratheodory distance (eq. ctraffhyp, Section II).

d is finite (every pair of nodes is joined by horizontal edges) and balls follow the
ball-box theorem: from a node p, the nodes q within r horizontal steps reach vertical
displacement ~ r^s, with s = 2 for the Brockett fields (the bracket direction has weight 2)
and s = 1 for the Euclidean coordinate fields.  Displacements are measured in the
left-invariant frame (p^{-1} q) on the Heisenberg group."""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import shortest_path

from repro.grid.builders import heisenberg_lattice
from repro.numerics import loglog_slope
from repro.spaces.boxes import EuclideanBox, HeisenbergBox

from .cases import BOXES, Case
from .registry import Outcome, register


def vertical_reach(case: Case, graph, radii: np.ndarray) -> np.ndarray:
    pts = graph.points
    centre = int(np.argmin(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1)))
    hops = shortest_path(graph.C, directed=False, unweighted=True, indices=centre)
    p = pts[centre]
    if isinstance(case.space, HeisenbergBox):
        inv = np.array([-p[0], -p[1], -p[2]])
        rel = HeisenbergBox.group_product(np.broadcast_to(inv, pts.shape), pts)
    else:
        rel = pts - p
    vert = np.abs(rel[:, -1])
    return np.array([vert[hops <= r].max() if np.isfinite(hops).any() else 0.0 for r in radii]), hops


EXPECTED = {EuclideanBox: (0.8, 1.2), HeisenbergBox: (1.7, 2.4)}


@register("eq:ctraffhyp", "ball-box", title="Carnot-Caratheodory distance: finite, with ball-box scaling",
          statement="Every pair of points is joined by a horizontal curve (finite d), and the vertical extent of a "
                    "d-ball of radius r grows like r^2 for the Brockett fields (r for the Euclidean ones).",
          hypotheses=("bracket generating fields",), assumptions=("chow",), spaces=BOXES,
          quantity="fitted exponent s of the vertical reach ~ r^s (finite distance required)", sense="in",
          control="grid of non-bracket-generating fields (one field; the two-edge Brockett lattice)")
def ball_box(case: Case, control: bool) -> Outcome:
    if isinstance(case.space, HeisenbergBox):
        # a unit cube, so that balls of the radii below stay clear of the x3-faces
        cube = HeisenbergBox(hi=(1.0, 1.0, 1.0))
        g = heisenberg_lattice(cube, 1 / 16, edges="two", boundary="drop") if control else heisenberg_lattice(cube, 1 / 16)
    else:
        g = case.degenerate_builder(16) if control else case.grid(16)
    radii = np.arange(3, 9)  # balls of radius <= 8 steps stay inside the lattice
    reach, hops = vertical_reach(case, g, radii)
    band = EXPECTED[type(case.space)]
    finite = bool(np.all(np.isfinite(hops)))
    if not finite or np.any(reach <= 0):
        return Outcome(float("nan"), band, {"finite_distance": finite, "reach": reach})
    s = loglog_slope(radii, reach)
    return Outcome(s, band, {"finite_distance": finite, "radii": radii, "reach": reach,
                             "max_hop_distance": float(hops.max())})
