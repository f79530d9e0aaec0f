"""Keyed files: a result beside its provenance sidecar, reused while its key holds.

A file is *fresh* for a key when it matches its sidecar (:func:`repro.provenance.verify`: size
and SHA-256), the sidecar's ``config_key`` is that key, and, where inputs are given, the sidecar
names the same input files with the same hashes.  Anything else (missing, damaged, half-written,
another key) is a miss, which the caller recomputes; a damaged file is never trusted.
:func:`put` writes the file and then its sidecar (each atomically), and writes nothing when the
same bytes are there already for the same key and inputs, so an unchanged result keeps its
file and sidecar, and so everything that depends on them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .. import provenance
from ..errors import ReproInputError
from ..io import sha256_bytes


def _same(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> bool:
    return [(e.get("path"), e.get("sha256")) for e in a] == [(e.get("path"), e.get("sha256")) for e in b]


def fresh(path: str | Path, key: str, inputs: list[dict[str, Any]] | None = None) -> dict[str, Any] | None:
    """The sidecar of ``path`` if the file is fresh for ``key`` (and ``inputs``), else None."""
    try:
        rec = provenance.verify(path)
    except ReproInputError:
        return None
    if rec.get("config_key") != key or (inputs is not None and not _same(rec.get("inputs", []), inputs)):
        return None
    return rec


def load_json(path: str | Path, key: str) -> Any | None:
    """The JSON content of ``path`` if it is fresh for ``key``, else None."""
    if fresh(path, key) is None:
        return None
    try:
        return json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def json_bytes(data: Any) -> bytes:
    return (json.dumps(data, indent=1) + "\n").encode()


def put(path: str | Path, blob: bytes, record: dict[str, Any], inputs: list[dict[str, Any]] | None = None) -> bool:
    """Write ``blob`` to ``path`` with its sidecar (``record``, whose ``config_key`` is the key)
    unless the same bytes are there for the same key and inputs; whether it wrote."""
    rec = fresh(path, record["config_key"], inputs)
    if rec is not None and rec["file"]["sha256"] == sha256_bytes(blob):
        return False
    provenance.write_file(path, lambda p: p.write_bytes(blob), record, inputs)
    return True
