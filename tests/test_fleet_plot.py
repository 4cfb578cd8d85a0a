"""The fleet figure: one line per planned vehicle in each panel, in distinct styles, names
in one legend, the closest pair marked at its instant; ``traj4d plot fleet.json``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from matplotlib.colors import to_hex

from tests.test_fleet import STREET, street_fleet
from traj4d.cli import main
from traj4d.io import result_to_json
from traj4d.plotting.fleet import plot_fleet
from traj4d.result import Result, Status
from traj4d.scenario import load_scenario
from traj4d.trajectory import Trajectory

N = 20


def _flight(i: int) -> Trajectory:
    """Vehicle ``i`` flies east along y = 20 i - 190 at 20 ft/s, climbing with i, from t = i."""
    y = 20.0 * i - 190.0
    pts = [[0.0, y, 50.0 + i], [1200.0, y, 80.0 + 2 * i], [2400.0, y, 50.0 + i]]
    return Trajectory.from_path(pts, [20.0, 20.0, 20.0], t0=float(i))


def _results() -> dict[str, Result]:
    out = {}
    for i in range(N):
        traj = _flight(i)
        metrics = {"coarse": {"distance": traj.distance, "time": traj.duration, "cost": 1.0}}
        out[f"v{i:02d}"] = Result(f"v{i:02d}", Status.OK, "", coarse=traj, metrics=metrics)
    out["lost"] = Result("lost", Status.NO_PATH, "no way")
    return out


#: the least ratio is v03-v04's (their lines 20 ft apart), at t = 30
PAIRS = [
    {"a": "v00", "b": "v01", "time": 12.0, "horizontal": 20.0, "vertical": 1.2, "ratio": 0.9},
    {"a": "v03", "b": "v04", "time": 30.0, "horizontal": 20.0, "vertical": 1.0, "ratio": 0.2},
    {"a": "v10", "b": "v19", "time": 40.0, "horizontal": 180.0, "vertical": 9.0, "ratio": 1.8},
]


def _lines(ax, prefix: str):
    return [ln for ln in ax.lines if str(ln.get_gid()).startswith(prefix)]


@pytest.fixture(scope="module")
def figure():
    world = load_scenario(STREET)
    return plot_fleet(_results(), world, pairs=PAIRS, separation=(100.0, 50.0),
                      title="twenty")


def _axes(fig, label: str):
    (ax,) = [a for a in fig.axes if a.get_label() == label]
    return ax


def test_one_line_per_planned_vehicle_in_each_panel(figure) -> None:
    results = _results()
    for label in ("top", "altitude"):
        lines = _lines(_axes(figure, label), "vehicle:")
        assert sorted(ln.get_gid() for ln in lines) == sorted(
            f"vehicle:v{i:02d}" for i in range(N))  # "lost" is not drawn
    top = _axes(figure, "top")
    for ln in _lines(top, "vehicle:"):
        traj = results[ln.get_gid().split(":", 1)[1]].best
        np.testing.assert_array_equal(ln.get_xdata(), traj.x)
        np.testing.assert_array_equal(ln.get_ydata(), traj.y)
    for ln in _lines(_axes(figure, "altitude"), "vehicle:"):
        traj = results[ln.get_gid().split(":", 1)[1]].best
        np.testing.assert_array_equal(ln.get_xdata(), traj.t)  # the world's clock
        np.testing.assert_array_equal(ln.get_ydata(), traj.h)


def test_vehicles_differ_in_style_and_are_named_in_one_legend(figure) -> None:
    top = _axes(figure, "top")
    styles = {(to_hex(ln.get_color()), ln.get_linestyle()) for ln in _lines(top, "vehicle:")}
    assert len(styles) == N
    names = [t.get_text() for t in top.get_legend().get_texts()]
    assert [n for n in names if n.startswith("v")] == [f"v{i:02d}" for i in range(N)]
    assert not top.texts or all(not t.get_text().startswith("v") for t in top.texts)
    assert "not planned: lost (no_path)" in figure._suptitle.get_text()


def test_the_closest_pair_is_marked_at_its_instant(figure) -> None:
    results = _results()
    top, alt = _axes(figure, "top"), _axes(figure, "altitude")
    (mark,) = _lines(top, "closest-pair")
    a = results["v03"].best.position_at(np.array([30.0]))[0]
    b = results["v04"].best.position_at(np.array([30.0]))[0]
    np.testing.assert_allclose(mark.get_xydata(), [a[:2], b[:2]])
    assert "v03 and v04 at t 30.0 s" in mark.get_label()
    assert "20.0 ft apart horizontally" in mark.get_label()
    (mark_h,) = _lines(alt, "closest-pair")
    np.testing.assert_allclose(mark_h.get_xydata(), [[30.0, a[2]], [30.0, b[2]]])
    (circle,) = [p for p in top.patches if p.get_gid() == "separation"]
    assert circle.get_radius() == 100.0
    # the world's obstacles are drawn under the flights
    gids = {c.get_gid() for c in top.collections}
    assert {"obstacle:north", "obstacle:south"} <= gids


def test_cli_plots_a_fleet_result(tmp_path: Path, capsys) -> None:
    fleet_file = tmp_path / "fleet.yaml"
    fleet_file.write_text(yaml.safe_dump(street_fleet(tmp_path)))
    results = _results()
    doc = {"format": 1, "fleet": "twenty", "world": "street", "status": "no_path",
           "message": "1 of 21 vehicles not planned", "separation": {"lateral": 100.0,
                                                                     "vertical": 50.0},
           "order": list(results), "rounds": 1, "seconds": 1.0,
           "vehicles": [{"name": n, "result": result_to_json(r)} for n, r in results.items()],
           "pairs": PAIRS}
    result_file = tmp_path / "fleet.json"
    result_file.write_text(json.dumps(doc))
    out = tmp_path / "fleet.png"
    assert main(["plot", str(result_file), "--scenario", str(fleet_file), "--out",
                 str(out)]) == 0
    assert f"Figure written to {out}" in capsys.readouterr().out
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    # without the fleet file: the flights alone
    bare = tmp_path / "bare.png"
    assert main(["plot", str(result_file), "--out", str(bare)]) == 0
    assert bare.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
