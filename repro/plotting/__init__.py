"""Figures of the Simulations section.  Figures only read results; they never run a solver.

Every figure is drawn inside :func:`style`, which applies the pinned ``matplotlibrc`` shipped
with the package, and saved by :func:`save` as PNG and PDF (atomically, with provenance).
Figures are :class:`matplotlib.figure.Figure` objects that no pyplot window owns
(:func:`figure`): importing this package chooses no backend, so a user's Jupyter or GUI
backend is left alone, and drawing works on a machine without a display.
"""

from __future__ import annotations

import contextlib
import io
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


#: the formats every figure is saved in
FORMATS = ("png", "pdf")


def render(fig: Figure) -> dict[str, bytes]:
    """``fig`` as PNG and PDF bytes (:data:`FORMATS`), with the pinned settings.

    One tight bounding box (``savefig.bbox: tight``, padded by ``savefig.pad_inches``) crops both
    formats: it is measured once, by a draw without rendering, instead of once per format.  The PDF
    carries no creation date, so equal figures give equal bytes.
    """
    out = {}
    with style():
        fig.draw_without_rendering()
        bbox = fig.get_tightbbox().padded(matplotlib.rcParams["savefig.pad_inches"])
        for fmt in FORMATS:
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, bbox_inches=bbox, metadata={"CreationDate": None} if fmt == "pdf" else None)
            out[fmt] = buf.getvalue()
    return out


def save(fig, path: str | Path, provenance: dict[str, Any] | None = None,
         inputs: list[dict[str, Any]] | None = None) -> list[Path]:
    """Save ``fig`` as ``path``.png and ``path``.pdf (:func:`render`) atomically, each with a provenance
    sidecar (``inputs``: the results it was drawn from, see :func:`repro.provenance.inputs_of`)."""
    from .. import provenance as prov

    path = Path(path)
    out = []
    for ext, blob in render(fig).items():
        target = prov.write_file(path.with_suffix(f".{ext}"), lambda p, b=blob: p.write_bytes(b),
                                 provenance or prov.collect(), inputs)
        out.append(target)
    close(fig)
    return out
