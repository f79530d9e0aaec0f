"""Regression: a fresh quick run of every Section V example against the reference data in data/.

``data/section5_curves_quick.csv`` holds the curves of the quick reproduction (``repro reproduce
--refresh-data``), one row per (example, seed, t).  A fresh seed-0 run of each example is compared
at t = 10 s and t = 100 s with the reference seeds' mean:

* the L1 distance, with sigma = max(sd over the reference seeds, 1 / sqrt(N)); 1 / sqrt(N)
  bounds the sd of the L1 of N i.i.d. draws (Var |n_i / N - p_i| <= p_i (1 - p_i) / N, summed
  over the cells as if independent; the multinomial cells are negatively correlated);
* the number of moving agents (interacting examples), with sigma = max(sd, sqrt(mean + 1)).

The run fails if |fresh - mean| > Z sigma sqrt(1 + 1/n) for n reference seeds.  Z = 4.9 is the
two-sided normal quantile of 1e-6; with the 12 comparisons below the family-wise false-failure
rate is below 2e-5 (normal approximation).  A fresh run with the reference's own seed on the
reference's platform reproduces it to rounding; the statistical band is what other platforms
(other libm, other BLAS) are held to.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from repro import provenance
from repro.examples import NAMES, config, run_example

DATA = Path(__file__).resolve().parents[1] / "data"
CURVES = DATA / "section5_curves_quick.csv"
Z = 4.9
TIMES = (10.0, 100.0)


@pytest.fixture(scope="module")
def reference() -> pd.DataFrame:
    assert CURVES.exists(), f"{CURVES} is missing: run `repro reproduce --refresh-data`"
    prov = provenance.verify(CURVES)  # the table is the one its sidecar describes, byte for byte
    assert prov["mode"] == "quick" and prov["versions"]["repro"]
    return provenance.read_csv(CURVES)


def band(values: np.ndarray, model_sd: float) -> tuple[float, float]:
    """(mean, half-width) of the acceptance band for one fresh value."""
    n = len(values)
    sd = float(np.std(values, ddof=1)) if n > 1 else 0.0
    return float(np.mean(values)), Z * max(sd, model_sd) * math.sqrt(1.0 + 1.0 / n)


@pytest.mark.parametrize("name", NAMES)
def test_fresh_quick_run_matches_the_reference_data(name, reference, quick_runs):
    cfg = config(name, quick=True)
    fresh = quick_runs(name, 0)
    ref = reference[reference.example == name]
    assert len(ref), f"no reference curves for {name}"
    for t in TIMES:
        at = ref[np.isclose(ref.t, t)]
        assert len(at) == ref.seed.nunique(), f"{name}: reference has no row at t = {t}"
        mean, half = band(at.l1.to_numpy(), 1.0 / math.sqrt(cfg.n_agents))
        got = float(fresh.l1[fresh.at(t)])
        assert abs(got - mean) <= half, f"{name}: L1 at t = {t} is {got:.4f}, reference {mean:.4f} +- {half:.4f}"
        if fresh.moving is not None:
            counts = at.moving.to_numpy(dtype=float)
            mean, half = band(counts, math.sqrt(counts.mean() + 1.0))
            got = float(fresh.moving[fresh.at(t)])
            assert abs(got - mean) <= half, f"{name}: {got:g} moving at t = {t}, reference {mean:.1f} +- {half:.1f}"
    # the sampling floor is a deterministic function of the target and N
    assert fresh.l1_floor == pytest.approx(float(ref.l1_floor.iloc[0]), rel=1e-9)


def test_reference_numbers_table_carries_the_papers_settings():
    path = DATA / "section5_numbers_quick.csv"
    frame = provenance.read_csv(path)
    assert provenance.read(path)["mode"] == "quick"
    settings = set(frame.setting)
    assert any("as stated" in s for s in settings) and "sphere-interacting" in settings
    assert {"moving_mean", "moving_sd", "l1_mean", "l1_floor"} <= set(frame.columns)


def test_the_band_rejects_a_changed_model(reference):
    """Negative control: k = 10 instead of 500 (slower stopping) falls outside the band."""
    cfg = config("brockett-interacting", quick=True).with_(k=10.0)
    fresh = run_example(cfg, seed=0)
    at = reference[(reference.example == cfg.name) & np.isclose(reference.t, 100.0)]
    counts = at.moving.to_numpy(dtype=float)
    mean, half = band(counts, math.sqrt(counts.mean() + 1.0))
    assert abs(float(fresh.moving[fresh.at(100.0)]) - mean) > half


def test_reproduce_uses_every_core_by_default_and_this_process_for_one(monkeypatch):
    """`repro reproduce` without --workers runs one Dask worker per available core (the outputs do
    not depend on it: test_integrity); one worker, given or the only core, is this process."""
    from repro.sweep import runner
    from repro.sweep.runner import local_workers

    monkeypatch.setattr(runner, "default_workers", lambda: 2)
    assert local_workers(None, None) == 2
    assert local_workers(3, None) == 3
    assert local_workers(1, None) is None
    assert local_workers(None, "tcp://127.0.0.1:8786") is None
    monkeypatch.setattr(runner, "default_workers", lambda: 1)
    assert local_workers(None, None) is None
    monkeypatch.setattr(runner, "default_workers", lambda: 2)
    monkeypatch.setattr("importlib.util.find_spec", lambda name: None)  # no Dask: this process
    assert local_workers(None, None) is None
