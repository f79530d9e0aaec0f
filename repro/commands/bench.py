"""Run the benchmarks; each figure is reported with its baseline measured in the same run.

``--save FILE`` writes the records with the machine facts (:mod:`repro.bench.record`).
``--compare BASE`` runs the benchmarks (by default those saved in BASE) and flags each ratio that
fell by more than 20% against BASE; ``--compare BASE NEW`` compares two saved files and runs
nothing.  A regression prints one line and the exit status is 1."""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import ReproInputError, require_output_file

#: group names: each runs the benchmarks it lists
GROUPS = {"manifolds": ("manifold-grids",), "particles": ("particles-sde", "particles-kde")}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("names", nargs="*", metavar="NAME", help="benchmarks to run (default: all); the groups "
                   + ", ".join(f"{g} ({' + '.join(m)})" for g, m in GROUPS.items()) + " run their members")
    p.add_argument("--json", action="store_true", help="print a JSON list of records")
    p.add_argument("--quick", action="store_true", help="smaller sizes (for tests)")
    p.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    p.add_argument("--save", metavar="FILE", help="write the records and the machine facts to FILE (JSON)")
    p.add_argument("--compare", nargs="+", metavar="FILE", help="BASE [NEW]: flag every ratio that fell by more "
                   "than 20%% from the saved run BASE to this run (or to the saved run NEW, without running)")


def selected(names: list[str], benches: dict) -> list[str]:
    """The benchmarks named (a group stands for its members), in order, each once; default: all."""
    unknown = [n for n in names if n not in benches and n not in GROUPS]
    if unknown:
        raise ReproInputError(f"unknown benchmark(s) {', '.join(map(repr, unknown))}; choose from: "
                              f"{', '.join([*benches, *GROUPS])}")
    chosen = [m for n in names for m in GROUPS.get(n, (n,))] or list(benches)
    return list(dict.fromkeys(chosen))


#: the fields of a saved record and their kinds (None allowed where the record has no baseline)
FIELDS = {"name": (str,), "value": (int, float), "unit": (str,), "baseline": (int, float, type(None)),
          "ratio": (int, float, type(None)), "baseline_name": (str,), "goal": (str,)}


def _saved(path: str) -> dict:
    """A saved run whose every record has the fields the comparison reads; else one line naming the first bad one."""
    from ..bench import record

    data = record.read(path)
    for i, r in enumerate(data["records"]):
        if not isinstance(r, dict):
            raise ReproInputError(f"{path}: record {i} is not an object (a saved run holds records of repro bench --save)")
        for key, kinds in FIELDS.items():
            if key not in r:
                raise ReproInputError(f"{path}: record {i} ({r.get('name', 'unnamed')!r}) lacks {key!r}; every record "
                                      f"of a saved run has {', '.join(FIELDS)} (save it again with repro bench --save)")
            if isinstance(r[key], bool) or not isinstance(r[key], kinds):
                raise ReproInputError(f"{path}: record {i} ({r.get('name', 'unnamed')!r}) has {key} = {r[key]!r}; "
                                      f"expected {' or '.join('null' if k is type(None) else k.__name__ for k in kinds)}")
    return data


def _print(records: list[dict], as_json: bool) -> None:
    if as_json:
        print(json.dumps(records, indent=1))
        return
    for r in records:
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.3g}"
        base = "-" if r["baseline"] is None else f"{r['baseline']:.4g}"
        print(f"{r['name']:40s} {r['value']:12.4g} {r['unit']:14s} baseline {base:>10s} ({r['baseline_name']}) "
              f"ratio {ratio:>8s}  {r['goal']}")


def main(args: argparse.Namespace) -> int:
    from ..bench import load_all, record

    benches = load_all()
    if args.list:
        print("\n".join([*benches, *(f"{g} (= {' + '.join(m)})" for g, m in GROUPS.items())]))
        return 0
    compare = args.compare or []
    if len(compare) > 2:
        raise ReproInputError(f"--compare takes BASE or BASE NEW (saved runs); got {len(compare)} files")
    base = _saved(compare[0]) if compare else None
    if len(compare) == 2:
        if args.names or args.save:
            raise ReproInputError("--compare BASE NEW compares two saved runs; it takes no benchmark names or --save")
        records = _saved(compare[1])["records"]
    else:
        names = args.names
        if base is not None and not names:  # the benchmarks of the saved run
            names = [n for n in dict.fromkeys(r.get("bench") for r in base["records"]) if n in benches]
        chosen = selected(names, benches)
        if args.save:
            require_output_file(args.save, "--save")  # before the benchmarks run: a bad path must not cost their time
        load_before = record.load()
        records = []
        for name in chosen:
            records += [{**r.to_json(), "bench": name} for r in benches[name](quick=args.quick)]
        if args.save:
            print(f"saved {len(records)} records with the machine facts to {record.save(args.save, records, load_before)}",
                  file=sys.stderr)
    _print(records, args.json)
    if base is None:
        return 0
    lines = record.regressions(base["records"], records)
    missing = record.unmatched(base["records"], records)
    if missing:
        print(f"not compared (not in this run): {', '.join(missing)}", file=sys.stderr)
    print("\n".join(lines) if lines else f"no ratio fell by more than {100 * record.TOLERANCE:.0f}% "
          f"against {compare[0]}", file=sys.stderr if not lines else sys.stdout)
    return 1 if lines else 0
