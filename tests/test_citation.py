"""CITATION.cff is valid CFF 1.2.0 and agrees with the package; ``repro cite`` is valid BibTeX."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
import yaml

import repro
from repro.commands.cite import PACKAGE, PAPER, bibtex

REPO = Path(__file__).resolve().parent.parent

#: top-level keys of CFF 1.2.0 (schema.json of citation-file-format 1.2.0)
CFF_KEYS = {"abstract", "authors", "cff-version", "commit", "contact", "date-released", "doi", "identifiers",
            "keywords", "license", "license-url", "message", "preferred-citation", "references", "repository",
            "repository-artifact", "repository-code", "title", "type", "url", "version"}
CFF_REQUIRED = {"authors", "cff-version", "message", "title"}
#: keys of a CFF 1.2.0 reference used here, and the reference types of the schema that may appear
REF_KEYS = {"type", "authors", "title", "journal", "year", "notes", "identifiers", "volume", "issue", "start",
            "end", "doi", "url", "month", "publisher", "status"}
REF_TYPES = {"article", "software", "book", "conference-paper", "report", "thesis", "unpublished", "generic"}
PERSON_KEYS = {"family-names", "given-names", "name-particle", "name-suffix", "affiliation", "email", "orcid",
               "alias", "website", "address", "city", "country", "post-code", "region", "tel", "fax"}
ENTITY_KEYS = {"name", "address", "city", "country", "email", "orcid", "website", "alias", "tel", "fax",
               "date-start", "date-end", "location", "post-code", "region"}


@pytest.fixture(scope="module")
def cff() -> dict:
    return yaml.safe_load((REPO / "CITATION.cff").read_text())


def _check_authors(authors):
    assert isinstance(authors, list) and authors
    for a in authors:
        assert isinstance(a, dict)
        if "name" in a:
            assert set(a) <= ENTITY_KEYS and isinstance(a["name"], str) and a["name"].strip()
        else:
            assert set(a) <= PERSON_KEYS and a.get("family-names") and a.get("given-names")


def test_cff_is_valid_1_2_0(cff):
    assert cff["cff-version"] == "1.2.0"
    assert CFF_REQUIRED <= set(cff) <= CFF_KEYS, set(cff) ^ CFF_KEYS
    assert cff["type"] in ("software", "dataset")
    assert all(isinstance(cff[k], str) and cff[k].strip() for k in ("message", "title", "version", "license"))
    _check_authors(cff["authors"])
    assert isinstance(cff["keywords"], list) and all(isinstance(k, str) for k in cff["keywords"])
    for ref in cff["references"]:
        assert set(ref) <= REF_KEYS and ref["type"] in REF_TYPES and ref["title"].strip()
        _check_authors(ref["authors"])
        for ident in ref.get("identifiers", []):
            assert ident["type"] in ("doi", "url", "swh", "other") and ident["value"]


def test_version_is_kept_in_one_place(cff):
    assert cff["version"] == repro.__version__
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert "version" in project["project"]["dynamic"] and "version" not in project["project"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "repro._version.__version__"}
    assert metadata.version("repro-density-stabilization") == repro.__version__
    # an SPDX expression (the text form {text = ...} is deprecated), with its license file
    assert cff["license"] == project["project"]["license"] == PACKAGE["license"] == "BSD-3-Clause"
    assert project["project"]["license-files"] == ["LICENSE"] and (REPO / "LICENSE").is_file()
    assert [a["name"] for a in project["project"]["authors"]] == [a["name"] for a in cff["authors"]]


def test_cff_and_cite_say_the_same(cff):
    assert cff["title"] == PACKAGE["cff_title"]
    assert [a["name"] for a in cff["authors"]] == [PACKAGE["author"]]
    (paper,) = [r for r in cff["references"] if r["type"] == "article"]
    assert paper["title"] == PAPER["title"]
    assert [(a["family-names"], a["given-names"]) for a in paper["authors"]] == list(PAPER["authors"])
    assert paper["journal"] == PAPER["journal"] and paper["year"] == PAPER["year"]
    assert f"arXiv:{PAPER['arxiv']}" in [i["value"] for i in paper["identifiers"]]


# --- BibTeX -------------------------------------------------------------------------------------

def _braced(text: str, i: int) -> tuple[str, int]:
    """The content of the brace group opening at text[i], and the index after it."""
    assert text[i] == "{"
    depth = 0
    for j in range(i, len(text)):
        depth += {"{": 1, "}": -1}.get(text[j], 0)
        if depth == 0:
            return text[i + 1:j], j + 1
        assert depth > 0
    raise AssertionError(f"unbalanced braces from offset {i}")


def parse_bibtex(text: str) -> dict[str, tuple[str, dict[str, str]]]:
    """A strict parser for the subset ``repro cite`` prints: @type{key, field = {value}, ...}."""
    entries, i = {}, 0
    while True:
        m = re.compile(r"\s*").match(text, i)
        i = m.end()
        if i == len(text):
            return entries
        m = re.compile(r"@([a-z]+)\{([A-Za-z0-9_:\-]+),\n").match(text, i)
        assert m, f"no entry at offset {i}: {text[i:i + 40]!r}"
        kind, key = m.groups()
        assert key not in entries, f"duplicate key {key}"
        i, fields = m.end(), {}
        while True:
            f = re.compile(r"\s+([a-z]+)\s*=\s*").match(text, i)
            assert f, f"no field at offset {i} in {key}"
            name = f.group(1)
            assert name not in fields, f"duplicate field {name} in {key}"
            fields[name], i = _braced(text, f.end())
            end = re.compile(r",\n|\n\}\n").match(text, i)
            assert end, f"field {name} of {key} not followed by ',' or the closing brace"
            i = end.end()
            if end.group(0) != ",\n":
                break
        entries[key] = (kind, fields)


@pytest.fixture(scope="module")
def cite_output() -> str:
    r = subprocess.run([sys.executable, "-m", "repro.cli", "cite"], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    return r.stdout


def test_cite_prints_valid_bibtex(cite_output):
    assert cite_output == bibtex()
    entries = parse_bibtex(cite_output)
    assert set(entries) == {PACKAGE["key"], PAPER["key"]}
    kind, pkg = entries[PACKAGE["key"]]
    assert kind == "misc" and {"author", "title", "version"} <= set(pkg)
    assert pkg["version"] == repro.__version__
    kind, paper = entries[PAPER["key"]]
    assert kind == "article" and {"author", "title", "journal", "year"} <= set(paper)
    assert paper["author"] == "Elamvazhuthi, Karthik and Berman, Spring"
    assert paper["title"].strip("{}") == PAPER["title"] and paper["year"] == "2023"


def test_cite_parses_with_pybtex_when_installed(cite_output):
    # the strict parser above always runs; pybtex (in the test extra) is a second opinion
    parse_string = pytest.importorskip("pybtex.database").parse_string
    db = parse_string(cite_output, "bibtex")
    assert set(db.entries) == {PACKAGE["key"], PAPER["key"]}
    paper = db.entries[PAPER["key"]]
    assert [str(p) for p in paper.persons["author"]] == ["Elamvazhuthi, Karthik", "Berman, Spring"]
    assert paper.fields["journal"] == PAPER["journal"]


@pytest.mark.parametrize("broken", [
    "@misc{a,\n  title = {x}\n",  # unclosed entry
    "@misc{a,\n  title = {x}}\n}\n",  # unbalanced braces
    "@misc{a,\n  title = {x}\n}\n@misc{a,\n  title = {y}\n}\n",  # duplicate key
    "@misc{a,\n  title = x\n}\n",  # unbraced value
])
def test_the_bibtex_check_rejects_broken_entries(broken):
    with pytest.raises(AssertionError):
        parse_bibtex(broken)
