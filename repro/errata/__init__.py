"""Errata of the paper, each with executable evidence.

Each entry is registered with :func:`erratum` on a function that *computes* the evidence and
returns a dict (numbers, expressions as strings).  The book's errata chapter runs them.
Modules of this package (one per area) are imported by :func:`load_all`.

The ``finding`` of an entry is a template: every number it states is a placeholder such as
``{gap:.3g}``, filled from the evidence when the text is rendered (:meth:`Erratum.render`).  The
entry declares what each placeholder is in ``values``: an evidence key, a path of keys and
indices into nested evidence, or a function of the whole evidence dict (for derived numbers such as
a percentage).  Numbers that are not computed (a quotation of the paper, a parameter it states, a
label) are listed in ``literals``, each with the reason it is a literal; tests/test_errata.py
checks that no other number remains in a rendered text.
"""

from __future__ import annotations

import re
import string
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Union

from ..registry import Registry

#: what a placeholder stands for: an evidence key, a path into nested evidence, or a function of it
Value = Union[str, tuple, Callable[[dict], Any]]

#: the textual slips quote the paper as their evidence under this kind
TEXTUAL_SLIP = "textual slip (the evidence is the quotation of the paper, embedded as a string)"


def quotation(text: str, **more: Any) -> dict[str, Any]:
    """The evidence of an entry about the paper's wording: the quoted text, said to be a quotation."""
    return {"quoted text": " ".join(text.split()), "kind": TEXTUAL_SLIP, **more}


def lookup(evidence: Mapping[str, Any], value: Value) -> Any:
    """The quantity ``value`` names in ``evidence`` (see :data:`Value`)."""
    if callable(value):
        return value(evidence)
    if isinstance(value, str):
        return evidence[value]
    out: Any = evidence
    for k in value:
        out = out[k]
    return out


def placeholders(template: str) -> list[str]:
    """The field names of a ``str.format`` template."""
    return [f for _, f, _, _ in string.Formatter().parse(template) if f is not None]


def render_template(
    template: str, values: Mapping[str, Value], evidence: Mapping[str, Any], wrap: tuple[str, str] = ("", "")
) -> str:
    """``template`` with each placeholder filled from ``evidence``; an unknown placeholder is an error.
    ``wrap`` brackets every filled value (the tests use it to tell filled numbers from literal ones)."""
    unknown = sorted(set(placeholders(template)) - set(values))
    if unknown:
        raise KeyError(f"placeholders without a declared value: {unknown}")
    out = []
    for literal, name, spec, conv in string.Formatter().parse(template):
        out.append(literal)
        if name is None:
            continue
        v = lookup(evidence, values[name])
        if conv:
            v = {"r": repr, "s": str, "a": ascii}[conv](v)
        out.append(wrap[0] + format(v, spec or "") + wrap[1])
    return "".join(out)


_CACHE: dict[tuple[str, int], dict[str, Any]] = {}


@dataclass(frozen=True)
class Erratum:
    id: str
    location: str  # e.g. "l.243, eq. (Mainsysan)"
    title: str
    claim: str  # what the paper says (quotations of the paper go here)
    template: str  # what is true, in words: a template of the evidence (see the module docstring)
    evidence: Callable[[], dict[str, Any]]
    status: str = "erratum"  # "erratum" or "fine" (a place examined and found correct)
    values: Mapping[str, Value] = field(default_factory=dict)  # placeholder -> quantity of the evidence
    literals: Mapping[str, str] = field(default_factory=dict)  # number left literal in the text -> why

    def render(self, evidence: Mapping[str, Any] | None = None) -> str:
        """The finding with its numbers filled from ``evidence`` (computed, once, when not given)."""
        return render_template(self.template, self.values, self.computed() if evidence is None else evidence)

    def computed(self) -> dict[str, Any]:
        """The evidence, computed once per process (the evidence functions are deterministic)."""
        key = (self.id, id(self.evidence))
        if key not in _CACHE:
            _CACHE[key] = self.evidence()
        return _CACHE[key]

    @property
    def finding(self) -> str:
        """The rendered finding (computes the evidence once); the template is :attr:`template`."""
        return self.render()


ERRATA: Registry[Erratum] = Registry("erratum")


def erratum(
    id: str,
    *,
    location: str,
    title: str,
    claim: str,
    finding: str,
    status: str = "erratum",
    values: Mapping[str, Value] | None = None,
    literals: Mapping[str, str] | None = None,
):
    """Register the evidence function below as the erratum ``id``; ``finding`` is a template filled
    from its evidence through ``values``; ``literals`` lists the numbers kept literal, with reasons."""

    text = " ".join(finding.split())
    if values is None:  # a finding without placeholders: its braces are text (C^{1,1}, {u <= 1})
        text = text.replace("{", "{{").replace("}", "}}")

    def make(fn: Callable[[], dict[str, Any]]) -> Erratum:
        return Erratum(
            id, location, title, " ".join(claim.split()), text, fn, status, dict(values or {}), dict(literals or {})
        )

    return ERRATA.entry(id, make)


#: a number in a text: digits with an optional fraction, exponent or percent sign, not part of a word
#: (x1, S^2, asmp1, C^{1,1}; 1,000 is one number) and not a line reference (l.243)
NUMBER = re.compile(r"(?<![\w^{.])((?:[1-9]\d{0,2}(?:,\d{3})+|\d+)(?:\.\d+)?(?:e[+-]?\d+)?%?)(?![\w^])")


#: literals common to many texts: the domains as the paper and the package define them
COMMON_LITERALS: dict[str, str] = {
    "[0,100]^3": "the paper's Brockett box (its definition)",
    "[0,1]^2 x [0,1/4]": "the package's small Brockett box (its definition)",
}


def literal_numbers(text: str, allowed: Mapping[str, str] = {}) -> list[str]:
    """The numbers of ``text`` that are not in ``allowed`` or :data:`COMMON_LITERALS`, ignoring line
    references (l.243-275) and single digits (the constants and indices of formulas: 1/2, x = 0, rank 2)."""
    text = re.sub(r"\bl\.\d+(?:[-/]\d+)*", " ", text)
    for lit in sorted({**COMMON_LITERALS, **allowed}, key=len, reverse=True):
        text = text.replace(lit, " ")
    return [m for m in NUMBER.findall(text) if not re.fullmatch(r"\d", m)]


def load_all() -> dict[str, Erratum]:
    """Every erratum (the modules of this package are imported once)."""
    return ERRATA.load("repro.errata")
