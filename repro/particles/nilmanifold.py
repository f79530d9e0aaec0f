"""The stepper of eq. (SDEhol) on the Heisenberg nilmanifold Gamma\\H (``repro.spaces.nilmanifold``).

The exact flow of sum_i c_i X_i is right multiplication by (c1, c2, 0), x3 += x1 c2 - x2 c1 with
the old x1, x2 (the Brockett segment of ``repro.particles.sde``), followed by the reduction modulo
Gamma onto [0, 1)^3 (``reduce_mod_gamma``): a = -floor(y1), b = -floor(y2), y3 += a y2 - b y1,
y3 mod 1.  There is no boundary and nothing to reflect.  The schemes are those of S^2 and SO(3)
(``step_manifold``): v* = v(x) (``"ito"``), the Heun and midpoint predictors, or the explicit
Stratonovich drift; a target must be a function on M (Gamma-invariant), e.g. f = 1 or a cosine
target of the box [0, 1]^3 with even modes in x1, x2 and none in x3.

Since every step is a right multiplication by a random group element, Haar measure (uniform on
[0, 1)^3) is exactly invariant for f = 1, for any dt.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .codes import HEISENBERG, Stepper, register_stepper
from .coefficients import dv_df, f_gradient, f_value, u_factor, v_of_f
from .sde import field_dot
from .xoshiro import normal


@nb.njit(cache=True, inline="always")
def translate(x, c0, c1, out):
    """out = the representative in [0, 1)^3 of x . (c0, c1, 0) (``Nilmanifold.flow`` of one point)."""
    y0 = x[0] + c0
    y1 = x[1] + c1
    y2 = x[2] + x[0] * c1 - x[1] * c0
    a = -np.floor(y0)
    b = -np.floor(y1)
    z0 = y0 + a
    z1 = y1 + b
    if z0 >= 1.0:  # y0 = -tiny: y0 + 1 rounds to 1
        a -= 1.0
        z0 = 0.0
    if z1 >= 1.0:
        b -= 1.0
        z1 = 0.0
    z2 = y2 + a * y1 - b * y0
    z2 -= np.floor(z2)
    out[0] = z0
    out[1] = z1
    out[2] = 0.0 if z2 >= 1.0 else z2


@nb.njit(cache=True)
def step_nilmanifold(scheme, law, D, dt, x, xi, c, xp, grad, kind, params, ctr, lut):
    """One step of eq. (SDEhol) from x given standard normals xi: xp = x . exp(sum_i (v* sqrt(2 dt) xi_i
    + u_i dt) X_i) reduced mod Gamma, with v* of the scheme (as ``step_manifold``)."""
    sq = np.sqrt(2.0 * dt)
    f0 = f_value(kind, params, ctr, lut, x)
    v0 = v_of_f(law, D, f0)
    uf = u_factor(law, D, f0)
    if law != 0 or scheme == 2:
        f_gradient(kind, params, x, grad)
    for i in range(2):
        c[i] = v0 * sq * xi[i]
        if law != 0:
            c[i] += dt * uf * field_dot(HEISENBERG, x, i, grad)
    if scheme == 0 or scheme == 1:
        h = 1.0 if scheme == 0 else 0.5
        translate(x, h * c[0], h * c[1], xp)
        v1 = v_of_f(law, D, f_value(kind, params, ctr, lut, xp))
        vs = 0.5 * (v0 + v1) if scheme == 0 else v1
        for i in range(2):
            c[i] += (vs - v0) * sq * xi[i]
    elif scheme == 2:
        dvf = dv_df(law, D, f0)
        for i in range(2):
            c[i] += dt * v0 * dvf * field_dot(HEISENBERG, x, i, grad)
    translate(x, c[0], c[1], xp)


@nb.njit(parallel=True, cache=True)
def run_nilmanifold(scheme, law, D, dt, nsteps, X, kind, params, ctr, lut, rng_states, bounds, nfields):
    """``nsteps`` steps of every agent, chunk by chunk, one random stream per chunk (as ``_run_manifold``)."""
    N, d = X.shape
    for ch in nb.prange(bounds.shape[0] - 1):
        rs = rng_states[ch]
        x = np.empty(d)
        xp = np.empty(d)
        grad = np.empty(d)
        xi = np.empty(2)
        c = np.empty(2)
        for _n in range(nsteps):
            for a in range(bounds[ch], bounds[ch + 1]):
                for k in range(d):
                    x[k] = X[a, k]
                xi[0] = normal(rs)
                xi[1] = normal(rs) if nfields > 1 else 0.0
                step_nilmanifold(scheme, law, D, dt, x, xi, c, xp, grad, kind, params, ctr, lut)
                for k in range(d):
                    X[a, k] = xp[k]


#: the stepper, its kernel integer allocated by ``register_stepper`` (its own runner compares none)
STEPPER = register_stepper("nilmanifold", Stepper(None, "group", run=run_nilmanifold))

__all__ = ["STEPPER", "translate", "step_nilmanifold", "run_nilmanifold"]
