"""Provenance of every data file and result, in a sidecar ``<file>.provenance.json``.

A record holds what made the file and what it is:

* ``file``: its name, SHA-256 and size in bytes (the sidecar is what a reader checks it against);
* ``inputs``: each file it was made from (results for a figure or table, task records for a
  sweep table), by path relative to the file's folder, with that input's SHA-256, mode and
  configuration key; ``inputs_base`` is ``"."`` when the paths are relative to the file's
  folder, or ``"external"`` for reference data made from a results folder that is not shipped;
* ``mode`` (``quick``/``full``, or another label) and ``config_key`` (a hash of the configuration);
* ``revision`` (the git commit, ``-dirty`` if the tree was modified) and ``dirty``, the versions,
  seeds, configuration, platform, time and command.

The record lives beside the file rather than inside it, so that the same computation gives the
same file bytes whatever command, machine or time produced it; ``repro provenance FILE`` prints
it and ``repro verify`` checks it.

**Order of writes.**  :func:`write_file` renames the data file into place first and the sidecar
second, each atomically.  A kill between the two leaves the new data file beside the old
sidecar (or none), whose ``file.sha256`` then differs from the file's: :func:`verify` reports the
pair as inconsistent, and a resumable writer recomputes it.  So a reader can never take a
half-finished pair for a finished one.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path, PurePosixPath
from typing import Any, Callable

from . import __version__
from .errors import ReproInputError
from .io import sha256_file, write_atomic, write_json_atomic

PACKAGES = ("numpy", "scipy", "numba", "pandas", "matplotlib", "sympy", "hypothesis", "pyamg", "dask", "distributed",
            "pyarrow", "tqdm")
SIDE = ".provenance.json"


class IntegrityError(ReproInputError):
    """A file does not match its provenance record (one line naming the file)."""


def git_revision(cwd: str | Path | None = None) -> str | None:
    """The checkout's commit (with '-dirty' if modified), or None outside a git checkout."""
    from ._checkout import source_checkout

    root = Path(cwd) if cwd else source_checkout()
    if root is None:  # an installed package: its revision is its version
        return None
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return rev.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


_REVISION: list[str | None] = []


def revision() -> str:
    """The revision recorded in provenance (computed once per process)."""
    if not _REVISION:
        _REVISION.append(git_revision())
    rev = _REVISION[0]
    return rev if rev else f"version {__version__}"


def is_dirty(rev: str) -> bool | None:
    """Whether a recorded revision was a modified tree (None when it is not a git revision)."""
    if rev.startswith("version "):
        return None
    return rev.endswith("-dirty")


def versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0], "repro": __version__}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def config_key(config: Any) -> str:
    """A short stable hash of a configuration (plain data), for ``config_key``."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


#: the locked reference environment, relative to the root of a source checkout (made by ``.ci/lock``)
LOCK = "requirements/reference.lock"
_LOCK_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;\\]+)\s*(?:;\s*([^\\]*?))?\s*\\?\s*$")
_LOCK_RECORD: list[dict[str, Any] | None] = []


def _canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def locked_pins(text: str) -> dict[str, str]:
    """The pins of a lock file (``name==version``, canonical names) that apply to this platform and Python."""
    pins: dict[str, str] = {}
    for line in text.splitlines():
        m = _LOCK_PIN.match(line)
        if m is None:
            continue
        name, version, marker = m.groups()
        if marker:
            try:
                from packaging.markers import Marker
            except ImportError:  # without packaging every pin is taken to apply
                pass
            else:
                if not Marker(marker).evaluate():
                    continue
        pins[_canonical(name)] = version
    return pins


def lock_record(root: str | Path | None = None) -> dict[str, Any] | None:
    """The lock file of a source checkout: its path, SHA-256, and whether this environment is the locked one.

    ``matches`` is true when every package the lock pins for this platform and Python is installed
    at its pinned version; ``differs`` names those that are not (the first ten), as
    ``"name INSTALLED (locked VERSION)"``.  None outside a checkout or when the checkout has no
    lock file: the recorded versions then say what ran.  With ``root`` None the checkout of this
    package is read, once per process.
    """
    if root is None:
        if not _LOCK_RECORD:
            from ._checkout import source_checkout

            checkout = source_checkout()
            _LOCK_RECORD.append(None if checkout is None else lock_record(checkout))
        return _LOCK_RECORD[0]
    path = Path(root) / LOCK
    if not path.is_file():
        return None
    data = path.read_bytes()
    installed: dict[str, str] = {}
    for dist in metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            installed.setdefault(_canonical(name), dist.version)
    differs = [f"{name} {installed.get(name, 'missing')} (locked {version})"
               for name, version in sorted(locked_pins(data.decode("utf-8")).items())
               if installed.get(name) != version]
    return {"file": LOCK, "sha256": hashlib.sha256(data).hexdigest(), "matches": not differs,
            "differs": differs[:10] + ([f"and {len(differs) - 10} more"] if len(differs) > 10 else [])}


def collect(*, seeds: Any = None, config: Any = None, command: str | list[str] | None = None,
            extra: dict[str, Any] | None = None, mode: str | None = None, key: str | None = None) -> dict[str, Any]:
    """The provenance record of a result produced now (``extra`` adds fields, e.g. the cluster).

    ``mode`` defaults to ``config["mode"]`` when the configuration names one; ``key`` (the
    configuration key) defaults to the hash of ``config``.  ``lock`` is :func:`lock_record`: the
    lock file's path and SHA-256 in a source checkout, and whether the installed packages are the
    locked ones (None for an installed package, whose ``versions`` say what ran).
    """
    rev = revision()
    if isinstance(command, (list, tuple)):
        command = " ".join(map(str, command))
    if mode is None and isinstance(config, dict) and isinstance(config.get("mode"), str):
        mode = config["mode"]
    return {
        "revision": rev,
        "dirty": is_dirty(rev),
        "versions": versions(),
        "lock": lock_record(),
        "platform": platform.platform(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "mode": mode,
        "config_key": key if key is not None else config_key(config),
        "seeds": seeds,
        "config": config,
        "command": command if command is not None else " ".join(["repro"] + sys.argv[1:]),
        **(extra or {}),
    }


def sidecar(path: str | Path) -> Path:
    """The sidecar of ``path`` (``<file>.provenance.json`` beside it); a path naming no file is a one-line error."""
    path = Path(path)
    if not path.name:
        raise ReproInputError(f"{str(path)!r} names no file (an empty path, '.' or a root); give a data file")
    return path.with_name(path.name + SIDE)


def is_sidecar(path: str | Path) -> bool:
    return Path(path).name.endswith(SIDE)


def facts(path: str | Path) -> dict[str, Any]:
    """Name, SHA-256 and size of a file."""
    path = Path(path)
    return {"name": path.name, "sha256": sha256_file(path), "size": path.stat().st_size}


def input_entry(path: str | Path, relative_to: str | Path, record: dict[str, Any] | None = None) -> dict[str, Any]:
    """How a record names one of its inputs: relative path, SHA-256, and the input's mode and key.

    The input is verified against its own sidecar first, so a record never names a file that does
    not match its own provenance.  A file that carries its record inside (a sweep task record)
    passes that ``record``, already checked by its reader; its hash is then taken from the file.
    """
    path = Path(path)
    if record is None:
        rec = verify(path)
        digest = rec["file"]["sha256"]
    else:
        rec, digest = record, sha256_file(path)
    try:
        rel = Path(path).resolve().relative_to(Path(relative_to).resolve())
    except ValueError:
        rel = Path(os.path.relpath(Path(path).resolve(), Path(relative_to).resolve()))
    entry = {"path": rel.as_posix(), "sha256": digest, "mode": rec.get("mode"), "config_key": rec.get("config_key")}
    if rec.get("inputs_base", ".") != ".":  # sealed here, so that a changed base is seen (repro.verify)
        entry["inputs_base"] = rec["inputs_base"]
    return entry


def inputs_of(paths, folder: str | Path) -> list[dict[str, Any]]:
    """Input entries of ``paths`` relative to the output's ``folder`` (each input verified)."""
    return [input_entry(p, folder) for p in paths]


def write(path: str | Path, record: dict[str, Any], inputs: list[dict[str, Any]] | None = None,
          inputs_base: str = ".") -> Path:
    """Write the sidecar of the existing file ``path`` atomically, with its hash and size."""
    path = Path(path)
    rec = dict(record)
    rec["file"] = facts(path)
    if inputs is not None:
        rec["inputs"] = inputs
        rec["inputs_base"] = inputs_base
    rec.setdefault("inputs", [])
    rec.setdefault("inputs_base", inputs_base)
    return write_json_atomic(sidecar(path), rec)


def write_file(path: str | Path, writer: Callable[[Path], None], record: dict[str, Any],
               inputs: list[dict[str, Any]] | None = None, inputs_base: str = ".") -> Path:
    """Write ``path`` atomically with ``writer(tmp)``, then its sidecar (see the order of writes above)."""
    out = write_atomic(path, writer)
    write(out, record, inputs, inputs_base)
    return out


def read(path: str | Path) -> dict[str, Any]:
    """The provenance record of ``path`` (not checked against the file; see :func:`verify`)."""
    p = sidecar(path)
    if not p.exists():
        raise ReproInputError(f"{path} has no provenance record (expected {p.name} beside it)")
    try:
        rec = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise IntegrityError(f"{p}: the provenance record is not valid JSON ({exc})") from None
    if not isinstance(rec, dict):
        raise IntegrityError(f"{p}: the provenance record is not a JSON object")
    return rec


def verify(path: str | Path) -> dict[str, Any]:
    """The record of ``path`` after checking the file's size and SHA-256 against it.

    Raises :class:`IntegrityError` (one line naming the file) if the file is missing, has no
    record, has a record that does not fit the schema (:func:`record_problem`), or differs from the
    record (a truncated, edited or half-written file).
    """
    path = Path(path)
    if not path.is_file():
        raise IntegrityError(f"{path} does not exist")
    rec = read(path)
    wrong = record_problem(rec)
    if wrong is not None:
        raise IntegrityError(f"{path}: its provenance record is malformed: {wrong}")
    want = rec["file"]
    size = path.stat().st_size
    if size != want.get("size"):
        raise IntegrityError(f"{path}: {size} bytes, its provenance record says {want.get('size')} "
                             "(truncated, edited or half-written)")
    digest = sha256_file(path)
    if digest != want["sha256"]:
        raise IntegrityError(f"{path}: its SHA-256 {digest[:12]}... differs from its provenance record's "
                             f"{want['sha256'][:12]}... (edited or half-written)")
    return rec


# --- the schema of a record ------------------------------------------------------------------------

_HEX64 = re.compile(r"[0-9a-f]{64}")
BASES = (".", "external")


def _is_str(v: Any) -> bool:
    return isinstance(v, str)


def _is_opt_str(v: Any) -> bool:
    return v is None or isinstance(v, str)


def is_sha256(v: Any) -> bool:
    """Whether ``v`` is a SHA-256 as this package writes it (64 lowercase hex digits)."""
    return isinstance(v, str) and _HEX64.fullmatch(v) is not None


def is_size(v: Any) -> bool:
    """Whether ``v`` is a size in bytes (an int >= 0, not a bool)."""
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def is_file_name(v: Any) -> bool:
    """Whether ``v`` is the name of a file (no folder part)."""
    return isinstance(v, str) and v not in ("", ".", "..") and "/" not in v and "\x00" not in v


def is_relative_path(v: Any) -> bool:
    """Whether ``v`` is a non-empty relative path (a string without NUL)."""
    return isinstance(v, str) and v != "" and "\x00" not in v and not PurePosixPath(v).is_absolute()


def _is_base(v: Any) -> bool:
    return v in BASES


#: field: (check, what it must be, required); the fields of a record that are not listed are free
FILE_FIELDS: dict[str, tuple[Callable[[Any], bool], str, bool]] = {
    "name": (is_file_name, "a file name", True),
    "sha256": (is_sha256, "a SHA-256 (64 lowercase hex digits)", True),
    "size": (is_size, "a size in bytes (an integer >= 0)", True),
}
INPUT_FIELDS: dict[str, tuple[Callable[[Any], bool], str, bool]] = {
    "path": (is_relative_path, "a relative path (a non-empty string)", True),
    "sha256": (is_sha256, "a SHA-256 (64 lowercase hex digits)", True),
    "mode": (_is_opt_str, "a string or null", False),
    "config_key": (_is_opt_str, "a string or null", False),
    "inputs_base": (_is_base, f"one of {BASES}", False),
}
RECORD_FIELDS: dict[str, tuple[Callable[[Any], bool], str, bool]] = {
    "inputs_base": (_is_base, f"one of {BASES}", False),
    "mode": (_is_opt_str, "a string or null", False),
    "config_key": (_is_opt_str, "a string or null", False),
    "revision": (_is_opt_str, "a string or null", False),
    "dirty": (lambda v: v is None or isinstance(v, bool), "true, false or null", False),
    "versions": (lambda v: isinstance(v, dict) and all(isinstance(x, str) for x in v.values()),
                 "an object of version strings", False),
    "created": (_is_str, "a string", False),
    "platform": (_is_str, "a string", False),
    "command": (_is_opt_str, "a string or null", False),
}


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def fields_problem(obj: dict[str, Any], schema: dict[str, tuple[Callable[[Any], bool], str, bool]],
                   where: str) -> str | None:
    """The first field of ``obj`` that ``schema`` (field: (check, what it must be, required)) refuses, as one line."""
    for name, (ok, what, required) in schema.items():
        if name not in obj:
            if required:
                return f"{where}{name} is missing (it must be {what})"
            continue
        if not ok(obj[name]):
            return f"{where}{name} must be {what}, not {_show(obj[name])}"
    return None


def record_problem(rec: Any) -> str | None:
    """What is wrong with the shape of a provenance record (one line), or None if it fits the schema.

    The schema: ``file`` an object with ``name``, ``sha256`` and ``size``; ``inputs`` a list of
    objects with a relative ``path`` and a ``sha256`` (and optionally ``mode``, ``config_key``,
    ``inputs_base``); and the types of the other fields of :func:`collect` (:data:`RECORD_FIELDS`).
    """
    if not isinstance(rec, dict):
        return f"the record must be a JSON object, not {type(rec).__name__}"
    if "file" not in rec:
        return "file is missing (it must be an object with name, sha256 and size)"
    if not isinstance(rec["file"], dict):
        return f"file must be an object with name, sha256 and size, not {_show(rec['file'])}"
    wrong = fields_problem(rec["file"], FILE_FIELDS, "file.") or fields_problem(rec, RECORD_FIELDS, "")
    if wrong is not None:
        return wrong
    entries = rec.get("inputs", [])
    if not isinstance(entries, list):
        return f"inputs must be a list of objects with path and sha256, not {_show(entries)}"
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            return f"inputs[{i}] must be an object with path and sha256, not {_show(e)}"
        wrong = fields_problem(e, INPUT_FIELDS, f"inputs[{i}].")
        if wrong is not None:
            return wrong
    return None


def write_csv(path: str | Path, frame, *, seeds: Any = None, config: Any = None, command: Any = None,
              float_format: str | None = "%.12g", record: dict[str, Any] | None = None,
              inputs: list[dict[str, Any]] | None = None, inputs_base: str = ".") -> Path:
    """Write a pandas DataFrame as CSV atomically, with its provenance sidecar.

    ``float_format=None`` writes every float in its shortest round-trip form (exact).
    ``record`` is a provenance record already collected (else one is collected now).
    """
    rec = record if record is not None else collect(seeds=seeds, config=config, command=command)
    return write_file(path, lambda p: frame.to_csv(p, index=False, float_format=float_format), rec, inputs,
                      inputs_base)


def read_csv(path: str | Path, **kwargs):
    """A CSV table after verifying it against its provenance record."""
    import pandas as pd

    verify(path)
    return pd.read_csv(path, **kwargs)


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def write_parquet(path: str | Path, frame, *, seeds: Any = None, config: Any = None, command: Any = None,
                  record: dict[str, Any] | None = None, inputs: list[dict[str, Any]] | None = None) -> Path:
    """Write a pandas DataFrame as Parquet (pyarrow) atomically, with its provenance sidecar."""
    rec = record if record is not None else collect(seeds=seeds, config=config, command=command)
    return write_file(path, lambda p: frame.to_parquet(p, engine="pyarrow", index=False), rec, inputs)
