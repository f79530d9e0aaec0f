"""Two fixes for the theme stack of Jupyter Book 1.x, loaded by _config.yml
(``sphinx.local_extensions``).  Both remove JavaScript errors that every page would otherwise
log in the browser; neither changes the content.

* sphinx-thebe (0.3.x, loaded by Jupyter Book even with thebe off) registers its inline
  configuration script once with the application and once with the builder, so each page
  declares ``const THEBE_JS_URL`` twice and the second declaration is a SyntaxError.  The
  page's script list is de-duplicated (identical scripts, in their original order; an
  inline script registered with filename None and with "" is one script).
* The pydata theme needs a default colour mode; _config.yml sets it (html_context).
"""

from __future__ import annotations


def _key(js) -> tuple:
    # an inline script is registered once with filename None and once with "": the same script
    attributes = getattr(js, "attributes", {}) or {}
    return (getattr(js, "filename", js) or "", getattr(js, "priority", 0), tuple(sorted(attributes.items())))


def _dedupe_scripts(app, pagename, templatename, context, doctree) -> None:
    scripts = context.get("script_files")
    if scripts:
        kept: dict[tuple, object] = {}
        for js in scripts:
            kept.setdefault(_key(js), js)
        context["script_files"] = list(kept.values())


def setup(app):
    app.connect("html-page-context", _dedupe_scripts)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
