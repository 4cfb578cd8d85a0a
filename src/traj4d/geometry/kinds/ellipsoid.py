"""The ellipsoid (eq. 6, 16-17): centre, semi-axes ``(a, b, c)``, three angles."""

from __future__ import annotations

import math

import numpy as np

from .. import primitives as P
from ..distance import (
    ellipsoid_point_distance,
    ellipsoid_point_within,
    ellipsoid_segment_distance,
    ellipsoid_segment_within,
)
from ..kernels import (
    ellipsoid_contains,
    ellipsoid_inflate,
    ellipsoid_segments_hit,
    ellipsoid_support,
)
from .base import ObstacleKind, Param, rot_rows
from .families import QUADRIC

_SUPPORT_EPS = 1e-9  # keeps the support's norm differentiable (reference lengths)


class EllipsoidKind(ObstacleKind):
    name = "ellipsoid"
    anchor = "center"
    anchor_means = "the centre"
    sizes = (Param("semi_axes", 3),)
    family = QUADRIC

    def primitive(self, anchor, dims, angles, mesh=None):
        return P.Ellipsoid(tuple(anchor), tuple(dims), *angles)

    def boxes(self, p, args):
        center, rot, axes = args
        half = np.sqrt(((rot * axes[:, :, None]) ** 2).sum(1))  # |row j of R^T diag(a)|
        return np.stack([center - half, center + half], axis=1)

    def group_rows(self, args):
        rot = args[1][0] / args[2][0][:, None]  # world -> unit ball
        return rot, rot @ args[0][0], None

    def args(self, p, rot=None):
        return (p.anchor, rot_rows(p, rot), p.dims)

    def hit(self, p0, p1, *args):
        return ellipsoid_segments_hit(p0, p1, *args)

    def contains(self, points, *args):
        return ellipsoid_contains(points, *args)

    def segment_distance(self, p0, p1, *args):
        return ellipsoid_segment_distance(p0, p1, *args)

    def point_distance(self, points, *args):
        return ellipsoid_point_distance(points, *args)

    bounds_within = True

    def segments_within(self, p0, p1, margin, *args):
        return ellipsoid_segment_within(p0, p1, margin, *args)

    def points_within(self, points, margin, *args):
        return ellipsoid_point_within(points, margin, *args)

    def inflate(self, args, delta):
        return (args[0], args[1], ellipsoid_inflate(args[2], delta))

    def radius(self, dims):
        return np.abs(dims).max(-1)

    def envelope(self, lo, hi):
        return np.maximum(np.abs(lo), np.abs(hi))  # only the semi-axes' magnitudes matter

    def support(self, dims, u):
        return ellipsoid_support(dims, u)

    def support_terms(self, nc, w, dims, sqrt, radial=None, hull=None):
        a, b, c = dims
        return [nc + sqrt((a * w[0]) ** 2 + (b * w[1]) ** 2 + (c * w[2]) ** 2 + _SUPPORT_EPS**2)]

    def local_polygons(self, dims, mesh=None, n_lat: int = 10, n_lon: int = 20):
        a, b, c = dims[:3]
        u = np.linspace(0.0, math.pi, n_lat + 1)[1:-1]  # polar angle, poles excluded
        w = np.linspace(0.0, 2 * math.pi, n_lon, endpoint=False)
        su, cu = np.sin(u)[:, None], np.cos(u)[:, None]
        rings = np.stack([a * su * np.cos(w), b * su * np.sin(w), c * cu * np.ones_like(w)],
                         axis=-1)  # (n_lat-1, n_lon, 3)
        top, bottom = np.array([0.0, 0.0, c]), np.array([0.0, 0.0, -c])
        polys: list[np.ndarray] = []
        nxt = np.roll(np.arange(n_lon), -1)
        for j in range(n_lon):
            polys.append(np.stack([top, rings[0, j], rings[0, nxt[j]]]))
        for i in range(rings.shape[0] - 1):
            for j in range(n_lon):
                k = nxt[j]
                polys.append(np.stack([rings[i, j], rings[i + 1, j], rings[i + 1, k],
                                       rings[i, k]]))
        for j in range(n_lon):
            polys.append(np.stack([rings[-1, j], bottom, rings[-1, nxt[j]]]))
        return polys
