"""A track across the antimeridian is exported cut there (RFC 7946, section 3.1.9): a
MultiLineString whose lines meet on the meridian, read back by shapely."""

from __future__ import annotations

import json

import numpy as np
import pytest

from traj4d.export import export_text
from traj4d.export.samples import dense_samples
from traj4d.export.to_geojson import cut_at_antimeridian
from traj4d.geography import to_local
from traj4d.scenario import load_scenario

from .conftest import FLIGHT, variant

#: the export flight (1200 m east) placed so that it crosses 180 degrees east at
#: about x = 380 m
ACROSS = {**FLIGHT["origin"], "lon": 179.995}


@pytest.fixture(scope="module")
def across(flight):
    """The flight's own trajectory (the frame is local: the same flight) in a scenario
    whose origin puts it across the antimeridian, and its GeoJSON read back."""
    from shapely.geometry import shape

    _, result = flight
    scenario = load_scenario(variant(origin=ACROSS))
    feature = json.loads(export_text(result, scenario, "geojson"))
    return scenario, result, feature, shape(feature["geometry"])


def test_the_track_is_cut_in_two_lines_within_180_degrees(across) -> None:
    _, _, feature, geometry = across
    assert feature["geometry"]["type"] == "MultiLineString"
    assert geometry.geom_type == "MultiLineString" and geometry.has_z
    west, east = (np.asarray(line.coords) for line in geometry.geoms)
    for line in (west, east):
        assert np.all(np.abs(line[:, 0]) <= 180.0)
        assert np.all(np.abs(np.diff(line[:, 0])) < 1.0)  # no line jumps across the globe
    assert np.all(west[:, 0] > 179.0) and np.all(east[:, 0] < -179.0)
    # they meet on the meridian: the same latitude and altitude, 180 then -180
    assert west[-1, 0] == 180.0 and east[0, 0] == -180.0
    np.testing.assert_array_equal(west[-1, 1:], east[0, 1:])


def test_every_sample_is_kept_and_the_crossing_lies_on_the_flight(across) -> None:
    scenario, result, feature, geometry = across
    dense = dense_samples(result.best, scenario.units, scenario.origin)
    west, east = (np.asarray(line.coords) for line in geometry.geoms)
    kept = np.concatenate([west[:-1], east[1:]])
    np.testing.assert_array_equal(kept, np.column_stack([dense.lon, dense.lat, dense.alt]))
    props = feature["properties"]
    assert [len(t) for t in props["t"]] == [len(west), len(east)]
    assert [len(t) for t in props["coordTimes"]] == [len(west), len(east)]
    assert [len(v) for v in props["v"]] == [len(west), len(east)]
    # the crossing, put back in the local frame, is on the flown segment (the straight
    # line in longitude and latitude stays within 0.1 m of it), at its time
    lon, lat, alt = west[-1]
    x, y, h = to_local(lat, lon, alt, scenario.origin, scenario.units)
    k = len(west) - 2  # the dense sample before it
    p0 = np.array([dense.x[k], dense.y[k], dense.h[k]])
    p1 = np.array([dense.x[k + 1], dense.y[k + 1], dense.h[k + 1]])
    f = float(np.dot([x, y, h] - p0, p1 - p0) / np.dot(p1 - p0, p1 - p0))
    assert 0.0 < f < 1.0
    assert np.linalg.norm(p0 + f * (p1 - p0) - [x, y, h]) < 0.1
    t = props["t"][0][-1]
    assert t == props["t"][1][0] and dense.t[k] < t < dense.t[k + 1]


def test_a_track_that_stays_on_one_side_is_one_linestring_as_before(flight) -> None:
    scenario, result = flight
    feature = json.loads(export_text(result, scenario, "geojson"))
    assert feature["geometry"]["type"] == "LineString"
    assert isinstance(feature["properties"]["t"][0], float)


@pytest.mark.parametrize(("lons", "expected"), [
    ([179.9, -179.9, -179.8], [[179.9, 180.0], [-180.0, -179.9, -179.8]]),
    ([-179.9, 179.9], [[-179.9, -180.0], [180.0, 179.9]]),
    # a sample on the meridian ends one line and starts the next
    ([179.9, 180.0, -179.9], [[179.9, 180.0], [-180.0, -179.9]]),
    # touching the meridian and turning back is no crossing (-180 written as 180)
    ([179.9, -180.0, 179.8], [[179.9, 180.0, 179.8]]),
    ([179.9, -179.9, 179.9], [[179.9, 180.0], [-180.0, -179.9, -180.0], [180.0, 179.9]]),
    ([8.5, 8.6], [[8.5, 8.6]]),
])
def test_cutting_rows(lons: list[float], expected: list[list[float]]) -> None:
    rows = [[lon, 60.0 + i, 100.0, float(i), 5.0] for i, lon in enumerate(lons)]
    lines = cut_at_antimeridian(rows)
    assert [[r[0] for r in line] for line in lines] == expected
    for a, b in zip(lines, lines[1:], strict=False):
        assert a[-1][1:] == b[0][1:]  # the same crossing on both sides
    if len(lines) > 1 and lines[0][-1][1] not in [r[1] for r in rows]:  # interpolated
        # halfway in longitude: halfway in latitude and time, the altitude and speed kept
        assert lines[0][-1][1:] == pytest.approx([60.5, 100.0, 0.5, 5.0])
