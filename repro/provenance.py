"""Provenance of every data file and result: git revision (or version), package versions,
seeds, configuration and command.  Stored in a sidecar ``<file>.provenance.json``.

The record lives beside the file rather than inside it, so that the same computation gives the
same file bytes whatever command, machine or time produced it (``repro sweep --serial`` and a
cluster run write identical tables); ``repro provenance FILE`` prints the record.
"""

from __future__ import annotations

import datetime
import json
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from . import __version__
from .io import write_json_atomic

PACKAGES = ("numpy", "scipy", "numba", "pandas", "matplotlib", "sympy", "hypothesis", "pyamg", "dask", "distributed",
            "pyarrow", "tqdm")


def git_revision(cwd: str | Path | None = None) -> str | None:
    """The checkout's commit (with '-dirty' if modified), or None outside a git checkout."""
    root = Path(cwd or Path(__file__).resolve().parent.parent)
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return rev.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0], "repro": __version__}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def collect(*, seeds: Any = None, config: Any = None, command: str | list[str] | None = None,
            extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The provenance record of a result produced now (``extra`` adds fields, e.g. the cluster)."""
    rev = git_revision()
    if isinstance(command, (list, tuple)):
        command = " ".join(map(str, command))
    return {
        "revision": rev if rev else f"version {__version__}",
        "versions": versions(),
        "platform": platform.platform(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "seeds": seeds,
        "config": config,
        "command": command if command is not None else " ".join(["repro"] + sys.argv[1:]),
        **(extra or {}),
    }


def sidecar(path: str | Path) -> Path:
    path = Path(path)
    return path.with_name(path.name + ".provenance.json")


def write(path: str | Path, record: dict[str, Any]) -> Path:
    """Write the sidecar of ``path`` atomically."""
    return write_json_atomic(sidecar(path), record)


def read(path: str | Path) -> dict[str, Any]:
    p = sidecar(path)
    if not p.exists():
        from .errors import ReproInputError

        raise ReproInputError(f"{path} has no provenance record (expected {p.name} beside it)")
    return json.loads(p.read_text())


def write_csv(path: str | Path, frame, *, seeds: Any = None, config: Any = None, command: Any = None,
              float_format: str | None = "%.12g", record: dict[str, Any] | None = None) -> Path:
    """Write a pandas DataFrame as CSV atomically, with its provenance sidecar.

    ``float_format=None`` writes every float in its shortest round-trip form (exact).
    ``record`` is a provenance record already collected (else one is collected now).
    """
    from .io import write_atomic

    out = write_atomic(path, lambda p: frame.to_csv(p, index=False, float_format=float_format))
    write(out, record if record is not None else collect(seeds=seeds, config=config, command=command))
    return out


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def write_parquet(path: str | Path, frame, *, seeds: Any = None, config: Any = None, command: Any = None,
                  record: dict[str, Any] | None = None) -> Path:
    """Write a pandas DataFrame as Parquet (pyarrow) atomically, with its provenance sidecar."""
    from .io import write_atomic

    out = write_atomic(path, lambda p: frame.to_parquet(p, engine="pyarrow", index=False))
    write(out, record if record is not None else collect(seeds=seeds, config=config, command=command))
    return out
