"""``geojson``: one Feature whose geometry is a LineString of the dense samples.

Positions are ``[lon, lat, alt]`` with alt in metres above the WGS-84 ellipsoid,
as RFC 7946 defines them. The properties carry what a LineString cannot: ``t``
(seconds from the start, one per position), ``v`` (speed, scenario units per
second), and with a start_time ``coordTimes`` (RFC 3339 UTC, one per position:
the name GPS-track converters use for per-position times).

With ``with_obstacles`` the document is a FeatureCollection: the flight's Feature
first, then one Polygon Feature per fixed obstacle (:mod:`.obstacles`; a circle
as a polygon outside it) whose properties are :func:`.obstacles.properties`
(``name``, ``obstacle`` its kind, ``floor``, ``ceiling``, its window).

A flight that crosses the antimeridian is cut there, as RFC 7946 (section 3.1.9)
asks: the geometry is a MultiLineString, one line per side, every longitude
within [-180, 180]. Where a segment between two samples crosses, a position is
put exactly on the meridian (longitude 180 at the end of one line, -180 at the
start of the next, or the other way round), its latitude, altitude, time and
speed interpolated linearly along the segment (as a reader joins samples: a
straight line in longitude and latitude, linear in time). ``t``, ``v`` and
``coordTimes`` are then lists of lists, one per line. A flight that does not
cross stays one LineString of its samples.
"""

from __future__ import annotations

import json
import math

import numpy as np

from ..geography import format_instant, instant_at
from .obstacles import outlines, properties
from .source import Source

NEEDS: tuple[str, ...] = ("origin",)
SIMPLIFIES = True  # takes ``simplify`` (Source.points)
DRAWS_OBSTACLES = True  # takes ``with_obstacles``

Row = list[float]  # lon, lat, alt, t, v


def _cell(u: float) -> int:
    """Which copy of [-180, 180] the unwrapped longitude ``u`` lies in (k: from
    360 k - 180 to 360 k + 180; a meridian belongs to the copy east of it)."""
    return math.floor((u + 180.0) / 360.0)


def _crossings(a: float, b: float) -> list[float]:
    """The antimeridians (180 + 360 j) strictly between unwrapped longitudes ``a`` and
    ``b``, in the order a flight from ``a`` to ``b`` meets them."""
    lo, hi = min(a, b), max(a, b)
    first, last = math.floor((lo - 180.0) / 360.0) + 1, math.ceil((hi - 180.0) / 360.0) - 1
    out = [180.0 + 360.0 * j for j in range(first, last + 1)]
    out = [m for m in out if lo < m < hi]
    return out if b > a else out[::-1]


def cut_at_antimeridian(rows: list[Row]) -> list[list[Row]]:
    """The track ``rows`` (``[lon, lat, alt, t, v]``, longitudes within [-180, 180])
    as lines that each stay on one side of the antimeridian, meeting on it (see the
    module's text). One line when the track never crosses: the rows as they are, a
    longitude on the meridian written as 180 or -180 on the side of the track."""
    if len(rows) < 2:
        return [rows]
    u = np.unwrap(np.array([r[0] for r in rows]), period=360.0).tolist()
    # the track with a point put on each meridian a segment crosses: every segment
    # of it lies within one copy of [-180, 180]; points[k] = (unwrapped lon, row)
    points: list[tuple[float, Row]] = [(u[0], rows[0])]
    for i in range(len(rows) - 1):
        a, b = u[i], u[i + 1]
        for m in _crossings(a, b):
            f = (m - a) / (b - a)
            p, q = rows[i], rows[i + 1]
            points.append((m, [m, *(p[c] + f * (q[c] - p[c]) for c in range(1, 5))]))
        points.append((b, rows[i + 1]))
    along = [a == b and (a - 180.0) % 360.0 == 0.0  # a stretch on the meridian itself
             for (a, _), (b, _) in zip(points, points[1:], strict=False)]
    first = next((k for k, on in enumerate(along) if not on), None)
    side = _cell(u[0]) if first is None else _cell(0.5 * (points[first][0]
                                                         + points[first + 1][0]))
    cells = []
    for k, on in enumerate(along):  # a stretch on the meridian: the side before it
        if not on:
            side = _cell(0.5 * (points[k][0] + points[k + 1][0]))
        cells.append(side)
    lines: list[list[Row]] = []
    for k, cell in enumerate(cells):
        if not k or cell != cells[k - 1]:
            lines.append([_on_side(points[k], cell)])
        lines[-1].append(_on_side(points[k + 1], cell))
    return lines


def _on_side(point: tuple[float, Row], cell: int) -> Row:
    """The row as the copy ``cell`` of [-180, 180] writes it: a point on the meridian
    with longitude 180 or -180 on that side, any other as it was."""
    u, row = point
    lon = u - 360.0 * cell
    return [lon, *row[1:]] if abs(lon) == 180.0 else row


def render(src: Source) -> str:
    s = src.points
    assert s.lat is not None and s.lon is not None and s.alt is not None
    rows = [[float(a), float(b), float(c), float(t), float(v)]
            for a, b, c, t, v in zip(s.lon, s.lat, s.alt, s.t, s.v, strict=True)]
    lines = cut_at_antimeridian(rows)
    start = src.scenario.start_time

    def columns(line: list[Row]) -> dict[str, list]:
        out: dict[str, list] = {"coordinates": [r[:3] for r in line],
                                "t": [r[3] for r in line], "v": [r[4] for r in line]}
        if start is not None:
            out["coordTimes"] = [format_instant(instant_at(r[3], start)) for r in line]
        return out

    parts = [columns(line) for line in lines]

    def field(key: str) -> list:
        return parts[0][key] if len(parts) == 1 else [p[key] for p in parts]

    props: dict[str, object] = {
        "name": src.name,
        "trajectory": src.kind,
        "units": src.scenario.units,
        "t": field("t"),
        "v": field("v"),
    }
    if start is not None:
        props["start_time"] = format_instant(start)
        props["coordTimes"] = field("coordTimes")
    geometry = {"type": "LineString" if len(parts) == 1 else "MultiLineString",
                "coordinates": field("coordinates")}
    feature = {"type": "Feature", "geometry": geometry, "properties": props}
    if not src.with_obstacles:
        return json.dumps(feature, allow_nan=False) + "\n"
    doc = {"type": "FeatureCollection", "features": [feature, *obstacle_features(src)]}
    return json.dumps(doc, allow_nan=False) + "\n"


def obstacle_features(src: Source) -> list[dict[str, object]]:
    """One Polygon Feature per fixed obstacle (``[lon, lat]`` rings, closed)."""
    out: list[dict[str, object]] = []
    for outline in outlines(src.scenario, src.origin):
        ring = [[float(lon), float(lat)] for lat, lon in outline.ring]
        out.append({"type": "Feature",
                    "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]},
                    "properties": properties(outline, src.scenario.start_time)})
    return out
