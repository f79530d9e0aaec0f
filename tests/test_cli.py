"""The command line: the check report format, and one-line errors for user mistakes."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from repro.errors import ReproInputError, require_density
from repro.spaces import get_space


def repro(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "repro.cli", *args], capture_output=True, text=True, timeout=600)


def test_check_json_fields(in_process):
    out = in_process("check", "chow/bracket-rank", "--json")
    assert out.returncode == 0, out.stderr
    records = json.loads(out.stdout)
    assert {r["space"] for r in records} >= {"euclidean", "heisenberg"}
    for r in records:
        for key in ("label", "title", "space", "passed", "measured", "bound", "margin", "negative_control", "seconds"):
            assert key in r
        assert set(r["negative_control"]) >= {"name", "caught"}
        assert r["passed"] and r["negative_control"]["caught"]
    # the one-line summary on stderr names the count, so stdout stays one JSON document
    last = out.stderr.strip().splitlines()[-1]
    assert last == f"{len(records)} checks, {len(records)} passed with their control caught, 0 not"


def test_check_table_and_list(in_process):
    out = in_process("check", "eq:Mainsys1hol")
    assert out.returncode == 0, out.stderr
    assert "eq:Mainsys1hol/adjoint-symbolic" in out.stdout and "control caught" in out.stdout
    listing = in_process("check", "--list")
    assert listing.returncode == 0 and "thm:stablin/gap" in listing.stdout


def test_bench_json_records_carry_their_same_run_baseline():
    out = repro("bench", "--json", "--quick", "grid", "particles-kde")
    assert out.returncode == 0 and out.stderr == "", out.stderr
    records = json.loads(out.stdout)
    names = [r["name"] for r in records]
    assert "triad bandwidth" in names and any(n.startswith("spmv") for n in names), names
    assert any(n.startswith("particles-kde") for n in names), names
    for r in records:
        assert {"name", "value", "unit", "baseline", "ratio"} <= set(r), r
        assert np.isfinite(r["value"]) and r["value"] > 0, r
        assert (r["baseline"] is None) == (r["ratio"] is None), r
        if r["ratio"] is not None:  # the ratio is the figure over its baseline, either way up
            assert r["baseline"] > 0 and min(abs(r["ratio"] / (r["value"] / r["baseline"]) - 1),
                                             abs(r["ratio"] / (r["baseline"] / r["value"]) - 1)) < 1e-9, r
    spmv = next(r for r in records if r["name"].startswith("spmv"))
    triad = next(r for r in records if r["name"] == "triad bandwidth")
    assert spmv["baseline"] == triad["value"]  # the bandwidth of the same run


@pytest.mark.parametrize("args", [
    ("check", "thm:nonexistent"),
    ("check", "chow", "--space", "torus"),
    ("bench", "nonexistent-benchmark"),
    ("check", "--profile", "thorough", "nonexistent"),  # from the shell: it sets the process's profile
])
def test_user_errors_are_one_line(args, in_process):
    out = repro(*args) if "--profile" in args else in_process(*args)
    assert out.returncode == 2
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    assert "error" in lines[0]


def test_unknown_space_and_bad_density():
    with pytest.raises(ReproInputError, match="unknown space"):
        get_space("torus")
    w = np.full(4, 0.25)
    with pytest.raises(ReproInputError, match="nonnegative"):
        require_density("y0", [1.0, -1.0, 2.0, 2.0], w)
    with pytest.raises(ReproInputError, match="integrates to"):
        require_density("y0", [1.0, 1.0, 1.0, 2.0], w)
    with pytest.raises(ReproInputError, match="positive finite integral"):
        require_density("y0", [0.0, 0.0, 0.0, 0.0], w)
    with pytest.raises(ReproInputError, match="shape"):
        require_density("y0", [1.0, 1.0], w)
    with pytest.raises(ReproInputError, match="non-finite"):
        require_density("y0", [1.0, np.inf, 1.0, 1.0], w)
    assert np.allclose(require_density("y0", [1.0, 1.0, 1.0, 1.0], w), 1.0)


def test_help_and_a_bad_argument_do_not_import_the_solvers():
    """Every test, script and user that calls the command pays its start-up: parsing the command line
    (every subcommand's arguments) must not import numba, scipy or the solvers."""
    code = ("import sys\nfrom repro.cli import main\nfor argv in (['--help'], ['sweep', 'no-such.toml']):\n"
            "    try:\n        main(argv)\n    except SystemExit:\n        pass\n"
            "heavy = ('numba', 'scipy', 'matplotlib', 'repro.particles', 'repro.grid')\n"
            "heavy = sorted(m for m in heavy if m in sys.modules)\n"
            "print('heavy:' + ','.join(heavy))\n")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # a set MPLBACKEND is validated by matplotlib
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "usage: repro" in r.stdout and "does not exist" in r.stderr  # both ran
    assert r.stdout.strip().splitlines()[-1] == "heavy:", f"imported at start-up: {r.stdout.strip().splitlines()[-1]}"
