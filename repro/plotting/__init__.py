"""Figures of the Simulations section.  Figures only read results; they never run a solver.

Every figure is drawn inside :func:`style`, which applies the pinned ``matplotlibrc`` shipped
with the package, and saved by :func:`save` as PNG and PDF (atomically, with provenance).
"""

from __future__ import annotations

import contextlib
from importlib import resources
from pathlib import Path
from typing import Any, Iterator

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RC = resources.files("repro.plotting") / "matplotlibrc"


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Draw with the package's pinned matplotlib settings (independent of the user's rc)."""
    with matplotlib.rc_context(fname=str(RC)):
        yield


def save(fig, path: str | Path, provenance: dict[str, Any] | None = None) -> list[Path]:
    """Save ``fig`` as ``path``.png and ``path``.pdf atomically, each with a provenance sidecar."""
    from .. import provenance as prov
    from ..io import write_atomic

    path = Path(path)
    out = []
    with style():  # the pinned savefig settings (dpi, tight bounding box) apply when saving
        for ext in ("png", "pdf"):
            target = path.with_suffix(f".{ext}")
            write_atomic(target, lambda p, e=ext: fig.savefig(p, format=e, metadata={"CreationDate": None} if e == "pdf" else None))
            prov.write(target, provenance or prov.collect())
            out.append(target)
    plt.close(fig)
    return out
