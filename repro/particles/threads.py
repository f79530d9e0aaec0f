"""How many threads a compiled particle kernel gets.

A parallel region costs a thread wake-up; on a busy machine that can take milliseconds, far
more than a small kernel call does.  Calls below ``SERIAL_WORK`` units of work (agent-steps,
queries) therefore run on one thread.  Results never depend on this choice: every kernel
processes fixed chunks of agents, each with its own random stream, in a fixed order.
"""

from __future__ import annotations

from contextlib import contextmanager

import numba

#: below this much work per call a kernel runs serially
SERIAL_WORK = 200_000


@contextmanager
def threads_for(work: int):
    """Run the enclosed kernel calls on one thread if ``work`` is small, else on all threads."""
    if work >= SERIAL_WORK:
        yield
        return
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(old)


__all__ = ["threads_for", "SERIAL_WORK"]
