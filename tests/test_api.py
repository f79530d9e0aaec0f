"""The public API (``repro.api``, re-exported by ``repro``): every name resolves to the object of its
module, is documented (numpydoc sections, or a class docstring), is on the book's API page, and
``import repro`` stays cheap (no numba, scipy or numpy)."""

from __future__ import annotations

import importlib
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

import repro
from repro import api

API_PAGE = Path(__file__).resolve().parents[1] / "book" / "api.md"


def test_every_public_name_resolves_to_the_object_of_its_module():
    assert set(api.__all__) == set(api.SOURCES) and len(api.__all__) == len(set(api.__all__))
    assert set(api.__all__) <= set(repro.__all__) and set(api.__all__) <= set(dir(repro))
    for name, module in api.SOURCES.items():
        obj = getattr(repro, name)
        assert obj is getattr(importlib.import_module(module), name) is getattr(api, name), name


def test_every_public_name_is_documented():
    """A callable's text (its docstring, then its sections in ``repro.api.DOCS``) has a Parameters or
    Returns section; a class has at least a docstring."""
    undocumented = []
    for name in api.__all__:
        obj = getattr(repro, name)
        text = api.docstring(name)
        if isinstance(obj, type):
            ok = bool(inspect.getdoc(obj))
        else:
            ok = re.search(r"^(Parameters|Returns)\n-{3,}$", text, re.MULTILINE) is not None
        if not ok:
            undocumented.append(name)
    assert undocumented == []
    assert set(api.DOCS) <= set(api.SOURCES)


def test_the_sphinx_hook_appends_the_kept_sections_only_where_they_are_missing():
    lines = ["T(t) y = exp(-t A_a^b) y."]
    api._add_sections(None, "function", "repro.exp_step", repro.exp_step, {}, lines)
    assert "Parameters" in lines and "Returns" in lines
    own = ["Own text.", "", "Parameters", "----------", "x : int", "    An input."]
    kept = list(own)
    api._add_sections(None, "function", "repro.exp_step", repro.exp_step, {}, kept)
    assert kept == own  # an object that documents itself keeps its own sections
    other = ["Not in DOCS."]
    api._add_sections(None, "function", "repro.get_space", repro.get_space, {}, other)
    assert other == ["Not in DOCS."]


def test_unknown_names_fail_as_attributes():
    with pytest.raises(AttributeError, match="no_such_name"):
        getattr(repro, "no_such_name")
    with pytest.raises(AttributeError, match="no_such_name"):
        getattr(api, "no_such_name")


def test_import_repro_imports_neither_numba_nor_scipy():
    code = ("import sys, repro; heavy = sorted({m.split('.')[0] for m in sys.modules} & {'numba', 'scipy', 'numpy'}); "
            "print(','.join(heavy) or 'none')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "none", out.stdout


@pytest.mark.skipif(not API_PAGE.is_file(), reason="the book's sources are not installed")
def test_the_api_page_documents_every_public_name():
    text = API_PAGE.read_text()
    documented = re.findall(r"^\.\. auto(?:function|class|exception):: (\w+)$", text, re.MULTILINE)
    assert sorted(documented) == sorted(api.__all__)
    summary = text.split(".. autosummary::", 1)[1].split("```", 1)[0]
    assert re.findall(r"^   (\w+)$", summary, re.MULTILINE) == list(api.__all__)
