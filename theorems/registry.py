"""The check registry, keyed by the paper's LaTeX labels.

A check is one measurable claim of one statement: a function ``run(case, control)`` that
returns an :class:`Outcome` (what was measured and the bound it must meet).  The same function
with ``control=True`` runs the *negative control*, which breaks one hypothesis or the
discretization; the control is *caught* when its outcome violates the same criterion.  So the
check and its control go through the same measurement code.

**The statistical family.**  A check registered with ``statistical=True`` decides by a random
test (fixed seeds).  The registry owns the false-failure budget of all of them: the family-wise
rate ``FAMILY_ALPHA`` is split equally (Bonferroni) over the (statistical check, space) pairs
actually registered, slow ones included, so each test rejects at level

    alpha() = FAMILY_ALPHA / len(statistical_pairs()).

Each statistical check puts its test's ``p_value`` and ``effect_size`` in its outcome's details;
the record reports them with those of its negative control under ``details["power"]``.
"""

from __future__ import annotations

import inspect
import math
import time
import traceback
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Literal

import numpy as np

from repro.registry import Registry

Sense = Literal["<=", ">=", "in"]


@dataclass(frozen=True)
class Outcome:
    """A measured figure, the bound it must meet, and details worth reporting."""

    measured: float
    bound: float | tuple[float, float]
    details: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Check:
    label: str
    part: str
    title: str
    statement: str
    hypotheses: tuple[str, ...]
    spaces: tuple[str, ...] | str
    quantity: str
    sense: Sense
    control_name: str
    run: Callable[..., Outcome]
    source: str
    slow: bool = False
    #: structural assumptions of the statement ("asmp1", "asmp2", "chow"); each space records
    #: whether they hold (Space.hypotheses), and the record says so
    assumptions: tuple[str, ...] = ()
    #: decided by a random test at level alpha() (module docstring)
    statistical: bool = False

    def space_names(self) -> tuple[str, ...]:
        """The spaces this check runs on; ``"*"`` means every registered case."""
        from .cases import CASES

        return tuple(CASES) if self.spaces == "*" else tuple(self.spaces)

    @property
    def key(self) -> str:
        return f"{self.label}/{self.part}"


REGISTRY: Registry[Check] = Registry("check")


def satisfied(sense: Sense, measured: float, bound) -> bool:
    if measured is None or (isinstance(measured, float) and math.isnan(measured)):
        return False
    if sense == "<=":
        return measured <= bound
    if sense == ">=":
        return measured >= bound
    lo, hi = bound
    return lo <= measured <= hi


def margin(sense: Sense, measured: float, bound) -> float:
    """Positive when the criterion holds: distance to the bound (to the nearer end of a band)."""
    if sense == "<=":
        return float(bound - measured)
    if sense == ">=":
        return float(measured - bound)
    lo, hi = bound
    return float(min(measured - lo, hi - measured))


ALL = "*"

#: family-wise false-failure rate of all statistical checks together (default and slow)
FAMILY_ALPHA = 1e-3


def register(label: str, part: str, *, title: str, statement: str, hypotheses: tuple[str, ...],
             quantity: str, sense: Sense, control: str, spaces: tuple[str, ...] | str = ALL, slow: bool = False,
             assumptions: tuple[str, ...] = (), statistical: bool = False):
    """Decorator: register ``fn(case, control: bool) -> Outcome`` under ``label/part``.

    ``hypotheses`` are the statement's hypotheses in words; ``assumptions`` name the paper's
    structural assumptions ("asmp1", "asmp2", "chow") whose status on each space is recorded;
    ``statistical=True`` puts the check in the statistical family (each space spends alpha()).
    """

    def deco(fn: Callable[..., Outcome]) -> Callable[..., Outcome]:
        src = inspect.getsourcefile(fn) or "?"
        line = inspect.getsourcelines(fn)[1]
        REGISTRY.add(f"{label}/{part}", Check(label, part, title, " ".join(statement.split()), hypotheses, spaces,
                                              quantity, sense, control, fn, f"{src}:{line}", slow, tuple(assumptions),
                                              bool(statistical)))
        return fn

    return deco


def statistical_pairs() -> list[tuple[str, str]]:
    """The (check key, space) pairs of the statistical family: every registered statistical check on
    every space it names, slow ones included."""
    return [(c.key, sp) for c in load_all().values() if c.statistical for sp in c.space_names()]


def alpha() -> float:
    """The level of each statistical test: FAMILY_ALPHA / len(statistical_pairs()) (Bonferroni)."""
    return FAMILY_ALPHA / len(statistical_pairs())


def power(outcome, control) -> dict[str, Any]:
    """The p-value and effect size of a statistical check's test and of its negative control."""
    get = lambda o, k: None if o is None else o.details.get(k)  # noqa: E731
    return {"alpha": alpha(), "p_value": get(outcome, "p_value"), "effect_size": get(outcome, "effect_size"),
            "control_p_value": get(control, "p_value"), "control_effect_size": get(control, "effect_size")}


def _clean(x):
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return [_clean(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return x


@dataclass
class Record:
    """One row of the check report (the fields the book and other tools read)."""

    label: str
    part: str
    title: str
    statement: str
    space: str
    passed: bool
    measured: float | None
    bound: Any
    sense: str
    margin: float | None
    quantity: str
    negative_control: dict[str, Any]
    seconds: float
    in_hypothesis: bool | None
    assumptions: dict[str, str]
    hypotheses: list[str]
    details: dict[str, Any]
    source: str
    error: str | None = None

    def to_json(self) -> dict[str, Any]:
        return _clean(asdict(self))


def assumption_status(space, name: str) -> str:
    """'holds' if some numbered condition of assumption ``name`` holds on the space, 'violated'
    if all of them are violated, else 'not checkable'."""
    rows = [h for h in space.hypotheses() if h.name == name or h.name.startswith(name + "(")]
    if not rows:
        return "not checkable"
    if any(h.status == "holds" for h in rows):
        return "holds"
    if all(h.status == "violated" for h in rows):
        return "violated"
    return "not checkable"


def _run_one(check: Check, case, control: bool) -> tuple[Outcome | None, str | None]:
    try:
        with np.errstate(all="raise"):
            return check.run(case, control=control), None
    except Exception as exc:  # a crash is a failed check, reported, never hidden
        tb = traceback.format_exc(limit=3)
        return None, f"{type(exc).__name__}: {exc} | {tb.splitlines()[-2].strip() if len(tb.splitlines()) > 1 else ''}"


def run_check(check: Check, space: str) -> Record:
    """Run a check and its negative control on ``space``."""
    from .cases import get_case

    t0 = time.perf_counter()
    case = get_case(space)
    out, err = _run_one(check, case, control=False)
    ctl, cerr = _run_one(check, case, control=True)
    passed = out is not None and satisfied(check.sense, out.measured, out.bound)
    caught = ctl is not None and not satisfied(check.sense, ctl.measured, ctl.bound)
    details = dict(out.details) if out else {}
    if check.statistical:
        details["power"] = power(out, ctl)
    status = {name: assumption_status(case.space, name) for name in check.assumptions}
    in_hyp = (True if all(v == "holds" for v in status.values())
              else False if any(v == "violated" for v in status.values()) else None)
    return Record(
        label=check.label, part=check.part, title=check.title, statement=check.statement, space=space,
        passed=bool(passed), measured=None if out is None else float(out.measured),
        bound=None if out is None else out.bound, sense=check.sense,
        margin=None if out is None else margin(check.sense, out.measured, out.bound), quantity=check.quantity,
        negative_control={"name": check.control_name, "caught": bool(caught),
                          "measured": None if ctl is None else float(ctl.measured),
                          "bound": None if ctl is None else ctl.bound,
                          "details": {} if ctl is None else dict(ctl.details), "error": cerr},
        seconds=time.perf_counter() - t0, in_hypothesis=in_hyp, assumptions=status,
        hypotheses=list(check.hypotheses), details=details, source=check.source, error=err,
    )


def load_all() -> dict[str, Check]:
    """Import every theorem module so that its checks register."""
    return REGISTRY.load("theorems", skip={"registry", "cases", "strategies", "profiles", "runner", "__main__"})


def select(labels: list[str] | None = None, spaces: list[str] | None = None, include_slow: bool = False) -> list[tuple[Check, str]]:
    """(check, space) pairs for the given labels (a label or label/part) and spaces."""
    from repro.errors import ReproInputError

    checks = load_all()
    if labels:
        known = {c.label for c in checks.values()} | set(checks)
        unknown = [lab for lab in labels if lab not in known]
        if unknown:
            raise ReproInputError(f"unknown check label(s) {', '.join(unknown)}; run 'repro check --list' to see the labels")
    pairs = []
    for c in checks.values():
        if labels and c.label not in labels and c.key not in labels:
            continue
        if c.slow and not include_slow and not labels:
            continue
        for sp in c.space_names():
            if spaces and sp not in spaces:
                continue
            pairs.append((c, sp))
    if spaces and not pairs:
        raise ReproInputError(f"no checks run on space(s) {', '.join(spaces)}")
    return pairs
