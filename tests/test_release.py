"""The release artifacts: the sdist holds what is needed to check and rebuild the work, the wheel
holds the packages with their data, and the metadata agree with CITATION.cff and ``repro cite``.

Both are built here as ``python -m build`` builds them (the wheel from the sdist), with the
backend the project declares but without build isolation (the test extra installs the backend),
in a copy of the tree, so nothing is written into the checkout.  The test of an installed wheel
(a fresh venv, the commands run from another folder) is ``.ci/installed-package-test``, which
``.ci/run`` runs on every submission.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tarfile
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest
import yaml

import repro
from repro._checkout import MARKERS, PROJECT, require_checkout, source_checkout
from repro.commands.cite import PACKAGE

REPO = Path(__file__).resolve().parent.parent
#: folders of the tree that the sdist carries whole (beside the packages)
SDIST_FOLDERS = ("tests", "data", "book", "examples")
#: files the sdist must hold, whatever git says
SDIST_FILES = ("LICENSE", "CITATION.cff", "CHANGELOG.md", "README.md", "pyproject.toml", "MANIFEST.in", ".ci/run",
               ".ci/installed-package-test", "requirements/reference.lock", "tests/test_release.py",
               "data/section5_numbers_quick.csv",
               "data/section5_numbers_quick.csv.provenance.json", "book/_config.yml", "book/_toc.yml",
               "book/_ext/offline_mathjax.py", "examples/sweeps/brockett-k-eps.toml", "repro/plotting/matplotlibrc")
#: what builds, runs and tests leave in those folders: never in the sdist
JUNK = ("book/_build/html/index.html", "book/_generated/mode.json", "tests/__pycache__/test_x.cpython-311.pyc",
        "data/.x.csv.0a1b2c3d.repro-tmp")
#: folders of the tree not copied for the build (version control, environments, outputs)
_NOT_COPIED = {".git", ".venv", "build", "dist", "results", ".repro-cache", ".hypothesis", ".pytest_cache"}


def _ignore(folder: str, names: list[str]) -> set[str]:
    here = Path(folder).resolve()
    skip = {n for n in names if n == "__pycache__"}
    if here == REPO:
        skip |= {n for n in names if n in _NOT_COPIED or n.endswith(".egg-info")}
    if here == REPO / "book":
        skip |= {n for n in names if n in ("_build", "_generated")}
    return skip


@pytest.fixture(scope="module")
def dists(tmp_path_factory) -> dict[str, Path]:
    """The sdist and the wheel, built from a copy of the tree with :data:`JUNK` planted in it."""
    tmp = tmp_path_factory.mktemp("release")
    src = tmp / "src"
    shutil.copytree(REPO, src, ignore=_ignore)
    for name in JUNK:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text("left behind\n")
    proc = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(tmp / "dist"), str(src)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    (sdist,) = (tmp / "dist").glob("*.tar.gz")
    (wheel,) = (tmp / "dist").glob("*.whl")
    return {"sdist": sdist, "wheel": wheel}


def _tracked(*folders: str) -> set[str]:
    """Files of the checkout that git tracks under ``folders`` and that exist (none without git)."""
    if not (REPO / ".git").exists():
        return set()
    out = subprocess.run(["git", "ls-files", "-z", "--", *folders], cwd=REPO, capture_output=True, text=True)
    return {p for p in out.stdout.split("\0") if p and (REPO / p).is_file()} if out.returncode == 0 else set()


def _sdist_names(sdist: Path) -> set[str]:
    with tarfile.open(sdist) as tar:
        return {m.name.split("/", 1)[1] for m in tar.getmembers() if m.isfile() and "/" in m.name}


def _wheel_names(wheel: Path) -> set[str]:
    with zipfile.ZipFile(wheel) as zf:
        return set(zf.namelist())


def _wheel_metadata(wheel: Path):
    with zipfile.ZipFile(wheel) as zf:
        (name,) = [n for n in zf.namelist() if n.endswith(".dist-info/METADATA")]
        return Parser().parsestr(zf.read(name).decode())


def test_the_sdist_holds_the_tests_data_book_citation_and_license(dists):
    names = _sdist_names(dists["sdist"])
    missing = (set(SDIST_FILES) | _tracked(*SDIST_FOLDERS)) - names
    assert not missing, f"missing from the sdist: {sorted(missing)}"
    assert not set(JUNK) & names, f"build or run leftovers in the sdist: {sorted(set(JUNK) & names)}"
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


def test_the_wheel_holds_every_file_of_the_packages(dists):
    """Every file under repro/ and theorems/ (code and data, such as the matplotlibrc) is in
    the wheel, with the license; the repository's own folders are not."""
    names = _wheel_names(dists["wheel"])
    package_files = _tracked("repro", "theorems") | {"repro/plotting/matplotlibrc", "repro/_checkout.py"}
    missing = package_files - names
    assert not missing, f"missing from the wheel: {sorted(missing)}"
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert not [n for n in names if n.split("/", 1)[0] in SDIST_FOLDERS]


def test_the_metadata_agree_with_the_citation_and_repro_cite(dists):
    meta = _wheel_metadata(dists["wheel"])
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert meta["Name"] == PROJECT
    assert meta["Version"] == repro.__version__ == str(cff["version"])
    assert meta["License-Expression"] == cff["license"] == PACKAGE["license"] == "BSD-3-Clause"
    assert meta["Author"] == PACKAGE["author"] == cff["authors"][0]["name"]
    assert meta.get_all("License-File") == ["LICENSE"]
    assert (REPO / "LICENSE").read_text().startswith("BSD 3-Clause License\n")


def test_the_checkout_is_found_and_an_install_refused(tmp_path, monkeypatch):
    assert source_checkout() == REPO and require_checkout("x") == REPO
    assert all((REPO / m).exists() for m in MARKERS)
    # a package laid out as a wheel installs it: no checkout markers beside it
    site = tmp_path / "site-packages"
    shutil.copytree(REPO / "repro", site / "repro", ignore=shutil.ignore_patterns("__pycache__"))
    code = ("from repro._checkout import source_checkout, require_checkout\n"
            "from repro.errors import ReproInputError\n"
            "assert source_checkout() is None\n"
            "try:\n    require_checkout('repro book')\nexcept ReproInputError as e:\n    print(e)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr
    (line,) = proc.stdout.strip().splitlines()
    assert line.startswith("repro book needs a source checkout")
