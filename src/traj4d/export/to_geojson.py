"""``geojson``: one Feature whose geometry is a LineString of the dense samples.

Positions are ``[lon, lat, alt]`` with alt in metres above the WGS-84 ellipsoid,
as RFC 7946 defines them. The properties carry what a LineString cannot: ``t``
(seconds from the start, one per position), ``v`` (speed, scenario units per
second), and with a start_time ``coordTimes`` (RFC 3339 UTC, one per position:
the name GPS-track converters use for per-position times).
"""

from __future__ import annotations

import json

from ..geography import format_instant, instant_at
from .source import Source

NEEDS: tuple[str, ...] = ("origin",)


def render(src: Source) -> str:
    s = src.samples
    assert s.lat is not None and s.lon is not None and s.alt is not None
    coordinates = [[float(a), float(b), float(c)] for a, b, c in zip(s.lon, s.lat, s.alt,
                                                                        strict=True)]
    properties: dict[str, object] = {
        "name": src.name,
        "trajectory": src.kind,
        "units": src.scenario.units,
        "t": [float(t) for t in s.t],
        "v": [float(v) for v in s.v],
    }
    if src.scenario.start_time is not None:
        start = src.scenario.start_time
        properties["start_time"] = format_instant(start)
        properties["coordTimes"] = [format_instant(instant_at(float(t), start)) for t in s.t]
    feature = {
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coordinates},
        "properties": properties,
    }
    return json.dumps(feature, allow_nan=False) + "\n"
