"""repro bench --save / --compare, and the peer benchmark's records (fast: synthetic records and
the coarsest lattice; the timed figures themselves are benchmarks, run by ``repro bench``)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from repro.bench import BENCHMARKS, BenchRecord, benchmark, peers, record
from repro.bench import workprecision as wp
from repro.commands import bench as bench_cmd


def _args(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    bench_cmd.add_arguments(p)
    return p.parse_args(list(argv))


def _record(name: str, ratio: float) -> dict:
    return BenchRecord(name, 1.0, "s", ratio, ratio, "base", "goal").to_json()


@pytest.fixture
def fake_bench():
    @benchmark("test-fake")
    def fake(quick: bool = False) -> list[BenchRecord]:
        return [BenchRecord("fake figure", 2.0, "s", 6.0, 3.0, "fake baseline", "ratio >= 1")]

    yield "test-fake"
    BENCHMARKS.pop("test-fake", None)


def test_save_writes_the_records_with_the_machine_facts(tmp_path, fake_bench, capsys):
    out = tmp_path / "run.json"
    assert bench_cmd.main(_args(fake_bench, "--save", str(out))) == 0
    saved = json.loads(out.read_text())
    m = saved["machine"]
    for key in ("cpu", "cores", "numpy", "numba", "scipy", "python", "load_before", "load_after"):
        assert key in m, key
    assert m["cpu"] and m["cores"] >= 1 and m["numpy"] == np.__version__
    assert len(m["load_before"]) in (0, 3)
    assert [r["name"] for r in saved["records"]] == ["fake figure"] and saved["records"][0]["bench"] == fake_bench


def _saved(tmp_path, name: str, ratio: float):
    path = tmp_path / f"{name}.json"
    record.save(path, [_record("kernel", ratio), _record("other", 10.0)])
    return path


@pytest.mark.parametrize("new_ratio, flagged", [(7.5, True), (8.5, False), (12.0, False)])
def test_compare_flags_a_fall_of_more_than_20_percent(tmp_path, capsys, new_ratio, flagged):
    base, new = _saved(tmp_path, "base", 10.0), _saved(tmp_path, "new", new_ratio)
    rc = bench_cmd.main(_args("--compare", str(base), str(new)))
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.startswith("REGRESSION")]
    assert rc == (1 if flagged else 0)
    expected = f"REGRESSION kernel: ratio 10 -> {new_ratio:g} (fell 25%, more than 20%; base)"
    assert lines == ([expected] if flagged else [])


def test_compare_runs_the_saved_benchmarks_when_given_one_file(tmp_path, fake_bench, capsys):
    base = tmp_path / "base.json"
    record.save(base, [{**_record("fake figure", 4.0), "bench": fake_bench}])  # now 3.0: a 25% fall
    assert bench_cmd.main(_args("--compare", str(base))) == 1
    assert "REGRESSION fake figure: ratio 4 -> 3" in capsys.readouterr().out


def test_a_file_that_is_no_saved_run_is_a_one_line_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    with pytest.raises(Exception, match="not a saved benchmark run"):
        bench_cmd.main(_args("--compare", str(bad), str(bad)))


def test_richardson_recovers_the_limit_and_the_order():
    hs = (1 / 4, 1 / 8, 1 / 16)
    q, p = wp.richardson(hs, [1.0 + 2.0 * h**1.5 for h in hs])
    assert abs(p - 1.5) < 1e-9 and abs(q - 1.0) < 1e-12
    arr, p = wp.richardson(hs, [np.array([1.0, 2.0]) + np.array([1.0, -3.0]) * h**2 for h in hs])
    assert abs(p - 2.0) < 1e-9 and np.allclose(arr, [1.0, 2.0], atol=1e-12)


def test_time_at_error_interpolates_the_front_log_log():
    pts = [(1.0, 1e-1), (100.0, 1e-3), (5.0, 1e-1)]  # the last is dominated
    assert wp.front(pts) == [(1.0, 1e-1), (100.0, 1e-3)]
    t, inside = wp.time_at_error(pts, 1e-2)
    assert inside and abs(t - 10.0) < 1e-9
    assert not wp.time_at_error(pts, 1e-4)[1]
    # a front of one point: its own error is reached, and the flag is a plain bool (JSON records)
    t, inside = wp.time_at_error([(2.0, 1e-2)], 1e-2)
    assert t == 2.0 and inside is True and wp.time_at_error([(2.0, 1e-2)], 1e-3)[1] is False


def _fake_run(method: str, err: float, wall: float, drift: float, sign: float) -> wp.Run:
    bins = np.full(wp.BINS**3, 1.0 / wp.BINS**3)
    bins[0] += err / 2
    bins[1] -= err / 2
    return wp.Run(method, f"{method} {wall}", 8, wall, drift, sign, 0.3 * (1 + err), bins, {"h": wall})


def test_peer_records_keep_mass_drift_and_sign(monkeypatch):
    ref = _fake_run("ref", 0.0, 1.0, 0.0, 0.0)
    monkeypatch.setattr(peers, "saved_reference", lambda: {"method": "fem", "x3": ref.x3, "bins": ref.bins.tolist(),
                                                           "order_x3": 1.0, "order_bins": 1.0})
    monkeypatch.setattr(peers, "LATTICE_QUICK", (1e-1, 1e-3))
    calls: list[tuple] = []

    def lattice(h, repeat=1):
        calls.append(("repro", h, repeat))
        return _fake_run("repro", h, 10 * h ** -0.5, 1e-15, 0.01)

    def fipy(e, w, repeat=1):
        calls.append(("fipy", e, repeat))
        return _fake_run("fipy", e, w, 1e-8, -0.02)

    monkeypatch.setattr(wp, "lattice", lattice)
    monkeypatch.setattr(peers, "FIPY_QUICK", ((1e-2, 50.0),))
    monkeypatch.setattr(wp, "fipy", fipy)
    monkeypatch.setattr(peers, "_available", lambda m: m == "fipy")
    (rec,) = peers.peer_benchmarks(quick=True)
    # each method first runs its cheapest configuration once untimed (imports, kernels loaded), then
    # its timed runs; the records hold only the timed ones
    assert calls == [("repro", 1e-1, 1), ("repro", 1e-1, 1), ("repro", 1e-3, 1), ("fipy", 1e-2, 1), ("fipy", 1e-2, 1)]
    assert [len(r) for r in rec.notes["runs"].values()] == [2, 1]
    json.dumps(rec.to_json())  # what --json and --save write
    assert rec.notes["mass_drift"] == {"repro": 1e-15, "fipy": 1e-8}
    assert rec.notes["min_over_max0"] == {"repro": 0.01, "fipy": -0.02}
    for runs in rec.notes["runs"].values():
        assert all({"mass_drift", "min_over_max0", "x3_error", "l1_error", "wall"} <= set(r) for r in runs)
    # our front: wall 10 h^-1/2 at L1 error h; the peer reaches 1e-2 in 50 s, we in 100 s
    assert abs(rec.value - 100.0) < 1e-6 and abs(rec.ratio - 0.5) < 1e-9 and rec.baseline == 50.0
    assert any("py-pde" in s for s in rec.notes["not_run"])


def test_the_coarsest_lattice_keeps_mass_and_sign():
    run = wp.lattice(1 / 4)
    assert run.mass_drift <= 1e-12 and run.min_over_max0 > 0
    assert abs(run.bins.sum() - 1.0) < 1e-12 and run.bins.size == wp.BINS**3
