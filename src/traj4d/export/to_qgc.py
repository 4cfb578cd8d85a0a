"""``qgc``: a QGroundControl ``.plan`` file (JSON, fileType Plan) with the mission of
:mod:`.mission`: ``SimpleItem`` waypoints (command 16, altitude relative to home)
and speed changes (178); ``plannedHomePosition`` is the origin (latitude, longitude,
metres above the WGS-84 ellipsoid).

``geoFence`` holds every fixed obstacle (:mod:`.obstacles`) as an exclusion
(``inclusion: false``): an upright cylinder as a circle (centre, radius in
metres), every other one as its footprint polygon ``[[lat, lon], ...]``. A QGC
fence has no heights and no times: it excludes its area at every altitude and
for all time, so an obstacle the flight passes over, under, or after it is gone
(a time-windowed zone) is fenced all the same. ``rallyPoints`` holds the start
(``[lat, lon, altitude above home]``), the place known to be clear.
"""

from __future__ import annotations

import json
from typing import Any

from ..geography import to_geodetic
from .mission import NAV_WAYPOINT, leg_speeds, mission_items
from .obstacles import outlines
from .source import Source

NEEDS: tuple[str, ...] = ("origin",)
SIMPLIFIES = True  # takes ``simplify`` (mission.waypoints)

ALTITUDE_MODE_RELATIVE = 1  # QGroundControl: altitude relative to home
FIRMWARE_GENERIC = 0
VEHICLE_FIXED_WING, VEHICLE_QUADROTOR = 1, 2
#: QGroundControl's versions of the plan's parts (GeoFenceController, RallyPointController)
GEOFENCE_VERSION, FENCE_SHAPE_VERSION, RALLY_VERSION = 2, 1, 2


def _item(index: int, item: Any) -> dict[str, Any]:
    out: dict[str, Any] = {
        "autoContinue": True,
        "command": item.command,
        "doJumpId": index,
        "frame": item.frame,
        "params": list(item.params),
        "type": "SimpleItem",
    }
    if item.command == NAV_WAYPOINT:
        out["params"][3] = None  # yaw: the vehicle's own choice (QGroundControl writes null)
        out.update(AMSLAltAboveTerrain=None, Altitude=item.params[6],
                   AltitudeMode=ALTITUDE_MODE_RELATIVE)
    return out


def geofence(src: Source) -> dict[str, Any]:
    """The ``geoFence`` of the module's text: one exclusion per fixed obstacle."""
    circles, polygons = [], []
    for outline in outlines(src.scenario, src.origin):
        if outline.center is not None and outline.radius is not None:
            circles.append({"circle": {"center": list(outline.center),
                                       "radius": outline.radius},
                            "inclusion": False, "version": FENCE_SHAPE_VERSION})
        else:
            polygons.append({"inclusion": False,
                             "polygon": [[float(a), float(b)] for a, b in outline.ring],
                             "version": FENCE_SHAPE_VERSION})
    return {"circles": circles, "polygons": polygons, "version": GEOFENCE_VERSION}


def rally_points(src: Source) -> dict[str, Any]:
    """The start as the one rally point: latitude, longitude, altitude above home."""
    start, o = src.trajectory, src.origin
    lat, lon, alt = to_geodetic(float(start.x[0]), float(start.y[0]), float(start.h[0]), o,
                                src.scenario.units)
    return {"points": [[lat, lon, alt - o.alt]], "version": RALLY_VERSION}


def render(src: Source) -> str:
    items = mission_items(src)
    speeds = [s for s in leg_speeds(src) if s > 0]
    cruise = float(speeds[0]) if speeds else 0.0
    v_min = src.scenario.vehicle.v_min
    hovers = not v_min.is_constant or v_min.constant == 0  # it may stop: a rotorcraft
    o = src.origin
    plan = {
        "fileType": "Plan",
        "geoFence": geofence(src),
        "groundStation": "traj4d",
        "mission": {
            "cruiseSpeed": cruise,
            "firmwareType": FIRMWARE_GENERIC,
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": cruise,
            "items": [_item(i + 1, item) for i, item in enumerate(items)],
            "plannedHomePosition": [o.lat, o.lon, o.alt],
            "vehicleType": VEHICLE_QUADROTOR if hovers else VEHICLE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": rally_points(src),
        "version": 1,
    }
    return json.dumps(plan, indent=2, allow_nan=False) + "\n"
