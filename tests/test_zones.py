"""``type: zones`` (docs/scenario-format.md, Zones): GeoJSON features become prisms in the
local east-north-up frame, with heights, windows, names and margins from the file and
the entry; every bad file is one line naming the file, the feature and the rule."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d
import pytest
import yaml

from traj4d.errors import ScenarioError
from traj4d.scenario import load_scenario

ORIGIN = {"lat": 47.3977, "lon": 8.5456, "alt": 488.0}
START = "2026-12-15T09:00:00Z"
FT = 0.3048


def geodetic(x: float, y: float) -> list[float]:
    """[lon, lat] of the local offset (x, y) metres at the origin's height (pymap3d)."""
    lat, lon, _ = pymap3d.enu2geodetic(x, y, 0.0, ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"])
    return [float(lon), float(lat)]


def ring(points: list[tuple[float, float]]) -> list[list[float]]:
    out = [geodetic(x, y) for x, y in points]
    return [*out, out[0]]


SQUARE = [(1000, 500), (1400, 500), (1400, 900), (1000, 900)]
TRIANGLE = [(2000, -800), (2400, -800), (2200, -400)]


def feature(geometry: dict[str, Any], **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": props, "geometry": geometry}


def polygon(points=SQUARE) -> dict[str, Any]:
    return {"type": "Polygon", "coordinates": [ring(points)]}


def collection(*features: dict[str, Any]) -> dict[str, Any]:
    return {"type": "FeatureCollection", "features": list(features)}


def scenario(tmp_path: Path, zones: Any, *, units: str = "m", entry: dict | None = None,
             **top: Any) -> Path:
    """A scenario of ``units`` with one zones entry reading ``zones`` (a document or
    text) from ``z.geojson``; ``top`` replaces top-level keys (None removes one)."""
    text = zones if isinstance(zones, str) else json.dumps(zones)
    (tmp_path / "z.geojson").write_text(text)
    k = 1.0 if units == "m" else 1 / FT
    doc: dict[str, Any] = {
        "format": 1, "units": units, "origin": ORIGIN, "start_time": START,
        "vehicle": {"v_min": 0, "v_max": 20 * k, "a_min": -2 * k, "a_max": 2 * k,
                    "yaw_rate_max": 30, "climb_rate_max": 4 * k, "max_path_angle": 20,
                    "max_heading_change": 45},
        "start": {"x": 0, "y": 0, "h": 60 * k, "v": 15 * k},
        "goal": {"x": 4000 * k, "y": 0, "h": 60 * k},
        "space": {"length": 4000 * k, "width": 3000 * k, "height": 150 * k},
        "grid": {"nx": 20, "ny": 10, "nh": 3, "nt": 150, "horizon": 600, "depth": 2},
        "cost": {"kd": 1, "kt": 1},
        "obstacles": [{"type": "zones", "file": "z.geojson", **(entry or {})}],
    }
    for key, value in top.items():
        if value is None:
            doc.pop(key)
        else:
            doc[key] = value
    path = tmp_path / "scen.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def refused(path: Path) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert str(err).startswith(f"{path}: ") and "\n" not in str(err)
    return err


# -- placement --------------------------------------------------------------------------


@pytest.mark.parametrize("units", ["m", "ft"])
def test_a_polygon_lands_at_its_local_offsets(tmp_path: Path, units: str) -> None:
    s = load_scenario(scenario(tmp_path, collection(feature(polygon())), units=units))
    (o,) = s.obstacles
    assert o.kind == "prism" and o.anchor[0].c == 0.0
    k = 1.0 if units == "m" else FT
    got = np.array(o.polygon) * k  # metres
    assert got.shape == (4, 2)  # the closing position is dropped
    # the vertices were made at h = 0 of the tangent plane and are read at the origin's
    # height, 0.1 m lower at 1.4 km, along a normal tilted by 2e-4: 2e-5 m apart
    np.testing.assert_allclose(got, np.array(SQUARE, float), atol=1e-4)


def test_far_vertices_are_placed_on_the_curved_earth_not_a_flat_one(tmp_path: Path) -> None:
    # 10 km north: the local (x, y) of each vertex is pymap3d's east and north of its
    # latitude and longitude at the origin's height (to 1e-6 m), while "degrees times
    # metres per degree" would miss by metres
    far = [(0, 10000), (500, 10000), (500, 10500)]
    doc = collection(feature(polygon(far)))
    s = load_scenario(scenario(tmp_path, doc, space={"length": 4000, "width": 30000,
                                                     "height": 150}))
    lon, lat = np.array(doc["features"][0]["geometry"]["coordinates"][0][:-1]).T
    e, n, _ = pymap3d.geodetic2enu(lat, lon, np.full(3, ORIGIN["alt"]), ORIGIN["lat"],
                                   ORIGIN["lon"], ORIGIN["alt"])
    got = np.array(s.obstacles[0].polygon)
    np.testing.assert_allclose(got, np.column_stack([e, n]), atol=1e-6)
    np.testing.assert_allclose(got, np.array(far, float), atol=0.05)
    naive = (lat[0] - ORIGIN["lat"]) * 111_132.0
    assert abs(naive - 10000) > 1.0


def test_a_multipolygon_is_one_prism_per_polygon(tmp_path: Path) -> None:
    multi = {"type": "MultiPolygon", "coordinates": [[ring(SQUARE)], [ring(TRIANGLE)]]}
    s = load_scenario(scenario(tmp_path, collection(feature(multi, name="pair"))))
    a, b = s.obstacles
    assert (a.name, b.name) == ("z.geojson#pair[0]", "z.geojson#pair[1]")
    np.testing.assert_allclose(np.array(a.polygon), np.array(SQUARE, float), atol=1e-4)
    np.testing.assert_allclose(np.array(b.polygon), np.array(TRIANGLE, float), atol=1e-4)


def test_names_come_from_the_feature_or_its_index_and_the_entry(tmp_path: Path) -> None:
    fc = collection(feature(polygon(), name="airport"), feature(polygon(TRIANGLE)),
                    {**feature(polygon([(3000, 0), (3100, 0), (3100, 100)])), "id": 17})
    s = load_scenario(scenario(tmp_path, fc))
    assert [o.name for o in s.obstacles] == ["z.geojson#airport", "z.geojson#features[1]",
                                             "z.geojson#17"]
    s = load_scenario(scenario(tmp_path, fc, entry={"name": "nfz"}))
    assert [o.name for o in s.obstacles][0] == "nfz#airport"


def test_heights_are_metres_above_the_origin_in_the_scenarios_units(tmp_path: Path) -> None:
    fc = collection(feature(polygon(), floor=30, ceiling=120))
    for units, k in (("m", 1.0), ("ft", 1 / FT)):
        (o,) = load_scenario(scenario(tmp_path, fc, units=units)).obstacles
        assert o.dims[0].c == pytest.approx(30 * k)
        assert o.dims[1].c == pytest.approx(120 * k)


def test_default_heights_reach_into_the_ground_and_far_above_the_space(tmp_path: Path) -> None:
    s = load_scenario(scenario(tmp_path, collection(feature(polygon())),
                               entry={"margin": 25}))
    (o,) = s.obstacles
    floor, ceiling = o.dims[0].c, o.dims[1].c
    assert floor == -s.space.height  # h = 0 is inside: nothing slips under
    assert ceiling == 2 * s.space.height + 25  # open_ceiling: top + top + margin
    assert o.margin == 25.0
    # a floor above the space still gets a ceiling above it
    (o,) = load_scenario(scenario(tmp_path, collection(feature(polygon(), floor=400)))).obstacles
    assert o.dims[1].c == 400 + 150


def test_the_margin_is_the_entrys_or_the_global_one(tmp_path: Path) -> None:
    fc = collection(feature(polygon()), feature(polygon(TRIANGLE)))
    s = load_scenario(scenario(tmp_path, fc, safety={"margin": 12}))
    assert [o.margin for o in s.obstacles] == [12.0, 12.0]
    s = load_scenario(scenario(tmp_path, fc, safety={"margin": 12}, entry={"margin": 0}))
    assert [o.margin for o in s.obstacles] == [0.0, 0.0]


def test_windows_come_from_active_from_and_active_to(tmp_path: Path) -> None:
    fc = collection(
        feature(polygon(), active_from="2026-12-15T09:01:00Z",
                active_to="2026-12-15T10:03:00+01:00"),
        feature(polygon(TRIANGLE), active_from="2026-12-15T09:02:00Z"),
        feature(polygon([(3000, 0), (3100, 0), (3100, 100)]), active_to="2026-12-15T09:00:30Z"),
        feature(polygon([(3000, 500), (3100, 500), (3100, 600)])),
    )
    s = load_scenario(scenario(tmp_path, fc))
    a, b, c, d = (o.active for o in s.obstacles)
    assert a == (60.0, 180.0)
    assert b is not None and b[0] == 120.0 and b[1] > s.grid.horizon  # open after
    assert c is not None and c[1] == 30.0 and c[0] < 0.0  # open before
    assert d is None and s.obstacles[3].is_static
    world = s.world
    inside = np.array([[1200.0, 700.0, 60.0]])
    assert bool(world.points_free(inside, 59.0)[0]) and not bool(world.points_free(inside, 61.0)[0])


def test_a_plain_prism_keeps_its_active_window(tmp_path: Path) -> None:  # a regression
    path = scenario(tmp_path, collection())
    doc = yaml.safe_load(path.read_text())
    doc["obstacles"] = [{"type": "prism", "polygon": SQUARE, "floor": 0, "ceiling": 100,
                         "active": [10, 20]}]
    assert load_scenario(doc).obstacles[0].active == (10.0, 20.0)


def test_the_file_is_an_input_that_plan_out_never_overwrites(tmp_path: Path) -> None:
    path = scenario(tmp_path, collection(feature(polygon())))
    s = load_scenario(path)
    assert [Path(f).resolve() for f in s.input_files] == [(tmp_path / "z.geojson").resolve()]
    before = (tmp_path / "z.geojson").read_text()
    run = subprocess.run([sys.executable, "-m", "traj4d", "plan", str(path), "--no-refine",
                          "--out", str(tmp_path / "z.geojson")], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 2 and "is an input of the plan" in run.stderr, run.stderr
    assert (tmp_path / "z.geojson").read_text() == before


def test_an_empty_collection_is_no_obstacle(tmp_path: Path) -> None:
    assert load_scenario(scenario(tmp_path, collection())).obstacles == ()


# -- bad input --------------------------------------------------------------------------


def _bad_cases() -> list[tuple[str, Any, str, str]]:
    line = {"type": "LineString", "coordinates": [geodetic(0, 500), geodetic(900, 500)]}
    unclosed = {"type": "Polygon", "coordinates": [ring(SQUARE)[:-1] + [geodetic(1000, 600)]]}
    bowtie = polygon([(1000, 500), (1400, 900), (1400, 500), (1000, 900)])
    holed = {"type": "Polygon", "coordinates": [ring([(0, 400), (900, 400), (900, 900),
                                                      (0, 900)]), ring(SQUARE)]}
    ok = polygon()
    return [
        ("not-json", "{not json", "", "not valid JSON"),
        ("not-collection", feature(ok), "type",
         "must be a GeoJSON FeatureCollection (got 'Feature')"),
        ("features-not-list", {"type": "FeatureCollection", "features": 3}, "features",
         "must be a list of features"),
        ("linestring", collection(feature(ok), feature(line)), "features[1].geometry.type",
         "must be Polygon or MultiPolygon: a zone is an area (got 'LineString')"),
        ("no-geometry", collection(feature(None)), "features[0].geometry",  # type: ignore[arg-type]
         "must be a Polygon or MultiPolygon (got null)"),
        ("unclosed", collection(feature(unclosed)), "features[0].geometry.coordinates[0]",
         "the ring is not closed"),
        ("short-ring", collection(feature({"type": "Polygon", "coordinates": [ring(SQUARE)[:3]]})),
         "features[0].geometry.coordinates[0]", "at least 4 positions (got 3 positions)"),
        ("self-intersecting", collection(feature(ok), feature(bowtie)), "features[1].geometry",
         "must be a valid Polygon: Self-intersection"),
        ("hole-outside", collection(feature(holed)), "features[0].geometry",
         "must be a valid Polygon: Hole lies outside shell at longitude"),
        ("latitude", collection(feature({"type": "Polygon", "coordinates": [
            [[8.5, 95], [8.6, 47], [8.6, 48], [8.5, 95]]]})),
         "features[0].geometry.coordinates[0][0]", "latitude must be within [-90, 90] (got 95)"),
        ("floor-ceiling", collection(feature(ok, floor=100, ceiling=100)),
         "features[0].properties.ceiling", "must be > floor 100 (got 100)"),
        ("floor-text", collection(feature(ok, floor="low")), "features[0].properties.floor",
         "must be a number (got text)"),
        ("active-from", collection(feature(ok, active_from="tomorrow")),
         "features[0].properties.active_from", "must be an RFC 3339 date-time"),
        ("active-offset", collection(feature(ok, active_to="2026-12-15T09:00:00")),
         "features[0].properties.active_to", "must give its UTC offset"),
        ("active-reversed", collection(feature(ok, active_from="2026-12-15T09:05:00Z",
                                               active_to="2026-12-15T09:01:00Z")),
         "features[0].properties.active_to", "must be after active_from '2026-12-15T09:05:00Z'"),
        ("duplicate-name", collection(feature(ok, name="a"), feature(polygon(TRIANGLE), name="a")),
         "features[1]", "name 'a' is already used by features[0]"),
    ]


@pytest.mark.parametrize("case", _bad_cases(), ids=lambda c: c[0])
def test_bad_zone_files_are_one_line_naming_the_file_the_feature_and_the_rule(
        tmp_path: Path, case) -> None:
    _, zones, where, rule = case
    err = refused(scenario(tmp_path, zones))
    assert err.field == "obstacles[0].file", str(err)
    prefix = f"z.geojson: {where}: " if where else "z.geojson: "
    assert err.rule.startswith(prefix), str(err)
    assert rule in err.rule, str(err)


def test_zones_need_an_origin(tmp_path: Path) -> None:
    err = refused(scenario(tmp_path, collection(feature(polygon())), origin=None))
    assert err.field == "origin"
    assert "is required by obstacles[0] (type zones)" in err.rule


def test_a_zone_with_a_time_needs_start_time_and_says_which_property(tmp_path: Path) -> None:
    fc = collection(feature(polygon()), feature(polygon(TRIANGLE), active_to=START))
    assert load_scenario(scenario(tmp_path, collection(feature(polygon())), start_time=None))
    err = refused(scenario(tmp_path, fc, start_time=None))
    assert err.field == "obstacles[0].file"
    assert err.rule.startswith("z.geojson: features[1].properties.active_to: ")
    assert "start_time" in err.rule


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    path = scenario(tmp_path, collection())
    (tmp_path / "z.geojson").unlink()
    err = refused(path)
    assert err.field == "obstacles[0].file" and "file not found" in err.rule


def test_a_start_inside_a_zone_names_the_zone_and_its_entry(tmp_path: Path) -> None:
    err = refused(scenario(tmp_path, collection(feature(polygon([(-100, -100), (100, -100),
                                                                 (100, 100)]), name="home"))))
    assert err.field == "start"
    assert "'z.geojson#home' (obstacles[0])" in err.rule


# -- joined areas: one feature is one area, the antimeridian no edge ----------------------

#: on the antimeridian, where the tester's zone lay
DATELINE = {"lat": 60.0, "lon": 180.0, "alt": 0.0}
#: a zone 0.06 degrees wide (3.3 km) and 0.02 high (2.2 km) centred on 180 degrees,
#: cut there into two polygons as RFC 7946 (section 3.1.9) asks
WEST = [[179.97, 59.99], [180.0, 59.99], [180.0, 60.01], [179.97, 60.01], [179.97, 59.99]]
EAST = [[-180.0, 59.99], [-179.97, 59.99], [-179.97, 60.01], [-180.0, 60.01],
        [-180.0, 59.99]]


def multi(*polygons: list[list[list[float]]]) -> dict[str, Any]:
    return {"type": "MultiPolygon", "coordinates": [list(p) for p in polygons]}


def dateline(tmp_path: Path, geometry: dict[str, Any], **top: Any) -> Path:
    """A flight due north along 180 degrees (x = 0), through the middle of the zone,
    with no margin: the seam between the halves lies on its straight line."""
    return scenario(tmp_path, collection(feature(geometry, name="nfz")), origin=DATELINE,
                    safety={"margin": 0}, start={"x": 0, "y": -3000, "h": 60, "v": 15},
                    goal={"x": 0, "y": 3000, "h": 60},
                    space={"length": 6000, "width": 4000, "height": 150},
                    grid={"nx": 20, "ny": 10, "nh": 3, "nt": 150, "horizon": 900, "depth": 2},
                    **top)


def unwrapped_area(*polygons: list[list[list[float]]]) -> Any:
    """The zone in longitude and latitude with longitudes taken to [0, 360): shapely's
    area of it, one polygon across 180 degrees."""
    import shapely

    return shapely.union_all([shapely.Polygon([(lon % 360.0, lat) for lon, lat in ring[0]],
                                              [[(lo % 360.0, la) for lo, la in r]
                                               for r in ring[1:]]) for ring in polygons])


def seam_free(s: Any, x: float, y: float, h: float = 60.0) -> bool:
    return bool(s.world.points_free(np.array([[x, y, h]]), 0.0)[0])


def test_a_zone_cut_at_the_antimeridian_is_one_prism_with_no_seam(tmp_path: Path) -> None:
    s = load_scenario(dateline(tmp_path, multi([WEST], [EAST])))
    (o,) = s.obstacles  # one prism over both halves, not one per half
    assert o.name == "z.geojson#nfz"
    # the seam (x = 0, 180 degrees) runs through the zone's inside, not along two walls
    assert not seam_free(s, 0.0, 0.0) and not seam_free(s, 0.0, 1000.0)
    assert not seam_free(s, -800.0, 0.0) and not seam_free(s, 800.0, 0.0)
    assert seam_free(s, 0.0, 1200.0)  # north of the zone
    # its outline: the halves' outer corners (and the two seam ends), no wall at x = 0
    xs = np.array(o.polygon)[:, 0]
    assert xs.min() == pytest.approx(-1674.5, abs=0.1) and xs.max() == pytest.approx(1674.5,
                                                                                     abs=0.1)


def test_the_planned_path_never_enters_the_zone_cut_at_the_antimeridian(tmp_path: Path
                                                                       ) -> None:
    import shapely

    from traj4d import plan
    from traj4d.geography import to_geodetic

    s = load_scenario(dateline(tmp_path, multi([WEST], [EAST])))
    result = plan(s, refine=False, time_limit=120)  # the search's path: the one at fault
    assert result.status == "ok", result.message
    traj = result.coarse
    t = np.linspace(traj.t[0], traj.t[-1], 20001)
    x, y, h = (np.interp(t, traj.t, c) for c in (traj.x, traj.y, traj.h))
    lat, lon, _ = to_geodetic(x, y, h, s.origin, s.units)
    inside = shapely.contains_xy(unwrapped_area([WEST], [EAST]), np.mod(lon, 360.0), lat)
    assert not inside.any(), f"{inside.sum()} of {t.size} instants inside the zone"
    assert result.metrics["coarse"]["clearance"] > 1.0


def test_halves_with_different_seam_vertices_or_a_hair_apart_are_joined(tmp_path: Path
                                                                       ) -> None:
    # the east half is taller and has a vertex on the seam that the west half lacks
    east = [[-180.0, 59.98], [-179.97, 59.98], [-179.97, 60.02], [-180.0, 60.02],
            [-180.0, 60.0], [-180.0, 59.98]]
    s = load_scenario(dateline(tmp_path, multi([WEST], [east])))
    (o,) = s.obstacles
    for y in (-1000.0, 0.0, 1000.0, 1500.0):
        assert not seam_free(s, 0.0, y), y
    # the west half's cut written 2e-10 degrees short of 180 (about 0.01 mm): snapped
    west = [[lon - 2e-10 if lon == 180.0 else lon, lat] for lon, lat in WEST]
    s = load_scenario(dateline(tmp_path, multi([west], [EAST])))
    (o,) = s.obstacles
    assert not seam_free(s, 0.0, 0.0) and not seam_free(s, -1e-6, 0.0)


def test_polygons_sharing_an_edge_are_one_prism_and_disjoint_ones_stay_two(tmp_path: Path
                                                                          ) -> None:
    left = [(1000, 500), (1200, 500), (1200, 900), (1000, 900)]
    right = [(1200, 500), (1400, 500), (1400, 900), (1200, 900)]
    # shapely calls such a MultiPolygon invalid (its parts share an edge): it is one area
    shared = multi([ring(left)], [ring(right)])
    s = load_scenario(scenario(tmp_path, collection(feature(shared, name="pair"))))
    (o,) = s.obstacles
    assert o.name == "z.geojson#pair"
    assert not seam_free(s, 1200.0, 700.0)
    apart = multi([ring(SQUARE)], [ring(TRIANGLE)])
    s = load_scenario(scenario(tmp_path, collection(feature(apart, name="pair"))))
    assert [o.name for o in s.obstacles] == ["z.geojson#pair[0]", "z.geojson#pair[1]"]


def test_polygons_touching_at_a_point_stay_two_prisms(tmp_path: Path) -> None:
    low = [(1000, 500), (1200, 500), (1200, 700), (1000, 700)]
    high = [(1200, 700), (1400, 700), (1400, 900), (1200, 900)]
    s = load_scenario(scenario(tmp_path, collection(feature(multi([ring(low)], [ring(high)]),
                                                            name="pair"))))
    a, b = s.obstacles
    assert (a.name, b.name) == ("z.geojson#pair[0]", "z.geojson#pair[1]")
    # the corner both touch is in neither inside (their union has no inside there)
    corner = to_local_xy(geodetic(1200, 700))
    assert seam_free(s, *corner)
    assert not seam_free(s, 1100.0, 600.0) and not seam_free(s, 1300.0, 800.0)


def to_local_xy(lon_lat: list[float]) -> tuple[float, float]:
    """Where a position of the file lands in the local frame (as the reader places it)."""
    from traj4d.geography import Origin, to_local

    x, y, _ = to_local(lon_lat[1], lon_lat[0], ORIGIN["alt"], Origin(**ORIGIN))
    return x, y


def test_a_zone_with_a_hole_is_overlapping_prisms_that_leave_the_hole_free(tmp_path: Path
                                                                          ) -> None:
    outer = [(1000, 500), (2000, 500), (2000, 1500), (1000, 1500)]
    hole = [(1400, 900), (1600, 900), (1600, 1100), (1400, 1100)]
    yard = {"type": "Polygon", "coordinates": [ring(outer), ring(hole[::-1])]}
    s = load_scenario(scenario(tmp_path, collection(feature(yard, name="yard"))))
    assert [o.name for o in s.obstacles] == ["z.geojson#yard/1", "z.geojson#yard/2"]
    assert seam_free(s, 1500.0, 1000.0) and seam_free(s, 1401.0, 1099.0)
    # the ring around it is inside everywhere, on the lines the pieces were cut along too
    # (x = 1450 and 1550: the hole's middle plus and minus a quarter of its width)
    for x, y in ((1200, 1000), (1800, 1000), (1500, 700), (1500, 1300), (1450, 700),
                 (1550, 700), (1450, 1300), (1550, 1300), (1399, 1000), (1601, 1000)):
        assert not seam_free(s, float(x), float(y)), (x, y)


def test_two_halves_closing_into_a_ring_are_joined_around_the_hole(tmp_path: Path) -> None:
    west = [(1000, 500), (1500, 500), (1500, 900), (1200, 900), (1200, 1100), (1500, 1100),
            (1500, 1500), (1000, 1500)]
    east = [(3000 - x, y) for x, y in west]  # its mirror about x = 1500
    s = load_scenario(scenario(tmp_path, collection(feature(multi([ring(west)],
                                                                  [ring(east[::-1])]),
                                                            name="ring"))))
    assert all(o.name.startswith("z.geojson#ring/") for o in s.obstacles)
    assert seam_free(s, 1500.0, 1000.0)  # the courtyard the two C shapes enclose
    for y in (600.0, 700.0, 1300.0, 1400.0):  # the seams at x = 1500
        assert not seam_free(s, 1500.0, y), y


def test_a_zone_alone_is_placed_exactly_as_its_vertices_project(tmp_path: Path) -> None:
    from traj4d.geography import Origin, to_local

    doc = collection(feature(polygon()))
    (o,) = load_scenario(scenario(tmp_path, doc)).obstacles
    lon, lat = np.array(doc["features"][0]["geometry"]["coordinates"][0][:-1]).T
    x, y, _ = to_local(lat, lon, np.full(lat.shape, ORIGIN["alt"]), Origin(**ORIGIN))
    np.testing.assert_array_equal(np.array(o.polygon), np.column_stack([x, y]))


def test_an_area_of_too_many_pieces_is_refused_naming_the_feature(tmp_path: Path) -> None:
    outer = [(1000, 500), (2800, 500), (2800, 1500), (1000, 1500)]
    # 70 holes side by side: one cut opens one hole, so 71 pieces
    holes = [ring([(x, 900), (x, 1000), (x + 10, 1000), (x + 10, 900)])
             for x in range(1010, 2760, 25)]
    sieve = {"type": "Polygon", "coordinates": [ring(outer), *holes]}
    err = refused(scenario(tmp_path, collection(feature(sieve))))
    assert err.rule.startswith("z.geojson: features[0].geometry: has too many holes"), err.rule


def test_a_polygon_written_across_the_antimeridian_is_read_the_short_way(tmp_path: Path
                                                                        ) -> None:
    across = {"type": "Polygon", "coordinates": [[[179.97, 59.99], [-179.97, 59.99],
                                                  [-179.97, 60.01], [179.97, 60.01],
                                                  [179.97, 59.99]]]}
    s = load_scenario(dateline(tmp_path, across))
    (o,) = s.obstacles
    assert not seam_free(s, 0.0, 0.0)
    xs = np.array(o.polygon)[:, 0]
    assert xs.min() == pytest.approx(-1674.5, abs=0.1) and xs.max() == pytest.approx(1674.5,
                                                                                     abs=0.1)
