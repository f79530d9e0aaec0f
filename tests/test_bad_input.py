"""Bad input: a one-line error naming the bad value, exit code 2 on the command line, no traceback,
and nothing started before the error.

Command-line cases run in-process (``repro.cli.main``) where that is equivalent; the cases
whose failure happened at interpreter start or exit (environment variables read at import, a
half-made Dask client collected at exit) run ``python -m repro.cli`` in a subprocess.  API cases
call the public function directly and expect :class:`ReproInputError`.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from repro import cli
from repro.errors import ReproInputError

ROOT = Path(__file__).resolve().parents[1]
CONFIG = str(ROOT / "examples" / "sweeps" / "linear-gap-laws.toml")
#: a location no process may write to, not even root's (sysfs); the cases using it need Linux
READ_ONLY = "/sys/repro-bad-input"

HUGE_SWEEP = """[sweep]
task = "linear-gap"
replicates = 100000000
[grid]
cells = [2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
delta = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
"""


@dataclass(frozen=True)
class Case:
    """One bad input: CLI arguments (``env`` set: in a subprocess) or an API call, and a fragment
    of the expected message that names the bad value."""

    names: str
    argv: tuple[str, ...] = ()
    call: Callable[[], object] | None = None
    env: dict[str, str] = field(default_factory=dict)
    subprocess: bool = False


def cli_case(id_: str, *argv: str, names: str, env: dict[str, str] | None = None, subprocess: bool = False):
    return pytest.param(Case(names, argv, env=env or {}, subprocess=subprocess or bool(env)), id=id_)


def api_case(id_: str, call: Callable[[], object], names: str):
    return pytest.param(Case(names, call=call), id=id_)


# --- API calls ---------------------------------------------------------------------------------


def _pair(f):
    from repro.feedback import pair

    return lambda: pair("diffusion", np.asarray(f, dtype=float))


def _balls(**kw):
    from repro.targets import brockett_balls

    return lambda: brockett_balls(**kw)


def _overlapping_c():
    from repro.targets import UnionTarget

    return UnionTarget(((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), 0.8, 0.0, 10.0).c


def _sample_outside():
    from repro.particles.coefficients import sample
    from repro.spaces import get_space
    from repro.targets import brockett_balls

    return sample(brockett_balls(), get_space("euclidean"), np.random.default_rng(0), 10)


def _operator():
    from repro.grid.builders import euclidean_box_graph
    from repro.grid.operator import assemble
    from repro.spaces import get_space

    return assemble(euclidean_box_graph(get_space("euclidean"), 4))


def _low_spectrum(**kw):
    from repro.grid.spectrum import low_spectrum

    return lambda: low_spectrum(_operator(), **kw)


def _exp_step(t, **kw):
    from repro.grid.stepping import exp_step

    def call():
        op = _operator()
        return exp_step(op, np.full(op.graph.n, 1.0), t, **kw)

    return call


def _box_graph(n, space="euclidean"):
    from repro.grid.builders import euclidean_box_graph
    from repro.spaces import get_space

    return lambda: euclidean_box_graph(get_space(space), n)


def _kde(n_norm):
    from repro.particles.kde import BumpKDE

    return lambda: BumpKDE(np.zeros((4, 3)), 0.1, n_norm)


def _ensemble(fn, counts, p):
    from repro.particles import ensemble

    return lambda: getattr(ensemble, fn)(np.asarray(counts, float), np.asarray(p, float))


def _linear_gap(cells):
    from repro.sweep.linear import linear_gap

    return lambda: linear_gap({"space": "euclidean", "cells": cells, "law": "diffusion", "delta": 0.1}, None)


def _huge_sweep_config():
    import tomllib

    from repro.sweep.config import parse

    return parse(tomllib.loads(HUGE_SWEEP), "huge.toml").require_size()


def _helper(name, *args):
    from repro import errors

    return lambda: getattr(errors, name)(*args)


CASES = [
    # output paths, checked before any work
    cli_case("run-out-existing-file", "run", "brockett", "--out", "afile", names="'afile' is an existing file"),
    cli_case("run-out-empty", "run", "brockett", "--out", "", names="--out '' is empty"),
    cli_case("run-out-under-a-file", "run", "brockett", "--out", "afile/sub", names="'afile' is a file"),
    cli_case("run-out-read-only", "run", "brockett", "--out", READ_ONLY, names=f"'{READ_ONLY}' is not writable"),
    cli_case("run-seed-negative", "run", "brockett", "--seed", "-1", names="got -1"),
    cli_case("run-unknown-example", "run", "brocket", names="'brocket'"),
    cli_case(
        "sweep-out-existing-file", "sweep", CONFIG, "--serial", "--out", "afile", names="'afile' is an existing file"
    ),
    cli_case("sweep-out-empty", "sweep", CONFIG, "--serial", "--out", "", names="--out '' is empty"),
    cli_case(
        "sweep-out-read-only", "sweep", CONFIG, "--serial", "--out", READ_ONLY, names=f"'{READ_ONLY}' is not writable"
    ),
    cli_case("sweep-out-under-a-file", "sweep", CONFIG, "--serial", "--out", "afile/sweeps", names="'afile' is a file"),
    cli_case("check-out-existing-dir", "check", "chow", "--out", "adir", names="'adir' is an existing folder"),
    cli_case("check-out-under-a-file", "check", "chow", "--out", "afile/x.json", names="'afile' is a file"),
    cli_case("check-out-empty", "check", "chow", "--out", "", names="--out '' is empty"),
    cli_case(
        "check-out-read-only",
        "check",
        "chow",
        "--out",
        f"{READ_ONLY}/x.json",
        names=f"'{READ_ONLY}/x.json' is not writable",
    ),
    # sweep configs and schedulers
    cli_case("sweep-config-is-a-folder", "sweep", "adir", names="'adir' is a folder; give a CONFIG file"),
    cli_case("sweep-config-missing", "sweep", "missing.toml", names="'missing.toml' does not exist"),
    cli_case("sweep-no-config", "sweep", names="give a CONFIG file"),
    cli_case("sweep-too-many-tasks", "sweep", "huge.toml", "--serial", names="10000000000 tasks"),
    cli_case(
        "sweep-scheduler-not-an-address",
        "sweep",
        CONFIG,
        "--scheduler",
        "notanaddress",
        names="'notanaddress'",
        subprocess=True,
    ),
    cli_case(
        "sweep-scheduler-port-zero", "sweep", CONFIG, "--scheduler", "tcp://127.0.0.1:0", names="'tcp://127.0.0.1:0'"
    ),
    cli_case("sweep-scheduler-unknown-protocol", "sweep", CONFIG, "--scheduler", "foo://host:8786", names="'foo'"),
    cli_case(
        "sweep-scheduler-unreachable",
        "sweep",
        CONFIG,
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--connect-timeout",
        "0.5",
        names="'tcp://127.0.0.1:1': cannot reach",
    ),
    cli_case("bench-unknown-name", "bench", "manifold", names="'manifold'"),
    # the environment, checked at start; an explicit flag beats it (test_profile_flag_beats_the_environment)
    cli_case(
        "env-numba-threads-zero", "run", "brockett", env={"NUMBA_NUM_THREADS": "0"}, names="NUMBA_NUM_THREADS='0'"
    ),
    cli_case(
        "env-numba-threads-not-a-number",
        "check",
        "--list",
        env={"NUMBA_NUM_THREADS": "abc"},
        names="NUMBA_NUM_THREADS='abc'",
    ),
    cli_case("env-mplbackend-bogus", "run", "brockett", env={"MPLBACKEND": "bogus"}, names="MPLBACKEND='bogus'"),
    cli_case(
        "env-repro-profile-bogus",
        "check",
        "--list",
        env={"REPRO_PROFILE": "bogus"},
        names="environment variable REPRO_PROFILE='bogus'",
    ),
    # the API
    api_case("pair-target-with-zero", _pair([1.0, 0.0, 2.0]), names="minimum is 0 at index 1"),
    api_case("pair-target-with-nan", _pair([1.0, np.nan]), names="nan at index 1"),
    api_case("pair-target-with-inf", _pair([1.0, np.inf]), names="inf at index 1"),
    api_case("pair-target-negative", _pair([1.0, -2.0]), names="minimum is -2"),
    api_case("brockett-floor-nan", _balls(floor=np.nan), names="floor must be a finite number >= 0; got nan"),
    api_case("brockett-floor-inf", _balls(floor=np.inf), names="got inf"),
    api_case("brockett-floor-negative", _balls(floor=-0.1), names="got -0.1"),
    api_case("brockett-overlapping-balls", _balls(radius=60.0), names="radius 60 is above box / 4 = 25"),
    api_case("union-target-overlap-constant", _overlapping_c, names="overlap (centers 1 apart, radius 0.8"),
    api_case("sample-target-outside-space", _sample_outside, names="ball at (25.0, 25.0, 25.0)"),
    api_case("kde-fractional-agent-count", _kde(2.7), names="got 2.7"),
    api_case("kde-zero-agent-count", _kde(0), names="got 0"),
    api_case("low-spectrum-negative-tol", _low_spectrum(tol=-1), names="tol must be a finite number >= 0; got -1"),
    api_case("low-spectrum-fractional-k", _low_spectrum(k=2.5), names="got 2.5"),
    api_case("exp-step-huge-time", _exp_step(1e12), names="t = 1e+12"),
    api_case("exp-step-huge-time-expm", _exp_step(1e12, method="expm_multiply"), names="t = 1e+12"),
    api_case("exp-step-time-nan", _exp_step(np.nan), names="got nan"),
    api_case("box-graph-cells-nan", _box_graph(np.nan), names="got nan"),
    api_case("box-graph-cells-fractional", _box_graph(2.5), names="got 2.5"),
    api_case("box-graph-on-the-sphere", _box_graph(8, "sphere"), names="got Sphere"),
    api_case(
        "l1-distance-shapes",
        _ensemble("l1_distance", [1, 2, 3], [0.5, 0.5]),
        names="(3,) but cell masses p has shape (2,)",
    ),
    api_case(
        "chi2-test-shapes", _ensemble("chi2_test", [1, 2, 3], [0.5, 0.5]), names="(3,) but cell masses p has shape (2,)"
    ),
    api_case("chi2-test-negative-counts", _ensemble("chi2_test", [1, -2], [0.5, 0.5]), names="minima are -2"),
    api_case("linear-gap-grid-inside-the-balls", _linear_gap(2), names="euclidean3d-2x2x2"),
    api_case("sweep-config-too-large", _huge_sweep_config, names="10000000000 tasks"),
    api_case("output-dir-is-a-file", _helper("require_output_dir", __file__), names="is an existing file"),
    api_case("output-file-is-a-dir", _helper("require_output_file", str(ROOT)), names="is an existing folder"),
    api_case(
        "scheduler-address-without-port", _helper("require_scheduler_address", "tcp://host"), names="'tcp://host'"
    ),
]


def _run_cli(case: Case, cwd: Path, capsys) -> tuple[int, str]:
    if case.subprocess:
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_NUM_THREADS", "MPLBACKEND", "REPRO_PROFILE")}
        env.update({"NUMBA_NUM_THREADS": "1", **case.env})
        out = subprocess.run(
            [sys.executable, "-m", "repro.cli", *case.argv],
            capture_output=True,
            text=True,
            cwd=cwd,
            env=env,
            timeout=120,
        )
        return out.returncode, out.stderr
    code = cli.main(list(case.argv))
    return code, capsys.readouterr().err


@pytest.mark.parametrize("case", CASES)
def test_bad_input_gives_one_line(case: Case, tmp_path: Path, monkeypatch, capsys):
    if READ_ONLY in " ".join(case.argv) and not Path("/sys").is_dir():
        pytest.skip("needs a read-only sysfs (Linux)")
    if case.call is not None:
        with pytest.raises(ReproInputError) as exc:
            case.call()
        message = str(exc.value)
        assert "\n" not in message and case.names in message, message
        return
    (tmp_path / "afile").write_text("a file, not a folder\n")
    (tmp_path / "adir").mkdir()
    (tmp_path / "huge.toml").write_text(HUGE_SWEEP)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, err = _run_cli(case, tmp_path, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith("repro ") and ": error: " in lines[0], lines[0]
    assert case.names in lines[0], lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing was written before the error


def test_profile_flag_beats_the_environment_and_no_hypothesis_folder(tmp_path: Path):
    """REPRO_PROFILE=bogus with --profile ci runs (the flag wins), and the check leaves no .hypothesis/."""
    env = {**os.environ, "REPRO_PROFILE": "bogus", "NUMBA_NUM_THREADS": "1"}
    env.pop("HYPOTHESIS_STORAGE_DIRECTORY", None)
    out = subprocess.run(
        [sys.executable, "-m", "repro.cli", "check", "eq:Mainsysan/sign", "--space", "euclidean", "--profile", "ci"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "1 checks, 1 passed" in out.stdout
    assert not (tmp_path / ".hypothesis").exists()


@pytest.mark.parametrize("delta", [0.1, 0.25])
def test_linear_gap_target_ratio_is_one_plus_one_over_delta(delta: float):
    """max y^d / min y^d = 1 + 1/delta on a grid that resolves the target (cells = 2 is refused above)."""
    from repro.sweep.linear import linear_gap

    out = linear_gap({"space": "euclidean", "cells": 8, "law": "diffusion", "delta": delta}, None)
    assert out["target_ratio"] == pytest.approx(1.0 + 1.0 / delta, rel=1e-12)


def test_bench_names_of_the_readme_are_groups():
    from repro.bench import load_all
    from repro.commands.bench import selected

    benches = load_all()
    assert selected(["manifolds"], benches) == ["manifold-grids"]
    assert selected(["particles", "particles-kde"], benches) == ["particles-sde", "particles-kde"]
