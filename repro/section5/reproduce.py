"""``repro reproduce``: every figure and table of Section V, written to one folder, resumably.

Layout of ``out`` (every path in the manifest is relative to ``out``, so a copied folder is
self-contained):

* ``tasks/<key>.json`` and ``tasks/<key>.npz``: one keyed, cached task per (example, seed) run
  (:mod:`repro.section5.runs`, the same cache as ``repro sweep``);
* ``results/<example>/seed<k>.npz``: the runs behind the figures;
* ``figures/<label>.png|pdf``: the seven figures and the study figures;
* ``tables/<name>.csv``: numbers, parameters, audit, errata, studies, reachability;
* ``manifest.json``: the mode and what was written (each file's SHA-256 is in the manifest's
  sidecar); ``timings.json``: the stage times and task counts of the last run.

Every file has a provenance sidecar whose ``inputs`` name, with their hashes, the files it was
made from (task artifacts for results and tables, results for figures, every output for the
manifest), so ``repro verify out`` checks the whole folder transitively.

**Resuming.**  Runs are computed only when their task is not in the cache.  A figure is redrawn
and a table or result rewritten only when its inputs or the code changed (its sidecar names
both), so a run killed with ``kill -9`` and started again recomputes only what was unfinished,
and its outputs are bit-identical to an uninterrupted run's.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pandas as pd

from .. import provenance
from ..errors import ReproInputError, require_output_dir
from ..examples.config import ExampleConfig, parameter_table
from ..examples.results import ExampleResult
from ..fingerprint import fingerprint
from ..io import clean_temporaries, sha256_bytes
from ..sweep.cache import TaskCache
from ..sweep.keys import TaskSpec
from ..sweep.runner import RunOptions, run_tasks
from . import runs as R
from .mode import NAMES, Mode
from .registry import FIGURES, STUDY_FIGURES, TABLES
from .studies import eps_study, k_study, numbers, plan, require_feasible_plan

MANIFEST = "manifest.json"
#: the stage times and task counts of the last run (they differ between runs; the manifest does not)
TIMINGS = "timings.json"
SEEDS_NOTE = "seeds 0..n-1 of each setting (see the tables)"


class RunStore:
    """Runs read back from the task cache, verified, each once (the run source of the tables)."""

    def __init__(self, cache: TaskCache, mode: Mode) -> None:
        self.cache, self.mode = cache, mode
        self._loaded: dict[str, ExampleResult] = {}
        self.used: list[TaskSpec] = []

    def spec(self, cfg: ExampleConfig, seed: int) -> TaskSpec:
        return R.run_spec(cfg, seed, self.mode.name)

    def __call__(self, cfg: ExampleConfig, seed: int) -> ExampleResult:
        spec = self.spec(cfg, seed)
        if spec.key not in self._loaded:
            try:
                self._loaded[spec.key] = R.load_run(self.cache.artifact(spec))
            except ValueError as exc:
                raise ReproInputError(f"the run {cfg.name} seed {seed} is not in the cache ({exc})") from None
        self.used.append(spec)
        return self._loaded[spec.key]

    def inputs(self, specs: list[TaskSpec], folder: Path) -> list[dict[str, Any]]:
        """Input entries (task artifacts, relative to ``folder``) of the runs ``specs``."""
        seen, out = set(), []
        for s in specs:
            if s.key in seen:
                continue
            seen.add(s.key)
            out.append(provenance.input_entry(self.cache.artifact_path(s.key), folder,
                                              {"mode": self.mode.name, "config_key": s.key}))
        return out


def _up_to_date(path: Path, inputs: list[dict[str, Any]], key: str) -> bool:
    """Whether ``path`` exists, matches its sidecar, and was made from these inputs with this key."""
    try:
        rec = provenance.verify(path)
    except ReproInputError:
        return False
    strip = [{k: e.get(k) for k in ("path", "sha256")} for e in rec.get("inputs", [])]
    return rec.get("config_key") == key and strip == [{k: e.get(k) for k in ("path", "sha256")} for e in inputs]


def _put(path: Path, blob: bytes, record: dict[str, Any], inputs: list[dict[str, Any]]) -> Path:
    """Write ``blob`` with its sidecar unless the same bytes from the same inputs are there already."""
    if _up_to_date(path, inputs, record["config_key"]) and provenance.read(path)["file"]["sha256"] == sha256_bytes(blob):
        return path
    return provenance.write_file(path, lambda p: p.write_bytes(blob), record, inputs)


def figure_code() -> str:
    """Fingerprint of the code that draws figures."""
    return fingerprint("repro.section5.registry", "repro.plotting.figures")


def table_code() -> str:
    """Fingerprint of the code that makes the tables (the errata modules are found at run time)."""
    import pkgutil

    import repro.errata as errata

    extra = [f"repro.errata.{m.name}" for m in pkgutil.iter_modules(errata.__path__)]
    return fingerprint("repro.section5.studies", "repro.audit", "repro.examples.reachability", *extra)


def _key(code: str, *parts: Any) -> str:
    return provenance.config_key([code, *parts])


def _table_bytes(frame: pd.DataFrame) -> bytes:
    return frame.to_csv(index=False, float_format="%.12g").encode()


def _draw(path: Path, make, record: dict[str, Any], inputs: list[dict[str, Any]]) -> list[Path]:
    """Draw a figure (PNG and PDF, :func:`repro.plotting.render`) unless both are up to date; the
    files."""
    from ..plotting import FORMATS, close, render

    targets = [path.with_suffix(f".{fmt}") for fmt in FORMATS]
    if not all(_up_to_date(t, inputs, record["config_key"]) for t in targets):
        fig = make()
        try:
            for t, blob in zip(targets, render(fig).values()):
                _put(t, blob, record, inputs)
        finally:
            close(fig)
    return targets


def _rel(path: Path, out: Path) -> str:
    return path.resolve().relative_to(out.resolve()).as_posix()


def _run_options(out: Path, scheduler: str | None, workers: int | None, progress: bool) -> RunOptions:
    return RunOptions(out=out, serial=not (scheduler or workers), scheduler=scheduler, workers=workers,
                      progress=progress)


def reproduce(out: str | Path, mode: Mode | None = None, *, refresh_data: bool = False, allow_dirty: bool = False,
              data_dir: str | Path | None = None, scheduler: str | None = None, workers: int | None = None,
              progress: bool = False, command: str | None = None) -> dict[str, Any]:
    """Run (or resume) every Section V run, write figures, tables and the manifest; return the manifest."""
    mode = mode or Mode()
    require_feasible_plan(mode)  # before the folder is made: nothing is written for a run that cannot finish
    out = require_output_dir(out)
    if refresh_data:
        data_dir = check_refresh(mode, data_dir, allow_dirty)
    options = _run_options(out, scheduler, workers, progress)
    clean_temporaries(out)
    wall: dict[str, float] = {}
    t_all = time.perf_counter()
    wanted = plan(mode)
    cache = TaskCache(out)
    store = RunStore(cache, mode)
    specs = [store.spec(cfg, seed) for cfg, seed in wanted]
    t0 = time.perf_counter()
    done = run_tasks(specs, options, (R.__name__,), command, desc="runs", all_threads=True)
    wall["runs"] = time.perf_counter() - t0
    tasks = {"total": len(done.records), "computed": done.computed, "from_cache": done.cached,
             "backend": done.backend}
    manifest: dict[str, Any] = {"mode": mode.name, "code": R.code_fingerprint(), "results": {}, "figures": {},
                                "tables": {}}

    # the runs behind the figures, as results files
    t0 = time.perf_counter()
    result_paths: dict[str, list[Path]] = {}
    for name in NAMES:
        cfg = mode.config(name)
        paths = []
        for seed in range(mode.figure_seeds(name)):
            spec = store.spec(cfg, seed)
            blob = cache.artifact(spec)
            target = out / "results" / name / f"seed{seed}.npz"
            rec = provenance.collect(seeds=[seed], config=cfg.to_dict(), mode=mode.name, key=spec.key, command=command)
            _put(target, blob, rec, store.inputs([spec], target.parent))
            paths.append(target)
        result_paths[name] = paths
        manifest["results"][name] = [_rel(p, out) for p in paths]
    wall["results"] = time.perf_counter() - t0

    # the figures read the results files back
    t0 = time.perf_counter()
    for f in FIGURES:
        target = out / "figures" / f.label
        inputs = provenance.inputs_of(result_paths[f.example], target.parent)
        rec = provenance.collect(seeds=list(range(len(result_paths[f.example]))), config={"figure": f.label,
                                 "example": f.example, "mode": mode.name}, key=_key(figure_code(), "figure", f.label, inputs),
                                 command=command)
        paths = result_paths[f.example]  # read back (and verified) only if the figure is redrawn
        drawn = _draw(target, lambda: f.render([ExampleResult.load(p) for p in paths]), rec, inputs)
        manifest["figures"][f.label] = [_rel(p, out) for p in drawn]
    wall["figures"] = time.perf_counter() - t0

    # the tables, from the cached runs
    t0 = time.perf_counter()
    tables, raw, table_runs = build_tables(mode, store)
    wall["tables"] = time.perf_counter() - t0
    table_paths: dict[str, Path] = {}
    for name in TABLES:
        target = out / "tables" / f"{name}.csv"
        inputs = store.inputs(table_runs.get(name, []), target.parent)
        rec = provenance.collect(seeds=SEEDS_NOTE if inputs else None, config={"table": name, "mode": mode.name},
                                 key=_key(table_code(), "table", name, inputs), command=command)
        table_paths[name] = _put(target, _table_bytes(tables[name]), rec, inputs)
        manifest["tables"][name] = _rel(table_paths[name], out)
    for sf in STUDY_FIGURES:
        target = out / "figures" / sf.label
        inputs = provenance.inputs_of([table_paths[sf.table]], target.parent)
        rec = provenance.collect(config={"figure": sf.label, "table": sf.table, "mode": mode.name},
                                 key=_key(figure_code(), "figure", sf.label, inputs), command=command)
        frame = tables[sf.table]
        drawn = _draw(target, lambda: sf.render(frame), rec, inputs)
        manifest["figures"][sf.label] = [_rel(p, out) for p in drawn]
    manifest["raw_numbers"] = raw
    write_manifest(out, manifest, mode, command)
    wall["total"] = time.perf_counter() - t_all
    log = {"wall": wall, "tasks": tasks}
    provenance.write_file(out / TIMINGS, lambda p: p.write_text(json.dumps(log, indent=1, default=str) + "\n"),
                          provenance.collect(config=mode.to_dict(), mode=mode.name, command=command))
    manifest.update(log)
    if refresh_data:
        manifest["data"] = refresh_reference_data(out, manifest, Path(data_dir))
    clean_temporaries(out)  # at the end as at the start: a successful run leaves no temporary
    return manifest


def build_tables(mode: Mode, store: RunStore) -> tuple[dict[str, pd.DataFrame], dict, dict[str, list[TaskSpec]]]:
    """The tables of Section V from the cached runs, and the runs each was made from."""
    from ..audit import audit_table
    from ..errata import load_all
    from ..examples.reachability import brockett_as_stated, sphere_minimal_k

    used: dict[str, list[TaskSpec]] = {}
    tables: dict[str, pd.DataFrame] = {}
    start = len(store.used)
    tables["numbers"], raw = numbers(mode, store)
    used["numbers"], start = store.used[start:], len(store.used)
    tables["parameters"] = parameter_table()
    tables["audit"] = audit_table().astype({"evidence": str})
    tables["errata"] = pd.DataFrame([{"id": e.id, "location": e.location, "title": e.title, "status": e.status,
                                      # the template: its numbers are filled from the evidence in the book's
                                      # errata chapter (computing every erratum's evidence here would cost a
                                      # minute, and some read the checkout's data/)
                                      "claim": e.claim, "finding": e.template}
                                     # by id: the registry's order follows which errata module was imported
                                     # first (the audit's evidence imports some), so it is not fixed
                                     for e in sorted(load_all().values(), key=lambda e: e.id)])
    tables["k_study"] = k_study(mode, store)
    used["k_study"], start = store.used[start:], len(store.used)
    tables["eps_study"] = eps_study(mode, store)
    used["eps_study"] = store.used[start:]
    tables["reachability"] = pd.DataFrame(
        [{"example": "brockett-interacting", "units": u, **brockett_as_stated(u).to_dict()}
         for u in ("probability", "agents")] +
        [{"example": "sphere-interacting", "units": u, "k needed for the report (necessary)": sphere_minimal_k(u)}
         for u in ("normalized area", "area")])
    return tables, raw, used


def write_manifest(out: Path, manifest: dict[str, Any], mode: Mode, command: str | None) -> Path:
    """The manifest with its sidecar, whose inputs are every file it lists."""
    files = [p for paths in manifest["results"].values() for p in paths]
    files += [p for paths in manifest["figures"].values() for p in paths]
    files += list(manifest["tables"].values())
    inputs = provenance.inputs_of([out / p for p in files], out)
    rec = provenance.collect(config=mode.to_dict(), mode=mode.name, key=_key(fingerprint(__name__), "manifest", inputs), command=command)
    blob = (json.dumps(manifest, indent=1, default=str) + "\n").encode()
    return provenance.write_file(out / MANIFEST, lambda p: p.write_bytes(blob), rec, inputs)


# --- reference data ---------------------------------------------------------------------------------

def default_data_dir() -> Path:
    """The source checkout's data/ (reference data are written there only)."""
    from .._checkout import require_checkout

    return require_checkout("repro reproduce --refresh-data (it rewrites the repository's data/)") / "data"


def check_refresh(mode: Mode, data_dir: str | Path | None, allow_dirty: bool) -> Path:
    """Where reference data go, after refusing what must not become reference data (before any work)."""
    if not mode.reference:
        raise ReproInputError(f"--refresh-data needs the quick or full mode; {mode.name} replaces N or the seeds")
    target = Path(data_dir) if data_dir is not None else default_data_dir()
    rev = provenance.revision()
    if provenance.is_dirty(rev) and not allow_dirty:
        raise ReproInputError(f"the tree is modified ({rev}): reference data are made from a clean commit; "
                              "commit first, or pass --allow-dirty")
    return target


def read_manifest(out: Path) -> dict[str, Any]:
    """A results folder's manifest, verified against its sidecar (one-line errors)."""
    mf = out / MANIFEST
    if not out.is_dir():
        raise ReproInputError(f"{out} is not a folder; give a folder written by `repro reproduce --out`")
    if not mf.is_file():
        raise ReproInputError(f"{out} holds no {MANIFEST}; give a folder written by `repro reproduce --out`")
    provenance.verify(mf)
    try:
        manifest = json.loads(mf.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReproInputError(f"{mf} is not valid JSON ({exc})") from None
    missing = [k for k in ("mode", "results", "tables", "raw_numbers") if k not in manifest]
    if missing:
        raise ReproInputError(f"{mf} lacks {', '.join(missing)}; rerun `repro reproduce --out {out}`")
    return manifest


def _verified(out: Path, rel: str, mode: str) -> Path:
    """A file of the manifest, verified, and of the manifest's mode."""
    p = out / rel
    if Path(rel).is_absolute() or ".." in Path(rel).parts:
        raise ReproInputError(f"{out / MANIFEST} names {rel}, outside the folder")
    rec = provenance.verify(p)
    if rec.get("mode") != mode:
        raise ReproInputError(f"{p} is of mode {rec.get('mode')!r}; the manifest is of mode {mode!r}")
    return p


def refresh_reference_data(out: Path, manifest: dict[str, Any], data: Path) -> dict[str, str]:
    """Write the small reference tables of data/ from a verified results folder.

    Each table's sidecar names, with their hashes, the results it was made from (relative to the
    results folder, ``inputs_base = "external"``: the folder is not shipped).
    """
    out = Path(out)
    mode = manifest["mode"]
    slug = Mode.from_name(mode).slug
    paths = {name: [_verified(out, p, mode) for p in ps] for name, ps in manifest["results"].items()}
    tables = {k: _verified(out, manifest["tables"][k], mode) for k in ("numbers", "k_study", "eps_study")}
    clean_temporaries(data)
    written = {}
    cfg = {"mode": mode}

    def put(name: str, frame: pd.DataFrame, sources: list[Path], seeds: str) -> None:
        inputs = provenance.inputs_of(sources, out)
        rec = provenance.collect(config=cfg, mode=mode, seeds=seeds, key=_key(fingerprint(__name__), "data", name, inputs))
        written[name] = str(provenance.write_csv(data / f"section5_{name}_{slug}.csv", frame, record=rec,
                                                 inputs=inputs, inputs_base="external"))

    summary = pd.DataFrame([{"setting": k, **v} for k, v in manifest["raw_numbers"].items()])
    put("numbers", summary, [out / MANIFEST], "0..n-1 per setting")
    curves = []
    for name, ps in paths.items():
        for p in ps:
            r = ExampleResult.load(p)
            for i, (t, l1) in enumerate(zip(r.times, r.l1)):
                curves.append({"example": name, "seed": r.seed, "t": t, "l1": l1, "l1_floor": r.l1_floor,
                               "moving": None if r.moving is None else int(r.moving[i])})
    put("curves", pd.DataFrame(curves), [p for ps in paths.values() for p in ps], "see column seed")
    for key in ("k_study", "eps_study"):
        put(key, provenance.read_csv(tables[key]), [tables[key]], SEEDS_NOTE)
    return written


def refresh_from_results(out: str | Path, data_dir: str | Path | None = None, allow_dirty: bool = False) -> dict[str, str]:
    """Refresh data/ from a results folder that ``reproduce`` wrote earlier (nothing is rerun; all verified)."""
    out = Path(out)
    manifest = read_manifest(out)
    data = check_refresh(Mode.from_name(manifest["mode"]), data_dir, allow_dirty)
    return refresh_reference_data(out, manifest, data)


def manifest_summary(manifest: dict[str, Any]) -> str:
    t = manifest["tasks"]
    lines = [f"mode {manifest['mode']}: {manifest['wall']['total']:.0f} s; runs: {t['total']} "
             f"({t['computed']} computed, {t['from_cache']} from the cache)"]
    lines += [f"  {k}: {v:.1f} s" for k, v in manifest["wall"].items() if k != "total"]
    lines.append(f"  figures: {', '.join(manifest['figures'])}")
    lines.append(f"  tables: {', '.join(manifest['tables'])}")
    return "\n".join(lines)


__all__ = ["reproduce", "refresh_from_results", "manifest_summary", "read_manifest", "RunStore"]
