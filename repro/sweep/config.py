"""Sweep configuration files (TOML; YAML too when PyYAML is installed).

A CONFIG names a task and a grid of parameters and seeds::

    [sweep]
    name = "linear-gap-laws"     # names the results table (default: the file name)
    task = "linear-gap"          # a registered task (repro sweep --tasks lists them)
    replicates = 1               # seeds per grid point (replicate index 0..n-1), default 1
    seed = 0                     # root seed mixed into every task key, default 0
    module = "my_tasks"          # optional: a registered module of your own that registers tasks

    [fixed]                      # parameters held fixed (optional)
    space = "euclidean"

    [grid]                       # the grid: every combination of these lists
    law = ["diffusion", "ito", "drift"]
    delta = [0.01, 0.1]

The tasks are the Cartesian product of the grid lists (in the order written, the last one
varying fastest) times the replicates.  Parameters not given take the task's defaults.
Malformed files, unknown tasks or parameters, values of the wrong kind, empty grids, a module that
is not a registered task module (``repro.sweep.tasks.allowed_modules``: the project's, or those
listed in REPRO_TASK_MODULES by whoever runs the sweep) and grid points whose estimated memory or
steps exceed the budgets (the task's ``budget``, checked for every grid point as the file is read)
are one-line :class:`ReproInputError`s.  A sweep of more than :data:`MAX_TASKS` tasks is refused
(from its size, before any task is listed) unless asked for (``repro sweep --yes``).
"""

from __future__ import annotations

import itertools
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ReproInputError, require_count
from .keys import TaskSpec
from .tasks import Task, get_task, require_registered_module

SWEEP_KEYS = ("name", "task", "replicates", "seed", "module", "description")
TOP_KEYS = ("sweep", "fixed", "grid")
#: largest sweep run without ``--yes``: its task list and table alone take a few hundred MB
MAX_TASKS = 100_000


@dataclass(frozen=True)
class SweepConfig:
    """A parsed and validated sweep: the task, fixed values, grid axes, replicates and root seed."""

    name: str
    task: str
    fixed: tuple[tuple[str, Any], ...]
    grid: tuple[tuple[str, tuple[Any, ...]], ...]
    replicates: int = 1
    seed: int = 0
    module: str | None = None
    description: str = ""
    source: str = ""

    @property
    def size(self) -> int:
        n = self.replicates
        for _, values in self.grid:
            n *= len(values)
        return n

    def require_size(self, allow_large: bool = False, limit: int = MAX_TASKS) -> int:
        """The number of tasks; above ``limit`` an error unless ``allow_large`` (computed, not expanded)."""
        n = self.size
        if n > limit and not allow_large:
            shape = " x ".join(str(len(v)) for _, v in self.grid)
            raise ReproInputError(f"{self.source or self.name}: the sweep has {n} tasks ({shape} grid x {self.replicates} "
                                  f"replicate(s)), above the limit of {limit}; shrink the grid or replicates, "
                                  "or pass --yes to run it anyway")
        return n

    def get_task(self) -> Task:
        return get_task(self.task, (self.module,) if self.module else ())

    def expand(self) -> list[TaskSpec]:
        """Every task of the sweep, in grid order (last axis fastest, then the replicates)."""
        t = self.get_task()
        names = [n for n, _ in self.grid]
        specs = []
        for combo in itertools.product(*(values for _, values in self.grid)):
            params = t.resolve({**dict(self.fixed), **dict(zip(names, combo))})
            items = tuple((n, params[n]) for n in t.params)
            for r in range(self.replicates):
                specs.append(TaskSpec(t.name, t.module, t.version, items, r, self.seed))
        return specs

    def to_json(self) -> dict[str, Any]:
        """The configuration as plain data (for provenance)."""
        return {"name": self.name, "task": self.task, "module": self.module, "replicates": self.replicates,
                "seed": self.seed, "fixed": dict(self.fixed), "grid": {n: list(v) for n, v in self.grid},
                "description": self.description, "source": self.source}


def _read(path: Path) -> dict[str, Any]:
    if path.is_dir():
        raise ReproInputError(f"sweep config {str(path)!r} is a folder; give a CONFIG file in it (.toml, or .yaml "
                              "with PyYAML), e.g. examples/sweeps/linear-gap-laws.toml")
    if not path.is_file():
        raise ReproInputError(f"sweep config {str(path)!r} does not exist; give a CONFIG file (.toml), "
                              "e.g. examples/sweeps/linear-gap-laws.toml")
    suffix = path.suffix.lower()
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ReproInputError(f"cannot read sweep config {path}: {exc}") from None
    if suffix == ".toml":
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ReproInputError(f"{path}: malformed TOML: {exc}") from None
    if suffix in (".yaml", ".yml"):
        try:
            import yaml
        except ImportError:
            raise ReproInputError(f"{path}: YAML configs need PyYAML (pip install pyyaml); or write it as TOML") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ReproInputError(f"{path}: malformed YAML: {exc}") from None
        if not isinstance(data, dict):
            raise ReproInputError(f"{path}: a sweep config must be a mapping with sections sweep, fixed, grid")
        return data
    raise ReproInputError(f"sweep config {path} must end in .toml (or .yaml/.yml); got {suffix or 'no suffix'!r}")


def _table(data: dict, key: str, path: Path, required: bool = False) -> dict[str, Any]:
    value = data.get(key, None)
    if value is None:
        if required:
            raise ReproInputError(f"{path}: missing section [{key}]")
        return {}
    if not isinstance(value, dict):
        raise ReproInputError(f"{path}: [{key}] must be a table of name = value; got {type(value).__name__}")
    return value


def _scalar(where: str, value: Any) -> Any:
    if isinstance(value, (bool, int, float, str)):
        return value
    raise ReproInputError(f"{where} must be a number, string or boolean; got {type(value).__name__} {value!r}")


def parse(data: dict[str, Any], source: str = "CONFIG", default_name: str = "sweep") -> SweepConfig:
    """Validate a config mapping (as read from TOML or YAML) into a :class:`SweepConfig`."""
    path = Path(source)
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise ReproInputError(f"{path}: unknown section(s) {', '.join(unknown)}; expected: {', '.join(TOP_KEYS)}")
    sweep = _table(data, "sweep", path, required=True)
    bad = sorted(set(sweep) - set(SWEEP_KEYS))
    if bad:
        raise ReproInputError(f"{path}: unknown key(s) {', '.join(bad)} in [sweep]; expected: {', '.join(SWEEP_KEYS)}")
    if "task" not in sweep:
        raise ReproInputError(f"{path}: [sweep] must name a task (task = \"...\"); repro sweep --tasks lists them")
    name = sweep.get("name", default_name)
    for key in ("task", "name", "module", "description"):
        if key in sweep and not isinstance(sweep[key], str):
            raise ReproInputError(f"{path}: [sweep] {key} must be a string; got {sweep[key]!r}")
    if not name or any(c in name for c in "/\\") or name.startswith("."):
        raise ReproInputError(f"{path}: sweep name {name!r} must be a plain file name (no '/', not hidden)")
    replicates = require_count(f"{path}: [sweep] replicates", sweep.get("replicates", 1), 1)
    seed = require_count(f"{path}: [sweep] seed", sweep.get("seed", 0), 0)
    module = sweep.get("module")
    if module is not None:
        require_registered_module(module)
    t = get_task(sweep["task"], (module,) if module else ())

    fixed = {k: _scalar(f"{path}: [fixed] {k}", v) for k, v in _table(data, "fixed", path).items()}
    grid_raw = _table(data, "grid", path)
    if not grid_raw:
        raise ReproInputError(f"{path}: the grid is empty; give [grid] at least one parameter with a list of values")
    grid = []
    for k, v in grid_raw.items():
        if not isinstance(v, list):
            raise ReproInputError(f"{path}: [grid] {k} must be a list of values; got {v!r} (put single values in [fixed])")
        if not v:
            raise ReproInputError(f"{path}: the grid is empty: [grid] {k} has no values")
        vals = [_scalar(f"{path}: [grid] {k} entry", x) for x in v]
        grid.append((k, vals))
    both = sorted(set(fixed) & {k for k, _ in grid})
    if both:
        raise ReproInputError(f"{path}: parameter(s) {', '.join(both)} given both in [fixed] and in [grid]")
    where = f"{path}: "
    t.resolve({**fixed, **{k: v[0] for k, v in grid}}, where)  # unknown / missing parameters
    try:
        fixed_c = tuple((k, t.params[k].coerce(k, v)) for k, v in fixed.items())
    except ReproInputError as exc:
        raise ReproInputError(f"{where}[fixed] {exc}") from None
    grid_c = []
    for k, vals in grid:
        try:
            coerced = tuple(t.params[k].coerce(k, x) for x in vals)
        except ReproInputError as exc:
            raise ReproInputError(f"{where}[grid] {exc}") from None
        if len(set(coerced)) != len(coerced):
            raise ReproInputError(f"{where}[grid] {k} repeats a value: {list(vals)}")
        grid_c.append((k, coerced))
    _check_budget(t, dict(fixed_c), grid_c, where)
    return SweepConfig(name, t.name, fixed_c, tuple(grid_c), replicates, seed, module,
                       str(sweep.get("description", "")), str(source))


def _check_budget(t: Task, fixed: dict[str, Any], grid: list[tuple[str, tuple[Any, ...]]], where: str) -> None:
    """Run the task's ``budget`` on every grid point (up to MAX_TASKS of them: a larger grid is refused by
    its size, or run with --yes, when each task still checks itself)."""
    if t.budget is None:
        return
    names = [k for k, _ in grid]
    for combo in itertools.islice(itertools.product(*(values for _, values in grid)), MAX_TASKS):
        point = dict(zip(names, combo))
        try:
            t.budget(t.resolve({**fixed, **point}))
        except ReproInputError as exc:
            at = ", ".join(f"{k} = {v!r}" for k, v in point.items())
            raise ReproInputError(f"{where}[grid] {at}: {exc}") from None


def load(path: str | Path) -> SweepConfig:
    """Read and validate the sweep config at ``path``."""
    path = Path(path)
    return parse(_read(path), str(path), default_name=path.stem)
