"""The built-in city (issue 12): thousands of buildings on a street grid, regenerated exactly."""

from __future__ import annotations

import importlib.util
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from traj4d.scenario import Scenario, builtin_scenarios, load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "make_city.py"


def _make_city():
    spec = importlib.util.spec_from_file_location("make_city", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def city() -> Scenario:
    return load_scenario("city")


def test_the_script_regenerates_the_committed_file_byte_for_byte() -> None:
    text = _make_city().city_yaml()
    assert text.encode() == builtin_scenarios()["city"].read_bytes(), (
        "src/traj4d/scenarios/city.yaml is stale: run `python scripts/make_city.py`")


def test_another_seed_makes_another_city() -> None:
    make = _make_city()
    assert make.city_yaml(make.SEED + 1) != make.city_yaml()


def test_thousands_of_buildings_boxes_and_meshes(city: Scenario) -> None:
    kinds = Counter(o.kind for o in city.obstacles)
    assert len(city.obstacles) >= 2000
    assert set(kinds) == {"cuboid", "mesh"} and kinds["mesh"] >= 20
    assert all(o.is_static for o in city.obstacles)
    found = _make_city().buildings()  # the file's obstacles (the byte-for-byte test)
    assert [b["name"] for b in found] == [o.name for o in city.obstacles]
    boxes = np.array([b["center"] + b["size"] for b in found if b["type"] == "cuboid"])
    # varied footprints and heights: low blocks to climb over, towers above the ceiling
    tops, bottoms = boxes[:, 2] + boxes[:, 5] / 2, boxes[:, 2] - boxes[:, 5] / 2
    assert tops.min() < 100 < city.space.height < tops.max()
    assert 0.1 < np.mean(tops > city.space.height) < 0.6
    assert np.ptp(boxes[:, 3]) > 50 and np.ptp(boxes[:, 4]) > 50
    assert bottoms.max() < 0  # from below the ground: no flight slides along a bottom face


def test_start_and_goal_are_free_but_the_straight_line_is_not(city: Scenario) -> None:
    st, gl = city.start, city.goal
    ends = np.array([[st.x, st.y, st.h], [gl.x, gl.y, gl.h]])
    assert city.world.points_free(ends).all()
    assert (st.h, gl.h) == (50, 50) and (st.x, st.y) != (gl.x, gl.y)
    assert st.x < gl.x and st.y < gl.y  # opposite corners, SW to NE
    assert not city.world.segments_free_static(ends[:1], ends[1:])[0]


def test_the_streets_are_free(city: Scenario) -> None:
    st, gl = city.start, city.goal
    # along the start's street east, then the goal's street north: a path exists
    corner = [gl.x, st.y, st.h]
    p0 = np.array([[st.x, st.y, st.h], corner, [st.x, st.y, 0.5], [st.x, st.y, 390.0]])
    p1 = np.array([corner, [gl.x, gl.y, gl.h], [gl.x, st.y, 0.5], [gl.x, st.y, 390.0]])
    assert city.world.segments_free_static(p0, p1).all()
