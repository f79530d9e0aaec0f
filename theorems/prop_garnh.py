"""Proposition prop:garnh (Garofalo-Nhieu): f in WH^1 implies |f| in WH^1.

Discrete form: the Beurling-Deny / Kato inequality omega(|u|, |u|) <= omega(u, u), which on a
graph holds edge by edge when every coupling K_ij is nonnegative."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from repro.grid.operator import assemble

from .cases import Case
from .controls import negative_couplings
from .registry import Outcome, register
from .strategies import SignedSpec, coefficients, explore, signed_vectors


@register("prop:garnh", "kato", title="|f| stays in WH^1: omega(|u|, |u|) <= omega(u, u)",
          statement="For real u, omega_a^b(|u|, |u|) <= omega_a^b(u, u); the discrete Beurling-Deny/Kato property behind positivity.",
          hypotheses=("a, b >= c > 0", "u real"), assumptions=("asmp1",),
          quantity="max (omega(|u|,|u|) - omega(u,u)) / omega_ref(u,u), omega_ref the admissible operator's form", sense="<=",
          control="negative two-step couplings (gamma = 0.5)")
def kato(case: Case, control: bool) -> Outcome:
    g = case.graph

    def measure(x):
        pa, pb, us = x
        good = assemble(g, pa.realize(g), pb.realize(g))
        op = negative_couplings(good, 0.5) if control else good
        # the drawn vector and a fixed battery with the same seed: waves of several frequencies, a hop pattern;
        battery = [us] + [SignedSpec(kind, us.seed, freq, 0.0) for kind, freq in
                          (("wave", 1.0), ("wave", 0.5), ("wave", 0.25), ("hops", 0.0), ("noise", 0.0))]
        vectors = [spec.realize(g) for spec in battery]
        # the inequality can fail only across a negative coupling: u = e_i - e_j at the smallest coupling
        K = op.K.tocoo()
        k = int(np.argmin(np.where(K.row != K.col, K.data, np.inf)))
        pair = np.zeros(g.n)
        pair[K.row[k]], pair[K.col[k]] = 1.0, -1.0
        return max((op.form(np.abs(u), np.abs(u)) - op.form(u, u)) / good.form(u, u) for u in vectors + [pair])

    ex = explore(st.tuples(coefficients(), coefficients(), signed_vectors()), measure, examples=8)
    return Outcome(ex.worst, 1e-12, {"worst_example": repr(ex.example)})
