"""A goal in the start's grid point, at another speed: settled, path or proof.

The goal 10 ft from the start (one 300 ft grid cell) with an arrival speed other
than the start's is reached only by a loop out and back with turns of at most
30 deg. Keeping one arrival per (grid point, time index) the search runs out of
states (it merged the arrivals the loop needed), and the search keeping every
arrival used to flood the states near the start until the memory budget stopped it
(``timeout``, no answer). The complete search bounded by the horizon (bounded.py,
docs/paper-notes.md note 14) settles it: no loop fits in 100 s, one does in 200 s.

The soundness tests hold that search to the exhaustive reference of
tests/search/reference.py on small random scenarios: never ``no_path`` where the
reference flies, never a path where it proves there is none, and at W = 1 the
reference's optimum over every arrival.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import traj4d
from traj4d import load_scenario, verify
from traj4d.errors import InputError
from traj4d.options import StopCondition
from traj4d.problem import PlanningProblem
from traj4d.result import Status
from traj4d.search.astar import Search
from traj4d.search.bounded import settle
from traj4d.search.session import NO_PROOF, Weighting

from .reference import uniform_cost

LOOP = {
    "format": 1,
    "name": "goal-in-the-start-cell",
    "units": "ft",
    "vehicle": {"v_min": 0, "v_max": 100, "a_min": -3.2174, "a_max": 3.2174,
                "yaw_rate_max": 40, "climb_rate_max": 20, "max_path_angle": 50,
                "max_heading_change": 30},  # paper-fig10's vehicle
    "start": {"x": 0, "y": 0, "h": 1500, "v": 60},
    "goal": {"x": 10, "y": 0, "h": 1500, "v": 30},
    "space": {"length": 3000, "width": 3000, "height": 3000},
    "grid": {"nx": 10, "ny": 10, "nh": 10, "nt": 100, "horizon": 100, "depth": 3},
    "cost": {"kd": 0.5, "kt": 0.5},
    "search": {"weight": 100},
    "obstacles": [],
}

_SEARCHES: dict[tuple[float, int], Search] = {}


def _loop_search(goal_speed: float, horizon: int) -> Search:
    """The reported scenario with another goal speed and horizon (dt = 1 s), its set-up
    shared by the weights."""
    key = (goal_speed, horizon)
    if key not in _SEARCHES:
        doc = copy.deepcopy(LOOP)
        doc["goal"]["v"] = goal_speed
        doc["grid"]["horizon"] = doc["grid"]["nt"] = horizon
        _SEARCHES[key] = Search(load_scenario(doc))
    return _SEARCHES[key]


@pytest.mark.parametrize("weight", [100.0, 5.0, 1.0])
@pytest.mark.parametrize("goal_speed", [30.0, 0.0, 45.0])
def test_no_loop_back_fits_in_100_seconds(goal_speed, weight):
    search = _loop_search(goal_speed, 100)
    out = search.run(Weighting(weight), stop=StopCondition(time_limit=60))
    assert out.status == "no_path", out.message
    assert "every arrival kept" in out.message and "horizon of 100 s" in out.message
    assert out.stats["merged_pass_expansions"] > 0  # the merged search ran out first


@pytest.mark.parametrize("weight", [100.0, 5.0, 1.0])
@pytest.mark.parametrize("goal_speed", [30.0, 0.0, 45.0])
def test_a_loop_back_is_found_in_200_seconds(goal_speed, weight):
    search = _loop_search(goal_speed, 200)
    out = search.run(Weighting(weight), stop=StopCondition(time_limit=60))
    assert out.status == "ok", out.message
    s = search.scenario
    traj = traj4d.Trajectory.from_points(out.t, out.points, out.v)
    report = verify(s, traj, kind="coarse")
    assert report.ok, report
    assert out.v[-1] == goal_speed and out.t[-1] <= 200 * (1 + 1e-9)
    start = np.array(out.points[0])
    assert np.allclose(out.points[-1], start)  # back to the start's grid point
    assert np.ptp(out.points[:, 0]) > 0  # by a loop out, not in place


@pytest.mark.parametrize("horizon", [100, 200])
def test_the_start_speed_is_met_where_it_stands(horizon):
    out = _loop_search(60.0, horizon).run(Weighting(1.0), stop=StopCondition(time_limit=60))
    assert out.status == "ok" and len(out.t) == 1


def test_the_plan_says_no_path_within_the_default_limits():
    doc = copy.deepcopy(LOOP)
    result = traj4d.plan(load_scenario(doc), refine=False)
    assert result.status == "no_path", result.message
    assert "horizon" in result.message


# -- the bounded search in a session: after the merged pass, before the second ---------

def test_a_stopped_bounded_search_is_a_timeout_and_a_resumed_one_settles(monkeypatch):
    # the stop condition fires as the bounded search starts its loop: the session
    # says timeout (not the unbounded second pass), and the next call settles it
    from traj4d.search import bounded

    started = []
    real = bounded._all_static

    def marking(gen, deadline):
        started.append(True)
        return real(gen, deadline)

    monkeypatch.setattr(bounded, "_all_static", marking)
    monkeypatch.setattr(bounded, "BUDGET", 1)
    session = _loop_search(30.0, 100).session(Weighting(5.0))
    out = session.solve(StopCondition(time_limit=60, cancel=lambda: bool(started)))
    assert out.status == Status.TIMEOUT and not session.done, out.message
    assert out.message.startswith(NO_PROOF) and "cancelled" in out.message
    assert out.stats["bounded_expansions"] == 1
    assert session._pass.merge  # no second pass started
    out = session.solve(StopCondition(time_limit=60))
    assert out.status == Status.NO_PATH and "horizon of 100 s" in out.message
    assert session.done and out.stats["bounded_expansions"] > 1


def test_the_bounded_search_counts_against_the_calls_expansion_budget():
    search = _loop_search(30.0, 100)
    merged = search.run(Weighting(5.0), stop=StopCondition(time_limit=60)).stats[
        "merged_pass_expansions"]
    session = search.session(Weighting(5.0))
    out = session.solve(StopCondition(max_expansions=merged + 3))
    assert out.status == Status.TIMEOUT and out.message.startswith(NO_PROOF), out.message
    assert "expansion limit" in out.message
    assert out.stats["bounded_expansions"] == 3 and out.stats["expansions"] == merged + 3
    out = session.solve(StopCondition(time_limit=60))  # the bounded search from its start
    assert out.status == Status.NO_PATH and "horizon of 100 s" in out.message


def test_a_start_off_the_scenarios_goes_straight_to_the_second_pass():
    # the bounded search starts at the scenario's own start only
    search = _loop_search(30.0, 100)
    st = search.scenario.start
    later = traj4d.State(x=st.x, y=st.y, h=st.h, v=st.v, t=50.0)
    problem = PlanningProblem.from_scenario(search.scenario).with_start(later)
    assert not problem.is_scenario_start
    session = search.session(Weighting(5.0), problem=problem)
    out = session.solve(StopCondition(max_expansions=20_000))
    assert out.stats["merged_pass_expansions"] > 0  # the merged pass ran out first
    assert "bounded_expansions" not in out.stats
    assert not session._pass.merge  # the second pass ran, to the expansion limit
    assert out.status == Status.TIMEOUT and out.message.startswith(NO_PROOF), out.message


def test_a_static_path_is_no_answer_where_something_moves():
    # the bounded search flies the static world: where moving obstacles or other
    # vehicles are to be kept clear of (the session says so), the loop it finds is no
    # answer, and the session's second pass searches with them
    search = _loop_search(30.0, 200)
    search.ready()
    found = settle(search, Weighting(100.0), StopCondition(time_limit=60).start())
    assert found is not None and found.status == Status.OK
    assert settle(search, Weighting(100.0), StopCondition(time_limit=60).start(),
                  moving=True) is None


# -- soundness: the bounded search against the exhaustive reference --------------------

def _random_doc(seed: int) -> dict:
    """A small random scenario whose complete reference search stays small: the goal
    often in or beside the start's grid point, a goal speed, sometimes v_min > 0, a
    speed field, an obstacle, a moving obstacle."""
    rng = np.random.default_rng([20261223, seed])
    cell = float(rng.choice([100.0, 200.0]))
    n = int(rng.integers(3, 5))
    v_max = float(rng.choice([40.0, 60.0]))
    v_min = float(rng.choice([0.0, 5.0])) if rng.random() < 0.5 else 0.0
    v0 = float(np.round(rng.uniform(max(v_min, 10.0), v_max), 1))
    goal_x = float(rng.choice([10.0, 10.0, cell, 2 * cell]))
    goal_y = float(rng.choice([0.0, cell]))
    doc = {
        "format": 1, "name": f"bounded-{seed}", "units": "ft",
        "vehicle": {"v_min": v_min, "v_max": v_max, "a_min": -4.0, "a_max": 4.0,
                    "yaw_rate_max": 60, "climb_rate_max": 20, "max_path_angle": 45,
                    "max_heading_change": float(rng.choice([45.0, 60.0, 90.0]))},
        "start": {"x": 0, "y": 0, "h": 2 * cell, "v": v0},
        "goal": {"x": goal_x, "y": goal_y, "h": 2 * cell},
        "space": {"length": n * cell, "width": n * cell, "height": 4 * cell},
        "grid": {"nx": n, "ny": n, "nh": 4, "nt": 30,
                 "horizon": float(rng.choice([20.0, 30.0, 45.0])), "depth": 1},
        "cost": {"kd": 0.5, "kt": 0.5},
        "obstacles": [],
    }
    if rng.random() < 0.8:
        doc["goal"]["v"] = float(np.round(rng.uniform(v_min, v_max), 1))
    if rng.random() < 0.3:
        doc["vehicle"]["v_max"] = f"{v_max} + 20 * abs(y) / {n * cell}"
    if rng.random() < 0.4:
        doc["obstacles"].append({"name": "E", "type": "ellipsoid",
                                 "center": [float(rng.uniform(1, n - 1)) * cell,
                                            float(rng.uniform(-1, 1)) * cell, 2 * cell],
                                 "semi_axes": [0.6 * cell, 0.6 * cell, 3 * cell]})
    if rng.random() < 0.2:
        doc["obstacles"].append({"name": "M", "type": "ellipsoid",
                                 "center": [f"{(n - 1) * cell} - 10 * t", 0, 2 * cell],
                                 "semi_axes": [0.4 * cell, 0.4 * cell, 0.4 * cell]})
    return doc


def _cost(s, out) -> float:
    steps = np.linalg.norm(np.diff(out.points, axis=0), axis=1)
    return s.cost.kd * float(np.sum(steps)) + s.cost.kt * float(out.t[-1] - out.t[0])


@pytest.mark.parametrize("seed", range(40))
def test_the_bounded_search_agrees_with_the_exhaustive_one(seed):
    try:
        s = load_scenario(_random_doc(seed))
    except InputError:
        pytest.skip("the random scenario is invalid (start or goal inside the obstacle)")
    search = Search(s)
    search._setup()
    if search.start_cell == search.gen.goal_cell and s.goal.v in (None, s.start.v):
        pytest.skip("the start is the goal: no search")
    try:
        best, _ = uniform_cost(s, max_states=20_000, complete=True)
    except RuntimeError:
        pytest.skip("the reference search is too large")
    out = settle(search, Weighting(1.0), StopCondition(time_limit=60).start())
    moving = search.gen.moving_world is not None
    if math.isfinite(best):
        assert moving or out is not None, "the reference flies and the bounded search gave up"
        if out is not None:
            assert out.status != "no_path", out.message
        if not moving:
            assert out.status == "ok"
            traj = traj4d.Trajectory.from_points(out.t, out.points, out.v)
            assert verify(s, traj, kind="coarse").ok
            assert _cost(s, out) == pytest.approx(best, rel=1e-9)
    else:
        assert out is None or out.status != "ok", "a path where the reference proves none"
