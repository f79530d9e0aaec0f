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
