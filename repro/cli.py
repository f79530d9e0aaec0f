"""The ``repro`` command.  Each subcommand lives in ``repro.commands.<name>`` and provides
``add_arguments(parser)`` and ``main(args) -> int``.  User errors print one line, no traceback."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import __version__
from .errors import ReproInputError

#: order shown in ``repro --help``
ORDER = ["reproduce", "check", "run", "sweep", "bench", "book", "cite", "provenance"]


def _commands() -> dict[str, object]:
    import repro.commands as pkg

    found = {m.name: importlib.import_module(f"repro.commands.{m.name}") for m in pkgutil.iter_modules(pkg.__path__)}
    return {name: found[name] for name in sorted(found, key=lambda n: (ORDER.index(n) if n in ORDER else 99, n))}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="repro", description=(
        "Reproduce and verify 'Density Stabilization Strategies for Nonholonomic Agents on Compact Manifolds'."))
    parser.add_argument("--version", action="version", version=f"repro {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, mod in _commands().items():
        p = sub.add_parser(name, help=(mod.__doc__ or "").strip().splitlines()[0], description=mod.__doc__)
        mod.add_arguments(p)
        p.set_defaults(_main=mod.main)
    return parser




def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_main", None):
        parser.print_help()
        return 2
    try:
        return int(args._main(args) or 0)
    except ReproInputError as exc:
        print(f"repro {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"repro {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
