"""Atomic writes and the cleaning of what a killed write leaves behind.

A file is written to a temporary file in the same folder (``.NAME.XXXXXXXX.flock.repro-tmp``),
flushed to disk, and renamed over the target, so a reader sees the old file or the new one, never
half of either.  A write that fails removes its temporary (whatever the exception).  The writer
holds an exclusive ``flock`` on its temporary for as long as it writes; the kernel releases it when
the process dies, however it dies.  So :func:`clean_temporaries` (run by every command that writes
into a folder when it starts, and by ``repro sweep`` and ``repro reproduce`` when they end as well)
removes a temporary exactly when it can take that lock without waiting: one left by a killed run,
however young, and never one that a live process is writing.  A temporary without the ``.flock``
mark (written by an older version, which did not lock) is removed only when older than
:data:`STALE_SECONDS`.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

try:
    import fcntl
except ImportError:  # not POSIX: temporaries are told apart by age only
    fcntl = None  # type: ignore[assignment]

#: suffix of this package's temporary files (nothing else is ever removed by the cleaner)
TMP_SUFFIX = ".repro-tmp"
#: suffix of a temporary whose writer holds a lock on it while it writes
LOCKED_SUFFIX = ".flock" + TMP_SUFFIX
#: age (seconds) after which a temporary without a lock mark is taken as left by a killed run
STALE_SECONDS = 60.0


def write_atomic(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` and rename the result to ``path``; nothing partial is left behind.

    The temporary is locked (``flock``) from its creation to its rename, and removed if anything
    fails, an exception or an interrupt alike.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _locked_temporary(path)
    renamed = False
    try:
        write(Path(tmp))
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
        renamed = True
    finally:
        try:
            if not renamed:
                _unlink(Path(tmp))
        finally:
            os.close(fd)  # releases the lock, after the temporary is gone
    return path


def _locked_temporary(path: Path) -> tuple[int, str]:
    """A new temporary beside ``path``, open and locked by this process (its descriptor and name).

    A cleaner may take the lock between the creation and the ``flock``, and remove the file: the
    lock then belongs to a file that is no longer there, so another temporary is made.
    """
    for _ in range(100):
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=LOCKED_SUFFIX if fcntl else TMP_SUFFIX, dir=path.parent
        )
        if fcntl is None:
            return fd, tmp
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            if _same_file(fd, tmp):
                return fd, tmp
        except BaseException:
            os.close(fd)
            _unlink(Path(tmp))
            raise
        os.close(fd)
    raise OSError(f"could not make a temporary file beside {path} (each was removed as it was made)")


def _same_file(fd: int, name: str | os.PathLike) -> bool:
    """Whether the open file ``fd`` is still the file at ``name``."""
    try:
        st = os.stat(name, follow_symlinks=False)
    except FileNotFoundError:
        return False
    own = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (own.st_dev, own.st_ino)


def _unlink(p: Path) -> None:
    try:
        p.unlink()
    except FileNotFoundError:
        pass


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
    """Remove the temporaries under ``root`` (recursively) that no live process is writing; the removed.

    A locked temporary (:data:`LOCKED_SUFFIX`) is removed when its lock can be taken at once: its
    writer is dead.  Any other temporary of this package is removed when older than ``older_than``
    seconds (a write lives for milliseconds), so a run of an older version writing into the same
    folder at the same time is not disturbed.
    """
    root = Path(root)
    if not root.is_dir():
        return []
    now = time.time()
    removed = []
    for p in sorted(root.rglob(f".*{TMP_SUFFIX}")):
        if p.is_dir() and not p.is_symlink():
            continue
        try:
            if p.name.endswith(LOCKED_SUFFIX) and fcntl is not None:
                gone = _remove_if_unlocked(p)
            else:
                gone = now - p.lstat().st_mtime > older_than
                if gone:
                    p.unlink()
        except FileNotFoundError:  # renamed or removed meanwhile
            continue
        if gone:
            removed.append(p)
    return removed


def _remove_if_unlocked(p: Path) -> bool:
    """Remove the locked temporary ``p`` if no process holds its lock (its writer died); whether it did."""
    assert fcntl is not None
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        return False  # a symbolic link or a file we may not read: not ours to judge
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False  # a live writer holds it
        if not _same_file(fd, p):
            return False  # renamed (the write finished) or replaced meanwhile
        p.unlink()  # under the lock: a writer that took this name sees it gone and makes another
        return True
    finally:
        os.close(fd)


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
