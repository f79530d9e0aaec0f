"""Three fixes for the theme stack of Jupyter Book 1.x, loaded by _config.yml
(``sphinx.local_extensions``).  The first two remove JavaScript errors that every page would
otherwise log in the browser, the third lets the pages be read in parallel; none changes the content.

* sphinx-thebe (0.3.x, loaded by Jupyter Book even with thebe off) registers its inline
  configuration script once with the application and once with the builder, so each page
  declares ``const THEBE_JS_URL`` twice and the second declaration is a SyntaxError.  The
  page's script list is de-duplicated (identical scripts, in their original order; an
  inline script registered with filename None and with "" is one script).
* The pydata theme needs a default colour mode; _config.yml sets it (html_context).
* Jupyter Book loads sphinx-multitoc-numbering (0.1.x) whatever ``use_multitoc_numbering``
  says, and that extension does not declare whether it is safe for parallel reading, so Sphinx
  would warn (a failed build with -W) and read the pages one by one.  It renumbers only the
  parts of a table of contents marked ``numbered``, and this book has none (book/_toc.yml), so
  it keeps no state across pages here: it is declared safe (``repro book -j``).  So is
  sphinx-jupyterbook-latex in a build that is not LaTeX (it sets its state up for LaTeX
  builders only).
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


def _declare_parallel_safe(app) -> None:
    """Mark the extensions that keep no state across the pages of this build (module docstring)."""
    names = ["sphinx_multitoc_numbering"]
    if app.builder.format != "latex":
        names.append("sphinx_jupyterbook_latex")
    for name in names:
        ext = app.extensions.get(name)
        if ext is not None:
            ext.parallel_read_safe = True


def setup(app):
    app.connect("html-page-context", _dedupe_scripts)
    app.connect("builder-inited", _declare_parallel_safe)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
