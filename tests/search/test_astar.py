"""The A* search: optimality on tiny grids, weights, statuses, determinism, the paper's examples."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import traj4d
from traj4d.io import result_to_json
from traj4d.options import StopCondition
from traj4d.scenario import load_scenario
from traj4d.search.astar import Weighting, plan_search
from traj4d.verification import verify

from .conftest import random_scenario, tiny
from .reference import uniform_cost

TINY_CASES = {
    "free": tiny(),
    "ellipsoid": tiny(obstacles=[{"type": "ellipsoid", "center": [1500, 0, 250],
                                  "semi_axes": [300, 400, 300]}]),
    "cuboid-rotated": tiny(obstacles=[{"type": "cuboid", "center": [1200, 100, 200],
                                       "size": [300, 600, 500], "psi": 30}]),
    "goal-speed": tiny(goal={"x": 3000, "y": 0, "h": 250, "v": 40}),
    "mover": tiny(obstacles=[{"type": "ellipsoid", "center": [2000, "-700 + 20*t", 250],
                              "semi_axes": [250, 250, 250]}]),
    # time windows: the reference must see them as the search does (time-dependent), or
    # it reports a false no_path (a wall across the space that goes at 30 s)
    "window-wall": tiny(obstacles=[{"type": "cuboid", "center": [1500, 0, 500],
                                    "size": [100, 3000, 3000], "active": [0, 30]}]),
    "window-popup": tiny(obstacles=[{"type": "cuboid", "center": [1100, 0, 250],
                                     "size": [400, 500, 400], "active": [8, 1000]}]),
    "prism-L": tiny(obstacles=[{"type": "prism", "floor": -5, "ceiling": 600, "polygon": [
        [1000, -700], [2000, -700], [2000, 300], [1700, 300], [1700, -400], [1000, -400]]}]),
    "prism-window-wall": tiny(obstacles=[{"type": "prism", "floor": 0, "ceiling": 1200,
                                          "active": [-5, 25], "polygon": [
        [1450, -800], [1550, -800], [1550, 800], [1450, 800], [1450, 0]]}]),
}


def _cost(outcome, s):
    pts = outcome.points
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    return s.cost.kd * d + s.cost.kt * outcome.t[-1]


@pytest.mark.parametrize("case", sorted(TINY_CASES))
def test_w1_matches_exhaustive_uniform_cost(case):
    s = load_scenario(TINY_CASES[case])
    out = plan_search(s, Weighting(weight=1.0))
    best, _ = uniform_cost(s)
    assert out.status == "ok"
    assert _cost(out, s) == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("w", [2.0, 5.0, 100.0])
def test_weighted_cost_within_w_times_optimum(w):
    s = load_scenario(TINY_CASES["ellipsoid"])
    best, _ = uniform_cost(s)
    out = plan_search(s, Weighting(weight=w))
    assert out.status == "ok"
    assert best - 1e-9 <= _cost(out, s) <= w * best + 1e-9


def test_result_cost_is_metrics_cost():
    s = load_scenario(TINY_CASES["ellipsoid"])
    r = traj4d.plan(s, refine=False)
    assert r.status == "ok"
    m = r.metrics["coarse"]
    assert m["cost"] == pytest.approx(s.cost.kd * m["distance"] + s.cost.kt * m["time"])
    assert verify(s, r.coarse, kind="coarse").ok


def test_goal_speed_met_on_arrival():
    s = load_scenario(TINY_CASES["goal-speed"])
    r = traj4d.plan(s, refine=False)
    assert r.status == "ok"
    assert r.coarse.v[-1] == pytest.approx(40.0)


def test_moving_obstacle_path_passes_verifier():
    s = load_scenario(TINY_CASES["mover"])
    r = traj4d.plan(s, refine=False)
    assert r.status == "ok"
    assert verify(s, r.coarse, kind="coarse").ok


def test_no_path_when_a_wall_blocks_the_space():
    wall = {"type": "cuboid", "center": [1500, 0, 500], "size": [100, 3000, 2000]}
    s = load_scenario(tiny(obstacles=[wall]))
    out = plan_search(s, Weighting(weight=1.0))
    assert out.status == "no_path"
    assert "not connected" in out.message or "exhausted" in out.message


def test_no_path_through_a_thin_wall_on_the_paper_grid_is_proven_not_exhausted():
    # a 40 ft wall across the whole space, thinner than a grid cell (333 ft): every grid
    # point is free, so only the segment-level proof shows the goal is cut off
    wall = {"type": "cuboid", "center": [5000, 0, 1250], "size": [40, 3000, 2600]}
    paper = tiny(
        space={"length": 10000, "width": 2500, "height": 2500},
        goal={"x": 10000, "y": 0, "h": 250},
        grid={"nx": 30, "ny": 30, "nh": 30, "nt": 200, "horizon": 200, "depth": 3},
        obstacles=[wall],
    )
    out = plan_search(load_scenario(paper), Weighting(weight=1.0),
                      stop=StopCondition(time_limit=60))
    assert out.status == "no_path"
    assert "obstacle-free grid segments" in out.message
    assert out.stats["expansions"] < 200_000


def test_no_path_when_the_horizon_is_too_short():
    s = load_scenario(tiny(grid={"horizon": 20, "nt": 20}))
    out = plan_search(s, Weighting(weight=1.0))
    assert out.status == "no_path"
    assert "horizon" in out.message


def test_no_path_by_exhaustion_agrees_with_reference():
    # reachable in space and in the time bound of the heuristic, but not with the turn
    # limits: the goal sits behind the start at the end of a too-short horizon
    s = load_scenario(tiny(grid={"horizon": 36, "nt": 36}))
    out = plan_search(s, Weighting(weight=1.0))
    best, _ = uniform_cost(s)
    assert (out.status == "no_path") == math.isinf(best)


def test_expansion_limit_ends_in_timeout():
    s = load_scenario(TINY_CASES["ellipsoid"])
    out = plan_search(s, Weighting(weight=1.0), stop=StopCondition(max_expansions=3))
    assert out.status == "timeout"
    assert "expansion limit" in out.message
    assert out.stats["expansions"] == 3


def test_time_limit_ends_in_timeout_promptly():
    s = load_scenario("paper-fig13")
    out = plan_search(s, Weighting(weight=1.0), stop=StopCondition(time_limit=0.05))
    assert out.status == "timeout"
    assert "time limit" in out.message
    assert out.stats["seconds"] < 1.0


def test_deterministic_json():
    s = load_scenario(TINY_CASES["mover"])
    a = result_to_json(traj4d.plan(s, refine=False))
    b = result_to_json(traj4d.plan(s, refine=False))
    for doc in (a, b):  # times: the search's, its set-up's, the first load of compiled code
        doc["metrics"].pop("search_seconds")
        doc["metrics"].pop("compile_seconds")
        doc["metrics"].pop("setup_seconds")
        for entry in doc["progress"]:  # when each path was found
            entry.pop("t")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


@pytest.mark.parametrize("seed", range(12))
def test_random_scenarios_ok_verified_or_no_path_proven(seed):
    s = load_scenario(random_scenario(seed))
    r = traj4d.plan(s, refine=False, weight=1.0)
    if r.status == "ok":
        assert verify(s, r.coarse, kind="coarse").ok
        best, _ = uniform_cost(s)
        assert r.metrics["coarse"]["cost"] == pytest.approx(best, rel=1e-9)
    else:
        assert r.status == "no_path"
        best, _ = uniform_cost(s)
        assert math.isinf(best)


def test_dynamic_weighting_plans_between_greedy_and_optimal():
    doc = TINY_CASES["ellipsoid"]
    best, _ = uniform_cost(load_scenario(doc))
    dyn = dict(doc, search={"dynamic_weight": {"far": 100, "near": 1, "radius": 1000}})
    s = load_scenario(dyn)
    assert s.search.dynamic_weight is not None
    r = traj4d.plan(s, refine=False)
    assert r.status == "ok"
    assert verify(s, r.coarse, kind="coarse").ok
    assert best - 1e-9 <= r.metrics["coarse"]["cost"] <= 100 * best


def test_weights_switch_at_the_radius():
    s = load_scenario(TINY_CASES["ellipsoid"])
    # radius 0: "far" everywhere, the greedy search; a huge radius: "near", the optimal one
    everywhere_far = plan_search(s, Weighting(dynamic_weight=(100.0, 1.0, 0.0)))
    everywhere_near = plan_search(s, Weighting(dynamic_weight=(100.0, 1.0, 1e12)))
    greedy = plan_search(s, Weighting(weight=100.0))
    optimal = plan_search(s, Weighting(weight=1.0))
    assert np.array_equal(everywhere_far.points, greedy.points)
    assert everywhere_far.stats["expansions"] == greedy.stats["expansions"]
    assert np.array_equal(everywhere_near.points, optimal.points)
    assert everywhere_near.stats["expansions"] == optimal.stats["expansions"]


def test_progress_reports_for_long_searches(monkeypatch):
    import traj4d.search.session as session

    s = load_scenario("paper-fig13")  # about 1 s: reports every 50 ms instead of every 1 s
    monkeypatch.setattr(session, "PROGRESS_SECONDS", 0.05)
    seen = []
    out = plan_search(s, Weighting(weight=1.0), stop=StopCondition(time_limit=10),
                      progress=seen.append)
    assert out.status == "ok"
    assert len(seen) >= 2 and {"expansions", "elapsed", "f"} <= set(seen[0])
    assert all(r["f"] <= 176.3 and r["elapsed"] > 0.04 for r in seen)
    assert all(a["expansions"] <= b["expansions"] for a, b in zip(seen, seen[1:], strict=False))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"weight": -1.0},
        {"weight": 0.0},
        {"weight": math.nan},
        {"time_limit": 0.0},
        {"time_limit": -1.0},
        {"max_expansions": 0},
        {"dynamic_weight": (100.0, 0.0, 10.0)},
        {"dynamic_weight": (100.0, 1.0, math.inf)},
    ],
)
def test_search_options_refuse_nonsense(kwargs):
    with pytest.raises(ValueError):
        if {"time_limit", "max_expansions"} & kwargs.keys():
            StopCondition(**kwargs)
        else:
            Weighting(**kwargs)
    if "dynamic_weight" not in kwargs:  # the API passes its limits through the same check
        with pytest.raises(ValueError):
            traj4d.plan(TINY_CASES["free"], refine=False, **kwargs)


def _assert_matches_exhaustive(s) -> None:
    """W = 1 finds the exhaustive uniform-cost search's cost, or both find nothing."""
    out = plan_search(s, Weighting(weight=1.0))
    best, _ = uniform_cost(s)
    if out.status == "ok":
        assert _cost(out, s) == pytest.approx(best, rel=1e-9)
    else:
        assert out.status == "no_path" and math.isinf(best)


@pytest.mark.parametrize("seed", range(6))
def test_speed_field_scenarios_match_exhaustive_uniform_cost(seed):
    # slow near the goal's centre line, fast at the sides: the arrival cap of the
    # heuristic is below the field's maximum, so its tighter bound is exercised
    doc = random_scenario(100 + seed)
    doc["vehicle"]["v_max"] = "50 + 100 * abs(y) / 750"
    doc["start"]["v"] = 40
    doc["cost"] = {"kd": 0.1, "kt": 0.9}
    _assert_matches_exhaustive(load_scenario(doc))


@pytest.mark.parametrize("case", ["ellipsoid", "cuboid-rotated", "mover", "goal-speed"])
def test_the_compiled_loop_resumes_exactly_wherever_it_returns(case, monkeypatch):
    # one expansion per call and tables that must double again and again: the loop
    # returns to Python far more often, and must expand the same states all the same
    import traj4d.search.session as session

    s = load_scenario(TINY_CASES[case])
    normal = plan_search(s, Weighting(weight=1.0))
    monkeypatch.setattr(session, "FIRST_BUDGET", 1)
    monkeypatch.setattr(session, "MIN_BUDGET", 1)
    monkeypatch.setattr(session, "CALL_SECONDS", 0.0)
    monkeypatch.setattr(session, "INITIAL_CAPACITY", 1)
    stressed = plan_search(s, Weighting(weight=1.0))
    assert normal.status == stressed.status == "ok"
    assert normal.stats["expansions"] > 10
    for key in ("expansions", "pushed", "popped", "stale", "reopened", "dominated"):
        assert normal.stats[key] == stressed.stats[key], key
    for name in ("t", "points", "v", "grid_l"):
        np.testing.assert_array_equal(getattr(normal, name), getattr(stressed, name))


def test_dominated_arrivals_are_skipped_only_without_moving_obstacles(monkeypatch):
    # the relaxed bound's midpoints only: with quarter points this small case is
    # guided so well that no arrival is ever dominated
    monkeypatch.setattr("traj4d.search.relaxed.FINE_BUDGET", 0)
    static = load_scenario(TINY_CASES["ellipsoid"])
    out = plan_search(static, Weighting(weight=1.0))
    best, _ = uniform_cost(static)
    assert out.stats["dominated"] > 0
    assert _cost(out, static) == pytest.approx(best, rel=1e-9)
    mover = plan_search(load_scenario(TINY_CASES["mover"]), Weighting(weight=1.0))
    assert mover.stats["dominated"] == 0
    greedy = plan_search(static, Weighting(weight=100.0))
    assert greedy.stats["dominated"] == 0


def _frozen(doc: dict) -> dict:
    """The scenario with every moving anchor held at its t = 0 place."""
    for ob in doc["obstacles"]:
        for key in ("center", "base"):
            if key in ob:
                ob[key] = [float(c.split(" ")[0]) if isinstance(c, str) else c for c in ob[key]]
    return doc


@pytest.mark.parametrize("seed", range(8))
def test_static_random_scenarios_with_dominance_match_exhaustive(seed):
    doc = _frozen(random_scenario(300 + seed))
    if seed % 2:
        doc["vehicle"]["v_max"] = "50 + 100 * abs(y) / 750"
        doc["start"]["v"] = 40
        doc["cost"] = {"kd": 0.1, "kt": 0.9}
    _assert_matches_exhaustive(load_scenario(doc))


def test_loading_the_compiled_loop_is_not_search_time():
    from traj4d.search import core

    s = load_scenario(TINY_CASES["ellipsoid"])
    plan_search(s, Weighting(weight=1.0))  # loaded (or compiled) in this process now
    again = plan_search(s, Weighting(weight=1.0))
    assert again.stats["compile_seconds"] == 0.0
    assert core.prepare(core.heap_push, core.HEAP_PUSH_TYPES) == 0.0
    # the types prepared are the types the search passes: each is compiled once
    for kernel in (core.run, core.heap_push, core.time_to_go_many, core.new_moves):
        assert len(kernel.overloads) == 1, kernel
    # the exact distances (safety margins) are loaded before the clock starts too
    from traj4d.geometry.distance_kernels import PREPARE

    for kernel, types in PREPARE:
        assert kernel.overloads and core.prepare(kernel, types) == 0.0, kernel


# -- running out of states is a proof only when no arrival was dropped ------------------

_MERGE_MISS = (Path(__file__).resolve().parents[1] / "data" / "fuzz-found"
               / "w1-no-path-that-a-weighted-search-flies-seed42-31.yaml")


def test_w1_finds_the_path_one_arrival_per_state_dropped():
    # fuzz seed 42 example 31: keeping one arrival per (grid point, time index), eq. 59,
    # the W = 1 search ran out of states and said no_path, while a dynamic weight found
    # a verified path; the search now takes that exhaustion as no proof and searches
    # again keeping every arrival
    s = load_scenario(_MERGE_MISS)
    out = plan_search(s, Weighting(weight=1.0), stop=StopCondition(time_limit=30))
    assert out.status == "ok", out.message
    assert out.stats["merged_pass_expansions"] > 0  # the merged search came first
    traj = traj4d.Trajectory.from_points(out.t, out.points, out.v)
    assert verify(s, traj, kind="coarse").ok


def test_a_search_keeping_every_arrival_proves_no_path():
    # the same world with too short a horizon: the complete search runs out of states
    doc = yaml.safe_load(_MERGE_MISS.read_text())
    doc["grid"]["horizon"] = 100.0
    s = load_scenario(doc)
    out = plan_search(s, Weighting(weight=1.0), stop=StopCondition(time_limit=30))
    assert out.status == "no_path" and "every arrival kept" in out.message, out.message
    for weight in (1.5, 100.0):  # nor does any other order find one
        out = plan_search(s, Weighting(weight=weight), stop=StopCondition(time_limit=30))
        assert out.status != "ok"


def test_the_expansion_limit_holds_for_both_searches_together():
    # the merged search of the fixture takes 35 expansions before it runs out of states:
    # a limit of 36 leaves one for the search keeping every arrival, which needs more
    s = load_scenario(_MERGE_MISS)
    for limit, first_only in ((30, True), (36, False)):
        out = plan_search(s, Weighting(weight=1.0),
                          stop=StopCondition(max_expansions=limit, time_limit=30))
        assert out.status == "timeout", out.message
        if first_only:  # the merged search itself hit the limit
            assert "expansion limit (30)" in out.message
        else:
            assert "expansion limit (36)" in out.message and "proves nothing" in out.message


@pytest.mark.xfail(strict=True, reason="one arrival per (grid point, time index), eq. 59, drops"
                   " arrivals that lead to cheaper paths (docs/paper-notes.md, note 10): the W = 1"
                   " search is optimal among the arrivals it keeps, not among all")
def test_w1_cost_is_the_optimum_of_every_arrival():
    # fuzz seed 1 example 120: W = 2 flies 1486.06, the optimum keeping every arrival;
    # W = 1 keeps one arrival per state and returns 1488.84
    path = Path(__file__).resolve().parents[1] / "data" / "fuzz-found" / (
        "weighted-search-beats-the-w1-optimum.yaml")
    s = load_scenario(path)
    best, _ = uniform_cost(s, complete=True)
    out = plan_search(s, Weighting(weight=1.0))
    assert out.status == "ok"
    cost = s.cost.kd * float(np.sum(np.linalg.norm(np.diff(out.points, axis=0), axis=1))) \
        + s.cost.kt * float(out.t[-1] - out.t[0])
    assert cost == pytest.approx(best, rel=1e-9)
