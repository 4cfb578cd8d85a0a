"""The one grid (traj4d.grid) and every user of it, held to one table of tie cases.

Each row of ``TIE_CASES`` is worked out by hand from the rules in traj4d.grid's
docstring: the altitude rule dH' = h0 / R(h0 / dH) with R(q) = floor(q + 0.5)
("round half up"), the goal's grid point R(coordinate / spacing) clipped to the
grid, and the Y lines of odd and even ``ny``. The search space, the scenario's
grid, the verifier's goal grid point and the speed-field validation must all give
those answers. Many rows are ties where Python's round (half to even) differs.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any

import numpy as np
import pytest
import yaml

import traj4d
from traj4d.errors import ScenarioError
from traj4d.grid import (
    MAX_COORDINATE,
    GridError,
    SearchGrid,
    nearest_index,
    round_half_up,
)
from traj4d.scenario import Goal, Grid, Space, Start, builtin_scenarios, load_scenario
from traj4d.scenario import rules as scenario_mod  # the cross-field rules and limits
from traj4d.search.space import SearchSpace
from traj4d.trajectory import Trajectory
from traj4d.verification import grid_goal, verify


def base() -> dict[str, Any]:
    """The paper's Fig. 10 file without its obstacles."""
    doc = yaml.safe_load(builtin_scenarios()["paper-fig10"].read_text())
    doc["obstacles"] = []
    return doc


def document(start_h, goal, space, counts, v_max: Any = 100) -> dict[str, Any]:
    doc = base()
    doc["start"]["h"] = start_h
    doc["goal"] = dict(zip("xyh", goal, strict=True))
    doc["space"] = dict(zip(("length", "width", "height"), space, strict=True))
    doc["grid"].update(zip(("nx", "ny", "nh"), counts, strict=True))
    doc["vehicle"]["v_max"] = v_max
    return doc


# name: (start h, goal (x, y, h), space (L, D, H), (nx, ny, nh),
#        expected: dH' as h0 / n (n) or None for dH' = dH, points along (i, j, k),
#        the start's k0 and the goal's grid index (i, j, k))
TIE_CASES: dict[str, tuple] = {
    # H / nh = 100, h0 / dH = 2.5 -> R = 3 (round() would say 2): dH' = 83.3, 36 levels;
    # goal h 300 / 83.3 = 3.6 -> 4. The case of issue 9.
    "h0/dH = 2.5": (250, (10000, 0, 300), (10000, 2500, 3000), (30, 30, 30),
                    3, (31, 31, 37), 3, (30, 15, 4)),
    # h0 / dH = 0.5 -> R = 1: dH' = h0 = 50
    "h0/dH = 0.5": (50, (1000, 0, 50), (1000, 400, 1000), (10, 4, 10),
                    1, (11, 5, 21), 1, (10, 2, 1)),
    # h0 / dH = 4.5 -> R = 5 (round() would say 4): dH' = 90, floor(1000 / 90) = 11
    "h0/dH = 4.5": (450, (1000, 0, 450), (1000, 400, 1000), (10, 4, 10),
                    5, (11, 5, 12), 5, (10, 2, 5)),
    # h0 / dH = 1.5 -> R = 2 (round() agrees): dH' = 150, floor(1000 / 150) = 6;
    # the goal at h = H = 1000 (6.67 -> 7) lies above the top level: it gets level 6
    "goal above the top level": (300, (1000, 0, 1000), (1000, 400, 1000), (10, 4, 5),
                                 2, (11, 5, 7), 2, (10, 2, 6)),
    # X = 1050 on dL = 100: 10.5 -> 11 (round() would say 10)
    "goal halfway on x": (50, (1050, 0, 50), (2000, 400, 200), (20, 4, 4),
                          None, (21, 5, 5), 1, (11, 2, 1)),
    # dH' = 50: h 125 -> 2.5 -> 3 (round() would say 2), h 75 -> 1.5 -> 2
    "goal halfway on h (2.5)": (50, (1000, 0, 125), (1000, 400, 200), (10, 4, 4),
                                None, (11, 5, 5), 1, (10, 2, 3)),
    "goal halfway on h (1.5)": (50, (1000, 0, 75), (1000, 400, 200), (10, 4, 4),
                                None, (11, 5, 5), 1, (10, 2, 2)),
    # odd ny = 5: Y lines -160 .. 160 in steps of 80 (j = 0 .. 4), the start on j0 = 2;
    # even ny = 4: Y lines -200 .. 200 in steps of 100 (j = 0 .. 4)
    "odd ny": (50, (1000, 0, 50), (1000, 400, 200), (10, 5, 4), None, (11, 5, 5), 1, (10, 2, 1)),
    "even ny": (50, (1000, 0, 50), (1000, 400, 200), (10, 4, 4), None, (11, 5, 5), 1, (10, 2, 1)),
    # a goal off the x axis: the frame turns toward it, so its Y is 0 and X = 1300 -> 13
    "diagonal goal": (50, (1200, 500, 50), (2000, 400, 200), (20, 3, 4),
                      None, (21, 3, 5), 1, (13, 1, 1)),
}


def tie_case(name: str):
    start_h, goal, space, counts, n, shape, k0, goal_index = TIE_CASES[name]
    dh = space[2] / counts[2] if n is None else start_h / n
    return start_h, goal, space, counts, dh, shape, k0, goal_index


def tie_scenario(name: str, **kw: Any) -> traj4d.Scenario:
    start_h, goal, space, counts, *_ = tie_case(name)
    return load_scenario(document(start_h, goal, space, counts, **kw))


def expected_world(name: str, index: tuple[int, int, int]) -> np.ndarray:
    """World (x, y, h) of a grid index, by hand: X = i dL, Y = (j - ny // 2) dD, H = k dH'."""
    start_h, goal, space, counts, dh, *_ = tie_case(name)
    d = np.array(goal[:2], float)
    ux = d / np.hypot(*d)
    uy = np.array([-ux[1], ux[0]])
    X = index[0] * space[0] / counts[0]
    Y = (index[1] - counts[1] // 2) * space[1] / counts[1]
    return np.array([*(X * ux + Y * uy), index[2] * dh])


# -- the rule itself -----------------------------------------------------------------------


def test_round_half_up_is_the_tie_rule() -> None:
    q = np.array([-2.5, -1.5, -0.5, 0.5, 1.5, 2.5, 2.4999, 2.5001])
    np.testing.assert_array_equal(round_half_up(q), [-2, -1, 0, 1, 2, 3, 2, 3])
    np.testing.assert_array_equal(nearest_index(q, -1, 2), [-1, -1, 0, 1, 2, 2, 2, 2])


@pytest.mark.parametrize("name", list(TIE_CASES))
def test_grid_gives_the_hand_worked_answers(name: str) -> None:
    start_h, goal, space, counts, dh, shape, k0, goal_index = tie_case(name)
    g = SearchGrid.build(
        Start(0.0, 0.0, start_h, 60.0), Goal(*goal), Space(*space),
        Grid(nx=counts[0], ny=counts[1], nh=counts[2], nt=200, horizon=200.0, depth=2),
    )
    assert g.dh == pytest.approx(dh, rel=1e-15)
    assert g.shape == shape
    assert g.start_index == (0, counts[1] // 2, k0)
    assert g.goal_index == goal_index
    np.testing.assert_allclose(g.goal_point, expected_world(name, goal_index), atol=1e-9)
    np.testing.assert_allclose(g.start_point, [0.0, 0.0, start_h], atol=1e-9)


@pytest.mark.parametrize("name", list(TIE_CASES))
def test_every_user_gives_the_same_answers(name: str) -> None:
    *_, dh, shape, k0, goal_index = tie_case(name)
    s = tie_scenario(name)  # scenario validation accepts it
    space = SearchSpace.from_scenario(s)  # the search
    for g in (space, s.search_grid):
        assert (g.shape, g.goal_index, g.start_index[2]) == (shape, goal_index, k0)
        assert g.dh == pytest.approx(dh, rel=1e-15)
    want = expected_world(name, goal_index)
    np.testing.assert_array_equal(space.goal_point, s.search_grid.goal_point)
    np.testing.assert_allclose(grid_goal(s), want, atol=1e-9)  # the verifier's goal
    # the speed-field validation samples exactly the grid points the search reads
    np.testing.assert_array_equal(scenario_mod._field_samples(s.search_grid), space.all_points())


@pytest.mark.parametrize("name", list(TIE_CASES))
def test_verifier_accepts_only_the_goal_grid_point(name: str) -> None:
    s = tie_scenario(name)
    g = s.search_grid
    i, j, k = g.goal_index
    start = g.start_point

    def ends_at(point: np.ndarray) -> set[str]:
        p = np.stack([start, point])
        traj = Trajectory.from_points(np.array([0.0, 100.0]), p, np.array([60.0, 60.0]))
        return {v.rule for v in verify(s, traj, kind="coarse").violations}

    assert "goal" not in ends_at(g.goal_point)
    for di, dj, dk in ((1, 0, 0), (-1, 0, 0), (0, 0, 1), (0, 0, -1)):
        if g.exists(i + di, j + dj, k + dk):
            assert "goal" in ends_at(g.to_world(i + di, j + dj, k + dk))


@pytest.mark.parametrize("name", list(TIE_CASES))
def test_validation_reads_the_levels_the_search_lays(name: str) -> None:
    # a v_max that is negative only within dH'/10 of one level is refused, and one
    # negative only halfway between two levels is not: the validator's levels are the
    # search's (with round() for the altitude rule, the h0/dH = k + 0.5 rows differ)
    start_h, *_, dh, shape, k0, goal_index = tie_case(name)
    level = (goal_index[2] if goal_index[2] != k0 else shape[2] - 1) * dh

    def dip(h: float) -> str:
        return f"100 - 1000 * max(0, 1 - abs(h - {h!r}) / {dh / 10!r})"

    err = None
    with pytest.raises(ScenarioError) as info:
        tie_scenario(name, v_max=dip(level))
    err = info.value
    assert err.field == "vehicle.v_max" and "must be > 0 everywhere" in err.rule
    tie_scenario(name, v_max=dip(level - dh / 2))  # between two levels: accepted


NEAREST_CASES = [
    # (ny, world (x, y, h), expected (i, j, k)) on L = 2000 (dL 100), D = 400, dH' = 50
    (4, (1050.0, 0.0, 50.0), (11, 2, 1)),  # X halfway: 10.5 -> 11
    (4, (1000.0, 50.0, 50.0), (10, 3, 1)),  # Y halfway: 0.5 -> 1
    (4, (1000.0, -50.0, 50.0), (10, 2, 1)),  # -0.5 -> 0 (half up is toward +inf)
    (4, (1000.0, -150.0, 50.0), (10, 1, 1)),  # -1.5 -> -1
    (4, (1000.0, 0.0, 125.0), (10, 2, 3)),  # h halfway: 2.5 -> 3
    (5, (1000.0, 200.0, 50.0), (10, 4, 1)),  # odd ny, dD 80: Y = D/2 -> 2.5 -> 3, clipped to 2
    (5, (1000.0, -200.0, 50.0), (10, 0, 1)),  # -2.5 -> -2: the last line, j = 0
    (4, (2070.0, 0.0, 50.0), (20, 2, 1)),  # beyond X = L: the last point
    (4, (1000.0, 0.0, 260.0), (10, 2, 4)),  # above the top level 200
]


@pytest.mark.parametrize(("ny", "position", "index"), NEAREST_CASES)
def test_nearest_grid_point_of_a_position(ny: int, position, index) -> None:
    g = SearchGrid.build(Start(0.0, 0.0, 50.0, 60.0), Goal(2000.0, 0.0, 50.0),
                         Space(2000.0, 400.0, 200.0),
                         Grid(nx=20, ny=ny, nh=4, nt=10, horizon=100.0, depth=2))
    assert tuple(int(a) for a in g.nearest(*position)) == index


def test_which_grid_points_exist() -> None:
    def grid(ny: int) -> SearchGrid:
        return SearchGrid.build(Start(0.0, 0.0, 50.0, 60.0), Goal(1000.0, 0.0, 50.0),
                                Space(1000.0, 400.0, 200.0),
                                Grid(nx=10, ny=ny, nh=4, nt=10, horizon=100.0, depth=2))

    odd, even = grid(5), grid(4)
    # odd ny: j = 0 .. 4 (|Y| <= 160 < 200); the line j = 5 (Y = 240) does not exist
    assert odd.exists(10, 4, 4) and not odd.exists(10, 5, 0) and not odd.exists(11, 0, 0)
    assert not odd.exists(0, -1, 0) and not odd.exists(0, 0, 5)
    ys = odd.to_world(0, np.arange(5), 0)[:, 1]
    np.testing.assert_allclose(ys, [-160, -80, 0, 80, 160])
    # even ny: eq. 30 exactly, Y = (j - ny/2) dD for j = 0 .. 4
    np.testing.assert_allclose(even.to_world(0, np.arange(5), 0)[:, 1], [-200, -100, 0, 100, 200])
    assert even.n_cells == 11 * 5 * 5 == odd.n_cells


# -- issue 9: the tie that made the search and the verifier disagree --------------------------


def test_issue9_tie_plans_ok_and_verifies() -> None:
    doc = yaml.safe_load(builtin_scenarios()["paper-fig10"].read_text())  # with its obstacles
    doc["space"]["height"] = 3000
    doc["grid"]["nh"] = 30
    doc["start"]["h"] = 250
    doc["goal"]["h"] = 300
    s = load_scenario(doc)
    result = traj4d.plan(s, refine=False, time_limit=60)
    assert result.status == "ok", result.message
    check = traj4d.verify(s, result.coarse)
    assert check.ok, check.violations
    # it ends on the level the altitude rule lays nearest 300 ft: 4 x 250/3
    assert result.coarse.h[-1] == pytest.approx(1000 / 3)


# -- issue 10.3: odd ny, a speed field negative where the search flies -----------------------


def test_issue10_3_odd_ny_speed_field_sampled_on_the_search_columns() -> None:
    # ny = 5, D = 2500: the search's Y lines are 0, +-500, +-1000; this v_max is
    # negative within 100 ft of |y| = 1000 and positive at y = +-250, +-750, +-1250
    # (where the validation used to look, j - ny/2)
    doc = base()
    doc["grid"]["ny"] = 5
    doc["vehicle"]["v_max"] = "100 - 1000 * max(0, 1 - abs(abs(y) - 1000) / 100)"
    with pytest.raises(ScenarioError) as info:
        load_scenario(doc)
    assert info.value.field == "vehicle.v_max"
    assert "must be > 0 everywhere" in info.value.rule and "1000" in info.value.rule


# -- issue 10.9: sizes whose grid arithmetic cannot be exact ---------------------------------


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["space"].update(length=1e300, width=1e300, height=1e300), "space.length"),
        (lambda d: d["space"].update(width=1e300), "space.width"),
        (lambda d: d["goal"].update(x=1e12, y=0), "goal.x"),
        (lambda d: d["grid"].update(horizon=1e300), "grid.horizon"),
    ],
)
def test_issue10_9_huge_sizes_are_one_scenario_error(edit, field: str) -> None:
    doc = base()
    edit(doc)
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        load_scenario(doc)
    assert time.perf_counter() - t0 < 0.5
    assert info.value.field == field
    assert "not exact" in info.value.rule


def test_issue10_9_far_from_the_origin_with_a_fine_grid_is_refused() -> None:
    # 1e9 ft from the world origin, a grid spacing of 1e-3 ft is below float64's reach
    doc = base()
    for p in ("start", "goal"):
        doc[p]["x"] = doc[p]["x"] * 1e-6 + 0.9e9
    doc["space"]["length"] = 0.01
    doc["grid"]["nx"] = 10
    with pytest.raises(ScenarioError) as info:
        load_scenario(doc)
    assert info.value.field == "grid.nx" and "not be exact" in info.value.rule


def test_grid_refuses_inexact_arithmetic_directly() -> None:
    counts = Grid(nx=30, ny=30, nh=30, nt=200, horizon=200.0, depth=3)
    with pytest.raises(GridError) as info:
        SearchGrid.build(Start(0.0, 0.0, 250.0, 60.0), Goal(10000.0, 0.0, 250.0),
                         Space(2 * MAX_COORDINATE, 2500.0, 2500.0), counts)
    assert info.value.field == "space.length"
    with pytest.raises(GridError) as info:  # a start 1e-300 up: astronomically many levels
        SearchGrid.build(Start(0.0, 0.0, 1e-300, 60.0), Goal(10000.0, 0.0, 250.0),
                         Space(10000.0, 2500.0, 2500.0), counts)
    assert info.value.field == "grid" and "altitude rule" in info.value.rule


# -- issue 10.12: the memory guard counts the levels the altitude rule lays ------------------


def test_issue10_12_low_start_altitude_is_refused_fast_naming_the_altitude_rule() -> None:
    doc = base()
    doc["space"]["height"] = 3000
    doc["grid"]["nh"] = 10
    doc["start"]["h"] = 0.05
    doc["goal"]["h"] = 0.05
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        load_scenario(doc)
    assert time.perf_counter() - t0 < 0.5
    err = info.value
    assert err.field == "grid"
    assert "altitude rule" in err.rule and "60,001 levels" in err.rule
    assert "above the limit 20,000,000" in err.rule


def test_issue10_12_tiny_start_altitude_is_refused_not_overflowing() -> None:
    doc = base()
    doc["start"]["h"] = 1e-300
    with pytest.raises(ScenarioError) as info:
        load_scenario(doc)
    assert info.value.field == "grid" and "altitude rule" in info.value.rule


def test_guard_counts_the_y_lines_of_an_odd_ny() -> None:
    # nx = 299, ny = 299 (odd: 299 lines, not 300), nh = 223: 300 * 299 * 224 = 20,092,800
    # points is above the limit, 300 * 299 * 223 = 20,003,100 too; nh = 221 fits (19,913,400)
    doc = base()
    doc["grid"].update(nx=299, ny=299, nh=221, nt=20)
    doc["start"]["h"] = 0  # dH' = dH: nh + 1 levels
    doc["goal"]["h"] = 0
    s = load_scenario(copy.deepcopy(doc))
    assert s.search_grid.n_cells == 300 * 299 * 222 <= scenario_mod.MAX_SPATIAL_POINTS
    doc["grid"]["nh"] = 223
    with pytest.raises(ScenarioError) as info:
        load_scenario(doc)
    assert "300 x 299 x 224" in info.value.rule


def test_search_frame_of_the_grid_points_at_the_goal() -> None:
    from traj4d.grid import search_frame

    s = tie_scenario("diagonal goal")
    f = search_frame([s.start.x, s.start.y], [s.goal.x, s.goal.y])
    np.testing.assert_array_equal(f.rotation, s.search_grid.frame.rotation)
    X, Y = s.search_grid.frame.xy_to_frame(s.goal.x, s.goal.y)
    assert X == pytest.approx(math.hypot(1200, 500)) and Y == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name", ["diagonal goal", "odd ny", "even ny"])
def test_all_points_are_to_world_of_every_index(name: str) -> None:
    """The grid's points, computed per column and level, are bit for bit the points of
    ``to_world`` at every (i, j, k) in cell-id order, in a turned frame too."""
    grid = tie_scenario(name).search_grid
    i, j, k = np.unravel_index(np.arange(math.prod(grid.shape)), grid.shape)
    np.testing.assert_array_equal(grid.all_points(), grid.to_world(i, j, k))
