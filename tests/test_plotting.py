"""Tests of traj4d.plotting: what the figures contain, drawn headless (Agg)."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from traj4d import plotting  # noqa: E402
from traj4d.expressions import parse_expression  # noqa: E402
from traj4d.geometry.kinds import obstacle_at  # noqa: E402
from traj4d.geometry.motion import Constant, ObstacleSpec, TimeExpression  # noqa: E402
from traj4d.plotting import layout, snapshots  # noqa: E402
from traj4d.result import Result  # noqa: E402
from traj4d.scenario import (  # noqa: E402
    Cost,
    Goal,
    Grid,
    Scenario,
    SearchSettings,
    Space,
    Start,
)
from traj4d.trajectory import Trajectory  # noqa: E402
from traj4d.vehicle import SpeedField, VehicleLimits  # noqa: E402

# ----------------------------------------------------------------------------- factories


def _tf(v):
    if isinstance(v, str):
        return TimeExpression(parse_expression(v, ("t",)))
    return Constant(float(v))


def spec(kind, name, anchor, dims, angles=(0, 0, 0), mesh=None) -> ObstacleSpec:
    return ObstacleSpec(
        kind=kind,
        name=name,
        anchor=tuple(_tf(a) for a in anchor),
        dims=tuple(_tf(d) for d in dims),
        angles=tuple(_tf(a) for a in angles),
        mesh=mesh,
    )


def fig12_obstacles(moving: bool = True) -> tuple[ObstacleSpec, ...]:
    """The obstacles of the paper's Fig. 12 (docs/scenario-format.md units: ft, radians)."""
    obs = [
        spec("ellipsoid", "E1", (2000, 0, 0), (200, 1000, 200)),
        spec("ellipsoid", "E2-dome", (3000, 100, 250), (500, 500, 200)),
        spec("ellipsoid", "E3", (7000, 0, 0), (600, 600, 500)),
        spec("ellipsoid", "E4", (8000, -1000, 300), (400, 400, 400)),
        spec("cuboid", "Cu", (5000, -1000, 250), (500, 1200, 1000), (0, 0, math.pi / 4)),
        spec("cylinder", "Cy-stadium", (3000, 100, 0), (500, 500, 250)),
    ]
    if moving:
        obs.append(spec("ellipsoid", "mover", (9500, "-1000 + 10*t", 0), (300, 300, 300)))
    return tuple(obs)


def make_scenario(obstacles=None, name="paper-fig12") -> Scenario:
    vehicle = VehicleLimits(
        v_min=SpeedField.of(0.0),
        v_max=SpeedField.of(100.0),
        a_min=-3.2174,
        a_max=3.2174,
        yaw_rate_max=math.radians(40),
        climb_rate_max=20.0,
        max_path_angle=math.radians(50),
        max_heading_change=math.radians(30),
    )
    return Scenario(
        name=name,
        source="<test>",
        units="ft",
        g=32.174,
        vehicle=vehicle,
        start=Start(0.0, 0.0, 250.0, 60.0),
        goal=Goal(10000.0, 0.0, 250.0),
        space=Space(10000.0, 2500.0, 2500.0),
        grid=Grid(30, 30, 30, 200, 200.0, 3),
        cost=Cost(0.5, 0.5),
        search=SearchSettings(weight=100.0),
        obstacles=fig12_obstacles() if obstacles is None else tuple(obstacles),
    )


def _traj(points, speeds) -> Trajectory:
    """A path through ``points`` with eq. 57 times."""
    return Trajectory.from_path(points, speeds)


def make_coarse() -> Trajectory:
    pts = [
        (0, 0, 250), (1000, 500, 330), (2000, 1150, 420), (3333, 1250, 500),
        (4667, 750, 420), (6000, 600, 330), (7333, 750, 250), (8667, 350, 250),
        (10000, 0, 250),
    ]  # fmt: skip
    v = [60, 70, 80, 90, 95, 95, 90, 85, 80]
    return _traj(pts, v)


def make_refined(coarse: Trajectory) -> Trajectory:
    """A denser trajectory through the coarse one (interpolated, <= 1 s apart)."""
    tt = np.linspace(0.0, coarse.duration, int(math.ceil(coarse.duration)) + 1)
    p = coarse.position_at(tt)
    v = np.interp(tt, coarse.t, coarse.v)
    return _traj(p, v)


def make_result(refined: bool = True, status: str = "ok") -> Result:
    coarse = make_coarse()
    ref = make_refined(coarse) if refined else Trajectory.empty()
    metrics = {
        "coarse": coarse.metrics(0.5, 0.5),
        "refined": ref.metrics(0.5, 0.5) if refined else {"distance": 0, "time": 0, "cost": 0},
    }
    return Result("paper-fig12", status, "", coarse, ref, metrics)


# ----------------------------------------------------------------------------- helpers


def axes_by_label(fig):
    return {ax.get_label(): ax for ax in fig.axes}


def lines_by_gid(ax, gid):
    return [ln for ln in ax.get_lines() if ln.get_gid() == gid]


def collections_with_prefix(ax, prefix):
    return [c for c in ax.collections if (c.get_gid() or "").startswith(prefix)]


def legend_labels(ax):
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


@pytest.fixture(autouse=True)
def _close_nothing_leaks():
    """plotting never registers figures with pyplot."""
    import matplotlib.pyplot as plt

    before = len(plt.get_fignums())
    yield
    assert len(plt.get_fignums()) == before


# ----------------------------------------------------------------------------- import


def test_module_import_does_not_import_matplotlib():
    code = (
        "import sys; import traj4d.plotting; "
        "bad = [m for m in sys.modules if m == 'matplotlib' or m.startswith('matplotlib.')]; "
        "print(len(bad)); sys.exit(1 if bad else 0)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


# ----------------------------------------------------------------------------- geometry


def test_rotation_matrix_is_eq_2_to_5():
    phi, theta, psi = 0.3, -0.4, 0.9
    r = plotting.rotation_matrix(phi, theta, psi)
    assert np.allclose(r @ r.T, np.eye(3))
    assert np.isclose(np.linalg.det(r), 1.0)
    # psi alone: a negative rotation about h (heading clockwise from north)
    rp = plotting.rotation_matrix(0, 0, psi)
    assert np.allclose(
        rp, [[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]]
    )


def test_rotation_matches_geometry_frames_when_present():
    frames = pytest.importorskip("traj4d.geometry.frames")
    if not hasattr(frames, "rotation"):
        pytest.skip("frames.rotation not there yet")
    assert np.allclose(frames.rotation(0.3, -0.4, 0.9), plotting.rotation_matrix(0.3, -0.4, 0.9))


def _inside_principal(kind, local, dims):
    X, Y, H = local.T
    tol = 1e-6
    if kind == "ellipsoid":
        a, b, c = dims
        return X**2 / a**2 + Y**2 / b**2 + H**2 / c**2 <= 1 + tol
    if kind == "cuboid":
        a, b, c = dims
        return (abs(X) <= a / 2 + tol) & (abs(Y) <= b / 2 + tol) & (abs(H) <= c / 2 + tol)
    if kind == "cylinder":
        rb, rt, L = dims
        r = rb - (rb - rt) * H / L
        return (X**2 + Y**2 <= r**2 * (1 + tol) + tol) & (H >= -tol) & (H <= L + tol)
    raise AssertionError(kind)


@pytest.mark.parametrize(
    "kind, anchor, dims, angles",
    [
        ("ellipsoid", (100, -50, 300), (200, 400, 100), (0.2, 0.3, 0.7)),
        ("cuboid", (5000, -1000, 250), (500, 1200, 1000), (0, 0, math.pi / 4)),
        ("cylinder", (3000, 100, 0), (500, 200, 250), (0.3, -0.2, 0)),
    ],
)
def test_surface_vertices_lie_on_the_obstacle(kind, anchor, dims, angles):
    """Vertices mapped back with X = R (p - c) are on the boundary of eq. 6, 7, 9."""
    surf = plotting.obstacle_surface(spec(kind, "o", anchor, dims, angles), 0.0)
    r = plotting.rotation_matrix(*angles)
    local = (surf.vertices - np.asarray(anchor, float)) @ r.T
    assert np.all(_inside_principal(kind, local, dims))
    # and reach the extent of the shape along each principal axis
    ext = np.abs(local).max(axis=0)
    if kind == "ellipsoid":
        assert np.allclose(ext, dims, rtol=0.05)
    if kind == "cuboid":
        assert np.allclose(ext, np.asarray(dims) / 2)


@pytest.mark.parametrize(
    "kind, anchor, dims, angles",
    [
        ("ellipsoid", (100, -50, 300), (200, 400, 100), (0.2, 0.3, 0.7)),
        ("cuboid", (5000, -1000, 250), (500, 1200, 1000), (0.1, -0.3, math.pi / 4)),
        ("cylinder", (3000, 100, 0), (500, 200, 250), (0.3, -0.2, 0)),
        ("pyramid", (6000, 500, 0), (400, 300, 300), (0.2, 0.1, 0.6)),
    ],
)
def test_surface_agrees_with_the_geometry_primitives(kind, anchor, dims, angles):
    """Drawn vertices pulled 2 % inward are inside ``obstacle_at``, pushed out are outside."""
    o = spec(kind, "o", anchor, dims, angles)
    prim = obstacle_at(o, 0.0)
    v = plotting.obstacle_surface(o, 0.0).vertices
    c = v.mean(axis=0)
    assert np.all(prim.contains(c + 0.98 * (v - c)))
    assert not np.any(prim.contains(c + 1.02 * (v - c)))


def test_cuboid_psi_45_footprint_is_a_turned_rectangle():
    surf = plotting.obstacle_surface(fig12_obstacles()[4], 0.0)
    hull = surf.footprint()[0]
    assert hull.shape == (4, 2)
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    # world = anchor + R.T @ local: the local corner (a/2, b/2) lands at
    expect = np.array([5000, -1000]) + np.array([[c, s], [-s, c]]) @ [250, 600]
    assert np.min(np.linalg.norm(hull - expect, axis=1)) < 1e-6


def test_pyramid_surface_has_base_and_apex():
    surf = plotting.obstacle_surface(spec("pyramid", "P", (6000, 500, 0), (400, 300, 300)), 0.0)
    v = surf.vertices
    assert np.isclose(v[:, 2].max(), 300) and np.isclose(v[:, 2].min(), 0)
    assert np.allclose(np.ptp(v[:, :2], axis=0), [400, 300])
    assert len(surf.polygons) == 5


def test_mesh_surface_uses_scale_rotation_translation():
    class FakeMesh:
        vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
        faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])

    s = spec("mesh", "M", (10, 20, 0), (2,), (0, 0, math.pi / 2), mesh=FakeMesh())
    surf = plotting.obstacle_surface(s, 0.0)
    assert len(surf.polygons) == 4 and not surf.convex
    r = plotting.rotation_matrix(0, 0, math.pi / 2)
    expect = np.array([10, 20, 0]) + (2 * FakeMesh.vertices) @ r
    assert np.allclose(surf.polygons[1], expect[[0, 1, 3]])


def test_mesh_obstacle_in_a_figure_gives_face_footprints():
    class FakeMesh:
        vertices = np.array([[0, 0, 0], [400, 0, 0], [0, 400, 0], [0, 0, 600]], float)
        faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])

    tower = spec("mesh", "tower", (4000, 800, 0), (1,), mesh=FakeMesh())
    fig = plotting.plot_result(make_result(), make_scenario([tower]))
    axes = axes_by_label(fig)
    (coll,) = collections_with_prefix(axes["top"], "obstacle:tower")
    assert len(coll.get_paths()) == 4  # one projected face each, not a hull
    assert len(collections_with_prefix(axes["3d"], "obstacle:tower")) == 1


def test_moving_obstacle_surface_follows_its_expression():
    mover = fig12_obstacles()[-1]
    for t in (0.0, 50.0, 133.0):
        c = plotting.obstacle_surface(mover, t).vertices.mean(axis=0)
        assert np.allclose(c[:2], [9500, -1000 + 10 * t], atol=1e-6)


def test_snapshot_times_spread_over_flight():
    res, scen = make_result(), make_scenario()
    times = plotting.snapshot_times(res, scen)
    assert np.allclose(times, np.linspace(0, res.refined.duration, 4))
    assert plotting.snapshot_times(res, make_scenario(fig12_obstacles(moving=False))).size == 0
    assert plotting.snapshot_times(res, None).size == 0


# ----------------------------------------------------------------------------- plot_result


@pytest.fixture(scope="module")
def full_figure():
    res, scen = make_result(), make_scenario()
    return res, scen, plotting.plot_result(res, scen)


def test_result_figure_has_four_labelled_axes(full_figure):
    from matplotlib.figure import Figure

    _, _, fig = full_figure
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    axes = axes_by_label(fig)
    assert set(axes) == {"3d", "top", "altitude", "speed"}
    assert axes["3d"].name == "3d"


def test_coarse_and_refined_lines_carry_the_trajectory_data(full_figure):
    res, _, fig = full_figure
    axes = axes_by_label(fig)
    for gid, traj in (("coarse", res.coarse), ("refined", res.refined)):
        (top,) = lines_by_gid(axes["top"], gid)
        assert np.allclose(top.get_xdata(), traj.x) and np.allclose(top.get_ydata(), traj.y)
        (alt,) = lines_by_gid(axes["altitude"], gid)
        assert np.allclose(alt.get_xdata(), traj.t) and np.allclose(alt.get_ydata(), traj.h)
        (spd,) = lines_by_gid(axes["speed"], gid)
        assert np.allclose(spd.get_xdata(), traj.t) and np.allclose(spd.get_ydata(), traj.v)
        (l3,) = lines_by_gid(axes["3d"], gid)
        x, y, z = l3.get_data_3d()
        assert np.allclose(x, traj.x) and np.allclose(y, traj.y) and np.allclose(z, traj.h)


def test_coarse_and_refined_styles_differ(full_figure):
    _, _, fig = full_figure
    top = axes_by_label(fig)["top"]
    (c,) = lines_by_gid(top, "coarse")
    (r,) = lines_by_gid(top, "refined")
    assert c.get_linestyle() == "--" and c.get_marker() == "o"
    assert r.get_linestyle() == "-" and r.get_marker() in ("None", "", None)
    assert c.get_color() != r.get_color()


def test_legend_names_paths_and_endpoints(full_figure):
    _, _, fig = full_figure
    labels = legend_labels(axes_by_label(fig)["top"])
    for want in (plotting.LABEL_COARSE, plotting.LABEL_REFINED, "start", "goal"):
        assert want in labels
    assert plotting.LABEL_COARSE in legend_labels(axes_by_label(fig)["altitude"])


def test_start_and_goal_marked_at_scenario_points(full_figure):
    _, scen, fig = full_figure
    top = axes_by_label(fig)["top"]
    (s,) = lines_by_gid(top, "start")
    (g,) = lines_by_gid(top, "goal")
    assert (s.get_xdata()[0], s.get_ydata()[0]) == (scen.start.x, scen.start.y)
    assert (g.get_xdata()[0], g.get_ydata()[0]) == (scen.goal.x, scen.goal.y)


def test_static_obstacles_give_collections_in_both_views(full_figure):
    _, scen, fig = full_figure
    axes = axes_by_label(fig)
    static = [o.name for o in scen.obstacles if o.is_static]
    for name in static:
        assert len(collections_with_prefix(axes["3d"], f"obstacle:{name}")) == 1
        assert len(collections_with_prefix(axes["top"], f"obstacle:{name}")) == 1


def test_moving_obstacle_drawn_at_each_snapshot_time_with_labels(full_figure):
    res, _, fig = full_figure
    axes = axes_by_label(fig)
    times = plotting.snapshot_times(res, make_scenario())
    k = len(times)
    assert k == 4
    for ax in (axes["3d"], axes["top"]):
        assert len(collections_with_prefix(ax, "snapshot:mover:")) == k
    top = axes["top"]
    obstacle_labels = [t for t in top.texts if (t.get_gid() or "").startswith("snapshot-label:")]
    vehicle_labels = [t for t in top.texts if (t.get_gid() or "").startswith("vehicle-label:")]
    assert len(obstacle_labels) == k and len(vehicle_labels) == k
    for t, text in zip(times, vehicle_labels, strict=True):
        assert text.get_text() == f"t = {snapshots.fmt_t(t)}"
    # the vehicle's markers sit at Trajectory.position_at(times)
    pos = res.best.position_at(times)
    markers = [ln for ln in top.get_lines() if (ln.get_gid() or "").startswith("vehicle:")]
    assert len(markers) == k
    got = np.array([[m.get_xdata()[0], m.get_ydata()[0]] for m in markers])
    assert np.allclose(got, pos[:, :2])


def test_snapshot_footprint_is_at_the_obstacle_position_then(full_figure):
    res, _, fig = full_figure
    top = axes_by_label(fig)["top"]
    times = plotting.snapshot_times(res, make_scenario())
    for t in times:
        (coll,) = collections_with_prefix(top, f"snapshot:mover:t={t:g}")
        centre = coll.get_paths()[0].vertices[:-1].mean(axis=0)
        assert np.allclose(centre, [9500, -1000 + 10 * t], atol=30)


def test_explicit_times_give_that_many_snapshots():
    res, scen = make_result(), make_scenario()
    fig = plotting.plot_result(res, scen, times=[0.0, 40.0, 80.0])
    top = axes_by_label(fig)["top"]
    assert len(collections_with_prefix(top, "snapshot:mover:")) == 3
    assert len([t for t in top.texts if (t.get_gid() or "").startswith("vehicle-label:")]) == 3


def test_title_has_name_status_time_distance_cost(full_figure):
    res, _, fig = full_figure
    title = fig.get_suptitle()
    assert "paper-fig12" in title and "ok" in title
    m = res.metrics["refined"]
    assert f"{m['time']:.1f} s" in title
    assert f"{m['distance']:,.0f}" in title
    assert f"{m['cost']:,.1f}" in title


def test_top_view_has_equal_aspect(full_figure):
    _, _, fig = full_figure
    assert axes_by_label(fig)["top"].get_aspect() == 1.0


def test_speed_panel_shows_the_speed_limit(full_figure):
    res, _, fig = full_figure
    (vmax,) = lines_by_gid(axes_by_label(fig)["speed"], "v max")
    assert np.allclose(vmax.get_ydata(), 100.0)
    # a speed field (eq. 80) is drawn along the flown path
    field = SpeedField.of(parse_expression("100 + 200 * abs(2 * y / 2500)", ("x", "y", "h")))
    base = make_scenario()
    scen = dataclasses.replace(base, vehicle=dataclasses.replace(base.vehicle, v_max=field))
    fig2 = plotting.plot_result(res, scen)
    (line,) = lines_by_gid(axes_by_label(fig2)["speed"], "v max")
    assert np.allclose(line.get_xdata(), res.best.t)
    assert np.allclose(line.get_ydata(), 100 + 200 * np.abs(2 * res.best.y / 2500))


def test_empty_refined_gives_no_refined_line():
    res = make_result(refined=False, status="refine_failed")
    fig = plotting.plot_result(res, make_scenario())
    for ax in fig.axes:
        assert lines_by_gid(ax, "refined") == []
    top = axes_by_label(fig)["top"]
    assert len(lines_by_gid(top, "coarse")) == 1
    assert plotting.LABEL_REFINED not in legend_labels(top)
    assert "refine_failed" in fig.get_suptitle()


def test_without_scenario_paths_only():
    res = make_result()
    fig = plotting.plot_result(res)
    axes = axes_by_label(fig)
    assert len(fig.axes) == 4
    for ax in fig.axes:
        assert not collections_with_prefix(ax, "obstacle:")
        assert not collections_with_prefix(ax, "snapshot:")
    assert len(lines_by_gid(axes["top"], "coarse")) == 1
    assert len(lines_by_gid(axes["top"], "refined")) == 1
    (s,) = lines_by_gid(axes["top"], "start")
    assert s.get_xdata()[0] == res.best.x[0]
    assert "paper-fig12" in fig.get_suptitle()


def test_no_trajectory_at_all_still_draws():
    res = Result("paper-fig12", "no_path", "search exhausted")
    fig = plotting.plot_result(res, make_scenario())
    top = axes_by_label(fig)["top"]
    assert lines_by_gid(top, "coarse") == [] and lines_by_gid(top, "refined") == []
    assert collections_with_prefix(top, "obstacle:")
    assert "no trajectory" in fig.get_suptitle()
    fig.canvas.draw()


def test_figure_renders_to_png(tmp_path):
    fig = plotting.plot_result(make_result(), make_scenario())
    out = tmp_path / "r.png"
    fig.savefig(out, dpi=60)
    assert out.stat().st_size > 10_000


def test_ten_obstacles_draw(tmp_path):
    obs = list(fig12_obstacles())
    obs += [
        spec("pyramid", "P", (6000, 900, 0), (400, 400, 300)),
        spec("cylinder", "cone", (1000, -800, 0), (300, 0, 600)),
        spec("ellipsoid", "E5", (4000, 900, 200), (300, 200, 150), (0.2, 0.1, 0.5)),
    ]
    assert len(obs) == 10
    res, scen = make_result(), make_scenario(obs)
    fig = plotting.plot_result(res, scen)  # how fast: bench/plot.py
    fig.savefig(tmp_path / "ten.png", dpi=80)
    assert (tmp_path / "ten.png").stat().st_size > 10_000


# ----------------------------------------------------------------------------- plot_scenario


def test_plot_scenario_contents():
    scen = make_scenario()
    fig = plotting.plot_scenario(scen)
    axes = axes_by_label(fig)
    assert set(axes) == {"3d", "top"}
    top = axes["top"]
    for o in scen.obstacles:
        if o.is_static:
            assert len(collections_with_prefix(top, f"obstacle:{o.name}")) == 1
    assert len(collections_with_prefix(top, "snapshot:mover:")) == 4
    (space,) = lines_by_gid(top, "space")
    xy = np.column_stack([space.get_xdata(), space.get_ydata()])
    assert np.allclose(xy.min(axis=0), [0, -1250]) and np.allclose(xy.max(axis=0), [10000, 1250])
    labels = legend_labels(top)
    assert "start" in labels and "goal" in labels
    assert "paper-fig12" in fig.get_suptitle()


def test_search_rectangle_follows_start_goal_direction():
    base = make_scenario(fig12_obstacles(moving=False))
    scen = dataclasses.replace(
        base, goal=Goal(3000.0, 4000.0, 250.0), space=Space(5000.0, 1000.0, 1000.0)
    )
    c = layout.space_corners(scen)
    assert np.allclose(c[0], [400, -300]) and np.allclose(c[1], [3400, 3700])


def test_load_scenario_fig12_when_available():
    scenario_mod = pytest.importorskip("traj4d.scenario")
    load = getattr(scenario_mod, "load_scenario", None)
    if load is None:
        pytest.skip("load_scenario not written yet")
    scen = load("paper-fig12")
    fig = plotting.plot_result(make_result(), scen)
    top = axes_by_label(fig)["top"]
    assert len(collections_with_prefix(top, "snapshot:mover:")) == 4
    assert len(collections_with_prefix(top, "obstacle:")) == 6


def test_a_level_flight_has_an_altitude_axis_without_offset_notation() -> None:
    """zurich flies level at 60 m (within micrometres): the altitude axis must show plain
    heights, not matplotlib's offset ("1e-6+6e1"), which reads like a climb."""
    import matplotlib

    matplotlib.use("Agg")
    from traj4d import load_scenario, plan
    from traj4d.plotting import plot_result

    s = load_scenario("zurich")
    fig = plot_result(plan(s, weight=100), s)
    fig.canvas.draw()
    ax = next(a for a in fig.axes if a.get_title() == "altitude")
    shown = [float(t.get_text().replace("\u2212", "-")) for t in ax.get_yticklabels()
             if t.get_text()]
    assert shown and all(59.0 <= v <= 61.0 for v in shown)  # heights, not offsets from one
