"""The checks of a built book: the Section V figures are readable images on their pages, the
check report lists every registered check, and no page loads a script from the network or one
the book lacks."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

from .layout import CHECK_PAGE, CHECK_TABLE_ID, FIGURES, figure_id


class _Page(HTMLParser):
    """Collects the images and scripts of a page, the figure each image lies in, and the text of one
    table."""

    def __init__(self, table_id: str) -> None:
        super().__init__(convert_charrefs=True)
        self.table_id = table_id
        self.figures: dict[str, list[str]] = {}  # figure id -> image sources inside it
        self.images: list[str] = []
        self.scripts: list[str] = []  # sources of <script src=...>
        self.ids: set[str] = set()
        self._fig_stack: list[str | None] = []
        self._table_depth = 0
        self.table_found = False
        self.table_text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"] or "")
        if tag == "figure" or (tag == "div" and "figure" in (a.get("class") or "").split()):
            self._fig_stack.append(a.get("id"))
            if a.get("id"):
                self.figures.setdefault(a["id"], [])
        elif tag == "div" and self._fig_stack:
            self._fig_stack.append(None)  # a nested div: keep the stack balanced
        if tag == "script" and a.get("src"):
            self.scripts.append(a["src"] or "")
        if tag == "img" and a.get("src"):
            self.images.append(a["src"] or "")
            for fid in self._fig_stack:
                if fid:
                    self.figures[fid].append(a["src"] or "")
        if tag == "table":
            if self._table_depth:
                self._table_depth += 1
            elif a.get("id") == self.table_id:
                self._table_depth = 1
                self.table_found = True

    def handle_endtag(self, tag: str) -> None:
        if (tag in ("figure", "div")) and self._fig_stack:
            self._fig_stack.pop()
        if tag == "table" and self._table_depth:
            self._table_depth -= 1

    def handle_data(self, data: str) -> None:
        if self._table_depth:
            self.table_text.append(data)


def _parse(path: Path, table_id: str = CHECK_TABLE_ID) -> _Page:
    page = _Page(table_id)
    page.feed(path.read_text(errors="replace"))
    page.close()
    return page


def _local_file(page_path: Path, src: str) -> Path | None:
    """The file of the book that ``src`` (on ``page_path``) names, or None for an address on the
    network (a scheme such as https: or data:, or a protocol-relative //host/...)."""
    if re.match(r"^([a-z][a-z0-9+.-]*:|//)", src, re.I):
        return None
    return page_path.parent / re.split(r"[?#]", src, maxsplit=1)[0]


def _png_ok(path: Path) -> bool:
    try:
        with open(path, "rb") as fh:
            head = fh.read(24)
    except OSError:
        return False
    if head[:8] == b"\x89PNG\r\n\x1a\n" and len(head) == 24:
        w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        return w > 0 and h > 0
    return head[:4] == b"<svg" or head[:5] == b"<?xml" or head[:3] == b"\xff\xd8\xff"


def registered_checks() -> list[str]:
    """Every registered check key ``label/part``."""
    from theorems.registry import load_all

    return sorted(load_all())


def verify_html(html_dir: str | Path) -> list[str]:
    """Problems of a built book: a missing Section V figure, or a check missing from the report."""
    html_dir = Path(html_dir)
    problems: list[str] = []
    if not (html_dir / "index.html").is_file():
        return [f"no built book at {html_dir} (index.html is missing)"]
    for label, page_name in FIGURES.items():
        page_path = html_dir / f"{page_name}.html"
        if not page_path.is_file():
            problems.append(f"figure {label}: page {page_name}.html is missing")
            continue
        page = _parse(page_path)
        fid = figure_id(label)
        srcs = page.figures.get(fid)
        if srcs is None:
            problems.append(f"figure {label}: no figure with id {fid!r} on {page_name}.html")
            continue
        good = [s for s in srcs if (f := _local_file(page_path, s)) is not None and _png_ok(f)]
        if not good:
            problems.append(f"figure {label}: the figure {fid!r} on {page_name}.html holds no readable image "
                            f"(sources: {', '.join(srcs) or 'none'})")
    check_path = html_dir / f"{CHECK_PAGE}.html"
    if not check_path.is_file():
        problems.append(f"the check report page {CHECK_PAGE}.html is missing")
    else:
        page = _parse(check_path)
        if not page.table_found:
            problems.append(f"{CHECK_PAGE}.html has no table with id {CHECK_TABLE_ID!r}")
        else:
            cells = {t.strip() for t in page.table_text}
            missing = [k for k in registered_checks() if k not in cells]
            if missing:
                problems.append(f"the check report lacks {len(missing)} registered check(s): "
                                f"{', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''}")
    problems += _script_problems(html_dir)
    return problems


def _script_problems(html_dir: Path) -> list[str]:
    """Scripts that would need the network or that are missing from the book, each with the
    first page that loads it and how many more do."""
    pages: dict[tuple[str, str], list[str]] = {}
    for page_path in sorted(html_dir.glob("*.html")):
        for src in _parse(page_path).scripts:
            f = _local_file(page_path, src)
            if f is None:
                what = "loads a script from the network"
            elif not f.is_file():
                what = "loads a script the book lacks"
            else:
                continue
            names = pages.setdefault((what, src), [])
            if page_path.name not in names:
                names.append(page_path.name)
    return [f"{names[0]}{f' and {len(names) - 1} more page(s)' if len(names) > 1 else ''} {what}: {src}"
            for (what, src), names in pages.items()]
