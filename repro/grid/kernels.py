"""Compiled kernels of the grid core: the CSR mat-vec used by the time steppers.

scipy's CSR product runs on one thread; this one splits rows over all cores (numba prange)
and is what ``repro bench`` measures against the machine's triad bandwidth.
"""

from __future__ import annotations

from functools import cached_property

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


#: rows per slice of :class:`SlicedRows` (the compiled product below sums this many rows side by side)
SLICE = 8


class SlicedRows:
    """A CSR matrix stored in slices of :data:`SLICE` rows (the SELL-C-sigma layout of Kreutzer et
    al., SIAM J. Sci. Comput. 36 (2014), with C = 8 and sigma = n): the rows sorted by length, each
    slice padded to its longest row and stored column by column, so that a product sums 8 rows at
    once and branches once per slice, not once per row.

    Each row keeps its stored entries in their CSR order and is summed from 0.0 as ``_rows`` sums
    it; a padding entry is 0.0 times an x the row already reads (its last column), which adds +-0.0:
    for finite x every row's sum is the CSR sum bit for bit.  ``rows[s * 8 + r]`` is the row held
    by lane r of slice s (a padding lane holds a slot n, n + 1, ...: products need vectors of
    ``slots`` entries)."""

    def __init__(self, M: sps.spmatrix) -> None:
        M = sps.csr_matrix(M, dtype=np.float64)
        M.sort_indices()
        n = M.shape[0]
        nslices = -(-n // SLICE)
        self.n, self.slots = n, nslices * SLICE
        lens = np.zeros(self.slots, np.int64)
        lens[:n] = np.diff(M.indptr)
        self.rows = np.argsort(-lens, kind="stable").astype(np.int64)
        self.width = lens[self.rows].reshape(nslices, SLICE).max(axis=1)
        self.ptr = np.concatenate([[0], np.cumsum(self.width * SLICE)]).astype(np.int64)
        # position p of slice s: entry j = k // 8 of the row in lane k % 8, k = p - ptr[s]
        sl = np.repeat(np.arange(nslices), self.width * SLICE)
        k = np.arange(self.ptr[-1]) - self.ptr[sl]
        row = self.rows[sl * SLICE + k % SLICE]
        j, length = k // SLICE, lens[row]
        start = np.zeros(self.slots, np.int64)
        start[:n] = M.indptr[:-1]
        src = start[row] + np.minimum(j, length - 1)  # past a row's end: its last entry, times 0.0
        if M.shape[1] >= 2**32:  # pragma: no cover
            raise ValueError("SlicedRows holds column indices as uint32")
        has = length > 0  # an empty row's lane: 0.0 times x[0]
        src = np.where(has, src, 0)
        self.data = np.where(j < length, M.data[src], 0.0)
        self.indices = np.where(has, M.indices[src], 0).astype(np.uint32)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(ptr, width, indices, data, rows): the arguments of the compiled products."""
        return self.ptr, self.width, self.indices, self.data, self.rows


@nb.njit(cache=True, fastmath=False, inline="always")
def _sliced(ptr, width, indices, data, rows, x, out):
    """out[rows[8 s + r]] = the sum of lane r of slice s (:class:`SlicedRows`), 8 lanes side by side."""
    for s in range(width.shape[0]):
        o = ptr[s]
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 0.0
        for _ in range(width[s]):
            a0 += data[o] * x[indices[o]]
            a1 += data[o + 1] * x[indices[o + 1]]
            a2 += data[o + 2] * x[indices[o + 2]]
            a3 += data[o + 3] * x[indices[o + 3]]
            a4 += data[o + 4] * x[indices[o + 4]]
            a5 += data[o + 5] * x[indices[o + 5]]
            a6 += data[o + 6] * x[indices[o + 6]]
            a7 += data[o + 7] * x[indices[o + 7]]
            o += 8
        b = 8 * s
        out[rows[b]] = a0
        out[rows[b + 1]] = a1
        out[rows[b + 2]] = a2
        out[rows[b + 3]] = a3
        out[rows[b + 4]] = a4
        out[rows[b + 5]] = a5
        out[rows[b + 6]] = a6
        out[rows[b + 7]] = a7


@nb.njit(cache=True, fastmath=False)
def _sliced_product(ptr, width, indices, data, rows, x, out):
    _sliced(ptr, width, indices, data, rows, x, out)


@nb.njit(cache=True, fastmath=False)
def _poisson_series(ptr, width, indices, data, rows, y, weights, nblocks):
    """``nblocks`` times y <- sum_k weights[k] P^k y (the uniformization loop of
    ``repro.grid.stepping.exp_step``, one compiled call; the same operations in the same order),
    P in :class:`SlicedRows` layout."""
    n = y.shape[0]
    out = y.copy()
    term, nxt = np.zeros(rows.shape[0]), np.zeros(rows.shape[0])
    for _ in range(nblocks):
        term[:n] = out
        out *= weights[0]
        for k in range(1, weights.shape[0]):
            _sliced(ptr, width, indices, data, rows, term, nxt)
            term, nxt = nxt, term
            wk = weights[k]
            for i in range(n):
                out[i] += wk * term[i]
    return out


@nb.njit(cache=True, fastmath=False)
def _taylor_series(ptr, width, indices, data, rows, b, m_star, s, eta, tol):
    """The Taylor loop of scipy's ``expm_multiply`` (``_expm_multiply_simple_core`` at t = 1,
    Al-Mohy and Higham 2011, alg. 3.2) for the shifted matrix in :class:`SlicedRows` layout,
    operation for operation."""
    n = b.shape[0]
    F = b.copy()
    B = b.copy()
    AB = np.zeros(rows.shape[0])
    for _ in range(s):
        c1 = np.max(np.abs(B))
        for j in range(m_star):
            coeff = 1.0 / float(s * (j + 1))
            _sliced(ptr, width, indices, data, rows, B, AB)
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

    @cached_property
    def sliced(self) -> SlicedRows:
        """The matrix in :class:`SlicedRows` layout (for the compiled series of ``repro.grid.stepping``)."""
        return SlicedRows(sps.csr_matrix((self.data, self.indices, self.indptr), shape=self.shape))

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
