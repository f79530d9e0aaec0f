"""The mutation harness (repro.mutation, ``repro mutate``): the curated list, applying a mutant,
the choice of tests, the kill matrix.  Fast; the real harness run is marked slow."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pandas as pd
import pytest

from repro import mutation as M
from repro import provenance
from repro.errors import ReproInputError

ROOT = Path(__file__).resolve().parent.parent
#: every module that computes has at least one mutant
COVERED = ("repro/grid/operator.py", "repro/grid/builders.py", "repro/grid/manifold_builders.py",
           "repro/grid/stepping.py", "repro/grid/spectrum.py", "repro/grid/norms.py", "repro/grid/kernels.py",
           "repro/semilinear/reactions.py", "repro/semilinear/solver.py", "repro/semilinear/compare.py",
           "repro/particles/sde.py", "repro/particles/reflection.py", "repro/particles/hybrid.py",
           "repro/particles/kde.py", "repro/particles/ensemble.py", "repro/particles/rng.py", "repro/spaces/boxes.py",
           "repro/spaces/sphere.py", "repro/spaces/so3.py", "repro/feedback.py", "repro/targets.py", "repro/io.py",
           "repro/provenance.py", "repro/sweep/keys.py", "repro/sweep/cache.py", "theorems/registry.py",
           "theorems/particles_common.py")
#: the five defects the suite was blind to, by mutant id
NAMED = ("io-write-straight-to-target", "grid-sphere-pole-theta-edges", "sde-midpoint-reads-end",
         "hybrid-diffusion-sqrt-dt", "registry-no-bonferroni")

ENTRY = """
[[mutant]]
id = "m1"
file = "pkg/a.py"
find = "x = 1"
replace = "x = 2"
reason = "a wrong constant"
"""


def _mutant(find: str = "x = 1", replace: str = "x = 2", file: str = "pkg/a.py") -> M.Mutant:
    return M.Mutant("m", file, find, replace, "reason")


def test_the_curated_list_applies_to_the_checkout_once_each_and_covers_every_module():
    mutants = M.load_mutants(ROOT / M.MUTANTS_FILE)
    assert len(mutants) >= 35
    M.check_applicable(mutants, ROOT)  # each find text occurs exactly once
    files = {m.file for m in mutants}
    assert set(COVERED) <= files, sorted(set(COVERED) - files)
    assert set(NAMED) <= {m.id for m in mutants}
    for m in mutants:
        assert m.tests, f"{m.id} names no tests"
        files = [t.split("::")[0] for t in m.tests]
        assert all(f.endswith(".py") and (ROOT / f).is_file() for f in files), m.id
        assert m.equivalent is False or m.note


def test_applying_a_mutant_changes_exactly_one_place_and_restoring_gives_the_same_bytes_and_time(tmp_path):
    f = tmp_path / "pkg" / "a.py"
    f.parent.mkdir()
    text = "a = 0\nx = 1\nb = 0\n" * 1 + "c = 3\n"
    f.write_text(text)
    os.utime(f, ns=(1_000_000_000, 1_000_000_000))
    with M.applied(_mutant(), tmp_path) as path:
        new = path.read_text().splitlines()
        changed = [i for i, (u, v) in enumerate(zip(text.splitlines(), new)) if u != v]
        assert changed == [1] and new[1] == "x = 2" and len(new) == len(text.splitlines())
    assert f.read_text() == text and f.stat().st_mtime_ns == 1_000_000_000


def test_an_absent_or_ambiguous_find_text_is_a_one_line_error(tmp_path):
    with pytest.raises(ReproInputError, match="does not occur"):
        M.mutated_text(_mutant(find="y = 1"), "x = 1\n")
    with pytest.raises(ReproInputError, match="occurs 2 times"):
        M.mutated_text(_mutant(), "x = 1\nx = 1\n")
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "a.py").write_text("x = 1\nx = 1\n")
    with pytest.raises(ReproInputError, match="occurs 2 times"):
        M.check_applicable([_mutant()], tmp_path)
    with pytest.raises(ReproInputError, match="does not exist"):
        M.check_applicable([_mutant(file="pkg/b.py")], tmp_path)
    assert (tmp_path / "pkg" / "a.py").read_text() == "x = 1\nx = 1\n"  # nothing was written


@pytest.mark.parametrize("text,message", [
    (ENTRY.replace('reason = "a wrong constant"', 'reason = "r"\ncolour = "red"'), "unknown key"),
    (ENTRY.replace('reason = "a wrong constant"\n', ""), "lacks reason"),
    (ENTRY + ENTRY, "used twice"),
    (ENTRY.replace('replace = "x = 2"', 'replace = "x = 1"'), "by itself"),
    (ENTRY + "equivalent = true\n", "without a note"),
    (ENTRY + 'tests = "tests/test_a.py"\n', "tests must be a list"),
    ("[[mutant]\n", "not valid TOML"),
    ("x = 1\n", "no \\[\\[mutant\\]\\]"),
])
def test_a_bad_mutant_list_is_a_one_line_error(text, message):
    with pytest.raises(ReproInputError, match=message) as err:
        M.parse_mutants(text)
    assert "\n" not in str(err.value)


def test_unknown_ids_are_named():
    mutants = M.parse_mutants(ENTRY)
    assert M.select(mutants, None) == mutants and M.select(mutants, ["m1"]) == mutants
    with pytest.raises(ReproInputError, match="unknown mutant id.*nope"):
        M.select(mutants, ["m1", "nope"])


def test_derived_tests_follow_imports_through_the_package():
    tests = M.derived_tests(ROOT, "repro/grid/norms.py")
    assert "tests/test_grid.py" in tests  # imports repro.grid.norms directly
    assert "tests/test_theorems.py" in tests  # through the checks
    assert M.module_name("repro/grid/__init__.py") == "repro.grid"
    assert M.tests_of(M.Mutant("m", "repro/io.py", "a", "b", "r", ("tests/test_x.py",)), ROOT) == ["tests/test_x.py"]


def test_compiled_caches_are_reset_to_the_baseline_less_the_mutated_module_and_its_importers(tmp_path):
    root, snap = tmp_path / "root", tmp_path / "snap"
    for name, text in {"a.py": "from repro import b\n", "b.py": "x = 1\n", "c.py": "y = 2\n"}.items():
        (root / "repro" / "__pycache__").mkdir(parents=True, exist_ok=True)
        (root / "repro" / name).write_text(text)
        (root / "repro" / "__pycache__" / f"{name[0]}.f-1.py311.nbi").write_text("baseline")
    assert M.snapshot_caches(root, snap) == 3
    assert sorted(p.name for p in M.dependents(root, "repro/b.py")) == ["a.py", "b.py"]
    (root / "repro" / "__pycache__" / "c.f-1.py311.nbi").write_text("a mutant's code")
    M.reset_caches(root, snap, M.Mutant("m", "repro/b.py", "x = 1", "x = 2", "r"))
    left = {p.name: p.read_text() for p in (root / "repro" / "__pycache__").iterdir()}
    assert left == {"c.f-1.py311.nbi": "baseline"}


def test_the_first_failure_is_read_from_the_junit_report(tmp_path):
    xml = tmp_path / "j.xml"
    xml.write_text('<testsuites><testsuite><testcase classname="tests.test_a" name="test_ok"/>'
                   '<testcase classname="tests.test_a" name="test_b[x-1]"><failure message="m"/></testcase>'
                   '<testcase classname="tests.test_a" name="test_c"><error message="m"/></testcase>'
                   "</testsuite></testsuites>")
    assert M._first_failure(xml) == "tests/test_a.py::test_b[x-1]"
    cmd = M.pytest_command(["tests/test_a.py"], "fast", xml, "python")
    assert cmd[:3] == ["python", "-m", "pytest"] and "-x" in cmd and "no:cacheprovider" in cmd
    assert cmd[cmd.index("-k") + 1] == "fast" and cmd[-1] == "tests/test_a.py"


def test_the_kill_matrix_is_csv_and_json_with_provenance(tmp_path):
    a, b = M.Mutant("a", "repro/io.py", "x", "y", "one"), M.Mutant("b", "repro/io.py", "u", "v", "two, with a comma")
    results = [M.Result(a, True, "tests/test_io.py::test_x", 1.234, ["tests/test_io.py"]),
               M.Result(b, False, None, 2.0, ["tests/test_io.py"])]
    csv, js = M.write_matrix(results, tmp_path / "m.csv", tmp_path / "m.json", {"timeout": 60.0}, {"total": 3.2})
    frame = provenance.read_csv(csv, keep_default_na=False)  # verified against its sidecar
    assert tuple(frame.columns) == M.COLUMNS
    assert frame["killed"].tolist() == ["yes", "no"] and frame["first_failing_test"].tolist()[1] == ""
    assert frame["reason"].tolist()[1] == "two, with a comma" and frame["seconds"].tolist() == [1.23, 2.0]
    doc = json.loads(js.read_text())
    provenance.verify(js)
    assert (doc["killed"], doc["total"]) == (1, 2) and doc["mutants"][0]["find"] == "x"
    assert provenance.read(csv)["killed"] == 1 and M.kill_rate(results) == (1, 2)
    assert isinstance(M.frame(results), pd.DataFrame)


def test_a_matrix_is_read_back_and_updated_row_by_row(tmp_path):
    a, b = M.Mutant("a", "repro/io.py", "x", "y", "one"), M.Mutant("b", "repro/io.py", "u", "v", "two")
    old = [M.Result(a, True, "tests/t.py::x", 1.0, ["tests/t.py"]), M.Result(b, False, None, 2.0, ["tests/t.py"])]
    csv = M.write_matrix(old, tmp_path / "m.csv", None, {}, {"total": 3.0})[0]
    back = M.read_matrix(csv, [a, b])
    assert [(r.mutant.id, r.killed, r.first_failing_test, r.tests) for r in back] == \
        [("a", True, "tests/t.py::x", ["tests/t.py"]), ("b", False, None, ["tests/t.py"])]
    new = M.merge([a, b], back, [M.Result(b, True, "tests/u.py::y", 4.0, ["tests/u.py"])])
    assert [(r.mutant.id, r.killed) for r in new] == [("a", True), ("b", True)] and M.kill_rate(new) == (2, 2)


def test_the_scratch_copy_holds_the_checkout_files(tmp_path):
    names = M.checkout_files(ROOT)
    assert "repro/mutation.py" in names and "tests/mutants.toml" in names and "pyproject.toml" in names
    assert not any(n.startswith(".venv/") or "__pycache__" in n for n in names)


@pytest.mark.slow
def test_the_harness_kills_a_mutant_in_a_scratch_copy(tmp_path):
    """The real harness on one mutant: baseline, mutant, matrix (a few minutes)."""
    mutants = M.select(M.load_mutants(ROOT / M.MUTANTS_FILE), ["registry-no-bonferroni"])
    results, wall = M.run(ROOT, mutants, timeout=300, progress=False)
    assert results[0].killed and "test_alpha_is_the_family_rate" in results[0].first_failing_test
    assert wall["baseline"] > 0


def test_a_commit_copy_holds_the_committed_files_and_the_named_new_tests(tmp_path):
    rev = M.resolve_revision(ROOT, "HEAD")
    assert len(rev) == 40
    M.scratch_copy(ROOT, tmp_path, rev, ["tests/mutants.toml", "tests/no_such_file.py"])
    assert (tmp_path / "repro" / "__init__.py").is_file() and (tmp_path / "tests" / "mutants.toml").is_file()
    assert not (tmp_path / "tests" / "no_such_file.py").exists()
    with pytest.raises(ReproInputError, match="is not a commit"):
        M.resolve_revision(ROOT, "no-such-revision")
