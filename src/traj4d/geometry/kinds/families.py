"""The three dense kernels of the static groups (:class:`~.base.Family`).

A static group holds every static obstacle whose kind names the same family;
:mod:`..world` folds the members' rows into one matrix and calls these on the
``(m, k, rows)`` results. Interiors are open (PAPER-NOTES 13).
"""

from __future__ import annotations

import numpy as np

from ..kernels import clip_open, cone_local_contains, cone_local_min, unit_sphere_min
from .base import Family


class Quadric(Family):
    """Rows map a point to the unit ball: inside iff ``|a| < 1`` (ellipsoids)."""

    name = "ellipsoid"

    def hit(self, a, d, extra):
        return unit_sphere_min(a, d, axis=1) < 1.0

    def contains(self, a, extra):
        return (a * a).sum(1) < 1.0


class Polytope(Family):
    """Rows are the planes ``n_i . X < b_i`` (cuboids, pyramids): ``a = n . X - b``.

    A padding row is ``0 . X < 1``: always inside.
    """

    name = "polytope"
    pad_offset = 1.0

    def hit(self, a, d, extra):
        return clip_open(-a, d, axis=1)

    def contains(self, a, extra):
        return np.all(a < 0.0, axis=1)


class Cone(Family):
    """Rows give the principal frame; ``extra`` = ``(r_bottom, r_top, height)`` per member."""

    name = "cylinder"

    def hit(self, a, d, extra):
        rb, rt, L = extra[:, :1], extra[:, 1:2], extra[:, 2:]
        in_slab, dmin = cone_local_min(a, d, rb, rt, L, axis=1)
        return in_slab & (dmin < 0.0)

    def contains(self, a, extra):
        return cone_local_contains(a, extra[:, :1], extra[:, 1:2], extra[:, 2:], axis=1)


QUADRIC = Quadric()
POLYTOPE = Polytope()
CONE = Cone()
