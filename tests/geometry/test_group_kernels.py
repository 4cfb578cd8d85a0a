"""The compiled static segment test (geometry/group_kernels.py) against the numpy
family kernels it replaces in the world: the same verdict on every segment that is
not within a rounding of the surface.

Random segments through a world of every kind (rotated ones too), then segments
built to touch: along faces, through edges and vertices, tangent to an ellipsoid,
on a cylinder's cap, of zero length on the surface. Interiors are open (PAPER-NOTES
13): a touch is free in both.
"""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.geometry.motion import constant_spec
from traj4d.geometry.world import World

from .test_world_static import paper_world_specs, random_batch


def _numpy_verdicts(world: World, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Each segment's hit by some static group member, from the numpy family kernels on
    the group's rows: every (member, segment) pair densely."""
    hit = np.zeros(len(p0), bool)
    with np.errstate(all="ignore"):
        for g in world._groups:
            a = (g.matT @ p0.T - g.off[:, None]).reshape(g.m, -1, p0.shape[0])
            d = (g.matT @ (p1 - p0).T).reshape(g.m, -1, p0.shape[0])
            hit |= g.family.hit(a, d, g.extra).any(axis=0)
    return hit


def _compiled_verdicts(world: World, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    hit = np.zeros(len(p0), bool)
    p0, p1 = np.ascontiguousarray(p0), np.ascontiguousarray(p1)
    for g in world._groups:
        g.mark_segment_hits(p0, p1, np.arange(g.m), hit)
    return hit


def test_random_segments_get_the_numpy_verdicts() -> None:
    rng = np.random.default_rng(2026)
    world = World(paper_world_specs())
    p0, p1 = random_batch(rng, 30_000)
    want = _numpy_verdicts(world, p0, p1)
    assert 0.05 < want.mean() < 0.95
    np.testing.assert_array_equal(_compiled_verdicts(world, p0, p1), want)
    # the world's own answer goes through the compiled test
    np.testing.assert_array_equal(world.segments_free_static(p0, p1), ~want)


def test_random_points_get_the_numpy_verdicts() -> None:
    # a point is tested as the segment to itself: the verdicts of the numpy family
    # kernels' containment on the group's rows
    rng = np.random.default_rng(2027)
    world = World(paper_world_specs())
    pts = random_batch(rng, 30_000)[0]
    inside = np.zeros(len(pts), bool)
    with np.errstate(all="ignore"):
        for g in world._groups:
            a = (g.matT @ pts.T - g.off[:, None]).reshape(g.m, -1, pts.shape[0])
            inside |= g.family.contains(a, g.extra).any(axis=0)
    assert inside.sum() > 300  # the case tests something
    np.testing.assert_array_equal(world.points_free(pts, 0.0), ~inside)


BOX = constant_spec("cuboid", "box", (0, 0, 50), (100, 60, 100))
BALL = constant_spec("ellipsoid", "ball", (300, 0, 100), (50, 50, 50))
DRUM = constant_spec("cylinder", "drum", (600, 0, 0), (40, 40, 80))
CONE = constant_spec("cylinder", "cone", (900, 0, 0), (60, 0, 120))
TENT = constant_spec("pyramid", "tent", (1200, 0, 0), (100, 100, 80))

#: (segment, hit): touching is free, entering is not (None: a rounding from the surface)
TOUCHES = [
    # the box spans x -50..50, y -30..30, h 0..100
    (((-80, 30, 50), (80, 30, 50)), False),  # along a side face
    (((-80, 29.999, 50), (80, 29.999, 50)), True),  # just inside it
    (((-50, -30, 0), (50, 30, 100)), True),  # corner to corner, through the inside
    (((-50, -30, 100), (50, -30, 100)), False),  # along a top edge
    (((-50, -30, 100), (-50, -30, 100)), False),  # a point on a vertex
    (((0, 0, 50), (0, 0, 50)), True),  # a point inside
    (((50, 0, 120), (50, 0, -20)), False),  # down a face, through both edges
    # the ball: centre (300, 0, 100), radius 50
    (((200, 0, 150), (400, 0, 150)), False),  # tangent at the top
    (((200, 0, 149.9), (400, 0, 149.9)), True),
    (((300, 0, 150), (300, 0, 150)), False),  # a point on the surface
    (((250, 0, 100), (200, 0, 100)), False),  # from the surface outward
    (((250, 0, 100), (260, 0, 100)), True),  # from the surface inward
    # the drum: axis at (600, 0), radius 40, h 0..80
    (((500, 0, 80), (700, 0, 80)), False),  # across its top cap
    (((500, 0, 79.9), (700, 0, 79.9)), True),
    (((640, -50, 40), (640, 50, 40)), False),  # along its side
    (((639.9, -50, 40), (639.9, 50, 40)), True),
    (((600, 0, -10), (600, 0, 0)), False),  # up its axis to the base
    # the cone: apex (900, 0, 120)
    (((900, 0, 120), (900, 0, 200)), False),  # up from the apex
    (((900, 0, 119), (900, 0, 200)), True),
    # the tent: base 100 x 100 at h 0, apex (1200, 0, 80)
    (((1100, 0, 0), (1300, 0, 0)), False),  # along its base plane
    (((1200, 0, 80), (1200, 0, 80)), False),  # the apex alone
    # up an edge and up a face to the apex: on the side planes, whose normals are not
    # exact in floats: within a rounding of the surface, either verdict (None; the
    # numpy kernels' matrix product rounds differently from the compiled sums)
    (((1150, -50, 0), (1200, 0, 80)), None),
    (((1150, 0, 0), (1200, 0, 80)), None),
    (((1160, 0, 0), (1200, 0, 80)), True),  # inside the face
]


@pytest.mark.parametrize("segment, hit", TOUCHES)
def test_a_touch_is_free_and_an_entry_is_not(segment, hit) -> None:
    world = World([BOX, BALL, DRUM, CONE, TENT])
    p0, p1 = (np.array([p], float) for p in segment)
    got = _compiled_verdicts(world, p0, p1)[0]
    if hit is not None:
        assert _numpy_verdicts(world, p0, p1)[0] == hit  # the rule, as numpy holds it
        assert got == hit
    assert world.segments_free_static(p0, p1)[0] == (not got)  # the world's is the compiled


def test_only_members_whose_boxes_meet_a_segment_are_tested() -> None:
    # a member left out of the candidates is never tested; the box test prunes the rest
    world = World([BOX, BALL])
    p0 = np.array([[0.0, 0, 50], [300, 0, 100]])
    p1 = p0 + 1.0
    (group,) = [g for g in world._groups if g.m == 1 and g.code == 1]  # the box
    hit = np.zeros(2, bool)
    group.mark_segment_hits(p0, p1, np.array([0]), hit)
    assert hit.tolist() == [True, False]
    hit[:] = False
    group.mark_segment_hits(p0, p1, np.zeros(0, np.int64), hit)
    assert not hit.any()
