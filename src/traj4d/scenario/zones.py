"""``type: zones``: every Polygon and MultiPolygon feature of a GeoJSON file as prisms.

The file must be a GeoJSON FeatureCollection (RFC 7946): positions are
``[longitude, latitude]`` (a third number, an altitude, is ignored), rings are
closed (the last position repeats the first). Each polygon of a feature is read
with shapely (``shapely.geometry.shape``) and must be valid (``is_valid``; the
reason from ``explain_validity`` otherwise); holes are allowed.

A feature is one area: its polygons are joined (:mod:`.areas`) before they
become prisms, so polygons that share an edge or overlap, and the two halves of
a zone cut at the antimeridian as RFC 7946 asks, make prisms over their union
with no seam between them; polygons that do not touch, or touch only at a
point, stay separate prisms. An area with holes becomes overlapping prisms.

Vertices go to the scenario's local frame with :func:`traj4d.geography.to_local`
at the origin's height, their longitudes first taken to the origin's side of the
antimeridian (:func:`.areas.unwrapped`) (``x``, ``y``: metres east and north, in the scenario's
units). Feature properties, all optional:

* ``floor``, ``ceiling``: metres above ``origin.alt``. Without ``floor`` the zone
  stands on the ground and reaches below it (its floor at minus the space's
  height), so a flight at h = 0 cannot slip under it; without ``ceiling`` it is
  unbounded upward, which the prism holds as :func:`open_ceiling`.
* ``active_from``, ``active_to``: RFC 3339 instants (they need ``start_time``);
  the zone exists only between them. One alone leaves the other side open
  (:func:`window`).
* ``name`` (or the feature's ``id``): names the prisms, ``<prefix>#<name>`` when
  the feature is one area, else ``<prefix>#<name>[k]`` for the area of polygon
  ``k`` (``[j+k]`` for one joined from polygons ``j`` and ``k``); the pieces of an
  area with holes add ``/1``, ``/2``, ...; without either, ``<prefix>#features[i]``.
"""

from __future__ import annotations

import re
from dataclasses import replace
from typing import Any

from ..geometry.kinds import kind_of
from ..geometry.kinds.prism import prism_spec
from ..geometry.motion import ObstacleSpec
from ..units import from_metres
from .areas import AreaError, joined_areas
from .geofile import Entry, Place, lat_lon, mapping, number, read_json, scenario_time
from .quoting import _show, _type_name

_AREAS = ("Polygon", "MultiPolygon")


def open_ceiling(floor: float, place: Place, margin: float) -> float:
    """The ceiling of a zone unbounded upward: the space's height above the higher of its
    floor and the top of the space, plus its margin, so nothing the vehicle may reach
    comes near it (a finite number: the prism's planes stay finite)."""
    return max(floor, place.top) + place.top + margin


def window(t_from: float | None, t_to: float | None, place: Place
           ) -> tuple[float, float] | None:
    """``active`` of a zone from its times (s). A side left open lies a whole horizon
    beyond the flight: before t = 0, or after the horizon (no flight is longer)."""
    if t_from is None:
        if t_to is None:
            return None
        return (min(0.0, t_to) - place.horizon, t_to)
    return (t_from, t_to if t_to is not None else max(place.horizon, t_from) + place.horizon)


def _label(entry: Entry, index: int, feature: dict[str, Any], props: dict[str, Any]) -> str:
    for value in (props.get("name"), feature.get("id")):
        if isinstance(value, str) and value.strip():
            return value.strip()
        if isinstance(value, int) and not isinstance(value, bool):
            return str(value)
    return f"features[{index}]"


def _rings(entry: Entry, where: str, coordinates: Any) -> list[list[tuple[float, float]]]:
    """A GeoJSON polygon's rings as (lon, lat) lists, each closed as RFC 7946 asks."""
    if not isinstance(coordinates, list) or not coordinates:
        entry.refuse(where, "must be a list of linear rings")
    rings = []
    for r, ring in enumerate(coordinates):
        at = f"{where}[{r}]"
        if not isinstance(ring, list) or len(ring) < 4:
            got = f"{len(ring)} positions" if isinstance(ring, list) else _type_name(ring)
            entry.refuse(at, f"a linear ring must have at least 4 positions (got {got})")
        points = []
        for k, position in enumerate(ring):
            if not isinstance(position, list) or len(position) not in (2, 3):
                entry.refuse(f"{at}[{k}]", "a position must be [longitude, latitude]"
                                           " (or with an altitude)")
            lat, lon = lat_lon(entry, f"{at}[{k}]", position[1], position[0])
            points.append((lon, lat))
        if points[0] != points[-1]:
            entry.refuse(at, f"the ring is not closed: its last position {list(points[-1])}"
                             f" must repeat its first {list(points[0])} (RFC 7946)")
        rings.append(points)
    return rings


def _polygons(entry: Entry, where: str, geometry: dict[str, Any]
              ) -> list[list[list[tuple[float, float]]]]:
    """The polygons of a (Multi)Polygon, each its rings (lon, lat; the outer first, then
    its holes; closing positions dropped), each polygon valid for shapely."""
    from shapely import validation
    from shapely.geometry import shape

    kind = geometry.get("type")
    if kind not in _AREAS:
        entry.refuse(f"{where}.type", f"must be Polygon or MultiPolygon: a zone is an area"
                                      f" (got {_show(kind)})")
    raw = geometry.get("coordinates")
    parts = [raw] if kind == "Polygon" else raw
    if not isinstance(parts, list) or not parts:
        entry.refuse(f"{where}.coordinates", "must be a list of polygons")
    polygons = []
    for p, coordinates in enumerate(parts):
        at = where if kind == "Polygon" else f"{where}.coordinates[{p}]"
        rings = _rings(entry, f"{where}.coordinates" + ("" if kind == "Polygon" else f"[{p}]"),
                       coordinates)
        try:
            shaped = shape({"type": "Polygon", "coordinates": rings})
        except Exception as exc:  # shapely raises several kinds for malformed coordinates
            entry.refuse(f"{where}.coordinates", f"not a GeoJSON {kind}: {exc}")
        if not shaped.is_valid:
            entry.refuse(at, f"must be a valid Polygon:"
                             f" {_why(validation.explain_validity(shaped))}")
        polygons.append([ring[:-1] for ring in rings])
    return polygons


def _why(reason: str) -> str:
    """shapely's ``Self-intersection[8.56 47.4]`` as ``Self-intersection at longitude 8.56,
    latitude 47.4``."""
    m = re.fullmatch(r"(.*)\[(\S+) (\S+)\]", reason.strip())
    return reason if m is None else f"{m[1]} at longitude {m[2]}, latitude {m[3]}"


def _heights(entry: Entry, where: str, props: dict[str, Any], place: Place
             ) -> tuple[float, float]:
    """Floor and ceiling in the scenario's units (see the module's text)."""
    floor = props.get("floor")
    ceiling = props.get("ceiling")
    lo = (-place.top if floor is None
          else from_metres(number(entry, f"{where}.floor", floor), place.units))
    if ceiling is None:
        return lo, open_ceiling(lo, place, entry.margin)
    hi = from_metres(number(entry, f"{where}.ceiling", ceiling), place.units)
    if not hi > lo:
        shown = _show(floor if floor is not None else 0)
        entry.refuse(f"{where}.ceiling", f"must be > floor {shown} (got {_show(ceiling)})")
    return lo, hi


def _times(entry: Entry, where: str, props: dict[str, Any], place: Place
           ) -> tuple[float, float] | None:
    t = {}
    for key in ("active_from", "active_to"):
        value = props.get(key)
        t[key] = None if value is None else scenario_time(entry, f"{where}.{key}", value, place)
    a, b = t["active_from"], t["active_to"]
    if a is not None and b is not None and not a < b:
        entry.refuse(f"{where}.active_to", f"must be after active_from"
                                           f" {_show(props['active_from'])}"
                                           f" (got {_show(props['active_to'])})")
    return window(a, b, place)


def zone_specs(entry: Entry, place: Place) -> list[ObstacleSpec]:
    """One prism spec per polygon of the entry's GeoJSON file, in file order."""
    doc = mapping(entry, "", read_json(entry), "a GeoJSON FeatureCollection")
    if doc.get("type") != "FeatureCollection":
        entry.refuse("type", f"must be a GeoJSON FeatureCollection (got {_show(doc.get('type'))})")
    features = doc.get("features")
    if not isinstance(features, list):
        entry.refuse("features", f"must be a list of features (got {_type_name(features)})")
    prism = kind_of("prism")
    specs: list[ObstacleSpec] = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(features):
        where = f"features[{i}]"
        feature = mapping(entry, where, raw, "a GeoJSON Feature")
        if feature.get("type") != "Feature":
            entry.refuse(f"{where}.type", f"must be Feature (got {_show(feature.get('type'))})")
        props = feature.get("properties") or {}
        mapping(entry, f"{where}.properties", props, "a mapping or null")
        geometry = mapping(entry, f"{where}.geometry", feature.get("geometry"),
                           "a Polygon or MultiPolygon")
        label = _label(entry, i, feature, props)
        if label in seen:
            entry.refuse(where, f"name {label!r} is already used by features[{seen[label]}]")
        seen[label] = i
        polygons = _polygons(entry, f"{where}.geometry", geometry)
        floor, ceiling = _heights(entry, f"{where}.properties", props, place)
        active = _times(entry, f"{where}.properties", props, place)
        try:
            areas = joined_areas(polygons, place.origin, place.units)
        except AreaError as exc:
            entry.refuse(f"{where}.geometry" if len(polygons) == 1
                         else f"{where}.geometry.coordinates[{exc.part}]", str(exc))
        for area in areas:
            joined = "+".join(map(str, area.sources))
            if len(polygons) == 1:
                at, what = where, ""
            elif len(area.sources) == 1:
                at, what = f"{where}.geometry.coordinates[{joined}]", ""
            else:
                at, what = f"{where}.geometry", f"polygons {joined} joined, "
            base = label if len(areas) == 1 else f"{label}[{joined}]"
            for k, piece in enumerate(area.pieces, 1):
                try:
                    prism.check(piece)
                except ValueError as exc:
                    entry.refuse(at, f"{what}in the local frame: {exc}")
                name = entry.name(base if len(area.pieces) == 1 else f"{base}/{k}")
                spec = prism_spec(name, piece, floor, ceiling, entry.margin)
                specs.append(replace(spec, active=active))
    return specs
