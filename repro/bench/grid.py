"""Grid-core benchmarks: the machine's triad bandwidth and the SpMV throughput of A_a^b on a
Brockett lattice of at least 10^6 nodes, as a fraction of that bandwidth (same run)."""

from __future__ import annotations

import numpy as np

from ..grid.builders import heisenberg_lattice
from ..grid.kernels import CSRMatVec, triad
from ..grid.operator import assemble
from ..spaces import HeisenbergBox
from . import BenchRecord, benchmark, best_time


def triad_bandwidth(n: int) -> float:
    """STREAM-like triad a = b + s c over n doubles on all cores: bytes/s (24 bytes per element)."""
    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    t = best_time(lambda: triad(a, b, c, 3.0), repeat=5)
    return 24.0 * n / t


@benchmark("grid")
def grid_benchmarks(quick: bool = False) -> list[BenchRecord]:
    n_triad = 2**22 if quick else 2**25
    bw = triad_bandwidth(n_triad)
    h = 1 / 20 if quick else 1 / 40
    box = HeisenbergBox(hi=(1.0, 1.0, 0.4))  # 40 x 40 x 640 = 1.02e6 nodes at h = 1/40
    g = heisenberg_lattice(box, h)
    op = assemble(g, lambda x: 1.0 + 0.5 * np.cos(np.pi * x[:, 0]), lambda x: 1.0 + 0.25 * x[:, 1])
    mv = CSRMatVec(op.matrix)
    x = np.random.default_rng(0).random(g.n)
    out = np.empty(g.n)
    t = best_time(lambda: mv(x, out), repeat=7)
    rate = mv.bytes_per_product() / t
    return [
        BenchRecord("triad bandwidth", bw / 1e9, "GB/s", None, None, "", "machine reference",
                    {"elements": n_triad, "bytes_per_element": 24}),
        BenchRecord("spmv A_a^b heisenberg lattice", rate / 1e9, "GB/s", bw / 1e9, rate / bw, "triad bandwidth",
                    "ratio >= 0.5", {"nodes": g.n, "nnz": mv.nnz, "seconds_per_product": t,
                                     "bytes_per_product": mv.bytes_per_product(),
                                     "products_per_second": 1.0 / t}),
    ]
