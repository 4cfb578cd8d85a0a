"""The refinement keeps other vehicles' separation: planes in the NLP, the exact check
after every attempt, and never an ``ok`` that breaks a separation.

The case is paper-fig10 planned at W = 100, then another vehicle flying that plan's
refined trajectory the other way (a reciprocal track, meeting it midway) or crossing
its path at the moment it passes, each kept 200 ft from. Every refined flight is
checked twice: by the exact closest approach (``Traffic.clearance``) and by sampling
both flights densely on one clock by the flight law.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from traj4d import OtherVehicle, Planner, Traffic, kinematics
from traj4d.refine import RefineOptions, refine
from traj4d.refine.traffic import VehicleBody, vehicles_of
from traj4d.result import Status
from traj4d.trajectory import Trajectory
from traj4d.validity import Combined

SEPARATION = 200.0


@pytest.fixture(scope="module")
def fig10():
    planner = Planner("paper-fig10")
    plain = planner.solve(weight=100)
    assert plain.status is Status.OK and not plain.refined.is_empty
    return planner, plain


def _reciprocal(traj: Trajectory) -> Trajectory:
    """The same route flown the other way on the same clock: it meets ``traj`` midway."""
    dt = np.diff(traj.t)[::-1]
    return Trajectory(np.r_[traj.t[0], traj.t[0] + np.cumsum(dt)], traj.x[::-1], traj.y[::-1],
                      traj.h[::-1], traj.v[::-1])


def _crossing(traj: Trajectory, x: float, speed: float = 80.0) -> Trajectory:
    """A straight level transit across ``traj``'s path at ``x``, from south to north at
    ``speed``, where ``traj`` is at the instant ``traj`` passes ``x``."""
    tc = float(np.interp(x, traj.x, traj.t))
    pc = traj.position_at(np.array([tc]))[0]
    t = tc + np.arange(-20.0, 21.0)
    return Trajectory(t, np.full_like(t, pc[0]), pc[1] + speed * (t - tc), np.full_like(t, pc[2]),
                      np.full_like(t, speed))


def _sampled_gap(ours: Trajectory, theirs: Trajectory, holds: bool) -> float:
    """The least distance between the two flights sampled at 40,001 instants of one clock
    by the flight law: over both flights, each holding its end points (``holds``), or
    over ``theirs``' own interval only (a transit)."""
    if holds:
        t = np.linspace(min(ours.t[0], theirs.t[0]), max(ours.t[-1], theirs.t[-1]), 40001)
    else:
        t = np.linspace(theirs.t[0], theirs.t[-1], 40001)
    a = ours.position_at(np.clip(t, ours.t[0], ours.t[-1]))
    b = theirs.position_at(np.clip(t, theirs.t[0], theirs.t[-1]))
    return float(np.linalg.norm(a - b, axis=1).min())


def _assert_keeps(traffic: Traffic, flown: Trajectory, other: Trajectory, holds: bool) -> float:
    exact = traffic.clearance(flown.t, flown.points, flown.v)
    assert exact.breaches == ()
    assert exact.closest is not None and exact.closest.distance >= SEPARATION
    sampled = _sampled_gap(flown, other, holds)
    assert sampled >= SEPARATION - 1e-6
    assert exact.closest.distance <= sampled + 1e-9  # exact: never above the sampled one
    return exact.closest.distance


def test_a_reciprocal_track_is_kept_its_separation_by_the_refined_flight(fig10):
    planner, plain = fig10
    other = _reciprocal(plain.refined)
    traffic = Traffic([OtherVehicle("uav2", other, separation=SEPARATION)])
    # the refined flight made without the traffic meets it head-on
    assert traffic.clearance(plain.refined.t, plain.refined.points, plain.refined.v).breaches
    out = planner.solve(weight=100, problem=planner.problem.with_obstacles(traffic))
    assert out.status is Status.OK, out.message
    assert not out.refined.is_empty and out.metrics["refine_preferred"] == "refined"
    # more planes than the obstacles alone: the vehicle's
    assert out.metrics["refine_pairs"] > plain.metrics["refine_pairs"]
    closest = _assert_keeps(traffic, out.refined, other, holds=True)
    assert out.metrics["refined"]["separation"] == pytest.approx(closest, abs=1e-9)
    assert out.metrics["refined"]["separation_obstacle"] == "uav2"


@pytest.mark.parametrize("x", [5000.0, 8500.0])
def test_a_crossing_vehicle_is_passed_ahead_or_behind(fig10, x):
    planner, plain = fig10
    other = _crossing(plain.refined, x)
    traffic = Traffic([OtherVehicle("crosser", other, separation=SEPARATION,
                                    hold_start=False, hold_end=False)])
    # the refined flight made without it is where it crosses, when it crosses
    assert traffic.clearance(plain.refined.t, plain.refined.points, plain.refined.v).breaches
    out = planner.solve(weight=100, problem=planner.problem.with_obstacles(traffic))
    assert out.status is Status.OK, out.message
    flown = out.refined
    _assert_keeps(traffic, flown, other, holds=False)
    # when the refined flight passes the crosser's line, the crosser is ahead of it or
    # behind it, at least the separation away
    t_us = float(np.interp(x, flown.x, flown.t))
    ours, theirs = (q.position_at(np.array([t_us]))[0] for q in (flown, other))
    assert abs(ours[0] - x) < 0.01  # (interpolated linearly in time: within a hair)
    assert float(np.linalg.norm(ours - theirs)) >= SEPARATION


def test_a_replanned_start_meets_the_other_vehicle_on_the_scenario_clock(fig10):
    planner, plain = fig10
    other = _reciprocal(plain.refined)
    traffic = Traffic([OtherVehicle("uav2", other, separation=SEPARATION)])
    problem = planner.problem.with_obstacles(traffic)
    first = planner.solve(weight=100, problem=problem)
    assert first.status is Status.OK, first.message
    state = first.refined.state_at(30.0)
    again = planner.solve(weight=100, problem=problem.with_start(state))
    assert again.status is Status.OK, again.message
    assert again.refined.t[0] == pytest.approx(30.0, abs=1e-9)
    _assert_keeps(traffic, again.refined, other, holds=True)


def test_refine_takes_the_other_vehicles_as_a_list(fig10):
    planner, plain = fig10
    other = _reciprocal(plain.refined)
    vehicle = OtherVehicle("uav2", other, separation=SEPARATION)
    traffic = Traffic([vehicle])
    coarse = planner.solve(weight=100, problem=planner.problem.with_obstacles(traffic),
                           refine=False).coarse
    out = refine(planner.scenario, coarse, others=[vehicle])
    assert out.status is Status.OK, out.message
    _assert_keeps(traffic, out.trajectory, other, holds=True)


class _Unseen:
    """A validator the NLP cannot see into (not a Traffic): only the verifier keeps the
    refinement clear of it."""

    def __init__(self, inner: Traffic) -> None:
        self.inner, self.names = inner, inner.names

    def points_free(self, points, t=0.0):
        return self.inner.points_free(points, t)

    def segments_free(self, p0, p1, t0, t1, v0, v1):
        return self.inner.segments_free(p0, p1, t0, t1, v0, v1)

    def segment_collisions(self, p0, p1, t0, t1, v0, v1):
        return self.inner.segment_collisions(p0, p1, t0, t1, v0, v1)

    def clearance(self, t, p, v):
        return self.inner.clearance(t, p, v)


def test_an_attempt_that_breaks_a_separation_is_retried_never_accepted(fig10):
    planner, plain = fig10
    traffic = Traffic([OtherVehicle("uav2", _reciprocal(plain.refined), separation=SEPARATION)])
    coarse = planner.solve(weight=100, problem=planner.problem.with_obstacles(traffic),
                           refine=False).coarse
    unseen = _Unseen(traffic)
    assert vehicles_of(unseen) == ()  # no planes: every attempt flies as without it
    out = refine(planner.scenario, coarse, others=unseen, options=RefineOptions(attempts=2),
                 time_limit=10.0)
    if out.status is Status.OK:  # only ever clear of it
        assert traffic.clearance(out.trajectory.t, out.trajectory.points,
                                 out.trajectory.v).breaches == ()
    else:  # the first attempt flies into it, as without it; the second is tried
        assert out.stats["attempts"] == 2
        assert "attempt 1: verification failed" in out.message and "'uav2'" in out.message


def test_the_vehicles_are_found_in_what_a_problem_holds(fig10):
    _, plain = fig10
    a = OtherVehicle("a", plain.refined, SEPARATION)
    b = OtherVehicle("b", _reciprocal(plain.refined), SEPARATION)
    assert vehicles_of(None) == ()
    assert vehicles_of(Traffic([a, b])) == (a, b)
    assert vehicles_of([b]) == (b,)
    assert vehicles_of(Combined(Traffic([a]), _Unseen(Traffic([b])), Traffic([b]))) == (a, b)


def _flight_law(traj: Trajectory, t: float) -> np.ndarray:
    """Where a vehicle flying ``traj`` is at ``t`` by the flight law of the traffic
    (:mod:`traj4d.kinematics`: speed linear in time, the fraction normalized by the
    profile's distance), holding its end points before and after."""
    k = int(np.clip(np.searchsorted(traj.t, t, "right") - 1, 0, len(traj) - 2))
    dt = traj.t[k + 1] - traj.t[k]
    tau = float(np.clip(t - traj.t[k], 0.0, dt))
    acc = kinematics.acceleration(traj.v[k], traj.v[k + 1], dt)
    flown = kinematics.distance(traj.v[k], acc, tau)
    total = kinematics.profile_distance(traj.v[k], traj.v[k + 1], dt)
    frac = kinematics.fraction(flown, total, fallback=tau / dt)
    return kinematics.along(traj.points[k:k + 1], traj.points[k + 1:k + 2],
                            np.atleast_1d(frac))[0]


def test_the_vehicle_in_the_nlp_flies_the_traffic_flight_law_exactly():
    rng = np.random.default_rng(7)
    n = 40
    t = 5.0 + np.r_[0.0, np.cumsum(rng.uniform(0.3, 1.5, n - 1))]
    v = rng.uniform(0.0, 90.0, n)
    v[10:12] = 0.0  # a segment flown from rest to rest: linear in time
    p = np.cumsum(rng.normal(0.0, 50.0, (n, 3)), axis=0)
    p[20] = p[19]  # a segment of no length: a hold
    traj = Trajectory(t, p[:, 0], p[:, 1], p[:, 2], v)
    origin, scale, t0, horizon = np.array([10.0, 20.0, 30.0]), 500.0, 3.0, 60.0
    body = VehicleBody(OtherVehicle("a", traj, 100.0), t0, origin, scale, horizon)
    # NLP times: the ends, the samples' (before the first: a hold), random ones
    tt = np.r_[0.0, horizon, t[[0, 10, 11, 19, 20, -1]] - t0, rng.uniform(0.0, horizon, 200)]
    law = np.stack([_flight_law(traj, s + t0) for s in tt])
    every = body.position(ca.DM(tt.reshape(1, -1)), np.full(tt.size, -np.inf),
                          np.full(tt.size, np.inf))
    lo, hi = tt - rng.uniform(0.0, 10.0, tt.size), tt + rng.uniform(0.0, 10.0, tt.size)
    windowed = body.position(ca.DM(tt.reshape(1, -1)), lo, hi)
    for got in (every, windowed):
        world = np.asarray(got, float).T * scale + origin
        assert np.abs(world - law).max() <= 1e-9 * np.abs(law).max()
    # and the numeric positions the pairing uses are the same law
    assert np.abs(body.positions(tt) - law).max() <= 1e-9 * np.abs(law).max()
