"""Print BibTeX entries for this package and for the paper it reproduces.

The metadata here and CITATION.cff at the repository root say the same (a test checks it);
the package version comes from repro/_version.py, its one place.
"""

from __future__ import annotations

import argparse

from .. import __version__

PACKAGE = {
    "key": "repro_density_stabilization",
    "title": "repro-density-stabilization: a reproducibility package for ``Density Stabilization Strategies "
             "for Nonholonomic Agents on Compact Manifolds''",
    "cff_title": "repro-density-stabilization: a reproducibility package for \"Density Stabilization "
                 "Strategies for Nonholonomic Agents on Compact Manifolds\"",
    "author": "The repro-density-stabilization developers",
    "license": "BSD-3-Clause",
}

#: what is certain about the paper: authors, title, year and the arXiv preprint (the journal
#: version's venue details are not recorded here)
PAPER = {
    "key": "elamvazhuthi2023density",
    "authors": (("Elamvazhuthi", "Karthik"), ("Berman", "Spring")),
    "title": "Density Stabilization Strategies for Nonholonomic Agents on Compact Manifolds",
    "journal": "arXiv preprint arXiv:2308.15755",
    "year": 2023,
    "note": "arXiv:2308.15755",
    "arxiv": "2308.15755",
}


def _field(name: str, value: str) -> str:
    return f"  {name:<13s} = {{{value}}}"


def bibtex() -> str:
    """The two BibTeX entries: the package (@software is not classic BibTeX, so @misc) and the paper."""
    pkg = ",\n".join([
        f"@misc{{{PACKAGE['key']}",
        _field("author", "{" + PACKAGE["author"] + "}"),
        _field("title", "{" + PACKAGE["title"] + "}"),
        _field("version", __version__),
        _field("note", f"Version {__version__}; license {PACKAGE['license']}"),
    ]) + "\n}\n"
    paper = ",\n".join([
        f"@article{{{PAPER['key']}",
        _field("author", " and ".join(f"{family}, {given}" for family, given in PAPER["authors"])),
        _field("title", "{" + PAPER["title"] + "}"),
        _field("journal", PAPER["journal"]),
        _field("year", str(PAPER["year"])),
        _field("note", f"{PAPER['note']}; preprint arXiv:{PAPER['arxiv']}"),
        _field("eprint", PAPER["arxiv"]),
        _field("archiveprefix", "arXiv"),
    ]) + "\n}\n"
    return pkg + "\n" + paper


def add_arguments(p: argparse.ArgumentParser) -> None:
    pass


def main(args: argparse.Namespace) -> int:
    print(bibtex(), end="")
    return 0
