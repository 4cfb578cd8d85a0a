"""The truncated cone (eq. 8-9, 18-21), called ``cylinder`` in scenarios: the centre
of the bottom disc, ``radius_bottom``, ``radius_top`` (0: a cone with an apex),
``height`` along the axis; two angles (a disc has no heading)."""

from __future__ import annotations

import math

import numpy as np

from .. import primitives as P
from ..distance import (
    cone_point_distance,
    cone_point_within,
    cone_segment_distance,
    cone_segment_within,
)
from ..kernels import cone_contains, cone_inflate, cone_segments_hit, cone_support
from .base import ObstacleKind, Param, rot_rows
from .families import CONE


class CylinderKind(ObstacleKind):
    name = "cylinder"
    anchor = "base"
    anchor_means = "the centre of the bottom disc"
    sizes = (Param("radius_bottom"), Param("radius_top", rule=">="), Param("height"))
    angles = ("phi", "theta")
    family = CONE
    needs_radial = True

    def primitive(self, anchor, dims, angles, mesh=None):
        return P.Cylinder(tuple(anchor), dims[0], dims[1], dims[2], angles[0], angles[1])

    def boxes(self, p, args):
        base, rot, rb, rt, L = args
        n = rot[:, 2, :]  # the axis in world coordinates
        ext = np.sqrt(np.clip(1.0 - n * n, 0.0, None))
        top = base + L[:, None] * n
        lo = np.minimum(base - rb[:, None] * ext, top - rt[:, None] * ext)
        hi = np.maximum(base + rb[:, None] * ext, top + rt[:, None] * ext)
        return np.stack([lo, hi], axis=1)

    def group_rows(self, args):
        rot = args[1][0]
        return rot, rot @ args[0][0], np.array([args[2][0], args[3][0], args[4][0]])

    def args(self, p, rot=None):
        return (p.anchor, rot_rows(p, rot), p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])

    def hit(self, p0, p1, *args):
        return cone_segments_hit(p0, p1, *args)

    def contains(self, points, *args):
        return cone_contains(points, *args)

    def segment_distance(self, p0, p1, *args):
        return cone_segment_distance(p0, p1, *args)

    def point_distance(self, points, *args):
        return cone_point_distance(points, *args)

    bounds_within = True

    def segments_within(self, p0, p1, margin, *args):
        return cone_segment_within(p0, p1, margin, *args)

    def points_within(self, points, margin, *args):
        return cone_point_within(points, margin, *args)

    def inflate(self, args, delta):
        base, rb, rt, L = cone_inflate(args[0], args[1][..., 2, :], args[2], args[3], args[4],
                                       delta)
        return (base, args[1], rb, rt, L)

    def radius(self, dims):
        return np.maximum(dims[:, 0], np.hypot(dims[:, 1], dims[:, 2]))

    def envelope(self, lo, hi):
        """A truncated cone holding every member of the parameter box.

        For ``0 < H < L``, ``r(H) = rb (1 - u) + rt u`` with ``u = H / L`` in
        ``[H / L_hi, min(1, H / L_lo)]``: largest at ``rb_hi, rt_hi`` and, when the cone
        widens upward (``rt_hi > rb_hi``), at the largest ``u``, which the cone with
        top radius ``rb_hi + (rt_hi - rb_hi) L_hi / L_lo`` bounds. Converges to the
        member's own cone as the box shrinks.
        """
        rb, rt, L_hi, L_lo = hi[:, 0], hi[:, 1], hi[:, 2], lo[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            widen_top = rb + (rt - rb) * (L_hi / L_lo)
        top = np.where(rt <= rb, rt, np.where(L_lo > 0, widen_top, np.inf))
        return np.stack([rb, top, L_hi], -1)

    def support(self, dims, u):
        return cone_support(dims, u)

    def support_terms(self, nc, w, dims, sqrt, radial=None, hull=None):
        """One term per end disc: ``n.c_end + r_end |w_XY|``, with ``radial`` standing
        in for the norm (its kink where the plane is perpendicular to the axis)."""
        rb, rt, height = dims
        rho = sqrt(w[0] ** 2 + w[1] ** 2) if radial is None else radial
        return [nc + rb * rho, nc + height * w[2] + rt * rho]

    def keepout_radius(self, dims, hull=None):
        return math.hypot(max(dims[0], dims[1]), dims[2])

    def local_polygons(self, dims, mesh=None, n: int = 28):
        r_bottom, r_top, height = dims[:3]
        w = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        ring = np.stack([np.cos(w), np.sin(w), np.zeros_like(w)], axis=-1)
        bot = ring * [r_bottom, r_bottom, 0.0]
        top = ring * [r_top, r_top, 0.0] + [0.0, 0.0, height]
        polys = []
        for j in range(n):
            k = (j + 1) % n
            if r_top > 0:
                polys.append(np.stack([bot[j], bot[k], top[k], top[j]]))
            else:
                polys.append(np.stack([bot[j], bot[k], top[j]]))
        if r_top > 0:
            polys.append(top.copy())
        if r_bottom > 0:
            polys.append(bot[::-1].copy())
        return polys
