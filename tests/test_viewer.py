"""The interactive view (traj4d.viewer, ``traj4d view``): the figure's frames without a
browser, then the written page in a real one (headless chromium).

The frames are checked against the time law and the obstacles' own time functions:
the vehicle marker at ``Trajectory.position_at(t)``, fig12's mover centred at
``(9500, -1000 + 10 t)``, a windowed obstacle shown only inside its window. In the
browser, the pages of fig12 and of the city (2,506 buildings) must draw without a
script error, fig12's mover must be elsewhere at two slider positions (read back
from the page and seen in the screenshots), and the city's page must draw and stay
small. How fast the pages open is measured by bench/view.py, not here.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import traj4d
from traj4d.result import Result, Status
from traj4d.scenario import load_scenario
from traj4d.trajectory import Trajectory

pytest.importorskip("plotly", reason="plotly is not installed (pip install .)")

from traj4d.viewer import view, write_view  # noqa: E402
from traj4d.viewer.html import STATE_ID  # noqa: E402
from traj4d.viewer.meshes import polygon_triangles  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "out" / "view"
BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome")
                if shutil.which(b)), None)
CITY_MAX_BYTES = 20_000_000


@pytest.fixture(scope="module")
def fig12():
    scenario = load_scenario("paper-fig12")
    result = traj4d.plan(scenario, refine=False)
    assert result, result.message
    return scenario, result


@pytest.fixture(scope="module")
def fig12_view(fig12):
    scenario, result = fig12
    return view(result, scenario, frames=41)


def _times(fig) -> np.ndarray:
    return np.asarray(fig.layout.meta["traj4d_times"])


def _frame_trace(fig, k: int, name: str):
    """The trace named ``name`` as frame ``k`` sets it (frames carry no names: by index)."""
    index = next(i for i, d in enumerate(fig.data) if d.name == name)
    frame = fig.frames[k]
    return frame.data[list(frame.traces).index(index)]


# -- the figure, without a browser ------------------------------------------------------

def test_one_frame_per_instant_and_a_slider_step_each(fig12_view) -> None:
    times = _times(fig12_view)
    assert len(fig12_view.frames) == len(times) == 41
    assert [f.name for f in fig12_view.frames] == [str(k) for k in range(41)]
    assert len(fig12_view.layout.sliders[0].steps) == 41
    assert all(s.args[1]["frame"]["redraw"] for s in fig12_view.layout.sliders[0].steps)
    assert np.all(np.diff(times) > 0)


def test_the_vehicle_in_each_frame_is_where_the_time_law_puts_it(fig12, fig12_view) -> None:
    _, result = fig12
    times = _times(fig12_view)
    expected = result.coarse.position_at(times)
    for k in range(len(times)):
        marker = _frame_trace(fig12_view, k, "coarse: vehicle")
        got = np.array([marker.x[0], marker.y[0], marker.z[0]])
        np.testing.assert_allclose(got, expected[k], rtol=0, atol=1e-9)
        assert f"t = {times[k]:.2f} s" in marker.text[0]


def test_fig12s_mover_is_centred_where_its_track_says(fig12_view) -> None:
    times = _times(fig12_view)
    ys = []
    for k, t in enumerate(times):
        mover = _frame_trace(fig12_view, k, "mover")
        x, y, z = (np.asarray(a, float) for a in (mover.x, mover.y, mover.z))
        assert (x.max() + x.min()) / 2 == pytest.approx(9500.0, abs=0.01)
        assert (y.max() + y.min()) / 2 == pytest.approx(-1000.0 + 10.0 * t, abs=0.01)
        assert z.max() == pytest.approx(300.0, abs=0.01) and z.min() == 0.0  # lifted to ground
        ys.append(y.mean())
    assert ys[-1] - ys[0] == pytest.approx(10.0 * (times[-1] - times[0]), rel=1e-3)


def test_frame_zero_is_the_base_data_and_frames_carry_only_time_dependent_traces(
        fig12_view) -> None:
    fig = fig12_view
    dynamic = list(fig.frames[0].traces)
    assert dynamic == list(fig.layout.meta["traj4d_dynamic"])
    static = next(i for i, d in enumerate(fig.data) if d.name.startswith("obstacles"))
    assert fig.data[static].type == "mesh3d" and static not in dynamic
    assert all(list(f.traces) == dynamic for f in fig.frames)
    for index, trace in zip(dynamic, fig.frames[0].data, strict=True):
        frame0, base = trace.to_plotly_json(), fig.data[index].to_plotly_json()
        assert set(frame0) - {"type"}
        for key, value in frame0.items():
            np.testing.assert_array_equal(np.asarray(value), np.asarray(base[key]))


def test_the_axes_are_fixed(fig12_view) -> None:
    scene = fig12_view.layout.scene
    assert scene.aspectmode == "manual"
    for axis in (scene.xaxis, scene.yaxis, scene.zaxis):
        assert axis.autorange is False and len(axis.range) == 2
    mover_ys = [np.asarray(_frame_trace(fig12_view, k, "mover").y)
                for k in range(len(fig12_view.frames))]
    assert scene.yaxis.range[0] <= min(y.min() for y in mover_ys)
    assert scene.yaxis.range[1] >= max(y.max() for y in mover_ys)


def test_the_hover_clearance_is_at_most_the_distance_to_the_mover(fig12, fig12_view) -> None:
    from traj4d.viewer.scene import vehicle_states

    scenario, result = fig12
    times = _times(fig12_view)
    states = vehicle_states(result.coarse, times, scenario)
    centre = np.column_stack([np.full_like(times, 9500.0), -1000.0 + 10.0 * times,
                              np.zeros_like(times)])
    to_mover = np.linalg.norm(states.positions - centre, axis=1) - 300.0  # a sphere
    assert np.all(states.clearance > 0.0)  # an ok plan never touches an obstacle
    assert np.all(states.clearance <= to_mover + 1e-6)
    k = int(np.argmin(to_mover))
    assert f"clearance = {states.clearance[k]:,.1f}" in _frame_trace(
        fig12_view, k, "coarse: vehicle").text[0]


def _straight(t1: float = 100.0) -> Trajectory:
    t = np.linspace(0.0, t1, 11)
    return Trajectory(t, 100.0 * t, np.zeros_like(t), np.full_like(t, 250.0),
                      np.full_like(t, 100.0))


def _windowed_scenario(active=(20, 40)):
    import yaml

    from traj4d.scenario import builtin_scenarios

    doc = yaml.safe_load(builtin_scenarios()["paper-fig10"].read_text())
    doc["obstacles"].append({"name": "gate", "type": "cuboid", "center": [1500, 1500, 500],
                             "size": [100, 100, 1000], "active": list(active)})
    return load_scenario(doc)


def test_a_windowed_obstacle_is_shown_only_inside_its_window() -> None:
    scenario = _windowed_scenario()
    result = Result(scenario.name, Status.OK, coarse=_straight())
    fig = view(result, scenario, frames=51)
    times = _times(fig)
    shown = np.array([bool(_frame_trace(fig, k, "gate: 20..40 s").visible)
                      for k in range(len(times))])
    np.testing.assert_array_equal(shown, (times >= 20.0) & (times <= 40.0))
    assert shown.any() and not shown.all()
    # a window open before t = 0 reads as the plots' legend reads it
    opened = view(result, _windowed_scenario((-5, 40)), frames=11)
    assert any(d.name == "gate: until 40 s" for d in opened.data)
    gate = next(d for d in fig.data if d.name.startswith("gate"))
    assert gate.visible is False  # frame 0, t = 0, before the window


def test_a_flight_and_a_fleet_move_every_vehicle() -> None:
    from traj4d.fleet.record import FleetRecord
    from traj4d.flight import Flight

    scenario = load_scenario("paper-fig12")
    flight = Flight(scenario.name, "arrived", "", flown=_straight())
    fig = view(flight, scenario, frames=11)
    k = 7
    marker = _frame_trace(fig, k, "flown: vehicle")
    np.testing.assert_allclose([marker.x[0], marker.y[0], marker.z[0]],
                               _straight().position_at(_times(fig)[k:k + 1])[0])

    late = Trajectory(*(np.asarray(a) for a in (
        np.linspace(30.0, 80.0, 6), np.linspace(0.0, 5000.0, 6), np.full(6, 500.0),
        np.full(6, 300.0), np.full(6, 100.0))))
    fleet = FleetRecord(fleet="two", world="paper-fig12", status=Status.OK, message="",
                        lateral=100.0, vertical=50.0, order=("a", "b"), pairs=(),
                        results={"a": Result("a", Status.OK, coarse=_straight()),
                                 "b": Result("b", Status.OK, coarse=late)})
    fig = view(fleet, scenario, frames=21)
    times = _times(fig)
    assert times[0] == 0.0 and times[-1] == 100.0
    for name, traj in (("a", _straight()), ("b", late)):
        for k in (0, 10, 20):
            m = _frame_trace(fig, k, f"{name}: vehicle")
            np.testing.assert_allclose([m.x[0], m.y[0], m.z[0]],
                                       traj.position_at(times[k:k + 1])[0])


def test_bad_arguments_name_the_field() -> None:
    from traj4d.errors import InputError

    with pytest.raises(InputError, match="view: result: must be"):
        view(object(), None)
    with pytest.raises(InputError, match="view: frames: must be at least 2"):
        view(Result("x", Status.OK, coarse=_straight()), None, frames=1)


def test_a_concave_roof_is_cut_into_triangles_that_cover_it_once() -> None:
    # a U-shaped roof, counter-clockwise seen from above: a fan from vertex 0 would make
    # a triangle wound backwards across the notch (and cover the notch)
    roof = np.array([[0, 0, 5], [3, 0, 5], [3, 2, 5], [2, 2, 5], [2, 1, 5], [1, 1, 5],
                     [1, 2, 5], [0, 2, 5]], float)
    tris = polygon_triangles(roof)
    assert len(tris) == 6
    areas = [np.cross(roof[b] - roof[a], roof[c] - roof[a])[2] / 2 for a, b, c in tris]
    assert all(a > 0 for a in areas)  # wound as the roof is (its normal up)
    assert sum(areas) == pytest.approx(5.0)
    notch = np.array([1.5, 1.5, 5.0])
    for a, b, c in tris:  # no triangle covers the notch
        p, q, r = roof[a], roof[b], roof[c]
        signs = [np.cross(q - p, notch - p)[2], np.cross(r - q, notch - q)[2],
                 np.cross(p - r, notch - r)[2]]
        assert min(signs) < 0
    floor = roof[::-1].copy()  # the same outline seen from below: wound the other way
    areas = [np.cross(floor[b] - floor[a], floor[c] - floor[a])[2] / 2
             for a, b, c in polygon_triangles(floor)]
    assert all(a < 0 for a in areas) and sum(areas) == pytest.approx(-5.0)


def test_traj4d_view_writes_one_self_contained_page(fig12, tmp_path: Path) -> None:
    from traj4d.cli import main
    from traj4d.io import write_result

    scenario, result = fig12
    write_result(result, tmp_path / "r.json")
    out = tmp_path / "v.html"
    assert main(["view", str(tmp_path / "r.json"), "--scenario", "paper-fig12",
                 "--out", str(out), "--frames", "5"]) == 0
    html = out.read_text(encoding="utf-8")
    assert "<script src=" not in html  # plotly.js inlined, nothing fetched
    assert "plotly.js v" in html and STATE_ID in html
    assert main(["view", str(tmp_path / "r.json"), "--out", str(tmp_path / "v.png")]) == 2
    with pytest.raises(SystemExit) as exit_:  # 0 frames is no default: it is refused
        main(["view", str(tmp_path / "r.json"), "--out", str(tmp_path / "w.html"),
              "--frames", "0"])
    assert exit_.value.code == 2 and not (tmp_path / "w.html").exists()


def test_traj4d_view_tells_a_flight_file_apart(tmp_path: Path) -> None:
    from traj4d.cli import main
    from traj4d.flight import Flight, write_flight

    write_flight(Flight("paper-fig12", "arrived", "", flown=_straight()), tmp_path / "f.json")
    out = tmp_path / "f.html"
    assert main(["view", str(tmp_path / "f.json"), "--scenario", "paper-fig12",
                 "--out", str(out), "--frames", "3"]) == 0
    assert '"name":"flown: vehicle"' in out.read_text(encoding="utf-8")


# -- the page, in a real browser ------------------------------------------------------

needs_browser = pytest.mark.skipif(BROWSER is None, reason="no chromium binary on this machine"
                                   " (apt-get install chromium)")

#: messages of the software renderer about itself, not of the page
_RENDERER_NOTES = ("GL Driver Message", "software WebGL", "willReadFrequently")


def _open(page: Path, frame: int, screenshot: Path) -> tuple[dict, list[str]]:
    """Open ``page`` at ``frame`` in headless chromium: the state the page wrote, and
    the console lines that are not the renderer's own notes."""
    proc = subprocess.run(
        [BROWSER, "--headless=new", "--no-sandbox", "--disable-gpu",
         "--enable-unsafe-swiftshader", "--enable-logging=stderr", "--v=0",
         "--virtual-time-budget=4000", "--window-size=1400,900",
         f"--screenshot={screenshot}", "--dump-dom", f"{page.as_uri()}#frame={frame}"],
        capture_output=True, text=True, timeout=300)
    found = re.search(rf'<pre id="{STATE_ID}"[^>]*>(.*?)</pre>', proc.stdout, re.S)
    assert found, f"the page never drew frame {frame}:\n{proc.stderr[-3000:]}"
    console = [line for line in proc.stderr.splitlines() if ":CONSOLE" in line
               and not any(note in line for note in _RENDERER_NOTES)]
    return json.loads(found.group(1)), console


def _pixels(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)


@needs_browser
def test_fig12s_page_draws_and_its_mover_moves(fig12) -> None:
    scenario, result = fig12
    OUT.mkdir(parents=True, exist_ok=True)
    page = OUT / "paper-fig12.html"
    fig = view(result, scenario)
    write_view(fig, page)
    last = len(fig.frames) - 1
    states, shots = {}, {}
    for frame in (0, last):
        shots[frame] = OUT / f"paper-fig12-frame{frame}.png"
        states[frame], console = _open(page, frame, shots[frame])
        assert console == [], console
        assert states[frame]["frame"] == frame and states[frame]["errors"] == []
    mover = [next(t for t in states[f]["traces"] if t["name"] == "mover") for f in (0, last)]
    times = _times(fig)
    assert mover[1]["y"] - mover[0]["y"] == pytest.approx(10.0 * (times[-1] - times[0]),
                                                          rel=1e-3)
    a, b = _pixels(shots[0]), _pixels(shots[last])
    for img in (a, b):
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50, "a blank screenshot"
    # the mover's colour (purple) is drawn, and not in the same place at both instants
    purple = [np.all(np.abs(img - (142, 68, 173)) < 60, axis=2) for img in (a, b)]
    assert purple[0].sum() > 20 and purple[1].sum() > 20
    assert (purple[0] != purple[1]).sum() > 20


@needs_browser
def test_the_city_page_draws_and_stays_small() -> None:
    scenario = load_scenario("city")
    result = traj4d.plan(scenario, weight=100, refine=False)
    assert result, result.message
    OUT.mkdir(parents=True, exist_ok=True)
    page = OUT / "city.html"
    fig = view(result, scenario)
    meshes = [d for d in fig.data if d.type == "mesh3d"]
    assert len(meshes) == 1 and meshes[0].name == "obstacles (2,506)"
    assert meshes[0].opacity < 0.5  # the route, low among the buildings, shows through
    write_view(fig, page)
    assert page.stat().st_size < CITY_MAX_BYTES
    shot = OUT / "city-frame60.png"
    state, console = _open(page, 60, shot)
    assert console == [], console
    assert state["frame"] == 60 and state["errors"] == []
    assert state["opened_ms"] > 0 and state["drawn_ms"] >= state["opened_ms"]
    assert len(np.unique(_pixels(shot).reshape(-1, 3), axis=0)) > 50, "a blank screenshot"
