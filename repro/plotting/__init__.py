"""Figures of the Simulations section.  Figures only read results; they never run a solver.

Every figure is drawn inside :func:`style`, which applies the pinned ``matplotlibrc`` shipped
with the package, and saved by :func:`save` as PNG and PDF (atomically, with provenance).
Figures are :class:`matplotlib.figure.Figure` objects that no pyplot window owns
(:func:`figure`): importing this package chooses no backend, so a user's Jupyter or GUI
backend is left alone, and drawing works on a machine without a display.
"""

from __future__ import annotations

import contextlib
from importlib import resources
from pathlib import Path
from typing import Any, Iterator

import matplotlib
from matplotlib.figure import Figure

RC = resources.files("repro.plotting") / "matplotlibrc"


@contextlib.contextmanager
def style() -> Iterator[None]:
    """Draw with the package's pinned matplotlib settings (independent of the user's rc)."""
    with matplotlib.rc_context(fname=str(RC)):
        yield


def figure(**kwargs: Any) -> Figure:
    """A figure that no pyplot window owns: it draws and saves with no GUI backend."""
    return Figure(**kwargs)


def close(fig: Figure) -> None:
    """Release a figure (closing its pyplot window if it was made through pyplot)."""
    if getattr(fig.canvas, "manager", None) is not None:
        import matplotlib.pyplot as plt

        plt.close(fig)


def save(fig, path: str | Path, provenance: dict[str, Any] | None = None,
         inputs: list[dict[str, Any]] | None = None) -> list[Path]:
    """Save ``fig`` as ``path``.png and ``path``.pdf atomically, each with a provenance sidecar
    (``inputs``: the results it was drawn from, see :func:`repro.provenance.inputs_of`)."""
    from .. import provenance as prov
    from ..io import write_atomic

    path = Path(path)
    out = []
    with style():  # the pinned savefig settings (dpi, tight bounding box) apply when saving
        for ext in ("png", "pdf"):
            target = path.with_suffix(f".{ext}")
            meta = {"CreationDate": None} if ext == "pdf" else None
            write_atomic(target, lambda p, e=ext, m=meta: fig.savefig(p, format=e, metadata=m))
            prov.write(target, provenance or prov.collect(), inputs)
            out.append(target)
    close(fig)
    return out
