"""Run the benchmarks; each figure is reported with its baseline measured in the same run."""

from __future__ import annotations

import argparse
import json

from ..errors import ReproInputError

#: group names: each runs the benchmarks it lists
GROUPS = {"manifolds": ("manifold-grids",), "particles": ("particles-sde", "particles-kde")}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("names", nargs="*", metavar="NAME", help="benchmarks to run (default: all); the groups "
                   + ", ".join(f"{g} ({' + '.join(m)})" for g, m in GROUPS.items()) + " run their members")
    p.add_argument("--json", action="store_true", help="print a JSON list of records")
    p.add_argument("--quick", action="store_true", help="smaller sizes (for tests)")
    p.add_argument("--list", action="store_true", help="list the benchmarks and exit")


def selected(names: list[str], benches: dict) -> list[str]:
    """The benchmarks named (a group stands for its members), in order, each once; default: all."""
    unknown = [n for n in names if n not in benches and n not in GROUPS]
    if unknown:
        raise ReproInputError(f"unknown benchmark(s) {', '.join(map(repr, unknown))}; choose from: "
                              f"{', '.join([*benches, *GROUPS])}")
    chosen = [m for n in names for m in GROUPS.get(n, (n,))] or list(benches)
    return list(dict.fromkeys(chosen))


def main(args: argparse.Namespace) -> int:
    from ..bench import load_all

    benches = load_all()
    if args.list:
        print("\n".join([*benches, *(f"{g} (= {' + '.join(m)})" for g, m in GROUPS.items())]))
        return 0
    records = []
    for name in selected(args.names, benches):
        records += benches[name](quick=args.quick)
    if args.json:
        print(json.dumps([r.to_json() for r in records], indent=1))
    else:
        for r in records:
            ratio = "-" if r.ratio is None else f"{r.ratio:.3g}"
            base = "-" if r.baseline is None else f"{r.baseline:.4g}"
            print(f"{r.name:40s} {r.value:12.4g} {r.unit:14s} baseline {base:>10s} ({r.baseline_name}) ratio {ratio:>8s}  {r.goal}")
    return 0
