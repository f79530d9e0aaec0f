"""Progress bars for long runs: a tqdm bar shown only when the run is long enough to need one.

Used by the particle solvers (``repro.particles``: units are agent-steps) and by the grid's
exponential steps (``repro.grid.stepping.exp_step``: units are products with the matrix).
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator

#: particle runs with at least this many agent-steps show a progress bar unless told otherwise
PROGRESS_THRESHOLD = 2_000_000_000


@contextmanager
def progress_bar(total: int, desc: str, show: bool | None = None, threshold: float = PROGRESS_THRESHOLD,
                 unit: str = "it") -> Iterator[Any]:
    """A tqdm bar over ``total`` units (``show=None``: only when ``total`` >= ``threshold``)."""
    from tqdm import tqdm

    show = (total >= threshold) if show is None else bool(show)
    bar = tqdm(total=int(total), desc=desc, disable=not show, unit_scale=True, leave=False, mininterval=1.0, unit=unit)
    try:
        yield bar
    finally:
        bar.close()


__all__ = ["PROGRESS_THRESHOLD", "progress_bar"]
