"""Geometric edge cases of the exact segment tests (touching is outside, PAPER-NOTES 13)."""

from __future__ import annotations

import fcl
import numpy as np
import pytest

from traj4d.geometry.frames import rotation
from traj4d.geometry.primitives import Cuboid, Cylinder, Ellipsoid, Pyramid

D = np.pi / 180


def hits(prim, *segs) -> list[bool]:
    p0 = np.array([s[0] for s in segs], float)
    p1 = np.array([s[1] for s in segs], float)
    return prim.segments_hit(p0, p1).tolist()


SPHERE = Ellipsoid((0, 0, 0), (100, 100, 100))
BOX = Cuboid((0, 0, 0), (200, 100, 50))
CYL = Cylinder((0, 0, 0), 100, 100, 200)
CONE = Cylinder((0, 0, 0), 100, 0, 200)
PYR = Pyramid((0, 0, 0), (200, 200), 100)


def test_tangent_segments_miss() -> None:
    assert hits(SPHERE, ((-200, 100, 0), (200, 100, 0)), ((-200, 0, 100), (200, 0, 100))) == [
        False, False]
    assert hits(SPHERE, ((-200, 99.999, 0), (200, 99.999, 0))) == [True]
    assert hits(CYL, ((100, -200, 50), (100, 200, 50)), ((99.99, -200, 50), (99.99, 200, 50))
                ) == [False, True]
    # cone side: the generatrix through (100, 0, 0) and the apex (0, 0, 200)
    assert hits(CONE, ((100, 0, 0), (0, 0, 200)), ((50, 0, 100), (-50, 0, 100))) == [False, True]
    # pyramid side plane: the edge-to-apex line and a segment lying in a side face
    assert hits(PYR, ((100, 100, 0), (0, 0, 100)), ((100, -50, 0), (0, 0, 100))) == [False, False]


def test_segment_along_cuboid_face_and_edge() -> None:
    assert hits(BOX, ((-300, 0, 25), (300, 0, 25)),  # in the top face plane, across it
                ((-100, -50, 0), (100, -50, 0)),  # in a side face
                ((-100, 50, 25), (100, 50, 25)),  # along an edge
                ((-300, 0, 24.999), (300, 0, 24.999))) == [False, False, False, True]


def test_segments_starting_or_ending_on_the_surface() -> None:
    assert hits(SPHERE, ((100, 0, 0), (300, 0, 0)), ((300, 0, 0), (100, 0, 0)),
                ((100, 0, 0), (50, 0, 0))) == [False, False, True]
    assert hits(BOX, ((100, 0, 0), (200, 0, 0)), ((100, 0, 0), (90, 0, 0))) == [False, True]
    assert hits(CYL, ((0, 0, 0), (0, 0, -50)), ((0, 0, 0), (0, 0, 50)),
                ((0, 0, 200), (0, 0, 300)), ((0, 0, 200), (0, 0, 150))) == [
        False, True, False, True]
    assert hits(CONE, ((0, 0, 200), (0, 0, 300)), ((0, 0, 200), (0, 0, 100))) == [False, True]
    assert hits(PYR, ((0, 0, 100), (0, 0, 150)), ((0, 0, 100), (0, 0, 50)),
                ((0, 0, 0), (0, 0, -10))) == [False, True, False]


@pytest.mark.parametrize("prim", [SPHERE, BOX, CYL, CONE, PYR], ids=lambda p: type(p).__name__)
def test_zero_length_segments(prim) -> None:
    inside = (0, 0, 10)
    on_surface = {Ellipsoid: (100, 0, 0), Cuboid: (100, 0, 0), Cylinder: (0, 0, 0),
                  Pyramid: (0, 0, 0)}[type(prim)]
    outside = (500, 500, 500)
    got = hits(prim, (inside, inside), (on_surface, on_surface), (outside, outside))
    assert got == [True, False, False]
    assert prim.contains(np.array([inside, on_surface, outside], float)).tolist() == got


def test_vertical_segments() -> None:
    assert hits(SPHERE, ((99, 0, -200), (99, 0, 200)), ((100, 0, -200), (100, 0, 200))) == [
        True, False]
    assert hits(CYL, ((0, 0, -10), (0, 0, 300)), ((0, 0, 210), (0, 0, 300)),
                ((0, 0, -100), (0, 0, -1))) == [True, False, False]
    assert hits(CONE, ((0, 0, 201), (0, 0, 300)), ((0.4, 0, 250), (0.4, 0, 199))) == [False, True]
    assert hits(BOX, ((0, 0, 26), (0, 0, 100)), ((99, 49, -100), (99, 49, 100))) == [False, True]
    assert hits(PYR, ((99, 0, -1), (99, 0, 1)), ((99.5, 0, 1), (99.5, 0, 3))) == [True, False]


def test_obstacle_smaller_than_a_grid_cell() -> None:
    # a 50 ft sphere midway between grid points 333 ft apart: both ends are free,
    # the segment through it is not
    ball = Ellipsoid((166.7, 0, 250), (25, 25, 25))
    a, b = np.array([[0.0, 0, 250]]), np.array([[333.3, 0, 250]])
    assert ball.contains(np.vstack([a, b])).tolist() == [False, False]
    assert ball.segments_hit(a, b).tolist() == [True]


def test_wall_thinner_than_a_grid_cell() -> None:
    wall = Cuboid((150, 0, 250), (1, 1000, 500), psi=20 * D)
    a, b = np.array([[0.0, 0, 250]]), np.array([[333.3, 0, 250]])
    assert wall.contains(np.vstack([a, b])).tolist() == [False, False]
    assert wall.segments_hit(a, b).tolist() == [True]


def test_cone_with_zero_top_radius() -> None:
    assert isinstance(CONE.fcl_geometry()[0], fcl.Cone)
    assert isinstance(CYL.fcl_geometry()[0], fcl.Cylinder)
    assert isinstance(Cylinder((0, 0, 0), 100, 50, 200).fcl_geometry()[0], fcl.Convex)
    assert hits(CONE, ((-50, 0, 200.5), (50, 0, 200.5)),  # just above the apex
                ((-50, 0, 199), (50, 0, 199)),  # just below it: crosses the axis
                ((0.6, -50, 199), (0.6, 50, 199))  # radius at 199 is 0.5: misses
                ) == [False, True, False]
    inverted = Cylinder((0, 0, 0), 0, 100, 200)  # apex at the bottom
    assert hits(inverted, ((-50, 0, 1), (50, 0, 1)), ((0.6, -50, 1), (0.6, 50, 1))) == [
        True, False]


def _world(prim, local):
    """World points of principal-frame points ``local`` (p = c + R.T X)."""
    anchor = np.array(getattr(prim, "center", None) or prim.base)
    return np.asarray(local, float) @ prim.rot + anchor


@pytest.mark.parametrize("angles", [(30, 40, 50), (-70, 10, 135), (90, -45, 200)])
def test_rotations_in_all_three_angles(angles) -> None:
    phi, theta, psi = (a * D for a in angles)
    box = Cuboid((100, -50, 300), (200, 100, 50), phi, theta, psi)
    ell = Ellipsoid((100, -50, 300), (200, 100, 50), phi, theta, psi)
    pyr = Pyramid((100, -50, 300), (200, 100), 80, phi, theta, psi)
    cyl = Cylinder((100, -50, 300), 60, 30, 120, phi, theta)
    assert np.allclose(box.rot, rotation(phi, theta, psi))
    # along the local X axis: hit; offset along local Y / H just past the surface: miss
    for prim, out in ((box, [[0, 50.01, 0], [0, 0, 25.01]]), (ell, [[0, 100.01, 0],
                                                                    [0, 0, 50.01]])):
        seg = _world(prim, [[-300, 0, 0], [300, 0, 0]])
        assert prim.segments_hit(seg[:1], seg[1:]).tolist() == [True]
        for o in out:
            s = _world(prim, np.array([[-300, 0, 0], [300, 0, 0]]) + o)
            assert prim.segments_hit(s[:1], s[1:]).tolist() == [False]
        inner = [o[0], o[1] * 0.99, o[2] * 0.99]
        s = _world(prim, np.array([[-300, 0, 0], [300, 0, 0]]) + inner)
        assert prim.segments_hit(s[:1], s[1:]).tolist() == [True]
    # pyramid: a local-X segment at H = 40 (half height) has half-width 50 there
    s = _world(pyr, [[-200, 0, 40], [200, 0, 40]])
    assert pyr.segments_hit(s[:1], s[1:]).tolist() == [True]
    s = _world(pyr, [[-200, 25.1, 40], [200, 25.1, 40]])  # |Y| limit at H=40 is 25
    assert pyr.segments_hit(s[:1], s[1:]).tolist() == [False]
    # cylinder: the local axis
    s = _world(cyl, [[0, 0, -10], [0, 0, 130]])
    assert cyl.segments_hit(s[:1], s[1:]).tolist() == [True]
    s = _world(cyl, [[45.1, -100, 60], [45.1, 100, 60]])  # radius 45 at mid height
    assert cyl.segments_hit(s[:1], s[1:]).tolist() == [False]


def test_no_nan_warnings_on_degenerate_input() -> None:
    pts = np.zeros((4, 3))
    with np.errstate(all="raise"):
        for prim in (SPHERE, BOX, CYL, CONE, PYR):
            prim.segments_hit(pts, pts)
            prim.contains(pts)
