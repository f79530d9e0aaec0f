"""``repro verify``: check every output against its provenance, and its inputs, transitively.

For every file with a sidecar, :func:`verify_paths` checks

* the file's size and SHA-256 against its sidecar (:func:`repro.provenance.verify`);
* each recorded input: that it exists (unless the record says its inputs are ``external``,
  as for the reference tables of data/, made from a results folder that is not shipped), that
  its SHA-256 is the recorded one, that its mode and configuration key are those recorded, and
  that the output's mode is the input's; then the input itself, the same way;
* sweep task records (``tasks/<key>.json``, with ``<key>.npz``): the key is the hash of the
  recorded configuration, and the artifact matches the record's hash.

A file in a checked folder with no sidecar, and a sidecar whose file is missing, are problems.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import provenance
from .errors import ReproInputError
from .io import TMP_SUFFIX, sha256_file

#: folders of a results tree that hold records checked by their own rules, or logs
TASKS = "tasks"
LOGS = ("errors",)


@dataclass
class Report:
    """What was checked and every problem found (one line each)."""

    checked: int = 0
    external: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def summary(self) -> str:
        ext = f"; {self.external} recorded inputs outside the checked folders (hash recorded)" if self.external else ""
        return f"{self.checked} files verified, {len(self.problems)} problems{ext}"


class _Verifier:
    def __init__(self) -> None:
        self.report = Report()
        self.done: dict[Path, dict[str, Any] | None] = {}

    def problem(self, text: str) -> None:
        if text not in self.report.problems:
            self.report.problems.append(text)

    # --- task records --------------------------------------------------------------------------
    def task_record(self, path: Path) -> dict[str, Any] | None:
        """A sweep task record (``tasks/<key>.json``), checked: key, configuration, artifact."""
        from .sweep.keys import KEY_LENGTH, canonical_json

        path = path.resolve()
        if path in self.done:
            return self.done[path]
        self.done[path] = None
        try:
            rec = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            self.problem(f"{path}: the task record does not parse ({exc})")
            return None
        import hashlib

        key = hashlib.sha256(canonical_json(rec.get("config")).encode("ascii")).hexdigest()[:KEY_LENGTH] \
            if isinstance(rec, dict) and "config" in rec else None
        if not isinstance(rec, dict) or rec.get("key") != path.stem or key != path.stem:
            self.problem(f"{path}: the task record's key is not the hash of its configuration")
            return None
        art = rec.get("artifact")
        if art is not None:
            a = path.with_name(art.get("file", ""))
            if not a.is_file():
                self.problem(f"{a}: the artifact of task {path.stem} is missing")
                return None
            if a.stat().st_size != art.get("size") or sha256_file(a) != art.get("sha256"):
                self.problem(f"{a}: differs from the hash in its task record {path.name}")
                return None
        self.report.checked += 1
        mode = rec["config"].get("params", {}).get("mode")
        out = {"mode": mode if mode is not None else "sweep", "config_key": path.stem}
        self.done[path] = out
        return out

    # --- files with sidecars -------------------------------------------------------------------
    def file(self, path: Path) -> dict[str, Any] | None:
        path = path.resolve()
        if path in self.done:
            return self.done[path]
        self.done[path] = None
        if path.parent.name == TASKS and path.suffix in (".json", ".npz") and not provenance.sidecar(path).exists():
            rec = self.task_record(path.with_suffix(".json"))
            self.done[path] = rec
            return rec
        try:
            rec = provenance.verify(path)
        except ReproInputError as exc:
            self.problem(str(exc))
            return None
        self.report.checked += 1
        self.done[path] = rec
        self.inputs(path, rec)
        return rec

    def inputs(self, path: Path, rec: dict[str, Any]) -> None:
        entries = rec.get("inputs") or []
        if not isinstance(entries, list):
            self.problem(f"{path}: its provenance record's inputs are not a list")
            return
        external = rec.get("inputs_base") == "external"
        for e in entries:
            if not isinstance(e, dict) or "path" not in e or "sha256" not in e:
                self.problem(f"{path}: its provenance record has a malformed input entry")
                continue
            if external:
                self.report.external += 1
                continue
            src = (path.parent / e["path"]).resolve()
            if not src.is_file():
                self.problem(f"{path}: its input {e['path']} is missing")
                continue
            if sha256_file(src) != e["sha256"]:
                self.problem(f"{path}: its input {e['path']} is not the file it was made from (SHA-256 differs)")
                continue
            got = self.file(src)
            if got is None:
                continue
            if e.get("config_key") is not None and got.get("config_key") != e["config_key"]:
                self.problem(f"{path}: its input {e['path']} has configuration {got.get('config_key')}, "
                             f"recorded {e['config_key']}")
            want_mode = rec.get("mode")
            if want_mode is not None and got.get("mode") is not None and got.get("mode") != want_mode \
                    and got.get("mode") != "sweep":
                self.problem(f"{path}: mode {want_mode!r}, but its input {e['path']} is of mode {got.get('mode')!r}")

    # --- folders --------------------------------------------------------------------------------
    def folder(self, root: Path) -> None:
        files = sorted(p for p in root.rglob("*") if p.is_file())
        for p in files:
            rel = p.relative_to(root).parts
            if p.name.endswith(TMP_SUFFIX) or any(part in LOGS for part in rel[:-1]):
                continue
            if provenance.is_sidecar(p):
                target = p.with_name(p.name[: -len(provenance.SIDE)])
                if not target.exists():
                    self.problem(f"{p}: a provenance record whose file {target.name} is missing")
                continue
            if p.parent.name == TASKS and p.suffix == ".json" and not provenance.sidecar(p).exists():
                self.task_record(p)
                continue
            if p.parent.name == TASKS and p.suffix == ".npz" and not provenance.sidecar(p).exists():
                if not p.with_suffix(".json").exists():
                    continue  # an artifact whose record was not written yet (a killed run): recomputed
                self.task_record(p.with_suffix(".json"))
                continue
            if not provenance.sidecar(p).exists():
                self.problem(f"{p} has no provenance record ({p.name}{provenance.SIDE})")
                continue
            self.file(p)


def verify_paths(paths: list[str | Path]) -> Report:
    """Check every file (or every file under every folder) of ``paths``."""
    v = _Verifier()
    for raw in paths:
        if str(raw) == "":
            raise ReproInputError("an empty path was given; name a file or a folder to verify")
        p = Path(raw)
        if not p.exists():
            raise ReproInputError(f"{p} does not exist")
        if p.is_dir():
            v.folder(p)
        elif provenance.is_sidecar(p):
            v.file(p.with_name(p.name[: -len(provenance.SIDE)]))
        else:
            v.file(p)
    return v.report
