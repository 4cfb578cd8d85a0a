"""The compiled successor rule against a numpy twin (``successor_reference.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.scenario import load_scenario
from traj4d.search.space import SearchSpace
from traj4d.search.successors import SuccessorGenerator

from .conftest import random_scenario
from .successor_reference import reference_successors


def _scenario(case: str):
    if case == "paper-fig13":
        return load_scenario(case)  # a speed field
    seed = int(case.split("-")[1])
    doc = random_scenario(seed)
    if seed % 3 == 1:
        doc["goal"]["v"] = 30.0 + 10 * (seed % 10)  # arrivals at exactly the goal speed
    if seed % 3 == 2:
        doc["vehicle"]["v_min"] = 0  # hovering: clipped copies, V_c = 0 states
    return load_scenario(doc)


@pytest.mark.parametrize("case", ["paper-fig13"] + [f"random-{500 + i}" for i in range(6)])
def test_compiled_successors_equal_the_numpy_twin(case):
    scenario = _scenario(case)
    space = SearchSpace.from_scenario(scenario)
    gen = SuccessorGenerator(scenario, space)
    rng = np.random.default_rng(7)
    v_top = float(np.max(gen.vmax_at)) if gen.vmax_at is not None else gen.vmax_const
    goal = gen.goal_cell
    total = into_goal = 0
    for trial in range(60):
        # random states, a quarter of them one offset from the goal, some standing still
        cell = int(rng.integers(space.n_cells))
        if trial % 4 == 0:
            step = int(gen.cell_step[rng.integers(gen.cell_step.size)])
            cell = min(max(goal - step, 0), space.n_cells - 1)
        l = int(rng.integers(0, space.nt))
        vc = 0.0 if trial % 5 == 0 else float(rng.uniform(0, 1.1 * v_top))
        came = int(rng.integers(-1, gen.heading.size))
        t = float(rng.uniform(0, l * space.dt))
        got = gen.expand(cell, l, vc, came, t)
        want = reference_successors(gen, cell, l, vc, came, t)
        total += len(got)
        into_goal += int(np.count_nonzero(got.target == goal))
        for key in ("offset", "target", "l", "v", "step_time"):
            np.testing.assert_array_equal(getattr(got, key), want[key], err_msg=key)
        np.testing.assert_array_equal(got.step_length, gen.length[got.offset])
        assert np.all(got.parent == 0)
    assert total > 500 and into_goal > 0  # the states had successors, some into the goal


@pytest.mark.parametrize("case", ["paper-fig13", "random-501", "random-502"])
def test_goal_distances_are_eq60_at_every_grid_point(case):
    """The generator's distances to the goal grid point, summed per column and level,
    are bit for bit eq. 60 at each grid point."""
    s = _scenario(case)
    gen = SuccessorGenerator(s, SearchSpace.from_scenario(s))
    d = gen.points - gen.goal_point
    direct = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    np.testing.assert_array_equal(gen.goal_distance_at, direct)
