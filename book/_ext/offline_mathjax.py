"""MathJax served from the book itself, so that every formula renders with no network.

Sphinx loads MathJax 3 from a CDN by default; offline, each formula shows as its TeX source.
The ``book`` extra installs jupyter-server-mathjax, the MathJax 2.7 tree that the Jupyter
notebook ships.  This extension stages that tree as ``_static/mathjax`` and points Sphinx's
mathjax extension at it, with a MathJax 2 configuration for the math MyST writes:
``\\(..\\)`` and ``\\[..\\]`` inside elements of class ``math`` (MyST marks the rest of each
page to be ignored), typeset in HTML-CSS with the STIX web fonts of the tree.
``myst_update_mathjax`` is off in _config.yml, since MyST would otherwise write a MathJax 3
configuration.
"""

from __future__ import annotations

import os
from pathlib import Path

from sphinx.errors import ExtensionError

#: the MathJax 2 configuration (MathJax.Hub.Config) for MyST's output
MATHJAX2_CONFIG = {
    # the combined configuration the notebook uses: TeX input (with AMSmath), HTML-CSS output
    "config": ["TeX-AMS-MML_HTMLorMML-full.js"],
    "tex2jax": {
        "inlineMath": [["\\(", "\\)"]],
        "displayMath": [["\\[", "\\]"]],
        "processEscapes": False,
        "processEnvironments": False,
        "processClass": "tex2jax_process|mathjax_process|math|output_area",
        "ignoreClass": "tex2jax_ignore|mathjax_ignore|document",
    },
    # the STIX web fonts shipped in the tree; never fonts of the reader's system, never images
    "HTML-CSS": {"availableFonts": [], "preferredFont": None, "webFont": "STIX-Web", "imageFont": None},
    "messageStyle": "none",
    "showMathMenu": False,
}


def mathjax_tree() -> Path:
    """The MathJax 2 tree installed by jupyter-server-mathjax (one-line error if it is missing)."""
    try:
        import jupyter_server_mathjax
    except ImportError:
        raise ExtensionError("MathJax for the offline book is missing: install the book extra "
                             "(pip install -e '.[book]')") from None
    tree = Path(jupyter_server_mathjax.__file__).resolve().parent / "static"
    if not (tree / "MathJax.js").is_file():
        raise ExtensionError(f"no MathJax.js in {tree}: reinstall jupyter-server-mathjax")
    return tree


def _configure(app, config) -> None:
    tree = mathjax_tree()
    # a folder whose only entry is mathjax -> the installed tree; Sphinx copies it to _static
    staging = Path(app.doctreedir).parent / "mathjax-static"
    staging.mkdir(parents=True, exist_ok=True)
    link = staging / "mathjax"
    if not (link.is_symlink() and link.resolve() == tree):
        if link.is_symlink() or link.exists():
            link.unlink()
        os.symlink(tree, link, target_is_directory=True)
    config.html_static_path = list(config.html_static_path) + [str(staging)]
    config.mathjax_path = "mathjax/MathJax.js"
    config.mathjax2_config = MATHJAX2_CONFIG
    config.mathjax3_config = None


def setup(app):
    app.connect("config-inited", _configure)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
