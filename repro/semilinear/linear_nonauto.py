"""The non-autonomous linear systems of Section IV and the Picard map of the existence proof.

* lem:linfbnd (eq. vareq1): for given a_1, a_2 >= 0,

      (y_1)_t = -A y_1 - a_1 y_1 + a_2 y_2,    (y_2)_t = a_1 y_1 - a_2 y_2.

  With coefficients constant on the pieces [t_j, t_{j+1}) of a partition (the lemma on
  piecewise-constant coefficients), the solution is the product of the semigroups
  T^{C_j}(t_{j+1} - t_j) with C_j = -bA + B_j, applied exactly on each piece.
* lem:postimvar, thm:cmppi, thm:poslo: e_t = -A e - a e + f, solved the same way with the
  source carried by one extra, constant, state (the generator [[-A - a, f], [0, 0]]).
* The Picard map Gamma of the global-existence theorem (eq. eq12): Gamma(v) solves eq. vareq1
  with a_i = F_i(v_2); its fixed point is the mild solution.

Each piece is propagated by :func:`repro.grid.stepping.exp_step`: ``"uniformization"`` (exact
positivity; needs a Metzler generator, i.e. a_i >= 0 and f >= 0) or ``"expm_multiply"``
(scipy's Taylor scheme, which builds no positivity in; used when a check must not assume it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sps

from ..errors import ReproInputError, as_float_array, require_choice, require_count, require_positive_scalar
from ..grid.norms import sup_norm
from ..grid.operator import GeneratorA
from ..grid.stepping import exp_step
from ..timegrid import time_grid
from .model import ClosedLoop

METHODS = ("uniformization", "expm_multiply")


@dataclass(frozen=True)
class PiecewiseConstant:
    """A node field a(x, t) = values[j] for t in [knots[j], knots[j+1]); knots[0] = 0."""

    knots: np.ndarray
    values: np.ndarray
    nonnegative: bool = True

    def __post_init__(self) -> None:
        k = time_grid(self.knots, "knots", strict=True, start=0.0, min_size=2)
        v = as_float_array("piecewise values", self.values)
        if v.ndim != 2 or v.shape[0] != k.size - 1:
            raise ReproInputError(f"values must have shape ({k.size - 1}, n); got {v.shape}")
        if self.nonnegative and v.min() < 0:
            raise ReproInputError(f"coefficients must be nonnegative; minimum is {v.min():.6g}")
        object.__setattr__(self, "knots", k)
        object.__setattr__(self, "values", v)

    @property
    def T(self) -> float:
        return float(self.knots[-1])

    @property
    def sup(self) -> float:
        """sup_t ||a(t)||_inf."""
        return float(np.abs(self.values).max())

    def at(self, t: float) -> np.ndarray:
        j = int(np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, self.values.shape[0] - 1))
        return self.values[j]

    @classmethod
    def from_function(cls, fn: Callable[[float], np.ndarray], T: float, pieces: int, n: int,
                      rule: str = "average", nonnegative: bool = True) -> "PiecewiseConstant":
        """Piecewise-constant approximation of a(x, t) = fn(t) on ``pieces`` equal pieces of [0, T].

        ``rule="average"``: the mean over each piece (4-point Gauss-Legendre), the L^2(0,T)
        projection used in the proof of lem:linfbnd; ``"midpoint"``, ``"left"``: point samples.
        """
        T = require_positive_scalar("T", T)
        pieces = require_count("pieces", pieces)
        require_choice("approximation rule", rule, ("average", "midpoint", "left"))
        knots = np.linspace(0.0, T, pieces + 1)
        vals = np.empty((pieces, n))
        if rule == "average":
            x, wq = np.polynomial.legendre.leggauss(4)
        for j in range(pieces):
            a, b = knots[j], knots[j + 1]
            if rule == "average":
                vals[j] = sum(0.5 * wk * as_float_array("a(t)", fn(0.5 * (a + b) + 0.5 * (b - a) * xk), (n,)) for xk, wk in zip(x, wq))
            else:
                vals[j] = as_float_array("a(t)", fn(0.5 * (a + b) if rule == "midpoint" else a), (n,))
        return cls(knots, vals, nonnegative)


@dataclass(frozen=True)
class _Nodes:
    n: int


@dataclass(frozen=True)
class _Generator:
    """The part of the GeneratorA interface that exp_step uses, for a generator -matrix."""

    graph: _Nodes
    matrix: sps.csr_matrix
    rate: float


def _propagate(M: sps.csr_matrix, y: np.ndarray, t: float, method: str) -> np.ndarray:
    """exp(t M) y by exp_step; uniformization requires M Metzler (off-diagonals >= 0)."""
    if method == "uniformization":
        off = M.indices != np.repeat(np.arange(M.shape[0]), np.diff(M.indptr))
        if np.any(M.data[off] < 0):
            raise ReproInputError("uniformization needs a Metzler generator (nonnegative rates and sources); use method='expm_multiply'")
    A = (-M).tocsr()
    A.sort_indices()
    return exp_step(_Generator(_Nodes(M.shape[0]), A, float(max(A.diagonal().max(), 0.0))), y, t, method=method)


def _bordered(X: sps.csr_matrix, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, size: int) -> sps.csr_matrix:
    """The size x size CSR matrix with X in its top-left corner and the entries (rows, cols, vals)
    (sorted by row, then column; each to the right of X's columns in its row), zeros dropped:
    what ``sps.bmat`` gives for these blocks, entry for entry, without its COO round trip."""
    keep = vals != 0
    rows, cols, vals = rows[keep], cols[keep], vals[keep]
    lens = np.zeros(size, dtype=np.int64)
    lens[: X.shape[0]] = np.diff(X.indptr)
    indptr = np.zeros(size + 1, dtype=np.int64)
    np.cumsum(lens + np.bincount(rows, minlength=size), out=indptr[1:])
    idx = np.int32 if max(size, int(indptr[-1])) < 2**31 else np.int64
    indices, data = np.empty(indptr[-1], dtype=idx), np.empty(indptr[-1])
    xrows = np.repeat(np.arange(X.shape[0]), lens[: X.shape[0]])
    at = indptr[xrows] + np.arange(X.nnz) - X.indptr[xrows]
    indices[at], data[at] = X.indices, X.data
    at = indptr[rows] + lens[rows] + np.arange(rows.size) - np.searchsorted(rows, rows)
    indices[at], data[at] = cols, vals
    return sps.csr_matrix((data, indices, indptr.astype(idx)), shape=(size, size))


def _minus_a(op: GeneratorA, a: np.ndarray) -> sps.csr_matrix:
    """-A - diag(a) (canonical CSR)."""
    X = (-op.matrix - sps.diags(a)).tocsr()
    X.sum_duplicates()
    return X


def coupled_generator(op: GeneratorA, a1: np.ndarray, a2: np.ndarray) -> sps.csr_matrix:
    """C = -bA + B of lem:Linffbnd as a 2n x 2n matrix: [[-A - a_1, a_2], [a_1, -a_2]]."""
    n = op.graph.n
    i = np.arange(n)
    rows = np.concatenate([i, np.repeat(n + i, 2)])
    cols = np.concatenate([n + i, np.stack([i, n + i], axis=1).ravel()])
    vals = np.concatenate([a2, np.stack([a1, -a2], axis=1).ravel()])
    return _bordered(_minus_a(op, a1), rows, cols, vals, 2 * n)


def forced_generator(op: GeneratorA, a: np.ndarray, f: np.ndarray) -> sps.csr_matrix:
    """[[-A - a, f], [0, 0]] on (e, 1): e_t = -A e - a e + f (lem:postimvar)."""
    n = op.graph.n
    i = np.arange(n)
    return _bordered(_minus_a(op, a), i, np.full(n, n), np.asarray(f, dtype=np.float64), n + 1)


def _breaks(knots: np.ndarray, times: np.ndarray) -> np.ndarray:
    if times[-1] > knots[-1] * (1 + 1e-12) or times[0] < 0:
        raise ReproInputError(f"record times must lie in [0, {knots[-1]}]")
    return np.unique(np.concatenate([knots[knots <= times[-1]], times]))


def _times(times, name: str = "times", **rules) -> np.ndarray:
    return time_grid(times, name, strict=True, nonnegative=False, **rules)


def solve_coupled(op: GeneratorA, a1: PiecewiseConstant, a2: PiecewiseConstant, y1_0, y2_0, times,
                  method: str = "uniformization") -> tuple[np.ndarray, np.ndarray]:
    """eq. vareq1 with piecewise-constant a_1, a_2: (y1, y2) at ``times`` (arrays (k, n))."""
    require_choice("propagation method", method, METHODS)
    n = op.graph.n
    if not np.array_equal(a1.knots, a2.knots) or a1.values.shape[1] != n or a2.values.shape[1] != n:
        raise ReproInputError("a_1 and a_2 must share their knots and have one value per node")
    y = np.concatenate([as_float_array("y1_0", y1_0, (n,)), as_float_array("y2_0", y2_0, (n,))])
    ts = _times(times)
    now, out, cache = 0.0, [], {}
    for b in _breaks(a1.knots, ts):
        if b > now:
            j = int(np.clip(np.searchsorted(a1.knots, now, side="right") - 1, 0, a1.values.shape[0] - 1))
            if j not in cache:
                cache = {j: coupled_generator(op, a1.values[j], a2.values[j])}
            y = _propagate(cache[j], y, b - now, method)
            now = float(b)
        if np.any(np.isclose(ts, b, rtol=0, atol=1e-14 * max(1.0, b))):
            out.append(y.copy())
    Y = np.array(out)
    return Y[:, :n], Y[:, n:]


def solve_forced(op: GeneratorA, a: PiecewiseConstant, f: PiecewiseConstant, y0, times,
                 method: str = "uniformization") -> np.ndarray:
    """y_t = -A y - a y + f from y0 (the equation of lem:postimvar and thm:cmppi): y at ``times``."""
    require_choice("propagation method", method, METHODS)
    n = op.graph.n
    if not np.array_equal(a.knots, f.knots) or a.values.shape[1] != n or f.values.shape[1] != n:
        raise ReproInputError("a and f must share their knots and have one value per node")
    y = np.concatenate([as_float_array("y0", y0, (n,)), [1.0]])
    ts = _times(times)
    now, out = 0.0, []
    for b in _breaks(a.knots, ts):
        if b > now:
            j = int(np.clip(np.searchsorted(a.knots, now, side="right") - 1, 0, a.values.shape[0] - 1))
            y = _propagate(forced_generator(op, a.values[j], f.values[j]), y, b - now, method)
            y[-1] = 1.0
            now = float(b)
        if np.any(np.isclose(ts, b, rtol=0, atol=1e-14 * max(1.0, b))):
            out.append(y[:n].copy())
    return np.array(out)


def picard_map(model: ClosedLoop, y1_0, y2_0, t_grid, v2: np.ndarray,
               method: str = "uniformization") -> tuple[np.ndarray, np.ndarray]:
    """Gamma(v) of eq. eq12 on a time grid: eq. vareq1 with a_i = F_i(v_2) on each piece.

    On [t_j, t_{j+1}) the coefficient is F_i at the piece's mean (v_2(t_j) + v_2(t_{j+1}))/2, so
    the fixed point of this discrete Gamma is a second-order (exponential midpoint) solution.
    Only v_2 enters Gamma; returns (tilde v_1, tilde v_2) at the grid times.
    """
    tg = _times(t_grid, "the Picard time grid", start=0.0, min_size=2)
    v2 = as_float_array("v_2", v2, (tg.size, model.n))
    mid = 0.5 * (v2[1:] + v2[:-1])
    a1 = PiecewiseConstant(tg, np.array([model.F1(m) for m in mid]))
    a2 = PiecewiseConstant(tg, np.array([model.F2(m) for m in mid]))
    return solve_coupled(model.operator, a1, a2, y1_0, y2_0, tg, method)


def picard_solve(model: ClosedLoop, y1_0, y2_0, t_grid, tol: float = 1e-13, maxiter: int = 200,
                 method: str = "uniformization") -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Iterate Gamma from v = y^0 to its fixed point; returns (y1, y2, successive differences)."""
    tg = _times(t_grid)
    y1_0 = as_float_array("y1_0", y1_0, (model.n,))
    v2 = np.repeat(as_float_array("y2_0", y2_0, (model.n,))[None, :], tg.size, axis=0)
    diffs: list[float] = []
    v1 = np.repeat(y1_0[None, :], tg.size, axis=0)
    for _ in range(maxiter):
        w1, w2 = picard_map(model, y1_0, y2_0, tg, v2, method)
        d = sup_norm(model.graph, w1 - v1, w2 - v2)
        diffs.append(d)
        v1, v2 = w1, w2
        if d <= tol * max(1.0, sup_norm(model.graph, v1, v2)):
            break
    return v1, v2, diffs
