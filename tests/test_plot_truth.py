"""The static plots tell the truth: windowed obstacles set apart, labels that never
overprint, a crowd drawn as one collection, and ``traj4d plot --show``."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

import traj4d  # noqa: E402
from traj4d.cli import main  # noqa: E402
from traj4d.geometry.motion import Constant  # noqa: E402
from traj4d.io import write_result  # noqa: E402
from traj4d.plotting import plot_fleet, plot_flight, plot_result, plot_scenario  # noqa: E402
from traj4d.plotting.labels import MAX_NAMED, short_names, text_extent  # noqa: E402
from traj4d.plotting.obstacles import OBSTACLE_ALPHA_3D  # noqa: E402
from traj4d.plotting.windows import (  # noqa: E402
    WINDOWED_ALPHA_3D,
    WINDOWED_ALPHA_TOP,
    WINDOWED_HATCH,
    window_colors,
    window_text,
)

ZONES = "zurich-zones.geojson#"
INTENT = "zurich-intent.json#"


@pytest.fixture(autouse=True)
def _close_nothing_leaks():
    """No figure is left registered with pyplot (``--show`` closes the one it showed)."""
    import matplotlib.pyplot as plt

    before = len(plt.get_fignums())
    yield
    assert len(plt.get_fignums()) == before


@pytest.fixture(scope="module")
def zurich():
    """zurich: a hospital zone always there, a crane-lift zone until 150 s, two volumes of
    another operator's intent (120..220 s and 200..320 s); planned level at 60 m."""
    s = traj4d.load_scenario("zurich")
    return s, traj4d.plan(s, weight=100)


@pytest.fixture(scope="module")
def zurich_figure(zurich):
    s, r = zurich
    fig = plot_result(r, s)
    FigureCanvasAgg(fig).draw()
    return fig


def _axes(fig, label: str):
    (ax,) = [a for a in fig.axes if a.get_label() == label]
    return ax


def _gid(ax, gid: str) -> list:
    return [a for a in (*ax.collections, *ax.patches, *ax.lines, *ax.texts) if a.get_gid() == gid]


def _legend(ax) -> list[str]:
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


# -- windows ---------------------------------------------------------------------------

def test_window_text_says_until_from_and_between() -> None:
    assert window_text((40.0, 90.0), 400.0) == "40..90 s"
    assert window_text((-1800.0, 150.0), 400.0) == "until 150 s"  # an open start (zones)
    assert window_text((200.0, 900.0), 400.0) == "from 200 s"  # open past the horizon
    assert window_text((-5.0, 900.0), 400.0) == "always"
    assert window_text((12.5, 30.25), 400.0) == "12.5..30.2 s"


def test_a_windowed_zone_is_faded_hatched_and_has_its_window_in_the_legend(zurich_figure):
    top, ax3 = _axes(zurich_figure, "top"), _axes(zurich_figure, "3d")
    (crane,) = _gid(top, f"obstacle:{ZONES}crane-lift")
    (hospital,) = _gid(top, f"obstacle:{ZONES}hospital")
    assert crane.get_hatch() == WINDOWED_HATCH and hospital.get_hatch() is None
    assert crane.get_linestyle()[0][1] is not None  # dashed
    assert hospital.get_linestyle()[0][1] is None  # solid
    colors = window_colors(traj4d.load_scenario("zurich"))
    assert to_rgba(crane.get_edgecolor()[0])[:3] == to_rgba(colors[f"{ZONES}crane-lift"])[:3]
    (crane3,) = _gid(ax3, f"obstacle:{ZONES}crane-lift")
    (hospital3,) = _gid(ax3, f"obstacle:{ZONES}hospital")
    assert np.allclose(crane3.get_facecolor()[:, 3], WINDOWED_ALPHA_3D)
    assert np.allclose(hospital3.get_facecolor()[:, 3], OBSTACLE_ALPHA_3D)
    legend = _legend(top)
    assert "crane-lift: until 150 s" in legend
    assert "volumes[0]: 120..220 s" in legend and "volumes[1]: 200..320 s" in legend
    assert not any(t.startswith("hospital") for t in legend)  # always there: no entry


def test_a_convex_windowed_obstacle_is_translucent(zurich_figure):
    (vol,) = _gid(_axes(zurich_figure, "top"), f"obstacle:{INTENT}volumes[1]")  # a cylinder
    assert np.allclose(vol.get_facecolor()[:, 3], WINDOWED_ALPHA_TOP)
    assert vol.get_hatch() == WINDOWED_HATCH


def test_the_time_panels_shade_each_window_clipped_to_the_flight(zurich, zurich_figure):
    _, r = zurich
    end = float(r.best.t[-1])
    for label in ("altitude", "speed"):
        ax = _axes(zurich_figure, label)
        for name, (lo, hi) in ((f"{ZONES}crane-lift", (0.0, 150.0)),
                               (f"{INTENT}volumes[0]", (120.0, 220.0)),
                               (f"{INTENT}volumes[1]", (200.0, min(320.0, end)))):
            (span,) = _gid(ax, f"window:{name}")  # a Rectangle: x in data, y the whole axes
            assert span.get_x() == pytest.approx(lo, abs=1e-6)
            assert span.get_x() + span.get_width() == pytest.approx(hi, abs=1e-6)
        assert not _gid(ax, f"window:{ZONES}hospital")
        assert ax.get_xlim()[0] > -50.0  # the open start (-1800 s) does not stretch the axis
    assert "crane-lift: until 150 s" in _legend(_axes(zurich_figure, "altitude"))


def test_a_window_outside_the_flight_is_not_shaded(zurich):
    s, r = zurich
    late = tuple(dataclasses.replace(o, active=(5000.0, 6000.0)) if o.active else o
                 for o in s.obstacles)
    fig = plot_result(r, dataclasses.replace(s, obstacles=late))
    alt = _axes(fig, "altitude")
    assert not [p for p in alt.patches if str(p.get_gid()).startswith("window:")]
    assert alt.get_xlim()[1] < 1000.0


def test_fixed_windowed_obstacles_take_no_snapshots(zurich_figure):
    """Nothing in zurich moves: the vehicle is not drawn at snapshot times."""
    top = _axes(zurich_figure, "top")
    assert not [ln for ln in top.lines if str(ln.get_gid()).startswith("vehicle:t=")]


def test_plot_scenario_fleet_and_flight_draw_windows_alike(zurich):
    s, r = zurich
    gid = f"obstacle:{ZONES}crane-lift"
    record = SimpleNamespace(scenario="zurich", status=SimpleNamespace(value="arrived"),
                             message="", flown=r.best, pieces=[], plans=[], events=[],
                             metrics={})
    figures = {"scenario": plot_scenario(s), "fleet": plot_fleet({"a": r}, s),
               "flight": plot_flight(record, s)}
    for kind, fig in figures.items():
        top = _axes(fig, "top")
        (coll,) = _gid(top, gid)
        assert coll.get_hatch() == WINDOWED_HATCH, kind
        assert "crane-lift: until 150 s" in _legend(top), kind
    alt = _axes(figures["fleet"], "altitude")
    assert _gid(alt, f"window:{ZONES}crane-lift")
    assert _gid(_axes(figures["flight"], "altitude"), f"window:{ZONES}crane-lift")


# -- labels ----------------------------------------------------------------------------

def test_short_names_drop_the_file_unless_two_would_meet() -> None:
    names = ["a.geojson#north", "b.json#volumes[0]", "c.json#volumes[0]", "tower"]
    assert short_names(names) == {"a.geojson#north": "north",
                                  "b.json#volumes[0]": "b.json#volumes[0]",
                                  "c.json#volumes[0]": "c.json#volumes[0]", "tower": "tower"}


def _overprinting(fig) -> list[tuple[str, str]]:
    """Pairs of visible texts of the top view whose extents overlap, once drawn."""
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    top = _axes(fig, "top")
    boxes = [(t.get_text(), text_extent(t, renderer)) for t in top.texts
             if t.get_visible() and t.get_text()]
    return [(a, b) for (a, ba), (b, bb) in itertools.combinations(boxes, 2) if ba.overlaps(bb)]


def test_zurich_names_are_short_and_do_not_overprint(zurich_figure):
    top = _axes(zurich_figure, "top")
    names = [t.get_text() for t in top.texts if str(t.get_gid()).startswith("name")]
    assert "hospital" in names and "crane-lift" in names
    assert not any("#" in n for n in names)
    assert _overprinting(zurich_figure) == []


@pytest.mark.parametrize("name", ["paper-fig12", "paper-fig14"])
def test_paper_names_do_not_overprint(name: str) -> None:
    s = traj4d.load_scenario(name)
    assert _overprinting(plot_result(traj4d.plan(s, weight=100), s)) == []


def _crowded(n: int, spacing: float):
    """paper-fig10 with ``n`` small cuboids in a row ``spacing`` apart, long-named."""
    s = traj4d.load_scenario("paper-fig10")
    base = next(o for o in s.obstacles if o.kind == "cuboid")
    extra = tuple(dataclasses.replace(
        base, name=f"lots.geojson#warehouse-{i:02d}",
        anchor=(Constant(3000.0 + spacing * i), Constant(-900.0), Constant(40.0)),
        dims=(Constant(40.0), Constant(40.0), Constant(80.0)),
        angles=(Constant(0.0), Constant(0.0), Constant(0.0))) for i in range(n))
    return dataclasses.replace(s, obstacles=s.obstacles + extra)


def test_names_that_would_overprint_are_numbered_and_listed_in_the_legend() -> None:
    s = _crowded(12, 90.0)
    fig = plot_result(traj4d.plan(s, weight=100), s)
    top = _axes(fig, "top")
    keys = [ln for ln in top.lines if str(ln.get_gid()).startswith("key:")]
    assert keys, "the crowded names went to a key"
    numbered = {t.get_text() for t in top.texts if str(t.get_gid()).startswith("name-number:")
                and t.get_visible()}
    listed = {ln.get_gid().split(":", 1)[1] for ln in keys}
    assert numbered == listed - {"-"}
    legend = _legend(top)
    for ln in keys:
        assert ln.get_label() in legend
    written = " ".join(t.get_text() for t in top.texts if t.get_visible())
    shown_or_listed = written + " " + " ".join(legend)
    for i in range(12):
        assert f"warehouse-{i:02d}" in shown_or_listed  # every name is somewhere
    assert _overprinting(fig) == []


# -- a crowd ---------------------------------------------------------------------------

def test_a_crowd_is_one_collection_per_view_its_windowed_ones_apart() -> None:
    s = _crowded(MAX_NAMED + 5, 60.0)
    windowed = dataclasses.replace(s.obstacles[-1], name="lots.geojson#pop-up",
                                   active=(10.0, 20.0))
    s = dataclasses.replace(s, obstacles=s.obstacles[:-1] + (windowed,))
    fig = plot_scenario(s)
    top, ax3 = _axes(fig, "top"), _axes(fig, "3d")
    (merged,) = _gid(top, "obstacles")
    assert len(merged.get_paths()) == len(s.obstacles) - 1  # a hull each
    (merged3,) = _gid(ax3, "obstacles")
    # one collection cannot be depth-sorted against the paths: drawn by z-order, under them
    assert ax3.computed_zorder is False and merged3.get_zorder() < 2
    assert _axes(plot_scenario(_crowded(2, 60.0)), "3d").computed_zorder is True  # depth-sorted
    assert not [c for c in top.collections if str(c.get_gid()).startswith("obstacle:E1")]
    (pop,) = _gid(top, "obstacle:lots.geojson#pop-up")
    assert pop.get_hatch() == WINDOWED_HATCH
    assert "pop-up: 10..20 s" in _legend(top)
    assert f"{len(s.obstacles) - 1:,} obstacles" in _legend(top)


# -- traj4d plot --show ----------------------------------------------------------------

@pytest.fixture(scope="module")
def result_file(tmp_path_factory) -> Path:
    s = traj4d.load_scenario("paper-fig10")
    path = tmp_path_factory.mktemp("show") / "r.json"
    write_result(traj4d.plan(s, weight=100), path)
    return path


def _no_display(monkeypatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def test_show_without_a_display_says_so_and_exits_2(result_file, tmp_path, monkeypatch,
                                                     capsys) -> None:
    _no_display(monkeypatch)
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(result_file), "--scenario", "paper-fig10", "--show"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1
    assert "--show" in err and "no display" in err and "--out" in err
    assert list(tmp_path.iterdir()) == []


def test_show_on_a_backend_without_windows_says_so_and_exits_2(result_file, tmp_path,
                                                                monkeypatch, capsys) -> None:
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(result_file), "--scenario", "paper-fig10", "--show"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "'agg' does not open windows" in err.lower()
    assert list(tmp_path.iterdir()) == []


def test_show_and_out_without_a_display_writes_and_warns(result_file, tmp_path, monkeypatch,
                                                         capsys) -> None:
    _no_display(monkeypatch)
    out_png = tmp_path / "f.png"
    assert main(["plot", str(result_file), "--scenario", "paper-fig10", "--show",
                 "--out", str(out_png)]) == 0
    out, err = capsys.readouterr()
    assert out_png.stat().st_size > 10_000 and "Figure written" in out
    assert "warning" in err and "no display" in err


def test_show_hands_the_figure_to_pyplot_and_writes_nothing(result_file, tmp_path,
                                                            monkeypatch) -> None:
    import matplotlib.pyplot as plt

    shown = []

    def show(*args, **kwargs):
        shown.append([plt.figure(n) for n in plt.get_fignums()])

    monkeypatch.setenv("DISPLAY", ":0")
    plt.switch_backend("agg")  # pyplot's backend settled before Agg poses as interactive
    monkeypatch.setattr(FigureCanvasAgg, "required_interactive_framework", "test")
    monkeypatch.setattr(plt, "show", show)
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(result_file), "--scenario", "paper-fig10", "--show"]) == 0
    (figs,) = shown
    (fig,) = figs
    assert {ax.get_label() for ax in fig.axes} >= {"3d", "top", "altitude", "speed"}
    assert list(tmp_path.iterdir()) == []


def test_show_and_out_both_write_and_show(result_file, tmp_path, monkeypatch) -> None:
    import matplotlib.pyplot as plt

    shown = []
    monkeypatch.setenv("DISPLAY", ":0")
    plt.switch_backend("agg")  # pyplot's backend settled before Agg poses as interactive
    monkeypatch.setattr(FigureCanvasAgg, "required_interactive_framework", "test")
    monkeypatch.setattr(plt, "show", lambda *a, **k: shown.append(len(plt.get_fignums())))
    out_png = tmp_path / "f.png"
    assert main(["plot", str(result_file), "--scenario", "paper-fig10", "--show",
                 "--out", str(out_png)]) == 0
    assert shown == [1] and out_png.stat().st_size > 10_000


def test_plot_needs_out_or_show(result_file, capsys) -> None:
    assert main(["plot", str(result_file)]) == 2
    assert "--out" in capsys.readouterr().err


def test_a_name_with_no_free_place_near_is_listed_with_a_dash() -> None:
    from matplotlib.figure import Figure

    from traj4d.plotting.labels import add_key, place_names

    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot(label="top")
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    ax.text(5, 5, "\u2588", fontsize=400, ha="center", va="center", gid="other")  # covers all
    ax.text(5, 5, "buried", ha="center", va="center", gid="name:buried")
    key = place_names(ax)
    assert key == [("-", "buried")]
    (name,) = [t for t in ax.texts if str(t.get_gid()).startswith("name")]
    assert not name.get_visible()
    add_key(ax, key)
    assert [ln.get_label() for ln in ax.lines if ln.get_gid() == "key:-"] == ["buried"]


def test_a_windowed_mover_is_drawn_inside_its_window_with_it_in_the_legend() -> None:
    s = traj4d.load_scenario("paper-fig12")
    mover = next(o for o in s.obstacles if not o.is_fixed)
    s = dataclasses.replace(s, obstacles=tuple(
        dataclasses.replace(o, active=(20.0, 60.0)) if o is mover else o for o in s.obstacles))
    fig = plot_result(traj4d.plan(s, weight=100), s, times=[0.0, 30.0, 50.0, 90.0])
    top = _axes(fig, "top")
    drawn = sorted(c.get_gid() for c in top.collections
                   if str(c.get_gid()).startswith(f"snapshot:{mover.name}:"))
    assert drawn == [f"snapshot:{mover.name}:t=30", f"snapshot:{mover.name}:t=50"]
    assert f"{mover.name}: 20..60 s" in _legend(top)
    assert _gid(_axes(fig, "speed"), f"window:{mover.name}")
