"""Compiled kernels of the grid core: the CSR mat-vec used by the time steppers.

scipy's CSR product runs on one thread; this one splits rows over all cores (numba prange)
and is what ``repro bench`` measures against the machine's triad bandwidth.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import scipy.sparse as sps


@nb.njit(parallel=True, cache=True, fastmath=False)
def _csr_matvec(indptr, indices, data, x, out):
    n = out.shape[0]
    for i in nb.prange(n):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            acc += data[p] * x[indices[p]]
        out[i] = acc


@nb.njit(cache=True, fastmath=False)
def _csr_matvec_serial(indptr, indices, data, x, out):
    n = out.shape[0]
    for i in range(n):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            acc += data[p] * x[indices[p]]
        out[i] = acc


#: below this many nonzeros a parallel region costs more than it saves
PARALLEL_MIN_NNZ = 200_000


class CSRMatVec:
    """y = M x for a fixed CSR matrix, threaded; indices are stored as int32 when they fit."""

    def __init__(self, M: sps.spmatrix) -> None:
        M = sps.csr_matrix(M, dtype=np.float64)
        M.sort_indices()
        idx_t = np.int32 if M.nnz < 2**31 and M.shape[1] < 2**31 else np.int64
        self.indptr = M.indptr.astype(idx_t)
        self.indices = M.indices.astype(idx_t)
        self.data = np.ascontiguousarray(M.data)
        self.shape = M.shape

    @property
    def nnz(self) -> int:
        return int(self.data.size)

    def bytes_per_product(self) -> int:
        """Compulsory memory traffic of one product: values, indices, row pointers, x and y."""
        isz = self.indices.itemsize
        return int(self.nnz * (8 + isz) + (self.shape[0] + 1) * isz + 8 * self.shape[1] + 8 * self.shape[0])

    def __call__(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        if out is None:
            out = np.empty(self.shape[0])
        kernel = _csr_matvec if self.nnz >= PARALLEL_MIN_NNZ else _csr_matvec_serial
        kernel(self.indptr, self.indices, self.data, x, out)
        return out


@nb.njit(parallel=True, cache=True)
def triad(a, b, c, s):
    """STREAM triad a = b + s c (24 bytes per element in STREAM's convention)."""
    for i in nb.prange(a.shape[0]):
        a[i] = b[i] + s * c[i]
