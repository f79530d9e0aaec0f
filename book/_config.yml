# The companion book of the reproducibility package (Jupyter Book 1.x).
# Build it with `repro book` (or `repro book --quick`): that command first generates the data
# the chapters read (book/_generated, passed as $REPRO_BOOK_DATA), then runs
# `jupyter-book build book -W --keep-going`, so any warning or failed cell fails the build.
# Nothing here needs the network to build: no launch buttons, comments, analytics or
# repository links.
title: "Density stabilization on compact manifolds: the companion book"
# as in CITATION.cff
author: The repro-density-stabilization developers
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, _generated, Thumbs.db, .DS_Store, "**.ipynb_checkpoints"]

execute:
  # executed at build time and kept in the jupyter-cache, which only knows the cells' code;
  # `repro book` drops a page's cached execution when a file it read or the code it ran changed
  # (repro.book.pages; the page_stamps extension below re-reads such a page)
  execute_notebooks: cache
  # seconds per cell; the slowest cells (errata evidence, the gap sweep) take well under a minute
  timeout: 1800
  allow_errors: false
  # anything a cell writes to stderr (a Python warning, a stray message) is a build warning,
  # hence (with -W) a failed build
  stderr_output: warn
  show_tb: true

parse:
  myst_enable_extensions:
    - colon_fence
    - dollarmath
    - amsmath
    - substitution
  myst_dmath_double_inline: true

html:
  favicon: ""
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  baseurl: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""
  path_to_book: book
  branch: main

latex:
  latex_documents:
    targetname: book.tex


sphinx:
  # the API page (api.md): autodoc renders the docstrings, autosummary their table, napoleon their
  # numpydoc sections; repro.api adds the sections it keeps for objects whose docstrings lack them
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.autosummary
    - sphinx.ext.napoleon
    - repro.api
  # book_fixes: de-duplicates a script that sphinx-thebe adds twice (see its docstring);
  # offline_mathjax: serves MathJax from _static, so formulas render with no network;
  # page_stamps: names the page to its kernel and re-reads the pages `repro book` invalidated
  local_extensions:
    book_fixes: _ext
    offline_mathjax: _ext
    page_stamps: _ext
  config:
    # offline_mathjax writes the MathJax 2 configuration; MyST would write a MathJax 3 one
    myst_update_mathjax: false
    # the pydata theme's colour mode when the reader has chosen none (else it logs an error)
    html_context:
      default_mode: auto
