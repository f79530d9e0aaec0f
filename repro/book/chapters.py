"""What the chapters call to read the book's data and to show it.

The data folder is ``$REPRO_BOOK_DATA`` (set by ``repro book``), else ``book/_generated``.
Every file is verified against its provenance sidecar before it is read.
"""

from __future__ import annotations

import html
import json
import os
from pathlib import Path
from typing import Any

from ..errors import ReproInputError
from .layout import CHECK_TABLE_ID, DATA_ENV, REPO_HREF_ENV, ROOT, data_folder


def data_dir() -> Path:
    """The data folder of this build (``$REPRO_BOOK_DATA``, else ``book/_generated``)."""
    d = Path(os.environ[DATA_ENV]) if os.environ.get(DATA_ENV) else data_folder(None)
    if not (d / "mode.json").is_file():
        raise ReproInputError(f"no book data in {d}; generate it with 'repro book' (or 'repro book --quick')")
    return d


def _json(name: str) -> Any:
    """A JSON file of the data folder, verified against its sidecar."""
    from .. import provenance

    path = data_dir() / name
    provenance.verify(path)
    return json.loads(path.read_text())


def mode() -> dict[str, Any]:
    """The mode record of the build that made the data (mode, counts, wall times, provenance)."""
    return _json("mode.json")


def manifest() -> dict[str, Any]:
    """The book's index of the Section V reproduction: its results, figures and tables (paths
    relative to the reproduction's folder ``reproduce/``)."""
    return _json("reproduction.json")


def _local(path: str) -> Path:
    """A path of the index (relative to the reproduction's folder, or, from an older manifest,
    absolute: then re-rooted in this data folder if the folder was moved)."""
    p = Path(path)
    if not p.is_absolute():
        p = data_dir() / "reproduce" / p
    if p.is_file():
        return p
    parts = p.parts
    if "reproduce" in parts:
        i = len(parts) - 1 - parts[::-1].index("reproduce")  # the last "reproduce" component
        q = data_dir().joinpath(*parts[i:])
        if q.is_file():
            return q
    raise ReproInputError(f"the book data lacks {path}; regenerate it with 'repro book'")


def results(name: str) -> list:
    """The saved runs (:class:`~repro.examples.results.ExampleResult`) of a Section V example."""
    from ..examples.results import ExampleResult

    paths = manifest()["results"].get(name)
    if not paths:
        raise ReproInputError(f"the book data has no results of example {name!r}")
    return [ExampleResult.load(_local(p)) for p in paths]


def table(name: str) -> Any:
    """A table of the reproduction (numbers, parameters, audit, errata, k_study, eps_study, reachability)."""
    tables = manifest()["tables"]
    if name not in tables:
        raise ReproInputError(f"the book data has no table {name!r}; it has {', '.join(tables)}")
    from .. import provenance

    return provenance.read_csv(_local(tables[name]))  # verified against its sidecar first


def checks() -> list[dict[str, Any]]:
    """The records of the check report (``repro check --json``)."""
    return _json("checks.json")


def bench_run() -> dict[str, Any]:
    """The benchmark run: ``{"machine": facts of the run that measured them, "records": [...]}``."""
    return _json("bench.json")


def bench() -> list[dict[str, Any]]:
    """The benchmark records (``repro bench --json``)."""
    return bench_run()["records"]


def _value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    try:
        import numpy as np

        if isinstance(v, np.ndarray):
            return _value(v.tolist())
        if isinstance(v, np.generic):
            return _value(v.item())
    except ImportError:  # pragma: no cover
        pass
    return str(v)


def flatten(evidence: Any, prefix: str = "") -> list[tuple[str, str]]:
    """(item, value) pairs of a nested evidence dict; nested keys are joined by ' / '."""
    if not isinstance(evidence, dict):
        return [(prefix or "value", _value(evidence))]
    rows: list[tuple[str, str]] = []
    for k, v in evidence.items():
        key = f"{prefix} / {k}" if prefix else str(k)
        if isinstance(v, dict) and v:
            rows += flatten(v, key)
        else:
            rows.append((key, _value(v)))
    return rows


def evidence_html(evidence: Any, seconds: float | None = None) -> str:
    """An evidence dict as an escaped two-column HTML table (class ``evidence``)."""
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td><code>{html.escape(v)}</code></td></tr>"
                   for k, v in flatten(evidence))
    cap = f"<caption>evidence, computed in {seconds:.2f} s</caption>" if seconds is not None else ""
    return (f'<div class="evidence-wrapper"><table class="evidence table">{cap}'
            f"<thead><tr><th>item</th><th>value</th></tr></thead><tbody>{rows}</tbody></table></div>")


def image(fig: Any) -> Any:
    """A matplotlib figure as a PNG image for a page (drawn with the package's pinned style and
    saving settings, as :func:`repro.plotting.save` does), after which the figure is closed."""
    import io

    from IPython.display import Image

    from ..plotting import close, style

    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png")
    close(fig)
    return Image(data=buf.getvalue(), format="png")


def _missing(x: Any) -> bool:
    """None, or the NaN a pandas column puts in its place."""
    return x is None or (isinstance(x, float) and x != x)


def _fmt(x: Any) -> str:
    if _missing(x):
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return str(x)


def _bound(sense: str | None, bound: Any) -> str:
    if _missing(bound):
        return "-"
    if sense == "in" and isinstance(bound, (list, tuple)) and len(bound) == 2:
        return f"in [{_fmt(bound[0])}, {_fmt(bound[1])}]"
    return f"{sense or ''} {_fmt(bound)}".strip()


def _source(src: str | None, repo_href: str | None) -> str:
    """The check's source as 'path:line' relative to the repository (a link when the repository
    is reachable from the HTML folder by a relative path)."""
    if _missing(src) or not src:
        return "-"
    path, _, line = src.rpartition(":")
    if not path or not line.isdigit():
        path, line = src, ""
    try:
        rel = Path(path).resolve().relative_to(ROOT).as_posix() if ROOT is not None else path
    except ValueError:
        rel = path
    text = html.escape(f"{rel}:{line}" if line else rel)
    if repo_href is not None and not Path(rel).is_absolute():
        href = html.escape(f"{repo_href.rstrip('/')}/{rel}", quote=True)
        return f'<a class="check-source" href="{href}"><code>{text}</code></a>'
    return f"<code>{text}</code>"


def check_report(records: list[dict[str, Any]] | None = None) -> Any:
    """One row per (registered check, space): the report's record, or 'not run' for checks
    skipped in quick mode.  Returns a pandas DataFrame of plain values (and a 'status' column)."""
    import pandas as pd

    from theorems.registry import load_all

    records = checks() if records is None else records
    by_key = {(f"{r['label']}/{r['part']}", r["space"]): r for r in records}
    rows = []
    for key, c in load_all().items():
        for space in c.space_names():
            r = by_key.get((key, space))
            if r is None:
                rows.append({"check": key, "label": c.label, "statement": c.statement, "space": space,
                             "measured": None, "bound": None, "sense": c.sense, "negative control": c.control_name,
                             "control caught": None, "control measured": None, "passed": None,
                             "in hypothesis": None, "status": "not run (slow; skipped in quick mode)" if c.slow
                             else "not run", "source": c.source, "seconds": None, "error": None})
                continue
            nc = r.get("negative_control") or {}
            ok = bool(r.get("passed")) and bool(nc.get("caught"))
            rows.append({"check": key, "label": r["label"], "statement": r.get("statement", c.statement),
                         "space": space, "measured": r.get("measured"), "bound": r.get("bound"),
                         "sense": r.get("sense", c.sense), "negative control": nc.get("name", c.control_name),
                         "control caught": nc.get("caught"), "control measured": nc.get("measured"),
                         "passed": r.get("passed"), "in hypothesis": r.get("in_hypothesis"),
                         "status": "pass" if ok else ("FAIL" if not r.get("passed") else "control NOT caught"),
                         "source": r.get("source", c.source), "seconds": r.get("seconds"),
                         "error": r.get("error") or nc.get("error")})
    return pd.DataFrame(rows)


def check_report_html(frame: Any = None) -> str:
    """The check report as an HTML table with id :data:`CHECK_TABLE_ID`; every cell is escaped
    (the source cell is a link built from escaped parts)."""
    frame = check_report() if frame is None else frame
    repo_href = os.environ.get(REPO_HREF_ENV)
    head = ["check", "statement", "space", "measured", "bound", "negative control", "control", "result",
            "in hypothesis", "source"]
    out = ['<div class="check-report-wrapper">', f'<table id="{CHECK_TABLE_ID}" class="check-report table">',
           "<thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr></thead>", "<tbody>"]
    for r in frame.to_dict("records"):
        status = r["status"]
        cls = {"pass": "check-pass", "FAIL": "check-fail", "control NOT caught": "check-fail"}.get(status,
                                                                                                "check-notrun")
        caught = None if _missing(r["control caught"]) else bool(r["control caught"])
        control = "-" if caught is None else ("caught" if caught else "NOT caught")
        if caught is not None and not _missing(r["control measured"]):
            control += f" ({_fmt(r['control measured'])})"
        hyp = "-" if _missing(r["in hypothesis"]) else ("yes" if r["in hypothesis"] else "no")
        result = status + (f": {r['error']}" if not _missing(r.get("error")) and r.get("error") else "")
        cells = [r["check"], r["statement"], r["space"], _fmt(r["measured"]), _bound(r["sense"], r["bound"]),
                 r["negative control"], control, result, hyp]
        out.append(f'<tr class="{cls}">' + "".join(f"<td>{html.escape(str(v))}</td>" for v in cells) +
                   f"<td>{_source(r['source'], repo_href)}</td></tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)
