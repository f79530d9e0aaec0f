"""repro.precompile: the kernel groups split between processes, each group once, and every job runs."""

from __future__ import annotations

import pytest

from repro.precompile import JOBS, compile_share, share


@pytest.mark.parametrize("count", [1, 2, 3, 8])
def test_the_shares_cover_every_group_once_and_balance(count):
    shares = [share(i, count) for i in range(count)]
    names = [j.name for s in shares for j in s]
    assert sorted(names) == sorted(j.name for j in JOBS)  # every group, in exactly one share
    loads = [sum(j.seconds for j in s) for s in shares]
    assert max(loads) - min(loads) <= max(j.seconds for j in JOBS)  # greedy longest-first: within one job


def test_a_share_of_named_groups_and_bad_requests():
    assert [j.name for j in share(0, 1, ("hybrid", "grid"))] == ["hybrid", "grid"]
    with pytest.raises(ValueError, match="unknown kernel groups"):
        share(0, 1, ("hybrid", "no-such-group"))
    with pytest.raises(ValueError, match="does not exist"):
        share(2, 2)


def test_every_job_compiles_its_kernels_without_error():
    """A job that raised would leave its kernels to be compiled by each process again: none may."""
    done = compile_share(0, 1)
    assert set(done) == {j.name for j in JOBS}
    assert all(isinstance(v, float) for v in done.values()), done


def test_a_first_compile_is_announced_once_and_a_cached_kernel_is_not(tmp_path, capsys):
    """compile_notice prints one line naming the group and its seconds when a kernel will compile
    (a fresh numba function whose cache is empty), once per group, and nothing for a compiled one."""
    import numba as nb

    from repro.particles import compiling

    @nb.njit(cache=False)
    def fresh(x):
        return x + 1

    assert compiling.needs_compiling(fresh) is False  # no cache to read: say nothing
    compiled = nb.njit(lambda x: 2 * x)
    compiled(1)
    assert compiling.needs_compiling(compiled) is False
    compiling._NOTICED.discard("box-sde")

    class Uncached:
        signatures: list = []

        class _cache:
            class _cache_file:
                @staticmethod
                def _load_index():
                    return {}

    assert compiling.needs_compiling(Uncached) is True
    assert compiling.compile_notice("box-sde", [Uncached]) is True
    assert compiling.compile_notice("box-sde", [Uncached]) is False  # once per group and process
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"compiling the box-sde kernels (once per checkout, about "
                   f"{compiling.COMPILE_SECONDS['box-sde']:.0f} s; later runs load them from numba's cache)"]
    assert compiling.compile_notice("hybrid", [Uncached], show=False) is False
    assert capsys.readouterr().err == ""


def test_the_notice_reads_numbas_cache_index_of_a_real_kernel():
    """The box stepper, loaded from numba's cache or compiled by the test session, needs no compile now."""
    import numpy as np

    from repro.particles import compiling, sde
    from repro.particles.rng import Streams
    from repro.spaces import get_space

    space = get_space("heisenberg")
    sde.simulate(space, np.full((2, 3), 0.1), [0.01], sde.SDEConfig(dt=0.01), streams=Streams(0, ("n",)))
    assert sde._run_box.signatures and compiling.needs_compiling(sde._run_box) is False
    assert isinstance(sde._run_box._cache._cache_file._load_index(), dict)
