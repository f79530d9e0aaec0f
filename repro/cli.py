"""The ``repro`` command.  Each subcommand lives in ``repro.commands.<name>`` and provides
``add_arguments(parser)`` and ``main(args) -> int``.  User errors print one line, no traceback.

Environment variables that libraries read at import (``NUMBA_NUM_THREADS``, ``MPLBACKEND``) and the
resource budgets (``REPRO_MEMORY_BUDGET``, ``REPRO_MAX_STEPS``, ``REPRO_MAX_TIME_STEPS``) are checked
before any command module is imported, so that a bad value is one line naming it."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import pkgutil
import sys

from . import __version__
from .errors import ReproInputError, check_budget_environment

#: order shown in ``repro --help``
ORDER = ["reproduce", "check", "run", "sweep", "verify", "bench", "book", "cite", "provenance"]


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


def _check_matplotlib_backend(value: str) -> None:
    """MPLBACKEND must name a matplotlib backend (matplotlib fails at import otherwise)."""
    if "matplotlib" not in sys.modules:
        if importlib.util.find_spec("matplotlib") is None:
            return
        os.environ.pop("MPLBACKEND")
        try:
            import matplotlib
        finally:
            os.environ["MPLBACKEND"] = value
    import matplotlib
    from matplotlib import rcsetup

    try:
        rcsetup.validate_backend(value)
    except ValueError:
        raise ReproInputError(f"environment variable MPLBACKEND={value!r} is not a matplotlib backend; "
                              "set a valid one, e.g. MPLBACKEND=Agg, or unset it") from None
    matplotlib.rcParams["backend"] = value


def check_environment() -> None:
    """Check the environment variables that libraries read at import, before any command starts."""
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and not (threads.strip().isdigit() and int(threads) >= 1):
        raise ReproInputError(f"environment variable NUMBA_NUM_THREADS={threads!r} must be a whole number >= 1; "
                              "set e.g. NUMBA_NUM_THREADS=1, or unset it")
    backend = os.environ.get("MPLBACKEND")
    if backend is not None:
        _check_matplotlib_backend(backend)
    check_budget_environment()  # REPRO_MEMORY_BUDGET, REPRO_MAX_STEPS, REPRO_MAX_TIME_STEPS


def _command_in(argv: list[str]) -> str:
    """The subcommand named in ``argv`` (for error messages given before parsing)."""
    return next((a for a in argv if not a.startswith("-")), "")


def _error(command: str, exc: ReproInputError) -> int:
    print(f"repro {command}: error: {exc}" if command else f"repro: error: {exc}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        check_environment()
    except ReproInputError as exc:
        return _error(_command_in(argv), exc)
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_main", None):
        parser.print_help()
        return 2
    try:
        return int(args._main(args) or 0)
    except ReproInputError as exc:
        return _error(args.command, exc)
    except KeyboardInterrupt:
        print(f"repro {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
