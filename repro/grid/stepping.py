"""Time stepping for y_t = -A y that keeps the exact discrete properties.

* ``exp_step`` applies T(t) = exp(-t A) by uniformization (Jensen's method):
  exp(-tA) = sum_k Poisson(k; q t) P^k with P = I - A/q >= 0 entrywise for q >= max A_ii.
  Every term is nonnegative, so positivity is exact (not merely to rounding), mass is kept to
  rounding (1^T W P = 1^T W), and the Poisson tail is truncated below ``tol``.
  ``method="expm_multiply"`` uses scipy's truncated Taylor scheme instead (:func:`expm_action`:
  scipy's result bit for bit, its loop compiled, as is the uniformization loop).  Both cost about
  q t products with the matrix; a step above :data:`MAX_WORK` matrix-entry updates (about a
  minute) is refused with a one-line error rather than left to run for hours.
* ``ImplicitEuler`` solves (I + dt A) y^{n+1} = y^n.  With z = a y this is the SPD system
  (W/a + dt L) z = W y^n, solved by preconditioned CG (Jacobi or smoothed-aggregation AMG):
  no dense or LU route, so it scales to 10^6 nodes.  I + dt A is an M-matrix, hence positive;
  mass is kept to the solver's tolerance (rtol 1e-14 by default).
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import lru_cache
from math import log, sqrt

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla
from scipy.special import gammaln

from ..errors import (
    ReproInputError,
    as_float_array,
    require_choice,
    require_nonnegative_scalar,
    require_positive_scalar,
    require_steps,
    require_time_steps,
)
from ..progress import progress_bar
from .kernels import PARALLEL_MIN_NNZ, CSRMatVec, SlicedRows, _poisson_series, _taylor_series
from .operator import GeneratorA

#: largest q*t handled in one uniformization block (keeps Poisson weights well inside float range)
_BLOCK = 400.0
#: largest step, in matrix-entry updates (products with P times its stored entries), that exp_step takes
MAX_WORK = 2e10
#: steps of at least this many entry updates (about ten seconds on one core) show a progress bar
PROGRESS_WORK = 5e9


@lru_cache(maxsize=2**12)
def _poisson_weights(lam: float, tol: float) -> np.ndarray:
    """Poisson(lam) probabilities for k = 0..K, with the tail beyond K below ``tol`` (cached, read-only)."""
    kmax = int(lam + 10.0 * sqrt(lam + 1.0) + 30)
    k = np.arange(kmax + 1)
    logp = -lam + k * log(lam) - gammaln(k + 1.0)
    with np.errstate(under="ignore"):
        p = np.exp(logp)
    tail = 1.0 - np.cumsum(p)
    cut = int(np.searchsorted(-tail, -tol)) if np.any(tail < tol) else kmax
    p.flags.writeable = False
    return p[: cut + 1]


def _uniformized(op: GeneratorA) -> tuple[float, CSRMatVec]:
    """(q, P = I - A/q) for the operator, built once and kept on it."""
    cached = op.__dict__.get("_uniformized")
    if cached is None:
        q = op.rate * (1.0 + 1e-12)
        P = (sps.identity(op.graph.n, format="csr") - op.matrix / q).tocsr()
        P.data[P.data < 0] = 0.0  # structurally nonnegative; clear rounding-level negatives
        cached = (q, CSRMatVec(P))
        op.__dict__["_uniformized"] = cached
    return cached


def _blocks(qt: float) -> int:
    """Number of uniformization blocks for the Poisson rate q t."""
    return max(1, int(np.ceil(qt / _BLOCK)))


def _products(qt: float) -> float:
    """Products with P of a uniformization step of Poisson rate q t (an upper bound)."""
    nblocks = _blocks(qt)
    lam = qt / nblocks
    return nblocks * (lam + 10.0 * sqrt(lam + 1.0) + 30.0)


def exp_step(op: GeneratorA, y: np.ndarray, t: float, method: str = "uniformization", tol: float = 1e-16,
             progress: bool | None = None) -> np.ndarray:
    """T(t) y = exp(-t A_a^b) y for t >= 0; a step costing more than MAX_WORK entry updates is refused.

    ``progress=None`` shows a bar of the products with the matrix when the step costs at least
    PROGRESS_WORK entry updates (about ten seconds), True always, False never."""
    require_choice("exponential method", method, ("uniformization", "expm_multiply"))
    y = as_float_array("y", y, (op.graph.n,))
    t = require_nonnegative_scalar("time t", t)
    tol = require_positive_scalar("Poisson tail tolerance tol", tol)
    if t == 0.0 or op.rate == 0.0:
        return y.copy()
    products = _products(op.rate * t)
    work = products * (op.matrix.nnz + op.graph.n)
    if work > MAX_WORK:
        raise ReproInputError(
            f"exp_step t = {t:g} needs about {products:.3g} products with the {op.graph.n}-node matrix (q t = "
            f"{op.rate * t:.3g}), above the bound MAX_WORK = {MAX_WORK:.3g} entry updates; take t below "
            f"{t * MAX_WORK / work:.3g}, or use the equilibrium, which T(t) y approaches as exp(-lambda_1 t) (thm:stablin)")
    A = op.matrix
    if method == "expm_multiply":
        with np.errstate(under="ignore"):
            return expm_action(-A, y, t)
    q, matvec = _uniformized(op)
    nblocks = _blocks(q * t)
    weights = _poisson_weights(q * t / nblocks, tol / nblocks)
    if matvec.nnz < PARALLEL_MIN_NNZ:  # the loop below in one compiled call, bit for bit
        out = _poisson_series(*matvec.sliced.arrays(), y, weights, nblocks)
        if np.isfinite(out).all():
            return out  # else the loop below raises where numpy's floating-point checks say
    out = y.copy()
    term, nxt = np.empty_like(y), np.empty_like(y)
    show = work >= PROGRESS_WORK if progress is None else bool(progress)
    with progress_bar(nblocks * (weights.size - 1), "exp_step products", show, unit="product") as bar, \
            np.errstate(under="ignore"):  # far tails of a spreading density underflow harmlessly
        for _ in range(nblocks):
            term[:] = out
            out *= weights[0]
            for k, wk in enumerate(weights[1:]):
                matvec(term, nxt)
                term, nxt = nxt, term
                out += wk * term
                if k % 64 == 63:
                    bar.update(64)
            bar.update((weights.size - 1) % 64)
    return out


def expm_action(A: sps.spmatrix, b: np.ndarray, t: float = 1.0) -> np.ndarray:
    """exp(t A) b for a sparse A and a vector b: scipy's ``expm_multiply`` (its choice of the Taylor
    degree m* and of the steps s, then its Taylor loop, compiled).

    The norms that choice reads (the exact 1-norm of S = A - mu I, mu = trace(A) / n, and estimates of
    the 1-norms of the powers of S) are computed once per matrix (:func:`_shifted`) and scaled by t,
    as scipy's ``expm_multiply`` does itself over a grid of times; so a sequence of steps with one
    matrix estimates them once.  The first call for a matrix at t = 1 gives
    ``scipy.sparse.linalg.expm_multiply(A, b)`` bit for bit (scipy's norm estimates draw from numpy's
    global stream, as they do in scipy).
    """
    b = np.asarray(b)
    t = float(t)
    plain = sps.issparse(A) and A.format == "csr" and A.dtype == np.float64 and b.ndim == 1 and b.dtype == np.float64
    if _SCIPY_EXPM is None or not plain:
        return spla.expm_multiply(t * A, b)
    fragment = _SCIPY_EXPM[4]
    state = np.random.get_state()  # scipy's norm estimates draw from the global stream
    tol = 2.0**-53
    S, sliced, mu, norm, estimates = _shifted(A)
    _, _, _, NormInfo, _ = _SCIPY_EXPM
    info = NormInfo(S, A_1_norm=norm, ell=2)
    info._d = estimates  # this matrix's estimates of ||S^p||^(1/p), shared by every call (scale 1)
    info.set_scale(t)
    m_star, s = (0, 1) if info.onenorm() == 0 else fragment(info, 1, tol, ell=2)
    eta = np.exp(t * mu / float(s))
    ptr, width, indices, data, rows = sliced.arrays()
    F = _taylor_series(ptr, width, indices, t * data, rows, b, int(m_star), int(s), float(eta), tol)  # exact at t = 1
    if np.isfinite(F).all():
        return F
    np.random.set_state(state)  # scipy's own run, with its floating-point errors, from the same stream
    return spla.expm_multiply(t * A, b)


#: matrices whose shifted form and norms :func:`_shifted` keeps (least recently used dropped first)
_SHIFTED_KEEP = 64
_shifted_cache: OrderedDict[bytes, tuple[sps.csr_matrix, SlicedRows, float, float, dict[int, float]]] = OrderedDict()
_shifted_lock = threading.Lock()


def _shifted(A: sps.csr_matrix) -> tuple[sps.csr_matrix, SlicedRows, float, float, dict[int, float]]:
    """(S = A - mu I, S in sliced layout, mu = trace(A) / n, the exact 1-norm of S, the estimates of
    ||S^p||^(1/p) found so far), kept per matrix content (its shape and CSR arrays hashed), so that an equal matrix built
    again is found too.  Each call of :func:`expm_action` scales them in a norm information of its
    own, so calls from several threads do not disturb each other's scale."""
    h = hashlib.blake2b(repr((A.shape, A.data.dtype, A.indices.dtype)).encode(), digest_size=20)
    for arr in (A.indptr, A.indices, A.data):
        h.update(np.ascontiguousarray(arr).tobytes())
    key = h.digest()
    with _shifted_lock:
        hit = _shifted_cache.get(key)
        if hit is not None:
            _shifted_cache.move_to_end(key)
            return hit
    ident_like, trace, one_norm, _, _ = _SCIPY_EXPM
    mu = trace(A) / float(A.shape[0])
    S = (A - mu * ident_like(A)).tocsr()
    made: tuple[sps.csr_matrix, SlicedRows, float, float, dict[int, float]] = (S, SlicedRows(S), mu,
                                                                             float(one_norm(S)), {})
    with _shifted_lock:
        _shifted_cache[key] = made
        while len(_shifted_cache) > _SHIFTED_KEEP:
            _shifted_cache.popitem(last=False)
    return made


def _scipy_expm_parts():
    """The parts of scipy's ``expm_multiply`` that :func:`expm_action` reuses (None if not found)."""
    try:
        from scipy.sparse.linalg._expm_multiply import (
            LazyOperatorNormInfo,
            _exact_1_norm,
            _fragment_3_1,
            _ident_like,
            _trace,
        )
    except ImportError:
        return None
    return _ident_like, _trace, _exact_1_norm, LazyOperatorNormInfo, _fragment_3_1


_SCIPY_EXPM = _scipy_expm_parts()


@dataclass
class ImplicitEuler:
    """Backward Euler for y_t = -A y: (W/a + dt L) (a y^{n+1}) = W y^n, by preconditioned CG."""

    op: GeneratorA
    dt: float
    solver: str = "cg"
    rtol: float = 1e-14
    maxiter: int = 10_000
    iterations: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.dt = require_positive_scalar("dt", self.dt)
        require_choice("linear solver", self.solver, ("cg", "amg"))
        L, m = self.op.pencil()
        self._M = (sps.diags(m) + self.dt * L).tocsr()
        if self.solver == "amg":
            import pyamg

            self._prec = pyamg.smoothed_aggregation_solver(self._M, symmetry="symmetric").aspreconditioner()
        else:
            self._prec = sps.diags(1.0 / self._M.diagonal())

    def step(self, y: np.ndarray) -> np.ndarray:
        rhs = self.op.graph.w * y
        z0 = y * self.op.a
        count = [0]

        def cb(_):
            count[0] += 1

        z, info = spla.cg(self._M, rhs, x0=z0, rtol=self.rtol, atol=0.0, maxiter=self.maxiter, M=self._prec, callback=cb)
        if info != 0:
            raise RuntimeError(f"CG did not reach rtol={self.rtol} in {self.maxiter} iterations (info={info})")
        self.iterations.append(count[0])
        return z / self.op.a

    def advance(self, y: np.ndarray, t: float) -> np.ndarray:
        t = require_nonnegative_scalar("time t", t)
        require_time_steps(f"ImplicitEuler.advance: t = {t:g} with dt = {self.dt:g}", t / self.dt, "take a larger dt")
        require_steps(f"ImplicitEuler.advance: t = {t:g} with dt = {self.dt:g} on {self.op.graph.n} nodes",
                      t / self.dt * self.op.graph.n, "take a larger dt", unit="node-steps")
        y = as_float_array("y", y, (self.op.graph.n,))
        nsteps = int(round(t / self.dt))
        if nsteps < 0 or abs(nsteps * self.dt - t) > 1e-9 * max(1.0, t):
            raise ReproInputError(f"t = {t} is not a whole number of steps dt = {self.dt}")
        for _ in range(nsteps):
            y = self.step(y)
        return y
