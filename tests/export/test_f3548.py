"""The F3548 export: Volume4Ds (read with uas-standards' own types) that contain the
vehicle, with the margin around it, at every instant of the flight; few of them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from traj4d.export import export_text
from traj4d.export.to_f3548 import PAD, footprint_geodetic, footprint_plane, pieces
from traj4d.geography import parse_instant, to_geodetic
from traj4d.scenario import load_scenario
from traj4d.units import to_metres

from .conftest import variant


def _parsed(text: str):
    from implicitdict import ImplicitDict
    from uas_standards.astm.f3548.v21.api import OperationalIntentDetails

    details = ImplicitDict.parse(json.loads(text), OperationalIntentDetails)
    return details.volumes


class _Volume:
    """A parsed Volume4D as plane polygon (metres), altitude band and time window."""

    def __init__(self, v4, scenario) -> None:
        from shapely.geometry import Polygon

        v3 = v4.volume
        assert v3.altitude_lower.reference == "W84" and v3.altitude_lower.units == "M"
        vertices = v3.outline_polygon.vertices
        lat = np.array([p.lat for p in vertices])
        lon = np.array([p.lng for p in vertices])
        assert len(vertices) >= 3 and (lat[0], lon[0]) != (lat[-1], lon[-1])  # not closed
        east, north = footprint_plane(lat, lon, scenario.origin)
        self.polygon = Polygon(np.column_stack([east, north]))
        assert self.polygon.is_valid
        self.low, self.high = v3.altitude_lower.value, v3.altitude_upper.value
        start = scenario.start_time
        self.t0 = (parse_instant(v4.time_start.value) - start).total_seconds()
        self.t1 = (parse_instant(v4.time_end.value) - start).total_seconds()


def _contained(flight_scenario, traj, volumes, margin_m: float, step: float = 0.02):
    """Per instant (every ``step`` s and every sample time): is the vehicle, with a ball
    of ``margin_m`` around it, inside a volume whose window holds that instant?"""
    from shapely import contains_xy, distance
    from shapely.geometry import Point

    s = flight_scenario
    times = np.union1d(np.arange(0.0, traj.duration, step), traj.t)
    p = traj.position_at(times)
    lat, lon, alt = to_geodetic(p[:, 0], p[:, 1], p[:, 2], s.origin, s.units)
    east, north = footprint_plane(lat, lon, s.origin)
    inside = np.zeros(times.size, bool)
    for v in volumes:
        now = (times >= v.t0) & (times <= v.t1)
        if not now.any():
            continue
        idx = np.flatnonzero(now)
        ok = contains_xy(v.polygon, east[idx], north[idx])
        ok &= (alt[idx] - margin_m >= v.low) & (alt[idx] + margin_m <= v.high)
        ring = v.polygon.exterior
        clear = np.array([distance(ring, Point(e, n)) for e, n in zip(east[idx[ok]],
                                                                      north[idx[ok]],
                                                                      strict=True)])
        good = idx[ok][clear >= margin_m]
        inside[good] = True
    return times, inside


def test_the_volumes_contain_the_flight_and_its_margin_at_every_instant(flight) -> None:
    scenario, result = flight
    volumes = [_Volume(v, scenario) for v in _parsed(export_text(result, scenario, "f3548"))]
    margin = to_metres(scenario.margin, scenario.units)
    assert margin == 5.0
    times, inside = _contained(scenario, result.best, volumes, margin)
    assert inside.all(), f"outside at t = {times[~inside][:5]}"
    # and they are tight: not everything is inside a volume with twice the buffer more
    _, loose = _contained(scenario, result.best, volumes, margin + 2 * (margin + PAD) + 1)
    assert not loose.all()


def test_few_volumes_in_time_order_covering_the_flight(flight) -> None:
    scenario, result = flight
    volumes = [_Volume(v, scenario) for v in _parsed(export_text(result, scenario, "f3548"))]
    assert 2 <= len(volumes) <= 6  # a detour around a tower: a handful (3 today)
    assert volumes[0].t0 <= 0.0 and volumes[-1].t1 >= result.best.duration
    for a, b in zip(volumes, volumes[1:], strict=False):
        assert a.t0 < b.t0 and b.t0 <= a.t1  # consecutive windows meet


def test_zero_margin_still_pads_the_volumes(flight) -> None:
    _, result = flight
    bare = load_scenario(variant(safety={"margin": 0}))
    volumes = [_Volume(v, bare) for v in _parsed(export_text(result, bare, "f3548"))]
    times, inside = _contained(bare, result.best, volumes, 0.0)
    assert inside.all()
    assert all(v.polygon.area > 0 for v in volumes)


def test_pieces_split_where_the_path_bends() -> None:
    straight = np.column_stack([np.linspace(0, 1000, 11), np.zeros(11), np.zeros(11)])
    assert pieces(straight, 1.0) == [(0, 10)]
    corner = np.array([[0, 0, 0], [500, 0, 0], [1000, 0, 0], [1000, 500, 0], [1000, 1000, 0]],
                      float)
    assert pieces(corner, 1.0) == [(0, 2), (2, 4)]
    assert pieces(corner, 1000.0) == [(0, 4)]


def test_footprints_convert_both_ways(flight) -> None:
    scenario, _ = flight
    east = np.array([-3000.0, 0.0, 1234.5, 20_000.0])
    north = np.array([500.0, 0.0, -777.0, 15_000.0])
    lat, lon = footprint_geodetic(east, north, scenario.origin)
    e2, n2 = footprint_plane(lat, lon, scenario.origin)
    np.testing.assert_allclose(e2, east, atol=1e-6)
    np.testing.assert_allclose(n2, north, atol=1e-6)


@pytest.mark.parametrize("missing", ["origin", "start_time"])
def test_needs_origin_and_start_time(flight, missing: str) -> None:
    from traj4d.errors import InputError

    _, result = flight
    scenario = load_scenario(variant(**{missing: None}))
    with pytest.raises(InputError) as info:
        export_text(result, scenario, "f3548")
    assert info.value.field == missing
