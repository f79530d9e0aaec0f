"""Atomic writes and the cleaning of what a killed write leaves behind.

A file is written to a temporary file in the same folder (``.NAME.XXXXXXXX.repro-tmp``), flushed
to disk, and renamed over the target, so a reader sees the old file or the new one, never half of
either.  A process killed during the write leaves only its temporary file; every command that
writes into a folder first removes this package's temporaries there that are older than
:data:`STALE_SECONDS` (:func:`clean_temporaries`).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

#: suffix of this package's temporary files (nothing else is ever removed by the cleaner)
TMP_SUFFIX = ".repro-tmp"
#: age (seconds) after which a temporary file is taken as left by a killed run
STALE_SECONDS = 60.0


def write_atomic(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` and rename the result to ``path``; nothing partial is left behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TMP_SUFFIX, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    return write_atomic(path, lambda p: p.write_text(text))


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    return write_atomic(path, lambda p: p.write_bytes(data))


def write_json_atomic(path: str | os.PathLike, data: Any) -> Path:
    return write_text_atomic(path, json.dumps(data, indent=1, sort_keys=False) + "\n")


def clean_temporaries(root: str | os.PathLike, older_than: float = STALE_SECONDS) -> list[Path]:
    """Remove this package's temporary files under ``root`` (recursively) older than ``older_than`` s.

    A write lives for milliseconds; only old temporaries are removed, so a run writing into the
    same folder at the same time is not disturbed.
    """
    root = Path(root)
    if not root.is_dir():
        return []
    now = time.time()
    removed = []
    for p in sorted(root.rglob(f".*{TMP_SUFFIX}")):
        try:
            if now - p.stat().st_mtime > older_than:
                p.unlink()
                removed.append(p)
        except FileNotFoundError:  # renamed or removed meanwhile
            pass
    return removed


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
