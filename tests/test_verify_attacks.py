"""``repro verify`` against deliberate tampering: each attack is caught with one line naming the file.

The folders are small and synthetic, written with :mod:`repro.provenance`'s and the task cache's
own writers (a results folder laid out as ``repro reproduce`` lays it out, a sweep folder as
``repro sweep`` does), so these tests take a few seconds in all.  What verify cannot catch (a
chain resealed up to its top) is described in docs/architecture.md, "What verify cannot catch".
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pandas as pd
import pytest

from repro import provenance
from repro.io import sha256_file
from repro.sweep.cache import TaskCache
from repro.sweep.keys import TaskSpec
from repro.verify import verify_paths

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
SUMMARY = " files verified, "


@pytest.fixture(autouse=True)
def _no_fsync(monkeypatch):
    """These folders are thrown away: skip the writers' fsync, which is most of their time."""
    monkeypatch.setattr(os, "fsync", lambda fd: None)


def problems(r) -> list[str]:
    """The problem lines of a ``repro verify`` run (every line but the summary)."""
    return [line for line in r.stdout.splitlines() if SUMMARY not in line]


def caught(r, name: str, *words: str) -> str:
    """The one problem line about ``name`` saying ``words``, after checking the run failed cleanly."""
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and r.stderr == "", r.stderr
    hits = [line for line in problems(r) if name in line and all(w in line for w in words)]
    assert len(hits) == 1, problems(r)
    return hits[0]


def edit(path: Path, change) -> None:
    """Change the JSON object in ``path`` in place (a list that ``change(obj)`` returns replaces it)."""
    obj = json.loads(path.read_text())
    new = change(obj)
    path.write_text(json.dumps(new if isinstance(new, list) else obj))


def seal(side_of: Path, input_path: Path) -> None:
    """Update the input hash that the sidecar of ``side_of`` records for ``input_path``."""
    def change(rec):
        for e in rec["inputs"]:
            if (side_of.parent / e["path"]).resolve() == input_path.resolve():
                e["sha256"] = sha256_file(input_path)
    edit(provenance.sidecar(side_of), change)


# --- folders ----------------------------------------------------------------------------------------

def data_copy(tmp_path: Path) -> Path:
    """The two numbers tables of data/ with their sidecars."""
    copy = tmp_path / "data"
    copy.mkdir()
    for slug in ("quick", "full"):
        for name in (f"section5_numbers_{slug}.csv", f"section5_numbers_{slug}.csv.provenance.json"):
            shutil.copy2(DATA / name, copy / name)
    return copy


def spec(i: int, task: str = "attack") -> TaskSpec:
    return TaskSpec(task=task, module="attack", version="1", params=(("x", i),))


def sweep_folder(root: Path, n: int) -> tuple[Path, TaskCache, list[TaskSpec]]:
    """A sweep folder as ``repro sweep`` writes it: n task records and the table naming them."""
    cache = TaskCache(root)
    specs = [spec(i) for i in range(n)]
    run = {"revision": "r", "dirty": False, "command": "repro sweep s.toml"}
    for s in specs:
        cache.store(s, {"outputs": {"value": float(dict(s.params)["x"])}, "seconds": 0.0, "host": "h"}, run)
    inputs = [provenance.input_entry(cache.path(s.key), root, {"mode": "sweep", "config_key": s.key}) for s in specs]
    rec = provenance.collect(config={"name": "s", "task": "attack"}, mode="sweep")
    table = provenance.write_csv(root / "s.csv", pd.DataFrame({"x": range(n)}), record=rec, inputs=inputs)
    return table, cache, specs


def results_folder(root: Path) -> Path:
    """A results folder as ``repro reproduce`` writes it: a task with its artifact, a result, a figure,
    a table, ``timings.json`` and the manifest whose sidecar names every file it lists."""
    mode = "quick"
    cache = TaskCache(root)
    s = spec(0, "run")
    cache.store(s, {"outputs": {"l1": 0.5}, "seconds": 0.0, "host": "h", "artifact": b"run bytes"}, {"revision": "r"})
    art = {"mode": mode, "config_key": s.key}
    result = root / "results" / "ex" / "seed0.npz"
    provenance.write_file(result, lambda p: p.write_bytes(b"run bytes"),
                          provenance.collect(seeds=[0], config={"name": "ex"}, mode=mode, key=s.key),
                          [provenance.input_entry(cache.artifact_path(s.key), result.parent, art)])
    figure = root / "figures" / "F.png"
    provenance.write_file(figure, lambda p: p.write_bytes(b"png"),
                          provenance.collect(config={"figure": "F", "example": "ex", "mode": mode}),
                          provenance.inputs_of([result], figure.parent))
    table = provenance.write_csv(root / "tables" / "t.csv", pd.DataFrame({"l1": [0.5]}),
                                 config={"table": "t", "mode": mode},
                                 inputs=[provenance.input_entry(cache.artifact_path(s.key), root / "tables", art)])
    provenance.write_file(root / "timings.json", lambda p: p.write_text("{}\n"),
                          provenance.collect(config={"mode": mode}))
    manifest = {"mode": mode, "results": {"ex": ["results/ex/seed0.npz"]}, "figures": {"F": ["figures/F.png"]},
                "tables": {"t": "tables/t.csv"}, "raw_numbers": {}}
    provenance.write_file(root / "manifest.json", lambda p: p.write_text(json.dumps(manifest)),
                          provenance.collect(config={"mode": mode}),
                          provenance.inputs_of([result, figure, table], root))
    return root


@pytest.fixture
def results(tmp_path) -> Path:
    folder = results_folder(tmp_path / "R")
    assert verify_paths([folder]).ok, verify_paths([folder]).problems
    return folder


# --- 1. a record describes the file it sits beside ---------------------------------------------------

def test_tables_swapped_with_their_sidecars_are_caught(tmp_path, in_process):
    copy = data_copy(tmp_path)
    assert in_process("verify", str(copy)).returncode == 0
    q, f = copy / "section5_numbers_quick.csv", copy / "section5_numbers_full.csv"
    for a, b in ((q, f), (provenance.sidecar(q), provenance.sidecar(f))):
        a.rename(tmp_path / "x")
        b.rename(a)
        (tmp_path / "x").rename(b)
    r = in_process("verify", str(copy))
    caught(r, "section5_numbers_quick.csv:", "section5_numbers_full.csv")
    caught(r, "section5_numbers_full.csv:", "section5_numbers_quick.csv")
    # the names put right as well: the mode each record holds is not the one its file name says
    for p in (q, f):
        edit(provenance.sidecar(p), lambda rec, p=p: rec["file"].update(name=p.name))
    r = in_process("verify", str(copy))
    caught(r, "section5_numbers_quick.csv:", "mode 'full'", "'quick'")
    caught(r, "section5_numbers_full.csv:", "mode 'quick'", "'full'")


def test_a_sidecar_whose_file_name_alone_was_edited_is_caught(tmp_path, in_process):
    copy = data_copy(tmp_path)
    edit(provenance.sidecar(copy / "section5_numbers_quick.csv"),
         lambda rec: rec["file"].update(name="section5_numbers_full.csv"))
    line = caught(in_process("verify", str(copy)), "section5_numbers_quick.csv:", "describes")
    assert "section5_numbers_full.csv" in line


def test_a_record_whose_mode_differs_from_its_configuration_is_caught(tmp_path, in_process):
    copy = data_copy(tmp_path)
    edit(provenance.sidecar(copy / "section5_numbers_quick.csv"), lambda rec: rec["config"].update(mode="full"))
    caught(in_process("verify", str(copy)), "section5_numbers_quick.csv:", "configuration", "'full'")


def test_a_table_renamed_with_a_name_put_right_is_caught_by_its_role(results, in_process):
    t = results / "tables" / "t.csv"
    u = results / "tables" / "u.csv"
    t.rename(u)
    provenance.sidecar(t).rename(provenance.sidecar(u))
    edit(provenance.sidecar(u), lambda rec: rec["file"].update(name="u.csv"))
    caught(in_process("verify", str(results / "tables")), "u.csv:", "table 't'")


def test_a_result_moved_to_another_seed_is_caught_by_its_role(results, in_process):
    res = results / "results" / "ex"
    (res / "seed0.npz").rename(res / "seed1.npz")
    provenance.sidecar(res / "seed0.npz").rename(provenance.sidecar(res / "seed1.npz"))
    edit(provenance.sidecar(res / "seed1.npz"), lambda rec: rec["file"].update(name="seed1.npz"))
    caught(in_process("verify", str(res)), "seed1.npz:", "seed")


# --- 2. task records: checked, once each, iteratively ------------------------------------------------

def test_every_task_record_of_a_sweep_is_verified(tmp_path, in_process):
    sweep_folder(tmp_path / "S", 72)
    r = in_process("verify", str(tmp_path / "S"))
    assert r.returncode == 0 and r.stdout.strip() == "73 files verified, 0 problems", r.stdout
    report = verify_paths([tmp_path / "S" / "s.csv"])  # the table alone: its records too, each once
    assert report.ok and report.checked == 73


def test_an_edited_task_record_is_caught_even_with_the_table_resealed(tmp_path, in_process):
    table, cache, specs = sweep_folder(tmp_path / "S", 3)
    rec_path = cache.path(specs[1].key)
    edit(rec_path, lambda rec: (rec["config"]["params"].update(x=7), rec["outputs"].update(value=7.0)))
    seal(table, rec_path)
    caught(in_process("verify", str(table)), f"{specs[1].key}.json:", "hash of its configuration")
    caught(in_process("verify", str(tmp_path / "S")), f"{specs[1].key}.json:", "hash of its configuration")


def test_a_task_record_with_outputs_that_are_not_numbers_is_caught(tmp_path, in_process):
    table, cache, specs = sweep_folder(tmp_path / "S", 2)
    edit(cache.path(specs[0].key), lambda rec: rec.update(outputs={"value": "high"}))
    seal(table, cache.path(specs[0].key))
    caught(in_process("verify", str(tmp_path / "S")), f"{specs[0].key}.json:", "outputs")


def _chain(folder: Path, n: int) -> list[Path]:
    """Files f0 <- f1 <- ... <- f(n-1), each made from the one before (plain writes: a long chain)."""
    folder.mkdir()
    files = []
    for i in range(n):
        p = folder / f"f{i}.txt"
        p.write_text(f"{i}\n")
        inputs = [{"path": files[-1].name, "sha256": sha256_file(files[-1]), "mode": None, "config_key": None}] \
            if files else []
        provenance.sidecar(p).write_text(json.dumps({"file": provenance.facts(p), "inputs": inputs,
                                                     "inputs_base": ".", "mode": None, "config_key": None}))
        files.append(p)
    return files


def test_an_input_chain_1500_deep_is_verified_without_recursion(tmp_path):
    files = _chain(tmp_path / "C", 1500)
    report = verify_paths([files[-1]])
    assert report.ok and report.checked == 1500, report.problems[:3]
    files[0].write_text("changed\n")  # the far end of the chain
    assert verify_paths([files[-1]]).problems == [
        f"{files[0].resolve()}: 8 bytes, its provenance record says 2 (truncated, edited or half-written)",
        f"{files[1].resolve()}: its input f0.txt is not the file it was made from (SHA-256 differs)"]


def test_a_cycle_in_the_input_chain_is_caught(tmp_path, in_process):
    a, b = _chain(tmp_path / "C", 2)
    edit(provenance.sidecar(a), lambda rec: rec.update(inputs=[{"path": "f1.txt", "sha256": sha256_file(b)}]))
    r = in_process("verify", str(a))
    line = caught(r, "cycle")
    assert "f0.txt" in line and "f1.txt" in line
    edit(provenance.sidecar(b), lambda rec: rec.update(inputs=[{"path": "f1.txt", "sha256": sha256_file(b)}]))
    caught(in_process("verify", str(b)), "f1.txt:", "cycle")  # made from itself


# --- 3. a results folder against its manifest -----------------------------------------------------------

def test_an_extra_figure_with_its_own_consistent_sidecar_is_caught(results, in_process):
    extra = results / "figures" / "X.png"
    provenance.write_file(extra, lambda p: p.write_bytes(b"not the paper's"),
                          provenance.collect(config={"figure": "X", "mode": "quick"}))
    assert provenance.verify(extra)
    caught(in_process("verify", str(results)), "X.png", "not listed in its manifest")


def test_a_listed_file_missing_with_its_sidecar_is_caught(results, in_process):
    (results / "figures" / "F.png").unlink()
    provenance.sidecar(results / "figures" / "F.png").unlink()
    caught(in_process("verify", str(results)), "F.png", "listed in", "missing")


def test_a_manifest_listing_that_differs_from_its_sealed_inputs_is_caught(results, in_process):
    mf = results / "manifest.json"
    edit(mf, lambda m: m["figures"].update(F=[]))  # and the manifest resealed by its own sidecar
    provenance.write(mf, provenance.read(mf))
    caught(in_process("verify", str(results)), "manifest.json:", "figures/F.png", "not in its listing")


def test_a_manifest_set_to_external_inputs_is_caught(results, in_process):
    edit(provenance.sidecar(results / "manifest.json"), lambda rec: rec.update(inputs_base="external"))
    (results / "figures" / "F.png").write_bytes(b"another figure")  # which only the manifest's hash would tell
    provenance.write(results / "figures" / "F.png", provenance.read(results / "figures" / "F.png"))
    r = in_process("verify", str(results))
    caught(r, "manifest.json:", "inputs_base")
    caught(r, "manifest.json:", "figures/F.png", "SHA-256 differs")


def test_an_input_set_to_external_inputs_is_caught_by_the_record_that_names_it(results, in_process):
    res = results / "results" / "ex" / "seed0.npz"
    edit(provenance.sidecar(res), lambda rec: rec.update(inputs_base="external"))
    caught(in_process("verify", str(results / "figures" / "F.png")), "F.png:", "seed0.npz", "inputs_base")


def test_a_sweep_table_set_to_external_inputs_still_checks_its_records(tmp_path, in_process):
    table, cache, specs = sweep_folder(tmp_path / "S", 2)
    edit(provenance.sidecar(table), lambda rec: rec.update(inputs_base="external"))
    edit(cache.path(specs[0].key), lambda rec: rec["config"]["params"].update(x=9))
    seal(table, cache.path(specs[0].key))
    caught(in_process("verify", str(tmp_path / "S")), f"{specs[0].key}.json:", "hash of its configuration")


# --- 4. malformed records: one line each, never a TypeError ---------------------------------------------

MALFORMED = {
    "sha256 an int": (lambda r: r["file"].update(sha256=5), "file.sha256"),
    "sha256 not hex": (lambda r: r["file"].update(sha256="z" * 64), "file.sha256"),
    "size negative": (lambda r: r["file"].update(size=-1), "file.size"),
    "size a string": (lambda r: r["file"].update(size="682"), "file.size"),
    "size a bool": (lambda r: r["file"].update(size=True), "file.size"),
    "no file": (lambda r: r.pop("file"), "file"),
    "file a list": (lambda r: r.update(file=[1]), "file"),
    "name not a string": (lambda r: r["file"].update(name=None), "file.name"),
    "inputs an object": (lambda r: r.update(inputs={"path": "a"}), "inputs"),
    "input an int": (lambda r: r.update(inputs=[5]), "inputs[0]"),
    "input path an int": (lambda r: r["inputs"][0].update(path=5), "inputs[0].path"),
    "input path a list": (lambda r: r["inputs"][0].update(path=["a"]), "inputs[0].path"),
    "input path absolute": (lambda r: r["inputs"][0].update(path="/etc/passwd"), "inputs[0].path"),
    "input path with NUL": (lambda r: r["inputs"][0].update(path="a\x00b"), "inputs[0].path"),
    "input sha256 short": (lambda r: r["inputs"][0].update(sha256="abc"), "inputs[0].sha256"),
    "input without sha256": (lambda r: r["inputs"][0].pop("sha256"), "inputs[0].sha256"),
    "input mode an int": (lambda r: r["inputs"][0].update(mode=1), "inputs[0].mode"),
    "inputs_base unknown": (lambda r: r.update(inputs_base="elsewhere"), "inputs_base"),
    "mode an int": (lambda r: r.update(mode=5), "mode"),
    "config_key a list": (lambda r: r.update(config_key=["k"]), "config_key"),
    "dirty a string": (lambda r: r.update(dirty="no"), "dirty"),
    "a list, not an object": (lambda r: [r], "not a JSON object"),
}


@pytest.mark.parametrize("damage", sorted(MALFORMED))
def test_a_malformed_sidecar_is_one_line(tmp_path, damage):
    copy = data_copy(tmp_path)
    table = copy / "section5_numbers_quick.csv"
    change, field = MALFORMED[damage]
    edit(provenance.sidecar(table), change)
    report = verify_paths([copy])
    assert len(report.problems) == 1 and str(table) in report.problems[0] and field in report.problems[0], \
        report.problems
    with pytest.raises(provenance.IntegrityError, match=str(table.name)):
        provenance.verify(table)


def test_a_malformed_sidecar_through_the_command_line(tmp_path, in_process):
    copy = data_copy(tmp_path)
    edit(provenance.sidecar(copy / "section5_numbers_full.csv"), lambda r: r["file"].update(sha256=5))
    caught(in_process("verify", str(copy / "section5_numbers_full.csv")), "section5_numbers_full.csv", "file.sha256")
    (provenance.sidecar(copy / "section5_numbers_quick.csv")).write_text('{"file": ')
    caught(in_process("verify", str(copy)), "section5_numbers_quick.csv", "not valid JSON")


@pytest.mark.parametrize("damage", ["artifact sha256 an int", "artifact a string", "outputs a list", "config a list",
                                    "key missing", "a list"])
def test_a_malformed_task_record_is_one_line(tmp_path, damage):
    table, cache, specs = sweep_folder(tmp_path / "S", 1)
    p = cache.path(specs[0].key)
    change = {"artifact sha256 an int": lambda r: r.update(artifact={"file": "x.npz", "sha256": 5, "size": 1}),
              "artifact a string": lambda r: r.update(artifact="x.npz"),
              "outputs a list": lambda r: r.update(outputs=[1.0]),
              "config a list": lambda r: r.update(config=[1]),
              "key missing": lambda r: r.pop("key"),
              "a list": lambda r: [r]}[damage]
    edit(p, change)
    seal(table, p)
    report = verify_paths([tmp_path / "S"])
    assert len(report.problems) == 1 and p.name in report.problems[0], report.problems


# --- 5. nothing to verify; 6. an empty path ------------------------------------------------------------

def test_a_folder_with_nothing_to_verify_fails(tmp_path, in_process):
    (tmp_path / "empty").mkdir()
    caught(in_process("verify", str(tmp_path / "empty")), "empty", "nothing to verify")
    loop = tmp_path / "S" / "tasks"
    loop.mkdir(parents=True)
    (loop / "a.json").symlink_to(loop / "a.json")  # a symlink loop, the folder's only entry
    r = in_process("verify", str(tmp_path / "S"))
    caught(r, "a.json", "symbolic link")
    caught(r, "S:", "nothing to verify")


def test_repro_provenance_of_an_empty_path_is_one_line(in_process):
    r = in_process("provenance", "")
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "names no file" in r.stderr
