"""``repro reproduce``: every figure and table of Section V, written to one folder.

Layout of ``out``: ``results/<example>/seed<k>.npz`` (runs), ``figures/<FIG>.png|pdf``,
``tables/<name>.csv`` (numbers, parameters, audit, errata, studies, reachability), and
``manifest.json`` (what was written, wall times, mode).  Every file has a provenance sidecar.
Quick mode (the default) keeps the models and shrinks N and the seed counts; ``full`` runs the
paper's sizes.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pandas as pd

from .. import provenance
from ..io import write_json_atomic
from .config import FULL, config, parameter_table
from .studies import ensemble, eps_study, k_study, numbers

#: figures of each example, by the paper's labels
FIGURES = {"brockett": ("BI1", "L1nonin"), "so3": ("SO31", "SO32"), "brockett-interacting": ("brockettint", "L1inin"),
           "sphere-interacting": ("S2",)}
#: seeds behind the figures (without interaction: one run of the paper's size is the paper's figure)
FIGURE_SEEDS = {"brockett": (1, 2), "so3": (1, 2), "brockett-interacting": (3, 10), "sphere-interacting": (3, 10)}


def _table(frame: pd.DataFrame, path: Path, **prov) -> Path:
    return provenance.write_csv(path, frame, **prov)


def draw_figures(results: dict[str, list], out: Path, prov: dict[str, Any]) -> dict[str, list[str]]:
    """Draw the seven Section V figures from saved results (figures only read results)."""
    from ..plotting import figures as F
    from ..plotting import save

    made: dict[str, list[str]] = {}

    def put(label: str, fig) -> None:
        made[label] = [str(p) for p in save(fig, out / "figures" / label, prov)]

    put("BI1", F.bi1(results["brockett"][0]))
    put("L1nonin", F.l1nonin(results["brockett"]))
    put("SO31", F.so31(results["so3"][0]))
    put("SO32", F.so32(results["so3"][0]))
    put("brockettint", F.brockettint(results["brockett-interacting"][0]))
    put("L1inin", F.l1inin(results["brockett-interacting"]))
    put("S2", F.s2(results["sphere-interacting"][0]))
    return made


def reproduce(out: str | Path, full: bool = False, refresh_data: bool = False, progress: bool = False,
              data_dir: str | Path | None = None) -> dict[str, Any]:
    """Run every example, write figures and tables to ``out``; return the manifest."""
    out = Path(out)
    quick = not full
    mode = "full" if full else "quick"
    prov = provenance.collect(config={"mode": mode}, seeds="0..9 (see tables)")
    manifest: dict[str, Any] = {"mode": mode, "wall": {}, "results": {}, "figures": {}, "tables": {}}
    t_all = time.perf_counter()
    results: dict[str, list] = {}
    for name in FULL:
        cfg = config(name, quick)
        t0 = time.perf_counter()
        runs = ensemble(cfg, FIGURE_SEEDS[name][1 if full else 0], progress)
        manifest["wall"][name] = time.perf_counter() - t0
        results[name] = runs
        manifest["results"][name] = [str(r.save(out / "results" / name / f"seed{r.seed}.npz")) for r in runs]
    # figures read the saved results back
    from .results import ExampleResult

    loaded = {name: [ExampleResult.load(p) for p in paths] for name, paths in manifest["results"].items()}
    t0 = time.perf_counter()
    manifest["figures"] = draw_figures(loaded, out, prov)
    manifest["wall"]["figures"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    table, raw = numbers(quick, progress)
    manifest["wall"]["numbers"] = time.perf_counter() - t0
    tables = {"numbers": table, "parameters": parameter_table()}
    from ..audit import audit_table
    from ..errata import load_all

    tables["audit"] = audit_table().astype({"evidence": str})
    tables["errata"] = pd.DataFrame([{"id": e.id, "location": e.location, "title": e.title, "status": e.status,
                                      "claim": e.claim, "finding": e.finding} for e in load_all().values()])
    t0 = time.perf_counter()
    tables["k_study"] = k_study(quick, progress)
    tables["eps_study"] = eps_study(quick, progress)
    manifest["wall"]["studies"] = time.perf_counter() - t0
    from .reachability import brockett_as_stated, sphere_minimal_k

    tables["reachability"] = pd.DataFrame([{"example": "brockett-interacting", "units": u, **brockett_as_stated(u).to_dict()}
                                           for u in ("probability", "agents")] +
                                          [{"example": "sphere-interacting", "units": u,
                                            "k needed for the report (necessary)": sphere_minimal_k(u)}
                                           for u in ("normalized area", "area")])
    for name, frame in tables.items():
        manifest["tables"][name] = str(_table(frame, out / "tables" / f"{name}.csv", config={"mode": mode}))
    from ..plotting import figures as F
    from ..plotting import save

    manifest["figures"]["k-study"] = [str(p) for p in save(F.parameter_study(tables["k_study"], "k", "l1_at_100", logx=True),
                                                         out / "figures" / "k-study", prov)]
    manifest["figures"]["eps-study"] = [str(p) for p in save(F.parameter_study(tables["eps_study"], "eps",
                                                                               "moving_fraction_at_100", hue="estimate"),
                                                           out / "figures" / "eps-study", prov)]
    manifest["raw_numbers"] = raw
    manifest["wall"]["total"] = time.perf_counter() - t_all
    if refresh_data:
        manifest["data"] = refresh_reference_data(tables, results, raw, data_dir, mode)
    write_json_atomic(out / "manifest.json", manifest)
    return manifest


def refresh_reference_data(tables: dict[str, pd.DataFrame], results: dict[str, list], raw: dict, data_dir, mode: str):
    """Write the small reference tables of data/ (with provenance) that the regression tests read."""
    data = Path(data_dir) if data_dir else Path(__file__).resolve().parents[2] / "data"
    written = {}
    summary = pd.DataFrame([{"setting": k, **v} for k, v in raw.items()])
    written["numbers"] = str(provenance.write_csv(data / f"section5_numbers_{mode}.csv", summary,
                                                  config={"mode": mode}, seeds="0..n-1 per setting"))
    curves = []
    for name, runs in results.items():
        for r in runs:
            for t, l1 in zip(r.times, r.l1):
                curves.append({"example": name, "seed": r.seed, "t": t, "l1": l1, "l1_floor": r.l1_floor,
                               "moving": None if r.moving is None else int(r.moving[list(r.times).index(t)])})
    written["curves"] = str(provenance.write_csv(data / f"section5_curves_{mode}.csv", pd.DataFrame(curves),
                                                 config={"mode": mode}, seeds="see column seed"))
    for key in ("k_study", "eps_study"):
        written[key] = str(provenance.write_csv(data / f"section5_{key}_{mode}.csv", tables[key], config={"mode": mode}))
    return written


def refresh_from_results(out: str | Path, data_dir: str | Path | None = None) -> dict[str, str]:
    """Refresh data/ from a results folder that ``reproduce`` wrote earlier (nothing is rerun)."""
    import json

    from ..errors import ReproInputError
    from .results import ExampleResult

    out = Path(out)
    mf = out / "manifest.json"
    if not mf.exists():
        raise ReproInputError(f"{out} holds no manifest.json; give a folder written by `repro reproduce --out`")
    manifest = json.loads(mf.read_text())
    results = {name: [ExampleResult.load(p) for p in paths] for name, paths in manifest["results"].items()}
    tables = {key: pd.read_csv(manifest["tables"][key]) for key in ("k_study", "eps_study")}
    return refresh_reference_data(tables, results, manifest["raw_numbers"], data_dir, manifest["mode"])


def manifest_summary(manifest: dict[str, Any]) -> str:
    lines = [f"mode {manifest['mode']}: {manifest['wall']['total']:.0f} s"]
    lines += [f"  {k}: {v:.1f} s" for k, v in manifest["wall"].items() if k != "total"]
    lines.append(f"  figures: {', '.join(manifest['figures'])}")
    lines.append(f"  tables: {', '.join(manifest['tables'])}")
    return "\n".join(lines)


__all__ = ["reproduce", "refresh_from_results", "FIGURES", "manifest_summary"]
