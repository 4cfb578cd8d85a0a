"""One small planned flight with an origin and a start time, shared by the export tests."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from traj4d import plan
from traj4d.io import write_result
from traj4d.scenario import load_scenario

#: metres; around a tower and up 40 m, with a 5 m margin (about a second to plan)
FLIGHT: dict[str, Any] = {
    "format": 1,
    "name": "export-flight",
    "units": "m",
    "origin": {"lat": 47.397742, "lon": 8.545594, "alt": 488.0},
    "start_time": "2026-12-15T09:00:00Z",
    "vehicle": {"v_min": 0, "v_max": 30, "a_min": -2.5, "a_max": 2.5, "yaw_rate_max": 30,
                "climb_rate_max": 6, "max_path_angle": 40, "max_heading_change": 60},
    "start": {"x": 0, "y": 0, "h": 60, "v": 15},
    "goal": {"x": 1200, "y": 0, "h": 100},
    "space": {"length": 1200, "width": 600, "height": 200},
    "grid": {"nx": 12, "ny": 8, "nh": 4, "nt": 150, "horizon": 150, "depth": 2},
    "cost": {"kd": 1, "kt": 5},
    "safety": {"margin": 5},
    "obstacles": [{"type": "cylinder", "name": "tower", "base": [600, 0, 0],
                   "radius_bottom": 120, "radius_top": 120, "height": 400}],
}


def variant(**changes: Any) -> dict[str, Any]:
    """FLIGHT with top-level keys replaced (None removes one)."""
    doc = copy.deepcopy(FLIGHT)
    for key, value in changes.items():
        if value is None:
            doc.pop(key, None)
        else:
            doc[key] = value
    return doc


@pytest.fixture(scope="session")
def flight():
    scenario = load_scenario(FLIGHT)
    result = plan(scenario, time_limit=60)
    assert result.status == "ok", result.message
    return scenario, result


@pytest.fixture()
def files(flight, tmp_path: Path):
    """The flight's scenario and result as files, for the command line."""
    scenario, result = flight
    s, r = tmp_path / "flight.yaml", tmp_path / "flight.result.json"
    s.write_text(yaml.safe_dump(FLIGHT), encoding="utf-8")
    write_result(result, r)
    return s, r
