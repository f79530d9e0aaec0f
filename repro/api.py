"""The public API: the names a user needs to run a swarm of their own through the package.

Import them from the package, ``from repro import get_space, FunctionTarget, compare_solvers``.
Each name is the object of the module that defines it, not a wrapper
(``repro.simulate is repro.particles.sde.simulate``), and is imported on first use, so that
``import repro`` stays cheap: it imports neither numba nor scipy nor numpy.  :data:`SECTIONS` lists
the names by what they are for, each with its defining module; the book's page "The API"
(``book/api.md``) renders their docstrings, and the chapter "Your own swarm" (``book/own_swarm.md``)
uses them.

A few of these objects are defined in modules whose docstrings carry no Parameters or Returns
section yet; those sections are kept here, in :data:`DOCS`, and :func:`docstring` gives a name's
whole text (its own docstring, then those sections).  As a Sphinx extension (:func:`setup`, listed
in ``book/_config.yml``) this module adds the same sections to the docstrings autodoc renders, so
the API page shows one text per name.
"""

from __future__ import annotations

import importlib
import inspect
import re
from typing import Any

#: the public names by topic: (topic, ((name, the module that defines it), ...))
SECTIONS: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (
    ("Spaces", (
        ("get_space", "repro.spaces"),
        ("register_space", "repro.spaces"),
        ("Space", "repro.spaces.base"),
    )),
    ("Targets", (
        ("UnionTarget", "repro.targets"),
        ("CosineTarget", "repro.targets"),
        ("ZonalTarget", "repro.targets"),
        ("So3DiagonalTarget", "repro.targets"),
        ("SphereCapsTarget", "repro.targets"),
        ("GridTarget", "repro.targets"),
        ("FunctionTarget", "repro.targets"),
    )),
    ("Feedback laws", (
        ("pair", "repro.feedback"),
    )),
    ("The grid solver", (
        ("discretize", "repro.grid.discretize"),
        ("register_discretization", "repro.grid.discretize"),
        ("Discretization", "repro.grid.discretize"),
        ("assemble", "repro.grid.operator"),
        ("low_spectrum", "repro.grid.spectrum"),
        ("exp_step", "repro.grid.stepping"),
    )),
    ("The particle solvers", (
        ("simulate", "repro.particles.sde"),
        ("SDEConfig", "repro.particles.sde"),
        ("simulate_hybrid", "repro.particles.hybrid"),
        ("HybridConfig", "repro.particles.hybrid"),
    )),
    ("Grid and particles on the same cells", (
        ("cell_average", "repro.particles.ensemble"),
        ("GridCells", "repro.particles.ensemble"),
        ("regular_cells", "repro.particles.ensemble"),
        ("project_onto_cells", "repro.particles.ensemble"),
        ("sampling_floor", "repro.particles.ensemble"),
        ("compare_solvers", "repro.particles.comparison"),
        ("ComparisonConfig", "repro.particles.comparison"),
        ("SolverComparison", "repro.particles.comparison"),
        ("solver_comparison", "repro.plotting.figures"),
    )),
    ("Errors", (
        ("ReproInputError", "repro.errors"),
    )),
)

#: name -> the module that defines it
SOURCES: dict[str, str] = {name: module for _, names in SECTIONS for name, module in names}

__all__ = list(SOURCES)

#: the numpydoc sections of the names whose own docstrings have none (their modules are documented
#: elsewhere); :func:`docstring` and the API page append them to the object's own docstring
DOCS: dict[str, str] = {
    "pair": """
        Parameters
        ----------
        law : str
            One of ``repro.feedback.LAWS``: ``"diffusion"`` (b = a), ``"ito"`` (b = 1) or ``"drift"``
            (b = 1/a).
        f : numpy.ndarray
            The target's values at the nodes (real, finite, > 0).

        Returns
        -------
        FeedbackPair
            The node arrays ``a`` = 1/f and ``b`` of the law, and ``v`` = sqrt(a b), the gain of the
            SDE before the diffusion scale D.
        """,
    "exp_step": """
        Parameters
        ----------
        op : GeneratorA
            The operator, from :func:`assemble`.
        y : numpy.ndarray
            The node values at time 0, shape (n,).
        t : float
            The grid time, >= 0 (the SDE's time t with diffusion scale D is the grid's D^2 t).
        method : str, optional
            ``"uniformization"`` (default: a Poisson series whose every term is nonnegative, so
            positivity is exact and mass is kept to rounding) or ``"expm_multiply"`` (scipy's
            truncated Taylor scheme).
        tol : float, optional
            The Poisson tail left out.

        Returns
        -------
        numpy.ndarray
            exp(-t A_a^b) y, shape (n,).
        """,
    "simulate": """
        Parameters
        ----------
        space : Space
            The state space (:func:`get_space`); its code selects the compiled stepper.
        x0 : array_like
            The initial positions, shape (N, d) with d the space's ambient dimension, inside the
            space.
        times : array_like
            The snapshot times, non-decreasing multiples of ``config.dt`` from 0.
        config : SDEConfig
            The step, the diffusion scale D, the feedback law, the scheme and the boundary rule.
        target : optional
            The target y^d (None: f = 1); the types each space takes are listed above.
        streams : Streams, optional
            The random streams (``repro.particles.rng.Streams``); None: seed 0.
        progress : bool, optional
            Whether to show a progress bar (None: only for long runs).
        fast_paths : bool, optional
            Whether the box agents may take the specialized scalar steps.

        Returns
        -------
        SDERun
            ``times``, ``positions`` (snapshots, N, d), ``alive`` (snapshots, N), the ``config`` and
            ``stats`` (counts of reflections, clipped steps and agent-steps).
        """,
    "SDEConfig": """
        Parameters
        ----------
        dt : float
            The time step, > 0.
        D : float, optional
            The diffusion scale: v = D sqrt(a b) and u_i = D^2 (a X_i b - b X_i a) / 2, so the forward
            operator is -D^2 A_a^b.
        law : str, optional
            The feedback law (:func:`pair`): ``"diffusion"``, ``"ito"`` or ``"drift"``.
        scheme : str, optional
            ``"heun"`` (default), ``"midpoint"``, ``"drift"``, ``"exact"`` (piecewise-constant targets
            on a box) or ``"ito"`` (a negative control).
        boundary : str, optional
            The reflection rule on a box: ``"conormal"`` (default), ``"normal"``, ``"tilted"``, or
            ``"absorb"`` (a negative control).
        fields : str, optional
            ``"all"`` (default), or ``"first"``, which drives X_1 alone (a negative control).
        """,
    "simulate_hybrid": """
        Parameters
        ----------
        space : Space
            A space with a kernel estimate: the Euclidean and Heisenberg boxes, S^2.
        yd : callable
            The target density y^d, a function of points (N, 3).
        x0 : array_like
            The initial positions, shape (N, 3).
        moving0 : array_like
            The initial states, shape (N,), True for a moving agent.
        times : array_like
            The snapshot times, multiples of ``config.dt``.
        config : HybridConfig
            The step, the kernel width, the reactions and the options.
        streams : Streams, optional
            The random streams; None: seed 0.
        progress : bool, optional
            Whether to show a progress bar (None: only for long runs).

        Returns
        -------
        HybridRun
            ``positions`` and ``moving`` at the snapshot times, ``alive``, the moving count after every
            step and the number of switches in each step.
        """,
    "HybridConfig": """
        Parameters
        ----------
        dt : float
            The time step, > 0.
        eps : float
            The width of the bump kernel of eq. (kern), > 0.
        r1, r2 : Reaction
            The reactions r_1 (side ``"left"``) and r_2 (side ``"right"``) of
            ``repro.semilinear.reactions``, e.g. ``PaperLinear``.
        D : float, optional
            The diffusion scale of the moving agents.
        density_from : str, optional
            ``"stopped"`` (default: the estimate of y_2) or ``"all"`` (the sum over every agent).
        self_count : bool, optional
            Whether an agent's own kernel term counts at its position.
        boundary : str, optional
            The reflection rule, or ``"absorb"`` (a negative control).
        """,
    "cell_average": """
        Parameters
        ----------
        target : object
            None (uniform), any target of ``repro.targets``, a function of points, or node values.
        graph : WeightedGraph or GridCells
            The grid (:func:`discretize`), or its cells.
        space : Space, optional
            The grid's space (needed with a ``WeightedGraph``).
        order : int, optional
            Gauss-Legendre nodes per axis and cell for the targets without exact cell masses.

        Returns
        -------
        numpy.ndarray
            The cell averages y_i, shape (n,), with sum_i w_i y_i = 1.
        """,
    "GridCells": """
        Parameters
        ----------
        graph : WeightedGraph
            A 3-d grid whose nodes tile the box in columns.
        lo, hi : tuple of float
            The corners of the box.
        """,
    "regular_cells": """
        Parameters
        ----------
        lo, hi : sequence of float
            The corners of the box.
        n : int or sequence of int
            The cells per axis.

        Returns
        -------
        GridCells
            The cells, for histograms and for :func:`project_onto_cells`.
        """,
    "project_onto_cells": """
        Parameters
        ----------
        y : numpy.ndarray
            A grid solution, node values on the cells of ``grid``.
        grid : GridCells
            The cells of the grid the solution lives on.
        cells : GridCells
            The cells to read it on (the same box).

        Returns
        -------
        numpy.ndarray
            The mass of the solution in each of ``cells``.
        """,
    "sampling_floor": """
        Parameters
        ----------
        p : numpy.ndarray
            The cell masses (>= 0, sum 1).
        n_agents : int
            The number N of draws.
        rng : numpy.random.Generator, optional
            With ``reps`` > 0, a Monte Carlo estimate of the spread and quantiles is added.
        reps : int, optional
            The number of Monte Carlo repetitions (0: the exact mean alone).

        Returns
        -------
        Floor
            ``mean`` (exact), ``sd`` and ``q`` (the quantiles 0.5, 0.99 and 0.999; NaN and empty
            without ``reps``).
        """,
    "ReproInputError": """
        Parameters
        ----------
        message : str
            What is wrong with the input and what to give instead, on one line.
        """,
}

_SECTION = re.compile(r"^(Parameters|Returns|Attributes)\n-{3,}$", re.MULTILINE)


def __getattr__(name: str) -> Any:
    """A public name, imported from its module on first use (and kept)."""
    try:
        module = SOURCES[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


def has_sections(text: str) -> bool:
    """Whether a docstring has a numpydoc Parameters, Returns or Attributes section.

    Parameters
    ----------
    text : str
        The docstring, cleaned (``inspect.getdoc``).

    Returns
    -------
    bool
        True if one of the three section headers, underlined, starts a line.
    """
    return bool(_SECTION.search(text))


def docstring(name: str) -> str:
    """The whole documentation of a public name: its own docstring, then its sections in :data:`DOCS`.

    Parameters
    ----------
    name : str
        A name of ``__all__``.

    Returns
    -------
    str
        The text; the sections of :data:`DOCS` are left out once the object's own docstring has some.
    """
    if name not in SOURCES:
        from .errors import ReproInputError

        raise ReproInputError(f"{name!r} is not a public name of repro; the names are: {', '.join(__all__)}")
    own = inspect.getdoc(__getattr__(name)) or ""
    extra = DOCS.get(name)
    if extra is None or has_sections(own):
        return own
    return f"{own}\n\n{inspect.cleandoc(extra)}"


def _add_sections(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    """Sphinx's ``autodoc-process-docstring``: append the sections of :data:`DOCS` to the docstring of
    one of their objects (before napoleon turns the numpydoc sections into reST), and make the page
    depend on the files the text comes from."""
    key = next((k for k in DOCS if __getattr__(k) is obj), None)
    if key is None:
        return
    env = getattr(app, "env", None)
    if env is not None:
        for source in (__file__, _source_file(obj)):
            if source:
                env.note_dependency(source)
    if not has_sections("\n".join(lines)):
        lines.extend(["", *inspect.cleandoc(DOCS[key]).splitlines(), ""])


def _source_file(obj: Any) -> str | None:
    try:
        return inspect.getsourcefile(obj)
    except TypeError:
        return None


def setup(app: Any) -> dict[str, Any]:
    """The Sphinx extension: the sections of :data:`DOCS` in the docstrings autodoc renders.

    Parameters
    ----------
    app : sphinx.application.Sphinx
        The application.

    Returns
    -------
    dict
        The extension's metadata (safe for parallel reading and writing).
    """
    from ._version import __version__

    app.setup_extension("sphinx.ext.autodoc")
    app.connect("autodoc-process-docstring", _add_sections, priority=400)  # napoleon's runs at 500
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
