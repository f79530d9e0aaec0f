"""Tests of behaviours that a held-out set of mutants showed untested (tests/mutants.toml, "held-out survivors").

Each test states the behaviour it pins in its docstring; each kills at least one recorded mutant:

1. a sweep task's key, seed and cache entry change with the task's version;
2. a task's key, entropy and first draws are those of its documented derivation (SHA-256 of the canonical JSON);
3. ``repro verify`` re-hashes a task record's key from its configuration, and compares a recorded input's
   configuration key with the input's own;
4. the task cache never leaves a record claiming a result whose artifact was not written (a crash at any write);
5. an atomic write whose fsync or chmod fails leaves the destination untouched and no temporary;
6. the code fingerprint sees else branches (their code and their imports) and ignores comments, blank lines and
   line numbers;
7. the nilmanifold lattice's block spectrum is the whole dense spectrum of the assembled operator (the
   self-conjugate block q = n^2 / 2 counted once);
8. the ziggurat's normal draws follow N(0, 1) layer by layer, and its tail beyond R follows the exact normal tail;
9. every edge mean of b is a mean: m(x, x) = x, between min and max, symmetric, homogeneous;
10. every reaction's derivative is its difference quotient (the smooth saturating reaction's too, compiled or not).

Statistical tests (8 only): fixed seeds; the family-wise false-failure rate is FAMILY_ALPHA = 1e-4, split
equally (Bonferroni) over its three tests, each at ALPHA = FAMILY_ALPHA / 3.
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import repro.io
from repro import fingerprint as fp
from repro import provenance
from repro.grid.nilmanifold import lattice_spectrum, nilmanifold_lattice
from repro.grid.operator import MEANS, assemble
from repro.io import TMP_SUFFIX, write_text_atomic
from repro.particles.rng import CHUNK, Streams
from repro.particles.xoshiro import R, layer_edges, ziggurat_tables
from repro.semilinear import reactions as rx
from repro.spaces.nilmanifold import Nilmanifold
from repro.sweep.cache import TaskCache
from repro.sweep.config import SweepConfig, parse
from repro.sweep.keys import TaskSpec
from repro.sweep.runner import execute
from repro.verify import verify_paths

FAMILY_ALPHA = 1e-4
N_TESTS = 3
ALPHA = FAMILY_ALPHA / N_TESTS


@pytest.fixture
def no_fsync(monkeypatch):
    """Folders thrown away after the test: skip the writers' fsync (most of their time)."""
    monkeypatch.setattr(os, "fsync", lambda fd: None)


# --- 1. the task version is part of the key --------------------------------------------------------------


def test_a_new_task_version_gets_new_keys_and_never_reuses_the_old_cached_results(tmp_path, monkeypatch, no_fsync):
    """Behaviour: bumping a task's ``version`` (tasks.py: "the version is part of the task key, so cached
    results of the old code are not reused") gives every task of a sweep a new key and a new seed, and the
    cache holds no record for them, although the records of the old version are there."""
    cfg = parse({"sweep": {"task": "linear-gap"}, "grid": {"delta": [1.0, 0.5]}})
    task = cfg.get_task()
    old = cfg.expand()
    bumped = dataclasses.replace(task, version=f"{task.version}.next")
    monkeypatch.setattr(SweepConfig, "get_task", lambda self: bumped)
    new = cfg.expand()
    assert [s.version for s in old] == [task.version] * 2 and [s.version for s in new] == [bumped.version] * 2
    assert [s.canonical()["version"] for s in new] == [bumped.version] * 2
    assert {s.key for s in old}.isdisjoint(s.key for s in new)
    assert {s.entropy for s in old}.isdisjoint(s.entropy for s in new)
    cache = TaskCache(tmp_path)
    for s in old:
        cache.store(s, {"outputs": {"gap": 1.0}, "seconds": 0.0, "host": "h"}, {})
    assert all(cache.load(s) is not None for s in old)
    assert all(cache.load(s) is None for s in new)  # recomputed, not the old code's results
    # the same holds for a spec made by hand: only the version differs
    a, b = (TaskSpec("t", "m", v, (("x", 1),), 0, 0) for v in ("1", "2"))
    assert a.key != b.key and a.entropy != b.entropy


# --- 2. the documented seed derivation -------------------------------------------------------------------


def test_a_tasks_key_seed_and_first_draws_are_those_of_the_documented_derivation():
    """Behaviour (repro/sweep/keys.py docstring): the canonical configuration is the sorted-key, space-free JSON
    of {"scheme": 1, "task", "version", "params", "replicate", "seed"}; the key is the first 20 hex digits of
    its SHA-256, and the task's stream is SeedSequence(entropy=int(full 256-bit digest, 16)).  The canonical
    text is written out here by hand, and the task run by the worker's own ``execute`` draws the numbers of
    that stream."""
    spec = TaskSpec(
        "test-counted", "sweep_helpers", "1", (("x", 3), ("sleep", 0.0), ("log", ""), ("fail", "")), replicate=2, seed=7
    )
    text = (
        '{"params":{"fail":"","log":"","sleep":0.0,"x":3},"replicate":2,"scheme":1,"seed":7,'
        '"task":"test-counted","version":"1"}'
    )
    digest = hashlib.sha256(text.encode("ascii")).hexdigest()
    assert spec.key == digest[:20]
    assert spec.entropy == int(digest, 16) and spec.payload()["entropy"] == int(digest, 16)
    want = np.random.default_rng(np.random.SeedSequence(entropy=int(digest, 16))).random(4)
    np.testing.assert_array_equal(np.random.default_rng(spec.seed_sequence()).random(4), want)
    out = execute(spec.payload())
    assert "error" not in out, out
    assert out["key"] == digest[:20] and out["outputs"]["value"] == want[0]  # the task's first draw, bit for bit
    # a stream seeded from a shorter hash (the key) is another stream
    other = np.random.default_rng(np.random.SeedSequence(entropy=int(digest[:20], 16))).random(4)
    assert not np.array_equal(other, want)


# --- 3. repro verify: task keys re-hashed, input configuration keys compared --------------------------


def test_verify_rehashes_each_task_records_key_from_its_configuration(tmp_path, no_fsync):
    """Behaviour: a task record is trusted only if its key is the hash of its recorded configuration, whatever
    its ``key`` field says: a record whose configuration was edited (key field kept), and one copied over
    another task's file with its key field set to that file's name, are each one problem naming the file."""
    cache = TaskCache(tmp_path / "S")
    specs = [TaskSpec("attack", "attack", "1", (("x", i),)) for i in range(3)]
    for s in specs:
        cache.store(s, {"outputs": {"value": float(dict(s.params)["x"])}, "seconds": 0.0, "host": "h"}, {})
    assert verify_paths([tmp_path / "S"]).ok
    edited = cache.path(specs[0].key)
    rec = json.loads(edited.read_text())
    rec["config"]["params"]["x"] = 7
    edited.write_text(json.dumps(rec))
    moved = cache.path(specs[1].key)
    rec = json.loads(cache.path(specs[2].key).read_text())
    rec["key"] = specs[1].key
    moved.write_text(json.dumps(rec))
    problems = verify_paths([tmp_path / "S"]).problems
    assert sorted(problems) == sorted(
        f"{p.resolve()}: the task record's key is not the hash of its configuration" for p in (edited, moved)
    ), problems


def test_verify_compares_an_inputs_recorded_configuration_key_with_the_inputs_own(tmp_path, no_fsync):
    """Behaviour: an output records each input's configuration key; an input whose own record was rewritten to
    another configuration (its file unchanged, so its hash and its sidecar are consistent) is one problem of
    the output that names the two keys."""
    src = provenance.write_file(
        tmp_path / "a.txt", lambda p: p.write_text("a\n"), provenance.collect(config={"mode": "quick", "n": 1})
    )
    out = provenance.write_file(
        tmp_path / "b.txt",
        lambda p: p.write_text("b\n"),
        provenance.collect(config={"mode": "quick"}),
        provenance.inputs_of([src], tmp_path),
    )
    assert verify_paths([out]).ok
    recorded = provenance.read(src)["config_key"]
    provenance.write(src, provenance.collect(config={"mode": "quick", "n": 2}))  # the same file, another configuration
    now = provenance.read(src)["config_key"]
    assert now != recorded and verify_paths([src]).ok  # the input alone is consistent
    problems = verify_paths([out]).problems
    assert problems == [f"{out.resolve()}: its input a.txt has configuration {now}, recorded {recorded}"], problems


# --- 4. the task cache's order of writes -----------------------------------------------------------------


class Crash(BaseException):
    """A simulated kill of the writing process (not an Exception: nothing may catch it on the way)."""


@pytest.mark.parametrize("crash_at", [1, 2])
def test_a_crash_while_storing_a_task_never_leaves_a_record_without_its_artifact(
    tmp_path, monkeypatch, no_fsync, crash_at
):
    """Behaviour (repro/sweep/cache.py): the artifact is written before the record, so a run killed between
    the two writes (or during either) leaves no record claiming a result, at worst an artifact without its
    record, which is recomputed: after a crash at the first or the second atomic write, the cache has no
    record of the task, and a rerun stores it whole."""
    cache = TaskCache(tmp_path)
    spec = TaskSpec("t", "m", "1", (("x", 1),))
    result = {"outputs": {"v": 1.0}, "seconds": 0.0, "host": "h", "artifact": b"npz bytes of the task"}
    real, writes = repro.io.write_atomic, []

    def crashing(path, write):
        writes.append(Path(path).name)
        if len(writes) == crash_at:
            raise Crash(f"killed while writing {Path(path).name}")
        return real(path, write)

    monkeypatch.setattr(repro.io, "write_atomic", crashing)
    with pytest.raises(Crash):
        cache.store(spec, result, {})
    assert len(writes) == crash_at and set(writes) <= {f"{spec.key}.npz", f"{spec.key}.json"}
    assert not cache.path(spec.key).exists()
    assert cache.load(spec) is None  # no record: recomputed, never a record naming a missing artifact
    monkeypatch.setattr(repro.io, "write_atomic", real)
    cache.store(spec, result, {})
    assert cache.artifact(spec) == result["artifact"] and cache.load(spec)["outputs"] == {"v": 1.0}


# --- 5. the atomic write flushes and sets the mode before the rename --------------------------------------


@pytest.mark.parametrize("existing", [True, False], ids=["replacing", "new"])
@pytest.mark.parametrize("failing", ["fsync", "chmod"])
def test_an_atomic_write_whose_fsync_or_chmod_fails_leaves_the_destination_untouched(
    tmp_path, monkeypatch, failing, existing
):
    """Behaviour (repro/io.py): the temporary is flushed to disk and given its mode before it is renamed over
    the target, so a write whose fsync or chmod fails raises, leaves the old file (or no file) at the target,
    and removes its temporary."""
    target = tmp_path / "out.json"
    if existing:
        target.write_text("old\n")

    def fails(*args, **kwargs):
        raise OSError(errno.EIO, f"simulated {failing} failure")

    monkeypatch.setattr(os, failing, fails)
    with pytest.raises(OSError, match=f"simulated {failing} failure"):
        write_text_atomic(target, "new\n")
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == (["out.json"] if existing else [])
    if existing:
        assert target.read_text() == "old\n"
    assert not list(tmp_path.glob(f".*{TMP_SUFFIX}"))


def test_an_atomic_write_renames_a_flushed_file_with_its_final_mode(tmp_path, monkeypatch):
    """Behaviour: at the moment of the rename, the temporary has been fsynced and has the usual mode
    0o666 & ~umask; the target then holds the new bytes."""
    fsynced, seen = set(), []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        fsynced.add(os.fstat(fd).st_ino)
        real_fsync(fd)

    def replace(src, dst):
        st = os.stat(src)
        seen.append((st.st_ino in fsynced, st.st_mode & 0o777))
        real_replace(src, dst)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    target = tmp_path / "out.txt"
    write_text_atomic(target, "new\n")
    monkeypatch.undo()
    mask = os.umask(0)
    os.umask(mask)
    assert seen == [(True, 0o666 & ~mask)]
    assert target.read_text() == "new\n" and (target.stat().st_mode & 0o777) == 0o666 & ~mask


# --- 6. the code fingerprint ------------------------------------------------------------------------------

MAIN = '''"""A module."""
import math

if math.pi > 3:
    from . import zz_if
else:
    from . import zz_else

try:
    import json
except ImportError:
    json = None
else:
    from . import zz_try_else


def f(x):
    for _ in range(2):
        x += 1
    else:
        x = {tail}
    return x
'''
#: the same code as MAIN: other comments, blank lines, docstrings and line breaks (every line number moves)
MAIN_RESPACED = '''# a comment before the docstring
"""Another docstring."""

import math  # the constants


if math.pi > 3:  # always
    from . import zz_if

else:
    from . import zz_else
try:
    import json
except ImportError:
    json = None
else:
    # only when json imports
    from . import zz_try_else

def f(x):
    """Add two, then the tail."""
    for _ in range(
            2):
        x += 1
    else:
        x = (
            {tail})
    return x
'''


@pytest.fixture
def fake_package(tmp_path, monkeypatch):
    """Modules ``repro.zz_*`` in a temporary folder, seen by the fingerprint in place of the package's own."""
    files = {name: tmp_path / f"{name}.py" for name in ("zz_main", "zz_if", "zz_else", "zz_try_else")}
    for name, p in files.items():
        if name != "zz_main":
            p.write_text(f"VALUE = {name!r}\n")
    monkeypatch.setattr(fp, "_sources", lambda: {f"repro.{n}": p for n, p in files.items()})
    fp.closure.cache_clear()
    fp.fingerprint.cache_clear()
    yield files
    fp.closure.cache_clear()
    fp.fingerprint.cache_clear()


def _rewrite(path: Path, text: str) -> None:
    """Write a new version of a source file, with a later modification time even on a coarse clock."""
    before = path.stat().st_mtime_ns if path.exists() else 0
    path.write_text(text)
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, max(st.st_mtime_ns, before + 1_000_000)))


def _fingerprint(module: str) -> str:
    fp.closure.cache_clear()
    fp.fingerprint.cache_clear()
    return fp.fingerprint(module)


def test_the_fingerprint_sees_else_branches_and_ignores_comments_blank_lines_and_line_numbers(fake_package):
    """Behaviour (repro/fingerprint.py): the fingerprint covers every module imported anywhere, in an else
    branch (of if and of try) too, and changes when the code of an else branch changes; two sources that differ
    only in comments, blank lines, docstrings and line breaks (so in every line number) fingerprint the same."""
    main = fake_package["zz_main"]
    _rewrite(main, MAIN.format(tail="x * 2"))
    assert fp.closure("repro.zz_main") == ("repro.zz_else", "repro.zz_if", "repro.zz_main", "repro.zz_try_else")
    base = _fingerprint("repro.zz_main")
    _rewrite(main, MAIN_RESPACED.format(tail="x * 2"))
    assert _fingerprint("repro.zz_main") == base  # only comments, blank lines, docstrings, line numbers
    _rewrite(main, MAIN.format(tail="x * 3"))  # the for-else body
    assert _fingerprint("repro.zz_main") != base
    _rewrite(main, MAIN.format(tail="x * 2"))
    assert _fingerprint("repro.zz_main") == base
    for name in ("zz_else", "zz_try_else"):  # a module imported only in an else branch changes
        dep = fake_package[name]
        old = dep.read_text()
        _rewrite(dep, old + "OTHER = 1\n")
        assert _fingerprint("repro.zz_main") != base, name
        _rewrite(dep, old)
        assert _fingerprint("repro.zz_main") == base, name


def test_a_code_text_changes_with_an_else_branch_and_not_with_line_numbers(tmp_path):
    """Behaviour: ``code_text`` of two sources differing only in an else-branch body differ; of two differing
    only in comments and blank lines (so in line numbers) are equal."""
    a, b, c = tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"
    a.write_text("def f(x):\n    if x:\n        return 1\n    else:\n        return 2\n")
    b.write_text("# one\n\n\ndef f(x):\n\n    if x:  # two\n        return 1\n\n    else:\n        return 2\n")
    c.write_text("def f(x):\n    if x:\n        return 1\n    else:\n        return 3\n")
    assert fp.code_text(a) == fp.code_text(b) != fp.code_text(c)


# --- 7. the nilmanifold lattice spectrum, block by block ----------------------------------------------------


@pytest.mark.parametrize("n,theta,edges", [(3, 0.5, "four"), (4, 0.5, "four"), (4, 0.3, "four"), (4, 1.0, "two")])
def test_the_block_spectrum_is_the_whole_dense_spectrum_of_the_lattice_operator(n, theta, edges):
    """Behaviour (repro/grid/nilmanifold.py, ``lattice_spectrum``): the blocks q = 0 .. n^2 / 2 (each q != -q
    counted for q and -q, the self-conjugate q = 0 and, for even n, q = n^2 / 2 once) hold exactly the n^4
    eigenvalues of the assembled operator A_1^1: the full block list equals numpy.linalg.eigvalsh of the dense
    (symmetric: a = 1, equal node weights) matrix, on an odd and an even lattice."""
    space = Nilmanifold()
    g = nilmanifold_lattice(space, n, theta=theta, edges=edges)
    A = assemble(g).matrix.toarray()
    np.testing.assert_allclose(A, A.T, rtol=0, atol=1e-12 * np.abs(A).max())
    dense = np.linalg.eigvalsh(0.5 * (A + A.T))
    blocks = lattice_spectrum(space, n, n**4, theta=theta, edges=edges)
    assert blocks.shape == dense.shape == (n**4,)
    np.testing.assert_allclose(blocks, dense, rtol=0, atol=1e-10 * dense[-1])


# --- 8. the ziggurat's normal draws ------------------------------------------------------------------------

#: streams and draws per stream of the layer test (2^25 draws in all), and draws of the tail-shape test
STREAMS, PER_STREAM, N_TAIL_TEST = 16, 1 << 21, 1 << 22


def _gens(seed: int, streams: int):
    return Streams(seed, ("survivors",)).chunk_generators(streams * CHUNK, "normal")


@pytest.mark.statistical
def test_the_ziggurat_draws_are_normal_layer_by_layer_and_in_the_tail():
    """Behaviour (repro/particles/xoshiro.py): the ziggurat's draws are N(0, 1), in particular where its tables
    act, and its tail beyond R follows the exact normal tail.  Three tests at fixed seeds, each at ALPHA
    (family-wise false-failure rate FAMILY_ALPHA = 1e-4, Bonferroni over N_TESTS = 3):

    * a chi^2 test (255 degrees of freedom) of the counts of |z| (2^25 draws) in the bins cut at the layer
      edges x_1 < ... < x_255 = R, and in the tail [R, inf), against the exact normal masses of those bins (a
      wrong table shows as a wrong layer mass: e.g. a top layer whose top is not y = 1 accepts all its wedge,
      and puts 0.1% too much mass in [0, x_1]);
    * a binomial test of the count of |z| > R (the draws of the tail branch) against 2 Phi(-R);
    * a Kolmogorov-Smirnov test of the tail's shape: with tables whose base layer sends every draw to the tail
      (k[0] = 0, the other tables unchanged, so the values beyond R come from the tail branch alone), 2^22
      draws give about 16400 tail draws, tested against P(|Z| <= t | |Z| > R) = 1 - Phi(-t) / Phi(-R).
    """
    x = layer_edges()
    edges = np.concatenate([[0.0], x[1:], [np.inf]])
    assert edges[-2] == R
    p = np.diff(2.0 * stats.norm.cdf(edges) - 1.0)
    counts = np.zeros(p.size, np.int64)
    out = np.empty(PER_STREAM)
    for g in _gens(2031, STREAMS):
        z = g.standard_normal(PER_STREAM, out=out)
        assert np.isfinite(z).all()
        counts += np.histogram(np.abs(z), bins=edges)[0]
    n = STREAMS * PER_STREAM
    assert counts.sum() == n
    expected = p * n
    assert expected.min() > 1000  # the chi^2 law of the statistic applies
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert stats.chi2.sf(chi2, p.size - 1) >= ALPHA, chi2
    tail = int(counts[-1])
    assert stats.binomtest(tail, n, 2.0 * stats.norm.sf(R)).pvalue >= ALPHA, tail
    k, w, f = ziggurat_tables()
    k = k.copy()
    k[0] = 0
    zt = np.concatenate([g.standard_normal(N_TAIL_TEST // 8, (k, w, f)) for g in _gens(2032, 8)])
    t = np.abs(zt[np.abs(zt) > R])
    assert t.size > 15_000
    ks = stats.kstest(t, lambda v: 1.0 - stats.norm.sf(v) / stats.norm.sf(R))
    assert ks.pvalue >= ALPHA, (ks, t.size)


# --- 9. the edge means ------------------------------------------------------------------------------------


@pytest.mark.parametrize("mean", sorted(MEANS))
def test_every_edge_mean_is_a_symmetric_mean(mean):
    """Behaviour (repro/grid/operator.py, MEANS): each edge mean b_ij of b_i, b_j is a mean: m(x, x) = x,
    min <= m(x, y) <= max, m(x, y) = m(y, x), m(c x, c y) = c m(x, y); so a constant b = c gives the operator
    of b = c whatever the mean."""
    m = MEANS[mean]
    rng = np.random.default_rng(np.random.SeedSequence([2033, len(mean)]))
    x, y = np.exp(rng.uniform(-20.0, 20.0, (2, 4000)))
    np.testing.assert_allclose(m(x, x), x, rtol=4e-16, atol=0)
    v = m(x, y)
    lo, hi = np.minimum(x, y), np.maximum(x, y)
    assert np.all(v >= lo * (1 - 4e-16)) and np.all(v <= hi * (1 + 4e-16))
    np.testing.assert_array_equal(v, m(y, x))
    np.testing.assert_allclose(m(3.0 * x, 3.0 * y), 3.0 * v, rtol=1e-15, atol=0)
    g = nilmanifold_lattice(Nilmanifold(), 3)
    ref = assemble(g, b=2.5).matrix
    got = assemble(g, b=2.5, mean=mean).matrix
    assert abs(got - ref).max() <= 1e-13 * abs(ref).max()


# --- 10. the reactions' derivatives -------------------------------------------------------------------------

REACTIONS = [
    rx.SmoothSaturating("right", 3.0, 0.5),
    rx.SmoothSaturating("left", 40.0, 2.0),
    rx.PaperLinear("right", 5.0, 1.0),
    rx.PaperLinear("left", 2.0, 3.0),
    rx.ShiftedLinear("right", 4.0, 1.0, 0.1),
    rx.TwoSided("right", 3.0, 1.0),
    rx.SquareRoot("left", 2.0, 1.5),
]
#: arguments z away from every kink of the reactions above (|z| in (0.1, 0.25), (0.25, 0.5), (0.5, 0.5625) ...)
POINTS = np.array([0.03, 0.07, 0.13, 0.2, 0.3, 0.45, 0.53, 0.7, 1.1, 1.9, 3.0])


@pytest.mark.parametrize("r", REACTIONS, ids=lambda r: f"{type(r).__name__}-{r.side}")
def test_every_reactions_derivative_is_its_difference_quotient(r):
    """Behaviour (repro/semilinear/reactions.py): the one-sided derivatives of r (``derivative``, from
    ``rho_prime``/``other_prime``) are the limits of its difference quotients: at points where r is smooth,
    derivative(z, +1) = -derivative(z, -1) = (r(z + h) - r(z - h)) / (2 h) to 1e-6 (h = 1e-6 |z|; the central
    quotient's error is O(h^2) and O(eps / h))."""
    for z in np.concatenate([POINTS, -POINTS]):
        h = 1e-6 * abs(z)
        hi, lo = r(np.array([z + h, z - h]))
        left, right = (r(np.array([z])) - r(np.array([z - h])))[0] / h, (hi - r(np.array([z]))[0]) / h
        if abs(left - right) > 1e-3 * (1 + abs(left)):
            continue  # a kink of r (the cap, a dead zone): no derivative there
        quotient = (hi - lo) / (2 * h)
        assert r.derivative(z, 1) == pytest.approx(quotient, rel=1e-6, abs=1e-9), z
        assert r.derivative(z, -1) == pytest.approx(-quotient, rel=1e-6, abs=1e-9), z


@pytest.mark.parametrize(
    "kind,reaction", [(1, rx.SmoothSaturating("right", 3.0, 0.5)), (3, rx.SquareRoot("right", 2.0, 1.5))]
)
def test_the_compiled_rate_and_its_derivative_are_those_of_the_reaction(kind, reaction):
    """Behaviour: the compiled rate of the generic flow kernel (``_rate``: rho and rho' of the smooth and the
    square-root reactions) is the reaction's rho, and its derivative is the central difference quotient of it
    (and the reaction's own rho_prime)."""
    p = np.array([reaction.k, reaction.beta, 0.0])
    for u in (0.05, 0.2, 0.4, 0.45, 0.8, 1.3):
        rho, drho = rx._rate(kind, u, p)
        assert rho == pytest.approx(float(reaction.rho(np.array([u]))[0]), rel=1e-14)
        if kind == 3 and 2.0 * math.sqrt(u) >= 1.5:
            continue  # past the cap of the square root
        h = 1e-6 * u
        quotient = (rx._rate(kind, u + h, p)[0] - rx._rate(kind, u - h, p)[0]) / (2 * h)
        assert drho == pytest.approx(quotient, rel=1e-6), u
        assert drho == pytest.approx(float(reaction.rho_prime(np.array([u]))[0]), rel=1e-14), u
