"""Obstacle footprints (export/obstacles.py) against the geometry's own point test: every
point inside the solid lies over its footprint, and the footprint is not much larger
than what the inside points cover (a cuboid, an ellipsoid and a tilted cylinder,
turned and tilted)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import MultiPoint, Polygon
from shapely.prepared import prep

from traj4d.export.obstacles import outlines
from traj4d.geography import to_local
from traj4d.scenario import load_scenario

from .conftest import variant

SOLIDS = [
    {"type": "cuboid", "name": "block", "center": [300, 100, 60], "size": [120, 40, 80],
     "psi": 30, "theta": 20},
    {"type": "ellipsoid", "name": "balloon", "center": [700, -100, 90],
     "semi_axes": [90, 30, 50], "psi": 60, "theta": 35, "phi": 10},
    {"type": "cylinder", "name": "chimney", "base": [1000, 150, 20], "radius_bottom": 40,
     "radius_top": 25, "height": 120, "theta": 30, "phi": 15},
]


@pytest.mark.parametrize("solid", SOLIDS, ids=[s["name"] for s in SOLIDS])
def test_a_footprint_holds_the_solid_and_little_more(solid) -> None:
    scenario = load_scenario(variant(obstacles=[solid], safety={"margin": 0}))
    (outline,) = outlines(scenario, scenario.origin)
    o = scenario.origin
    east, north, _ = to_local(outline.ring[:, 0], outline.ring[:, 1],
                              np.full(len(outline.ring), o.alt), o)
    footprint = Polygon(np.column_stack([east, north]))
    assert footprint.is_valid and footprint.exterior.is_ccw
    centre = np.array(solid.get("center", solid.get("base")), float)
    rng = np.random.default_rng(7)
    points = centre + rng.uniform(-160, 160, (200_000, 3))
    inside = points[~scenario.world.points_free(points)]
    assert len(inside) > 1000
    held = prep(footprint.buffer(1e-6))
    assert all(held.covers(p) for p in MultiPoint(inside[:, :2]).geoms)
    assert outline.floor <= inside[:, 2].min() and inside[:, 2].max() <= outline.ceiling
    # tight: points packed into the footprint's own box fill nearly all of it
    x0, y0, x1, y1 = footprint.bounds
    box = np.array([[x0, y0, outline.floor], [x1, y1, outline.ceiling]])
    dense = box[0] + rng.uniform(0, 1, (400_000, 3)) * (box[1] - box[0])
    packed = dense[~scenario.world.points_free(dense)]
    assert footprint.area < 1.05 * MultiPoint(packed[:, :2]).convex_hull.area
    assert outline.ceiling - outline.floor < 1.05 * np.ptp(packed[:, 2])
