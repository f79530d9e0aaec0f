"""The transition functions r_i of eq. (reacp): F_i(f)(x) = r_i(f(x) - y^d(x)).

Section IV asks r_i : R -> [0, beta] to be globally Lipschitz, with supp r_1 = (-inf, 0] and
supp r_2 = [0, inf).  Section V (eqs. reac, reac2) uses r_1(z) = -k z on z < 0 and
r_2(z) = k z on z > 0, which is unbounded; :class:`PaperLinear` caps it at beta,
r(z) = min(k |z|, beta) on its half-line, so that the theory's boundedness holds.  The cap is
inactive whenever k max|y_2 - y^d| <= beta.

Every reaction has a *side*: ``"left"`` for r_1 (active for z < 0, where y_2 is below the
target) and ``"right"`` for r_2 (active for z > 0).  On its side it is described by the rate
rho(u) = r(sigma u), u >= 0, sigma = -1 (left) or +1 (right).  The per-node reaction of the
closed loop, written in the distance u = |y_2 - y^d| to the target, is

    u' = -rho(u) (s + u),     u >= max(0, -s),                                  (*)

with s = y_1 + y_2 - y^d on the deficit side and s = y^d on the excess side (so s + u is the
mass that can still switch).  :meth:`Reaction.distance_flow` solves (*) exactly in closed form
for :class:`PaperLinear`, and for any other one-sided reaction by RK4 in v = log(u - u_eq),
which can never carry u across its equilibrium (y_2 across y^d) and never increases u.

Admissible: :class:`PaperLinear` (finite k and beta), :class:`SmoothSaturating` (r'(0) = 0).
Negative-control variants: :class:`ShiftedLinear` (dead zone, delta > 0; or support spilling
over 0, delta < 0), :class:`TwoSided` (supported on both sides), :class:`SquareRoot`
(bounded but not Lipschitz), and :class:`PaperLinear` with k = inf (a discontinuous switch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import e, inf, isfinite, sqrt
from typing import Literal

import numba as nb
import numpy as np

from ..errors import ReproInputError, as_float_array, require_choice

Side = Literal["left", "right"]
SIDES = ("left", "right")


@nb.njit(cache=True)
def _rate(kind, u, p):
    """rho(u) and rho'(u) of the compiled reaction kinds (1 smooth, 3 square root)."""
    k, beta = p[0], p[1]
    if kind == 1:
        q = math.exp(-k * u * u / beta)
        return -beta * math.expm1(-k * u * u / beta), 2.0 * k * u * q
    r = k * math.sqrt(u)
    if r >= beta:
        return beta, 0.0
    return r, 0.5 * k / math.sqrt(max(u, 1e-300))


@nb.njit(cache=True)
def _g(kind, p, v, s, ueq):
    """d v / dt and d(dv/dt)/dv for v = log(u - u_eq) under u' = -rho(u) (s + u)."""
    w = math.exp(v)
    u = ueq + w
    r, rp = _rate(kind, u, p)
    if s >= 0.0:
        return -(r / u) * (s + u), -((rp - r / u) * (s + u) + r)
    return -r, -rp * w


@nb.njit(cache=True)
def _log_rk4(u0, s, t, kind, p, out):
    for i in range(u0.size):
        ueq = max(0.0, -s[i])
        w = u0[i] - ueq
        if w <= 0.0 or t <= 0.0:
            out[i] = u0[i]
            continue
        v = math.log(w)
        rem = t
        for _ in range(10**8):
            if rem <= 0.0 or v < -740.0:
                break
            g1, j1 = _g(kind, p, v, s[i], ueq)
            h = rem
            if abs(j1) * h > 0.01:
                h = 0.01 / abs(j1)
            if abs(g1) * h > 0.05:
                h = 0.05 / abs(g1)
            k2, _ = _g(kind, p, v + 0.5 * h * g1, s[i], ueq)
            k3, _ = _g(kind, p, v + 0.5 * h * k2, s[i], ueq)
            k4, _ = _g(kind, p, v + h * k3, s[i], ueq)
            v += h * (g1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
            rem -= h
        out[i] = min(ueq + math.exp(v), u0[i]) if v >= -740.0 else ueq


def _require_rate(name: str, value, *, allow_inf: bool) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ReproInputError(f"{name} must be a positive number; got {value!r}") from None
    if np.isnan(x) or x <= 0 or (x == inf and not allow_inf):
        raise ReproInputError(f"{name} must be a positive {'number (inf allowed)' if allow_inf else 'finite number'}; got {value!r}")
    return x


@dataclass(frozen=True)
class Reaction:
    """Base class: a transition function r on R with a side; subclasses define ``rho``."""

    side: Side

    def __post_init__(self) -> None:
        require_choice("reaction side", self.side, SIDES)

    @property
    def sigma(self) -> float:
        return -1.0 if self.side == "left" else 1.0

    # -- to be provided by subclasses -------------------------------------------------
    def rho(self, u: np.ndarray) -> np.ndarray:
        """r(sigma u) for u >= 0 (the rate on the reaction's own side)."""
        raise NotImplementedError

    def rho_prime(self, u: np.ndarray) -> np.ndarray:
        """d rho / du for u > 0 (one-sided at 0)."""
        raise NotImplementedError

    def other_side(self, u: np.ndarray) -> np.ndarray:
        """r(-sigma u) for u > 0; zero for an admissible (one-sided) reaction."""
        return np.zeros_like(np.asarray(u, dtype=np.float64))

    @property
    def lipschitz(self) -> float:
        """Global Lipschitz constant of r (inf if there is none)."""
        raise NotImplementedError

    @property
    def bound(self) -> float:
        """sup r (the beta of eq. reacp; inf if r is unbounded)."""
        raise NotImplementedError

    # -- derived ----------------------------------------------------------------------
    def __call__(self, z) -> np.ndarray:
        """r(z), vectorized."""
        z = as_float_array("reaction argument z", z)
        u = np.abs(z)
        own = (self.sigma * z) > 0
        with np.errstate(under="ignore"):
            return np.where(own, self.rho(np.where(own, u, 0.0)), self.other_side(np.where(own, 0.0, u)))

    def other_prime(self, u: np.ndarray) -> np.ndarray:
        """d/du of r(-sigma u) for u > 0 (right derivative at 0); zero for one-sided reactions."""
        return np.zeros_like(np.asarray(u, dtype=np.float64))

    def derivative(self, z: float, direction: float) -> float:
        """One-sided directional derivative lim_{h -> 0+} (r(z + direction h) - r(z)) / h."""
        if direction not in (1, -1):
            raise ReproInputError(f"direction must be +1 or -1; got {direction!r}")
        z = float(z)
        u = np.array([abs(z)])
        if z == 0.0:
            return float(self.rho_prime(u)[0] if direction == self.sigma else self.other_prime(u)[0])
        if self.sigma * z > 0:
            return float(direction * self.sigma * self.rho_prime(u)[0])
        return float(-direction * self.sigma * self.other_prime(u)[0])

    @property
    def at_zero(self) -> float:
        return float(self(np.array([0.0]))[0])

    @property
    def one_sided(self) -> bool:
        """r vanishes at 0 and on the other half-line (the support condition of eq. reacp, up to the dead zone)."""
        return True

    #: code of rho in the compiled flow kernel (0: no kernel), and its parameters
    _KIND = 0
    #: code of the signed formula r(z) in the compiled pair kernel (see ``_signed_rate``)
    _CODE = 0

    def _params(self) -> np.ndarray:
        return np.zeros(3)

    def _signed_params(self) -> np.ndarray:
        """(k, beta, delta, sigma) for the compiled pair kernel."""
        return np.array([getattr(self, "k", 0.0), getattr(self, "beta", 0.0), getattr(self, "delta", 0.0), self.sigma])

    def distance_flow(self, u0: np.ndarray, s: np.ndarray, t: float) -> np.ndarray:
        """Exact flow of (*) over time t from u0 >= max(0, -s); vectorized over nodes.

        Generic one-sided version (compiled): RK4 in v = log(u - u_eq), u_eq = max(0, -s), with
        per-node adaptive substeps h |d(rhs)/dv| <= 0.01 and h |rhs| <= 0.05 (relative errors
        below 1e-8 against a Radau reference).  The right-hand side in v is bounded (rho Lipschitz, rho(0) = 0), every RK4
        stage slope is <= 0 and the weights are positive, so u never increases and never
        reaches u_eq: y_2 cannot cross y^d, whatever the stiffness.
        """
        if not self.one_sided or self._KIND == 0:
            raise ReproInputError(f"{type(self).__name__} is not one-sided; its per-node flow has no exact monotone form")
        u0 = np.ascontiguousarray(u0, dtype=np.float64)
        s = np.ascontiguousarray(np.broadcast_to(s, u0.shape), dtype=np.float64)
        out = np.empty_like(u0)
        _log_rk4(u0, s, float(t), self._KIND, self._params(), out)
        return out

    def describe(self) -> dict:
        """Plain-Python summary (kind, side, Lipschitz constant, bound, one-sidedness, parameters)."""
        return {"kind": type(self).__name__, "side": self.side, "lipschitz": float(self.lipschitz), "bound": float(self.bound),
                "one_sided": bool(self.one_sided), **{k: float(v) for k, v in self.__dict__.items() if k != "side"}}


def _capped_linear(k: float, beta: float, u) -> np.ndarray:
    """min(k u, beta) (finite k)."""
    return np.minimum(k * np.asarray(u, dtype=np.float64), beta)


def _capped_linear_prime(k: float, beta: float, u) -> np.ndarray:
    """d/du min(k u, beta) (finite k; 0 where the cap is active)."""
    return np.where(k * np.asarray(u, dtype=np.float64) < beta, k, 0.0)


@dataclass(frozen=True)
class _GainCap(Reaction):
    """A reaction with a gain k and a cap beta, both positive numbers (``inf`` allowed where
    ``_INF_ALLOWED``); by default Lipschitz with constant k and bounded by beta (eq. reacp)."""

    k: float = 1.0
    beta: float = 1.0

    #: whether k and beta may be infinite
    _INF_ALLOWED = False

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "k", _require_rate("reaction gain k", self.k, allow_inf=self._INF_ALLOWED))
        object.__setattr__(self, "beta", _require_rate("reaction cap beta", self.beta, allow_inf=self._INF_ALLOWED))

    def _params(self) -> np.ndarray:
        return np.array([self.k, self.beta, 0.0])

    @property
    def lipschitz(self) -> float:
        return self.k

    @property
    def bound(self) -> float:
        return self.beta


@dataclass(frozen=True)
class PaperLinear(_GainCap):
    """r(z) = min(k |z|, beta) on the reaction's half-line, 0 elsewhere (eqs. reac/reac2, capped).

    ``beta = inf`` is the paper's literal, unbounded Section V form; ``k = inf`` is the switch
    r = beta on the open half-line (bounded, not continuous: a negative control).
    """

    beta: float = inf

    _CODE = 1
    _INF_ALLOWED = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.k == inf and self.beta == inf:
            raise ReproInputError("k and beta cannot both be infinite")

    def rho(self, u):
        u = np.asarray(u, dtype=np.float64)
        if self.k == inf:
            return np.where(u > 0, self.beta, 0.0)
        return _capped_linear(self.k, self.beta, u)

    def rho_prime(self, u):
        u = np.asarray(u, dtype=np.float64)
        if self.k == inf:
            return np.zeros_like(u)
        return _capped_linear_prime(self.k, self.beta, u)

    @property
    def cap(self) -> float:
        """|z| above which the cap beta is active (beta / k)."""
        return self.beta / self.k

    def distance_flow(self, u0, s, t):
        """Closed form of (*) for rho(u) = min(k u, beta).

        Capped phase (k u > beta): u' = -beta (s + u), so s + u decays like e^{-beta t} until u
        reaches beta/k.  Linear phase: u' = -k u (s + u), a Bernoulli equation with
        u(t) = u_b e^{-x} / (1 + k u_b t phi(x)), x = k s t, phi(x) = (1 - e^{-x})/x
        (for s < 0 the equivalent u_b / (e^{x} + k u_b t (e^{x} - 1)/x)).
        """
        u0 = np.asarray(u0, dtype=np.float64)
        s = np.asarray(s, dtype=np.float64)
        t = float(t)
        if t <= 0:
            return u0.copy()
        b, k = self.beta, self.k
        with np.errstate(under="ignore", over="ignore"):
            if k == inf:
                return np.minimum(np.maximum((s + u0) * np.exp(-b * t) - s, 0.0), u0)
            uc = b / k
            capped = u0 > uc
            ub = np.where(capped, uc, u0)
            tau = np.full(u0.shape, t)
            out = np.empty_like(u0)
            if np.any(capped):
                y = s + u0
                reach = s + uc > 0
                ratio = np.where(capped & reach, y / np.where(reach, s + uc, 1.0), 1.0)
                tA = np.where(reach, np.log(np.maximum(ratio, 1.0)) / b, inf)
                inA = capped & (t <= tA)
                out[inA] = (y[inA] * np.exp(-b * t)) - s[inA]
                tau = np.where(capped, np.maximum(t - np.where(np.isfinite(tA), tA, 0.0), 0.0), tau)
            else:
                inA = np.zeros(u0.shape, bool)
            B = ~inA
            sb, ubb, tb = s[B], ub[B], tau[B]
            x = k * sb * tb
            pos = sb >= 0
            xs = np.where(x == 0, 1.0, x)
            phi_pos = np.where(x == 0, 1.0, -np.expm1(-np.where(pos, x, 0.0)) / xs)
            psi_neg = np.where(x == 0, 1.0, np.expm1(np.where(pos, 0.0, x)) / xs)
            u_pos = ubb * np.exp(-np.where(pos, x, 0.0)) / (1.0 + k * ubb * tb * phi_pos)
            u_neg = ubb / (np.exp(np.where(pos, 0.0, x)) + k * ubb * tb * psi_neg)
            out[B] = np.where(pos, u_pos, u_neg)
        return np.minimum(np.maximum(out, np.maximum(0.0, -s)), u0)


@dataclass(frozen=True)
class SmoothSaturating(_GainCap):
    """r(z) = beta (1 - exp(-k z^2 / beta)) on the half-line: smooth, r'(0) = 0, r ~ k z^2 near 0.

    Bounded by beta, Lipschitz with constant sqrt(2 k beta / e).
    """

    _CODE = 2

    def rho(self, u):
        u = np.asarray(u, dtype=np.float64)
        with np.errstate(under="ignore"):
            return -self.beta * np.expm1(-self.k * u * u / self.beta)

    def rho_prime(self, u):
        u = np.asarray(u, dtype=np.float64)
        with np.errstate(under="ignore"):
            return 2.0 * self.k * u * np.exp(-self.k * u * u / self.beta)

    _KIND = 1

    @property
    def lipschitz(self) -> float:
        return sqrt(2.0 * self.k * self.beta / e)


@dataclass(frozen=True)
class ShiftedLinear(_GainCap):
    """r(z) = min(k max(sigma z - delta, 0), beta): support sigma z >= delta.

    delta > 0 is a dead zone (r vanishes on (0, delta), so y_2 stops short of y^d);
    delta < 0 spills the support over 0 onto the other side (r(0) = k |delta| > 0).
    Both violate supp r_2 = [0, inf) (negative controls).
    """

    delta: float = 0.0

    _CODE = 3

    def __post_init__(self) -> None:
        super().__post_init__()
        try:
            delta = float(self.delta)
        except (TypeError, ValueError):
            raise ReproInputError(f"delta must be a number; got {self.delta!r}") from None
        if not isfinite(delta):
            raise ReproInputError(f"delta must be finite; got {self.delta!r}")
        object.__setattr__(self, "delta", delta)

    def rho(self, u):
        return np.minimum(self.k * np.maximum(np.asarray(u, dtype=np.float64) - self.delta, 0.0), self.beta)

    def rho_prime(self, u):
        v = self.k * (np.asarray(u, dtype=np.float64) - self.delta)
        return np.where((v > 0) & (v < self.beta), self.k, 0.0)

    def other_side(self, u):
        return np.minimum(self.k * np.maximum(-np.asarray(u, dtype=np.float64) - self.delta, 0.0), self.beta)

    def other_prime(self, u):
        v = self.k * (-np.asarray(u, dtype=np.float64) - self.delta)
        return np.where((v > 0) & (v < self.beta), -self.k, 0.0)

    def distance_flow(self, u0, s, t):
        """Closed form for delta >= 0: w = u - delta solves the PaperLinear flow with s + delta."""
        if not self.one_sided:
            raise ReproInputError("a support spilling over 0 (delta < 0) is not one-sided; its per-node flow has no exact monotone form")
        u0 = np.asarray(u0, dtype=np.float64)
        s = np.asarray(s, dtype=np.float64)
        out = u0.copy()
        act = u0 > self.delta
        out[act] = self.delta + PaperLinear(self.side, self.k, self.beta).distance_flow(u0[act] - self.delta, s[act] + self.delta, t)
        return out

    @property
    def one_sided(self) -> bool:
        return self.delta >= 0


@dataclass(frozen=True)
class TwoSided(_GainCap):
    """r(z) = min(k |z|, beta) for every z: supported on both sides (a negative control)."""

    _CODE = 4

    def rho(self, u):
        return _capped_linear(self.k, self.beta, u)

    def rho_prime(self, u):
        return _capped_linear_prime(self.k, self.beta, u)

    def other_side(self, u):
        return self.rho(u)

    def other_prime(self, u):
        return self.rho_prime(u)

    @property
    def one_sided(self) -> bool:
        return False


@dataclass(frozen=True)
class SquareRoot(_GainCap):
    """r(z) = min(k sqrt|z|, beta) on the half-line: bounded, one-sided, but not Lipschitz at 0."""

    _CODE = 5

    def rho(self, u):
        return np.minimum(self.k * np.sqrt(np.asarray(u, dtype=np.float64)), self.beta)

    def rho_prime(self, u):
        u = np.asarray(u, dtype=np.float64)
        with np.errstate(divide="ignore"):
            return np.where(self.k * np.sqrt(u) < self.beta, 0.5 * self.k / np.sqrt(np.maximum(u, 1e-300)), 0.0)

    _KIND = 3

    @property
    def lipschitz(self) -> float:
        return inf


@dataclass(frozen=True)
class ConstantRate(Reaction):
    """r(z) = rate for every z: the open-loop switching of eq. vecpdeini with constant q_i
    (no feedback; a negative control whose equilibrium is not (0, y^d))."""

    _CODE = 6
    rate: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "rate", _require_rate("switching rate", self.rate, allow_inf=False))

    def rho(self, u):
        return np.full(np.shape(u), self.rate)

    def rho_prime(self, u):
        return np.zeros(np.shape(u))

    def other_side(self, u):
        return np.full(np.shape(u), self.rate)

    @property
    def one_sided(self) -> bool:
        return False

    @property
    def lipschitz(self) -> float:
        return 0.0

    @property
    def bound(self) -> float:
        return self.rate

    def _signed_params(self) -> np.ndarray:
        return np.array([0.0, self.rate, 0.0, self.sigma])


def dead_zone(side: Side, k: float, beta: float, delta: float) -> ShiftedLinear:
    """r = min(k max(|z| - delta, 0), beta) on the half-line, delta > 0 (a negative control)."""
    if not delta > 0:
        raise ReproInputError(f"a dead zone needs delta > 0; got {delta!r}")
    return ShiftedLinear(side, k, beta, delta)


@nb.njit(cache=True)
def _signed_rate(code, z, p):
    """r(z) of the compiled formulas: 1 PaperLinear, 2 SmoothSaturating, 3 ShiftedLinear,
    4 TwoSided, 5 SquareRoot, 6 ConstantRate; p = (k, beta, delta, sigma)."""
    k, beta, delta, sigma = p[0], p[1], p[2], p[3]
    v = sigma * z
    if code == 3:
        return min(k * max(v - delta, 0.0), beta)
    if code == 4:
        return min(k * abs(z), beta)
    if code == 6:
        return beta
    if v <= 0.0:
        return 0.0
    if code == 1:
        return min(k * v, beta)
    if code == 2:
        return -beta * math.expm1(-k * v * v / beta)
    return min(k * math.sqrt(v), beta)


@nb.njit(cache=True, inline="always")
def _pair_rhs(v, yd, m, c1, p1, c2, p2):
    """y_2' = r_1(y_2 - y^d)(m - y_2) - r_2(y_2 - y^d) y_2 at one node."""
    return _signed_rate(c1, v - yd, p1) * (m - v) - _signed_rate(c2, v - yd, p2) * v


#: Dormand-Prince 5(4) tableau (Hairer, Norsett, Wanner I, Table 5.2): nodes, stages, 5th-order
#: weights (the 7th stage is FSAL) and the error weights b - b*
_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_DP_A = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                  [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
                  [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
                  [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
                  [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
                  [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
                  [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]])
_DP_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
#: the pair kernel's tolerances: relative, and absolute per unit of m + |y^d| + 1
PAIR_RTOL, PAIR_ATOL = 1e-10, 1e-13


@nb.njit(cache=True)
def _pair_dopri(y1, y2, yd, t, c1, p1, c2, p2, lam, out2):
    """Per-node adaptive Dormand-Prince 5(4) for y_2' = r_1(y_2 - y^d)(m - y_2) - r_2(y_2 - y^d) y_2,
    m = y_1 + y_2, to relative error PAIR_RTOL per step (first step h lam_i (m_i + |y^d_i| + 1) = 0.05)."""
    a, e = _DP_A, _DP_E
    kk = np.empty(7)
    for i in range(y2.size):
        m, d, v = y1[i] + y2[i], yd[i], y2[i]
        scale = m + abs(d) + 1.0
        h = min(t, 0.05 / (lam * scale))
        s = 0.0
        kk[0] = _pair_rhs(v, d, m, c1, p1, c2, p2)
        for _ in range(10**7):
            if s >= t:
                break
            h = min(h, t - s)
            for j in range(1, 7):
                w = v
                for q in range(j):
                    w += h * a[j, q] * kk[q]
                kk[j] = _pair_rhs(w, d, m, c1, p1, c2, p2)
            vn = w  # the 7th stage's argument is the 5th-order solution (FSAL)
            err = 0.0
            for q in range(7):
                err += e[q] * kk[q]
            err = abs(h * err) / (PAIR_ATOL * scale + PAIR_RTOL * max(abs(v), abs(vn)))
            if err <= 1.0:
                s += h
                v = vn
                kk[0] = kk[6]
            h *= min(5.0, max(0.2, 0.9 * err ** -0.2)) if err > 0.0 else 5.0
        out2[i] = v


def pair_flow(r1: Reaction, r2: Reaction, y1: np.ndarray, y2: np.ndarray, yd: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The per-node reaction for any pair r_1, r_2 (no monotonicity or sign guarantee): adaptive
    Dormand-Prince 5(4) on y_2 with y_1 + y_2 fixed at each node.  Used for pairs that are not
    one-sided (controls)."""
    if r1._CODE == 0 or r2._CODE == 0:
        raise ReproInputError("this reaction has no compiled formula")
    lip = min(r1.lipschitz, 1e12) + min(r2.lipschitz, 1e12)
    lam = lip + (r1.bound + r2.bound) / max(1.0, float(np.max(y1 + y2)))
    out2 = np.empty_like(y2)
    y1c, y2c, ydc = (np.ascontiguousarray(a, dtype=np.float64) for a in (y1, y2, yd))
    _pair_dopri(y1c, y2c, ydc, float(t), r1._CODE, r1._signed_params(), r2._CODE, r2._signed_params(), float(lam), out2)
    return y1c + y2c - out2, out2


@dataclass(frozen=True)
class Admissibility:
    """Measured properties of a reaction against eq. reacp (all figures from sampling r)."""

    bound: float  # sup of r over the sample
    lipschitz: float  # largest difference quotient over the sample
    other_side: float  # sup of r on the other open half-line (must be 0)
    at_zero: float  # r(0) (must be 0)
    min_inside: float  # min of r on the own side over [z_min, z_max] away from 0 (must be > 0)
    negative: float  # -min r (must be <= 0)

    def violations(self, beta: float, lip: float) -> dict[str, float]:
        """Positive numbers measure how far each property of eq. reacp is violated."""
        return {
            "bounded": max(self.bound - beta, 0.0) / beta,
            "lipschitz": max(self.lipschitz - lip, 0.0) / lip,
            "support_other_side": self.other_side / beta,
            "support_at_zero": self.at_zero / beta,
            "support_own_side": max(-self.min_inside, 0.0) + (1.0 if self.min_inside <= 0 else 0.0),
            "nonnegative": max(self.negative, 0.0) / beta,
        }


def measure_admissibility(r: Reaction, zmax: float, n: int = 20001) -> Admissibility:
    """Sample r on [-zmax, zmax] (plus points near 0) and measure the properties of eq. reacp."""
    z = np.unique(np.concatenate([np.linspace(-zmax, zmax, n), np.geomspace(1e-9, zmax, 400), -np.geomspace(1e-9, zmax, 400), [0.0]]))
    v = r(z)
    dq = np.abs(np.diff(v)) / np.diff(z)
    own = r.sigma * z > 0
    inside = own & (np.abs(z) >= 1e-9)
    return Admissibility(bound=float(v.max()), lipschitz=float(dq.max()), other_side=float(v[(~own) & (z != 0)].max()),
                         at_zero=float(v[z == 0][0]), min_inside=float(v[inside].min()), negative=float(-v.min()))
