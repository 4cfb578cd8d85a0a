"""``kml``: a Placemark holding a gx:Track, one ``<when>`` and ``<gx:coord>`` per dense
sample (or per point kept by ``simplify``), written with fastkml.

Altitudes are written with ``altitudeMode absolute``, which KML (and Google
Earth) reads as metres above mean sea level: each sample's height above the
WGS-84 ellipsoid minus the geoid height N at its latitude and longitude
(EGM96, Google Earth's sea level, where PROJ's grid is installed, else EGM2008:
:mod:`.geoid`; about 47.3 m in Zurich). The document's description names the
model and gives N at the start. Headings (``gx:angles``) are the direction of travel,
clockwise from north.

With ``with_obstacles`` a Folder ``obstacles`` follows the track: one Placemark
per fixed obstacle (:mod:`.obstacles`), its footprint a Polygon on the ground (a
circle as a polygon outside it), ``floor``, ``ceiling`` (metres above the
origin's height above the ellipsoid), its kind and radius as ExtendedData, and
a time-windowed one's window as a TimeSpan (Google Earth's time slider shows it
only then).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geography import format_instant, instant_at
from .geoid import default_geoid
from .obstacles import outlines, properties
from .source import Source

NEEDS: tuple[str, ...] = ("origin", "start_time")
SIMPLIFIES = True  # takes ``simplify`` (Source.points)
DRAWS_OBSTACLES = True  # takes ``with_obstacles``

_NOTE = ("altitudes are metres above mean sea level: heights above the WGS-84 ellipsoid"
         " minus the {model} geoid height ({geoid:.2f} m at the start; {source});"
         " times are UTC,"
         " t = 0 at {start}")


def _headings(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Direction of travel at each sample (degrees clockwise from north), that of the
    segment it starts (the last sample: the one it ends)."""
    if x.size < 2:
        return np.zeros(x.size)
    dx, dy = np.diff(x), np.diff(y)
    heading = np.degrees(np.arctan2(dx, dy)) % 360.0
    return np.concatenate([heading, heading[-1:]])


def render(src: Source) -> str:
    from fastkml import containers, features, kml
    from fastkml.enums import AltitudeMode
    from fastkml.gx import Track
    from fastkml.times import KmlDateTime

    s = src.points
    assert s.lat is not None and s.lon is not None and s.alt is not None
    start = src.start_time
    whens = [KmlDateTime(instant_at(float(t), start)) for t in s.t]
    geoid = default_geoid()
    above_sea = s.alt - geoid.heights(s.lat, s.lon)
    coords = [(float(a), float(b), float(c)) for a, b, c in zip(s.lon, s.lat, above_sea,
                                                                   strict=True)]
    angles = [(float(a), 0.0, 0.0) for a in _headings(s.x, s.y)]
    track = Track(altitude_mode=AltitudeMode.absolute, whens=whens, coords=coords,
                  angles=angles)
    placemark = features.Placemark(name=f"{src.name} ({src.kind})", kml_geometry=track)
    parts: list[Any] = [placemark]
    if src.with_obstacles:
        parts.append(containers.Folder(name="obstacles", features=obstacle_placemarks(src)))
    document = containers.Document(
        name=src.name,
        description=_NOTE.format(model=geoid.name, source=geoid.source,
                                 geoid=float(s.alt[0] - above_sea[0]),
                                 start=format_instant(start)),
        features=parts,
    )
    text = kml.KML(features=[document]).to_string(prettyprint=True)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + text.rstrip("\n") + "\n"


def obstacle_placemarks(src: Source) -> list[Any]:
    """One Placemark per fixed obstacle: its footprint, what it is, when it is there."""
    from fastkml import data, features, geometry, times
    from pygeoif.geometry import Polygon

    out = []
    for outline in outlines(src.scenario, src.origin):
        ring = [(float(lon), float(lat)) for lat, lon in outline.ring]
        shown = properties(outline, src.start_time)
        window = None
        if outline.active is not None:
            begin, end = (times.KmlDateTime(instant_at(t, src.start_time))
                          for t in outline.active)
            window = times.TimeSpan(begin=begin, end=end)
        extended = data.ExtendedData(elements=[
            data.Data(name=key, value=str(value)) for key, value in shown.items()
            if key not in ("name", "active_from", "active_to")])
        out.append(features.Placemark(
            name=outline.name, times=window, extended_data=extended,
            kml_geometry=geometry.Polygon(geometry=Polygon(ring + ring[:1]))))
    return out
