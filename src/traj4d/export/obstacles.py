"""The scenario's obstacles as outlines on the map: what a geofence or a viewer draws.

Each fixed obstacle (one pose and size for all time: a time window is kept, a
motion is not) becomes its footprint, the region of the ground plane under it,
in latitude and longitude:

* a prism (zones, prisms): its polygon, exactly (convex or not);
* an upright cylinder (or cone): a circle, its centre and the larger of its radii;
* every other kind: the convex hull of its footprint (its exact footprint when it
  is convex, a cover of it when not). Flat-faced kinds (cuboid, pyramid, mesh)
  give the hull of their vertices; curved ones (ellipsoid, tilted cylinder) the
  ellipses their solids project to, drawn as polygons outside them.

``floor`` and ``ceiling`` are the lowest and highest ``h`` of the solid, metres
above ``origin.alt`` (the frame's up at the origin: a zone file's own meaning).
Positions go to latitude and longitude as the zones came from them: the point
at ``origin.alt`` above the ellipsoid at ``x, y`` (:func:`.to_f3548.footprint_geodetic`).
Moving obstacles are left out: a footprint on a map holds one place.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import numpy as np

from ..geography import Origin, format_instant, instant_at
from ..geometry.frames import rotation
from ..geometry.kinds import kind_of
from ..geometry.motion import ObstacleSpec
from ..scenario import Scenario
from ..units import to_metres
from .to_f3548 import footprint_geodetic

__all__ = ["CIRCLE_SIDES", "Outline", "circle_ring", "outlines", "properties"]

#: sides of the polygon drawn for a circle or an ellipse (outside it)
CIRCLE_SIDES = 64


@dataclass(frozen=True)
class Outline:
    """One obstacle's footprint: ``ring`` (k, 2) latitude, longitude (degrees),
    counter-clockwise, not closed; for a circle also ``center`` (lat, lon) and
    ``radius`` (metres; ``ring`` then a polygon outside it). ``floor`` and
    ``ceiling`` in metres above ``origin.alt``; ``active`` the window (s) or None."""

    name: str
    kind: str
    ring: np.ndarray
    floor: float
    ceiling: float
    active: tuple[float, float] | None
    center: tuple[float, float] | None = None
    radius: float | None = None


def _value(f, t: float = 0.0) -> float:
    return float(np.broadcast_to(np.asarray(f.value(np.array([t])), float), (1,))[0])


def circle_ring(center: np.ndarray, shape: np.ndarray, sides: int = CIRCLE_SIDES
                ) -> np.ndarray:
    """(sides, 2) vertices of a polygon holding the ellipse ``center + shape @ u``
    (``|u| <= 1``, ``shape`` 2x2): the ellipse's inscribed polygon grown by
    ``1 / cos(pi / sides)``, whose edges then touch the ellipse from outside."""
    w = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    unit = np.column_stack([np.cos(w), np.sin(w)]) / math.cos(math.pi / sides)
    return np.asarray(center + unit @ np.asarray(shape).T)


def _hull(points: np.ndarray) -> np.ndarray:
    from shapely.geometry import MultiPoint

    hull = MultiPoint(points).convex_hull
    if hull.geom_type != "Polygon":  # a flat solid seen edge-on: a line or a point
        hull = hull.buffer(1e-6)
    ring = np.asarray(hull.exterior.coords)[:-1]
    return ring if hull.exterior.is_ccw else ring[::-1]


def _projected_ellipse(center: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """The footprint polygon of ``center + axes @ u`` (``|u| <= 1``, ``axes`` 3 x m)."""
    flat = np.asarray(axes)[:2]
    # the projected ellipse {flat @ u}: its shape matrix S = flat flat^T = L L^T
    shape = np.linalg.cholesky(flat @ flat.T + 1e-18 * np.eye(2))
    return circle_ring(center[:2], shape)


def _counter_clockwise(ring: np.ndarray) -> np.ndarray:
    x, y = ring[:, 0], ring[:, 1]
    area2 = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return ring if area2 >= 0 else ring[::-1]


def _solid(spec: ObstacleSpec, units: str) -> tuple[np.ndarray, float, float,
                                                    tuple[np.ndarray, float] | None]:
    """(ring in metres (k, 2) counter-clockwise, floor, ceiling, circle) of a fixed
    obstacle; circle: (centre, radius) for an upright cylinder, else None."""
    kind = kind_of(spec.kind)
    anchor = to_metres(np.array([_value(f) for f in spec.anchor]), units)
    angles = [_value(f) if name in kind.angles else 0.0
              for name, f in zip(("phi", "theta", "psi"), spec.angles, strict=True)]
    rot = np.asarray(rotation(*angles), float)  # world offset -> principal frame
    dims = [_value(f) for f in spec.dims]
    if spec.kind == "prism" and spec.polygon is not None:
        ring = to_metres(np.asarray(spec.polygon, float), units)
        floor, ceiling = (float(to_metres(d, units)) for d in dims[:2])
        return _counter_clockwise(ring), floor, ceiling, None
    if spec.kind == "cylinder":
        r_bottom, r_top, height = (float(to_metres(d, units)) for d in dims[:3])
        axis, across = rot.T[:, 2] * height, rot.T[:, :2]
        ends = [(anchor, r_bottom), (anchor + axis, r_top)]
        floor = min(c[2] - r * math.hypot(*across[2]) for c, r in ends)
        ceiling = max(c[2] + r * math.hypot(*across[2]) for c, r in ends)
        if abs(angles[0]) < 1e-12 and abs(angles[1]) < 1e-12:  # upright: a circle
            radius = max(r_bottom, r_top)
            return (circle_ring(anchor[:2], radius * np.eye(2)), floor, ceiling,
                    (anchor[:2], radius))
        rings = [_projected_ellipse(c, across * r) for c, r in ends if r > 0]
        points = np.concatenate(rings + [anchor[None, :2], (anchor + axis)[None, :2]])
        return _hull(points), floor, ceiling, None
    if spec.kind == "ellipsoid":
        axes = rot.T * to_metres(np.asarray(dims[:3], float), units)
        reach = float(np.linalg.norm(axes[2]))
        return _projected_ellipse(anchor, axes), anchor[2] - reach, anchor[2] + reach, None
    local = np.concatenate(kind.local_polygons(dims, spec.shape_data), axis=0)
    world = to_metres(np.asarray(local, float) @ rot, units) + anchor
    return _hull(world[:, :2]), float(world[:, 2].min()), float(world[:, 2].max()), None


def outlines(scenario: Scenario, origin: Origin) -> Iterator[Outline]:
    """The footprints of the scenario's fixed obstacles in latitude and longitude (see
    the module's text), in its order: as the scenario gives them, their windows not
    widened by a tracking allowance (that is the planner's keep-out, not the world)."""
    given = (scenario.flown_obstacles if scenario.flown_obstacles is not None
             else scenario.obstacles)
    units = scenario.units
    for spec in given:
        if not spec.is_fixed:
            continue
        ring, floor, ceiling, circle = _solid(spec, units)
        lat, lon = footprint_geodetic(ring[:, 0], ring[:, 1], origin)
        center = radius = None
        if circle is not None:
            c_lat, c_lon = footprint_geodetic(circle[0][:1], circle[0][1:], origin)
            center, radius = (float(c_lat[0]), float(c_lon[0])), float(circle[1])
        yield Outline(spec.name, spec.kind, np.column_stack([lat, lon]), float(floor),
                      float(ceiling), spec.active, center, radius)


def properties(outline: Outline, start_time: datetime | None) -> dict[str, Any]:
    """What a viewer shows of an outline: ``name``, ``obstacle`` (its kind), ``floor``
    and ``ceiling`` (metres above ``origin.alt``), ``radius`` (metres) for a circle,
    and its window: ``active_from``/``active_to`` (RFC 3339) with a start_time, else
    ``active`` ``[t_on, t_off]`` (seconds)."""
    out: dict[str, Any] = {"name": outline.name, "obstacle": outline.kind,
                           "floor": outline.floor, "ceiling": outline.ceiling}
    if outline.radius is not None:
        out["radius"] = outline.radius
    if outline.active is not None:
        if start_time is None:
            out["active"] = list(outline.active)
        else:
            out["active_from"], out["active_to"] = (
                format_instant(instant_at(t, start_time)) for t in outline.active)
    return out
