"""The figures and tables of Section V, listed once.

Every entry names the paper's label, the example whose runs it reads, how many of them (the
first seed or the whole figure ensemble), the draw function (from :mod:`repro.plotting.figures`)
and the book page that shows it.  ``repro reproduce``, ``repro run`` and the book iterate this
registry; nothing else maps figures to examples.

To add a figure: write its draw function in :mod:`repro.plotting.figures` (it reads results and
returns a Matplotlib figure) and add a :class:`Figure` here; ``repro reproduce`` draws it, its
provenance names the results it read, and the book's page finds it by label.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..errors import require_choice


@dataclass(frozen=True)
class Figure:
    """One figure of the paper drawn from the runs of one example."""

    label: str
    example: str
    draw: str  #: name of the function in repro.plotting.figures
    page: str  #: the book page (file stem) that shows it
    ensemble: bool = False  #: draw(results) over the figure seeds; else draw(result) of the first seed

    def function(self) -> Callable[[Any], Any]:
        from ..plotting import figures

        return getattr(figures, self.draw)

    def render(self, results: list) -> Any:
        """Draw the figure from the example's figure runs (seeds 0, 1, ...)."""
        fn = self.function()
        return fn(results) if self.ensemble else fn(results[0])


FIGURES: tuple[Figure, ...] = (
    Figure("BI1", "brockett", "bi1", "brockett"),
    Figure("L1nonin", "brockett", "l1nonin", "brockett", ensemble=True),
    Figure("SO31", "so3", "so31", "so3"),
    Figure("SO32", "so3", "so32", "so3"),
    Figure("brockettint", "brockett-interacting", "brockettint", "brockett_interacting"),
    Figure("L1inin", "brockett-interacting", "l1inin", "brockett_interacting", ensemble=True),
    Figure("S2", "sphere-interacting", "s2", "sphere_interacting"),
)


@dataclass(frozen=True)
class StudyFigure:
    """A figure of a parameter study, drawn from its table, with axes named in words."""

    label: str
    table: str
    x: str
    y: str
    xlabel: str
    ylabel: str
    paper_value: float  #: the paper's value of the parameter, marked on the axes
    page: str = "studies"
    hue: str | None = None
    logx: bool = False

    def render(self, frame) -> Any:
        from ..plotting import figures

        return figures.parameter_study(
            frame,
            self.x,
            self.y,
            hue=self.hue,
            logx=self.logx,
            xlabel=self.xlabel,
            ylabel=self.ylabel,
            mark=self.paper_value,
        )


K_AXIS = "reaction gain k (1/s)"
EPS_AXIS = "kernel width ε of the density estimate"
L1_AXIS = "L1 distance of the motionless agents to y^d at t = 100 s"
MOVING_AXIS = "fraction of agents still moving at t = 100 s"

STUDY_FIGURES: tuple[StudyFigure, ...] = (
    StudyFigure("k-l1", "k_study", "k", "l1_at_100", K_AXIS, L1_AXIS, 500.0, logx=True),
    StudyFigure("k-moving", "k_study", "k", "moving_fraction_at_100", K_AXIS, MOVING_AXIS, 500.0, logx=True),
    StudyFigure(
        "eps-moving",
        "eps_study",
        "eps",
        "moving_fraction_at_100",
        EPS_AXIS,
        MOVING_AXIS,
        5.0,
        hue="estimate",
        logx=True,
    ),
    StudyFigure("eps-l1", "eps_study", "eps", "l1_at_100", EPS_AXIS, L1_AXIS, 5.0, hue="estimate", logx=True),
)

#: the tables of ``repro reproduce`` (``tables/<name>.csv``), in the order they are written
TABLES = ("numbers", "parameters", "audit", "errata", "k_study", "eps_study", "reachability")


def study_figure(label: str) -> StudyFigure:
    table = {f.label: f for f in STUDY_FIGURES}
    require_choice("study figure", label, table)
    return table[label]


def by_label() -> dict[str, Figure]:
    return {f.label: f for f in FIGURES}


def of_example(name: str) -> tuple[Figure, ...]:
    """The figures drawn from example ``name``'s runs."""
    from ..examples import NAMES

    require_choice("example", name, NAMES)
    return tuple(f for f in FIGURES if f.example == name)


def figure(label: str) -> Figure:
    table = by_label()
    require_choice("figure", label, table)
    return table[label]
