"""The margin tests with cheap bounds (distance_kernels.*_within): every convex kind.

``ellipsoid_segment_within`` and the others decide most rows by bounds of the
shape grown by the margin and leave the rest to the exact distance. They must say
exactly what the exact distance says, ``distance < margin``: on random segments
and points around round and flat ellipsoids, cylinders, cones, frustums, cuboids
and pyramids; with
each row's margin set to its own exact distance and a hair either side (where a
bound would decide within rounding, so it must not); and, for ellipsoids, on
segments built tangent to the grown surface.
"""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.geometry import distance as dist_mod
from traj4d.geometry import distance_kernels as dk
from traj4d.geometry.primitives import Ellipsoid

from .conftest import random_angles, random_primitive, random_segments
from .test_distance import _kernel_args
from .test_distance_kernels import WITHIN

SHAPES = ["ellipsoid", "flat_ellipsoid", "cylinder", "cone", "inverted_cone", "frustum",
          "cuboid", "pyramid"]


def _shape(name: str, rng: np.random.Generator):
    if name.endswith("ellipsoid"):
        return _ellipsoid(rng, flat=name == "flat_ellipsoid")
    return random_primitive(name, rng)


def _kernels(prim):
    (seg, pt), args = _kernel_args(prim)
    return seg, pt, *WITHIN[seg], args


@pytest.mark.parametrize("name", SHAPES)
def test_within_says_what_the_exact_distance_says(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)))
    decided = total = 0
    for _ in range(20):
        prim = _shape(name, rng)
        seg, pt, seg_within, pt_within, args = _kernels(prim)
        p0, p1 = random_segments(prim, 600, rng)
        d = seg(p0, p1, *args)[0]
        dp = pt(p0, *args)
        for margin in (0.5, 10.0, 150.0):
            np.testing.assert_array_equal(seg_within(p0, p1, margin, *args), d < margin)
            np.testing.assert_array_equal(pt_within(p0, margin, *args), dp < margin)
        # each row's margin its own distance, and a hair either side
        far = d > 0
        for scale, expect in ((1.0, False), (1.0 + 1e-7, True), (1.0 - 1e-7, False)):
            m = d[far] * scale
            np.testing.assert_array_equal(seg_within(p0[far], p1[far], m, *args),
                                          np.full(m.size, expect))
        far = dp > 0
        for scale, expect in ((1.0, False), (1.0 + 1e-7, True), (1.0 - 1e-7, False)):
            m = dp[far] * scale
            np.testing.assert_array_equal(pt_within(p0[far], m, *args), np.full(m.size, expect))
        if name.endswith("ellipsoid"):
            total += p0.shape[0]
            decided += int(np.count_nonzero(_told(p0, p1, args, 10.0) >= 0))
    if name.endswith("ellipsoid"):  # what makes the test cheap: most rows skip the distance
        assert decided > 0.6 * total


def _ellipsoid(rng: np.random.Generator, flat: bool) -> Ellipsoid:
    axes = rng.uniform(20, 200, 3)
    if flat:
        axes[rng.integers(3)] /= 200.0
    return Ellipsoid(rng.uniform(-50, 50, 3), axes, *random_angles(rng))


def _args(e: Ellipsoid) -> tuple:
    return (np.array(e.center), e.rot, np.array(e.semi_axes))


def _tangent_segments(e: Ellipsoid, margin: float, offset: np.ndarray,
                      rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """Segments at distance ``margin + offset`` from ``e``, and their closest points:
    through the point that far out along a surface point's normal, across the normal
    (the grown set is convex, so the tangent plane there supports it)."""
    n = offset.size
    a = np.array(e.semi_axes)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    y = u * a  # surface points, principal frame
    normal = y / (a * a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    q = y + (margin + offset)[:, None] * normal
    t = np.cross(normal, rng.normal(size=(n, 3)))
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    half = rng.uniform(0.0, 2.0, n)[:, None] * a.max()
    shift = rng.uniform(-1.0, 1.0, n)[:, None] * half  # q anywhere along the segment
    lo, hi = q - (half + shift) * t, q + (half - shift) * t
    to_world = e.rot.T  # rows of rot: the principal axes
    c = np.array(e.center)
    return lo @ to_world.T + c, hi @ to_world.T + c, q @ to_world.T + c


def _told(p0, p1, args, margin) -> np.ndarray:
    """What the bounds alone say per row (1, 0, -1: left to the distance)."""
    center, rot, axes = args
    out = np.empty(p0.shape[0], int)
    for i in range(p0.shape[0]):
        x = rot @ (p0[i] - center)
        d = rot @ (p1[i] - p0[i])
        out[i] = dk._ellipsoid_bounds(*x, *d, *axes, margin)
    return out


@pytest.mark.parametrize("flat", [False, True])
def test_a_segment_at_the_margin_is_allowed_and_one_a_hair_inside_is_not(flat: bool) -> None:
    rng = np.random.default_rng(21 + flat)
    for _ in range(20):
        e = _ellipsoid(rng, flat)
        args = _args(e)
        margin = float(rng.uniform(1.0, 100.0))
        hair = 1e-6 * max(margin, max(e.semi_axes))
        for offset, inside in ((hair, False), (-hair, True)):
            p0, p1, _ = _tangent_segments(e, margin, np.full(300, offset), rng)
            d = dist_mod.ellipsoid_segment_distance(p0, p1, *args)[0]
            assert np.all((d < margin) == inside)  # the construction is right
            np.testing.assert_array_equal(
                dist_mod.ellipsoid_segment_within(p0, p1, margin, *args), d < margin)
        # at exactly the margin the exact distance decides, whatever its rounding
        p0, p1, _ = _tangent_segments(e, margin, np.zeros(300), rng)
        d = dist_mod.ellipsoid_segment_distance(p0, p1, *args)[0]
        assert np.all(np.abs(d - margin) <= 1e-9 * max(margin, max(e.semi_axes)))
        np.testing.assert_array_equal(
            dist_mod.ellipsoid_segment_within(p0, p1, margin, *args), d < margin)
        assert np.all(_told(p0, p1, args, margin) == -1)
