"""A start is a state: traj4d.State, the scenario's start keys, a trajectory's state at an
instant, splicing a replanned flight, the verifier's first turn and clock, the refinement's
start heading and clock (src/traj4d/state.py and what uses it)."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

import traj4d
from traj4d import kinematics
from traj4d.cli import main
from traj4d.errors import ScenarioError
from traj4d.expressions import parse_expression
from traj4d.geometry.motion import Constant, ObstacleSpec, TimeExpression, Track, TrackCoordinate
from traj4d.io import read_result, write_result
from traj4d.result import Result
from traj4d.scenario import builtin_scenarios, load_scenario
from traj4d.schema import scenario_schema
from traj4d.state import (
    State,
    StateError,
    heading_of,
    path_angle_of,
)
from traj4d.trajectory import Trajectory
from traj4d.verification import check_metrics, verify

# -- helpers ----------------------------------------------------------------------------


def fig10() -> dict[str, Any]:
    return yaml.safe_load(builtin_scenarios()["paper-fig10"].read_text())


def east_flight(**start: Any) -> dict[str, Any]:
    """A document: fly east from (0, 0, 250) to (3000, 0, 250) with no obstacles."""
    doc = fig10()
    doc["start"] = {"x": 0, "y": 0, "h": 250, "v": 60, **start}
    doc["goal"] = {"x": 3000, "y": 0, "h": 250}
    doc["space"] = {"length": 3000, "width": 1000, "height": 500}
    doc["grid"] = {"nx": 30, "ny": 10, "nh": 5, "nt": 200, "horizon": 200, "depth": 2}
    doc["obstacles"] = []
    return doc


def refused(tmp_path: Path, doc: dict[str, Any]) -> ScenarioError:
    path = tmp_path / "scen.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert str(err).startswith(f"{path}: {err.field}: ") and "\n" not in str(err)
    return err


def samples(t0: float, xs, v: float = 60.0, h: float = 250.0) -> Trajectory:
    """Samples along the x axis at constant speed ``v`` from ``t0``."""
    x = np.asarray(xs, float)
    return Trajectory.from_points(t0 + x / v, np.column_stack([x, 0 * x, 0 * x + h]),
                                  np.full(x.size, v))


# -- State --------------------------------------------------------------------------------


def test_state_defaults_and_numbers() -> None:
    s = State(1, 2, 3, 4)
    assert (s.heading, s.path_angle, s.t) == (None, None, 0.0)
    assert all(type(getattr(s, k)) is float for k in ("x", "y", "h", "v", "t"))
    np.testing.assert_array_equal(s.position, [1.0, 2.0, 3.0])
    assert State(0, 0, 0, 1, heading=-0.0).heading == 0.0 and math.copysign(
        1, State(0, 0, 0, 1, heading=-0.0).heading) == 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.heading = 3.0  # type: ignore[misc]
    assert traj4d.State is State


@pytest.mark.parametrize(("kwargs", "field", "rule"), [
    ({"x": math.nan}, "x", "finite"),
    ({"t": math.inf}, "t", "finite"),
    ({"v": -1.0}, "v", ">= 0"),
    ({"h": True}, "h", "must be a number"),
    ({"v": "3"}, "v", "must be a number"),
    ({"heading": 360.0}, "heading", "< 360"),
    ({"heading": -0.5}, "heading", ">= 0"),
    ({"heading": math.nan}, "heading", "finite"),
    ({"path_angle": 90.5}, "path_angle", "<= 90"),
    ({"path_angle": -91.0}, "path_angle", ">= -90"),
    ({"heading": 10.0, "path_angle": 90.0}, "heading", "vertical motion has no heading"),
    ({"heading": 10.0, "path_angle": -90.0}, "heading", "vertical motion has no heading"),
])
def test_state_refuses_naming_the_field(kwargs: dict, field: str, rule: str) -> None:
    args = {"x": 0.0, "y": 0.0, "h": 0.0, "v": 1.0, **kwargs}
    with pytest.raises(StateError) as info:
        State(**args)
    assert info.value.field == field and rule in info.value.rule
    assert str(info.value).startswith(f"{field}: ")


def test_state_at_rest_may_keep_its_heading() -> None:
    s = State(0, 0, 0, 0.0, heading=270.0, path_angle=-5.0, t=3.5)
    assert (s.heading, s.path_angle, s.t) == (270.0, -5.0, 3.5)
    assert State(0, 0, 0, 5.0, path_angle=90.0).heading is None


def test_headings_are_clockwise_from_north() -> None:
    assert heading_of(0, 1) == 0.0
    assert heading_of(1, 0) == 90.0
    assert heading_of(0, -1) == 180.0
    assert heading_of(-1, 0) == 270.0
    assert heading_of(0, 0) is None
    # a hair west of north wraps to just below 360 or to 0, never to 360
    for dx in (-1e-300, -1e-17, -1e-9):
        assert 0.0 <= heading_of(dx, 1.0) < 360.0
    assert path_angle_of(3, 4, 5) == pytest.approx(45.0)
    assert path_angle_of(0, 0, -2) == -90.0 and path_angle_of(0, 0, 0) is None


# -- the scenario's start ------------------------------------------------------------------


def test_start_keys_load_into_a_state(tmp_path: Path) -> None:
    s = load_scenario(east_flight(heading=90, path_angle="2.5", t=12))
    assert isinstance(s.start, State)
    assert s.start == State(0.0, 0.0, 250.0, 60.0, heading=90.0, path_angle=2.5, t=12.0)
    s = load_scenario(east_flight(heading=None, path_angle=None))
    assert s.start == State(0.0, 0.0, 250.0, 60.0)


def test_scenarios_without_the_keys_load_as_before() -> None:
    for name in ("paper-fig10", "paper-fig12", "downtown"):
        s = load_scenario(name)
        assert (s.start.heading, s.start.path_angle, s.start.t) == (None, None, 0.0)
    assert load_scenario("paper-fig10").start == State(0.0, 0.0, 250.0, 60.0)


@pytest.mark.parametrize(("start", "field", "rule"), [
    ({"heading": 360}, "start.heading", "must be < 360 (got 360)"),
    ({"heading": -10}, "start.heading", "must be >= 0 (got -10)"),
    ({"heading": True}, "start.heading", "not a boolean"),
    ({"heading": "east"}, "start.heading", "must be a number"),
    ({"path_angle": 95}, "start.path_angle", "must be <= 90 (got 95)"),
    ({"path_angle": -60}, "start.path_angle", "[-max_path_angle, max_path_angle] = [-50, 50]"),
    ({"t": -1}, "start.t", "must be >= 0 (got -1)"),
    ({"t": 200}, "start.t", "must be < grid.horizon 200"),
    ({"t": math.nan}, "start.t", "finite"),
    ({"yaw": 3}, "start.yaw", "unknown key"),
])
def test_bad_start_keys_are_refused(tmp_path: Path, start: dict, field: str, rule: str) -> None:
    doc = east_flight(**start)
    err = refused(tmp_path, doc)
    assert err.field == field, str(err)
    assert rule in err.rule, str(err)


def test_bad_start_key_exits_2_from_the_cli(tmp_path: Path, capsys) -> None:
    path = tmp_path / "scen.yaml"
    path.write_text(yaml.safe_dump(east_flight(heading=400), sort_keys=False))
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"traj4d: {path}: start.heading: must be < 360 (got 400)"


MOVER = {"name": "M", "type": "ellipsoid", "center": ["-1000 + 200 * t", 0, 250],
         "semi_axes": [100, 100, 100]}


def test_start_is_checked_free_at_its_own_time(tmp_path: Path) -> None:
    # the mover sits on the start at t = 5, far from it at t = 0 and t = 10
    assert load_scenario(east_flight(t=0) | {"obstacles": [MOVER]}).start.t == 0
    assert load_scenario(east_flight(t=10) | {"obstacles": [MOVER]}).start.t == 10
    err = refused(tmp_path, east_flight(t=5) | {"obstacles": [MOVER]})
    assert err.field == "start" and "obstacle 'M'" in err.rule and "at t = 5" in err.rule


def test_schema_has_the_start_keys() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = scenario_schema()
    props = schema["$defs"]["Start"]["properties"]
    assert props["heading"]["anyOf"][0] == {"type": "number", "minimum": 0,
                                            "exclusiveMaximum": 360}
    assert props["path_angle"]["anyOf"][0] == {"type": "number", "minimum": -90,
                                               "maximum": 90}
    assert props["t"]["anyOf"][0] == {"type": "number", "minimum": 0}
    assert schema["$defs"]["Start"]["required"] == ["x", "y", "h", "v"]
    validator = jsonschema.Draft202012Validator(schema)
    assert validator.is_valid(east_flight(heading=359.5, path_angle=-3, t=4))
    assert validator.is_valid(east_flight(heading=None))
    for bad in ({"heading": 360}, {"path_angle": -90.5}, {"t": -2}, {"yaw": 1}):
        assert not validator.is_valid(east_flight(**bad)), bad


# -- a trajectory's state at an instant ----------------------------------------------------

# from t0 = 12: east 100 ft accelerating 10 -> 30 ft/s (5 s, a = 4), then 60 ft north and
# 80 up (100 ft, a path angle of atan(80/60) = 53.13 deg) slowing 30 -> 10 ft/s (5 s, a = -4)
HAND = Trajectory.from_path([[0, 0, 0], [100, 0, 0], [100, 60, 80]], [10, 30, 10], t0=12.0)
CLIMB = math.degrees(math.atan2(80, 60))


def test_from_path_starts_at_t0_and_the_flight_time_is_the_span() -> None:
    np.testing.assert_allclose(HAND.t, [12.0, 17.0, 22.0])
    assert HAND.duration == 10.0
    m = HAND.metrics(kd=0.5, kt=2.0)
    assert m == {"distance": 200.0, "time": 10.0, "cost": 0.5 * 200 + 2.0 * 10}


@pytest.mark.parametrize(("t", "expected"), [
    # at a sample: the sample, and the segment that starts there
    (12.0, State(0, 0, 0, 10, heading=90, path_angle=0, t=12.0)),
    # 2.5 s into the first segment: s = 10 * 2.5 + 4 * 2.5^2 / 2 = 37.5, v = 20
    (14.5, State(37.5, 0, 0, 20, heading=90, path_angle=0, t=14.5)),
    (17.0, State(100, 0, 0, 30, heading=0, path_angle=CLIMB, t=17.0)),
    # 2.5 s into the second: s = 30 * 2.5 - 4 * 2.5^2 / 2 = 62.5 of 100, v = 20
    (19.5, State(100, 37.5, 50, 20, heading=0, path_angle=CLIMB, t=19.5)),
    # the last sample: the last segment's direction
    (22.0, State(100, 60, 80, 10, heading=0, path_angle=CLIMB, t=22.0)),
])
def test_state_at_by_hand(t: float, expected: State) -> None:
    got = HAND.state_at(t)
    for key in ("x", "y", "h", "v", "heading", "path_angle", "t"):
        assert getattr(got, key) == pytest.approx(getattr(expected, key), abs=1e-12), key


def test_state_at_a_sample_is_the_sample_exactly() -> None:
    rng = np.random.default_rng(4)
    p = np.cumsum(rng.uniform(-50, 50, (9, 3)), axis=0)
    traj = Trajectory.from_path(p, rng.uniform(5, 40, 9), t0=3.25)
    for k in range(len(traj)):
        s = traj.state_at(traj.t[k])
        assert (s.x, s.y, s.h, s.v, s.t) == (*traj.points[k], traj.v[k], traj.t[k])
        d = traj.points[min(k + 1, len(traj) - 1)] - traj.points[min(k, len(traj) - 2)]
        assert s.heading == pytest.approx(math.degrees(math.atan2(d[0], d[1])) % 360)


def test_state_at_agrees_with_the_flight_law() -> None:
    times = np.linspace(HAND.t[0], HAND.t[-1], 41)
    pos = HAND.position_at(times)
    for t, p in zip(times, pos, strict=True):
        s = HAND.state_at(float(t))
        np.testing.assert_allclose(s.position, p, atol=1e-12)
        k = 0 if t < 17.0 else 1
        acc = kinematics.acceleration(HAND.v[k], HAND.v[k + 1], 5.0)
        assert s.v == pytest.approx(float(kinematics.speed(HAND.v[k], acc, t - HAND.t[k])))


def test_state_at_without_direction_and_outside() -> None:
    up = Trajectory.from_path([[0, 0, 0], [0, 0, 10]], [2, 2])
    s = up.state_at(1.0)
    assert s.heading is None and s.path_angle == 90.0 and s.h == pytest.approx(2.0)
    hover = Trajectory.from_points([0, 4], [[1, 2, 3], [1, 2, 3]], [0, 0])
    s = hover.state_at(2.0)
    assert (s.x, s.y, s.h, s.v, s.heading, s.path_angle) == (1, 2, 3, 0, None, None)
    one = Trajectory.from_points([7.0], [[1, 2, 3]], [4])
    assert one.state_at(7.0) == State(1, 2, 3, 4, t=7.0)
    for t in (11.999, 22.001):
        with pytest.raises(ValueError, match="outside the trajectory's times"):
            HAND.state_at(t)
    with pytest.raises(ValueError, match="no samples"):
        Trajectory.empty().state_at(0.0)


def test_until_and_after_cut_on_the_flight_law() -> None:
    head, tail = HAND.until(19.5), HAND.after(19.5)
    np.testing.assert_allclose(head.t, [12.0, 17.0, 19.5])
    np.testing.assert_allclose(tail.t, [19.5, 22.0])
    np.testing.assert_allclose(head.points[-1], [100, 37.5, 50], atol=1e-12)
    np.testing.assert_array_equal(tail.points[0], head.points[-1])
    for part in (head, tail):  # eq. 57 on the cut segments too
        expected = 2 * part.segment_lengths / (part.v[:-1] + part.v[1:])
        np.testing.assert_allclose(np.diff(part.t), expected, rtol=1e-12)
    # the vehicle is where it was, at every instant
    for part in (head, tail):
        times = np.linspace(part.t[0], part.t[-1], 17)
        np.testing.assert_allclose(part.position_at(times), HAND.position_at(times), atol=1e-9)
    # at a sample, the sample is not doubled
    assert len(HAND.until(17.0)) == 2 and len(HAND.after(17.0)) == 2
    assert len(HAND.until(12.0)) == 1 and len(HAND.after(22.0)) == 1


# -- splicing a replanned flight, and the verifier on it -----------------------------------


def test_spliced_flight_verifies_as_one() -> None:
    s = load_scenario(east_flight())
    plan = samples(0.0, np.arange(0, 3001, 100))
    assert verify(s, plan).ok
    t_cut = 4.5  # replan at x = 270, between the samples at 200 and 300
    start = plan.state_at(t_cut)
    assert (start.x, start.heading, start.path_angle, start.t) == (270.0, 90.0, 0.0, 4.5)
    # the new plan: a dog-leg north of the line, 10 deg turns, speeding up then slowing
    pts = np.array([[270, 0, 250], [1000, 120, 250], [2000, 120, 250], [3000, 0, 250]], float)
    second = Trajectory.from_path(pts, [60.0, 70.0, 70.0, 60.0], t0=start.t)
    # (refined: the exact goal; a replanned start lays its own search grid, from itself)
    replanned = dataclasses.replace(s, start=start)
    assert verify(replanned, second, kind="refined").ok
    joined = plan.splice(second)
    np.testing.assert_array_equal(joined.t[:3], plan.t[:3])
    assert joined.t[3] == 4.5 and len(joined) == 3 + len(second)
    for kind in ("coarse", "refined"):
        assert verify(s, joined, kind=kind).ok, str(verify(s, joined, kind=kind))
    # a second flight that does not start at the first one's state cannot be spliced
    off = Trajectory.from_path(pts + [0, 1e-3, 0], [60.0, 70.0, 70.0, 60.0], t0=start.t)
    with pytest.raises(ValueError, match="away from the first one's position"):
        plan.splice(off)
    slow = Trajectory.from_path(pts, [59.0, 70.0, 70.0, 60.0], t0=start.t)
    with pytest.raises(ValueError, match="speed"):
        plan.splice(slow)


def test_verifier_holds_the_first_sample_to_the_start_time() -> None:
    s = load_scenario(east_flight(t=5))
    assert verify(s, samples(5.0, np.arange(0, 3001, 100))).ok
    res = verify(s, samples(0.0, np.arange(0, 3001, 100)))
    assert {v.rule for v in res.violations} == {"time_start"}
    assert "not at the start's t 5 s" in str(res)


def _turn_rules(heading: float | None, kind: str = "coarse") -> set[str]:
    s = load_scenario(east_flight(heading=heading))
    return {v.rule for v in verify(s, samples(0.0, np.arange(0, 3001, 100)), kind=kind).violations}


def test_verifier_limits_the_first_turn_from_the_start_heading() -> None:
    # the flight heads east (90): fig10's max_heading_change is 30 deg, yaw_rate_max 40 deg/s
    assert _turn_rules(None) == set()
    assert _turn_rules(90) == set()
    assert _turn_rules(61) == set()
    assert _turn_rules(119.5) == set()
    assert _turn_rules(59) == {"heading_change"}  # 31 deg: more than max_heading_change
    assert _turn_rules(0) == {"heading_change", "yaw_rate"}  # 90 deg > 40 deg/s x 1.67 s
    assert _turn_rules(270) == {"heading_change", "yaw_rate"}  # 180 deg > 40 x 1.67
    # refined: the yaw rate over the first interval (1.67 s) alone
    assert _turn_rules(30, "refined") == set()  # 60 deg in 1.67 s = 36 deg/s
    assert _turn_rules(0, "refined") == {"yaw_rate"}  # 90 deg in 1.67 s = 54 deg/s
    message = str(verify(load_scenario(east_flight(heading=0)),
                         samples(0.0, np.arange(0, 3001, 100))))
    assert "sample 0: heading change 90 deg > max_heading_change 30 deg" in message
    assert "from the start heading 0 deg" in message


def test_verifier_turn_from_a_start_heading_wraps_across_north() -> None:
    # a flight heading 10 deg from a start heading 350: a turn of 20 deg, not 340
    d = np.array([math.sin(math.radians(10)), math.cos(math.radians(10)), 0.0])
    pts = np.array([0, 0, 250]) + np.arange(0, 3001, 100)[:, None] * d
    traj = Trajectory.from_path(pts, np.full(len(pts), 60.0))
    goal = {"goal": {"x": float(pts[-1, 0]), "y": float(pts[-1, 1]), "h": 250}}

    def turn_rules(heading: float) -> set[str]:
        s = load_scenario(east_flight(heading=heading) | goal)
        return {v.rule for v in verify(s, traj).violations} & {"heading_change", "yaw_rate"}

    assert turn_rules(350) == set()
    assert turn_rules(330) == {"heading_change"}  # 40 deg


def test_moving_obstacle_is_checked_on_the_start_clock(tmp_path: Path) -> None:
    # a sphere crosses the line y = 0 northward at x = 1200 at t = 20 (80 ft/s); a flight
    # east at 60 ft/s from t = 0 is there then, one that starts at t = 20 is at x = 0
    crossing = {"name": "X", "type": "ellipsoid", "center": [1200, "-1600 + 80 * t", 250],
                "semi_axes": [100, 100, 100]}
    late = load_scenario(east_flight(t=20) | {"obstacles": [crossing]})
    early = load_scenario(east_flight(t=0) | {"obstacles": [crossing]})
    xs = np.arange(0, 3001, 100)
    assert verify(late, samples(20.0, xs), kind="refined").ok
    hit = verify(early, samples(0.0, xs), kind="refined")
    assert {v.rule for v in hit.violations} == {"collision"} and "'X'" in str(hit)


def test_result_file_keeps_a_late_start(tmp_path: Path) -> None:
    s = load_scenario(east_flight(t=12.5))
    coarse = samples(12.5, np.arange(0, 3001, 100))
    metrics = {"coarse": coarse.metrics(s.cost.kd, s.cost.kt),
               "refined": Trajectory.empty().metrics(s.cost.kd, s.cost.kt)}
    assert metrics["coarse"]["time"] == pytest.approx(50.0)
    path = tmp_path / "r.json"
    write_result(Result(s.name, "ok", "", coarse, Trajectory.empty(), metrics), path)
    back = read_result(path)
    np.testing.assert_array_equal(back.coarse.t, coarse.t)
    assert back.coarse.t[0] == 12.5
    assert check_metrics(back, s) == []
    assert verify(s, back.coarse).ok


# -- the refinement's clock and start direction --------------------------------------------


def test_the_nlp_clock_moves_every_time_function() -> None:
    from traj4d.refine.clock import from_zero, on_start_clock, shifted

    expr = TimeExpression(parse_expression("100 + 10 * t + sin(t)", ("t",)))
    moved = shifted(expr, 5.0)
    ts = np.array([0.0, 1.5, 7.0])
    np.testing.assert_allclose(moved.value(ts), expr.value(ts + 5.0), rtol=1e-15)
    lo, hi = moved.bounds(np.array([0.0]), np.array([2.0]))
    lo0, hi0 = expr.bounds(np.array([5.0]), np.array([7.0]))
    np.testing.assert_allclose([lo[0], hi[0]], [lo0[0], hi0[0]], rtol=1e-12)
    track = Track(times=np.array([0.0, 10.0]), points=np.array([[0, 0, 0], [100, 0, 0.0]]))
    coord = shifted(TrackCoordinate(track, 0), 4.0)
    np.testing.assert_allclose(coord.value(np.array([0.0, 6.0])), [40.0, 100.0])
    assert shifted(Constant(3.0), 4.0) == Constant(3.0)

    s = load_scenario(east_flight(t=20) | {"obstacles": [
        {"name": "X", "type": "ellipsoid", "center": [1200, "-1600 + 80 * t", 250],
         "semi_axes": [100, 100, 100], "active": [10, 90]},
        {"name": "S", "type": "cuboid", "center": [2000, 300, 250], "size": [50, 50, 50]}]})
    view = on_start_clock(s)
    assert view.start.t == 0.0 and view.grid.horizon == 180.0
    assert view.search_grid is s.search_grid
    moved_spec: ObstacleSpec = view.obstacles[0]
    assert moved_spec.active == (-10.0, 70.0)
    assert moved_spec.anchor[1].value(np.array([0.0]))[0] == pytest.approx(0.0)  # at t = 20
    assert view.obstacles[1] is s.obstacles[1]  # static: untouched
    at_zero = load_scenario(east_flight())
    assert on_start_clock(at_zero) is at_zero
    late = samples(20.0, [0, 100, 200])
    np.testing.assert_allclose(from_zero(late).t, late.t - 20.0)


def test_refinement_keeps_the_start_heading_path_angle_and_time() -> None:
    from traj4d.refine import refine

    # start 50 deg left of the goal's direction and climbing 3 deg, at t = 10
    s = load_scenario(east_flight(heading=40, path_angle=3, t=10))
    coarse = Trajectory.from_path([[0, 0, 250], [600, 400, 270], [1800, 300, 260],
                                   [3000, 0, 250]], [60, 70, 80, 80], t0=10.0)
    out = refine(s, coarse)
    assert out.status == "ok", out.message
    traj = out.trajectory
    assert verify(s, traj, kind="refined").ok
    assert traj.t[0] == 10.0
    first = traj.state_at(10.0)
    assert first.heading == pytest.approx(40.0, abs=1e-4)
    assert first.path_angle == pytest.approx(3.0, abs=1e-4)
    # without them the optimum leaves far more directly toward the goal
    free = refine(load_scenario(east_flight(t=10)), coarse)
    assert free.status == "ok", free.message
    assert abs(free.trajectory.state_at(10.0).heading - 40.0) > 10.0


def test_copy_of_fig10_with_start_keys_still_loads(tmp_path: Path) -> None:
    doc = copy.deepcopy(fig10())
    doc["start"].update({"heading": 90, "path_angle": 0, "t": 0})
    s = load_scenario(doc)
    base = load_scenario("paper-fig10")
    assert dataclasses.replace(s, source=base.source, start=base.start) == base


def test_refinement_sees_moving_obstacles_on_the_start_clock() -> None:
    from traj4d.refine import refine

    # the sphere crosses the line y = 0 at x = 1200 at t = 34.5, when the fastest straight
    # flight east from t = 20 is about there; the warm start passes south of it after it
    # crossed. On a clock reset to 0 the NLP sees the sphere cross 20 s later, flies
    # straight into it and the refinement fails (found so by disabling refine/clock.py).
    crossing = {"name": "X", "type": "ellipsoid", "center": [1200, "50 * (t - 34.5)", 250],
                "semi_axes": [200, 200, 200]}
    s = load_scenario(east_flight(t=20) | {"obstacles": [crossing]})
    fast = samples(20.0, np.arange(0, 3001, 100), v=100.0)  # at x = 1200 at t = 32
    assert "collision" in {v.rule for v in verify(s, fast, kind="refined").violations}
    coarse = Trajectory.from_path([[0, 0, 250], [800, -400, 250], [1600, -400, 250],
                                   [3000, 0, 250]], [60, 60, 60, 60], t0=20.0)
    assert verify(s, coarse, kind="refined").ok
    out = refine(s, coarse)
    assert out.status == "ok", out.message
    assert out.trajectory.t[0] == 20.0
    assert verify(s, out.trajectory, kind="refined").ok


def test_speed_at_follows_the_time_law_and_is_clamped() -> None:
    from traj4d.trajectory import Trajectory

    traj = Trajectory(np.array([0.0, 10.0, 30.0]), np.array([0.0, 100.0, 500.0]),
                      np.zeros(3), np.full(3, 50.0), np.array([5.0, 15.0, 25.0]))
    got = traj.speed_at(np.array([-1.0, 0.0, 5.0, 10.0, 20.0, 30.0, 99.0]))
    np.testing.assert_allclose(got, [5.0, 5.0, 10.0, 15.0, 20.0, 25.0, 25.0])
    # the speed state_at reports, at every instant
    for t in (2.5, 12.0, 29.0):
        assert traj.speed_at(np.array([t]))[0] == pytest.approx(traj.state_at(t).v)
