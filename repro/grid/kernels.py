"""Compiled kernels of the grid core: the CSR mat-vec used by the time steppers.

scipy's CSR product runs on one thread; this one splits rows over all cores (numba prange)
and is what ``repro bench`` measures against the machine's triad bandwidth.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import scipy.sparse as sps


@nb.njit(cache=True, fastmath=False, inline="always")
def _rows(indptr, indices, data, x, out, lo, hi):
    """out[i] = sum_p data[p] x[indices[p]] for rows lo <= i < hi.  The column indices are
    unsigned, so numba emits no negative-index wraparound test in the inner loop."""
    start = indptr[lo]
    for i in range(lo, hi):
        end = indptr[i + 1]
        acc = 0.0
        for p in range(start, end):
            acc += data[p] * x[indices[p]]
        out[i] = acc
        start = end


@nb.njit(parallel=True, cache=True, fastmath=False)
def _csr_matvec(indptr, indices, data, x, out, chunks):
    for c in nb.prange(chunks.shape[0] - 1):
        _rows(indptr, indices, data, x, out, chunks[c], chunks[c + 1])


@nb.njit(cache=True, fastmath=False)
def _csr_matvec_serial(indptr, indices, data, x, out):
    _rows(indptr, indices, data, x, out, 0, out.shape[0])


@nb.njit(cache=True, fastmath=False)
def _poisson_series(indptr, indices, data, y, weights, nblocks):
    """``nblocks`` times y <- sum_k weights[k] P^k y (the uniformization loop of
    ``repro.grid.stepping.exp_step``, one compiled call; the same operations in the same order)."""
    n = y.shape[0]
    out = y.copy()
    term, nxt = np.empty(n), np.empty(n)
    for _ in range(nblocks):
        term[:] = out
        out *= weights[0]
        for k in range(1, weights.shape[0]):
            _rows(indptr, indices, data, term, nxt, 0, n)
            term, nxt = nxt, term
            wk = weights[k]
            for i in range(n):
                out[i] += wk * term[i]
    return out


@nb.njit(cache=True, fastmath=False)
def _taylor_series(indptr, indices, data, b, m_star, s, eta, tol):
    """The Taylor loop of scipy's ``expm_multiply`` (``_expm_multiply_simple_core`` at t = 1,
    Al-Mohy and Higham 2011, alg. 3.2) for the shifted CSR matrix, operation for operation."""
    n = b.shape[0]
    F = b.copy()
    B = b.copy()
    AB = np.empty(n)
    for _ in range(s):
        c1 = np.max(np.abs(B))
        for j in range(m_star):
            coeff = 1.0 / float(s * (j + 1))
            _rows(indptr, indices, data, B, AB, 0, n)
            for i in range(n):
                B[i] = coeff * AB[i]
                F[i] = F[i] + B[i]
            c2 = np.max(np.abs(B))
            if c1 + c2 <= tol * np.max(np.abs(F)):
                break
            c1 = c2
        for i in range(n):
            F[i] = eta * F[i]
            B[i] = F[i]
    return F


#: below this many nonzeros a parallel region costs more than it saves
PARALLEL_MIN_NNZ = 200_000


class CSRMatVec:
    """y = M x for a fixed CSR matrix, threaded; indices are stored as int32 when they fit."""

    def __init__(self, M: sps.spmatrix) -> None:
        M = sps.csr_matrix(M, dtype=np.float64)
        M.sort_indices()
        self.indptr = M.indptr.astype(np.int64)
        self.indices = M.indices.astype(np.uint32 if M.shape[1] < 2**32 else np.uint64)
        self.data = np.ascontiguousarray(M.data)
        self.shape = M.shape
        # two row blocks per thread, balanced by nonzeros (each row is summed in a fixed order,
        # so the product does not depend on the thread count)
        k = 2 * nb.get_num_threads()
        self._chunks = np.unique(np.searchsorted(self.indptr, np.linspace(0, self.nnz, k + 1), side="left").clip(0, M.shape[0]))
        self._chunks[0], self._chunks[-1] = 0, M.shape[0]

    @property
    def nnz(self) -> int:
        return int(self.data.size)

    def bytes_per_product(self) -> int:
        """Compulsory memory traffic of one product: values, indices, row pointers, x and y."""
        return int(self.nnz * (8 + self.indices.itemsize) + (self.shape[0] + 1) * self.indptr.itemsize
                   + 8 * self.shape[1] + 8 * self.shape[0])

    def __call__(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        if out is None:
            out = np.empty(self.shape[0])
        if self.nnz >= PARALLEL_MIN_NNZ:
            _csr_matvec(self.indptr, self.indices, self.data, x, out, self._chunks)
        else:
            _csr_matvec_serial(self.indptr, self.indices, self.data, x, out)
        return out


@nb.njit(parallel=True, cache=True)
def triad(a, b, c, s):
    """STREAM triad a = b + s c (24 bytes per element in STREAM's convention)."""
    for i in nb.prange(a.shape[0]):
        a[i] = b[i] + s * c[i]
