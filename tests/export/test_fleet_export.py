"""``traj4d export fleet.json --scenario FLEET.yaml``: one F3548 operational intent per
planned vehicle (a directory, read back with uas-standards' own types), each exactly
the vehicle's own export; GeoJSON as one FeatureCollection; what it refuses (one
line, nothing written)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.test_fleet import STREET, street_fleet
from traj4d.cli import main
from traj4d.export import export_text
from traj4d.export.to_f3548 import footprint_plane
from traj4d.fleet import load_fleet, plan_fleet, write_fleet
from traj4d.geography import parse_instant, to_geodetic
from traj4d.io import result_to_json
from traj4d.result import Result, Status
from traj4d.units import to_metres

from .test_f3548 import _Volume

ORIGIN = {"lat": 47.397742, "lon": 8.545594, "alt": 488.0}
START_TIME = "2026-12-15T09:00:00Z"


def _files(tmp: Path) -> tuple[Path, Path]:
    """The street fleet, its world with an origin and a start time, as files."""
    world = {**copy.deepcopy(STREET), "origin": ORIGIN, "start_time": START_TIME,
             "safety": {"margin": 5}}
    doc = street_fleet(tmp)  # writes STREET as street.yaml: replaced by the world below
    (tmp / "street.yaml").write_text(yaml.safe_dump(world), encoding="utf-8")
    fleet_file = tmp / "fleet.yaml"
    fleet_file.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return fleet_file, tmp / "fleet.json"


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fleet-export")
    fleet_file, result_file = _files(tmp)
    fleet = load_fleet(fleet_file)
    result = plan_fleet(fleet, refine=True)
    assert result.status == "ok", {n: r.message for n, r in result.results.items()}
    write_fleet(result, result_file)
    return fleet, result, fleet_file, result_file


@pytest.fixture()
def copied(planned, tmp_path):
    """The fleet's files copied into a fresh folder (the tests may spoil them)."""
    fleet, result, fleet_file, result_file = planned
    for f in ("street.yaml", "fleet.yaml", "fleet.json"):
        (tmp_path / f).write_bytes((fleet_file.parent / f).read_bytes())
    return fleet, result, tmp_path / "fleet.yaml", tmp_path / "fleet.json"


def _export(fleet_file: Path, result_file: Path, fmt: str, out: Path) -> int:
    return main(["export", str(result_file), "--scenario", str(fleet_file), "--format", fmt,
                 "--out", str(out)])


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err.strip()


def _intent(text: str):
    from implicitdict import ImplicitDict
    from uas_standards.astm.f3548.v21.api import OperationalIntentDetails

    return ImplicitDict.parse(json.loads(text), OperationalIntentDetails)


def _instants_outside(scenario, flight, volumes, margin_m: float, step: float = 0.05):
    """The instants of the flight (every ``step`` s from its take-off, which need not be
    t = 0, and every sample) at which the vehicle with a ball of ``margin_m`` around it
    is in no volume whose time window holds that instant."""
    from shapely import contains_xy, distance
    from shapely.geometry import Point

    times = np.union1d(np.arange(flight.t[0], flight.t[-1], step), flight.t)
    p = flight.position_at(times)
    lat, lon, alt = to_geodetic(p[:, 0], p[:, 1], p[:, 2], scenario.origin, scenario.units)
    east, north = footprint_plane(lat, lon, scenario.origin)
    inside = np.zeros(times.size, bool)
    for v in volumes:
        now = np.flatnonzero((times >= v.t0) & (times <= v.t1))
        ok = contains_xy(v.polygon, east[now], north[now])
        ok &= (alt[now] - margin_m >= v.low) & (alt[now] + margin_m <= v.high)
        clear = np.array([distance(v.polygon.exterior, Point(east[k], north[k]))
                          for k in now[ok]])
        inside[now[ok][clear >= margin_m]] = True
    return times[~inside]


def test_f3548_writes_one_intent_per_vehicle_each_its_own_export(copied, capsys) -> None:
    fleet, result, fleet_file, result_file = copied
    out = fleet_file.parent / "intents"
    assert _export(fleet_file, result_file, "f3548", out) == 0
    assert "f3548 of 2 vehicles written to" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["east.json", "west.json"]
    for vehicle in fleet.vehicles:
        text = (out / f"{vehicle.name}.json").read_text(encoding="utf-8")
        own = result.results[vehicle.name]
        # exactly what the vehicle's own export gives, from its own scenario
        assert text == export_text(own, vehicle.scenario, "f3548")
        details = _intent(text)
        volumes = [_Volume(v, vehicle.scenario) for v in details.volumes]
        assert volumes
        flight = own.best
        # on the world's clock: "west" takes off at t = 2, and the windows follow it
        assert min(v.t0 for v in volumes) <= flight.t[0] + 1e-6
        assert max(v.t1 for v in volumes) >= flight.t[-1] - 1e-6
        assert min(v.t0 for v in volumes) >= flight.t[0] - 1e-3
        margin = to_metres(vehicle.scenario.margin, vehicle.scenario.units)
        outside = _instants_outside(vehicle.scenario, flight, volumes, margin)
        assert outside.size == 0, outside[:5]
    # the two intents are the two vehicles' own, not one written twice
    east, west = ((out / f"{n}.json").read_text() for n in ("east", "west"))
    assert east != west
    first_east = parse_instant(_intent(east).volumes[0].time_start.value)
    first_west = parse_instant(_intent(west).volumes[0].time_start.value)
    assert (first_west - first_east).total_seconds() == pytest.approx(
        result.results["west"].best.t[0] - result.results["east"].best.t[0], abs=1e-5)


def test_a_second_export_to_the_same_directory_replaces_its_own_files(copied) -> None:
    _, _, fleet_file, result_file = copied
    out = fleet_file.parent / "intents"
    assert _export(fleet_file, result_file, "f3548", out) == 0
    before = {p.name: p.read_text() for p in out.iterdir()}
    assert _export(fleet_file, result_file, "f3548", out) == 0
    assert {p.name: p.read_text() for p in out.iterdir()} == before


def test_geojson_is_one_feature_collection_with_a_feature_per_vehicle(copied) -> None:
    from shapely.geometry import shape

    fleet, result, fleet_file, result_file = copied
    out = fleet_file.parent / "fleet.geojson"
    assert _export(fleet_file, result_file, "geojson", out) == 0
    doc = json.loads(out.read_text(encoding="utf-8"))
    assert doc["type"] == "FeatureCollection" and doc["name"] == "two-ways"
    assert [f["properties"]["name"] for f in doc["features"]] == ["east", "west"]
    for feature, vehicle in zip(doc["features"], fleet.vehicles, strict=True):
        own = export_text(result.results[vehicle.name], vehicle.scenario, "geojson")
        assert feature == json.loads(own)
        line = shape(feature["geometry"])
        assert line.geom_type == "LineString" and line.has_z
        assert len(line.coords) == len(feature["properties"]["t"])
    # the features differ: each is its own vehicle's flight
    a, b = (np.asarray(shape(f["geometry"]).coords) for f in doc["features"])
    assert not np.allclose(a[0], b[0])


def test_geojson_with_obstacles_draws_the_shared_world_once(copied) -> None:
    from traj4d.export.fleet import collection

    fleet, result, fleet_file, result_file = copied
    out = fleet_file.parent / "world.geojson"
    assert main(["export", str(result_file), "--scenario", str(fleet_file), "--format",
                 "geojson", "--with-obstacles", "--out", str(out)]) == 0
    doc = json.loads(out.read_text(encoding="utf-8"))
    # as every vehicle's own export with its obstacles, joined, gives it
    each = {v.name: export_text(result.results[v.name], v.scenario, "geojson",
                                with_obstacles=True) for v in fleet.vehicles}
    assert doc == json.loads(collection(each, fleet.name))
    polygons = [f for f in doc["features"] if f["geometry"]["type"] == "Polygon"]
    assert polygons and len(polygons) == len(json.loads(each["east"])["features"]) - 1


def test_per_vehicle_formats_write_a_file_each(copied) -> None:
    fleet, result, fleet_file, result_file = copied
    out = fleet_file.parent / "missions"
    assert _export(fleet_file, result_file, "wpl", out) == 0
    for vehicle in fleet.vehicles:
        assert (out / f"{vehicle.name}.waypoints").read_text() == export_text(
            result.results[vehicle.name], vehicle.scenario, "wpl")


def test_every_format_names_its_per_vehicle_files() -> None:
    from traj4d.export import FORMATS
    from traj4d.export.fleet import SUFFIXES

    assert set(SUFFIXES) == set(FORMATS)


def test_a_bluesky_export_of_a_fleet_is_flown_by_the_aircraft_named(copied) -> None:
    fleet, result, fleet_file, result_file = copied
    out = fleet_file.parent / "scn"
    assert main(["export", str(result_file), "--scenario", str(fleet_file), "--format",
                 "bluesky", "--aircraft", "EC35", "--out", str(out)]) == 0
    for vehicle in fleet.vehicles:
        text = (out / f"{vehicle.name}.scn").read_text()
        assert text == export_text(result.results[vehicle.name], vehicle.scenario, "bluesky",
                                   aircraft="EC35")
        assert " TRAJ4D EC35 " in text


def test_a_vehicle_not_planned_is_not_exported_and_said(copied, capsys) -> None:
    _, _, fleet_file, result_file = copied
    doc = json.loads(result_file.read_text())
    west = next(v for v in doc["vehicles"] if v["name"] == "west")
    west["result"] = result_to_json(Result("west", Status.NO_PATH, "edited"))
    doc["pairs"] = []
    edited = fleet_file.parent / "partial.json"
    edited.write_text(json.dumps(doc))
    out = fleet_file.parent / "intents"
    assert _export(fleet_file, edited, "f3548", out) == 0
    said = capsys.readouterr().out
    assert "f3548 of 1 vehicles" in said and "not exported: west (no_path)" in said
    assert [p.name for p in out.iterdir()] == ["east.json"]


def test_a_fleet_that_loses_separation_is_not_exported(copied, capsys) -> None:
    _, _, fleet_file, result_file = copied
    # each flight still good for its own scenario, but the fleet (and the result) now
    # ask for a separation the two flights do not keep
    wide = {"lateral": 3000.0, "vertical": 500.0}
    fleet_doc = yaml.safe_load(fleet_file.read_text())
    fleet_doc["separation"] = wide
    fleet_file.write_text(yaml.safe_dump(fleet_doc))
    doc = json.loads(result_file.read_text())
    doc["separation"] = wide
    edited = fleet_file.parent / "met.json"
    edited.write_text(json.dumps(doc))
    out = fleet_file.parent / "intents"
    assert _export(fleet_file, edited, "f3548", out) == 1
    line = _one_line_error(capsys)
    assert "fails verification" in line and "lose separation" in line, line
    assert not out.exists()


def test_an_input_is_never_overwritten(copied, capsys) -> None:
    fleet, _, fleet_file, result_file = copied
    folder = fleet_file.parent
    before = fleet_file.read_bytes()
    # geojson onto the fleet file itself
    assert _export(fleet_file, result_file, "geojson", fleet_file) == 2
    assert "is an input" in _one_line_error(capsys)
    assert fleet_file.read_bytes() == before
    # a directory where a vehicle's file would be the world it was planned in
    world = yaml.safe_load((folder / "street.yaml").read_text())
    (folder / "w").mkdir()
    (folder / "w" / "east.json").write_text(json.dumps(world))
    doc = yaml.safe_load(fleet_file.read_text())
    doc["world"] = "w/east.json"
    fleet_file.write_text(yaml.safe_dump(doc))
    assert _export(fleet_file, result_file, "f3548", folder / "w") == 2
    assert "is an input" in _one_line_error(capsys)
    assert json.loads((folder / "w" / "east.json").read_text()) == world
    assert not (folder / "w" / "west.json").exists()  # nothing written at all


def test_what_a_directory_export_refuses_writes_nothing(copied, capsys) -> None:
    _, _, fleet_file, result_file = copied
    folder = fleet_file.parent
    # a file where the directory should be
    (folder / "taken").write_text("x")
    assert _export(fleet_file, result_file, "f3548", folder / "taken") == 2
    assert "must be a directory" in _one_line_error(capsys)
    assert (folder / "taken").read_text() == "x"
    # a directory holding an intent of a vehicle this fleet does not have
    (folder / "old").mkdir()
    (folder / "old" / "d07.json").write_text("{}")
    assert _export(fleet_file, result_file, "f3548", folder / "old") == 2
    assert "d07.json" in _one_line_error(capsys)
    assert sorted(p.name for p in (folder / "old").iterdir()) == ["d07.json"]
    # geojson onto a directory
    assert _export(fleet_file, result_file, "geojson", folder / "old") == 2
    assert "is a directory" in _one_line_error(capsys)


def test_a_vehicle_name_that_cannot_be_a_file_is_refused(copied, capsys) -> None:
    _, _, fleet_file, result_file = copied
    fleet_doc = yaml.safe_load(fleet_file.read_text())
    fleet_doc["vehicles"][0]["name"] = "a/b"
    fleet_file.write_text(yaml.safe_dump(fleet_doc))
    doc = json.loads(result_file.read_text())
    doc["vehicles"][0]["name"] = "a/b"
    doc["order"] = ["a/b" if n == "east" else n for n in doc["order"]]
    doc["pairs"] = [{**p, "a": "a/b" if p["a"] == "east" else p["a"],
                     "b": "a/b" if p["b"] == "east" else p["b"]} for p in doc["pairs"]]
    result_file.write_text(json.dumps(doc))
    out = fleet_file.parent / "intents"
    assert _export(fleet_file, result_file, "f3548", out) == 2
    assert "'a/b'" in _one_line_error(capsys)
    assert not out.exists()
