"""The pyramid (eq. 10-12, 22-25): base centre, full base edges ``(a, b)``, height,
three angles; apex above the base centre."""

from __future__ import annotations

import numpy as np

from .. import primitives as P
from ..kernels import pyramid_planes, pyramid_support
from .base import Param, rot_rows
from .polytope import PolytopeKind, polytope_boxes


class PyramidKind(PolytopeKind):
    name = "pyramid"
    anchor = "base"
    anchor_means = "the centre of the base"
    sizes = (Param("base_size", 2), Param("height"))

    def primitive(self, anchor, dims, angles, mesh=None):
        return P.Pyramid(tuple(anchor), (dims[0], dims[1]), dims[2], *angles)

    def boxes(self, p, args):
        a, b, h = 0.5 * p.dims[:, 0], 0.5 * p.dims[:, 1], p.dims[:, 2]
        z = np.zeros_like(a)
        local = np.stack([np.stack([-a, -b, z], -1), np.stack([a, -b, z], -1),
                          np.stack([a, b, z], -1), np.stack([-a, b, z], -1),
                          np.stack([z, z, h], -1)], axis=1)
        return polytope_boxes(args, local)

    def args(self, p, rot=None):
        n, o = pyramid_planes(p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])
        return (p.anchor, rot_rows(p, rot), n, o)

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
