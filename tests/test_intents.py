"""``type: operational_intent`` (docs/scenario-format.md, Operational intents): each
Volume4D of another operator's F3548 intent becomes a prism (polygon) or a vertical
cylinder (circle) in the local frame, between its W84 altitudes, during its times."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d
import pytest

from traj4d.scenario import load_scenario

from .test_zones import FT, ORIGIN, SQUARE, geodetic, refused, scenario


def altitude(value: float, **extra: Any) -> dict[str, Any]:
    return {"value": value, "reference": "W84", "units": "M", **extra}


def time(text: str) -> dict[str, Any]:
    return {"value": text, "format": "RFC3339"}


def volume(outline: dict[str, Any], low: float = 478.0, high: float = 608.0,
           start: str = "2026-12-15T09:01:00Z", end: str = "2026-12-15T09:02:30Z"
           ) -> dict[str, Any]:
    return {"volume": {**outline, "altitude_lower": altitude(low),
                       "altitude_upper": altitude(high)},
            "time_start": time(start), "time_end": time(end)}


def circle(x: float = 2000, y: float = 300, r: float = 150) -> dict[str, Any]:
    lon, lat = geodetic(x, y)
    return {"outline_circle": {"center": {"lat": lat, "lng": lon},
                               "radius": {"value": r, "units": "M"}}}


def polygon(points=SQUARE) -> dict[str, Any]:
    return {"outline_polygon": {"vertices": [dict(zip(("lng", "lat"), geodetic(x, y),
                                                      strict=True)) for x, y in points]}}


def intent_scenario(tmp_path: Path, intent: Any, **kwargs: Any) -> Path:
    """A scenario whose one obstacle entry is an intent read from ``i.json``."""
    text = intent if isinstance(intent, str) else json.dumps(intent)
    (tmp_path / "i.json").write_text(text)
    entry = kwargs.pop("entry", {})
    path = scenario(tmp_path, {"type": "FeatureCollection", "features": []}, **kwargs)
    doc = path.read_text().replace("type: zones", "type: operational_intent")
    path.write_text(doc.replace("file: z.geojson", "file: i.json"))
    if entry:
        import yaml

        d = yaml.safe_load(path.read_text())
        d["obstacles"][0].update(entry)
        path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


@pytest.mark.parametrize("units", ["m", "ft"])
def test_a_circle_is_a_vertical_cylinder_on_its_centre(tmp_path: Path, units: str) -> None:
    s = load_scenario(intent_scenario(tmp_path, {"volumes": [volume(circle())]}, units=units))
    (o,) = s.obstacles
    k = 1.0 if units == "m" else 1 / FT
    assert o.kind == "cylinder" and o.name == "i.json#volumes[0]"
    x, y, h = (c.c for c in o.anchor)
    np.testing.assert_allclose([x / k, y / k], [2000, 300], atol=1e-4)
    rb, rt, height = (d.c for d in o.dims)
    assert rb == rt == pytest.approx(150 * k)
    # W84 heights minus origin.alt (488 m): from -10 m to 120 m, in the scenario's units
    assert h == pytest.approx(-10 * k) and height == pytest.approx(130 * k)
    assert o.active == (60.0, 150.0)
    assert all(a.c == 0.0 for a in o.angles)


@pytest.mark.parametrize("units", ["m", "ft"])
def test_a_polygon_is_a_prism_between_its_altitudes(tmp_path: Path, units: str) -> None:
    intent = {"volumes": [volume(polygon(), low=500.0, high=530.48)]}
    (o,) = load_scenario(intent_scenario(tmp_path, intent, units=units)).obstacles
    k = 1.0 if units == "m" else 1 / FT
    assert o.kind == "prism"
    assert o.dims[0].c == pytest.approx(12 * k) and o.dims[1].c == pytest.approx(42.48 * k)
    if units == "ft":
        assert o.dims[1].c == pytest.approx(139.370078740, abs=1e-6)  # 42.48 m / 0.3048
    lon, lat = np.array([[v["lng"], v["lat"]] for v in polygon()["outline_polygon"]["vertices"]]).T
    e, n, _ = pymap3d.geodetic2enu(lat, lon, np.full(lat.shape, ORIGIN["alt"]), ORIGIN["lat"],
                                   ORIGIN["lon"], ORIGIN["alt"])
    np.testing.assert_allclose(np.array(o.polygon) / k, np.column_stack([e, n]), atol=1e-6)
    assert o.active == (60.0, 150.0)


def test_off_nominal_volumes_are_obstacles_too_and_names_say_where(tmp_path: Path) -> None:
    intent = {"priority": 10, "volumes": [volume(circle()), volume(polygon())],
              "off_nominal_volumes": [volume(circle(3000, -500))]}
    s = load_scenario(intent_scenario(tmp_path, intent, entry={"name": "dhl", "margin": 7}))
    assert [o.name for o in s.obstacles] == ["dhl#volumes[0]", "dhl#volumes[1]",
                                             "dhl#off_nominal_volumes[0]"]
    assert [o.margin for o in s.obstacles] == [7.0, 7.0, 7.0]
    assert [Path(f).name for f in s.input_files] == ["i.json"]


def test_an_intent_blocks_only_during_its_times(tmp_path: Path) -> None:
    s = load_scenario(intent_scenario(tmp_path, {"volumes": [volume(circle())]}))
    p = np.array([[2000.0, 300.0, 60.0]])
    free = [bool(s.world.points_free(p, t)[0]) for t in (59.0, 60.0, 100.0, 150.0, 151.0)]
    assert free == [True, False, False, False, True]


# -- bad input --------------------------------------------------------------------------

def _edit(path: tuple, value: Any = None, *, delete: bool = False):
    def apply(intent: dict) -> dict:
        out = copy.deepcopy(intent)
        cur = out
        for key in path[:-1]:
            cur = cur[key]
        if delete:
            del cur[path[-1]]
        else:
            cur[path[-1]] = value
        return out
    return apply


_V = ("volumes", 0)
_BAD = [
    ("not-json", None, "", "not valid JSON"),
    ("no-volumes", lambda i: {"priority": 1}, "volumes", "is required"),
    ("volumes-not-list", _edit(("volumes",), 3), "volumes", "must be a list of Volume4D"),
    ("no-time-start", _edit((*_V, "time_start"), delete=True), "volumes[0].time_start",
     "is required: a volume needs its time window"),
    ("no-time-end", _edit((*_V, "time_end"), delete=True), "volumes[0].time_end", "is required"),
    ("time-reversed", _edit((*_V, "time_end"), time("2026-12-15T09:00:30Z")),
     "volumes[0].time_end", "must be after time_start '2026-12-15T09:01:00Z'"),
    ("time-no-offset", _edit((*_V, "time_start"), time("2026-12-15T09:01:00")),
     "volumes[0].time_start.value", "must give its UTC offset"),
    ("no-altitude", _edit((*_V, "volume", "altitude_upper"), delete=True),
     "volumes[0].volume.altitude_upper", "is required: a volume needs both altitudes"),
    ("altitude-units", _edit((*_V, "volume", "altitude_lower"), altitude(478.0, units="FT")),
     "volumes[0].volume.altitude_lower.units", "is not a valid AltitudeUnits"),
    ("altitude-reference", _edit((*_V, "volume", "altitude_lower"),
                                 altitude(478.0, reference="SFC")),
     "volumes[0].volume.altitude_lower.reference", "is not a valid AltitudeReference"),
    ("altitude-units-missing", _edit((*_V, "volume", "altitude_lower", "units"), delete=True),
     "volumes[0].volume.altitude_lower.units", "is required (M)"),
    ("altitudes-reversed", _edit((*_V, "volume", "altitude_upper"), altitude(400.0)),
     "volumes[0].volume.altitude_upper", "must be above altitude_lower 478 (got 400)"),
    ("no-outline", _edit((*_V, "volume", "outline_circle"), delete=True), "volumes[0].volume",
     "must have exactly one of outline_polygon and outline_circle"),
    ("both-outlines", _edit((*_V, "volume", "outline_polygon"), polygon()["outline_polygon"]),
     "volumes[0].volume", "(got both)"),
    ("radius-units", _edit((*_V, "volume", "outline_circle", "radius"),
                           {"value": 1, "units": "FT"}),
     "volumes[0].volume.outline_circle.radius.units", "is not a valid RadiusUnits"),
    ("radius-zero", _edit((*_V, "volume", "outline_circle", "radius"), {"value": 0, "units": "M"}),
     "volumes[0].volume.outline_circle.radius.value", "must be > 0 (got 0)"),
    ("no-centre", _edit((*_V, "volume", "outline_circle", "center"), delete=True),
     "volumes[0].volume.outline_circle.center", "is required"),
    ("value-text", _edit((*_V, "volume", "altitude_lower", "value"), "high"),
     "volumes[0].volume.altitude_lower.value", "could not convert string to float"),
]


@pytest.mark.parametrize("case", _BAD, ids=lambda c: c[0])
def test_bad_intents_are_one_line_naming_the_file_the_volume_and_the_rule(
        tmp_path: Path, case) -> None:
    _, edit, where, rule = case
    intent = "{oops" if edit is None else edit({"volumes": [volume(circle())]})
    err = refused(intent_scenario(tmp_path, intent))
    assert err.field == "obstacles[0].file", str(err)
    prefix = f"i.json: {where}: " if where else "i.json: "
    assert err.rule.startswith(prefix), str(err)
    assert rule in err.rule, str(err)


def test_a_self_crossing_outline_is_refused(tmp_path: Path) -> None:
    bowtie = polygon([(1000, 500), (1400, 900), (1400, 500), (1000, 900)])
    err = refused(intent_scenario(tmp_path, {"volumes": [volume(bowtie)]}))
    assert err.rule.startswith("i.json: volumes[0].volume.outline_polygon.vertices: ")
    assert "must be a simple polygon" in err.rule


@pytest.mark.parametrize("missing", ["origin", "start_time"])
def test_an_intent_needs_an_origin_and_a_start_time(tmp_path: Path, missing: str) -> None:
    err = refused(intent_scenario(tmp_path, {"volumes": [volume(circle())]}, **{missing: None}))
    assert err.field == missing
    assert "is required by obstacles[0] (type operational_intent)" in err.rule


# -- joined volumes: one area per band and window ----------------------------------------

LEFT = [(1000, 500), (1200, 500), (1200, 900), (1000, 900)]
RIGHT = [(1200, 500), (1400, 500), (1400, 900), (1200, 900)]


def _free(s: Any, x: float, y: float, t: float = 100.0) -> bool:
    return bool(s.world.points_free(np.array([[x, y, 60.0]]), t)[0])


def test_volumes_side_by_side_with_one_band_and_window_are_one_prism(tmp_path: Path) -> None:
    intent = {"volumes": [volume(polygon(LEFT)), volume(circle(3000, -500)),
                          volume(polygon(RIGHT))]}
    s = load_scenario(intent_scenario(tmp_path, intent))
    assert [o.name for o in s.obstacles] == ["i.json#volumes[0]+volumes[2]",
                                             "i.json#volumes[1]"]
    prism = s.obstacles[0]
    assert prism.kind == "prism" and prism.active == (60.0, 150.0)
    assert prism.dims[0].c == pytest.approx(-10.0) and prism.dims[1].c == pytest.approx(120.0)
    # the edge the two volumes share is inside the intent, not a wall between two
    assert not _free(s, 1200.0, 700.0) and not _free(s, 1200.0, 501.0)
    assert _free(s, 1200.0, 700.0, t=151.0)


def test_volumes_of_different_bands_or_windows_or_apart_stay_separate(tmp_path: Path) -> None:
    later = volume(polygon(RIGHT), start="2026-12-15T09:01:30Z")
    higher = volume(polygon(RIGHT), high=700.0)
    apart = volume(polygon([(2000, 500), (2400, 500), (2400, 900)]))
    for other in (later, higher, apart):
        s = load_scenario(intent_scenario(tmp_path, {"volumes": [volume(polygon(LEFT)),
                                                                 other]}))
        assert [o.name for o in s.obstacles] == ["i.json#volumes[0]", "i.json#volumes[1]"]


def test_nominal_and_off_nominal_volumes_alike_are_joined(tmp_path: Path) -> None:
    intent = {"volumes": [volume(polygon(LEFT))], "off_nominal_volumes": [volume(polygon(RIGHT))]}
    (o,) = load_scenario(intent_scenario(tmp_path, intent)).obstacles
    assert o.name == "i.json#volumes[0]+off_nominal_volumes[0]"


def test_volumes_cut_at_the_antimeridian_are_one_prism(tmp_path: Path) -> None:
    def outline(corners: list[tuple[float, float]]) -> dict[str, Any]:
        return {"outline_polygon": {"vertices": [{"lng": lon, "lat": lat}
                                                 for lon, lat in corners]}}

    west = outline([(179.97, 59.99), (180.0, 59.99), (180.0, 60.01), (179.97, 60.01)])
    east = outline([(-180.0, 59.99), (-179.97, 59.99), (-179.97, 60.01), (-180.0, 60.01)])
    intent = {"volumes": [volume(west, low=0.0, high=200.0), volume(east, low=0.0, high=200.0)]}
    s = load_scenario(intent_scenario(tmp_path, intent,
                                      origin={"lat": 60.0, "lon": 180.0, "alt": 0.0},
                                      start={"x": 0, "y": -3000, "h": 60, "v": 15},
                                      goal={"x": 0, "y": 3000, "h": 60},
                                      space={"length": 6000, "width": 4000, "height": 150}))
    (o,) = s.obstacles
    assert o.name == "i.json#volumes[0]+volumes[1]"
    assert not _free(s, 0.0, 0.0) and not _free(s, 0.0, -1000.0)
    assert not _free(s, -1000.0, 0.0) and not _free(s, 1000.0, 0.0)
