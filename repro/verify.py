"""``repro verify``: check every output against its provenance, and its inputs, transitively.

For every file with a sidecar, :func:`verify_paths` checks

* the sidecar against the schema of a record (:func:`repro.provenance.record_problem`), and the
  file's size and SHA-256 against it (:func:`repro.provenance.verify`);
* that the record describes this file: its ``file.name`` is the file's name, its mode is the one
  its configuration and its file name (``_quick``, ``_full``) say, and its role (the figure, table,
  sweep or example seed its configuration names) is the one its path says;
* each recorded input: that it exists (unless the record says its inputs are ``external``,
  as for the reference tables of data/, made from a results folder that is not shipped; an
  ``external`` input that is present at its recorded path is checked all the same), that its
  SHA-256 is the recorded one, that its mode, configuration key and ``inputs_base`` are those
  recorded, and that the output's mode is the input's; then the input itself, the same way:
  every file once, the chain walked with an explicit stack (any depth), a cycle reported;
* sweep task records (``tasks/<key>.json``, with ``<key>.npz``): the record fits its schema, the
  key is the hash of the recorded configuration, and the artifact matches the record's hash;
* a results folder of ``repro reproduce`` against its ``manifest.json``: every file the manifest
  lists is there and sealed by the manifest's sidecar, every file there is listed (sidecars, the
  manifest, ``timings.json``, the task cache ``tasks/`` and the logs excepted), and the manifest's
  inputs are in its folder (``inputs_base`` ``"."``).

A file in a checked folder with no sidecar, a sidecar whose file is missing, a symbolic link that
leads nowhere, and a folder with nothing to verify are problems.  What this cannot catch (a chain
resealed up to its top) is in docs/architecture.md, "What verify cannot catch".
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from . import provenance
from .errors import ReproInputError
from .io import TMP_SUFFIX, sha256_file

#: folders of a results tree that hold records checked by their own rules, or logs
TASKS = "tasks"
LOGS = ("errors",)
#: a results folder's manifest, and the files beside it that it does not list
MANIFEST = "manifest.json"
UNLISTED = ("manifest.json", "timings.json")
#: the keys of a manifest that list files (name: [paths] for results and figures, name: path for tables)
LISTINGS = ("results", "figures", "tables")
#: a file name that carries a mode (the reference tables of data/: section5_numbers_quick.csv)
_NAMED_MODE = re.compile(r"_(quick|full)$")
_SEED = re.compile(r"seed(\d+)")
_TASK_NAME = re.compile(r"[0-9a-f]{20}\.(json|npz)")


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


def _is_task_file(path: Path) -> bool:
    return path.parent.name == TASKS and path.suffix in (".json", ".npz") and not provenance.sidecar(path).exists()


def _resolve(path: Path) -> Path | None:
    try:
        return path.resolve()
    except (OSError, RuntimeError):  # a symlink loop
        return None


# --- the schema of a task record -------------------------------------------------------------------

def _is_outputs(v: Any) -> bool:
    return isinstance(v, dict) and all(isinstance(x, float) and math.isfinite(x) for x in v.values())


def _is_artifact(v: Any) -> bool:
    return v is None or (isinstance(v, dict) and provenance.is_file_name(v.get("file"))
                         and provenance.is_sha256(v.get("sha256")) and provenance.is_size(v.get("size")))


#: field: (check, what it must be, required)
TASK_FIELDS = {
    "key": (lambda v: isinstance(v, str), "a string", True),
    "config": (lambda v: isinstance(v, dict), "an object", True),
    "outputs": (_is_outputs, "an object of finite floats", True),
    "artifact": (_is_artifact, "null or an object with file, sha256 (64 hex digits) and size (an integer >= 0)", False),
    "entropy": (lambda v: isinstance(v, str), "a string", False),
    "provenance": (lambda v: isinstance(v, dict), "an object", False),
}


def task_problem(rec: Any) -> str | None:
    """What is wrong with the shape of a sweep task record (one line), or None."""
    if not isinstance(rec, dict):
        return f"the record must be a JSON object, not {type(rec).__name__}"
    return provenance.fields_problem(rec, TASK_FIELDS, "")


class _Verifier:
    OPEN, DONE = 1, 2

    def __init__(self) -> None:
        self.report = Report()
        self.own: dict[Path, dict[str, Any] | None] = {}  # each file's own check, once
        self.state: dict[Path, int] = {}  # the walk of the input chains: open (on the stack) or done
        self.manifests: set[Path] = set()

    def problem(self, text: str) -> None:
        if text not in self.report.problems:
            self.report.problems.append(text)

    # --- one file on its own ------------------------------------------------------------------------
    def node(self, path: Path) -> Path:
        """The file that stands for ``path`` in the chain: a task artifact is checked through its record."""
        return path.with_suffix(".json") if _is_task_file(path) else path

    def local(self, path: Path) -> dict[str, Any] | None:
        """The record of ``path`` after checking the file against it (its inputs not yet), once per file."""
        if path in self.own:
            return self.own[path]
        self.own[path] = None
        try:
            rec = self.task_record(path) if _is_task_file(path) else self.with_sidecar(path)
        except OSError as exc:
            self.problem(f"{path}: cannot be read ({exc.strerror or exc})")
            rec = None
        self.own[path] = rec
        return rec

    def task_record(self, path: Path) -> dict[str, Any] | None:
        """A sweep task record (``tasks/<key>.json``), checked: schema, key, configuration, artifact."""
        from .sweep.keys import KEY_LENGTH, canonical_json

        try:
            rec = json.loads(path.read_text())
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            self.problem(f"{path}: the task record does not parse ({exc})")
            return None
        wrong = task_problem(rec)
        if wrong is not None:
            self.problem(f"{path}: the task record is malformed: {wrong}")
            return None
        import hashlib

        key = hashlib.sha256(canonical_json(rec["config"]).encode("ascii")).hexdigest()[:KEY_LENGTH]
        if rec["key"] != path.stem or key != path.stem:
            self.problem(f"{path}: the task record's key is not the hash of its configuration")
            return None
        art = rec.get("artifact")
        if art is not None:
            if art["file"] != f"{path.stem}.npz":
                self.problem(f"{path}: the task record names the artifact {art['file']}, not {path.stem}.npz")
                return None
            a = path.with_name(art["file"])
            if not a.is_file():
                self.problem(f"{a}: the artifact of task {path.stem} is missing")
                return None
            if a.stat().st_size != art["size"] or sha256_file(a) != art["sha256"]:
                self.problem(f"{a}: differs from the hash in its task record {path.name}")
                return None
        self.report.checked += 1
        params = rec["config"].get("params")
        mode = params.get("mode") if isinstance(params, dict) else None
        return {"mode": mode if isinstance(mode, str) else "sweep", "config_key": path.stem, "inputs_base": ".",
                "inputs": []}

    def with_sidecar(self, path: Path) -> dict[str, Any] | None:
        try:
            rec = provenance.verify(path)
        except ReproInputError as exc:
            self.problem(str(exc))
            return None
        self.report.checked += 1
        wrong = identity_problem(path, rec)
        if wrong is not None:
            self.problem(f"{path}: {wrong}")
        if path.name == MANIFEST:
            self.manifest(path, rec)
        return rec

    # --- the input chains ---------------------------------------------------------------------------
    def walk(self, start: Path) -> None:
        """Check ``start`` and every file its inputs lead to, each once, with an explicit stack."""
        start = self.node(start)
        if start in self.state:
            return
        self.state[start] = self.OPEN
        stack: list[tuple[Path, Iterator[Path]]] = [(start, iter(self.inputs(start)))]
        while stack:
            here, rest = stack[-1]
            nxt = next(rest, None)
            if nxt is None:
                self.state[here] = self.DONE
                stack.pop()
                continue
            seen = self.state.get(nxt)
            if seen is None:
                self.state[nxt] = self.OPEN
                stack.append((nxt, iter(self.inputs(nxt))))
            elif seen == self.OPEN:
                chain = [p for p, _ in stack]
                loop = " -> ".join(p.name for p in chain[chain.index(nxt):] + [nxt])
                self.problem(f"{nxt}: a cycle in its inputs ({loop}); no file can be made from itself")

    def inputs(self, path: Path) -> list[Path]:
        """Check ``path`` and its recorded inputs against it; the inputs to walk next."""
        rec = self.local(path)
        if rec is None:
            return []
        external = rec.get("inputs_base") == "external"
        mode = rec.get("mode")
        out = []
        for e in rec.get("inputs") or []:
            src = _resolve(path.parent / e["path"])
            if src is None:
                self.problem(f"{path}: its input {e['path']} cannot be resolved (a symbolic link loop)")
                continue
            if external and not src.is_file():  # outside the checked folders: only its recorded mode
                self.report.external += 1
                if _modes_differ(mode, e.get("mode")):
                    self.problem(f"{path}: mode {mode!r}, but its input {e['path']} is recorded of mode {e['mode']!r}")
                continue
            if not src.is_file():
                self.problem(f"{path}: its input {e['path']} is missing")
                continue
            child = self.node(src)
            got = self.local(child)
            if got is not None:
                out.append(child)
            try:
                same = sha256_file(src) == e["sha256"]
            except OSError as exc:
                self.problem(f"{path}: its input {e['path']} cannot be read ({exc.strerror or exc})")
                continue
            if not same:
                self.problem(f"{path}: its input {e['path']} is not the file it was made from (SHA-256 differs)")
                continue
            if got is None:
                continue
            if e.get("config_key") is not None and got.get("config_key") != e["config_key"]:
                self.problem(f"{path}: its input {e['path']} has configuration {got.get('config_key')}, "
                             f"recorded {e['config_key']}")
            if e.get("inputs_base", ".") != got.get("inputs_base", "."):
                self.problem(f"{path}: its input {e['path']} has inputs_base {got.get('inputs_base', '.')!r}, "
                             f"recorded {e.get('inputs_base', '.')!r}")
            if _modes_differ(mode, got.get("mode")):
                self.problem(f"{path}: mode {mode!r}, but its input {e['path']} is of mode {got.get('mode')!r}")
        return out

    # --- a results folder and its manifest ----------------------------------------------------------
    def manifest(self, mf: Path, rec: dict[str, Any]) -> None:
        """A results folder's manifest: its inputs in its folder, its listing sealed, the folder listed."""
        if mf in self.manifests:
            return
        self.manifests.add(mf)
        listed = _listing(mf)
        if isinstance(listed, str):
            self.problem(f"{mf}: {listed}")
            return
        if rec.get("inputs_base", ".") != ".":
            self.problem(f"{mf}: a results folder's manifest has inputs_base {rec.get('inputs_base')!r}; "
                         "its inputs are the files of its folder ('.')")
        sealed = {e["path"] for e in rec.get("inputs") or []}
        for rel in sorted(sealed - set(listed)):
            self.problem(f"{mf}: its record names {rel} as an input, not in its listing")
        for rel in sorted(set(listed) - sealed):
            self.problem(f"{mf}: lists {rel}, which its record does not seal (not among its inputs)")
        root, listed = mf.parent, set(listed)
        for rel in sorted(listed):
            if not (root / rel).is_file():
                self.problem(f"{root / rel}: listed in {mf} but missing")
        for p in sorted(root.rglob("*")):
            rel = p.relative_to(root)
            if not p.is_file() or rel.as_posix() in listed or provenance.is_sidecar(p):
                continue
            if p.name.endswith(TMP_SUFFIX) or any(part in LOGS for part in rel.parts[:-1]):
                continue
            if len(rel.parts) == 1 and p.name in UNLISTED:
                continue
            if len(rel.parts) == 2 and rel.parts[0] == TASKS and _TASK_NAME.fullmatch(p.name):
                continue  # the task cache, checked by its own rules
            self.problem(f"{p}: a file of the results folder {root}, not listed in its manifest ({MANIFEST})")

    # --- folders ------------------------------------------------------------------------------------
    def folder(self, root: Path) -> None:
        found = 0
        for p in sorted(root.rglob("*")):
            rel = p.relative_to(root).parts
            if p.name.endswith(TMP_SUFFIX) or any(part in LOGS for part in rel[:-1]):
                continue
            if p.is_symlink() and not p.exists():
                self.problem(f"{p}: a symbolic link that leads nowhere (broken, or a loop)")
                continue
            if not p.is_file():
                continue
            if provenance.is_sidecar(p):
                target = p.with_name(p.name[: -len(provenance.SIDE)])
                if not target.exists():
                    self.problem(f"{p}: a provenance record whose file {target.name} is missing")
                continue
            if _is_task_file(p) and p.suffix == ".npz" and not p.with_suffix(".json").exists():
                continue  # an artifact whose record was not written yet (a killed run): recomputed
            if not _is_task_file(p) and not provenance.sidecar(p).exists():
                self.problem(f"{p} has no provenance record ({p.name}{provenance.SIDE})")
                continue
            path = _resolve(p)
            if path is not None:
                found += 1
                self.walk(path)
        if not found:
            self.problem(f"{root}: nothing to verify (no file with a provenance record, and no task record)")


def _modes_differ(want: Any, got: Any) -> bool:
    """Whether an output of mode ``want`` cannot be made from an input of mode ``got`` (sweeps mix freely)."""
    return want is not None and got is not None and want != got and "sweep" not in (want, got)


def _listing(mf: Path) -> list[str] | str:
    """The paths a manifest lists, or what is wrong with it (one line)."""
    try:
        m = json.loads(mf.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return f"not a results folder's manifest (not JSON: {exc})"
    if not isinstance(m, dict) or not all(isinstance(m.get(k), dict) for k in LISTINGS):
        return f"not a results folder's manifest (a JSON object with {', '.join(LISTINGS)})"
    out: list[str] = []
    for key in LISTINGS:
        for name, paths in m[key].items():
            for rel in [paths] if isinstance(paths, str) else paths if isinstance(paths, list) else [None]:
                if not provenance.is_relative_path(rel) or ".." in Path(rel).parts:
                    return f"its {key} entry {name!r} is not a path (or list of paths) inside the folder"
                out.append(Path(rel).as_posix())
    return out


def identity_problem(path: Path, rec: dict[str, Any]) -> str | None:
    """Whether ``rec`` describes the file ``path`` (its name, mode and role), as one line, or None."""
    name, mode = rec["file"]["name"], rec.get("mode")
    if name != path.name:
        return f"its provenance record describes {name!r}, not this file (a record moved, or edited)"
    cfg = rec.get("config") if isinstance(rec.get("config"), dict) else {}
    if isinstance(cfg.get("mode"), str) and mode is not None and cfg["mode"] != mode:
        return f"its record's mode {mode!r} is not its configuration's mode {cfg['mode']!r}"
    stem = path.stem
    named = _NAMED_MODE.search(stem)
    if named and mode != "sweep" and mode != named[1]:
        return f"its record is of mode {mode!r}, its file name says {named[1]!r}"
    for role in ("figure", "table"):
        if isinstance(cfg.get(role), str):
            if cfg[role] != stem:
                return f"its record is of {role} {cfg[role]!r}, its file name says {stem!r}"
            break
    else:
        if mode == "sweep" and isinstance(cfg.get("name"), str) and "task" in cfg and cfg["name"] != stem:
            return f"its record is of sweep {cfg['name']!r}, its file name says {stem!r}"
    seed = _SEED.fullmatch(stem)
    if seed and path.parent.parent.name == "results" and isinstance(cfg.get("name"), str):
        if cfg["name"] != path.parent.name:
            return f"its record is of example {cfg['name']!r}, its folder says {path.parent.name!r}"
        if isinstance(rec.get("seeds"), list) and rec["seeds"] != [int(seed[1])]:
            return f"its record is of seeds {rec['seeds']}, its file name says seed {int(seed[1])}"
    return None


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
            v.walk(p.with_name(p.name[: -len(provenance.SIDE)]).resolve())
        else:
            v.walk(p.resolve())
    return v.report
