"""Reflection at the faces of a box: conormal (zero flux), the paper's normal, and a tilted control.

**The rule.**  Within a step an agent moves along a straight segment p + tau W (for the box
spaces every exact flow of a constant combination sum_i c_i X_i is a straight line: for the
Brockett fields x_3 changes at the constant rate x_1 c_2 - x_2 c_1).  When the segment meets a
face with outer normal n at p, the rest of the displacement W is mirrored along the direction
gamma and the agent continues from p for the remaining part of the step:

    W  ->  W - 2 (W . n) / (gamma . n) gamma.

* ``"conormal"`` (default): gamma = D(p) n with D = sum_i X_i X_i^T.  This is the direction the
  PDE's zero-flux condition sum_i (X_i . n) X_i(a y) = 0 belongs to.  In control space it maps
  W = sum_i c_i X_i(p) to sum_i c'_i X_i(p) with c' = c - 2 (c . g) g / |g|^2, g_i = X_i(p) . n:
  the reflected segment is again a horizontal flow line, and the normal rate flips sign.
  For the Euclidean box D = I and this is the ordinary mirror.  Where n . D n = 0 (a
  characteristic point of an x_3-face of the Heisenberg box, x_1 = x_2 = 0) the step is
  reversed, W -> -W, which is also horizontal.
* ``"normal"``: gamma = n, the literal reading of eq. (SDEhol).  For the Brockett fields the
  reflected displacement is no longer horizontal (a negative control).
* ``"tilted"``: gamma = n + 1/2 e_{k+1} on the face normal to e_k, a direction that is not the
  conormal of the Euclidean box (its negative control, where normal = conormal); the mirrored
  step is rescaled to its old length, so repeated mirrors cannot blow it up.

**Edges and corners.**  Faces are handled one at a time in the order the segment meets them;
at an edge or corner the segment meets several faces at the same point and is mirrored at
each in turn (zero remaining length between them), which for the Euclidean box is the
reflection in every face hit.  After ``MAX_REFLECTIONS`` mirrors in one step the agent is put
back in the box by clipping and the event is counted (``stats[1]``); runs report the count.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .codes import HEISENBERG

REFLECTIONS = {"conormal": 0, "normal": 1, "tilted": 2}
MAX_REFLECTIONS = 4096
TILT = 0.5


@nb.njit(cache=True, inline="always")
def velocity(space, x, c, W):
    """W = sum_i c_i X_i(x): the (constant) velocity of the exact flow of sum_i c_i X_i."""
    if space == HEISENBERG:
        W[0] = c[0]
        W[1] = c[1]
        W[2] = x[0] * c[1] - x[1] * c[0]
    else:
        for k in range(W.shape[0]):
            W[k] = c[k]


@nb.njit(cache=True, inline="always")
def mirror(space, mode, x, k, W):
    """Mirror W at the face normal to e_k through the point x (see the module docstring)."""
    d = W.shape[0]
    if mode == 1:
        W[k] = -W[k]
        return
    if mode == 2:
        n0 = 0.0
        for j in range(d):
            n0 += W[j] * W[j]
        wk = W[k]
        W[k] = -wk
        W[(k + 1) % d] -= 2.0 * TILT * wk
        n1 = 0.0
        for j in range(d):
            n1 += W[j] * W[j]
        if n1 > 0.0:
            r = np.sqrt(n0 / n1)
            for j in range(d):
                W[j] *= r
        return
    if space == HEISENBERG:
        # columns of D = [[1, 0, -x2], [0, 1, x1], [-x2, x1, x1^2 + x2^2]] (x = (x1, x2, x3))
        if k == 0:
            g0, g1, g2 = 1.0, 0.0, -x[1]
        elif k == 1:
            g0, g1, g2 = 0.0, 1.0, x[0]
        else:
            g0, g1, g2 = -x[1], x[0], x[0] * x[0] + x[1] * x[1]
        gkk = g0 if k == 0 else (g1 if k == 1 else g2)
        if gkk <= 1e-300:
            for j in range(d):
                W[j] = -W[j]
            return
        s = 2.0 * W[k] / gkk
        W[0] -= s * g0
        W[1] -= s * g1
        W[2] -= s * g2
        return
    W[k] = -W[k]


@nb.njit(cache=True, inline="always")
def inside(x, lo, hi):
    for k in range(x.shape[0]):
        if x[k] < lo[k] or x[k] > hi[k]:
            return False
    return True


@nb.njit(cache=True, inline="always")
def first_face(x, W, lo, hi, limit):
    """(tau, k): the first tau in [0, limit] where x + tau W meets a face (k = -1 if none)."""
    tmin = limit
    kmin = -1
    for k in range(x.shape[0]):
        if W[k] > 0.0:
            t = (hi[k] - x[k]) / W[k]
        elif W[k] < 0.0:
            t = (lo[k] - x[k]) / W[k]
        else:
            continue
        if t < tmin:
            tmin = t
            kmin = k
    if tmin < 0.0:
        tmin = 0.0
    return tmin, kmin


@nb.njit(cache=True, inline="always")
def land_on_face(x, W, lo, hi, k):
    """Put x exactly on the face normal to e_k that W was heading for."""
    x[k] = hi[k] if W[k] > 0.0 else lo[k]


@nb.njit(cache=True, inline="always")
def clip(x, lo, hi):
    for k in range(x.shape[0]):
        if x[k] < lo[k]:
            x[k] = lo[k]
        elif x[k] > hi[k]:
            x[k] = hi[k]


@nb.njit(cache=True)
def advance(space, mode, x, W, rem, lo, hi, tmp, stats):
    """Move x along x + tau W, tau in [0, rem], reflecting at the faces; W is updated in place.

    ``stats[0]`` counts mirrors and ``stats[1]`` the steps that needed clipping.
    """
    d = x.shape[0]
    for k in range(d):
        tmp[k] = x[k] + rem * W[k]
    if inside(tmp, lo, hi):
        for k in range(d):
            x[k] = tmp[k]
        return
    n = 0
    while True:
        tau, k = first_face(x, W, lo, hi, rem)
        if k < 0:
            for j in range(d):
                x[j] += rem * W[j]
            clip(x, lo, hi)  # rounding only
            return
        for j in range(d):
            x[j] += tau * W[j]
        land_on_face(x, W, lo, hi, k)
        clip(x, lo, hi)
        rem -= tau
        mirror(space, mode, x, k, W)
        stats[0] += 1
        n += 1
        if n >= MAX_REFLECTIONS:
            for j in range(d):
                x[j] += rem * W[j]
            clip(x, lo, hi)
            stats[1] += 1
            return


@nb.njit(cache=True)
def absorbed(x, W, rem, lo, hi, tmp):
    """True if the straight segment leaves the box (an absorbing boundary: a negative control)."""
    for k in range(x.shape[0]):
        tmp[k] = x[k] + rem * W[k]
    return not inside(tmp, lo, hi)


__all__ = ["REFLECTIONS", "MAX_REFLECTIONS", "velocity", "mirror", "advance", "first_face",
           "land_on_face", "clip", "inside", "absorbed"]
