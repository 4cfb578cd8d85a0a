"""Flying a plan in BlueSky: the ``bluesky`` export (a scenario every line of which is a
known command with sound arguments), ``traj4d simulate`` (zurich flown headless arrives
on time), and ``traj4d verify S track.csv`` (a flown track against the world and the
plan)."""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from traj4d import plan
from traj4d.cli import main
from traj4d.errors import ArgumentError
from traj4d.export import Source, export_text
from traj4d.export.to_bluesky import (
    CALLSIGN,
    KNOT,
    MIN_SPEED,
    ROTORCRAFT,
    Plan,
    bank_angle,
    default_aircraft,
    scenario_lines,
    waypoint_indices,
)
from traj4d.geography import to_local
from traj4d.io import write_result
from traj4d.scenario import builtin_scenarios, load_scenario
from traj4d.tracks import compare_with_plan
from traj4d.trajectory import Trajectory

ORIGIN = {"lat": 47.3977, "lon": 8.5456, "alt": 488}
START_TIME = "2026-12-15T09:00:00Z"
#: every command the export writes, with its number of arguments (aircraft included)
COMMANDS = {"DATE": 1, "CRE": 7, "BANK": 2, "SWTOC": 2, "SWTOD": 2, "SPD": 2, "DEFWPT": 4,
            "ADDWPT": 3, "RTA": 3, "LNAV": 2, "VNAV": 2}


def _builtin(name: str, **extra: Any) -> dict[str, Any]:
    doc = yaml.safe_load(builtin_scenarios()[name].read_text(encoding="utf-8"))
    doc.update(extra)
    return doc


@pytest.fixture(scope="module")
def fig10():
    scenario = load_scenario(_builtin("paper-fig10", origin=ORIGIN, start_time=START_TIME))
    result = plan(scenario, time_limit=60)
    assert result.status == "ok", result.message
    assert not result.refined.is_empty
    return scenario, result


def _commands(text: str) -> list[list[str]]:
    """Each scenario line's command and arguments; every line at time zero."""
    out = []
    for line in text.splitlines():
        if line.startswith("#"):
            continue
        stamp, _, command = line.partition(">")
        assert stamp == "00:00:00.00", line
        out.append(command.split())
    return out


def test_fig10_export_is_known_commands_with_an_rta_per_waypoint(fig10) -> None:
    scenario, result = fig10
    commands = _commands(export_text(result, scenario, "bluesky"))
    for words in commands:
        assert words[0] in COMMANDS, words
        assert len(words) - 1 == COMMANDS[words[0]], words
    names = [w[0] for w in commands]
    assert names[:2] == ["DATE", "CRE"] and names[-2:] == ["LNAV", "VNAV"]
    assert commands[0] == ["DATE", "15,12,2026,09:00:00.00"]
    assert {("SWTOC", "OFF"), ("SWTOD", "OFF"), ("LNAV", "ON"), ("VNAV", "ON")} <= {
        (w[0], w[-1]) for w in commands}
    cre = commands[1]
    assert cre[1] == CALLSIGN and cre[2] == "AMZN"  # 30 m/s: faster than every lighter one
    assert float(cre[7]) * KNOT >= MIN_SPEED
    defined = [w[1] for w in commands if w[0] == "DEFWPT"]
    added = [w[2] for w in commands if w[0] == "ADDWPT"]
    timed = [w[2] for w in commands if w[0] == "RTA"]
    assert defined == added == timed and len(set(added)) == len(added) >= 2
    times = [float(w[3]) for w in commands if w[0] == "RTA"]
    assert all(b > a for a, b in zip(times, times[1:], strict=False))
    assert times[-1] == pytest.approx(result.best.t[-1] - result.best.t[0], abs=0.005)
    lat, lon = (float(c) for c in [w for w in commands if w[0] == "DEFWPT"][-1][2:4])
    alt = float([w for w in commands if w[0] == "ADDWPT"][-1][3]) * 0.3048
    x, y, h = to_local(lat, lon, alt, scenario.origin, scenario.units)
    g = scenario.goal
    assert math.dist((x, y, h), (g.x, g.y, g.h)) < 0.05  # ft: the goal, to the digits written
    bank = [float(w[2]) for w in commands if w[0] == "BANK"]
    assert len(bank) == 1 and 25 <= bank[0] <= 75


def test_leg_speeds_never_go_below_2_m_s(fig10) -> None:
    """A slow leg (here a wait of 60 s on 30 ft) is a slow leg, never a tiny speed that
    BlueSky would read as a Mach number."""
    scenario, _ = fig10
    t = np.array([0.0, 10.0, 70.0, 80.0])
    x = np.array([0.0, 300.0, 330.0, 630.0])
    traj = Trajectory(t, x, np.zeros(4), np.full(4, 250.0), np.array([30.0, 30.0, 30.0, 30.0]))
    lines = scenario_lines(Source(scenario, traj, "refined", 0.1), timing="leg-speed")
    speeds = [float(ln.split()[-1]) for ln in lines if ln.startswith(("ADDWPT", "SPD"))]
    assert len(speeds) == 4 and min(speeds) * KNOT >= MIN_SPEED - 1e-9
    assert not any(ln.startswith("RTA") for ln in lines)


def _plan(t, x, y, h, v=None) -> Plan:
    n = len(t)
    p = np.stack([np.asarray(x, float), np.asarray(y, float), np.asarray(h, float)], axis=1)
    return Plan(np.asarray(t, float), p, np.full(n, 10.0) if v is None else np.asarray(v))


def test_waypoints_keep_turns_and_changes_of_pace_only() -> None:
    straight = _plan(np.arange(11.0), np.arange(11.0) * 10, np.zeros(11), np.zeros(11))
    assert waypoint_indices(straight, 1.0) == [0, 10]
    corner = _plan(np.arange(5.0), [0, 10, 20, 20, 20], [0, 0, 0, 10, 20], np.zeros(5))
    assert waypoint_indices(corner, 1.0) == [0, 2, 4]
    # straight, but the vehicle waits at x = 50: a waypoint keeps its time
    paused = _plan([0, 5, 25, 30], [0, 50, 50, 100], np.zeros(4), np.zeros(4))
    assert 1 in waypoint_indices(paused, 1.0) and 2 in waypoint_indices(paused, 1.0)


def test_bank_is_the_coordinated_turn_of_the_sharpest_turn() -> None:
    # 90 degrees, then 2 s on the new heading at 20 m/s: rate pi/4 rad/s, bank
    # atan(20 pi / 4 / g) = 58.0 deg
    turn = _plan([0, 1, 2, 4], [0, 20, 40, 40], [0, 0, 0, 40], np.zeros(4), [20.0] * 4)
    assert bank_angle(turn) == math.ceil(math.degrees(math.atan(20 * math.pi / 4 / 9.80665)))
    gentle = _plan([0, 10, 20], [0, 100, 200], [0, 0, 1], np.zeros(3))
    assert bank_angle(gentle) == 25.0  # never below BlueSky's own default


def test_default_aircraft_is_the_lightest_that_covers_the_plan() -> None:
    slow = _plan([0, 10], [0, 100], [0, 0], [0, 10], [10.0, 10.0])  # 10 m/s, climb 1
    assert default_aircraft(slow).name == "MAVIC"
    climbing = _plan([0, 10], [0, 100], [0, 0], [0, 70], [10.0, 10.0])  # climb 7
    assert default_aircraft(climbing).name == "HORSEFLY"
    with pytest.raises(ArgumentError, match="aircraft"):
        default_aircraft(_plan([0, 10], [0, 800], [0, 0], [0, 0], [80.0, 80.0]))


def test_an_aircraft_named_is_flown_and_checked(fig10) -> None:
    scenario, result = fig10
    src = Source(scenario, result.refined, "refined", 0.1)
    assert scenario_lines(src, aircraft="ec35")[1].split()[2] == "EC35"
    with pytest.raises(ArgumentError, match="aircraft"):
        scenario_lines(src, aircraft="EC 35")


def test_simulate_flies_the_aircraft_named_not_the_default(fig10, monkeypatch) -> None:
    from traj4d.export import to_bluesky
    from traj4d.simulate import BlueSkyMissing, fly_in_bluesky

    scenario, result = fig10

    def no_default(plan):
        raise AssertionError("the default aircraft was chosen though one was named")

    monkeypatch.setattr(to_bluesky, "default_aircraft", no_default)
    monkeypatch.setitem(sys.modules, "bluesky", None)  # stops right before the flight
    with pytest.raises(BlueSkyMissing):
        fly_in_bluesky(result, scenario, aircraft="EC35")


def test_rotorcraft_table_is_bluesky_s() -> None:
    bluesky = pytest.importorskip("bluesky")
    path = (Path(bluesky.__file__).parent / "resources" / "performance" / "OpenAP" / "rotor"
            / "aircraft.json")
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc.pop("__comment")
    theirs = {name.upper(): (a["mtow"], a["envelop"]["v_max"], a["envelop"]["vs_max"],
                             -a["envelop"]["vs_min"]) for name, a in doc.items()}
    ours = {c.name: (c.mtow, c.v_max, c.climb_max, c.descent_max) for c in ROTORCRAFT}
    assert ours == theirs
    assert [c.mtow for c in ROTORCRAFT] == sorted(c.mtow for c in ROTORCRAFT)


def test_compare_with_plan_measures_offsets_and_delay() -> None:
    planned = Trajectory(np.array([0.0, 10.0, 20.0]), np.array([0.0, 100.0, 200.0]),
                         np.zeros(3), np.full(3, 50.0), np.full(3, 10.0))
    t = np.arange(0.0, 21.5, 0.5)
    flown = Trajectory(t, np.clip(10.0 * (t - 1.0), 0.0, 200.0), np.full(t.size, 3.0),
                       np.full(t.size, 52.0), np.full(t.size, 10.0))
    d = compare_with_plan(flown, planned)
    assert d.cross_track == pytest.approx(3.0)
    assert d.vertical == pytest.approx(2.0)
    assert d.lag == pytest.approx(10.0)  # 1 s behind at 10 ft/s
    assert d.time_lag == pytest.approx(1.0)
    assert d.arrival == pytest.approx(1.0)


def _write_track(path: Path, rows: list[tuple[float, ...]]) -> None:
    lines = ["t,x,y,h,v"] + [",".join(repr(float(c)) for c in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def test_verify_track_fails_a_track_through_an_obstacle(fig10, tmp_path, capsys) -> None:
    scenario, _ = fig10
    doc = tmp_path / "fig10.yaml"
    doc.write_text(yaml.safe_dump(_builtin("paper-fig10")), encoding="utf-8")
    low, high = tmp_path / "low.csv", tmp_path / "high.csv"
    _write_track(low, [(0, 0, 0, 100, 50), (80, 4000, 0, 100, 50)])  # through E1
    _write_track(high, [(0, 0, 0, 2400, 50), (80, 4000, 0, 2400, 50)])  # above all
    assert main(["verify", str(doc), str(low)]) == 1
    out = capsys.readouterr().out
    assert "'E1'" in out and "breaches" in out
    assert main(["verify", str(doc), str(high)]) == 0
    out = capsys.readouterr().out
    assert "clearance" in out and "every margin kept" in out


def test_verify_track_names_a_missing_column(tmp_path, capsys) -> None:
    track = tmp_path / "track.csv"
    track.write_text("t,x,y,h\n0,0,0,0\n", encoding="utf-8")
    assert main(["verify", "paper-fig10", str(track)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "v: is a required column" in err


def test_simulate_without_bluesky_is_one_line_exit_2(fig10, tmp_path, capsys,
                                                     monkeypatch) -> None:
    scenario, result = fig10
    doc = tmp_path / "fig10.yaml"
    doc.write_text(yaml.safe_dump(_builtin("paper-fig10", origin=ORIGIN,
                                           start_time=START_TIME)), encoding="utf-8")
    saved = tmp_path / "fig10.result.json"
    write_result(result, saved)
    monkeypatch.setitem(sys.modules, "bluesky", None)  # import bluesky raises ImportError
    out = tmp_path / "track.csv"
    assert main(["simulate", str(saved), "--scenario", str(doc), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "BlueSky is not installed" in err
    assert not out.exists()


def test_zurich_flown_in_bluesky_arrives_on_time(tmp_path, capsys) -> None:
    pytest.importorskip("bluesky")
    result = plan("zurich", weight=100, time_limit=60)
    assert result.status == "ok" and not result.refined.is_empty, result.message
    saved, track, scn = tmp_path / "z.result.json", tmp_path / "z.csv", tmp_path / "z.scn"
    write_result(result, saved)
    assert main(["simulate", str(saved), "--scenario", "zurich", "--out", str(track),
                 "--scenario-out", str(scn)]) == 0
    assert "passed its last waypoint" in capsys.readouterr().out
    assert scn.read_text(encoding="utf-8").count("RTA ") >= 2
    with open(track, encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["t", "x", "y", "h", "v", "lat", "lon", "alt", "time"]
    t = [float(r["t"]) for r in rows]
    assert t[0] == 0.0 and abs(t[-1] - result.refined.t[-1]) < 2.0
    end = rows[-1]
    assert math.hypot(float(end["x"]) - 4000, float(end["y"])) < 30  # at the goal
    assert rows[0]["time"] == "2026-12-15T09:00:00Z"
    code = main(["verify", "zurich", str(track), "--plan", str(saved)])
    out = capsys.readouterr().out
    assert code in (0, 1)
    clearance = [ln for ln in out.splitlines() if ln.strip().startswith("clearance")]
    assert len(clearance) == 1 and " m from " in clearance[0]
    flown = float(clearance[0].split()[1])
    assert 0 < flown < result.metrics["refined"]["clearance"] + 5
    assert ("every margin kept" in out) == (code == 0)
    if flown < 19.9:  # the margin is 20 m
        assert code == 1
    assert "arrival error" in out and "cross-track max" in out


def test_the_same_plan_always_flies_the_same_track(fig10) -> None:
    """Two flights in one process fly alike (BlueSky's own reset between them did not:
    each flight now has a fresh process)."""
    pytest.importorskip("bluesky")
    from traj4d.simulate import fly_in_bluesky

    scenario, result = fig10
    first, second = (fly_in_bluesky(result, scenario, dt=1.0) for _ in range(2))
    assert first.arrived and second.arrived
    for name in ("t", "x", "y", "h", "v", "lat", "lon", "alt"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    assert abs(first.t[-1] - result.refined.t[-1]) < 2.0


def test_the_tolerance_thins_the_bluesky_waypoints() -> None:
    """``--tolerance`` reaches the bluesky export: a looser tolerance, fewer waypoints."""
    s = load_scenario("zurich")
    result = plan(s, weight=100)
    counts = [sum(1 for line in export_text(result, s, "bluesky", simplify=tol).splitlines()
                  if ">DEFWPT" in line) for tol in (1.0, 10.0)]
    assert counts[1] < counts[0]


def test_export_takes_the_aircraft_type_for_bluesky_only(tmp_path) -> None:
    s = load_scenario("zurich")
    result = plan(s, weight=100, refine=False)
    path = tmp_path / "r.json"
    write_result(result, path)
    out = tmp_path / "z.scn"
    assert main(["export", str(path), "--scenario", "zurich", "--format", "bluesky",
                 "--aircraft", "ec35", "--out", str(out)]) == 0
    assert " EC35 " in next(line for line in out.read_text().splitlines() if ">CRE " in line)
    assert main(["export", str(path), "--scenario", "zurich", "--format", "csv",
                 "--aircraft", "EC35", "--out", str(tmp_path / "z.csv")]) == 2
    assert not (tmp_path / "z.csv").exists()
