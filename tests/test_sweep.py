"""repro sweep: keys and seeds, configs, serial = local cluster = loopback scheduler bit for bit,
kill -9 and resume, damaged caches, the progress bar, and one-line errors.

The cluster tests need dask.distributed (the ``dist`` extra); they fail, not skip, without it.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from repro.errors import ReproInputError
from repro.sweep import RunOptions, load, run_sweep
from repro.sweep.cache import TaskCache
from repro.sweep.config import parse

REPO = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent

DECAY = """
[sweep]
name = "decay"
task = "linear-decay"
replicates = 2
[fixed]
cells = 8
T = 0.05
delta = 0.1
[grid]
space = ["euclidean", "heisenberg"]
law = ["diffusion", "drift"]
"""


def counted_config(log: Path, n: int, sleep: float, name: str = "counted") -> str:
    return f"""
[sweep]
name = "{name}"
task = "test-counted"
module = "sweep_helpers"
[fixed]
sleep = {sleep}
log = "{log}"
[grid]
x = {list(range(n))}
"""


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(TESTS), e.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return e


def repro(*args: str, timeout: float = 240, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "repro.cli", *args], cwd=REPO, env=env(), capture_output=True,
                          text=True, timeout=timeout, **kw)


def need_distributed():
    try:
        import distributed  # noqa: F401
    except ImportError:
        pytest.fail("dask.distributed is required for the cluster tests: install the 'dist' extra")


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(text)
    return p


# --- keys, seeds, configs --------------------------------------------------------------------

def test_keys_depend_on_the_configuration_only(tmp_path):
    a = parse({"sweep": {"task": "linear-gap"}, "grid": {"delta": [1, 0.5], "law": ["ito", "drift"]}})
    b = parse({"sweep": {"task": "linear-gap", "name": "other"},
               "grid": {"law": ["drift", "ito"], "delta": [0.5, 1.0]}})  # other order, 1 vs 1.0, other name
    ka = {s.key: s for s in a.expand()}
    kb = {s.key: s for s in b.expand()}
    assert set(ka) == set(kb) and len(ka) == 4
    assert len({s.entropy for s in ka.values()}) == 4
    one = a.expand()[0]  # delta = 1.0, law = "ito", replicate 0, seed 0

    def keys(sweep=None, **fixed):
        return [s.key for s in parse({"sweep": {"task": "linear-gap", **(sweep or {})}, "grid": {"delta": [1.0]},
                                      "fixed": {"law": "ito", **fixed}}).expand()]

    assert keys() == [one.key]
    assert keys({"seed": 1}) != [one.key]
    two = keys({"replicates": 2})
    assert two[0] == one.key and two[1] != one.key
    assert keys(cells=9) != [one.key] and keys(cells=8) == [one.key]  # 8 is the default: the same task
    # the key and the task's first draw do not depend on the process (hash seed, imports)
    code = ("from repro.sweep.config import parse; import numpy as np; "
            "s = parse({'sweep': {'task': 'linear-gap'}, 'grid': {'delta': [1.0]}, 'fixed': {'law': 'ito'}}).expand()[0]; "
            "print(s.key, np.random.default_rng(s.seed_sequence()).random().hex())")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, check=True,
                         env={**env(), "PYTHONHASHSEED": "12345"}).stdout.split()
    assert out == [one.key, np.random.default_rng(one.seed_sequence()).random().hex()]


BAD = [
    ("malformed TOML", "[sweep\ntask = 'linear-gap'\n", "malformed TOML"),
    ("unknown parameter", "[sweep]\ntask = 'linear-gap'\n[grid]\ndleta = [0.1]\n", "unknown parameter(s) dleta"),
    ("empty grid", "[sweep]\ntask = 'linear-gap'\n[grid]\n", "the grid is empty"),
    ("empty axis", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = []\n", "[grid] delta has no values"),
    ("unknown task", "[sweep]\ntask = 'linear-gapp'\n[grid]\ndelta = [0.1]\n", "unknown task 'linear-gapp'"),
    ("wrong kind", "[sweep]\ntask = 'linear-gap'\n[grid]\ncells = [8, 'x']\n", "cells must be a number"),
    ("bad value", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = [0.1, -1.0]\n", "delta must be a positive"),
    ("bad choice", "[sweep]\ntask = 'linear-gap'\n[grid]\nlaw = ['ito', 'strat']\n", "'strat'"),
    ("repeated value", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = [0.1, 0.1]\n", "repeats a value"),
    ("fixed and grid", "[sweep]\ntask = 'linear-gap'\n[fixed]\ndelta = 0.1\n[grid]\ndelta = [0.2]\n", "both in [fixed]"),
    ("scalar axis", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = 0.1\n", "must be a list"),
    ("unknown section", "[sweep]\ntask = 'linear-gap'\n[grd]\ndelta = [0.1]\n", "unknown section(s) grd"),
    ("no task", "[sweep]\nname = 'x'\n[grid]\ndelta = [0.1]\n", "must name a task"),
    ("unknown module", "[sweep]\ntask = 't'\nmodule = 'no_such_module_xyz'\n[grid]\nx = [1]\n", "not a registered task module"),
    ("any module", "[sweep]\ntask = 't'\nmodule = 'this'\n[grid]\nx = [1]\n", "'this' is not a registered task module"),
]


@pytest.mark.parametrize("what,text,message", BAD, ids=[b[0] for b in BAD])
def test_bad_configs_are_one_line_errors(tmp_path, what, text, message):
    with pytest.raises(ReproInputError) as err:
        load(write(tmp_path, "bad.toml", text))
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_and_misnamed_config_files(tmp_path):
    with pytest.raises(ReproInputError, match="does not exist"):
        load(tmp_path / "none.toml")
    with pytest.raises(ReproInputError, match="must end in .toml"):
        load(write(tmp_path, "cfg.txt", DECAY))


def test_yaml_config_matches_toml(tmp_path):
    import yaml  # the test extra has PyYAML; for users YAML configs are optional

    t = load(write(tmp_path, "decay.toml", DECAY))
    import tomllib

    y = load(write(tmp_path, "decay.yaml", yaml.safe_dump(tomllib.loads(DECAY), sort_keys=False)))
    assert [s.key for s in y.expand()] == [s.key for s in t.expand()]


def test_example_configs_are_valid():
    paths = sorted((REPO / "examples" / "sweeps").glob("*.toml"))
    assert len(paths) >= 2
    for p in paths:
        cfg = load(p)
        assert cfg.size == len({s.key for s in cfg.expand()}) >= 2


def test_single_threaded_blas_matches_a_one_thread_process():
    import scipy.linalg  # noqa: F401  (single_threaded loads scipy's BLAS; load it before counting)

    from repro.sweep.threads import blas_threads, single_threaded

    code = ("import numpy as np, hashlib; rng = np.random.default_rng(7); A = rng.standard_normal((700, 700)); "
            "print(hashlib.sha256(np.linalg.eigh(A + A.T)[0].tobytes()).hexdigest())")
    one = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "OPENBLAS_NUM_THREADS": "1"}).stdout.strip()
    before = blas_threads()
    assert before, "no OpenBLAS found in the process"
    with single_threaded():
        assert set(blas_threads().values()) == {1}
        rng = np.random.default_rng(7)
        A = rng.standard_normal((700, 700))
        here = hashlib.sha256(np.linalg.eigh(A + A.T)[0].tobytes()).hexdigest()
    assert blas_threads() == before
    assert here == one


def test_execution_repeats_bit_for_bit_on_the_lobpcg_route():
    """Above DENSE_MAX nodes the gap comes from LOBPCG, whose AMG set-up draws from numpy's global
    stream; the runner seeds that stream per task (and restores it), so a task repeats exactly."""
    from repro.sweep.linear import DENSE_MAX
    from repro.sweep.runner import execute

    spec = parse({"sweep": {"task": "linear-gap"}, "grid": {"cells": [12]}}).expand()[0]
    np.random.seed(1)
    state = np.random.get_state()[1].copy()
    first, second = execute(spec.payload()), execute(spec.payload())
    assert "error" not in first, first.get("traceback")
    assert first["outputs"]["nodes"] > DENSE_MAX
    assert first["outputs"] == second["outputs"]
    assert (np.random.get_state()[1] == state).all()


# --- the same table everywhere -----------------------------------------------------------------

@pytest.fixture(scope="module")
def decay(tmp_path_factory):
    """The decay sweep run serially by the command line: (config path, table path)."""
    tmp = tmp_path_factory.mktemp("decay")
    cfg = write(tmp, "decay.toml", DECAY)
    r = repro("sweep", str(cfg), "--serial", "--out", str(tmp / "serial"))
    assert r.returncode == 0, r.stderr
    (table,) = [p for p in (tmp / "serial" / "decay.parquet", tmp / "serial" / "decay.csv") if p.exists()]
    return cfg, table


def _check_table(table: Path, n: int):
    import pandas as pd

    from repro import provenance

    frame = pd.read_parquet(table) if table.suffix == ".parquet" else pd.read_csv(table)
    assert len(frame) == n and frame["key"].is_unique
    rec = provenance.read(table)
    assert set(rec["seeds"]["entropy"]) == set(frame["key"])
    assert rec["config"]["task"] == "linear-decay" and rec["command"].startswith("repro sweep")
    return frame, rec


def test_serial_table_is_a_real_result(decay):
    cfg, table = decay
    frame, rec = _check_table(table, 8)
    assert rec["sweep"]["backend"] == "serial"
    # thm:stablin: ||y_T - f||_a <= exp(-lambda_1 T) ||y_0 - f||_a; mass and positivity exact
    assert (frame["log_margin"] <= 1e-12).all()
    assert (frame["mass_defect"] <= 1e-12).all() and (frame["min_density"] >= 0).all()
    # replicates differ (their own seeds); the deterministic gap does not
    assert frame.groupby(["space", "law"])["l1_0"].nunique().eq(2).all()
    assert frame.groupby(["space", "law"])["gap"].nunique().eq(1).all()


def test_local_cluster_gives_the_serial_table(decay, tmp_path):
    need_distributed()
    cfg, serial = decay
    r = repro("sweep", str(cfg), "--workers", "2", "--out", str(tmp_path), "--progress")
    assert r.returncode == 0, r.stderr
    table = tmp_path / serial.name
    assert sha(table) == sha(serial)
    _, rec = _check_table(table, 8)
    assert rec["sweep"]["backend"] == "local" and rec["sweep"]["workers"] == 2
    assert rec["sweep"]["memory_limit_per_worker"] > 0
    # a grid task declares the grid kernels only: the workers compiled (or loaded) those, nothing else
    assert set(rec["sweep"]["compiled"]) == {"grid"}, rec["sweep"]["compiled"]
    assert "8/8" in r.stderr and "Traceback" not in r.stderr  # the bar ran to the end on stderr
    assert r.stdout.count("\n") == 1 and "8 computed" in r.stdout


@pytest.fixture
def loopback_cluster(tmp_path):
    """A scheduler and one worker (no nanny, two threads) started on 127.0.0.1 for this test."""
    need_distributed()
    dask = str(Path(sys.executable).with_name("dask"))
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)], env=env(), cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not (sched_file.exists() and sched_file.stat().st_size):
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        # no nanny: the worker keeps the machine's BLAS threads, so only the task's own pinning helps
        procs.append(subprocess.Popen([dask, "worker", address, "--no-nanny", "--nthreads", "2", "--no-dashboard",
                                       "--host", "127.0.0.1", "--memory-limit", "4GiB"], env=env(), cwd=tmp_path,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        yield address
    finally:
        # the worker first, while its scheduler still answers its goodbye (a worker whose scheduler has
        # gone retries until its 20 s wait runs out), then the scheduler
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_loopback_scheduler_gives_the_serial_table(decay, tmp_path, loopback_cluster):
    cfg, serial = decay
    r = repro("sweep", str(cfg), "--scheduler", loopback_cluster, "--connect-timeout", "60", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    table = tmp_path / serial.name
    assert sha(table) == sha(serial)
    _, rec = _check_table(table, 8)
    assert rec["sweep"]["backend"] == "scheduler" and rec["sweep"]["scheduler"] == loopback_cluster
    assert rec["sweep"]["threads_per_worker"] == [2]


# --- kill -9 and resume ------------------------------------------------------------------------

def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_kill_9_then_rerun_computes_only_the_missing_tasks(tmp_path):
    need_distributed()
    log, out = tmp_path / "log.txt", tmp_path / "out"
    n = 10
    cfg = write(tmp_path, "counted.toml", counted_config(log, n, sleep=0.25))
    proc = subprocess.Popen([sys.executable, "-m", "repro.cli", "sweep", str(cfg), "--workers", "2", "--out", str(out)],
                            cwd=REPO, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "tasks").glob("*.json"))) < 3:
            assert proc.poll() is None, f"the sweep ended before it was killed: {proc.stderr.read()}"
            assert time.monotonic() < deadline, "no task finished in time"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        # the local cluster's worker processes outlive their parent briefly; they are ours to end
        deadline = time.monotonic() + 15
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.stderr.close()
    config = load(cfg)
    specs = config.expand()
    cache = TaskCache(out)
    done = {s.key for s in specs if cache.path(s.key).exists()}
    assert 3 <= len(done) < n, "kill -9 came too late to test anything"
    for s in specs:  # every record present is complete and valid
        if s.key in done:
            assert cache.load(s) is not None
    before = {k: cache.path(k).read_bytes() for k in done}
    lines_before = log.read_text().splitlines()

    result = run_sweep(config, RunOptions(out=out, serial=True, progress=False))
    new = [int(line.split()[0]) for line in log.read_text().splitlines()[len(lines_before):]]
    missing = sorted(int(dict(s.params)["x"]) for s in specs if s.key not in done)
    assert sorted(new) == missing  # each missing task computed once, no finished one again
    assert result.computed == len(missing) and result.cached == len(done)
    assert {k: cache.path(k).read_bytes() for k in done} == before
    assert all(cache.load(s) is not None for s in specs)  # every record complete and valid
    assert len(result.frame) == n and result.frame["x"].tolist() == list(range(n))
    # and the resumed table is the table of one uninterrupted run
    fresh = run_sweep(config, RunOptions(out=tmp_path / "fresh", serial=True, progress=False))
    assert sha(result.table) == sha(fresh.table)


def test_damaged_records_and_stale_temporaries_are_recomputed(tmp_path):
    log, out = tmp_path / "log.txt", tmp_path / "out"
    config = load(write(tmp_path, "c.toml", counted_config(log, 4, sleep=0.0)))
    first = run_sweep(config, RunOptions(out=out, serial=True, progress=False))
    specs = config.expand()
    cache = TaskCache(out)
    bad = cache.path(specs[1].key)
    bad.write_text(bad.read_text()[:40])  # a truncated record (not one the sweep could write)
    stale = cache.folder / f".{specs[2].key}.json.abc123.repro-tmp"
    stale.write_text("{")  # as left by kill -9 mid-write, two minutes ago
    os.utime(stale, (time.time() - 120, time.time() - 120))
    fresh = cache.folder / f".{specs[3].key}.json.def456.repro-tmp"
    fresh.write_text("{")  # as if another sweep were writing into the same folder now
    lines = len(log.read_text().splitlines())
    again = run_sweep(config, RunOptions(out=out, serial=True, progress=False))
    assert again.computed == 1 and again.cached == 3 and len(again.damaged) == 1 and again.removed_temporaries == 1
    assert [int(x.split()[0]) for x in log.read_text().splitlines()[lines:]] == [1]
    assert sha(again.table) == sha(first.table)
    assert not stale.exists() and fresh.exists()


def test_progress_bar_runs_to_the_end_without_changing_the_table(tmp_path):
    config = load(write(tmp_path, "c.toml", counted_config(tmp_path / "log", 5, sleep=0.0)))
    stream = io.StringIO()
    with_bar = run_sweep(config, RunOptions(out=tmp_path / "a", serial=True, progress=True, progress_file=stream))
    quiet = run_sweep(config, RunOptions(out=tmp_path / "b", serial=True, progress=False))
    assert "5/5" in stream.getvalue() and "counted" in stream.getvalue()
    assert sha(with_bar.table) == sha(quiet.table)
    assert with_bar.frame["x2"].tolist() == [float(x * x) for x in range(5)]


def test_csv_table_is_exact(tmp_path):
    import pandas as pd

    config = load(write(tmp_path, "c.toml", counted_config(tmp_path / "log", 3, sleep=0.0)))
    res = run_sweep(config, RunOptions(out=tmp_path, serial=True, progress=False, table_format="csv"))
    assert res.table.suffix == ".csv"
    back = pd.read_csv(res.table)
    assert back["value"].tolist() == res.frame["value"].tolist()


def test_failing_tasks_are_reported_in_one_line_and_the_others_cached(tmp_path):
    for fail, message in (("input", "x = 0 is not allowed"), ("nan", "output 'value' is nan")):
        text = counted_config(tmp_path / "log", 3, sleep=0.0) + f'fail = ["{fail}"]\n'
        config = load(write(tmp_path, f"{fail}.toml", text))
        with pytest.raises(ReproInputError) as err:
            run_sweep(config, RunOptions(out=tmp_path / fail, serial=True, progress=False))
        assert "3 of 3 task(s) failed" in str(err.value) and message in str(err.value) and "\n" not in str(err.value)
        assert len(list((tmp_path / fail / "errors").glob("*.txt"))) == 3


# --- one-line errors from the command line ----------------------------------------------------

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


CLI_BAD = [
    ("malformed", "[sweep]\ntask = = 'linear-gap'\n", [], "malformed TOML"),
    ("unknown parameter", "[sweep]\ntask = 'linear-gap'\n[grid]\nepsilon = [0.1]\n", [], "unknown parameter(s) epsilon"),
    ("empty grid", "[sweep]\ntask = 'linear-gap'\n[grid]\n", [], "the grid is empty"),
    ("unreachable scheduler", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = [0.1]\n",
     ["--scheduler", "tcp://127.0.0.1:{port}", "--connect-timeout", "2"], "cannot reach the Dask scheduler"),
    ("workers with serial", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = [0.1]\n", ["--serial", "--workers", "2"],
     "does not apply with --serial"),
]


@pytest.mark.parametrize("what,text,extra,message", CLI_BAD, ids=[c[0] for c in CLI_BAD])
def test_cli_bad_input_is_one_line(tmp_path, in_process, what, text, extra, message):
    """From the shell when a cluster is asked for, else in this process (no second interpreter start)."""
    if "--scheduler" in extra:
        need_distributed()
    cfg = write(tmp_path, "bad.toml", text)
    extra = [e.format(port=_free_port()) for e in extra]
    args = ("sweep", str(cfg), "--out", str(tmp_path / "out"), *extra)
    r = repro(*args, timeout=120) if "--scheduler" in extra else in_process(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("repro sweep: error: ") and message in lines[0]
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_missing_distributed_is_a_one_line_error(tmp_path):
    """Without the dist extra the default (cluster) mode says how to proceed; --serial still runs."""
    (tmp_path / "sitecustomize.py").write_text(
        "import sys\n"
        "class _Block:\n"
        "    @classmethod\n"
        "    def find_spec(cls, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('dask', 'distributed'):\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}')\n"
        "sys.meta_path.insert(0, _Block)\n")
    cfg = write(tmp_path, "c.toml", "[sweep]\ntask = 'linear-gap'\n[grid]\ndelta = [0.1]\n")
    e = {**env(), "PYTHONPATH": os.pathsep.join([str(tmp_path), env()["PYTHONPATH"]])}
    r = subprocess.run([sys.executable, "-m", "repro.cli", "sweep", str(cfg), "--out", str(tmp_path / "o")], cwd=REPO,
                       env=e, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "repro sweep: error: dask.distributed is not installed: pip install 'repro-density-stabilization[dist]', "
        "or run with --serial"]


# --- a Section V example as a sweep task ---------------------------------------------------------

EXAMPLE_SWEEP = """
[sweep]
name = "example-k"
task = "section5-example"
replicates = 2
[fixed]
example = "brockett-interacting"
n_agents = 200
horizon = 10.0
[grid]
k = [10.0, 500.0]
"""


def test_section5_example_task_sweeps_k_with_independent_replicates(tmp_path):
    import tomllib

    cfg = parse(tomllib.loads(EXAMPLE_SWEEP), str(tmp_path / "example-k.toml"))
    first = run_sweep(cfg, RunOptions(out=tmp_path / "out", serial=True, progress=False))
    frame = first.frame
    assert len(frame) == 4 and first.computed == 4
    assert frame.groupby("k")["run_seed"].nunique().eq(2).all()  # replicates have their own seeds
    assert (frame.agents == 200).all() and np.isfinite(frame.l1_end).all()
    # k = 500 stops agents faster than k = 10 (Section V, the k remark)
    by_k = frame.groupby("k")["moving_fraction_end"].mean()
    assert by_k[500.0] < by_k[10.0]
    again = run_sweep(cfg, RunOptions(out=tmp_path / "out", serial=True, progress=False))
    assert again.computed == 0 and again.frame.equals(frame)


def test_section5_example_task_rejects_k_without_interaction(tmp_path):
    """Refused as the config is read (the task's budget builds each grid point's configuration), before any task runs."""
    import tomllib

    with pytest.raises(ReproInputError, match="k = 10.0: k applies to the interacting examples"):
        cfg = parse(tomllib.loads(EXAMPLE_SWEEP.replace('"brockett-interacting"', '"brockett"')), str(tmp_path / "bad.toml"))
        run_sweep(cfg, RunOptions(out=tmp_path / "out", serial=True, progress=False))
    assert not (tmp_path / "out").exists()
