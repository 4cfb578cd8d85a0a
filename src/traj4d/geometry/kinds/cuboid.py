"""The cuboid (eq. 7, 22-25): centre, full edges ``(a, b, c)``, three angles."""

from __future__ import annotations

import numpy as np

from .. import primitives as P
from ..distance import polytope_point_distance, polytope_segment_distance
from ..kernels import CUBOID_NORMALS, cuboid_support, polytope_contains, polytope_segments_hit
from .base import ObstacleKind, Param, rot_rows
from .families import POLYTOPE

_FACES = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]


def polytope_rows(args: tuple):
    """Rows and offsets of a polytope member from its kernel arguments (one row)."""
    anchor, rot, normals, offsets = args[0][0], args[1][0], args[2], args[3][0]
    normals = normals if normals.ndim == 2 else normals[0]
    g = normals @ rot  # (k, 3): n_i . R (p - c)
    return g, offsets + g @ anchor, None


def polytope_inflate(args: tuple, delta):
    """Planes pushed out by ``delta`` (unit normals): holds the grown polytope."""
    return (args[0], args[1], args[2], args[3] + np.asarray(delta)[:, None])


def polytope_boxes(args: tuple, local: np.ndarray) -> np.ndarray:
    """Boxes of polytopes from their local vertices ``(n, v, 3)``: world = c + R^T v."""
    world = args[0][:, None, :] + np.einsum("nji,nvj->nvi", args[1], local)
    return np.stack([world.min(axis=1), world.max(axis=1)], axis=1)


_SIGNS = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)


class CuboidKind(ObstacleKind):
    name = "cuboid"
    anchor = "center"
    anchor_means = "the centre"
    sizes = (Param("size", 3),)
    family = POLYTOPE

    def primitive(self, anchor, dims, angles, mesh=None):
        return P.Cuboid(tuple(anchor), tuple(dims), *angles)

    def boxes(self, p, args):
        half = args[3][:, ::2]  # offsets (n, 6) repeat the half edges
        return polytope_boxes(args, _SIGNS[None] * half[:, None, :])

    def group_rows(self, args):
        return polytope_rows(args)

    def args(self, p, rot=None):
        return (p.anchor, rot_rows(p, rot), CUBOID_NORMALS, np.repeat(0.5 * p.dims, 2, axis=-1))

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
        return 0.5 * np.linalg.norm(dims, axis=-1)

    def support(self, dims, u):
        return cuboid_support(dims, u)

    def support_terms(self, nc, w, dims, sqrt, radial=None, hull=None):
        hx, hy, hz = (d / 2 for d in dims)
        return [nc + sx * hx * w[0] + sy * hy * w[1] + sz * hz * w[2]
                for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]

    def local_polygons(self, dims, mesh=None):
        x, y, z = dims[0] / 2, dims[1] / 2, dims[2] / 2
        v = np.array([[-x, -y, -z], [x, -y, -z], [x, y, -z], [-x, y, -z],
                      [-x, -y, z], [x, -y, z], [x, y, z], [-x, y, z]])
        return [v[list(f)] for f in _FACES]
