"""The speed-chain bound (chains.py): every step of the rule is covered, real walks
never beat it, and the W = 1 optimum is the same with it as without."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.options import StopCondition
from traj4d.scenario import load_scenario
from traj4d.search import astar, chains, core
from traj4d.search.astar import Search, Weighting
from traj4d.search.space import SearchSpace
from traj4d.search.successors import SuccessorGenerator

from .conftest import fine_scenario, tiny

FIG10_VEHICLE = {"v_min": 0, "v_max": 100, "a_min": -3.2174, "a_max": 3.2174,
                 "yaw_rate_max": 40, "climb_rate_max": 20, "max_path_angle": 50,
                 "max_heading_change": 30}


def long_corridor(vehicle: dict, nx: int, depth: int, nt: int = 400) -> dict:
    """An empty corridor long enough for walks of many steps from its first grid point."""
    return tiny(vehicle=vehicle, space={"length": 40 * nx, "width": 600, "height": 600},
                grid={"nx": nx, "ny": 12, "nh": 12, "nt": nt, "horizon": nt, "depth": depth},
                goal={"x": 40 * nx, "y": 0, "h": 250}, start={"v": 30})


def _setup(doc: dict):
    s = load_scenario(doc)
    space = SearchSpace.from_scenario(s)
    return s, space, SuccessorGenerator(s, space)


VEHICLES = [
    FIG10_VEHICLE,
    {**FIG10_VEHICLE, "v_min": 20, "v_max": 140, "a_max": 6.0, "a_min": -9.0},
    {**FIG10_VEHICLE, "v_min": 10, "v_max": 60, "a_max": 1.5, "a_min": -2.0,
     "climb_rate_max": 5},
]


def _gains(gen: SuccessorGenerator, measure: int) -> np.ndarray:
    sp = gen.space
    if measure == 0:
        return gen.length
    spacing = (sp.dl, sp.dd, sp.dh)[measure - 1]
    return np.abs(np.c_[gen.di, gen.dj, gen.dk][:, measure - 1]) * spacing


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("depth", [1, 3])
def test_every_step_of_the_rule_is_a_step_between_bins_no_faster(vehicle, depth):
    s, space, gen = _setup(long_corridor(vehicle, 60, depth))
    cell = int(space.cell_id(30, 6, 6))  # inside: every offset stays in the grid
    w = chains._bin_width(gen)
    vmin, vmax = float(gen.vmin_const), float(gen.vmax_const)
    rng = np.random.default_rng(depth)
    speeds = np.r_[rng.uniform(vmin, vmax, 150), vmin, vmax,
                   np.arange(1, chains.BINS - 1)[::9] * w]  # bin edges too
    climb = gen.dh_abs / gen.climb_rate_max
    best, length, climb_time, gains = chains.step_table(gen)
    # each offset's kind of step (its length, climb time and extents), and the gain
    # the table credits it in every measure
    rows = np.c_[length, climb_time, gains[:, 1:]]
    mine = np.c_[gen.length, climb, *(_gains(gen, a) for a in (1, 2, 3))]
    of_offset = np.array([int(np.flatnonzero(np.all(rows == r, axis=1))[0]) for r in mine])
    for measure in range(len(chains.MEASURES)):
        np.testing.assert_array_equal(gains[of_offset, measure], _gains(gen, measure))
    # the table is one for all measures: every successor's step is in it, no slower
    checked = 0
    for v in speeds:
        succ = gen.expand(cell, 0, float(v), -1, 0.0)
        k = min(int(v / w), chains.BINS - 1)
        k2 = np.minimum((succ.v / w).astype(np.int64), chains.BINS - 1)
        table = best[k, k2, of_offset[succ.offset]]
        assert np.all(table <= succ.step_time), v
        checked += len(succ)
    assert checked >= speeds.size  # about as many steps as speeds, or more


def _walk(gen, space, rng, bound, measure, steps):
    """A walk of the real rule from the corridor's first grid point at a random speed:
    each step the one gaining most over the start bin's rate (gain - rate t), now and
    then another; (speed, gain, time) per step."""
    gains = _gains(gen, measure)
    cell, l, t = int(space.cell_id(0, 6, 6)), 0, 0.0
    v = float(rng.uniform(float(gen.vmin_const), float(gen.vmax_const)))
    rate = bound.rate[measure, min(int(v / bound.bin_width), chains.BINS - 1)]
    heading = -1
    out = []
    for _ in range(steps):
        succ = gen.expand(cell, l, v, heading, t)
        if len(succ) == 0:
            break
        score = gains[succ.offset] - rate * succ.step_time
        pick = int(np.argmax(score)) if rng.random() < 0.7 else int(rng.integers(len(succ)))
        out.append((v, float(gains[succ.offset[pick]]), float(succ.step_time[pick])))
        cell, l, v = int(succ.target[pick]), int(succ.l[pick]), float(succ.v[pick])
        heading, t = int(succ.offset[pick]), t + float(succ.step_time[pick])
    return out


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_no_walk_of_the_rule_gains_more_than_the_bound_allows(vehicle):
    """The bound's claim: from a speed in bin k, every walk of n >= 1 steps has
    sum(gain - rate[k] t) <= excess[k], so that covering D takes (D - excess) / rate."""
    s, space, gen = _setup(long_corridor(vehicle, 200, 3))
    bound = chains.chain_bound(gen)
    assert bound is not None
    rng = np.random.default_rng(7)
    w = bound.bin_width
    stretches = 0
    for measure in range(len(chains.MEASURES)):
        for _ in range(12):
            walk = _walk(gen, space, rng, bound, measure, 60)
            # every stretch of the walk, from its own first speed's bin
            for a in range(len(walk)):
                k = min(int(walk[a][0] / w), chains.BINS - 1)
                r, e = bound.rate[measure, k], bound.excess[measure, k]
                if r <= 0:
                    continue
                total = np.cumsum([g - r * t for _, g, t in walk[a:]])
                assert np.all(total <= e + 1e-6 * (1 + abs(e))), (measure, a, total.max(), e)
                stretches += total.size
    assert stretches > 1000


def test_the_chains_of_fig10_on_a_fine_grid_are_those_found_by_hand():
    """Fig. 10's vehicle with 83 ft cells and dt = 1 s (the 120^3 case of chains.py):
    from 60 ft/s no chain is faster than 60 <-> 72.5 on the longest diagonal, 66.25 ft/s."""
    doc = tiny(vehicle=FIG10_VEHICLE, space={"length": 10_000, "width": 2500, "height": 2500},
               grid={"nx": 120, "ny": 120, "nh": 120, "nt": 200, "horizon": 200, "depth": 3},
               goal={"x": 10_000, "y": 0, "h": 250})
    s, space, gen = _setup(doc)
    bound = chains.chain_bound(gen)
    k = int(60 / bound.bin_width)
    # the real 2-cycle: 265 ft in 4 s from 60 to 72.5 and back
    step = math.sqrt(250**2 + 2 * (2500 / 120 * 3) ** 2)
    assert 2 * step / 8 <= bound.rate[0, k] <= 2 * step / 8 * 1.01
    assert bound.rate[1, k] == pytest.approx(62.5, rel=1e-4)  # 250 ft of x per 4 s
    assert bound.slower_than(60.0, astar.CHAIN_WORTH)


def test_no_bound_under_a_speed_field():
    s, space, gen = _setup(tiny(vehicle={"v_max": "50 + 100 * abs(y) / 750"}, start={"v": 40}))
    assert chains.chain_bound(gen) is None


def test_the_compiled_cost_is_the_vectorized_one():
    s, space, gen = _setup(long_corridor(FIG10_VEHICLE, 120, 3))
    bound = chains.chain_bound(gen)
    rng = np.random.default_rng(3)
    cells = rng.integers(0, space.n_cells, 400)
    d = gen.goal_distance_at[cells]
    v = rng.uniform(0, 110, 400)  # some beyond v_max's bin: no bound there
    lengths = d * rng.uniform(1.0, 1.3, 400)
    path_length = np.zeros(space.n_cells)
    path_length[cells] = lengths
    for given in (None, path_length):
        want = bound.cost_to_go(cells, d, v, 0.5, 0.5, given)
        arrays = bound.arrays(given)
        got = [core._chain_cost(arrays, int(c), float(x), float(u), 1 / bound.bin_width,
                                chains.BINS, 0.5, 0.5) for c, x, u in zip(cells, d, v, strict=True)]
        np.testing.assert_allclose(got, want, rtol=1e-12)
    assert np.any(want == 0) and np.any(want > 0.5 * d + 0.5 * d / 100)


def _cost(s, out) -> float:
    steps = np.linalg.norm(np.diff(out.points, axis=0), axis=1).sum()
    return s.cost.kd * steps + s.cost.kt * float(out.t[-1])


# fine grids where the chains are below v_max, each solved in well under a second:
# from 46 % of v_max (seed 35) to 97 % (12), so that both ways of pairing the bound
# with the relaxed graph are taken (astar.CHAIN_WORTH); 16 and 22 have no path
FINE_SEEDS = [0, 1, 2, 6, 8, 10, 12, 16, 17, 20, 22, 25, 26, 35]


@pytest.mark.parametrize("seed", FINE_SEEDS)
def test_the_optimum_at_w1_is_the_same_with_the_bound_and_without(seed, monkeypatch):
    s = load_scenario(fine_scenario(seed))
    found = {}
    for use in (True, False):
        monkeypatch.setattr(astar, "CHAIN_MIN_POINTS", 0 if use else 10**12)
        search = Search(s)
        found[use] = search.run(Weighting(weight=1.0), stop=StopCondition(time_limit=30))
        assert found[use].status in ("ok", "no_path")
        if use and found[use].status == "ok":
            bound = search.chain_bound()
            assert bound is not None
            # along the optimal path, the bound never exceeds the cost still to fly
            out = found[use]
            cells = search.space.cell_id(*search.space.nearest(*out.points.T))
            seg = np.linalg.norm(np.diff(out.points, axis=0), axis=1)
            left = (s.cost.kd * np.r_[np.cumsum(seg[::-1])[::-1], 0.0]
                    + s.cost.kt * (out.t[-1] - out.t))
            h = bound.cost_to_go(cells, search.gen.goal_distance_at[cells], out.v,
                                 s.cost.kd, s.cost.kt, search.path_length)
            assert np.all(h <= left + 1e-9 * (1 + left))
    assert found[True].status == found[False].status
    if found[True].status == "ok":
        assert _cost(s, found[True]) == pytest.approx(_cost(s, found[False]), rel=1e-9)


def test_the_bound_cuts_the_search_where_the_chains_bind(monkeypatch):
    """Fig. 10's vehicle in an 83 ft grid (21 ft across): the same optimum, a small
    fraction of the states (83 against 8,883 when written)."""
    doc = tiny(vehicle=FIG10_VEHICLE, space={"length": 4000, "width": 500, "height": 500},
               grid={"nx": 48, "ny": 24, "nh": 24, "nt": 150, "horizon": 150, "depth": 3},
               goal={"x": 4000, "y": 0, "h": 250},
               obstacles=[{"type": "ellipsoid", "name": "e", "center": [2000, 20, 260],
                           "semi_axes": [100, 60, 60]}])
    s = load_scenario(doc)
    found = {}
    for use in (True, False):
        monkeypatch.setattr(astar, "CHAIN_MIN_POINTS", 0 if use else 10**12)
        found[use] = Search(s).run(Weighting(weight=1.0), stop=StopCondition(time_limit=60))
        assert found[use].status == "ok"
    assert _cost(s, found[True]) == pytest.approx(_cost(s, found[False]), rel=1e-9)
    assert found[True].stats["expansions"] * 20 < found[False].stats["expansions"]
