"""The low spectrum of A_a^b as the symmetric generalized eigenproblem L psi = lam (W/a) psi.

A phi = lam phi with phi = psi / a; eigenvectors are returned normalized in L^2_a.
Small and moderate grids use shift-invert Lanczos (ARPACK); large ones LOBPCG with a
smoothed-aggregation AMG preconditioner (pyamg), never a dense solve.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from ..errors import ReproInputError, require_choice, require_count, require_nonnegative_scalar
from .operator import GeneratorA


@dataclass(frozen=True)
class Spectrum:
    """Lowest eigenvalues (ascending) and L^2_a-orthonormal eigenvectors of A_a^b."""

    values: np.ndarray
    vectors: np.ndarray

    @property
    def gap(self) -> float:
        """lambda_1, the smallest nonzero eigenvalue (for a connected graph)."""
        return float(self.values[1])


#: eigen-solves kept per process (:func:`_memo`)
MEMO_SIZE = 64
_MEMO: OrderedDict[tuple, tuple[np.ndarray, np.ndarray]] = OrderedDict()


def _memo(
    key: tuple,
    solve: Callable[[], tuple[np.ndarray, np.ndarray]],
    enough: Callable[[tuple[np.ndarray, np.ndarray]], bool] = lambda hit: True,
) -> tuple[np.ndarray, np.ndarray]:
    """The (values, vectors) of an eigen-solve, computed once per process for its exact inputs ``key``
    (the solvers are deterministic); the arrays are read-only."""
    hit = _MEMO.get(key)
    if hit is None or not enough(hit):
        hit = solve()
        for arr in hit:
            arr.flags.writeable = False
        _MEMO[key] = hit
        if len(_MEMO) > MEMO_SIZE:
            _MEMO.popitem(last=False)
    _MEMO.move_to_end(key)
    return hit


def _key(*arrays: Any) -> tuple:
    """A hashable key of the exact inputs (arrays by their bytes)."""
    return tuple(a.tobytes() if isinstance(a, np.ndarray) else a for a in arrays)


def _dense(S: sps.csr_matrix, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The lowest max(k, 16) eigenpairs of S (LAPACK syevr on that index range: the tridiagonal
    reduction, then only the wanted pairs, about 3x faster than all of them at n = 1500)."""
    K = min(max(k, 16), S.shape[0])
    vals, vecs = sla.eigh(S.toarray(), subset_by_index=[0, K - 1], driver="evr")
    return vals, vecs


#: restarts of the shift-invert Lanczos solve before it gives up (ARPACK's default, 10 n, is minutes on a
#: 2401-node grid; a healthy solve needs a few dozen)
ARPACK_RESTARTS = 1000


def shift(diagonal: np.ndarray) -> float:
    """The shift sigma < 0 of the shift-invert solve: 1e-3 of the smallest positive diagonal entry of S.

    The wanted eigenvalues lie in [0, ~ that entry]; a shift at the scale of the whole diagonal (its
    median, as before) maps them all to nearly the same 1/(lambda - sigma) where the coefficients span
    orders of magnitude (the stablin gap control: a from 1e-3 to 1 on the nilmanifold, diagonal 0.34 to
    3.5e5), and ARPACK then ran 24 010 iterations without converging."""
    d = diagonal[diagonal > 0]
    return -1e-3 * float(d.min()) if d.size else -1e-3


def shifted_inverse(S: sps.spmatrix, sigma: float) -> spla.LinearOperator:
    """x -> (S - sigma I)^{-1} x for the symmetric positive definite S - sigma I (sigma < 0 below the
    spectrum of the PSD S), by a sparse LU in SuperLU's symmetric mode: minimum-degree ordering of
    S + S^T and diagonal pivots.  On the 2401-node nilmanifold check grid it has 0.70 times the fill
    of scipy's default (COLAMD with partial pivoting), factors in 0.71 and solves in 0.56 of its time."""
    n = S.shape[0]
    lu = symmetric_lu(S - sigma * sps.identity(n))
    return spla.LinearOperator((n, n), matvec=lu.solve, dtype=np.float64)


def symmetric_lu(A: sps.spmatrix) -> Any:
    """SuperLU of a symmetric positive definite ``A`` in its symmetric mode: minimum-degree ordering of
    A + A^T, pivots preferred on the diagonal.  Used by the shift-invert spectra here and by the
    finite-element reference (repro.bench.reference): on its N = 24 Q2 mesh (60 025 unknowns) 7.3e7
    factor entries and 29 s with the eigensolve, where eigsh's own factorization took 179 s."""
    return spla.splu(sps.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})


def amg_preconditioner(S: sps.csr_matrix) -> spla.LinearOperator:
    """A smoothed-aggregation AMG V-cycle (pyamg) for the PSD S, made definite by a shift of 1e-8 of
    its mean diagonal; pyamg draws from numpy's global stream, which is seeded and then restored, so
    results are reproducible and the caller's stream is untouched."""
    import pyamg

    state = np.random.get_state()
    np.random.seed(0)
    try:
        ml = pyamg.smoothed_aggregation_solver(S + sps.identity(S.shape[0]) * 1e-8 * float(S.diagonal().mean()))
    finally:
        np.random.set_state(state)
    return ml.aspreconditioner()


def low_spectrum(op: GeneratorA, k: int = 8, method: str = "auto", tol: float = 1e-10) -> Spectrum:
    """The ``k`` smallest eigenpairs of A_a^b (k < number of nodes).

    Parameters
    ----------
    op : GeneratorA
        The operator (:func:`assemble`).
    k : int, optional
        The number of eigenpairs, 1 <= k < the number of nodes.
    method : str, optional
        ``"auto"`` (default: dense up to 1500 nodes, shift-invert Lanczos up to 120 000, LOBPCG
        beyond), ``"dense"``, ``"shift-invert"`` or ``"lobpcg"``.
    tol : float, optional
        The eigen-solver's tolerance.

    Returns
    -------
    Spectrum
        ``values`` (ascending), ``vectors`` (orthonormal in L^2_a) and ``gap`` (lambda_1); the decay
        rate of y_t = -A_a^b y toward the target is lambda_1 in grid time.
    """
    require_choice("eigen method", method, ("auto", "dense", "shift-invert", "lobpcg"))
    tol = require_nonnegative_scalar("eigen tolerance tol", tol)
    k = require_count("number of eigenpairs k", k, 1)
    n = op.graph.n
    if not k < n:
        raise ReproInputError(f"k must satisfy 1 <= k < {n} (the number of nodes); got {k}")
    L, m = op.pencil()
    if method == "auto":
        method = "dense" if n <= 1500 else ("shift-invert" if n <= 120_000 else "lobpcg")
    s = 1.0 / np.sqrt(m)  # symmetric form S = M^{-1/2} L M^{-1/2}
    S = (sps.diags(s) @ L @ sps.diags(s)).tocsr()
    if method == "dense":
        vals, vecs = _memo(
            _key("dense", n, S.indptr, S.indices, S.data), lambda: _dense(S, k), lambda hit: hit[1].shape[1] >= k
        )
        vals, vecs = vals[:k], vecs[:, :k]
    elif method == "shift-invert":
        sigma = shift(S.diagonal())
        v0 = np.sqrt(m) * (1.0 + 0.1 * np.cos(np.arange(n)))  # fixed start: reproducible results
        extra = min(n - 1, k + 6) - k  # a cluster cut by k can lose copies; compute past it
        vals, vecs = _memo(
            _key("shift-invert", n, k, tol, S.indptr, S.indices, S.data, v0),
            lambda: spla.eigsh(
                S,
                k=k + extra,
                sigma=sigma,
                which="LM",
                tol=tol,
                v0=v0,
                maxiter=ARPACK_RESTARTS,
                OPinv=shifted_inverse(S, sigma),
            ),
        )
    else:
        rng = np.random.default_rng(0)
        X = rng.standard_normal((n, k + 4))
        X[:, 0] = np.sqrt(m) / np.linalg.norm(np.sqrt(m))
        vals, vecs = spla.lobpcg(S, X, M=amg_preconditioner(S), largest=False, tol=tol, maxiter=2000)
        vals, vecs = vals[:k], vecs[:, :k]
    order = np.argsort(vals)[:k]
    vals, vecs = vals[order], vecs[:, order]
    phi = (vecs * s[:, None]) / op.a[:, None]  # psi = M^{-1/2} v, phi = psi / a
    norms = np.sqrt(np.einsum("i,ik,ik->k", op.graph.w * op.a, phi, phi))
    return Spectrum(np.maximum(vals, 0.0) if np.all(vals > -1e-9 * abs(vals).max(initial=1.0)) else vals, phi / norms)


def spectral_gap(op: GeneratorA, k: int = 1, tol: float = 1e-8, maxiter: int = 500) -> np.ndarray:
    """The ``k`` smallest nonzero eigenvalues of A_a^b on a connected graph, by LOBPCG with a
    smoothed-aggregation AMG preconditioner and the kernel (span of 1/a, thm:stablin) deflated.

    For grids too large for a factorization (the Brockett lattice at h = 1/64 has 4.2e6 nodes):
    memory is that of the matrix, the AMG hierarchy and k + 4 vectors."""
    k = require_count("number of eigenvalues k", k, 1)
    tol = require_nonnegative_scalar("eigen tolerance tol", tol)
    L, m = op.pencil()
    n = op.graph.n
    if not k + 4 < n:
        raise ReproInputError(f"k must satisfy 1 <= k < {n - 4} (the number of nodes less 4); got {k}")
    s = 1.0 / np.sqrt(m)
    S = (sps.diags(s) @ L @ sps.diags(s)).tocsr()
    kernel = (np.sqrt(m) / np.linalg.norm(np.sqrt(m)))[:, None]  # S sqrt(m) = 0: psi = a phi, phi = 1/a
    X = np.random.default_rng(0).standard_normal((n, k + 4))
    vals = spla.lobpcg(S, X, M=amg_preconditioner(S), Y=kernel, largest=False, tol=tol, maxiter=maxiter)[0]
    return np.sort(vals)[:k]
