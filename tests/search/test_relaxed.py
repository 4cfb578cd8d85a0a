"""The relaxed-graph cost-to-go: exact shortest paths of its graph, and admissible."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.options import StopCondition
from traj4d.scenario import load_scenario
from traj4d.search import relaxed
from traj4d.search.astar import Weighting, plan_search
from traj4d.search.relaxed import relaxed_cost_to_go
from traj4d.search.space import SearchSpace
from traj4d.search.successors import SuccessorGenerator

from .conftest import random_scenario, tiny
from .reference import uniform_cost


def _setup(doc):
    s = load_scenario(doc)
    space = SearchSpace.from_scenario(s)
    return s, space, SuccessorGenerator(s, space)


def bellman_ford(s, space, gen, r: int) -> np.ndarray:
    """The same graph's shortest paths, by plain repeated relaxation of every edge
    (``r`` samples per edge tested, 0: none)."""
    veh = s.vehicle
    pts = space.all_points()
    free = gen.point_free
    cap = (np.full(space.n_cells, float(veh.v_max.constant)) if veh.v_max.is_constant
           else np.asarray(veh.v_max.value(pts[:, 0], pts[:, 1], pts[:, 2]), float))
    start = int(space.cell_id(*space.start_index))
    cap[start] = max(cap[start], s.start.v)
    i, j, k = space.unravel(np.arange(space.n_cells))
    edges = []
    for o in range(gen.di.size):
        ti, tj, tk = i + gen.di[o], j + gen.dj[o], k + gen.dk[o]
        ok = ((ti >= 0) & (ti < space.shape[0]) & (tj >= 0) & (tj < space.shape[1])
              & (tk >= 0) & (tk < space.shape[2]))
        p = np.flatnonzero(ok)
        q = space.cell_id(ti[ok], tj[ok], tk[ok])
        keep = free[p] & free[q]
        p, q = p[keep], q[keep]
        if gen.static_world is not None and r:  # an edge with a blocked sample: no edge
            keep = np.ones(p.size, bool)
            for f in range(1, r):
                keep &= gen.static_world.points_free(pts[p] + f / r * (pts[q] - pts[p]), 0.0)
            p, q = p[keep], q[keep]
        length = gen.length[o]
        # the least real time of a step (core.step_time_bound): m dt with m at least
        # L / (v_max(q) dt), a step clipped to v_min, the step into the goal at its speed
        t = space.dt * np.maximum(np.ceil(length / (cap[q] * space.dt) - 1e-9), 1) * (1 - 1e-7)
        vmin = (np.full(q.size, float(veh.v_min.constant)) if veh.v_min.is_constant
                else np.asarray(veh.v_min.value(*pts[q].T), float))
        t = np.minimum(t, 2 * length / (cap[p] + vmin))
        if s.goal.v is not None:
            t = np.where(q == gen.goal_cell, np.minimum(t, 2 * length / (s.goal.v + cap[p])), t)
        t = np.maximum.reduce([t, length / np.maximum(cap[p], cap[q]),
                               np.full(q.size, gen.dh_abs[o] / veh.climb_rate_max)])
        edges.append((p, q, s.cost.kd * length + s.cost.kt * t))
    h = np.full(space.n_cells, np.inf)
    h[gen.goal_cell] = 0.0
    while True:
        before = h.copy()
        for p, q, c in edges:
            np.minimum.at(h, p, h[q] + c)
        if np.array_equal(before, h):
            return h


CASES = {
    "ellipsoid": tiny(obstacles=[{"type": "ellipsoid", "center": [1500, 0, 250],
                                  "semi_axes": [300, 400, 300]}]),
    "field": tiny(vehicle={"v_max": "50 + 100 * abs(y) / 750"}, start={"v": 40},
                  obstacles=[{"type": "cuboid", "center": [1200, 100, 200],
                              "size": [300, 600, 500], "psi": 30}]),
    "margin": tiny(safety={"margin": 120},
                   obstacles=[{"type": "cylinder", "base": [1500, 0, 0], "radius_bottom": 200,
                               "radius_top": 200,
                               "height": 2000}]),
    "random-3": random_scenario(3),
    "random-7": random_scenario(7),
    "slow-steps": tiny(vehicle={"v_min": 30}, goal={"v": 35}, start={"v": 40},
                       obstacles=[{"type": "ellipsoid", "center": [1500, 0, 250],
                                   "semi_axes": [300, 400, 300]}]),
    "field-slow": tiny(vehicle={"v_max": "50 + 100 * abs(y) / 750", "v_min": "10 + abs(y) / 75"},
                       start={"v": 40}, goal={"v": 30}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bucketed_dijkstra_equals_bellman_ford(case):
    s, space, gen = _setup(CASES[case])
    got = relaxed_cost_to_go(s, space, gen)
    r, lattice = relaxed.sample_lattice(space, gen, 2, tuple(m + 4 for m in space.shape))
    want = bellman_ford(s, space, gen, r if lattice is not None else 0)
    assert np.array_equal(np.isinf(got), np.isinf(want))
    fin = np.isfinite(want)
    assert np.allclose(got[fin], want[fin], rtol=1e-8, atol=0)
    assert np.all(got[fin] <= want[fin])  # shaded down, never above


STEP_CASES = {
    "constant": tiny(),
    "slow-steps": CASES["slow-steps"],
    "field-slow": CASES["field-slow"],
    "fine-time": tiny(grid={"nt": 400}, vehicle={"v_min": 5}, goal={"v": 12}),
    "coarse-time": tiny(grid={"nt": 20}, start={"v": 80}),
}


@pytest.mark.parametrize("case", sorted(STEP_CASES))
def test_no_step_of_the_rule_is_shorter_than_the_step_time_bound(case):
    # core.step_time_bound claims a least real time for every step from p to q: hold
    # it to every successor the rule generates from random states (speeds up to the
    # cap, every heading, every time index), into the goal too
    from traj4d.search import core

    s, space, gen = _setup(STEP_CASES[case])
    veh = s.vehicle
    pts = space.all_points()
    cap = (np.full(space.n_cells, float(veh.v_max.constant)) if veh.v_max.is_constant
           else np.asarray(gen.vmax_at, float))
    vmin = (np.full(space.n_cells, float(veh.v_min.constant)) if veh.v_min.is_constant
            else np.asarray(veh.v_min.value(*pts.T), float))
    rng = np.random.default_rng(5)
    n = 3000
    cells = rng.integers(0, space.n_cells, n)
    cells[:200] = gen.goal_cell - gen.cell_step[rng.integers(0, gen.cell_step.size, 200)]
    cells = cells[(cells >= 0) & (cells < space.n_cells)]
    k = cells.size
    vc = rng.uniform(0, 1, k) * cap[cells]
    heads = rng.integers(-1, gen.heading.size, k)
    ls = rng.integers(0, space.nt // 2, k)
    out = gen.expand_many(cells, ls, vc, heads, ls * space.dt)
    assert len(out) > 1000
    p, q = cells[out.parent], out.target
    vg = math.nan if s.goal.v is None else float(s.goal.v)
    bound = np.array([core.step_time_bound(float(gen.length[o]), float(gen.dh_abs[o])
                                           / veh.climb_rate_max, 1 / cap[a], 1 / cap[b],
                                           float(vmin[b]), float(space.dt),
                                           vg if b == gen.goal_cell else math.nan)
                      for o, a, b in zip(out.offset, p, q, strict=True)])
    assert np.all(out.step_time >= bound * (1 - 1e-9)), case
    assert np.any(out.step_time < bound * 1.01)  # and it is tight for some steps


@pytest.mark.parametrize("seed", range(8))
def test_bound_at_the_start_never_exceeds_the_optimum(seed):
    doc = random_scenario(seed)
    if seed % 2:
        doc["vehicle"]["v_max"] = "50 + 100 * abs(y) / 750"
        doc["start"]["v"] = 40
    if seed % 3 == 0:
        doc["safety"] = {"margin": 60}
    if seed % 4 == 1:  # steps clipped to v_min, and the step into the goal at its speed
        doc["vehicle"]["v_min"] = 25
        doc["goal"]["v"] = 30
    s, space, gen = _setup(doc)
    h = relaxed_cost_to_go(s, space, gen)
    best, _ = uniform_cost(s)
    start = int(space.cell_id(*space.start_index))
    if math.isinf(best):
        return
    assert h[start] <= best
    assert h[start] > 0.9 * (s.cost.kd * 3000)  # not a trivial bound either


def test_a_start_cut_off_in_the_relaxed_graph_is_no_path_at_once():
    # a slab across the whole space, thicker than the depth-2 reach: no free point beyond
    wall = {"type": "cuboid", "center": [1500, 0, 500], "size": [1400, 4000, 4000]}
    s = load_scenario(tiny(obstacles=[wall]))
    out = plan_search(s, Weighting(weight=1.0))
    assert out.status == "no_path"
    assert "not connected" in out.message
    assert out.stats["expansions"] == 0


def test_the_deadline_stops_it():
    s, space, gen = _setup(CASES["ellipsoid"])
    assert relaxed_cost_to_go(s, space, gen, deadline=0.0) is None


def test_a_bound_computed_a_bucket_per_call_is_the_same_bound(monkeypatch):
    import traj4d.search.relaxed as relaxed

    s, space, gen = _setup(CASES["field"])
    whole = relaxed_cost_to_go(s, space, gen)
    monkeypatch.setattr(relaxed, "ROUNDS", 1)
    assert np.array_equal(relaxed_cost_to_go(s, space, gen), whole)


def test_the_midpoint_test_raises_the_bound_and_keeps_it_admissible(monkeypatch):
    # random-7 with a 60 ft margin: the shortest relaxed path without the midpoint test
    # jumps between free grid points across a kept-out region; with it, the bound pays
    # (part of) the detour, and still never exceeds the optimum
    doc = random_scenario(7)
    doc["safety"] = {"margin": 60}
    s, space, gen = _setup(doc)
    start = int(space.cell_id(*space.start_index))
    with_mid = relaxed_cost_to_go(s, space, gen)[start]
    monkeypatch.setattr("traj4d.search.relaxed.LATTICE_BUDGET", 0)
    monkeypatch.setattr("traj4d.search.relaxed.FINE_BUDGET", 0)
    without = relaxed_cost_to_go(s, space, gen)[start]
    monkeypatch.setattr("traj4d.search.relaxed.FINE_BUDGET", 0)  # midpoints only
    monkeypatch.setattr("traj4d.search.relaxed.LATTICE_BUDGET", 2_000_000)
    mid_only = relaxed_cost_to_go(s, space, gen)[start]
    best, _ = uniform_cost(s)
    assert without < mid_only <= with_mid <= best


@pytest.mark.parametrize("r", [2, 4])
@pytest.mark.parametrize("seed", [1, 2, 4])
def test_lattice_points_tested_near_obstacles_only_equal_the_whole_lattice(seed, r):
    # the bound tests only the fine-lattice points inside obstacles' boxes grown by
    # their margins; every other point must indeed be free: compare with testing all
    doc = random_scenario(seed)
    doc["safety"] = {"margin": 40}
    doc["goal"] = {"x": 2800, "y": 500, "h": 400}  # a turned search frame
    s, space, gen = _setup(doc)
    n = 2
    shape = tuple(m + 2 * n for m in space.shape)
    got = relaxed._lattice_free(space, gen, n, shape, r).reshape(r * np.array(shape))
    fine = [r * (m - 1) + 1 for m in space.shape]
    ii, jj, kk = np.meshgrid(*(np.arange(f) / r for f in fine), indexing="ij")
    pts = space.to_world(ii.ravel(), jj.ravel(), kk.ravel())
    want = gen.static_world.points_free(pts, 0.0).reshape(fine)
    inner = got[r * n: r * n + fine[0], r * n: r * n + fine[1], r * n: r * n + fine[2]]
    assert (~want).any()  # the case tests something
    assert np.array_equal(inner, want)
    assert got.sum() == got.size - (~want).sum()  # nothing else is marked blocked


def test_the_compiled_dijkstra_has_one_specialization_the_search_loads_first():
    # the search loads relax_buckets' machine code before its clock starts
    # (RELAX_TYPES): the bound itself must call it with exactly those types
    from traj4d.search import core

    s, space, gen = _setup(CASES["margin"])
    relaxed_cost_to_go(s, space, gen)
    s2, space2, gen2 = _setup(CASES["field"])  # a speed field: per-point costs
    relaxed_cost_to_go(s2, space2, gen2)
    core.prepare(core.relax_buckets, relaxed.RELAX_TYPES)
    assert len(core.relax_buckets.overloads) == 1


def test_a_bound_over_the_memory_budget_is_skipped_and_the_optimum_stays(monkeypatch):
    # the bound's arrays are held against the plan's memory budget: a bound that would
    # not fit is not computed, and the search finds the same optimum without it

    def search():
        watch = StopCondition(max_memory=1 << 40).start()
        return plan_search(load_scenario(CASES["ellipsoid"]), Weighting(weight=1.0), stop=watch)

    guided = search()
    monkeypatch.setattr("traj4d.search.session.bytes_needed", lambda space, gen: 1 << 41)
    unguided = search()
    assert "relaxed_skipped" not in guided.stats
    assert unguided.stats["relaxed_skipped"] == 1
    assert guided.status == unguided.status == "ok"
    assert unguided.stats["expansions"] > guided.stats["expansions"]
    s = load_scenario(CASES["ellipsoid"])
    cost = [s.cost.kd * np.linalg.norm(np.diff(o.points, axis=0), axis=1).sum()
            + s.cost.kt * o.t[-1] for o in (guided, unguided)]
    assert cost[0] == pytest.approx(cost[1], rel=1e-9)


def test_the_bound_s_memory_estimate_holds_what_it_allocates():
    # its arrays per grid point, on a grid where they are most of it (the point tests'
    # temporaries are bounded by the world's PAIR_BUDGET, whatever the grid)
    import copy
    import tracemalloc

    doc = copy.deepcopy(CASES["margin"])
    doc["grid"].update(nx=100, ny=60, nh=40)
    s, space, gen = _setup(doc)

    _ = gen.point_free  # the grid points' own test, which the search does anyway
    tracemalloc.start()
    relaxed_cost_to_go(s, space, gen)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak <= relaxed.bytes_needed(space, gen) * 1.25 + 256 * 1024
