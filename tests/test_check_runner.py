"""``repro check --jobs N``: the records of ``--jobs 1``, the parent's profile in every worker, the ETA table."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from theorems import profiles
from theorems.registry import Record, select
from theorems.runner import (
    Progress,
    expected_seconds,
    load_durations,
    record_durations,
    run_pairs,
    units,
    without_timing,
)

#: cheap checks of each kind: symbolic, hypothesis-driven, statistical (compiled particle kernels)
CHEAP = ["chow/bracket-rank", "opprop1hol/self-adjoint", "eq:SDEhol/particles-stationary-uniform"]


def _check_json(*args: str, env: dict[str, str] | None = None) -> list[dict]:
    out = subprocess.run([sys.executable, "-m", "repro.cli", "check", "--json", *args], capture_output=True, text=True,
                         timeout=600, env={**os.environ, **(env or {})})
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_two_jobs_give_the_records_of_one_job_in_the_same_order():
    """Two spawned workers (what ``repro check --jobs 2`` runs) against the same pairs run by one job in
    this process (``--jobs 1``); ``on_start`` is called once, when the workers run, and by one job at once."""
    import multiprocessing

    pairs = select(CHEAP, ["heisenberg", "sphere"])
    seen: list[int] = []
    serial = [r.to_json() for r in run_pairs(pairs, on_start=lambda: seen.append(0))]
    parallel = [r.to_json() for r in run_pairs(pairs, jobs=2,
                                               on_start=lambda: seen.append(len(multiprocessing.active_children())))]
    assert seen == [0, 2]
    serial, parallel = json.loads(json.dumps(serial)), json.loads(json.dumps(parallel))
    assert len(serial) == 5
    assert [without_timing(r) for r in parallel] == [without_timing(r) for r in serial]
    assert all("seconds" in r for r in parallel)


def test_the_profile_flag_beats_the_environment_in_every_worker():
    args = ("opprop1hol/self-adjoint", "--space", "euclidean", "--space", "heisenberg", "--profile", "thorough")
    parallel = _check_json(*args, "--jobs", "2", env={"REPRO_PROFILE": "ci"})
    # the same pairs under ci, in this process when it runs under ci (no second interpreter start)
    ci = [r.to_json() for r in run_pairs(select([args[0]], ["euclidean", "heisenberg"]))] \
        if profiles.active() == "ci" else _check_json(*args[:-2], env={"REPRO_PROFILE": "ci"})
    assert len(parallel) == len(ci) == 2
    assert all(p["details"]["examples"] > 2 * c["details"]["examples"] for p, c in zip(parallel, ci))


def test_a_worker_runs_the_pairs_of_one_module_on_one_space_in_order():
    pairs = select(["thm:stablin/gap", "thm:stablin/decay", "chow/bracket-rank"], ["euclidean", "sphere"])
    groups = units(pairs)
    assert sorted(i for g in groups for i in g) == list(range(len(pairs)))
    for g in groups:
        assert g == sorted(g)
        assert len({(pairs[i][0].run.__module__, pairs[i][1]) for i in g}) == 1
    assert len(groups) == 4


def test_expected_seconds_read_the_table_and_fall_back_to_the_median_of_their_kind():
    pairs = select(["chow/bracket-rank", "eq:SDEhol/particles-weak-order"], ["euclidean", "heisenberg", "sphere"])
    table = {"chow/bracket-rank": {"euclidean": 2.0, "heisenberg": 6.0, "so3": 1.0}, "other/part": {"so3": 99.0},
             "consistency/heisenberg-richardson-order": {"heisenberg": 300.0}}
    assert expected_seconds(pairs, table) == [2.0, 6.0, 2.0, 300.0]
    assert expected_seconds(pairs, {}) == [1.0, 1.0, 1.0, 1.0]


def _record(key: str, space: str, seconds: float) -> Record:
    label, part = key.split("/")
    return Record(label=label, part=part, title="", statement="", space=space, passed=True, measured=0.0, bound=0.0,
                  sense="<=", margin=0.0, quantity="", negative_control={}, seconds=seconds, in_hypothesis=None,
                  assumptions={}, hypotheses=[], details={}, source="")


def test_record_durations_rewrites_the_pairs_run_and_keeps_the_others(tmp_path: Path):
    path = tmp_path / "durations.json"
    record_durations([_record("a/x", "sphere", 1.234), _record("b/y", "so3", 5.0)], path)
    record_durations([_record("a/x", "sphere", 2.0)], path)
    assert load_durations(path) == {"a/x": {"sphere": 2.0}, "b/y": {"so3": 5.0}}
    assert load_durations(tmp_path / "missing.json") == {}


def test_the_bar_names_the_running_check_and_its_space(capsys: pytest.CaptureFixture[str]):
    pairs = select(["chow/bracket-rank"], ["sphere", "so3"])
    bar = Progress(pairs, [3.0, 1.0], show=True)
    bar.start([0])
    assert "chow/bracket-rank sphere (~3 s)" in capsys.readouterr().err
    bar.finish([0])
    bar.finish([0])  # an end reported twice counts once
    bar.start([1])
    err = capsys.readouterr().err
    assert "checks 1/2" in err and "chow/bracket-rank so3" in err and "75%" in err
    bar.close()


def test_a_job_count_below_one_is_a_one_line_error():
    out = subprocess.run([sys.executable, "-m", "repro.cli", "check", "chow/bracket-rank", "--jobs", "0"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "--jobs must be a whole number >= 1" in out.stderr


def test_the_drawn_inputs_do_not_depend_on_what_was_imported(tmp_path):
    """Hypothesis draws some values from a pool of literals of the local modules it has seen imported;
    theorems.profiles pins that pool to the sources of repro and theorems, so a check draws the same
    inputs alone, in the whole suite and in repro check.  A new local module's literals stay out."""
    (tmp_path / "extra_literals_module.py").write_text("SEEDS = (918273645, 0.123456789, 'a-new-string')\n")
    code = ("import sys\nimport theorems.profiles\n"
            "from hypothesis.internal.conjecture.providers import _get_local_constants\n"
            "before = sorted(map(repr, _get_local_constants().set_for_type('integer')))\n"
            f"sys.path.insert(0, {str(tmp_path)!r})\nimport extra_literals_module\n"
            "after = sorted(map(repr, _get_local_constants().set_for_type('integer')))\n"
            "print(len(before), before == after, '918273645' in after)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    size, same, leaked = r.stdout.split()
    assert int(size) > 20 and same == "True" and leaked == "False"


def test_the_pinned_pool_has_one_order_in_every_process(tmp_path):
    """Hypothesis draws a constant by its position in the pool, so the pool's order must not depend on
    the process: the same with other string hashing (PYTHONHASHSEED), and whether the pool was parsed
    from the sources or read back from the storage folder."""
    code = ("import theorems.profiles\nfrom hypothesis.internal.conjecture.providers import _get_local_constants\n"
            "c = _get_local_constants()\n"
            "print(repr([list(c.set_for_type(t)) for t in ('integer', 'float', 'bytes', 'string')]))\n")
    runs = []
    for seed in ("1", "2", "3"):  # the first parses the sources, the others read the stored pool
        env = {**os.environ, "PYTHONHASHSEED": seed, "HYPOTHESIS_STORAGE_DIRECTORY": str(tmp_path / "hyp")}
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
        assert r.returncode == 0, r.stderr
        runs.append(r.stdout)
    assert len(list((tmp_path / "hyp" / "constant-pools").glob("*.json"))) == 1
    assert runs[0] == runs[1] == runs[2] and len(runs[0]) > 1000
