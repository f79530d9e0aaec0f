"""Page stamps for ``repro book`` (loaded by _config.yml, ``sphinx.local_extensions``).

``repro book`` (``repro.book.pages``) names a folder in ``$REPRO_BOOK_PAGES``.  This extension

* sets ``$REPRO_BOOK_PAGE`` to the page Sphinx is about to read, so that the kernel started to
  execute it (which inherits the environment) knows which page it records;
* reports the pages listed in that folder's ``reread.json`` as outdated: their executed
  outputs were dropped because something they read or ran changed, so Sphinx must read (and
  execute) them again even though their source is unchanged;
* with parallel reading (``-j N``), orders the pages to read so that Sphinx's chunks of pages
  carry equal expected work (``repro.book.reading.balanced``, from the costs in that folder's
  ``read_costs.json``).

Without ``$REPRO_BOOK_PAGES`` (a plain ``jupyter-book build``) it does nothing.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

PAGES_ENV = "REPRO_BOOK_PAGES"
PAGE_ENV = "REPRO_BOOK_PAGE"


def _name_page(app, docname, source) -> None:
    if os.environ.get(PAGES_ENV):
        os.environ[PAGE_ENV] = docname


def _reread(app, env, added, changed, removed) -> list[str]:
    folder = os.environ.get(PAGES_ENV)
    if not folder:
        return []
    try:
        names = json.loads((Path(folder) / "reread.json").read_text())
    except (OSError, ValueError):
        return []
    return [n for n in names if isinstance(n, str) and n in env.found_docs and n not in added | changed]


def _balance(app, env, docnames) -> None:
    folder = os.environ.get(PAGES_ENV)
    if not folder or app.parallel < 2 or len(docnames) <= 5:  # Sphinx reads fewer than 6 pages serially
        return
    from sphinx.util.parallel import make_chunks

    from repro.book.reading import balanced, read_costs

    sizes = [len(c) for c in make_chunks(list(docnames), app.parallel)]
    docnames[:] = balanced(docnames, read_costs(folder), sizes, app.parallel)


def setup(app):
    app.connect("source-read", _name_page)
    app.connect("env-get-outdated", _reread)
    app.connect("env-before-read-docs", _balance)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
