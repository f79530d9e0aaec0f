"""Page stamps for ``repro book`` (loaded by _config.yml, ``sphinx.local_extensions``).

``repro book`` (``repro.book.pages``) names a folder in ``$REPRO_BOOK_PAGES``.  This extension

* sets ``$REPRO_BOOK_PAGE`` to the page Sphinx is about to read, so that the kernel started to
  execute it (which inherits the environment) knows which page it records;
* reports the pages listed in that folder's ``reread.json`` as outdated: their executed
  outputs were dropped because something they read or ran changed, so Sphinx must read (and
  execute) them again even though their source is unchanged.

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


def setup(app):
    app.connect("source-read", _name_page)
    app.connect("env-get-outdated", _reread)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
