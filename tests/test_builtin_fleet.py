"""The built-in fleet ``city-deliveries``: found by name, not listed as a scenario, and
drawn as scripts/make_fleet.py promises (street intersections, free, four depots)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.fleet import load_fleet
from traj4d.scenario import builtin_scenarios
from traj4d.scenario.files import builtin_fleets

PITCH = 240.0  # ft between the city's street centre lines


@pytest.fixture(scope="module")
def fleet():
    return load_fleet("city-deliveries")


def test_the_fleet_is_a_builtin_fleet_and_not_a_scenario() -> None:
    assert "city-deliveries" in builtin_fleets()
    assert builtin_fleets()["city-deliveries"].name == "city-deliveries.fleet.yaml"
    assert not any(name.endswith(".fleet") for name in builtin_scenarios())
    assert "city" in builtin_scenarios()


def test_a_fleet_name_is_not_a_scenario_name() -> None:
    from traj4d.errors import ScenarioError
    from traj4d.scenario import load_scenario

    with pytest.raises(ScenarioError, match="file not found"):
        load_scenario("city-deliveries")


def test_loaded_by_name_twenty_deliveries_from_four_depots(fleet) -> None:
    assert fleet.name == "city-deliveries" and fleet.world.name == "city"
    assert (fleet.lateral, fleet.vertical) == (100.0, 50.0)
    assert len(fleet.vehicles) == 20
    starts = [(v.scenario.start.x, v.scenario.start.y) for v in fleet.vehicles]
    assert len(set(starts)) == 4
    departures = [v.scenario.start.t for v in fleet.vehicles]
    assert 0 <= min(departures) and max(departures) <= 120 and np.ptp(departures) > 60
    goals = [(v.scenario.goal.x, v.scenario.goal.y) for v in fleet.vehicles]
    assert len(set(goals)) == 20 and not set(goals) & set(starts)


def test_every_start_and_goal_is_a_free_street_intersection(fleet) -> None:
    world = fleet.world.world
    for v in fleet.vehicles:
        s, g = v.scenario.start, v.scenario.goal
        for x, y, h in ((s.x, s.y, s.h), (g.x, g.y, g.h)):
            assert x % PITCH == 0 and y % PITCH == 0, v.name
            assert world.points_free(np.array([[x, y, h]]), s.t).all(), v.name
        assert math.hypot(g.x - s.x, g.y - s.y) >= 3000, v.name
