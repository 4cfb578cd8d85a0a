"""Flying a mission through a world learned in flight (traj4d.fly, src/traj4d/flight/).

The worlds are the paper's Fig. 10 with one obstacle the planner does not know
(or knows wrongly), placed from the first plan, so each test says what it is about:
a pop-up across the path, one too close to avoid, a wall that closes the goal off,
a mover whose forecast is wrong, an obstacle announced at a time.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import traj4d
from traj4d.errors import ResultFormatError
from traj4d.flight import FlightStatus, fly, read_flight, verify_flight, write_flight
from traj4d.flight.record import flight_from_json, flight_to_json
from traj4d.geometry.motion import Constant, Track
from traj4d.geometry.world import World
from traj4d.scenario import Belief, Sensing, load_scenario
from traj4d.verification import verify


@pytest.fixture(scope="module")
def fig10():
    s = load_scenario("paper-fig10")
    return s, traj4d.plan(s)


def ball(s, name: str, centre, radius: float):
    """An ellipsoid of the scenario's kind, fixed at ``centre``."""
    return replace(s.obstacles[0], name=name, anchor=tuple(Constant(float(c)) for c in centre),
                   dims=(Constant(radius),) * 3)


def with_unknown(s, spec, belief: Belief, sensing: Sensing):
    return replace(s, obstacles=s.obstacles + (spec,), beliefs=(belief,), sensing=sensing)


def truth_free(s, traj) -> bool:
    return bool(World(s.obstacles).segments_free(traj.points[:-1], traj.points[1:], traj.t[:-1],
                                                 traj.t[1:], traj.v[:-1], traj.v[1:]).all())


@pytest.fixture(scope="module")
def popup_flight(fig10):
    s, first = fig10
    popup = ball(s, "popup", first.refined.position_at(np.array([70.0]))[0], 300.0)
    world = with_unknown(s, popup, Belief("popup", known=False), Sensing(1500.0, 1.0, 2.0))
    return world, fly(world)


def test_a_popup_across_the_plan_is_sensed_and_flown_around(popup_flight) -> None:
    s, flight = popup_flight
    assert flight.status is FlightStatus.ARRIVED, flight.message
    assert [(e.kind, e.obstacle, e.valid) for e in flight.events] == [("sensed", "popup", False)]
    event = flight.events[0]
    assert event.distance is not None and event.distance < 1500.0
    assert event.plan == flight.pieces[1].plan and flight.plans[event.plan].used
    assert len(flight.pieces) == 2 and flight.plans[event.plan].kind == "refined"
    # the first plan would have flown through it; the flight does not
    assert not truth_free(s, flight.plans[0].trajectory)
    assert truth_free(s, flight.flown)
    assert verify_flight(s, flight).ok
    assert flight.metrics["replan_latency"]["replans"] >= 1


def test_a_plan_slower_than_its_latency_is_counted_late(popup_flight) -> None:
    from traj4d.flight.check import latency_summary

    s, flight = popup_flight
    plans = list(flight.plans)
    assert latency_summary(plans)["late"] == 0  # every replan in time here
    k = flight.pieces[1].plan
    window = plans[k].start.t - plans[k].made_at  # from the event to the splice
    assert window >= s.sensing.latency - 1e-9
    plans[k] = replace(plans[k], compute_seconds=window + 0.01)
    assert latency_summary(plans)["late"] == 1
    plans[k] = replace(plans[k], used=False)  # a late plan not spliced in is not counted
    assert latency_summary(plans)["late"] == 0


def test_the_replan_starts_from_the_committed_state_at_the_event_plus_the_latency(
        popup_flight) -> None:
    s, flight = popup_flight
    old, new = flight.plans[0], flight.plans[flight.pieces[1].plan]
    tc = new.start.t
    assert tc >= new.made_at + s.sensing.latency - 1e-9
    assert tc <= float(old.trajectory.t[-1])  # on the old plan, never extrapolated past it
    at = old.trajectory.state_at(tc)
    assert np.allclose([new.start.x, new.start.y, new.start.h], at.position, atol=1e-9)
    assert new.start.v == pytest.approx(at.v, abs=1e-9)
    assert new.start.heading == pytest.approx(at.heading, abs=1e-9)


def test_the_splice_has_no_jump_in_position_speed_or_heading(popup_flight) -> None:
    s, flight = popup_flight
    tc = flight.pieces[1].t0
    flown, new = flight.flown, flight.plans[flight.pieces[1].plan].trajectory
    i = int(np.flatnonzero(flown.t == tc)[0])
    assert np.allclose(flown.points[i], new.points[0], atol=1e-9)
    assert flown.v[i] == pytest.approx(new.v[0], abs=1e-9)
    # the heading change at the splice, over the time of the segment leaving it
    d_in, d_out = flown.points[i] - flown.points[i - 1], flown.points[i + 1] - flown.points[i]
    turn = abs((math.degrees(math.atan2(d_out[0], d_out[1]) - math.atan2(d_in[0], d_in[1]))
                + 180.0) % 360.0 - 180.0)
    dt = flown.t[i + 1] - flown.t[i]
    assert turn <= math.degrees(s.vehicle.yaw_rate_max) * dt * (1 + 1e-4) + 1e-9
    assert verify_flight(s, flight).ok


def test_a_popup_too_close_to_avoid_is_reported_as_a_collision(fig10) -> None:
    s, first = fig10
    popup = ball(s, "popup", first.refined.position_at(np.array([41.0]))[0], 700.0)
    world = with_unknown(s, popup, Belief("popup", known=False), Sensing(200.0, 1.0, 1.0))
    flight = fly(world)
    assert flight.status is FlightStatus.COLLISION
    assert "popup" in flight.message
    assert not flight  # only an arrival is truthy
    check = verify_flight(world, flight)
    assert "collision" in check.rules  # the file says what happened: a real breach
    assert not any(r not in ("collision",) for r in check.rules)


def test_a_goal_closed_off_in_flight_holds_the_vehicle_on_a_verified_fallback(fig10) -> None:
    s, _ = fig10
    wall = replace(s.obstacles[4], name="wall",
                   anchor=(Constant(9300.0), Constant(0.0), Constant(1250.0)),
                   dims=(Constant(100.0), Constant(2600.0), Constant(2600.0)))
    world = with_unknown(s, wall, Belief("wall", known=False), Sensing(2000.0, 1.0, 0.5))
    flight = fly(world, max_replans=8)
    assert flight.status is FlightStatus.HELD, flight.message
    last = flight.plans[flight.pieces[-1].plan]
    assert last.kind == "fallback" and "braking to a hover" in flight.message
    # whether a proof of no path comes within a replan's deadline depends on the machine
    assert "proven" in flight.message or "last replan: timeout" in flight.message
    assert flight.flown.v[-1] == 0.0 and flight.flown.t[-1] == s.grid.horizon
    assert truth_free(world, flight.flown)
    assert verify_flight(world, flight).ok
    # the fallback was checked against what was known then: the wall
    piece = flight.pieces[-1]
    assert verify(replace(world, start=last.start), last.trajectory, kind="refined",
                  to_goal=False).ok and piece.kind == "refined"


def test_a_mover_whose_forecast_is_wrong_is_replanned_around_once_sensed(fig10) -> None:
    s, first = fig10
    p = first.refined.position_at(np.array([60.0]))[0]
    # the truth crosses the path at t = 60 from the south; the forecast keeps it far north
    track = Track(np.array([0.0, 60.0, 200.0]), np.array([p - [0, 1800, 0], p, p + [0, 4200, 0]]))
    truth = replace(ball(s, "mover", p, 350.0), anchor=tuple(track.coordinate(a) for a in range(3)))
    far = Track(np.array([0.0, 200.0]), np.array([p + [0, 5000, 0], p + [0, 5000, 0]]))
    forecast = replace(truth, anchor=tuple(far.coordinate(a) for a in range(3)))
    world = with_unknown(s, truth, Belief("mover", forecast=forecast), Sensing(1500.0, 1.0, 2.0))
    flight = fly(world)
    assert flight.status is FlightStatus.ARRIVED, flight.message
    assert [e.obstacle for e in flight.events] == ["mover"]
    assert not flight.events[0].valid and flight.events[0].plan is not None
    assert not truth_free(world, flight.plans[0].trajectory)  # the forecast misled the plan
    assert truth_free(world, flight.flown) and verify_flight(world, flight).ok


def test_an_obstacle_announced_at_a_time_is_learned_then_wherever_the_vehicle_is(fig10) -> None:
    s, first = fig10
    zone = ball(s, "tfr", first.refined.position_at(np.array([80.0]))[0], 400.0)
    world = with_unknown(s, zone, Belief("tfr", known=False, reveal_at=30.0),
                         Sensing(10.0, 1.0, 2.0))
    flight = fly(world)
    assert flight.status is FlightStatus.ARRIVED, flight.message
    assert [(e.t, e.kind, e.obstacle) for e in flight.events] == [(30.0, "revealed", "tfr")]
    assert flight.plans[1].made_at == 30.0 and flight.plans[1].start.t >= 32.0
    assert verify_flight(world, flight).ok


def test_a_scenario_with_nothing_to_learn_flies_its_one_plan(fig10) -> None:
    s, _ = fig10
    flight = fly(s)
    assert flight.status is FlightStatus.ARRIVED
    assert len(flight.plans) == 1 and not flight.events and len(flight.pieces) == 1
    assert verify_flight(s, flight).ok


def test_the_flight_file_reads_back_and_its_check_catches_tampering(popup_flight,
                                                                    tmp_path) -> None:
    s, flight = popup_flight
    path = tmp_path / "f.json"
    write_flight(flight, path)
    back = read_flight(path)
    assert flight_to_json(back) == flight_to_json(flight)
    assert back.provenance["scenario"]["name"] == s.name and back.provenance["units"] == "ft"
    assert back.provenance["settings"]["max_replans"] == 100
    assert verify_flight(s, back).ok
    doc = json.loads(path.read_text())
    i = len(doc["flown"]["x"]) // 2
    doc["flown"]["y"][i] += 50.0  # flown where no plan went
    assert "plan" in verify_flight(s, flight_from_json(doc)).rules
    doc = json.loads(path.read_text())
    doc["status"] = "held"  # it arrived on a plan
    assert "status" in verify_flight(s, flight_from_json(doc)).rules
    doc["plans"][-1]["start"]["heading"] = 400
    with pytest.raises(ResultFormatError, match=r"plans\[\d+\]\.start\.heading"):
        flight_from_json(doc, "f.json")


def test_fly_refuses_bad_arguments(fig10) -> None:
    s, _ = fig10
    with pytest.raises(ValueError, match="time_limit"):
        fly(s, time_limit=0)
    with pytest.raises(ValueError, match="max_replans"):
        fly(s, max_replans=-1)


def test_an_event_whose_plan_would_start_after_the_flight_ends_changes_nothing(fig10) -> None:
    """No replan from a state extrapolated past the end of the plan: the pop-up is seen
    with the goal 3 s away and a 30 s latency, so the vehicle flies on, and the breach
    is reported."""
    s, first = fig10
    end = float(first.refined.t[-1])
    popup = ball(s, "popup", first.refined.position_at(np.array([end - 2.0]))[0], 60.0)
    world = with_unknown(s, popup, Belief("popup", known=False), Sensing(150.0, 1.0, 30.0))
    flight = fly(world)
    assert len(flight.plans) == 1 and len(flight.pieces) == 1
    assert [(e.obstacle, e.valid, e.plan) for e in flight.events] == [("popup", False, None)]
    assert flight.status is FlightStatus.COLLISION and "popup" in flight.message


def test_a_stopped_simulation_keeps_what_was_flown(popup_flight) -> None:
    s, _ = popup_flight
    calls = {"n": 0}

    def cancel() -> bool:  # stop once the vehicle is in the air
        return calls["n"] > 0

    def progress(what: dict) -> None:
        calls["n"] += 1

    flight = fly(s, progress=progress, cancel=cancel)
    assert flight.status is FlightStatus.STOPPED and "stopped at t 0" in flight.message
    assert len(flight.flown) == 1 and verify_flight(s, flight).rules == ()


def test_a_coarse_replan_ends_at_the_scenarios_goal_grid_point_for_a_fresh_check() -> None:
    """A coarse piece's goal is the goal grid point of the scenario's own grid (laid from
    the scenario's start), also when the check loads the scenario afresh: a grid laid
    from the piece's start would put the goal point elsewhere."""
    flight = fly("paper-fig10-popup", refine=False)
    assert flight.status is FlightStatus.ARRIVED, flight.message
    assert flight.pieces[-1].kind == "coarse" and len(flight.pieces) >= 2
    assert verify_flight(load_scenario("paper-fig10-popup"), flight).ok
