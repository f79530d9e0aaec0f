"""The feedback laws of Section III and their (a, b) pairs for A_a^b, with a = 1/f.

For a target density f >= c > 0 the forward operator of the Stratonovich SDE (eq. SDEhol)
with controls u_i, v is  sum_i X_i(v X_i(v y)) - sum_i X_i(u_i y)  for divergence-free X_i.
It equals  sum_i X_i(b X_i(a y)) = -A_a^b y  exactly when

    v = sqrt(a b),        u_i = (a X_i b - b X_i a) / 2.

The paper's three laws are the three pairs:

* ``"diffusion"``: b = a.   u_i = 0, v = 1/f = a      (eq. diffgena; used in Section V)
* ``"ito"``:       b = 1.   u_i = -X_i a / 2, v = sqrt(a)  (the Ito form sum X_i^2 (a y))
* ``"drift"``:     b = 1/a. u_i = X_i f / f, v = 1     (eq. Mainsys1hol2)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import require_choice, require_positive

LAWS = ("diffusion", "ito", "drift")


@dataclass(frozen=True)
class FeedbackPair:
    """(a, b) node arrays for a target f on some node set: a = 1/f and b by the law."""

    law: str
    a: np.ndarray
    b: np.ndarray

    @property
    def v(self) -> np.ndarray:
        """Diffusion gain of the Stratonovich SDE, v = sqrt(a b)."""
        return np.sqrt(self.a * self.b)


def b_of(law: str, a: np.ndarray) -> np.ndarray:
    """b as a function of a for each law."""
    require_choice("feedback law", law, LAWS)
    return {"diffusion": a, "ito": np.ones_like(a), "drift": 1.0 / a}[law]


def pair(law: str, f: np.ndarray) -> FeedbackPair:
    """The (a, b) pair of ``law`` for target values ``f`` (real, finite and > 0, and so large that a = 1/f is
    finite: a must be bounded)."""
    require_choice("feedback law", law, LAWS)
    a = 1.0 / require_positive("target density f", f, reciprocal=True)
    return FeedbackPair(law, a, b_of(law, a))


def controls(law: str, a: Callable[[np.ndarray], np.ndarray], grad_a: Callable[[np.ndarray], np.ndarray],
             fields: Callable[[np.ndarray], np.ndarray]):
    """Particle controls (u, v) at points x: u (m, n) and v (n,) for the law.

    ``grad_a(x)`` is the Euclidean gradient of a (n, d); ``fields(x)`` is (m, n, d).
    """
    require_choice("feedback law", law, LAWS)

    def u_v(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        av = a(x)
        Xa = np.einsum("mnd,nd->mn", fields(x), grad_a(x))
        if law == "diffusion":
            return np.zeros_like(Xa), av
        if law == "ito":
            return -0.5 * Xa, np.sqrt(av)
        return -Xa / av, np.ones_like(av)

    return u_v
