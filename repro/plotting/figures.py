"""The figures of Section V (figs. BI1, L1nonin, SO31, SO32, brockettint, L1inin, S2) and the
book's parameter-study and convergence plots.

Every function reads finished results (:class:`~repro.examples.results.ExampleResult`, or a
tidy pandas frame), draws inside :func:`repro.plotting.style` and returns a matplotlib Figure;
saving is :func:`repro.plotting.save`.  No function here runs a solver.

Colour conventions are the captions': agents red (BI1, SO31, SO32); moving agents blue and
motionless agents red (brockettint); moving agents white and motionless agents red (S2); target
densities on S^2 as a viridis colour map (blue low, yellow high).  Three-dimensional panels use
one fixed orthographic view, :data:`VIEW`; on the sphere only the agents of the hemisphere
facing the viewer are drawn (the others are hidden by the sphere).
"""

from __future__ import annotations

import json
from typing import Any, Callable, Iterable, Sequence

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, NullFormatter
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from . import figure as new_figure
from . import style
from .. import provenance as prov
from ..errors import ReproInputError, as_float_array
from ..examples.results import ExampleResult

#: (elevation, azimuth) in degrees of every 3-d panel
VIEW = (20.0, -60.0)
#: inches per snapshot panel (three panels: 9 x 3 inches, plus a colour bar on S^2)
PANEL = 3.0
RED = "#d62728"
BLUE = "#1f77b4"
WHITE = "#ffffff"
#: radius at which agents are drawn over the unit sphere (just above its surface)
LIFT = 1.012

BROCKETT = ("brockett",)
BROCKETT_INTERACTING = ("brockett-interacting",)
SPHERE_INTERACTING = ("sphere-interacting",)
INTERACTING = BROCKETT_INTERACTING + SPHERE_INTERACTING
SO3 = ("so3",)


# --- validation ------------------------------------------------------------------------------------

def _dims(name: str) -> int:
    return 9 if name == "so3" else 3


def _require_result(result: Any, figure: str, names: Sequence[str]) -> ExampleResult:
    """``result`` must be an ExampleResult of one of ``names`` with consistent arrays."""
    wanted = " or ".join(repr(n) for n in names)
    if not isinstance(result, ExampleResult):
        raise ReproInputError(f"{figure} draws an ExampleResult of the {wanted} example; got {type(result).__name__}")
    if result.name not in names:
        raise ReproInputError(f"{figure} draws the {wanted} example; got a result of {result.name!r}")
    pos = np.asarray(result.positions)
    snaps = np.asarray(result.snapshots)
    d = _dims(result.name)
    if pos.ndim != 3 or snaps.ndim != 1 or pos.shape[0] != snaps.size or pos.shape[2] != d:
        raise ReproInputError(f"{figure}: positions of {result.name!r} must have shape "
                              f"(snapshots={snaps.size}, N, {d}); got {pos.shape}")
    times, l1 = np.asarray(result.times), np.asarray(result.l1)
    if times.ndim != 1 or l1.shape != times.shape:
        raise ReproInputError(f"{figure}: the L1 curve has shape {l1.shape} but the curve times have {times.shape}")
    if result.name in INTERACTING:
        m = None if result.moving_at is None else np.asarray(result.moving_at)
        if m is None or m.shape != pos.shape[:2] or m.dtype != bool:
            shape = None if m is None else (m.shape, str(m.dtype))
            raise ReproInputError(f"{figure}: an interacting result needs moving_at, a bool array of shape "
                                  f"{pos.shape[:2]}; got {shape}")
        mv = None if result.moving is None else np.asarray(result.moving)
        if mv is None or mv.shape != times.shape:
            raise ReproInputError(f"{figure}: an interacting result needs the moving count at the curve times, shape "
                                  f"{times.shape}; got {None if mv is None else mv.shape}")
    return result


def _require_results(results: Any, figure: str, names: Sequence[str]) -> list[ExampleResult]:
    """One result or several seeds of one configuration (same example, config and time grid)."""
    if isinstance(results, ExampleResult):
        results = [results]
    if isinstance(results, (str, bytes)) or not isinstance(results, Iterable):
        raise ReproInputError(f"{figure} draws an ExampleResult or a list of them; got {type(results).__name__}")
    results = [_require_result(r, figure, names) for r in results]
    if not results:
        raise ReproInputError(f"{figure} needs at least one result")
    first = results[0]
    key = json.dumps(first.config, sort_keys=True, default=str)
    for r in results[1:]:
        if json.dumps(r.config, sort_keys=True, default=str) != key or r.name != first.name:
            raise ReproInputError(f"{figure}: results must be seeds of one configuration; seed {r.seed} differs from "
                                  f"seed {first.seed}")
        t, t0 = np.asarray(r.times), np.asarray(first.times)
        if t.shape != t0.shape or not np.allclose(t, t0):
            raise ReproInputError(f"{figure}: results must share one curve time grid; seed {r.seed} differs")
    return results


def _panel_indices(result: ExampleResult, times: Sequence[float] | None, figure: str) -> list[int]:
    """Indices of the snapshots to draw (all of them if ``times`` is None)."""
    snaps = np.asarray(result.snapshots, dtype=np.float64)
    if times is None:
        return list(range(snaps.size))
    t = as_float_array(f"{figure} times", times)
    if t.ndim != 1 or t.size == 0:
        raise ReproInputError(f"{figure} times must be a non-empty list of snapshot times; got shape {t.shape}")
    out = []
    for s in t:
        i = int(np.argmin(np.abs(snaps - s)))
        if abs(snaps[i] - s) > 1e-9 * max(1.0, abs(s)):
            raise ReproInputError(f"{figure}: the result has no snapshot at t = {s:g} s (snapshots: "
                                  f"{', '.join(f'{x:g}' for x in snaps)})")
        out.append(i)
    return out


def _n_agents(result: ExampleResult) -> int:
    return int(np.asarray(result.positions).shape[1])


def _count(n: int) -> str:
    return f"{n:,}"


def _marker_size(n: int) -> float:
    """Marker area (pt^2) that keeps n agents legible in a 3-inch panel."""
    return float(np.clip(5000.0 / max(n, 1), 0.5, 6.0))


def _fmt(value: Any) -> str:
    """A configuration value for a title (numbers in %g)."""
    return f"{value:g}" if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) else str(value)


def _seeds(results: Sequence[ExampleResult]) -> str:
    s = [r.seed for r in results]
    return f"seed {s[0]}" if len(s) == 1 else f"{len(s)} seeds"


def figure_provenance(results: ExampleResult | Sequence[ExampleResult], figure: str,
                      sources: Sequence[str] = ()) -> dict[str, Any]:
    """Provenance record of a figure drawn from ``results`` (seeds, configuration, source files)."""
    rs = [results] if isinstance(results, ExampleResult) else list(results)
    return prov.collect(seeds=[r.seed for r in rs], config=rs[0].config if rs else None,
                        extra={"figure": figure, "example": rs[0].name if rs else None,
                               "sources": [str(s) for s in sources]})


# --- three-dimensional panels ----------------------------------------------------------------------

def _view_direction() -> np.ndarray:
    """Unit vector from the origin towards the viewer of :data:`VIEW`."""
    e, a = np.radians(VIEW)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def visible(points: np.ndarray) -> np.ndarray:
    """Mask of the points of S^2 on the hemisphere facing the viewer of :data:`VIEW`."""
    return np.asarray(points) @ _view_direction() > 0.0


def _axes3d(fig: Figure, n: int, i: int, zoom: float = 1.0):
    ax = fig.add_subplot(1, n, i + 1, projection="3d", computed_zorder=False)
    ax.view_init(*VIEW)
    ax.set_proj_type("ortho")
    ax.set_box_aspect((1, 1, 1), zoom=zoom)
    return ax


def _box_panel(ax, lo, hi) -> None:
    """Axes of the Brockett box [lo, hi]^3 with the eight target balls as wireframes."""
    from ..targets import brockett_balls

    balls = brockett_balls()
    u = np.linspace(0, 2 * np.pi, 17)
    v = np.linspace(0, np.pi, 9)
    for c in balls.centers:
        x = c[0] + balls.radius * np.outer(np.cos(u), np.sin(v))
        y = c[1] + balls.radius * np.outer(np.sin(u), np.sin(v))
        z = c[2] + balls.radius * np.outer(np.ones_like(u), np.cos(v))
        ax.plot_wireframe(x, y, z, color="0.35", linewidth=0.35, alpha=0.55, zorder=1)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ticks = sorted({float(c[0]) for c in balls.centers})  # the ball centres' coordinates, 25 and 75
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.set_zticks(ticks)
    ax.set_xlabel("$x_1$", labelpad=-8)
    ax.set_ylabel("$x_2$", labelpad=-8)
    ax.set_zlabel("$x_3$", labelpad=-8)
    ax.tick_params(pad=-3)


def _scatter3(ax, X: np.ndarray, color: str, size: float, label: str, edge: str | None = None):
    kw = {"edgecolors": edge, "linewidths": 0.25} if edge else {"linewidths": 0}
    return ax.scatter(X[:, 0], X[:, 1], X[:, 2], s=size, c=color, depthshade=False, label=label, zorder=3, **kw)


def _screen_frame() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal (right, up, towards the viewer) directions of :data:`VIEW`."""
    e, a = np.radians(VIEW)
    right = np.array([-np.sin(a), np.cos(a), 0.0])
    up = np.array([-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e)])
    return right, up, _view_direction()


def _sphere_surface(ax, density: Callable[[np.ndarray], np.ndarray], norm: Normalize, cmap, n: int = 60) -> None:
    """The visible hemisphere of the unit sphere coloured by ``density`` (evaluated at the cell
    centres of a grid centred on the view direction), lightly shaded."""
    right, up, view = _screen_frame()
    th = np.linspace(0, np.pi / 2 + 0.02, n + 1)  # polar angle from the view direction, just past the limb
    ph = np.linspace(0, 2 * np.pi, 4 * n + 1)

    def embed(t, p):
        return (np.sin(t)[..., None] * (np.cos(p)[..., None] * right + np.sin(p)[..., None] * up)
                + np.cos(t)[..., None] * view)

    V = embed(*np.meshgrid(th, ph, indexing="ij"))
    C = embed(*np.meshgrid(0.5 * (th[1:] + th[:-1]), 0.5 * (ph[1:] + ph[:-1]), indexing="ij"))
    centres = C.reshape(-1, 3)
    vals = np.asarray(density(centres), dtype=np.float64).reshape(C.shape[:2])
    rgba = cmap(norm(vals))
    # light from the viewer's upper left: brightness 0.75 .. 1
    light = view + 0.6 * up - 0.3 * right
    light /= np.linalg.norm(light)
    rgba[..., :3] *= (0.75 + 0.25 * np.clip(centres @ light, 0.0, 1.0)).reshape(C.shape[:2])[..., None]
    # one quadrilateral per grid cell, with its colour as an array (plot_surface converts every
    # face colour one by one, which made this the slowest step of drawing a figure)
    quads = np.stack([V[:-1, :-1], V[1:, :-1], V[1:, 1:], V[:-1, 1:]], axis=2).reshape(-1, 4, 3)
    ax.add_collection3d(Poly3DCollection(quads, facecolors=rgba.reshape(-1, 4), linewidths=0, antialiased=False,
                                         zorder=1, rasterized=True))
    _triad(ax)
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_zlim(-1, 1)
    ax.set_axis_off()


def _triad(ax, origin=(0.08, 0.1), length=0.11) -> None:
    """Screen projections of e1, e2, e3 in the panel's lower-left corner (orientation of :data:`VIEW`)."""
    right, up, _ = _screen_frame()
    for i in range(3):
        d = np.array([right[i], up[i]])
        tip = np.asarray(origin) + length * d
        ax.annotate("", xy=tip, xytext=origin, xycoords="axes fraction",
                    arrowprops=dict(arrowstyle="-|>", color="0.2", linewidth=0.7, mutation_scale=6))
        ax.text2D(*(np.asarray(origin) + 1.45 * length * d), f"$e_{i + 1}$", transform=ax.transAxes, fontsize=7,
                  ha="center", va="center")


def _panel_title(result: ExampleResult, i: int, moving: bool) -> str:
    t = f"$t = {float(result.snapshots[i]):g}$ s"
    if moving:
        t += f", {int(np.asarray(result.moving_at)[i].sum()):,} moving"
    return t


def _sphere_colorbar(fig: Figure, axes, norm: Normalize, cmap, label: str) -> None:
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=axes, shrink=0.7, pad=0.02, fraction=0.03, label=label)


# --- figs. BI1 and brockettint -------------------------------------------------------------------

def _brockett_snapshots(result: ExampleResult, figure: str, times, interacting: bool) -> Figure:
    from ..examples.run import BOX

    idx = _panel_indices(result, times, figure)
    N = _n_agents(result)
    size = _marker_size(N)
    fig = new_figure(figsize=(PANEL * len(idx), PANEL + 0.3))
    for k, i in enumerate(idx):
        ax = _axes3d(fig, len(idx), k)
        _box_panel(ax, BOX.lo, BOX.hi)
        X = np.asarray(result.positions[i], dtype=np.float64)
        if interacting:
            m = np.asarray(result.moving_at[i])
            _scatter3(ax, X[m], BLUE, size, "moving")
            _scatter3(ax, X[~m], RED, size, "motionless")
        else:
            _scatter3(ax, X, RED, size, "agents")
        ax.set_title(_panel_title(result, i, interacting), pad=0)
    ball = Line2D([], [], color="0.35", linewidth=0.8, label="target balls $B_{x_i}$ (radius 12.5)")
    dot = dict(marker="o", linestyle="", markersize=4)
    if interacting:
        handles = [Line2D([], [], color=BLUE, label="moving", **dot),
                   Line2D([], [], color=RED, label="motionless", **dot), ball]
        head = (f"Brockett integrator with agent interactions in $[0, 100]^3$: $N = {_count(N)}$ agents, "
                f"k = {_fmt(result.config.get('k'))}, $\\epsilon$ = {_fmt(result.config.get('eps'))}, "
                f"seed {result.seed}")
    else:
        handles = [Line2D([], [], color=RED, label="agents", **dot), ball]
        head = (f"Brockett integrator without agent interactions in $[0, 100]^3$: $N = {_count(N)}$ agents, "
                f"seed {result.seed}")
    fig.suptitle(head, y=0.99)
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.subplots_adjust(left=0.02, right=0.98, top=0.86, bottom=0.1, wspace=0.12)
    return fig


def bi1(result: ExampleResult, times: Sequence[float] | None = None) -> Figure:
    """Fig. BI1: the Brockett agents without interaction (red) in [0, 100]^3 at each snapshot
    (normally t = 0, 10, 100 s), with the eight target balls of radius 12.5 at {25, 75}^3."""
    _require_result(result, "bi1", BROCKETT)
    with style():
        return _brockett_snapshots(result, "bi1", times, interacting=False)


def brockettint(result: ExampleResult, times: Sequence[float] | None = None) -> Figure:
    """Fig. brockettint: the interacting Brockett agents at each snapshot, moving agents blue and
    motionless agents red, with the target balls."""
    _require_result(result, "brockettint", BROCKETT_INTERACTING)
    with style():
        return _brockett_snapshots(result, "brockettint", times, interacting=True)


# --- figs. SO31, SO32 and S2 ------------------------------------------------------------------------

def _sphere_snapshots(result: ExampleResult, figure: str, times, points: Callable[[np.ndarray], np.ndarray],
                      density: Callable[[np.ndarray], np.ndarray], vrange: tuple[float, float], cbar: str,
                      head: str, interacting: bool) -> Figure:
    idx = _panel_indices(result, times, figure)
    N = _n_agents(result)
    size = float(np.clip(4000.0 / max(N, 1), 1.2, 4.0))
    cmap = matplotlib.colormaps["viridis"]
    norm = Normalize(*vrange)
    fig = new_figure(figsize=(PANEL * len(idx) + 0.7, PANEL + 0.3))
    axes = []
    for k, i in enumerate(idx):
        ax = _axes3d(fig, len(idx), k, zoom=1.45)
        axes.append(ax)
        _sphere_surface(ax, density, norm, cmap)
        P = points(np.asarray(result.positions[i], dtype=np.float64))
        front = visible(P)
        if interacting:
            m = np.asarray(result.moving_at[i])
            _scatter3(ax, LIFT * P[front & m], WHITE, size, "moving", edge="0.15")
            _scatter3(ax, LIFT * P[front & ~m], RED, size, "motionless")
        else:
            _scatter3(ax, LIFT * P[front], RED, size, "agents")
        ax.set_title(_panel_title(result, i, interacting) + f"\n{int(front.sum()):,} of {_count(N)} agents in view",
                     pad=0, fontsize=8)
    fig.subplots_adjust(left=0.0, right=0.93, top=0.76, bottom=0.08, wspace=0.0)
    _sphere_colorbar(fig, axes, norm, cmap, cbar)
    dot = dict(marker="o", linestyle="", markersize=4)
    if interacting:
        handles = [Line2D([], [], color=WHITE, markeredgecolor="0.15", label="moving", **dot),
                   Line2D([], [], color=RED, label="motionless", **dot)]
    else:
        handles = [Line2D([], [], color=RED, label="agents", **dot)]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False, bbox_to_anchor=(0.47, 0.0))
    fig.suptitle(head, y=0.99)
    return fig


def _so3_figure(result: ExampleResult, figure: str, times, e: tuple[float, float, float], j: int, name: str) -> Figure:
    from ..spaces.so3 import paper_target_marginal, push_forward

    _require_result(result, figure, SO3)
    if "target_floor" not in result.extra:
        raise ReproInputError(f"{figure}: the so3 result has no extra['target_floor'] (the floor its target used)")
    floor = float(np.asarray(result.extra["target_floor"]))
    if not np.isfinite(floor) or floor < 0:
        raise ReproInputError(f"{figure}: extra['target_floor'] must be a finite number >= 0; got {floor!r}")

    def density(n: np.ndarray) -> np.ndarray:
        return (paper_target_marginal(n, j) + floor) / (1.0 + floor)

    lo, hi = (0.5 + floor) / (1 + floor), (2.0 + floor) / (1 + floor)  # range of (1 + 3 n_j^2)/2, floored
    N = _n_agents(result)
    head = (f"Nonholonomic system on SO(3): images ${name}$ of $N = {_count(N)}$ agents (red), seed {result.seed}\n"
            f"colour: push-forward of the run's floored target $(y^d + {floor:g})/(1 + {floor:g})$")
    cbar = f"target density of ${name}$ on $S^2$\n(normalized area)"
    with style():
        return _sphere_snapshots(result, figure, times, lambda X: push_forward(X, e), density, (lo, hi), cbar, head,
                                 interacting=False)


def so31(result: ExampleResult, times: Sequence[float] | None = None) -> Figure:
    """Fig. SO31: the images A(-e2) of the SO(3) agents on S^2 over the push-forward of the run's
    target, ((1 + 3 n_2^2)/2 + floor)/(1 + floor), at each snapshot."""
    return _so3_figure(result, "so31", times, (0.0, -1.0, 0.0), 1, r"A(-\mathbf{e}_2)")


def so32(result: ExampleResult, times: Sequence[float] | None = None) -> Figure:
    """Fig. SO32: the images A e3 of the SO(3) agents on S^2 over the push-forward of the run's
    target, ((1 + 3 n_3^2)/2 + floor)/(1 + floor), at each snapshot."""
    return _so3_figure(result, "so32", times, (0.0, 0.0, 1.0), 2, r"A\mathbf{e}_3")


def s2(result: ExampleResult, times: Sequence[float] | None = None) -> Figure:
    """Fig. S2: the interacting agents on S^2 at each snapshot over the target (six caps of
    angular radius 30 degrees about +-e_i), moving agents white and motionless agents red."""
    from ..examples.run import SphereCapsTarget

    _require_result(result, "s2", SPHERE_INTERACTING)
    target = SphereCapsTarget()
    c = float(target(np.array([[0.0, 0.0, 1.0]]))[0])
    N = _n_agents(result)
    head = (f"Underactuated system on $S^2$ with agent interactions: $N = {_count(N)}$ agents, "
            f"k = {_fmt(result.config.get('k'))}, $\\epsilon$ = {_fmt(result.config.get('eps'))}, "
            f"seed {result.seed}")
    cbar = "target density $y^d$\n(normalized area)"
    with style():
        return _sphere_snapshots(result, "s2", times, lambda X: X, target, (0.0, c), cbar, head, interacting=True)


# --- figs. L1nonin and L1inin --------------------------------------------------------------------

def _mean_band(ax, t: np.ndarray, curves: np.ndarray, color: str, label: str) -> None:
    """Mean over seeds, with the min-max band when there are several."""
    ax.plot(t, curves.mean(axis=0), color=color, label=label + (" (mean)" if len(curves) > 1 else ""), zorder=3)
    if len(curves) > 1:
        ax.fill_between(t, curves.min(axis=0), curves.max(axis=0), color=color, alpha=0.25, linewidth=0,
                        label=f"min-max over {len(curves)} seeds", zorder=2)


def _l1_axes(ax, results: list[ExampleResult], label: str) -> None:
    t = np.asarray(results[0].times, dtype=np.float64)
    curves = np.vstack([np.asarray(r.l1, dtype=np.float64) for r in results])
    _mean_band(ax, t, curves, RED, label)
    floor = float(np.mean([r.l1_floor for r in results]))
    ax.axhline(floor, color="0.3", linestyle="--", linewidth=1.0,
               label=f"sampling floor, N i.i.d. draws (N = {_count(_n_agents(results[0]))})", zorder=1)
    ax.set_yscale("log")
    ax.set_xlabel("time $t$ (s)")
    ax.set_xlim(t[0], t[-1])


def _plain_log_ticks(ax, axes: str = "y") -> None:
    """Log-axis tick labels as plain numbers (1, 0.5, 0.02); minor ticks labelled all (axis spans
    less than a factor 3), at 2, 3 and 5 x 10^k (less than two decades) or not at all."""
    def plain(v, _):
        return f"{v:g}"

    def some(v, _):
        m = v / 10 ** np.floor(np.log10(v)) if v > 0 else 0
        return f"{v:g}" if any(np.isclose(m, k) for k in (2, 3, 5)) else ""

    for name in axes:
        axis = ax.yaxis if name == "y" else ax.xaxis
        lo, hi = ax.get_ylim() if name == "y" else ax.get_xlim()
        axis.set_major_formatter(FuncFormatter(plain))
        ratio = hi / lo
        axis.set_minor_formatter(FuncFormatter(plain) if ratio < 3 else FuncFormatter(some) if ratio < 100
                                 else NullFormatter())


def _estimator(result: ExampleResult) -> str:
    """How the L1 distance was estimated (the runner's histogram cells)."""
    c = result.config.get("l1_cells")
    if result.name.startswith("brockett") and c is not None:
        return f"histogram on ${int(c)}^3$ cells"
    return "cell histogram"


def l1nonin(results: ExampleResult | Sequence[ExampleResult],
            grid: tuple[np.ndarray, np.ndarray] | None = None) -> Figure:
    """Fig. L1nonin: L1 distance to y^d of the Brockett agents without interaction against time
    (mean and min-max band over seeds), the sampling floor of N i.i.d. draws from y^d, and
    optionally the grid solution's curve ``grid = (times, l1)``."""
    rs = _require_results(results, "l1nonin", BROCKETT)
    if grid is not None:
        if not isinstance(grid, (tuple, list)) or len(grid) != 2:
            raise ReproInputError("l1nonin grid must be a pair (times, l1) of arrays")
        gt = as_float_array("grid times", grid[0])
        gl = as_float_array("grid L1", grid[1])
        if gt.ndim != 1 or gl.shape != gt.shape:
            raise ReproInputError(f"l1nonin grid times and L1 must be 1-d arrays of one length; "
                                  f"got {gt.shape}, {gl.shape}")
        if gl.size and gl.min() < 0:
            raise ReproInputError(f"l1nonin grid L1 must be >= 0 (a distance); its minimum is {gl.min():.6g}")
    with style():
        fig = new_figure(figsize=(5.0, 3.4))
        ax = fig.subplots()
        _l1_axes(ax, rs, f"agents, {_seeds(rs)}")
        if grid is not None:
            ax.plot(gt, np.where(gl > 0, gl, np.nan), color=BLUE, linestyle="-.", label="grid solution of the PDE",
                    zorder=4)
        ax.set_ylabel(f"$L^1$ distance to $y^d$ ({_estimator(rs[0])})")
        ax.set_title(f"Brockett integrator without agent interactions, N = {_count(_n_agents(rs[0]))}")
        _plain_log_ticks(ax)
        ax.legend(loc="upper right", frameon=False)
        fig.tight_layout()
        return fig


def solver_comparison(comparison) -> Figure:
    """The grid solver and the particle SDE on the same cells (``repro.particles.comparison``): the L1
    distance to y^d of the projected grid solution and of the agents' histogram against the SDE's
    time t (the grid's time is D^2 t), the particles against the grid, and the sampling floor.

    Parameters
    ----------
    comparison : SolverComparison
        The result of :func:`compare_solvers`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, drawn under the package's pinned style.
    """
    from ..particles.comparison import SolverComparison

    if not isinstance(comparison, SolverComparison):
        raise ReproInputError(f"solver_comparison draws a SolverComparison (repro.particles.comparison."
                              f"compare_solvers); got {type(comparison).__name__}")
    c = comparison
    t = np.asarray(c.times, dtype=np.float64)
    with style():
        fig = new_figure(figsize=(5.0, 3.4))
        ax = fig.subplots()
        positive = {name: np.where(v > 0, v, np.nan) for name, v in
                    (("grid", c.grid_l1), ("particles", c.particle_l1), ("between", c.between_l1))}
        ax.plot(t, positive["grid"], color=BLUE, linestyle="-.", label="grid solution, projected", zorder=4)
        ax.plot(t, positive["particles"], color=RED, label=f"agents' histogram (N = {_count(c.n_agents)})", zorder=3)
        ax.plot(t, positive["between"], color="0.45", linestyle=":", label="agents against the grid", zorder=2)
        ax.axhline(c.floor, color="0.3", linestyle="--", linewidth=1.0, label="sampling floor, N i.i.d. draws",
                   zorder=1)
        ax.set_yscale("log")
        ax.set_xlim(t[0], t[-1])
        ax.set_xlabel(f"SDE time $t$ (grid time $D^2 t$, $D = {c.D:g}$)")
        cells = c.meta.get("cells", len(c.p))
        ax.set_ylabel(f"$L^1$ distance to $y^d$ ({cells} cells)")
        ax.set_title(f"grid and particles on the same cells ({c.meta.get('space', 'box')})")
        ax.legend(loc="upper right", frameon=False)
        fig.tight_layout()
        return fig


def l1inin(results: ExampleResult | Sequence[ExampleResult]) -> Figure:
    """Fig. L1inin: L1 distance to y^d of the motionless agents (normalized by N) against time,
    with the sampling floor, and the number of moving agents against time (mean and min-max band
    over seeds)."""
    rs = _require_results(results, "l1inin", INTERACTING)
    N = _n_agents(rs[0])
    with style():
        fig = new_figure(figsize=(9.0, 3.3))
        ax, bx = fig.subplots(1, 2)
        _l1_axes(ax, rs, f"motionless agents, {_seeds(rs)}")
        ax.set_ylabel(f"$L^1$ distance to $y^d$ ({_estimator(rs[0])})")
        ax.set_title("motionless agents (counted out of $N$) against $y^d$")
        _plain_log_ticks(ax)
        ax.legend(loc="upper right", frameon=False)
        t = np.asarray(rs[0].times, dtype=np.float64)
        moving = np.vstack([np.asarray(r.moving, dtype=np.float64) for r in rs])
        _mean_band(bx, t, moving, BLUE, f"moving agents; {moving[:, -1].mean():.4g} at t = {t[-1]:g} s")
        bx.set_ylim(0, N * 1.03)
        bx.set_xlim(t[0], t[-1])
        bx.set_xlabel("time $t$ (s)")
        bx.set_ylabel("number of moving agents")
        bx.set_title(f"moving agents (of N = {_count(N)})")
        bx.legend(loc="lower left", frameon=False)
        what = ("Brockett integrator" if rs[0].name.startswith("brockett") else "Underactuated system on $S^2$")
        fig.suptitle(f"{what} with agent interactions: k = {_fmt(rs[0].config.get('k'))}, "
                     f"$\\epsilon$ = {_fmt(rs[0].config.get('eps'))}")
        fig.tight_layout()
        return fig


# --- parameter studies and convergence -----------------------------------------------------------

def _require_frame(frame: Any, figure: str, columns: Sequence[str]):
    import pandas as pd

    if not isinstance(frame, pd.DataFrame):
        raise ReproInputError(f"{figure} draws a pandas DataFrame; got {type(frame).__name__}")
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ReproInputError(f"{figure}: the frame has no column(s) {', '.join(map(repr, missing))}; it has "
                              f"{', '.join(map(repr, frame.columns))}")
    if frame.empty:
        raise ReproInputError(f"{figure}: the frame is empty")
    return frame


def _numeric(frame, col: str, figure: str) -> np.ndarray:
    try:
        return np.asarray(frame[col], dtype=np.float64)
    except (TypeError, ValueError):
        raise ReproInputError(f"{figure}: column {col!r} must be numeric") from None


def parameter_study(frame, x: str, y: str, hue: str | None = None, logx: bool = False, *,
                    logy: bool = False, xlabel: str | None = None, ylabel: str | None = None,
                    mark: float | None = None, mark_label: str = "the paper's value") -> Figure:
    """Mean of ``y`` with +-1 sd error bars (over the rows, normally seeds) at each value of ``x``,
    one line per value of ``hue``; for the k and epsilon sweeps.  Rows whose ``y`` is not finite
    (e.g. a time to converge of a run that never converged) are left out of the means and counted
    in a note on the axes.  ``xlabel``/``ylabel`` name the axes in words (default: the column
    names); ``mark`` draws a dashed vertical line at the paper's value of ``x``."""
    cols = [x, y] + ([hue] if hue is not None else [])
    frame = _require_frame(frame, "parameter_study", cols)
    xs = _numeric(frame, x, "parameter_study")
    ys = _numeric(frame, y, "parameter_study")
    if not np.all(np.isfinite(xs)):
        raise ReproInputError(f"parameter_study: column {x!r} has non-finite values")
    if hue is not None and frame[hue].isna().any():
        raise ReproInputError(f"parameter_study: column {hue!r} (hue) has missing values")
    if logx and xs.min() <= 0:
        raise ReproInputError(f"parameter_study: logx needs {x!r} > 0; its minimum is {xs.min():.6g}")
    groups = [(None, np.ones(len(frame), bool))] if hue is None else [
        (h, np.asarray(frame[hue] == h)) for h in sorted(frame[hue].unique(), key=lambda v: (str(type(v)), v))]
    finite = np.isfinite(ys)
    with style():
        fig = new_figure(figsize=(5.0, 3.4))
        ax = fig.subplots()
        colors = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, max(len(groups), 1)))
        ux_all = np.unique(xs)
        span = np.diff(np.log(ux_all) if logx else ux_all).min() if ux_all.size > 1 else 1.0
        for g, ((h, sel), color) in enumerate(zip(groups, colors if hue is not None else ["k"])):
            ux = np.unique(xs[sel])
            mean, sd, ok = [], [], []
            for v in ux:
                vals = ys[sel & (xs == v) & finite]
                ok.append(vals.size > 0)
                mean.append(vals.mean() if vals.size else np.nan)
                sd.append(vals.std(ddof=1) if vals.size > 1 else 0.0)
            ok = np.array(ok)
            # dodge the lines of different hues by a small fraction of the x spacing
            shift = 0.06 * span * (g - (len(groups) - 1) / 2) if hue is not None and len(groups) > 1 else 0.0
            px = ux * np.exp(shift) if logx else ux + shift
            label = None if hue is None else f"{hue} = {h}"
            ax.errorbar(px[ok], np.array(mean)[ok], yerr=np.array(sd)[ok], color=color, marker="o", markersize=4,
                        capsize=2.5, linewidth=1.0, label=label)
        if logx:
            ax.set_xscale("log")
            _plain_log_ticks(ax, "x")
        if logy:
            ax.set_yscale("log")
            _plain_log_ticks(ax, "y")
        if mark is not None:
            ax.axvline(mark, color="0.4", linestyle="--", linewidth=0.9, label=f"{mark_label} ({mark:g})")
        ax.set_xlabel(xlabel or x)
        ax.set_ylabel(ylabel or y)
        per = frame.groupby([x] + ([hue] if hue else [])).size()
        runs = f"{per.min()}" + (f"-{per.max()}" if per.max() != per.min() else "")
        ax.set_title(f"mean $\\pm$ 1 sd over {runs} run{'' if per.max() == 1 else 's'} per point")
        bad = int((~finite).sum())
        if bad:
            ax.text(0.02, 0.02, f"{bad} of {len(ys)} runs with no finite {y} (left out)", transform=ax.transAxes,
                    fontsize=7, va="bottom")
        if hue is not None or mark is not None:
            ax.legend(frameon=False, fontsize=7)
        fig.tight_layout()
        return fig


def convergence_slopes(frame):
    """Least-squares slopes of log(rel_error) against log(h) per (space, eigen_index), over the
    levels with a positive finite error; NaN with fewer than three such levels."""
    import pandas as pd

    frame = _require_frame(frame, "convergence", ("space", "h", "eigen_index", "rel_error"))
    h = _numeric(frame, "h", "convergence")
    err = _numeric(frame, "rel_error", "convergence")
    if not np.all(np.isfinite(h)) or h.min() <= 0:
        raise ReproInputError("convergence: every mesh size h must be a positive finite number")
    if np.any(err[np.isfinite(err)] < 0):
        raise ReproInputError("convergence: rel_error must be >= 0 (a relative error)")
    rows = []
    for (space, k), sub in frame.assign(_h=h, _e=err).groupby(["space", "eigen_index"], sort=True):
        use = np.isfinite(sub["_e"]) & (sub["_e"] > 0)
        hh, ee = sub["_h"][use].to_numpy(), sub["_e"][use].to_numpy()
        n = int(np.unique(hh).size)
        slope = float(np.polyfit(np.log(hh), np.log(ee), 1)[0]) if n >= 3 else float("nan")
        rows.append({"space": space, "eigen_index": k, "levels": n, "slope": slope})
    return pd.DataFrame(rows, columns=["space", "eigen_index", "levels", "slope"])


def convergence(frame) -> Figure:
    """Observed relative eigenvalue errors against h on log-log axes, one panel per space and one
    line per eigenvalue index, each annotated with its fitted slope (the observed order)."""
    slopes = convergence_slopes(frame)
    h = _numeric(frame, "h", "convergence")
    err = _numeric(frame, "rel_error", "convergence")
    data = frame.assign(_h=h, _e=err)
    spaces = list(dict.fromkeys(slopes["space"]))
    with style():
        fig = new_figure(figsize=(PANEL * len(spaces) + 0.6, 3.3))
        axes = fig.subplots(1, len(spaces), squeeze=False)
        for ax, space in zip(axes[0], spaces):
            sub = slopes[slopes["space"] == space]
            colors = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, len(sub)))
            dropped = 0
            for color, row in zip(colors, sub.itertuples()):
                d = data[(data["space"] == space) & (data["eigen_index"] == row.eigen_index)].sort_values("_h")
                use = np.isfinite(d["_e"]) & (d["_e"] > 0)
                dropped += int((~use).sum())
                hh, ee = d["_h"][use].to_numpy(), d["_e"][use].to_numpy()
                fit = f"slope {row.slope:.2f}" if np.isfinite(row.slope) else f"no fit ({row.levels} levels)"
                ax.loglog(hh, ee, marker="o", markersize=3.5, color=color, label=f"eigenvalue {row.eigen_index}: {fit}")
                if np.isfinite(row.slope):
                    c = np.mean(np.log(ee) - row.slope * np.log(hh))
                    ax.loglog(hh, np.exp(c) * hh ** row.slope, color=color, linestyle=":", linewidth=0.9)
            _plain_log_ticks(ax, "xy")
            ax.set_xlabel("mesh size $h$")
            ax.set_ylabel(r"relative error $|\lambda_h - \lambda| / \lambda$")
            ax.set_title(str(space))
            ax.legend(frameon=False, fontsize=7)
            if dropped:
                ax.text(0.98, 0.02, f"{dropped} zero/non-finite errors not drawn", transform=ax.transAxes,
                        fontsize=7, ha="right", va="bottom")
        fig.tight_layout()
        return fig


__all__ = ["bi1", "l1nonin", "so31", "so32", "brockettint", "l1inin", "s2", "parameter_study", "convergence",
           "convergence_slopes", "figure_provenance", "visible", "VIEW"]
