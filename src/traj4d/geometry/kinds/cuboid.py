"""The cuboid (eq. 7, 22-25): centre, full edges ``(a, b, c)``, three angles."""

from __future__ import annotations

import numpy as np

from .. import primitives as P
from ..kernels import CUBOID_NORMALS, cuboid_support
from .base import Param, rot_rows
from .polytope import PolytopeKind, polytope_boxes

_FACES = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]

_SIGNS = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)


class CuboidKind(PolytopeKind):
    name = "cuboid"
    anchor = "center"
    anchor_means = "the centre"
    sizes = (Param("size", 3),)

    def primitive(self, anchor, dims, angles, mesh=None):
        return P.Cuboid(tuple(anchor), tuple(dims), *angles)

    def boxes(self, p, args):
        half = args[3][:, ::2]  # offsets (n, 6) repeat the half edges
        return polytope_boxes(args, _SIGNS[None] * half[:, None, :])

    def args(self, p, rot=None):
        return (p.anchor, rot_rows(p, rot), CUBOID_NORMALS, np.repeat(0.5 * p.dims, 2, axis=-1))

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
