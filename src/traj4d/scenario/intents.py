"""``type: operational_intent``: another operator's ASTM F3548-21 intent as timed obstacles.

The file holds a JSON object with ``volumes`` and optionally
``off_nominal_volumes``, each a list of Volume4D, read with uas-standards' own
types (``ImplicitDict.parse`` into ``uas_standards.astm.f3548.v21.api.Volume4D``).
Other keys (``priority``, ...) are ignored. Each Volume4D becomes one obstacle,
active from ``time_start`` to ``time_end`` (seconds after the scenario's
``start_time``), from ``altitude_lower - origin.alt`` to ``altitude_upper -
origin.alt`` (converted to the scenario's units):

* an ``outline_polygon`` a prism over its vertices, placed in the local frame
  with :func:`traj4d.geography.to_local` at the origin's height;
* an ``outline_circle`` a vertical cylinder (``radius_bottom = radius_top``) on
  its centre, so placed.

Off-nominal volumes are obstacles too: they are where the other vehicle may be.
This reader is stricter than uas-standards, which fills in defaults: both
times, both altitudes, and their ``reference`` (``W84``) and ``units`` (``M``,
as the radius's) must be written, and the times must be RFC 3339 with an offset.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from ..geography import to_local
from ..geometry.kinds import kind_of
from ..geometry.kinds.prism import prism_spec
from ..geometry.motion import Constant, ObstacleSpec
from ..units import from_metres
from .areas import AreaError, joined_areas, unwrapped
from .geofile import Entry, Place, lat_lon, mapping, number, read_json, scenario_time
from .quoting import _show, _type_name

_LISTS = ("volumes", "off_nominal_volumes")


def _parsed(entry: Entry, where: str, raw: Any) -> Any:
    """The Volume4D ``raw`` as uas-standards reads it; its own complaint otherwise."""
    from implicitdict import ImplicitDict
    from uas_standards.astm.f3548.v21.api import Volume4D

    mapping(entry, where, raw, "a Volume4D")
    try:
        return ImplicitDict.parse(raw, Volume4D)
    except Exception as exc:  # ValueError, and the date parser's own errors
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if text.startswith("At "):  # "At volume.altitude_lower: Required field ..."
            inner, _, rule = text[3:].partition(": ")
            entry.refuse(f"{where}.{inner}", rule)
        entry.refuse(where, text)


def _written(entry: Entry, where: str, raw: dict[str, Any], keys: tuple[str, ...],
             expected: dict[str, str]) -> None:
    """Keys that uas-standards would default must be written, with the one allowed value."""
    for key in keys:
        if key not in raw or raw[key] is None:
            entry.refuse(f"{where}.{key}", "is required" + (f" ({expected[key]})"
                                                             if key in expected else ""))
    for key, value in expected.items():
        if raw.get(key) != value:
            entry.refuse(f"{where}.{key}", f"must be {value} (got {_show(raw.get(key))})")


def _band(entry: Entry, where: str, raw: dict[str, Any], place: Place) -> tuple[float, float]:
    """altitude_lower, altitude_upper (W84 metres) -> h band in the scenario's units."""
    h = []
    for key in ("altitude_lower", "altitude_upper"):
        alt = raw.get(key)
        if alt is None:
            entry.refuse(f"{where}.{key}", "is required: a volume needs both altitudes")
        alt = mapping(entry, f"{where}.{key}", alt, "an Altitude")
        _written(entry, f"{where}.{key}", alt, ("value", "reference", "units"),
                 {"reference": "W84", "units": "M"})
        value = number(entry, f"{where}.{key}.value", alt["value"])
        h.append(from_metres(value - place.origin.alt, place.units))
    if not h[1] > h[0]:
        entry.refuse(f"{where}.altitude_upper", f"must be above altitude_lower"
                                                f" {_show(raw['altitude_lower']['value'])}"
                                                f" (got {_show(raw['altitude_upper']['value'])})")
    return h[0], h[1]


def _window(entry: Entry, where: str, raw: dict[str, Any], place: Place) -> tuple[float, float]:
    t = []
    for key in ("time_start", "time_end"):
        time = raw.get(key)
        if time is None:
            entry.refuse(f"{where}.{key}", "is required: a volume needs its time window")
        time = mapping(entry, f"{where}.{key}", time, "a Time")
        _written(entry, f"{where}.{key}", time, ("value",), {})
        if time.get("format", "RFC3339") != "RFC3339":
            entry.refuse(f"{where}.{key}.format", f"must be RFC3339 (got {_show(time['format'])})")
        t.append(scenario_time(entry, f"{where}.{key}.value", time["value"], place))
    if not t[1] > t[0]:
        entry.refuse(f"{where}.time_end", f"must be after time_start"
                                          f" {_show(raw['time_start']['value'])}"
                                          f" (got {_show(raw['time_end']['value'])})")
    return t[0], t[1]


def _local(place: Place, lat: list[float], lon: list[float]) -> tuple[list[float], list[float]]:
    x, y, _ = to_local(lat, lon, [place.origin.alt] * len(lat), place.origin, place.units)
    return list(map(float, x)), list(map(float, y))


def _polygon(entry: Entry, where: str, outline: dict[str, Any], place: Place
             ) -> list[tuple[float, float]]:
    """The outline's vertices as (lon, lat), checked to be simple in the local frame."""
    vertices = outline.get("vertices")
    if not isinstance(vertices, list) or len(vertices) < 3:
        got = f"{len(vertices)} vertices" if isinstance(vertices, list) else _type_name(vertices)
        entry.refuse(f"{where}.vertices", f"must hold at least 3 vertices (got {got})")
    lat, lon = zip(*(lat_lon(entry, f"{where}.vertices[{k}]", v.get("lat"), v.get("lng"))
                     for k, v in enumerate(vertices)), strict=True)
    x, y = _local(place, list(lat), [unwrapped(b, place.origin.lon) for b in lon])
    try:
        kind_of("prism").check(tuple(zip(x, y, strict=True)))
    except ValueError as exc:
        entry.refuse(f"{where}.vertices", f"in the local frame: {exc}")
    return list(zip(lon, lat, strict=True))


def _circle(entry: Entry, where: str, outline: dict[str, Any], place: Place
            ) -> tuple[float, float, float]:
    """Centre x, y and radius in the scenario's units."""
    for key in ("center", "radius"):
        if outline.get(key) is None:
            entry.refuse(f"{where}.{key}", "is required")
    centre = outline["center"]
    lat, lon = lat_lon(entry, f"{where}.center", centre.get("lat"), centre.get("lng"))
    radius = outline["radius"]
    _written(entry, f"{where}.radius", radius, ("value", "units"), {"units": "M"})
    r = number(entry, f"{where}.radius.value", radius["value"])
    if not r > 0:
        entry.refuse(f"{where}.radius.value", f"must be > 0 (got {_show(r)})")
    x, y = _local(place, [lat], [lon])
    return x[0], y[0], from_metres(r, place.units)


@dataclass(frozen=True, slots=True)
class _Outline:
    """A polygon volume before it is joined: where it is, its vertices (lon, lat),
    its band and its window."""

    where: str
    vertices: list[tuple[float, float]]
    band: tuple[float, float]
    active: tuple[float, float]


def _volume(entry: Entry, where: str, raw: Any, place: Place) -> ObstacleSpec | _Outline:
    """A circle volume's cylinder, or a polygon volume's outline (joined later)."""
    _parsed(entry, where, raw)  # the standard's types: shape, value types, enumerations
    v3 = mapping(entry, f"{where}.volume", raw.get("volume"), "a Volume3D")
    active = _window(entry, where, raw, place)
    low, high = _band(entry, f"{where}.volume", v3, place)
    polygon, circle = v3.get("outline_polygon"), v3.get("outline_circle")
    if (polygon is None) == (circle is None):
        entry.refuse(f"{where}.volume", "must have exactly one of outline_polygon and"
                                        " outline_circle" + (" (got both)" if polygon else ""))
    if polygon is not None:
        vertices = _polygon(entry, f"{where}.volume.outline_polygon", polygon, place)
        return _Outline(where, vertices, (low, high), active)
    x, y, r = _circle(entry, f"{where}.volume.outline_circle",
                      mapping(entry, f"{where}.volume.outline_circle", circle, "a Circle"), place)
    zero = Constant(0.0)
    return ObstacleSpec(kind="cylinder", name=entry.name(where),
                        anchor=(Constant(x), Constant(y), Constant(low)),
                        dims=(Constant(r), Constant(r), Constant(high - low)),
                        angles=(zero, zero, zero), margin=entry.margin, active=active)


def _joined(entry: Entry, outlines: list[tuple[int, _Outline]], place: Place
            ) -> list[tuple[int, ObstacleSpec]]:
    """The prisms of polygon volumes that share band and window (:mod:`.areas`), each
    with the position of its first volume; named by the volumes joined into it."""
    low, high = outlines[0][1].band
    active = outlines[0][1].active
    try:
        areas = joined_areas([[o.vertices] for _, o in outlines], place.origin, place.units)
    except AreaError as exc:
        entry.refuse(f"{outlines[exc.part][1].where}.volume.outline_polygon", str(exc))
    out = []
    for area in areas:
        first, outline = outlines[area.sources[0]]
        label = "+".join(outlines[k][1].where for k in area.sources)
        for n, piece in enumerate(area.pieces, 1):
            try:
                kind_of("prism").check(piece)
            except ValueError as exc:
                entry.refuse(f"{outline.where}.volume.outline_polygon",
                             f"joined as {label}, in the local frame: {exc}")
            name = entry.name(label if len(area.pieces) == 1 else f"{label}/{n}")
            out.append((first, replace(prism_spec(name, piece, low, high, entry.margin),
                                       active=active)))
    return out


def intent_specs(entry: Entry, place: Place) -> list[ObstacleSpec]:
    """The obstacles of the entry's file (``volumes``, then off-nominal), in that order:
    one cylinder per circle volume, one prism per joined area of polygon volumes."""
    doc = mapping(entry, "", read_json(entry), "an operational intent (a JSON object)")
    if "volumes" not in doc:
        entry.refuse("volumes", "is required: a list of Volume4D")
    volumes: list[ObstacleSpec | _Outline] = []
    for key in _LISTS:
        items = doc.get(key)
        if items is None and key != "volumes":
            continue
        if not isinstance(items, list):
            entry.refuse(key, f"must be a list of Volume4D (got {_type_name(items)})")
        volumes += [_volume(entry, f"{key}[{i}]", raw, place) for i, raw in enumerate(items)]
    placed: list[tuple[int, ObstacleSpec]] = []
    alike: dict[tuple[tuple[float, float], tuple[float, float]], list[tuple[int, _Outline]]] = {}
    for i, volume in enumerate(volumes):
        if isinstance(volume, _Outline):
            alike.setdefault((volume.band, volume.active), []).append((i, volume))
        else:
            placed.append((i, volume))
    for outlines in alike.values():
        placed += _joined(entry, outlines, place)
    placed.sort(key=lambda item: item[0])  # stable: a volume's pieces keep their order
    return [spec for _, spec in placed]
