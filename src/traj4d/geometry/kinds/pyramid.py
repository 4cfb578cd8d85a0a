"""The pyramid (eq. 10-12, 22-25): base centre, full base edges ``(a, b)``, height,
three angles; apex above the base centre."""

from __future__ import annotations

import numpy as np

from .. import primitives as P
from ..distance import polytope_point_distance, polytope_segment_distance
from ..kernels import polytope_contains, polytope_segments_hit, pyramid_planes, pyramid_support
from .base import ObstacleKind, Param, rot_rows
from .cuboid import polytope_boxes, polytope_inflate, polytope_rows
from .families import POLYTOPE


class PyramidKind(ObstacleKind):
    name = "pyramid"
    anchor = "base"
    anchor_means = "the centre of the base"
    sizes = (Param("base_size", 2), Param("height"))
    family = POLYTOPE

    def primitive(self, anchor, dims, angles, mesh=None):
        return P.Pyramid(tuple(anchor), (dims[0], dims[1]), dims[2], *angles)

    def boxes(self, p, args):
        a, b, h = 0.5 * p.dims[:, 0], 0.5 * p.dims[:, 1], p.dims[:, 2]
        z = np.zeros_like(a)
        local = np.stack([np.stack([-a, -b, z], -1), np.stack([a, -b, z], -1),
                          np.stack([a, b, z], -1), np.stack([-a, b, z], -1),
                          np.stack([z, z, h], -1)], axis=1)
        return polytope_boxes(args, local)

    def group_rows(self, args):
        return polytope_rows(args)

    def args(self, p, rot=None):
        n, o = pyramid_planes(p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])
        return (p.anchor, rot_rows(p, rot), n, o)

    def hit(self, p0, p1, *args):
        return polytope_segments_hit(p0, p1, *args)

    def contains(self, points, *args):
        return polytope_contains(points, *args)

    def segment_distance(self, p0, p1, *args):
        return polytope_segment_distance(p0, p1, *args)

    def point_distance(self, points, *args):
        return polytope_point_distance(points, *args)

    def inflate(self, args, delta):
        return polytope_inflate(args, delta)

    def radius(self, dims):
        return np.maximum(0.5 * np.hypot(dims[:, 0], dims[:, 1]), dims[:, 2])

    def support(self, dims, u):
        return pyramid_support(dims, u)

    def faces(self, dims):
        return pyramid_planes(dims[:, 0], dims[:, 1], dims[:, 2])[0][:, 1:]  # the four sides

    def support_terms(self, nc, w, dims, sqrt, radial=None, hull=None):
        hx, hy, height = dims[0] / 2, dims[1] / 2, dims[2]
        terms = [nc + sx * hx * w[0] + sy * hy * w[1] for sx in (-1, 1) for sy in (-1, 1)]
        return [*terms, nc + height * w[2]]

    def local_polygons(self, dims, mesh=None):
        x, y = dims[0] / 2, dims[1] / 2
        base = np.array([[-x, -y, 0.0], [x, -y, 0.0], [x, y, 0.0], [-x, y, 0.0]])
        apex = np.array([0.0, 0.0, dims[2]])
        polys = [base[::-1].copy()]
        for k in range(4):
            polys.append(np.stack([base[k], base[(k + 1) % 4], apex]))
        return polys
