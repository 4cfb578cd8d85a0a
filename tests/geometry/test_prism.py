"""The prism kind (issue 13): footprint checks and splitting, exact tests and distances
against FCL (the extruded surface as a BVH), the cases the split must get right (walls,
reflex corners, the diagonals between parts) and margins."""

from __future__ import annotations

import fcl
import numpy as np
import pytest
import shapely

from traj4d.geometry.footprint import FootprintError, footprint
from traj4d.geometry.kinds.prism import Prism, prism_spec
from traj4d.geometry.primitives import fcl_segment
from traj4d.geometry.world import World

from .conftest import fcl_hits

CONVEX = [(0, 0), (300, -50), (420, 120), (260, 330), (40, 280), (-60, 120)]
L_SHAPE = [(0, 0), (400, 0), (400, 120), (130, 120), (130, 350), (0, 350)]
U_SHAPE = [(0, 0), (300, 0), (300, 300), (200, 300), (200, 100), (100, 100), (100, 300),
           (0, 300)]
SHAPES = {"convex": CONVEX, "L": L_SHAPE, "U": U_SHAPE}
SEGMENTS = 4_000  # per shape: 12,000 in all
EPS = 1e-6  # the near-tangency band (FCL works to about 1e-6)


# -- the footprint -----------------------------------------------------------------------
def test_a_convex_footprint_is_one_part_and_a_u_three() -> None:
    assert len(footprint(tuple(CONVEX)).parts) == 1
    assert footprint(tuple(CONVEX)).covers.shape == (0, 4, 2)
    u = footprint(tuple(U_SHAPE))
    assert len(u.parts) == 3 and u.covers.shape == (2, 4, 2)
    # the parts tile the polygon: their areas add up, every part is strictly convex
    total = sum(shapely.Polygon(p).area for p in u.part_points())
    assert total == pytest.approx(shapely.Polygon(U_SHAPE).area, rel=1e-12)
    for p in u.part_points():
        assert shapely.Polygon(p).convex_hull.area == pytest.approx(shapely.Polygon(p).area)


def test_footprint_orientation_closing_vertex_and_collinear_vertices() -> None:
    cw = footprint(tuple(reversed(L_SHAPE)))
    assert shapely.Polygon(cw.vertices).exterior.is_ccw
    closed = footprint((*L_SHAPE, L_SHAPE[0]))
    assert closed.vertices.shape == (6, 2)
    extra = footprint(((0, 0), (200, 0), (400, 0), (400, 100), (0, 100)))
    assert extra.vertices.shape == (4, 2)  # the vertex mid-edge adds no corner


@pytest.mark.parametrize("points, rule", [
    (((0, 0), (100, 100), (100, 0), (0, 100)), "edges cross or touch at (50, 50)"),
    (((0, 0), (100, 0), (100, 100), (100, 0), (0, 100)), "vertex 3 repeats vertex 1"),
    (((0, 0), (100, 0), (200, 0)), "non-zero area"),
    (((0, 0), (200, 0), (200, 200), (100, 0), (0, 200)), "edges cross or touch at (100, 0)"),
    (((0, 0), (1, 0), (0, 0)), "at least 3 distinct vertices"),
])
def test_footprints_refused(points, rule: str) -> None:
    with pytest.raises(FootprintError, match=rule.replace("(", r"\(").replace(")", r"\)")):
        footprint(points)


# -- against FCL -------------------------------------------------------------------------
def _offset(polygon, eps: float) -> list[tuple[float, float]]:
    """The polygon grown (eps > 0) or shrunk by ``eps``, mitred: exactly offset edges."""
    out = shapely.Polygon(polygon).buffer(eps, join_style="mitre", mitre_limit=1e6)
    return [tuple(c) for c in np.asarray(out.exterior.coords)[:-1]]


def _segments(prim: Prism, n: int, rng: np.random.Generator):
    box = prim.aabb()
    c, half = 0.5 * (box[0] + box[1]), 0.7 * (box[1] - box[0])
    p0 = c + rng.uniform(-1, 1, (n, 3)) * half
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    length = np.exp(rng.uniform(0.0, np.log(3 * half.max()), n))
    length[: n // 50] = 0.0
    return p0, p0 + d * length[:, None]


def _inside_truth(polygon, floor, ceiling, pts) -> np.ndarray:
    """Strictly inside, from shapely's own point-in-polygon (not the parts)."""
    poly = shapely.Polygon(polygon)
    inz = (pts[:, 2] > floor) & (pts[:, 2] < ceiling)
    return inz & shapely.contains_xy(poly, pts[:, 0], pts[:, 1])


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_segments_agree_with_fcl(shape: str) -> None:
    polygon = SHAPES[shape]
    rng = np.random.default_rng(sum(map(ord, shape)))
    prim = Prism(polygon, -20.0, 180.0)
    p0, p1 = _segments(prim, SEGMENTS, rng)
    ours = prim.segments_hit(p0, p1)
    sure_hit = Prism(_offset(polygon, -EPS), -20.0 + EPS, 180.0 - EPS).segments_hit(p0, p1)
    sure_free = ~Prism(_offset(polygon, EPS), -20.0 - EPS, 180.0 + EPS).segments_hit(p0, p1)
    assert not np.any(sure_hit & ~ours) and not np.any(sure_free & ours)
    decided = sure_hit | sure_free
    assert (~decided).sum() <= 0.01 * SEGMENTS
    # FCL sees the surface: a segment hits it iff it crosses the surface or lies inside
    inside = _inside_truth(polygon, -20.0, 180.0, p0[decided])
    theirs = fcl_hits(prim, p0[decided], p1[decided]) | inside
    bad = np.flatnonzero(theirs != ours[decided])
    assert bad.size == 0, (p0[decided][bad[:3]], p1[decided][bad[:3]])
    assert 0.2 * SEGMENTS < ours.sum() < 0.8 * SEGMENTS  # both answers, fairly
    assert inside.sum() > 20  # some segments start inside (FCL alone would miss them)


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_distances_agree_with_fcl(shape: str) -> None:
    polygon = SHAPES[shape]
    rng = np.random.default_rng(7 + len(shape))
    prim = Prism(polygon, 0.0, 150.0)
    p0, p1 = _segments(prim, 1500, rng)
    d, alpha = prim.parts.segment_distance(p0, p1)
    hit = prim.segments_hit(p0, p1)
    assert np.all(d[hit] == 0.0)
    obj = prim.to_fcl()
    theirs = np.array([fcl.distance(obj, fcl_segment(a, b), fcl.DistanceRequest(),
                                    fcl.DistanceResult()) for a, b in zip(p0, p1, strict=True)])
    free = ~hit & (d > 1e-3)
    assert free.sum() > 300
    assert np.allclose(d[free], theirs[free], rtol=1e-6, atol=1e-6)
    # alpha names a closest point: the point distance there is the segment distance
    q = p0 + alpha[:, None] * (p1 - p0)
    assert np.allclose(prim.parts.point_distance(q[free]), d[free], rtol=1e-9, atol=1e-6)


# -- the cases the split must get right ----------------------------------------------------
def _hits(polygon, p0, p1, floor=0.0, ceiling=100.0) -> list[bool]:
    world = World([prism_spec("P", polygon, floor, ceiling)])
    free = world.segments_free_static(np.array(p0, float), np.array(p1, float))
    prim = Prism(polygon, floor, ceiling)
    direct = prim.segments_hit(np.array(p0, float), np.array(p1, float))
    assert (~free).tolist() == direct.tolist()  # the world's group and the parts agree
    return direct.tolist()


def test_walls_floor_and_ceiling_touched_are_free() -> None:
    p0 = [[0, 0, 50], [150, 100, 50], [100, 150, 50], [50, 50, 0], [50, 50, 100],
          [100, 300, 50], [-10, 0, 100]]
    p1 = [[300, 0, 50], [200, 100, 50], [100, 300, 50], [250, 50, 0], [50, 250, 100],
          [200, 300, 70], [0, 0, 100]]
    assert _hits(U_SHAPE, p0, p1) == [False] * 7


def test_reflex_corners() -> None:
    # into the solid through the reflex corner (100, 100); from it into the notch; across
    # the notch from corner to corner
    p0 = [[50, 150, 50], [100, 100, 50], [200, 300, 50], [100, 100, 10]]
    p1 = [[150, 50, 50], [150, 200, 50], [100, 100, 50], [100, 100, 90]]
    assert _hits(U_SHAPE, p0, p1) == [True, False, False, False]


def test_the_diagonals_between_parts_are_inside() -> None:
    fp = footprint(tuple(U_SHAPE))
    diagonals = [(fp.vertices[a], fp.vertices[b]) for a, b in [(0, 5), (1, 4)]]
    for a, b in diagonals:  # both are edges of two parts
        shared = [p for p in fp.parts if a.tolist() in fp.vertices[list(p)].tolist()
                  and b.tolist() in fp.vertices[list(p)].tolist()]
        assert len(shared) == 2
    p0 = [[*a, 50] for a, _ in diagonals] + [[*(0.5 * (a + b)), 10] for a, b in diagonals]
    p1 = [[*b, 50] for _, b in diagonals] + [[*(0.5 * (a + b)), 90] for a, b in diagonals]
    # along each diagonal, and up the vertical line through its middle
    assert _hits(U_SHAPE, p0, p1) == [True] * 4
    # a point on a diagonal is inside; its ends are on the wall
    world = World([prism_spec("P", U_SHAPE, 0, 100)])
    assert world.points_free(np.array([[50.0, 50, 50], [0, 0, 50], [100, 100, 50]])).tolist() \
        == [False, True, True]


def test_fully_inside_and_short_segments() -> None:
    p0 = [[50, 50, 50], [250, 250, 20], [30, 200, 99.9]]
    p1 = [[60, 55, 50], [250, 250, 20], [35, 200, 99.9]]
    assert _hits(U_SHAPE, p0, p1) == [True, True, True]
    assert _hits(L_SHAPE, [[200, 60, 1]], [[60, 300, 1]]) == [True]


def test_collisions_and_clearance_name_the_prism() -> None:
    world = World([prism_spec("U-block", U_SHAPE, 0, 100)])
    p0, p1 = np.array([[-50, 50, 50.0]]), np.array([[350, 50, 50.0]])
    hits = world.segment_collisions(p0, p1, 0.0, 10.0, 40.0, 40.0)
    assert hits == [(0, "U-block")]
    t, p = np.array([0.0, 10.0]), np.array([[-50, 150, 40.0], [-50, 250, 40.0]])
    near = world.clearance(t, p, np.array([10.0, 10.0])).closest
    assert near is not None and near.obstacle == 0 and near.distance == pytest.approx(50.0)


def test_a_prism_with_a_margin() -> None:
    world = World([prism_spec("U", U_SHAPE, 0, 100, margin=20.0)])
    # inside the notch, 20 from both walls (exactly the margin: allowed), 19.9 (not)
    p0 = np.array([[120, 150, 50], [119.9, 150, 50], [150, 320, 50], [150, 319, 50],
                   [50, 150, 120], [50, 150, 119]])
    p1 = np.array([[120, 250, 50], [119.9, 250, 50], [250, 320, 50], [250, 319, 50],
                   [50, 250, 120], [50, 250, 119]])
    assert world.segments_free_static(p0, p1).tolist() == [True, False, True, False, True,
                                                           False]
    # the exact distance inside the notch is to the nearer wall, never to a part's face
    d, _ = world.static_segment_distances(0, p0[:1], p1[:1])
    assert d[0] == pytest.approx(20.0)
    assert world.points_free(np.array([[150, 150, 50.0], [150, 110, 50.0]])).tolist() == [
        True, False]
