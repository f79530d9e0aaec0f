"""Provenance records: what they hold, the sidecar files, and ``repro provenance FILE``."""

from __future__ import annotations

import datetime
import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import repro
from repro import provenance
from repro.cli import main as cli
from repro.errors import ReproInputError

REPO = Path(__file__).resolve().parent.parent


def _frame() -> pd.DataFrame:
    return pd.DataFrame({"k": [1, 2, 3], "value": [0.1, 1 / 3, 2.0**-40]})


def test_collect_holds_revision_versions_seeds_config_command():
    rec = provenance.collect(seeds=[1, 2], config={"eps": 5.0}, command=["repro", "run", "x"])
    assert rec["seeds"] == [1, 2] and rec["config"] == {"eps": 5.0} and rec["command"] == "repro run x"
    assert rec["versions"]["repro"] == repro.__version__
    assert {"python", "numpy", "scipy", "numba", "pandas"} <= set(rec["versions"])
    assert datetime.datetime.fromisoformat(rec["created"]).tzinfo is not None
    assert rec["platform"]
    json.dumps(rec)  # plain JSON


def test_revision_is_the_commit_in_a_checkout_and_the_version_outside(tmp_path, monkeypatch):
    if (REPO / ".git").exists():
        rev = provenance.git_revision(REPO)
        assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", rev)
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout.strip()
        assert rev.split("-")[0] == head
    assert provenance.git_revision(tmp_path) is None  # not a checkout
    monkeypatch.setattr(provenance, "git_revision", lambda cwd=None: None)
    monkeypatch.setattr(provenance, "_REVISION", [])  # the revision is read once per process
    assert provenance.collect()["revision"] == f"version {repro.__version__}"


def test_sidecars_round_trip(tmp_path):
    frame = _frame()
    csv = provenance.write_csv(tmp_path / "t.csv", frame, seeds=[7], config={"a": 1}, command="repro x")
    assert provenance.sidecar(csv).name == "t.csv.provenance.json"
    rec = provenance.read(csv)
    assert rec["seeds"] == [7] and rec["config"] == {"a": 1} and rec["command"] == "repro x"
    exact = provenance.write_csv(tmp_path / "exact.csv", frame, float_format=None)
    assert pd.read_csv(exact)["value"].tolist() == frame["value"].tolist()  # every bit kept
    assert not list(tmp_path.glob(".*.repro-tmp"))  # atomic writes leave no temporaries
    if provenance.parquet_available():
        pq = provenance.write_parquet(tmp_path / "t.parquet", frame, seeds=[8])
        assert pd.read_parquet(pq).equals(frame) and provenance.read(pq)["seeds"] == [8]


def test_read_without_a_record_is_a_one_line_error(tmp_path):
    (tmp_path / "bare.csv").write_text("a\n1\n")
    with pytest.raises(ReproInputError) as err:
        provenance.read(tmp_path / "bare.csv")
    assert "no provenance record" in str(err.value) and "\n" not in str(err.value)


def test_repro_provenance_prints_the_record(tmp_path):
    table = provenance.write_csv(tmp_path / "t.csv", _frame(), seeds={"root": 3}, config={"eps": 0.5},
                                 command="repro sweep cfg.toml")
    r = subprocess.run([sys.executable, "-m", "repro.cli", "provenance", str(table)], cwd=REPO, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and r.stderr == ""
    rec = provenance.read(table)
    for text in (f"revision: {rec['revision']}", "command: repro sweep cfg.toml", "root: 3", "eps: 0.5",
                 f"repro: {repro.__version__}"):
        assert text in r.stdout
    r = subprocess.run([sys.executable, "-m", "repro.cli", "provenance", "--json", str(table)], cwd=REPO,
                       capture_output=True, text=True, timeout=120)
    assert json.loads(r.stdout) == rec


def test_repro_provenance_reads_sidecars_and_sweep_task_records(tmp_path, capsys):
    table = provenance.write_csv(tmp_path / "t.csv", _frame(), seeds=[1], config={"x": 1})
    assert cli(["provenance", "--json", str(provenance.sidecar(table))]) == 0
    assert json.loads(capsys.readouterr().out) == provenance.read(table)
    task = tmp_path / "tasks" / "abc.json"
    task.parent.mkdir()
    task.write_text(json.dumps({"key": "abc", "config": {"task": "t"}, "entropy": "ff", "outputs": {"v": 1.0},
                                "provenance": {"revision": "r1", "command": "repro sweep c"}}))
    assert cli(["provenance", "--json", str(task)]) == 0
    assert json.loads(capsys.readouterr().out) == {"revision": "r1", "command": "repro sweep c",
                                                   "seeds": {"entropy": "ff"}, "config": {"task": "t"}}


@pytest.mark.parametrize("case", ["missing", "no record", "corrupt record"])
def test_repro_provenance_errors_are_one_line(tmp_path, capsys, case):
    path = tmp_path / "t.csv"
    if case != "missing":
        path.write_text("a\n1\n")
    if case == "corrupt record":
        provenance.sidecar(path).write_text("{not json")
    assert cli(["provenance", str(path)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("repro provenance: error: ") and captured.out == ""
    assert {"missing": "does not exist", "no record": "no provenance record",
            "corrupt record": "not valid JSON"}[case] in lines[0]


def test_atomic_writes_get_the_usual_permissions(tmp_path):
    import os

    from repro.io import write_text_atomic

    old = os.umask(0o022)
    try:
        p = write_text_atomic(tmp_path / "x.txt", "x")
    finally:
        os.umask(old)
    assert p.stat().st_mode & 0o777 == 0o644
