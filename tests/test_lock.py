"""The locked reference environment: requirements/reference.lock agrees with pyproject.toml's ranges.

Every requirement of the dependencies and of the locked extras is pinned in the lock at a version
inside its range, every pin carries its hashes, ``.ci/lock`` (the one command that makes the lock)
locks exactly those extras, CI runs the README's test command, which installs from the lock, and
provenance records the lock's hash.  Each checker has a negative case on synthetic text.
"""

from __future__ import annotations

import hashlib
import re
import shlex
import tomllib
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

from repro import provenance

REPO = Path(__file__).resolve().parent.parent
LOCK = REPO / provenance.LOCK
#: the extras the lock holds (CI installs all of them); `peers` (FiPy, py-pde) is optional and not locked
LOCKED_EXTRAS = {"test", "dist", "lint", "release", "book", "reference"}
NOT_LOCKED = {"peers"}

#: one pin of a requirements file with hashes: the ``name==version [; marker] \`` line and its options
_PIN = re.compile(r"^(?P<name>[A-Za-z0-9][A-Za-z0-9._-]*)==(?P<version>[^\s;\\]+)")


def pins(lock_text: str) -> tuple[dict[str, str], list[str]]:
    """The pins of a lock (canonical name to version) and the problems of its form.

    A problem is a requirement line that is not an exact ``name==version`` pin (a range, a URL, an
    editable, an option other than ``--hash``), or a pin without a ``--hash=sha256:`` option.
    """
    out: dict[str, str] = {}
    problems: list[str] = []
    blocks: list[list[str]] = []
    for line in lock_text.splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if line[0].isspace() and blocks:
            blocks[-1].append(stripped)  # a continuation: --hash=... of the pin above
        else:
            blocks.append([stripped])
    for block in blocks:
        head = block[0]
        m = _PIN.match(head)
        if m is None:
            problems.append(f"not a name==version pin: {head}")
            continue
        name, version = canonicalize_name(m["name"]), m["version"]
        options = [o.rstrip("\\").strip() for o in block[1:]]
        if not any(re.fullmatch(r"--hash=sha256:[0-9a-f]{64}", o) for o in options):
            problems.append(f"{name}=={version} has no --hash")
        others = [o for o in options if o and not o.startswith("--hash=")]
        if others:
            problems.append(f"{name}=={version}: unexpected options {others}")
        if name in out and out[name] != version:
            problems.append(f"{name} pinned twice ({out[name]} and {version})")
        out[name] = version
    return out, problems


def requirements(pyproject_text: str, extras: set[str]) -> list[Requirement]:
    """The dependencies of a pyproject.toml and the requirements of the named extras."""
    project = tomllib.loads(pyproject_text)["project"]
    reqs = list(project.get("dependencies", []))
    for extra in sorted(extras):
        reqs += project.get("optional-dependencies", {}).get(extra, [])
    return [Requirement(r) for r in reqs]


def out_of_range(pyproject_text: str, lock_text: str, extras: set[str]) -> list[str]:
    """Each requirement of pyproject.toml that the lock does not pin inside its range, as one line."""
    pinned, _ = pins(lock_text)
    bad = []
    for req in requirements(pyproject_text, extras):
        name = canonicalize_name(req.name)
        if name not in pinned:
            bad.append(f"{req}: not in the lock")
        elif not req.specifier.contains(Version(pinned[name]), prereleases=True):
            bad.append(f"{req}: the lock pins {pinned[name]}")
    return bad


def test_every_requirement_is_pinned_inside_its_range():
    text = (REPO / "pyproject.toml").read_text()
    extras = set(tomllib.loads(text)["project"]["optional-dependencies"])
    assert extras == LOCKED_EXTRAS | NOT_LOCKED, f"an extra is neither locked nor declared unlocked: {extras}"
    assert out_of_range(text, LOCK.read_text(), LOCKED_EXTRAS) == []


def test_every_pin_is_exact_and_hashed():
    pinned, problems = pins(LOCK.read_text())
    assert problems == []
    assert {"numpy", "numba", "scipy", "dask", "distributed", "scikit-fem", "pytest", "setuptools"} <= set(pinned)


def test_a_range_that_excludes_the_pin_is_detected():
    lock = ("numpy==2.4.6 \\\n    --hash=sha256:" + "a" * 64 + "\n"
            "dask==2026.11.0 \\\n    --hash=sha256:" + "b" * 64 + "\n    # via x\n")
    good = '[project]\nname = "x"\ndependencies = ["numpy>=2.0,<3"]\n[project.optional-dependencies]\n' \
           'dist = ["dask[distributed]>=2024.1"]\n'
    assert out_of_range(good, lock, set()) == []
    bad = good.replace("numpy>=2.0,<3", "numpy>=2.0,<2.4")
    assert out_of_range(bad, lock, set()) == ["numpy<2.4,>=2.0: the lock pins 2.4.6"]
    assert out_of_range(good, lock, {"dist"}) == []  # an extra's requirements, once the extra is locked
    assert out_of_range(good.replace(">=2024.1", ">=2024.1,<2026"), lock, {"dist"}) == [
        "dask[distributed]<2026,>=2024.1: the lock pins 2026.11.0"]
    missing = good.replace('["numpy>=2.0,<3"]', '["numpy>=2.0,<3", "sympy>=1.12"]')
    assert out_of_range(missing, lock, set()) == ["sympy>=1.12: not in the lock"]


def test_a_pin_without_hash_or_a_range_is_detected():
    lock = "numpy==2.4.6\nscipy>=1.11 \\\n    --hash=sha256:" + "c" * 64 + "\n-e .\n" \
           "sympy==1.14.0 \\\n    --hash=sha256:" + "d" * 64 + " \\\n    --index-url x\n"
    pinned, problems = pins(lock)
    assert pinned == {"numpy": "2.4.6", "sympy": "1.14.0"}
    assert problems == ["numpy==2.4.6 has no --hash", "not a name==version pin: scipy>=1.11 \\",
                        "not a name==version pin: -e .", "sympy==1.14.0: unexpected options ['--index-url x']"]


def test_the_lock_command_locks_the_extras_and_names_itself():
    script = (REPO / ".ci" / "lock").read_text()
    words = shlex.split(" ".join(line.rstrip("\\") for line in script.splitlines() if not line.startswith("#")))
    assert {words[i + 1] for i, w in enumerate(words) if w == "--extra"} == LOCKED_EXTRAS
    assert "--generate-hashes" in words and provenance.LOCK in words
    assert "#    .ci/lock" in LOCK.read_text().splitlines()[:3]  # the header names the command


def _block_after(text: str, heading: str) -> str:
    after = text.split(heading, 1)[1]
    return re.search(r"```bash\n(.*?)\n```", after, re.S).group(1).strip()


def test_ci_runs_the_readme_test_command_which_installs_the_lock():
    readme = (REPO / "README.md").read_text()
    command = _block_after(readme, "Run the tests:")
    assert f"--require-hashes -r {provenance.LOCK}" in command and "--no-deps" in command
    assert command in (REPO / ".ci" / "run").read_text().splitlines()


def test_provenance_records_the_lock_and_whether_the_environment_is_locked(tmp_path):
    rec = provenance.collect()["lock"]
    assert rec["file"] == provenance.LOCK and rec["sha256"] == hashlib.sha256(LOCK.read_bytes()).hexdigest()
    assert rec["matches"] is (rec["differs"] == [])
    assert provenance.lock_record(tmp_path) is None  # no lock file there
    (tmp_path / provenance.LOCK).parent.mkdir()
    pytest_version = metadata.version("pytest")
    (tmp_path / provenance.LOCK).write_text(
        f"pytest=={pytest_version} \\\n    --hash=sha256:{'e' * 64}\n"
        f"no-such-package==1.0 ; sys_platform == 'no-such-platform' \\\n    --hash=sha256:{'f' * 64}\n")
    assert provenance.lock_record(tmp_path)["matches"] is True  # the other pin is for another platform
    (tmp_path / provenance.LOCK).write_text(f"pytest==0.0.1 \\\n    --hash=sha256:{'e' * 64}\n"
                                            f"no-such-package==1.0 \\\n    --hash=sha256:{'f' * 64}\n")
    other = provenance.lock_record(tmp_path)
    assert other["matches"] is False
    assert other["differs"] == ["no-such-package missing (locked 1.0)", f"pytest {pytest_version} (locked 0.0.1)"]
