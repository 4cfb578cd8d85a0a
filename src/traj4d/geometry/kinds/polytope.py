"""What the convex polytope kinds share (cuboid, pyramid): planes ``n . X < b`` in
their principal frame, tested by open-half-space clipping (eq. 22-25)."""

from __future__ import annotations

import numpy as np

from ..distance import (
    polytope_point_distance,
    polytope_point_within,
    polytope_segment_distance,
    polytope_segment_within,
)
from ..kernels import polytope_contains, polytope_segments_hit
from .base import ObstacleKind
from .families import POLYTOPE


def polytope_rows(args: tuple):
    """Rows and offsets of a polytope member from its kernel arguments (one row)."""
    anchor, rot, normals, offsets = args[0][0], args[1][0], args[2], args[3][0]
    normals = normals if normals.ndim == 2 else normals[0]
    g = normals @ rot  # (k, 3): n_i . R (p - c)
    return g, offsets + g @ anchor, None


def polytope_boxes(args: tuple, local: np.ndarray) -> np.ndarray:
    """Boxes of polytopes from their local vertices ``(n, v, 3)``: world = c + R^T v."""
    world = args[0][:, None, :] + np.einsum("nji,nvj->nvi", args[1], local)
    return np.stack([world.min(axis=1), world.max(axis=1)], axis=1)


class PolytopeKind(ObstacleKind):
    """A kind whose kernel arguments are ``(anchor, rot, normals, offsets)`` with unit
    outward normals."""

    family = POLYTOPE

    def group_rows(self, args):
        return polytope_rows(args)

    def hit(self, p0, p1, *args):
        return polytope_segments_hit(p0, p1, *args)

    def contains(self, points, *args):
        return polytope_contains(points, *args)

    def segment_distance(self, p0, p1, *args):
        return polytope_segment_distance(p0, p1, *args)

    def point_distance(self, points, *args):
        return polytope_point_distance(points, *args)

    bounds_within = True

    def segments_within(self, p0, p1, margin, *args):
        return polytope_segment_within(p0, p1, margin, *args)

    def points_within(self, points, margin, *args):
        return polytope_point_within(points, margin, *args)

    def inflate(self, args, delta):
        """Planes pushed out by ``delta`` (unit normals): holds the grown polytope."""
        return (args[0], args[1], args[2], args[3] + np.asarray(delta)[:, None])
