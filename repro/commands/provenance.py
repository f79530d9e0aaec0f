"""Print the provenance of a result or data file: revision, package versions, seeds, configuration, command.

FILE is the data file (its record is the sidecar FILE.provenance.json), the sidecar itself, or a
per-task sweep result (tasks/KEY.json), which carries its record inside.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ORDER = ("revision", "command", "created", "platform", "versions", "seeds", "config")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="a results table or data file")
    p.add_argument("--json", action="store_true", help="print the record as JSON")


def _read(path: Path) -> dict:
    from ..errors import ReproInputError
    from ..provenance import read

    if not path.exists():
        raise ReproInputError(f"{path} does not exist")
    if path.name.endswith(".provenance.json"):
        return json.loads(path.read_text())
    try:
        return read(path)
    except ReproInputError:
        embedded = _embedded(path)
        if embedded is None:
            raise
        return embedded


def _embedded(path: Path) -> dict | None:
    """The record inside a per-task sweep result (``tasks/<key>.json``), if ``path`` is one."""
    if path.suffix != ".json" or not path.is_file():
        return None
    try:
        rec = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not (isinstance(rec, dict) and isinstance(rec.get("provenance"), dict) and "config" in rec):
        return None
    return {**rec["provenance"], "seeds": {"entropy": rec.get("entropy")}, "config": rec["config"]}


def _show(value, indent: str = "  ") -> str:
    if isinstance(value, dict) and all(not isinstance(v, (dict, list)) for v in value.values()):
        return "\n".join(f"{indent}{k}: {v}" for k, v in value.items())
    return "\n".join(indent + line for line in json.dumps(value, indent=1).splitlines())


def main(args: argparse.Namespace) -> int:
    from ..errors import ReproInputError

    path = Path(args.file)
    try:
        record = _read(path)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ReproInputError(f"{path}: its provenance record is not valid JSON ({exc})") from None
    if not isinstance(record, dict):
        raise ReproInputError(f"{path}: its provenance record is not a JSON object")
    if args.json:
        print(json.dumps(record, indent=1))
        return 0
    print(f"provenance of {path}")
    for key in [*ORDER, *(k for k in record if k not in ORDER)]:
        if key not in record:
            continue
        value = record[key]
        if isinstance(value, (dict, list)):
            print(f"{key}:\n{_show(value)}")
        else:
            print(f"{key}: {value}")
    return 0
