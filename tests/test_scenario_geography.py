"""Scenario fields ``origin`` and ``start_time`` (docs/scenario-format.md, Geography):
validated with the field named (exit 2), printed by ``traj4d info``, and planning in
the local frame of an origin is planning in plain x, y, h."""

from __future__ import annotations

import copy
from datetime import UTC, datetime
from typing import Any

import numpy as np
import pytest

from traj4d import plan
from traj4d.cli import main
from traj4d.errors import ScenarioError
from traj4d.geography import Origin
from traj4d.scenario import load_scenario
from traj4d.units import METRES_PER_UNIT

FT = METRES_PER_UNIT["ft"]

#: a small flight in feet around one ellipsoid (about a second to plan)
FEET: dict[str, Any] = {
    "format": 1,
    "name": "geo-feet",
    "units": "ft",
    "vehicle": {"v_min": 0, "v_max": 100, "a_min": -8, "a_max": 8, "yaw_rate_max": 40,
                "climb_rate_max": 20, "max_path_angle": 50, "max_heading_change": 60},
    "start": {"x": 0, "y": 0, "h": 200, "v": 50},
    "goal": {"x": 3000, "y": 0, "h": 200},
    "space": {"length": 3000, "width": 1600, "height": 600},
    "grid": {"nx": 12, "ny": 8, "nh": 4, "nt": 120, "horizon": 120, "depth": 2},
    "cost": {"kd": 1, "kt": 10},
    "safety": {"margin": 20},
    "obstacles": [{"type": "ellipsoid", "center": [1500, 0, 0],
                   "semi_axes": [300, 300, 900]}],
}

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}


def in_metres(doc: dict[str, Any]) -> dict[str, Any]:
    """The same flight written in metres: every length (and length/s, length/s^2) times
    0.3048, kd over 0.3048 so that eq. 1 costs the same."""
    out = copy.deepcopy(doc)
    out["units"] = "m"
    v = out["vehicle"]
    for key in ("v_min", "v_max", "a_min", "a_max", "climb_rate_max"):
        v[key] *= FT
    for point in (out["start"], out["goal"]):
        for key in point:
            point[key] *= FT
    for key in out["space"]:
        out["space"][key] *= FT
    out["safety"]["margin"] *= FT
    out["cost"]["kd"] /= FT
    for o in out["obstacles"]:
        o["center"] = [c * FT for c in o["center"]]
        o["semi_axes"] = [c * FT for c in o["semi_axes"]]
    return out


def test_origin_and_start_time_are_read() -> None:
    doc = dict(FEET, origin=ORIGIN, start_time="2026-12-15T10:00:00+01:00")
    s = load_scenario(doc)
    assert s.origin == Origin(**ORIGIN)
    assert s.start_time == datetime(2026, 12, 15, 9, tzinfo=UTC)
    plain = load_scenario(FEET)
    assert plain.origin is None and plain.start_time is None


def test_a_metres_scenario_with_an_origin_plans_like_the_same_one_in_feet() -> None:
    feet = plan(load_scenario(FEET), refine=False)
    metres = plan(load_scenario(dict(in_metres(FEET), origin=ORIGIN,
                                     start_time="2026-12-15T09:00:00Z")), refine=False)
    assert feet.status == metres.status == "ok"
    a, b = feet.coarse, metres.coarse
    assert len(a) == len(b) > 2
    np.testing.assert_allclose(b.t, a.t, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.points / FT, a.points, rtol=1e-9, atol=1e-7)
    np.testing.assert_allclose(b.v / FT, a.v, rtol=1e-9)
    assert np.ptp(a.y) > 100  # it went around the obstacle: the comparison says something


@pytest.mark.parametrize(("change", "field", "rule"), [
    ({"origin": {"lat": 91, "lon": 0, "alt": 0}}, "origin.lat", "must be <= 90 (got 91)"),
    ({"origin": {"lat": -90.5, "lon": 0, "alt": 0}}, "origin.lat", "must be >= -90"),
    ({"origin": {"lat": 0, "lon": 180.5, "alt": 0}}, "origin.lon", "must be <= 180"),
    ({"origin": {"lat": 0, "lon": -181, "alt": 0}}, "origin.lon", "must be >= -180"),
    ({"origin": {"lat": 0, "lon": 0, "alt": float("inf")}}, "origin.alt", "finite"),
    ({"origin": {"lat": 0, "lon": 0, "alt": "high"}}, "origin.alt", "must be a number"),
    ({"origin": {"lat": 0, "lon": 0}}, "origin.alt", "required"),
    ({"origin": {"lat": 0, "lon": 0, "alt": 0, "h": 0}}, "origin.h", "unknown key"),
    ({"start_time": "2026-12-15T09:00:00"}, "start_time", "must give its UTC offset"),
    ({"start_time": "tomorrow"}, "start_time", "RFC 3339"),
    ({"start_time": 12}, "start_time", "RFC 3339"),
])
def test_bad_geography_names_the_field(change: dict[str, Any], field: str, rule: str) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(dict(FEET, **change))
    assert info.value.field == field
    assert rule in info.value.rule


def test_bad_geography_is_exit_2_with_one_line(tmp_path, capsys) -> None:
    path = tmp_path / "bad.yaml"
    text = "\n".join(f"{k}: {v!r}" for k, v in FEET.items() if k != "obstacles")
    path.write_text(text.replace("'", '"') + "\norigin: {lat: 100, lon: 0, alt: 0}\n")
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"traj4d: {path}: origin.lat: must be <= 90 (got 100)"


def test_an_unquoted_yaml_time_is_read_and_one_without_offset_refused(tmp_path, capsys) -> None:
    base = "\n".join(f"{k}: {v!r}" for k, v in FEET.items() if k != "obstacles")
    base = base.replace("'", '"')
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.yaml"
    good.write_text(base + "\nstart_time: 2026-12-15T09:00:00Z\n")
    bad.write_text(base + "\nstart_time: 2026-12-15 09:00:00\n")
    assert load_scenario(good).start_time == datetime(2026, 12, 15, 9, tzinfo=UTC)
    assert main(["info", str(bad)]) == 2
    assert "start_time: must give its UTC offset" in capsys.readouterr().err


def test_info_prints_origin_and_start_time(tmp_path, capsys) -> None:
    path = tmp_path / "geo.yaml"
    base = "\n".join(f"{k}: {v!r}" for k, v in FEET.items() if k != "obstacles")
    path.write_text(base.replace("'", '"') + "\norigin: {lat: 47.397742, lon: 8.545594,"
                    " alt: 488.0}\nstart_time: '2026-12-15T10:00:00+01:00'\n")
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "origin lat 47.397742, lon 8.545594, alt 488 m (WGS-84)" in out
    assert "t = 0 at 2026-12-15T09:00:00Z" in out
    plain = tmp_path / "plain.yaml"
    plain.write_text(base.replace("'", '"') + "\n")
    assert main(["info", str(plain)]) == 0
    assert "origin lat" not in capsys.readouterr().out
