"""Where a search starts (search/start.py): the turn windows of a start's heading and of
its first steps, and a start placed in the grid without moving it."""

from __future__ import annotations

import math

import numpy as np

from traj4d import State, load_scenario
from traj4d.search.astar import Search
from traj4d.search.core import TOL
from traj4d.search.start import _windows, place

from .conftest import tiny


def _setup():
    search = Search(load_scenario("paper-fig10"))
    search.ready()
    return search


def test_extra_headings_get_the_offsets_within_the_turn_limit_and_the_rest_is_kept():
    gen = _setup().gen
    extra = np.array([0.3, -2.9, 3.1, 1.0, -math.pi])
    ptr, idx = _windows(gen, extra)
    n = gen.heading.size
    assert ptr.size == n + extra.size + 2
    for w in range(n):  # the offsets' own windows, unchanged
        assert np.array_equal(idx[ptr[w]:ptr[w + 1]],
                              gen.win_idx[gen.win_ptr[w]:gen.win_ptr[w + 1]])
    lim = gen.max_heading_change * (1 + TOL) + TOL
    for k, e in enumerate(extra):  # brute force: every offset within the limit, wrapped
        want = [o for o in range(n)
                if abs((gen.heading[o] - e + math.pi) % (2 * math.pi) - math.pi) <= lim]
        assert idx[ptr[n + k]:ptr[n + k + 1]].tolist() == want
    # heading -1 (no heading yet) is still the last row: every offset
    assert idx[ptr[-2]:ptr[-1]].tolist() == list(range(n))


def test_the_scenario_start_is_its_grid_point_at_rest_in_no_direction():
    search = _setup()
    s = search.scenario
    at = place(s.start, search.space, search.gen, tan_path_angle=s.vehicle.tan_path_angle,
               kd=s.cost.kd, kt=s.cost.kt)
    assert at.on_grid and at.came == -1 and at.l0 == 0 and at.first is None
    assert at.cell == search.start_cell
    assert at.win_ptr is search.gen.win_ptr  # nothing added


def test_a_start_between_grid_points_gets_first_steps_from_itself():
    search = _setup()
    s, space = search.scenario, search.space
    start = State(s.start.x + 100.0, s.start.y + 40.0, s.start.h + 30.0, 80.0,
                  heading=95.0, t=21.5)
    at = place(start, space, search.gen, tan_path_angle=s.vehicle.tan_path_angle,
               kd=s.cost.kd, kt=s.cost.kt)
    assert not at.on_grid and at.l0 == math.floor(21.5 / space.dt)
    first = at.first
    assert first is not None and first.target.size > 0
    # each from the start itself: its length, its heading within the turn limit of 95 deg
    d = search.gen.points[first.target] - np.array([start.x, start.y, start.h])
    assert np.allclose(np.linalg.norm(d, axis=1), first.length)
    turn = np.degrees(np.abs((np.arctan2(d[:, 0], d[:, 1]) - math.radians(95.0) + math.pi)
                             % (2 * math.pi) - math.pi))
    assert turn.max() <= math.degrees(s.vehicle.max_heading_change) + 1e-6
    # their headings join the table after the start's
    assert at.heading.size == search.gen.heading.size + 1 + first.step_heading.size
    assert np.allclose(at.heading[at.first_heading + first.step], first.heading)


def _turns_and_limits(search, start, first):
    """Each first step's turn from the start's heading and the rule's limit for it:
    min(max_heading_change, yaw_rate_max |step| / v), no rate bound at rest."""
    veh = search.scenario.vehicle
    d = search.gen.points[first.target] - np.array([start.x, start.y, start.h])
    turn = np.abs((np.arctan2(d[:, 0], d[:, 1]) - math.radians(start.heading) + math.pi)
                  % (2 * math.pi) - math.pi)
    limit = np.full(turn.size, veh.max_heading_change)
    if start.v > 0:
        limit = np.minimum(limit, veh.yaw_rate_max / start.v * np.linalg.norm(d, axis=1))
    return turn, limit


def test_the_first_steps_obey_the_turn_rule_from_the_start_heading():
    # a slow yaw rate, so that its bound binds on the grid's steps at speed
    search = Search(load_scenario(tiny(vehicle={"yaw_rate_max": 2})))
    search.ready()
    s, space = search.scenario, search.space
    kw = {"tan_path_angle": s.vehicle.tan_path_angle, "kd": s.cost.kd, "kt": s.cost.kt}
    moving = State(s.start.x + 100.0, s.start.y + 40.0, s.start.h + 30.0, 90.0, heading=80.0)
    first = place(moving, space, search.gen, **kw).first
    turn, limit = _turns_and_limits(search, moving, first)
    assert np.all(turn <= limit * (1 + TOL) + TOL)
    # the yaw-rate bound binds on short steps at this speed: it is below the turn limit
    assert np.any(limit < s.vehicle.max_heading_change)
    # at rest there is no rate bound: steps turning more than it would allow at speed
    resting = State(moving.x, moving.y, moving.h, 0.0, heading=80.0)
    still = place(resting, space, search.gen, **kw).first
    turn0, limit0 = _turns_and_limits(search, resting, still)
    assert np.all(turn0 <= limit0 * (1 + TOL) + TOL)
    d = search.gen.points[still.target] - np.array([resting.x, resting.y, resting.h])
    at_speed = s.vehicle.yaw_rate_max / moving.v * np.linalg.norm(d, axis=1)
    assert np.any(turn0 > at_speed)  # turns the moving start could not make
    # and without a heading every direction is open
    free = place(State(moving.x, moving.y, moving.h, 90.0), space, search.gen, **kw).first
    assert free.target.size > first.target.size
