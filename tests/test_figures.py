"""Tests of the Section V figures (repro.plotting.figures): each figure is drawn from results
loaded back from disk, draws the agents it should (counts, positions, colours), saves as PNG and
PDF with provenance, never runs a solver, and rejects wrong input with a one-line error."""

from __future__ import annotations

import dataclasses
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import PathCollection, PolyCollection  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402

from repro import provenance as prov  # noqa: E402
from repro.errors import ReproInputError  # noqa: E402
from repro.examples.run import SphereCapsTarget  # noqa: E402
from repro.plotting import figures as F  # noqa: E402
from repro.plotting import save  # noqa: E402
from repro.spaces.so3 import push_forward  # noqa: E402

RUNS = (("brockett", 0), ("brockett", 1), ("so3", 0), ("brockett-interacting", 0), ("brockett-interacting", 1),
        ("sphere-interacting", 0))


@pytest.fixture(scope="module")
def results(quick_runs):
    """Quick runs of the four examples, saved and loaded back (figures read results from disk)."""
    return {(name, seed): quick_runs(name, seed) for name, seed in RUNS}


def _fail(*_, **__):
    raise AssertionError("a figure ran a solver")


@pytest.fixture(autouse=True)
def no_solver(results, monkeypatch):
    """Drawing must never run a solver: every solver entry point raises while a test draws."""
    import repro.examples.run as run
    import repro.grid.stepping as stepping
    import repro.particles.hybrid as hybrid
    import repro.particles.sde as sde

    monkeypatch.setattr(sde, "simulate", _fail)
    monkeypatch.setattr(hybrid, "simulate_hybrid", _fail)
    monkeypatch.setattr(stepping, "exp_step", _fail)
    monkeypatch.setattr(run, "run_example", _fail)
    for name in run.RUNNERS:
        monkeypatch.setitem(run.RUNNERS, name, _fail)
    yield
    plt.close("all")


def _points(ax, label: str | None = None) -> list[PathCollection]:
    return [c for c in ax.collections if isinstance(c, PathCollection) and (label is None or c.get_label() == label)]


def _n_points(ax, label: str | None = None) -> int:
    return sum(len(c.get_offsets()) for c in _points(ax, label))


def _panels(fig):
    return [ax for ax in fig.axes if ax.name == "3d"]


def _same_colour(coll, colour) -> bool:
    fc = coll.get_facecolor()
    return len(fc) == 1 and np.allclose(fc[0], to_rgba(colour))


def _check_saved(fig, path, record):
    out = save(fig, path, record)
    assert sorted(p.suffix for p in out) == [".pdf", ".png"]
    for p in out:
        assert p.exists() and p.stat().st_size > 1000
        assert prov.sidecar(p).exists()
        assert prov.read(p)["figure"] == record["figure"]
    png = mpimg.imread(out[[p.suffix for p in out].index(".png")])
    assert png.ndim == 3 and min(png.shape[:2]) > 200
    pdf = out[[p.suffix for p in out].index(".pdf")].read_bytes()
    assert pdf[:5] == b"%PDF-" and b"/CreationDate" not in pdf  # equal figures give equal bytes
    # one tight bounding box crops both formats: the same size in inches, to a pixel at 150 dpi
    box = re.search(rb"/MediaBox \[\s*0 0 ([\d.]+) ([\d.]+)\s*\]", pdf)
    assert box is not None
    inches = np.array([float(box.group(1)), float(box.group(2))]) / 72.0
    np.testing.assert_allclose(np.array(png.shape[1::-1]) / 150.0, inches, atol=1.0 / 150.0)


# ------------------------------------------------------------------ BI1 and brockettint ----

def test_bi1_draws_every_agent_at_each_snapshot(results, tmp_path):
    r = results["brockett", 0]
    fig = F.bi1(r)
    panels = _panels(fig)
    assert len(fig.axes) == len(panels) == 3
    for i, ax in enumerate(panels):
        (coll,) = _points(ax)
        np.testing.assert_array_equal(coll.get_offsets(), r.positions[i][:, :2])
        assert _same_colour(coll, F.RED)
        assert f"t = {r.snapshots[i]:g}" in ax.get_title().replace("$", "")
        assert ax.get_xlim() == (0.0, 100.0) and ax.get_zlim() == (0.0, 100.0)
        # the eight target balls are drawn as wireframes
        assert sum(type(c).__name__ == "Line3DCollection" for c in ax.collections) == 8
    _check_saved(fig, tmp_path / "bi1", F.figure_provenance(r, "BI1", ["brockett-0.npz"]))


def test_brockettint_colours_moving_blue_and_motionless_red(results, tmp_path):
    r = results["brockett-interacting", 0]
    fig = F.brockettint(r)
    panels = _panels(fig)
    assert len(fig.axes) == 3
    for i, ax in enumerate(panels):
        m = r.moving_at[i]
        (mov,), (stop,) = _points(ax, "moving"), _points(ax, "motionless")
        np.testing.assert_array_equal(mov.get_offsets(), r.positions[i][m][:, :2])
        np.testing.assert_array_equal(stop.get_offsets(), r.positions[i][~m][:, :2])
        assert _n_points(ax) == r.positions.shape[1]
        if len(mov.get_offsets()):
            assert _same_colour(mov, F.BLUE)
        if len(stop.get_offsets()):
            assert _same_colour(stop, F.RED)
        assert f"{int(m.sum()):,} moving" in ax.get_title()
    _check_saved(fig, tmp_path / "brockettint", F.figure_provenance(r, "brockettint"))


def test_snapshot_selection(results):
    r = results["brockett", 0]
    fig = F.bi1(r, times=[100.0])
    (ax,) = fig.axes
    np.testing.assert_array_equal(_points(ax)[0].get_offsets(), r.positions[-1][:, :2])
    with pytest.raises(ReproInputError, match="no snapshot at t = 50"):
        F.bi1(r, times=[50.0])


# ------------------------------------------------------------------ sphere figures ----

def test_visible_hemisphere_faces_the_camera():
    """The hemisphere drawn is the one mplot3d puts in front: +v is nearer the camera than -v."""
    fig = plt.figure()
    ax = F._axes3d(fig, 1, 0)
    ax.set_xlim(-1, 1), ax.set_ylim(-1, 1), ax.set_zlim(-1, 1)
    fig.canvas.draw()
    e, a = np.radians(F.VIEW)
    v = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    near = proj3d.proj_transform(*v, ax.get_proj())
    far = proj3d.proj_transform(*(-v), ax.get_proj())
    assert near[2] < far[2]  # smaller depth is drawn last (nearer)
    assert np.hypot(near[0], near[1]) < 1e-9  # +v projects to the centre of the disk
    assert F.visible(v[None])[0] and not F.visible(-v[None])[0]


@pytest.mark.parametrize("fn, e, j", [(F.so31, (0.0, -1.0, 0.0), 1), (F.so32, (0.0, 0.0, 1.0), 2)])
def test_so3_figures_draw_the_visible_images_over_the_floored_marginal(results, tmp_path, fn, e, j):
    r = results["so3", 0]
    floor = r.extra["target_floor"]
    fig = fn(r)
    panels = _panels(fig)
    assert len(panels) == 3 and len(fig.axes) == 4  # three spheres and a colour bar
    e_, a_ = np.radians(F.VIEW)
    v = np.array([np.cos(e_) * np.cos(a_), np.cos(e_) * np.sin(a_), np.sin(e_)])
    for i, ax in enumerate(panels):
        n = push_forward(r.positions[i], e)
        front = n @ v > 0
        (coll,) = _points(ax)
        assert len(coll.get_offsets()) == int(front.sum())
        np.testing.assert_allclose(coll.get_offsets(), F.LIFT * n[front][:, :2], rtol=0, atol=1e-12)
        assert _same_colour(coll, F.RED)
        assert f"{int(front.sum()):,} of {r.positions.shape[1]:,} agents in view" in ax.get_title()
    cbar = fig.axes[-1]
    lo, hi = cbar.get_ylim()
    np.testing.assert_allclose([lo, hi], [(0.5 + floor) / (1 + floor), (2 + floor) / (1 + floor)], rtol=1e-12)
    assert f"{floor:g}" in fig.get_suptitle()
    _check_saved(fig, tmp_path / fn.__name__, F.figure_provenance(r, fn.__name__.upper()))


def test_s2_draws_moving_white_and_motionless_red(results, tmp_path):
    r = results["sphere-interacting", 0]
    fig = F.s2(r)
    panels = _panels(fig)
    assert len(panels) == 3 and len(fig.axes) == 4
    for i, ax in enumerate(panels):
        x = r.positions[i]
        front, m = F.visible(x), r.moving_at[i]
        (mov,), (stop,) = _points(ax, "moving"), _points(ax, "motionless")
        np.testing.assert_allclose(mov.get_offsets(), F.LIFT * x[front & m][:, :2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(stop.get_offsets(), F.LIFT * x[front & ~m][:, :2], rtol=0, atol=1e-12)
        if len(mov.get_offsets()):
            assert _same_colour(mov, F.WHITE)
        if len(stop.get_offsets()):
            assert _same_colour(stop, F.RED)
    c = SphereCapsTarget()(np.array([[1.0, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(fig.axes[-1].get_ylim(), (0.0, c), rtol=1e-12)
    _check_saved(fig, tmp_path / "s2", F.figure_provenance(r, "S2"))


# ------------------------------------------------------------------ L1 curves ----

def _line(ax, prefix: str):
    (line,) = [ln for ln in ax.get_lines() if str(ln.get_label()).startswith(prefix)]
    return line


def test_l1nonin_mean_band_floor_and_grid(results, tmp_path):
    rs = [results["brockett", 0], results["brockett", 1]]
    grid = (rs[0].times, 0.5 * rs[0].l1 + 0.01)
    fig = F.l1nonin(rs, grid=grid)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    mean = _line(ax, "agents")
    np.testing.assert_array_equal(mean.get_xdata(), rs[0].times)
    np.testing.assert_allclose(mean.get_ydata(), (rs[0].l1 + rs[1].l1) / 2, rtol=1e-15)
    floor = _line(ax, "sampling floor, N i.i.d. draws")
    np.testing.assert_allclose(floor.get_ydata(), rs[0].l1_floor, rtol=1e-15)
    np.testing.assert_allclose(_line(ax, "grid").get_ydata(), grid[1], rtol=1e-15)
    (band,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    verts = band.get_paths()[0].vertices
    assert verts[:, 1].max() == pytest.approx(max(rs[0].l1.max(), rs[1].l1.max()))
    assert "(s)" in ax.get_xlabel()
    _check_saved(fig, tmp_path / "l1nonin", F.figure_provenance(rs, "L1nonin"))
    # one seed: the curve itself, no band
    fig = F.l1nonin(rs[0])
    np.testing.assert_array_equal(_line(fig.axes[0], "agents").get_ydata(), rs[0].l1)
    assert not [c for c in fig.axes[0].collections if isinstance(c, PolyCollection)]


def test_l1inin_l1_of_motionless_agents_and_moving_count(results, tmp_path):
    rs = [results["brockett-interacting", 0], results["brockett-interacting", 1]]
    fig = F.l1inin(rs)
    ax, bx = fig.axes
    np.testing.assert_allclose(_line(ax, "motionless").get_ydata(), (rs[0].l1 + rs[1].l1) / 2, rtol=1e-15)
    np.testing.assert_allclose(_line(ax, "sampling floor").get_ydata(), rs[0].l1_floor, rtol=1e-15)
    moving = _line(bx, "moving agents")
    np.testing.assert_allclose(moving.get_ydata(), (rs[0].moving + rs[1].moving) / 2, rtol=1e-15)
    assert f"{(rs[0].moving[-1] + rs[1].moving[-1]) / 2:.4g} at t = 100 s" in moving.get_label()
    _check_saved(fig, tmp_path / "l1inin", F.figure_provenance(rs, "L1inin"))
    # the same figure for the S^2 example (one seed: the curves themselves, no band)
    r = results["sphere-interacting", 0]
    fig = F.l1inin(r)
    ax, bx = fig.axes
    np.testing.assert_array_equal(_line(ax, "motionless").get_ydata(), r.l1)
    np.testing.assert_array_equal(_line(bx, "moving agents").get_ydata(), r.moving)
    assert not [c for a in fig.axes for c in a.collections if isinstance(c, PolyCollection)]
    assert "S^2" in fig.get_suptitle()


# ------------------------------------------------------------------ sweeps and convergence ----

def _sweep_frame() -> pd.DataFrame:
    rows = []
    for k in (10.0, 100.0, 500.0):
        for eps in (2.0, 5.0):
            for seed in range(3):
                rows.append({"k": k, "eps": eps, "seed": seed, "moving_at_100": 1000 / k + eps + seed,
                             "time_to_converge": np.inf if (k == 10.0 and seed == 0) else 100 / np.sqrt(k) + seed})
    return pd.DataFrame(rows)


def test_parameter_study_means_and_sd(tmp_path):
    frame = _sweep_frame()
    fig = F.parameter_study(frame, "k", "moving_at_100", hue="eps", logx=True)
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and len(ax.containers) == 2
    for cont, eps in zip(ax.containers, (2.0, 5.0)):
        line = cont.lines[0]
        sub = frame[frame.eps == eps].groupby("k")["moving_at_100"]
        np.testing.assert_allclose(line.get_ydata(), sub.mean().to_numpy(), rtol=1e-14)
        # error bars: mean +- sample sd (the dodge moves x only)
        seg = cont.lines[2][0].get_segments()
        half = np.array([abs(s[1, 1] - s[0, 1]) / 2 for s in seg])
        np.testing.assert_allclose(half, sub.std(ddof=1).to_numpy(), rtol=1e-12)
        np.testing.assert_allclose(line.get_xdata(), [10, 100, 500], rtol=0.1)
    _check_saved(fig, tmp_path / "sweep", {"figure": "k sweep"})


def test_parameter_study_leaves_out_nonfinite_runs_and_says_so():
    frame = _sweep_frame()
    fig = F.parameter_study(frame[frame.eps == 2.0], "k", "time_to_converge")
    (ax,) = fig.axes
    y = ax.containers[0].lines[0].get_ydata()
    assert y[0] == pytest.approx(np.mean([100 / np.sqrt(10) + s for s in (1, 2)]))
    assert any("1 of 9 runs with no finite time_to_converge" in t.get_text() for t in ax.texts)


def _convergence_frame() -> pd.DataFrame:
    rows = []
    for h in (0.4, 0.2, 0.1, 0.05):
        rows += [{"space": "sphere", "h": h, "eigen_index": 1, "rel_error": 0.3 * h**2},
                 {"space": "sphere", "h": h, "eigen_index": 2, "rel_error": 0.7 * h},
                 {"space": "so3", "h": h, "eigen_index": 1, "rel_error": 2.0 * h**1.5}]
    rows += [{"space": "so3", "h": h, "eigen_index": 2, "rel_error": h} for h in (0.4, 0.2)]
    return pd.DataFrame(rows)


def test_convergence_slopes_and_figure(tmp_path):
    frame = _convergence_frame()
    s = F.convergence_slopes(frame).set_index(["space", "eigen_index"])["slope"]
    assert s["sphere", 1] == pytest.approx(2.0, rel=1e-12)
    assert s["sphere", 2] == pytest.approx(1.0, rel=1e-12)
    assert s["so3", 1] == pytest.approx(1.5, rel=1e-12)
    assert np.isnan(s["so3", 2])  # two levels: no fitted order
    fig = F.convergence(frame)
    assert len(fig.axes) == 2
    for ax in fig.axes:
        assert ax.get_xscale() == ax.get_yscale() == "log"
    labels = [t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts()]
    assert "eigenvalue 1: slope 2.00" in labels and "eigenvalue 1: slope 1.50" in labels
    assert "eigenvalue 2: no fit (2 levels)" in labels
    _check_saved(fig, tmp_path / "convergence", {"figure": "convergence"})


# ------------------------------------------------------------------ bad input ----

def _one_line(exc_info) -> None:
    assert "\n" not in str(exc_info.value) and str(exc_info.value)


@pytest.mark.parametrize("fn, key", [
    (F.bi1, ("so3", 0)), (F.bi1, ("brockett-interacting", 0)), (F.brockettint, ("brockett", 0)),
    (F.so31, ("brockett", 0)), (F.so32, ("sphere-interacting", 0)), (F.s2, ("brockett-interacting", 0)),
    (F.l1nonin, ("so3", 0)), (F.l1inin, ("brockett", 0))])
def test_wrong_example_is_rejected(results, fn, key):
    with pytest.raises(ReproInputError, match="draws the") as exc:
        fn(results[key])
    _one_line(exc)


@pytest.mark.parametrize("fn", [F.bi1, F.so31, F.so32, F.brockettint, F.s2, F.l1nonin, F.l1inin])
def test_non_result_is_rejected(fn):
    with pytest.raises(ReproInputError, match="ExampleResult") as exc:
        fn({"name": "brockett"})
    _one_line(exc)


def test_malformed_results_are_rejected(results):
    r = results["so3", 0]
    with pytest.raises(ReproInputError, match="target_floor") as exc:
        F.so31(dataclasses.replace(r, extra={}))
    _one_line(exc)
    b = results["brockett", 0]
    with pytest.raises(ReproInputError, match="positions") as exc:
        F.bi1(dataclasses.replace(b, positions=b.positions[:, :, :2]))
    _one_line(exc)
    i = results["brockett-interacting", 0]
    with pytest.raises(ReproInputError, match="moving_at") as exc:
        F.brockettint(dataclasses.replace(i, moving_at=None))
    _one_line(exc)
    other = dataclasses.replace(results["brockett", 1], config={**b.config, "n_agents": 7})
    with pytest.raises(ReproInputError, match="seeds of one configuration") as exc:
        F.l1nonin([b, other])
    _one_line(exc)
    with pytest.raises(ReproInputError, match="grid") as exc:
        F.l1nonin(b, grid=(b.times, b.l1[:-1]))
    _one_line(exc)
    with pytest.raises(ReproInputError, match="at least one") as exc:
        F.l1inin([])
    _one_line(exc)


def test_bad_frames_are_rejected():
    frame = _sweep_frame()
    cases = [(lambda: F.parameter_study(frame.to_dict(), "k", "moving_at_100"), "DataFrame"),
             (lambda: F.parameter_study(frame, "k", "nope"), "no column"),
             (lambda: F.parameter_study(frame.assign(k=0.0), "k", "moving_at_100", logx=True), "logx"),
             (lambda: F.parameter_study(frame.assign(eps=np.nan), "k", "moving_at_100", hue="eps"), "missing"),
             (lambda: F.convergence(frame), "no column"),
             (lambda: F.convergence(_convergence_frame().assign(rel_error=-1.0)), ">= 0"),
             (lambda: F.convergence(_convergence_frame().assign(h=0.0)), "positive")]
    for call, match in cases:
        with pytest.raises(ReproInputError, match=match) as exc:
            call()
        _one_line(exc)


def test_sphere_surface_colours_each_face_by_the_density_at_it():
    """Each face of the S^2 surface carries the colour of the density at that face (a two-colour
    map, so the shading cannot blur which colour a face has); faces next to the cap's edge are
    left out."""
    from matplotlib.colors import ListedColormap, Normalize
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    F._sphere_surface(ax, lambda c: (c[:, 2] > 0.5).astype(float), Normalize(0.0, 1.0),
                      ListedColormap(["red", "blue"]))
    (coll,) = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
    # the faces and their colours in the order they were given (get_facecolor is in depth order)
    centres = coll._faces.mean(axis=1)
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    rgba = coll._facecolor3d
    assert len(rgba) == len(centres) > 1000
    clear = np.abs(centres[:, 2] - 0.5) > 0.05
    cap = centres[:, 2] > 0.5
    assert (cap & clear).sum() > 100 and (~cap & clear).sum() > 100
    assert np.all(rgba[cap & clear, 2] > 0.5) and np.all(rgba[cap & clear, 0] == 0)
    assert np.all(rgba[~cap & clear, 0] > 0.5) and np.all(rgba[~cap & clear, 2] == 0)
    plt.close(fig)
