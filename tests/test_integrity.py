"""Integrity of every output: atomic writes, content-hashed provenance, ``repro verify``, and a
``repro reproduce`` that resumes after ``kill -9`` with bit-identical outputs.

The reproduction tests use the smoke mode (``--agents 10 --seeds 1``: every example, figure and
table of the pipeline, with N = 10 and one seed), which takes well under a minute.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from repro import provenance
from repro.errors import ReproInputError
from repro.io import LOCKED_SUFFIX, TMP_SUFFIX, clean_temporaries, write_atomic
from repro.section5 import Mode
from repro.section5.reproduce import read_manifest, refresh_from_results, refresh_reference_data, reproduce
from repro.verify import verify_paths

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
SMOKE = ["--agents", "10", "--seeds", "1"]


def cli(*args: str, cwd: Path | None = None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "repro.cli", *args], cwd=cwd or REPO, capture_output=True, text=True,
                          **kw)


def outputs(folder: Path) -> dict[str, str]:
    """SHA-256 of every output file of a reproduction (not sidecars, timings or the task cache)."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and not provenance.is_sidecar(p)
            and p.name != "timings.json" and "tasks" not in p.relative_to(folder).parts}


@pytest.fixture(scope="session")
def smoke(once) -> Path:
    """An uninterrupted smoke reproduction (in-process), made once for every worker; tests copy it
    before they change anything."""
    return once("smoke", lambda out: reproduce(out, Mode(agents=10, seeds=1)))


# --- atomic writes -----------------------------------------------------------------------------------

def test_a_failing_write_leaves_the_old_file_intact_and_no_temporary(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old contents\n")
    seen_during_write = []

    def half_then_fail(p: Path) -> None:
        p.write_text("new contents, half writ")
        seen_during_write.append(target.read_text())  # a reader during the write sees the old file
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_atomic(target, half_then_fail)
    assert seen_during_write == ["old contents\n"]
    assert target.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def _writer(table: Path) -> subprocess.Popen:
    """A child process in the middle of writing ``table`` (its temporary half written), until killed."""
    script = f"""
import sys, time
from pathlib import Path
from repro import provenance
def slow(p):
    with open(p, "w") as fh:
        fh.write("x\\n" + "3.0\\n" * 1000)
        fh.flush()
        print("writing", flush=True)
        time.sleep(60)
provenance.write_file(Path({str(table)!r}), slow, provenance.collect())
"""
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, cwd=REPO)
    assert proc.stdout.readline().strip() == "writing"
    return proc


def test_a_live_writers_temporary_is_kept_and_a_killed_ones_is_cleaned_at_once(tmp_path):
    table = tmp_path / "t.csv"
    provenance.write_csv(table, pd.DataFrame({"x": [1.0, 2.0]}))
    before = table.read_bytes()
    proc = _writer(table)
    try:
        temps = list(tmp_path.glob(f".*{LOCKED_SUFFIX}"))
        assert len(temps) == 1 and temps[0].stat().st_size > 0
        os.utime(temps[0], (time.time() - 3600, time.time() - 3600))  # old, but its writer is alive
        assert clean_temporaries(tmp_path) == [] and temps[0].exists()
        assert verify_paths([tmp_path]).ok  # a temporary is nobody's output
    finally:
        proc.send_signal(signal.SIGKILL)  # killed in the middle of the write
        proc.wait(timeout=30)
    os.utime(temps[0])  # young: a killed writer's temporary goes at once all the same
    assert table.read_bytes() == before and provenance.verify(table)  # the old pair, consistent
    assert clean_temporaries(tmp_path) == temps and not temps[0].exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv", "t.csv.provenance.json"]


def test_an_unmarked_temporary_is_cleaned_only_when_old(tmp_path):
    """One written by a version that did not lock: its writer may be alive, so only age tells."""
    old, young = tmp_path / f".a.csv.0a1b2c3d{TMP_SUFFIX}", tmp_path / f".b.csv.4e5f6a7b{TMP_SUFFIX}"
    old.write_text("x")
    young.write_text("x")
    os.utime(old, (time.time() - 120, time.time() - 120))
    assert clean_temporaries(tmp_path) == [old] and young.exists()


def test_a_writer_makes_a_new_temporary_if_a_cleaner_removed_its_first(tmp_path, monkeypatch):
    """The cleaner may take the lock between the temporary's creation and the writer's lock."""
    import repro.io as rio

    made: list[str] = []
    real = rio.tempfile.mkstemp

    def mkstemp(**kw):
        fd, name = real(**kw)
        made.append(name)
        if len(made) == 1:
            assert clean_temporaries(tmp_path) == [Path(name)]  # not locked yet: taken as an orphan
        return fd, name

    monkeypatch.setattr(rio.tempfile, "mkstemp", mkstemp)
    write_atomic(tmp_path / "t.txt", lambda p: p.write_text("done\n"))
    assert len(made) == 2 and (tmp_path / "t.txt").read_text() == "done\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.txt"]


def test_a_sweep_leaves_no_temporary_even_one_orphaned_during_it(tmp_path, monkeypatch):
    """Cleaned at the end as at the start: an orphan left during the run (a worker killed while
    writing) is gone when the run ends."""
    from repro.sweep.cache import TaskCache
    from repro.sweep.config import load
    from repro.sweep.runner import RunOptions, run_sweep

    cfg = tmp_path / "c.toml"
    cfg.write_text('[sweep]\nname = "c"\ntask = "test-counted"\nmodule = "sweep_helpers"\n[grid]\nx = [0, 1]\n')
    store = TaskCache.store

    def store_and_orphan(self, spec, result, prov):
        out = store(self, spec, result, prov)
        (self.folder / f".{spec.key}.json.killed00{LOCKED_SUFFIX}").write_text("{")  # unlocked, as a killed writer's
        return out

    monkeypatch.setattr(TaskCache, "store", store_and_orphan)
    res = run_sweep(load(cfg), RunOptions(out=tmp_path / "out", serial=True, progress=False))
    assert res.computed == 2 and res.removed_temporaries == 2
    assert not list((tmp_path / "out").rglob(f"*{TMP_SUFFIX}")) and verify_paths([tmp_path / "out"]).ok


def test_a_kill_between_the_file_and_its_sidecar_is_detected(tmp_path, monkeypatch):
    table = tmp_path / "t.csv"
    provenance.write_csv(table, pd.DataFrame({"x": [1.0]}))

    def killed(*a, **k):
        raise KeyboardInterrupt  # the process dies after the file's rename, before the sidecar's

    monkeypatch.setattr(provenance, "write", killed)
    with pytest.raises(KeyboardInterrupt):
        provenance.write_csv(table, pd.DataFrame({"x": [2.0, 3.0]}))
    monkeypatch.undo()
    with pytest.raises(provenance.IntegrityError, match="t.csv"):
        provenance.verify(table)
    assert not verify_paths([tmp_path]).ok


# --- provenance records ------------------------------------------------------------------------------

def test_every_sidecar_records_hash_size_mode_key_and_inputs(tmp_path):
    src = provenance.write_csv(tmp_path / "a.csv", pd.DataFrame({"x": [1.0]}), config={"mode": "quick", "n": 1})
    out = provenance.write_csv(tmp_path / "sub" / "b.csv", pd.DataFrame({"y": [2.0]}), config={"mode": "quick"},
                               inputs=provenance.inputs_of([src], tmp_path / "sub"))
    rec = provenance.read(out)
    assert rec["file"] == {"name": "b.csv", "sha256": hashlib.sha256(out.read_bytes()).hexdigest(),
                           "size": out.stat().st_size}
    assert rec["mode"] == "quick" and len(rec["config_key"]) == 20 and isinstance(rec["dirty"], (bool, type(None)))
    assert rec["inputs"] == [{"path": "../a.csv", "sha256": provenance.read(src)["file"]["sha256"], "mode": "quick",
                              "config_key": provenance.read(src)["config_key"]}]
    assert verify_paths([tmp_path]).ok
    src.write_text("x\n9.0\n")  # an input edited after the fact: both it and its output are named
    problems = verify_paths([out]).problems
    assert any("a.csv" in p and "SHA-256" in p for p in problems), problems


def test_repro_provenance_shows_the_sha256(tmp_path):
    table = provenance.write_csv(tmp_path / "t.csv", pd.DataFrame({"x": [1.0]}))
    r = cli("provenance", str(table))
    assert r.returncode == 0 and provenance.read(table)["file"]["sha256"] in r.stdout


# --- the reference data ------------------------------------------------------------------------------

def test_repro_verify_passes_on_the_reference_data():
    r = cli("verify", "data")
    assert r.returncode == 0, r.stdout + r.stderr
    tables = [p for p in DATA.iterdir() if p.suffix in (".csv", ".json") and not p.name.endswith(".provenance.json")]
    assert r.stdout.strip().splitlines()[-1].startswith(f"{len(tables)} files verified, 0 problems")


def test_no_reference_table_was_made_from_a_modified_tree():
    """The reference tables and the mutation report alike trace to a clean commit."""
    sides = sorted(DATA.glob("*.provenance.json"))
    tables = [p for p in DATA.iterdir() if p.suffix in (".csv", ".json") and not p.name.endswith(".provenance.json")]
    assert len(sides) == len(tables) >= 15 and {provenance.sidecar(t) for t in tables} == set(sides)
    for side in sides:
        rec = json.loads(side.read_text())
        assert rec["dirty"] is False and not rec["revision"].endswith("-dirty"), side.name


@pytest.mark.parametrize("damage", ["truncate", "delete-a-seed", "edit-sidecar"])
def test_repro_verify_fails_on_a_damaged_copy_of_the_data(tmp_path, damage):
    copy = tmp_path / "data"
    shutil.copytree(DATA, copy)
    table = copy / "section5_curves_quick.csv"
    if damage == "truncate":
        text = table.read_bytes()
        table.write_bytes(text[: int(0.9 * len(text))])
    elif damage == "delete-a-seed":
        frame = pd.read_csv(table)
        frame[frame.seed != frame.seed.max()].to_csv(table, index=False)
    else:
        side = provenance.sidecar(table)
        rec = json.loads(side.read_text())
        rec["file"]["size"] += 1
        side.write_text(json.dumps(rec))
    r = cli("verify", str(copy))
    assert r.returncode == 1
    assert "section5_curves_quick.csv" in r.stdout and "Traceback" not in r.stderr


# --- repro reproduce: verify, copy, stale manifests, resume -----------------------------------------------

def test_verify_passes_on_a_reproduction_and_names_any_changed_byte(smoke, tmp_path):
    assert verify_paths([smoke]).ok, verify_paths([smoke]).problems
    manifest = json.loads((smoke / "manifest.json").read_text())
    for rel in (manifest["results"]["so3"][0], manifest["figures"]["BI1"][0], manifest["tables"]["numbers"]):
        copy = tmp_path / rel.replace("/", "_")
        shutil.copytree(smoke, copy)
        f = copy / rel
        data = bytearray(f.read_bytes())
        data[len(data) // 2] ^= 1
        f.write_bytes(bytes(data))
        report = verify_paths([copy])
        assert not report.ok and any(str(f) in p for p in report.problems), report.problems


def test_a_copied_results_folder_is_self_contained(smoke, tmp_path):
    first, second = tmp_path / "A", tmp_path / "B"
    shutil.copytree(smoke, first)
    shutil.copytree(first, second)
    shutil.rmtree(first)  # nothing of B may point into A
    manifest = read_manifest(second)
    assert all(not Path(p).is_absolute() for ps in manifest["results"].values() for p in ps)
    assert verify_paths([second]).ok
    written = refresh_reference_data(second, manifest, tmp_path / "data")
    slug = Mode.from_name(manifest["mode"]).slug
    assert sorted(Path(p).name for p in written.values()) == sorted(
        f"section5_{k}_{slug}.csv" for k in ("numbers", "curves", "k_study", "eps_study"))
    report = verify_paths([tmp_path / "data"])
    assert report.ok and report.external > 0
    shutil.rmtree(second / "results")
    with pytest.raises(provenance.IntegrityError, match="results"):
        refresh_reference_data(second, manifest, tmp_path / "data")
    r = cli("verify", str(second))
    assert r.returncode == 1 and "results/brockett/seed0.npz is missing" in r.stdout


def test_refresh_refuses_smoke_results_and_a_stale_manifest(smoke, tmp_path):
    with pytest.raises(ReproInputError, match="replaces N"):
        refresh_from_results(smoke, data_dir=tmp_path / "data", allow_dirty=True)
    # a quick-mode folder whose results were overwritten by another run: the manifest's hashes catch it
    copy = tmp_path / "D"
    shutil.copytree(smoke, copy)
    mf = json.loads((copy / "manifest.json").read_text())
    mf["mode"] = "quick"
    (copy / "manifest.json").write_text(json.dumps(mf))
    with pytest.raises(provenance.IntegrityError, match="manifest.json"):
        refresh_from_results(copy, data_dir=tmp_path / "data", allow_dirty=True)
    (copy / "manifest.json").write_text('{"mode": "qu')  # truncated
    r = cli("reproduce", "--from-results", str(copy))
    assert r.returncode == 2 and "manifest.json" in r.stderr and "Traceback" not in r.stderr


def test_reproduce_killed_and_resumed_recomputes_only_unfinished_tasks(smoke, tmp_path):
    """Killed in-process after a few tasks, resumed on two Dask workers: the finished tasks are
    not recomputed, and every output equals the uninterrupted in-process run's bit for bit."""
    out = tmp_path / "D"
    cmd = [sys.executable, "-m", "repro.cli", "reproduce", *SMOKE, "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    tasks = out / "tasks"
    deadline = time.time() + 240
    while time.time() < deadline and len(list(tasks.glob("*.json"))) < 3 and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    finished = {p.name: p.stat().st_mtime_ns for p in tasks.glob("*.json")}
    assert len(finished) >= 3
    r = cli("reproduce", *SMOKE, "--out", str(out), "--workers", "2")  # resumed on a local Dask cluster
    assert r.returncode == 0, r.stderr
    total = json.loads((out / "timings.json").read_text())["tasks"]
    assert total["backend"]["backend"] == "local" and total["backend"]["workers"] == 2
    assert total["from_cache"] == len(finished) and total["computed"] == total["total"] - len(finished)
    assert {n: (tasks / n).stat().st_mtime_ns for n in finished} == finished  # not rewritten
    assert outputs(out) == outputs(smoke)  # bit for bit the uninterrupted in-process run's
    assert verify_paths([out]).ok
    assert not list(out.rglob(f"*{TMP_SUFFIX}"))  # the killed run's temporaries too, however young


# --- code fingerprints (what decides that a cached run is stale) ----------------------------------------

def test_a_fingerprint_ignores_docstrings_and_comments_but_not_code(tmp_path):
    from repro.fingerprint import code_text

    a, b, c = tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"
    a.write_text('"""Module."""\n\ndef f(x):\n    """Doc."""\n    return 2 * x  # twice\n')
    b.write_text('"""Another text."""\n\ndef f(x):\n    """Other doc."""\n    return 2 * x\n')
    c.write_text('"""Module."""\n\ndef f(x):\n    """Doc."""\n    return 3 * x  # twice\n')
    assert code_text(a) == code_text(b) != code_text(c)


def test_a_file_edited_in_the_same_process_gets_a_new_code_text(tmp_path):
    """The per-file caches of code_text and of the imports are keyed by the file's version: an edit is
    seen at once."""
    import os

    from repro.fingerprint import code_text, imported

    a = tmp_path / "a.py"
    a.write_text("def f(x):\n    import os\n    return 2 * x\n")
    before = code_text(a)
    assert imported(a, "a") == {"os"}
    a.write_text("def f(x):\n    import re\n    return 3 * x\n")  # same size, new code
    st = a.stat()
    os.utime(a, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))  # a later version even on a coarse clock
    assert code_text(a) != before
    assert imported(a, "a") == {"re"}  # an import inside a function, read from the new version


def test_the_run_fingerprint_covers_the_solvers_and_not_the_figures():
    from repro.fingerprint import closure

    runs = closure("repro.section5.runs")
    assert {"repro.particles.sde", "repro.particles.hybrid", "repro.examples.run", "repro.targets"} <= set(runs)
    assert not any(m.startswith(("repro.plotting", "repro.book", "repro.errata")) for m in runs)
    assert "repro.plotting.figures" in closure("repro.section5.registry")  # imported inside a function


def test_verify_names_an_input_replaced_by_another_consistent_file(tmp_path):
    """An input swapped for another file with its own valid sidecar (a stale result of another run)
    passes its own check; only the hash its output recorded can tell."""
    src = provenance.write_csv(tmp_path / "a.csv", pd.DataFrame({"x": [1.0]}), config={"mode": "quick"})
    out = provenance.write_csv(tmp_path / "b.csv", pd.DataFrame({"y": [2.0]}), config={"mode": "quick"},
                               inputs=provenance.inputs_of([src], tmp_path))
    provenance.write_csv(src, pd.DataFrame({"x": [9.0]}), config={"mode": "quick"})  # a consistent pair
    assert provenance.verify(src)
    problems = verify_paths([out]).problems
    assert problems == [f"{out.resolve()}: its input a.csv is not the file it was made from (SHA-256 differs)"]


@pytest.mark.parametrize("mode", [Mode(agents=10), Mode(seeds=1), Mode(agents=10, seeds=1)])
def test_a_smoke_mode_never_becomes_reference_data(mode, tmp_path):
    from repro.section5.reproduce import check_refresh

    assert not mode.reference and Mode.from_name(mode.name) == mode
    with pytest.raises(ReproInputError, match="replaces N"):
        check_refresh(mode, tmp_path, allow_dirty=True)
    assert Mode().reference and Mode(full=True).reference
