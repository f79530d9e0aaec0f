"""The registry of sweepable tasks.

A *task* is one computation of the paper that a sweep repeats over a grid of parameters and
seeds.  Register it with :func:`task` on a function

    fn(params: dict, seed: numpy.random.SeedSequence) -> dict[str, float]

``params`` holds every declared parameter (config values, else the declared defaults), already
validated and coerced to its kind; ``seed`` is the task's own stream, derived from the hash of
its canonical configuration (``repro.sweep.keys``), so draw every random number from
``numpy.random.default_rng(seed)`` and nothing else.  The function returns named real numbers;
every task of a sweep returns the same names (declare them with ``outputs=`` to have that
checked).  It must be a module-level function: workers import it by module and name, nothing
else is pickled.

Example (a module of the project, or a user's own module named by ``module = "..."`` in the
sweep config)::

    from repro.sweep.tasks import Param, task

    @task("my-example", params={"k": Param(float, 500.0, "gain k", positive=True),
                                "agents": Param(int, 1000, "number of agents", minimum=1)},
          outputs=("l1",), version="1")
    def my_example(params, seed):
        rng = np.random.default_rng(seed)
        ...
        return {"l1": value}

Raise :class:`repro.errors.ReproInputError` for a parameter combination that is invalid;
the sweep reports it in one line.  Bump ``version`` when the function's results change: the
version is part of the task key, so cached results of the old code are not reused.

Modules that register tasks are listed in :data:`TASK_MODULES` (the project's own) and are
imported by :func:`load_all`.  A sweep config may name only a module of that registry, or one the
user running the sweep lists in the environment variable ``REPRO_TASK_MODULES`` (comma-separated):
a config file is data, and naming a module in it must not run arbitrary code (``module = "this"``
would import any module on the path).

``budget=`` (optional) is a function ``budget(params)`` that estimates the task's memory and
steps from its parameters alone and raises :class:`repro.errors.ReproInputError` (one line naming
the parameter and the estimate) for a combination that cannot fit or finish; the sweep calls it
for every grid point when the config is read, before any task runs.
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from ..errors import ReproInputError, require_choice, require_count, require_positive_scalar
from ..registry import Registry

#: modules of the project that register tasks; add yours here (imported by ``load_all``)
TASK_MODULES: list[str] = ["repro.sweep.linear", "repro.sweep.examples"]
#: environment variable listing further task modules (comma-separated) a sweep config may name
TASK_MODULES_VARIABLE = "REPRO_TASK_MODULES"

KINDS = (bool, int, float, str)


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: marks a parameter without default: every sweep must set it
REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Param:
    """A task parameter: its kind (bool, int, float or str), default, help and constraints.

    ``choices`` restricts a string; ``positive`` requires a float > 0; an int is >= ``minimum``
    (0 when not given).  Every float must be finite.
    """

    kind: type
    default: Any = REQUIRED
    help: str = ""
    choices: tuple[str, ...] | None = None
    positive: bool = False
    minimum: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise TypeError(f"parameter kind must be one of bool, int, float, str; got {self.kind!r}")
        if self.default is not REQUIRED:
            object.__setattr__(self, "default", self.coerce("default", self.default))

    def coerce(self, name: str, value: Any) -> Any:
        """``value`` as this parameter's kind, validated; ReproInputError if it is not one."""
        kind = self.kind.__name__
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ReproInputError(f"parameter {name} must be true or false; got {value!r}")
            return value
        if self.kind is str:
            if not isinstance(value, str):
                raise ReproInputError(f"parameter {name} must be a string; got {value!r}")
            if self.choices is not None:
                require_choice(f"value of parameter {name}", value, self.choices)
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ReproInputError(f"parameter {name} must be a number ({kind}); got {value!r}")
        if self.kind is int:
            if isinstance(value, float):
                raise ReproInputError(f"parameter {name} must be an integer; got {value!r}")
            return require_count(f"parameter {name}", value, self.minimum if self.minimum is not None else 0)
        value = float(value)
        if self.positive:
            return require_positive_scalar(f"parameter {name}", value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ReproInputError(f"parameter {name} must be finite; got {value!r}")
        return value


@dataclass(frozen=True)
class Task:
    """A registered task: ``fn(params, seed) -> dict[str, float]`` with its declared parameters."""

    name: str
    fn: Callable[[dict[str, Any], Any], Mapping[str, float]]
    params: Mapping[str, Param]
    outputs: tuple[str, ...] | None = None
    version: str = "1"
    description: str = ""
    module: str = field(default="")
    #: the task also returns arrays: ``{"outputs": {...}, "artifact": NPZ bytes}`` (kept in the cache)
    artifact: bool = False
    #: the kernel groups of ``repro.precompile`` it calls (workers compile them before the tasks start)
    kernels: tuple[str, ...] = ()
    #: ``budget(params)`` refuses (ReproInputError) parameters whose memory or steps exceed the budgets
    budget: Callable[[dict[str, Any]], None] | None = None

    def resolve(self, given: Mapping[str, Any], where: str = "") -> dict[str, Any]:
        """Every declared parameter: ``given`` values validated, the rest from the defaults."""
        unknown = sorted(set(given) - set(self.params))
        if unknown:
            raise ReproInputError(f"{where}unknown parameter(s) {', '.join(unknown)} for task {self.name!r}; "
                                  f"its parameters are: {', '.join(self.params)}")
        out = {}
        for name, p in self.params.items():
            if name in given:
                out[name] = p.coerce(name, given[name])
            elif p.default is REQUIRED:
                raise ReproInputError(f"{where}task {self.name!r} needs parameter {name} ({p.help or p.kind.__name__})")
            else:
                out[name] = p.default
        return out


TASKS: Registry[Task] = Registry("task")


def task(name: str, *, params: Mapping[str, Param | Any], outputs: tuple[str, ...] | None = None,
         version: str = "1", description: str | None = None, artifact: bool = False, kernels: tuple[str, ...] = (),
         budget: Callable[[dict[str, Any]], None] | None = None):
    """Register ``fn(params, seed) -> dict[str, float]`` as the sweepable task ``name``.

    ``params`` maps each parameter to a :class:`Param`, or to a plain default value (its kind
    is then the value's type).  ``outputs`` (optional) are the names every call returns.
    ``artifact=True``: the function returns ``{"outputs": dict[str, float], "artifact": bytes}``
    and the cache keeps the bytes beside the record (``tasks/<key>.npz``).  ``kernels`` names the
    kernel groups of ``repro.precompile`` the task calls.  ``budget(params)`` (optional) refuses a parameter
    set whose estimated memory or steps exceed the budgets (module docstring).
    """

    def deco(fn: Callable[[dict[str, Any], Any], Mapping[str, float]]):
        if "." in fn.__qualname__:
            raise ValueError(f"task {name!r}: {fn.__qualname__} must be a module-level function")
        declared = {k: (v if isinstance(v, Param) else Param(type(v), v)) for k, v in params.items()}
        clash = sorted(set(outputs or ()) & (set(declared) | {"key", "replicate"}))
        if clash:
            raise ValueError(f"task {name!r}: outputs {clash} clash with the table's parameter columns")
        doc = description if description is not None else (fn.__doc__ or "").strip().split("\n\n")[0]
        TASKS.add(name, Task(name, fn, declared, tuple(outputs) if outputs is not None else None, str(version),
                             " ".join(doc.split()), fn.__module__, artifact, tuple(kernels), budget),
                  same=lambda old, new: old.fn is new.fn)
        return fn

    return deco


def allowed_modules() -> list[str]:
    """The task modules a sweep may import: :data:`TASK_MODULES` and those listed in REPRO_TASK_MODULES."""
    extra = [m.strip() for m in os.environ.get(TASK_MODULES_VARIABLE, "").split(",") if m.strip()]
    return list(dict.fromkeys([*TASK_MODULES, *extra]))


def require_registered_module(module: str) -> str:
    """``module`` if a sweep config may name it (:func:`allowed_modules`), else one line saying how to allow it."""
    if not isinstance(module, str) or module not in allowed_modules():
        raise ReproInputError(f"task module {module!r} is not a registered task module (registered: "
                              f"{', '.join(allowed_modules())}); a config may name only those: add yours to "
                              f"repro.sweep.tasks.TASK_MODULES, or list it in the environment variable "
                              f"{TASK_MODULES_VARIABLE} of the process that runs the sweep")
    return module


def import_module(module: str) -> None:
    """Import a module that registers tasks; one-line error if it cannot be imported."""
    try:
        importlib.import_module(module)
    except ImportError as exc:
        raise ReproInputError(f"cannot import task module {module!r}: {exc}") from None


def load_all(extra: tuple[str, ...] | list[str] = ()) -> dict[str, Task]:
    """Import the project's task modules (and ``extra`` ones); return the registry."""
    for module in [*TASK_MODULES, *extra]:
        import_module(module)
    return TASKS


def get_task(name: str, extra: tuple[str, ...] | list[str] = ()) -> Task:
    """The task called ``name`` (after importing the task modules)."""
    load_all(extra)
    return TASKS.lookup(name)
