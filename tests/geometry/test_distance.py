"""Exact point and segment distances (geometry/distance.py, issue 11).

Ground truth and tolerances (``R`` is the obstacle's bounding radius):

* python-fcl, the segment as a BVH of one degenerate triangle (``fcl_segment``)
  with a default ``DistanceRequest``. (A ``Capsule`` of radius 0 is not used:
  FCL runs GJK on its swept-sphere support and was seen 0.5 % off.) For the
  box, the pyramid (``fcl.Convex``) and meshes (triangle-triangle distances)
  FCL is exact up to rounding, so the two must agree to ``1e-9 R``. The
  ellipsoid, cylinder and cone go through GJK, which stops at a relative
  tolerance and reports the distance of a pair of points it found, an upper
  bound: ``fcl - 1e-4 R <= ours <= fcl + 1e-9 R`` (FCL was seen up to 5e-5 R
  above the exact value, confirmed with an extended-precision reference; ours
  never above FCL by more than 1e-15 R).
* The frustum exists in FCL only as a polygon: ``Cylinder.to_fcl`` is the
  circumscribed 64-gon (a superset) and ``to_trimesh`` the inscribed one (a
  subset, as a BVH), so ``fcl(circumscribed) <= ours <= fcl(inscribed)``, the
  latter where the segment stays outside the inscribed solid.
* Collisions: FCL's collision (distance <= 0) must come with ours within the
  tangency band ``1e-6 R`` of 0, and ours == 0 with FCL within the band (a
  segment inside a mesh is at FCL distance > 0 from its surface: there the
  mesh's winding number decides).
* Dense sampling (which catches a wrong ``alpha`` search): ours <= the least of
  2000 sampled point distances, and >= it minus the Lipschitz gap of a refined
  second sampling around the coarse minimum (convex kinds) or of the coarse one
  (meshes).
* Analytic segments at exactly ``m`` (offset tangent planes of surface points)
  give ``m`` to 1e-12 relative.
"""

from __future__ import annotations

from pathlib import Path

import fcl
import numpy as np
import pytest
import trimesh

from traj4d.geometry import distance as dist_mod
from traj4d.geometry.distance import (
    cone_point_distance,
    cone_segment_distance,
    ellipsoid_point_distance,
    ellipsoid_segment_distance,
    mesh_point_distance,
    mesh_segment_distance,
    polytope_point_distance,
    polytope_segment_distance,
)
from traj4d.geometry.frames import rotation
from traj4d.geometry.kernels import cuboid_planes, mesh_contains
from traj4d.geometry.kinds import KINDS
from traj4d.geometry.motion import ObstacleParams
from traj4d.geometry.primitives import (
    Cuboid,
    Cylinder,
    Ellipsoid,
    MeshObstacle,
    Pyramid,
    fcl_segment,
)

from .conftest import REL_TOL, random_angles, random_primitive, random_segments

MESHES = Path(__file__).resolve().parents[2] / "meshes"
SEGMENTS_PER_KIND = 10_000
POSES = 50
GJK_TOL = 1e-4  # FCL's GJK gap, relative to R (see the module docstring)
EXACT_TOL = 1e-9
CONVEX = ["ellipsoid", "flat_ellipsoid", "cuboid", "pyramid", "cylinder", "cone",
          "inverted_cone", "frustum"]
MESH_KINDS = ["mesh_stepped", "torus"]


# -- the obstacles and their distance functions ------------------------------------
class Target:
    """An obstacle with its distance functions, size and FCL forms."""

    def __init__(self, prim):
        self.prim = prim
        if isinstance(prim, MeshObstacle):
            tri = prim.triangles
            self.seg = lambda a, b: mesh_segment_distance(a, b, tri)
            self.pt = lambda p: mesh_point_distance(p, tri)
        else:
            fns, args = _kernel_args(prim)
            self.seg = lambda a, b: fns[0](a, b, *args)
            self.pt = lambda p: fns[1](p, *args)
        self.size = prim.bounding_radius

    def aabb(self) -> np.ndarray:
        return self.prim.aabb()


def _kernel_args(prim):
    if isinstance(prim, Ellipsoid):
        return ((ellipsoid_segment_distance, ellipsoid_point_distance),
                (np.array(prim.center), prim.rot, np.array(prim.semi_axes)))
    if isinstance(prim, Cuboid):
        n, o = cuboid_planes(np.array(prim.size))
        return ((polytope_segment_distance, polytope_point_distance),
                (np.array(prim.center), prim.rot, n, o))
    if isinstance(prim, Pyramid):
        n, o = prim.planes()
        return ((polytope_segment_distance, polytope_point_distance),
                (np.array(prim.base), prim.rot, n, o))
    assert isinstance(prim, Cylinder)
    return ((cone_segment_distance, cone_point_distance),
            (np.array(prim.base), prim.rot, prim.radius_bottom, prim.radius_top, prim.height))


def _rotated_mesh(mesh: trimesh.Trimesh, rng: np.random.Generator, shift) -> MeshObstacle:
    m = mesh.copy()
    tf = np.eye(4)
    tf[:3, :3] = rotation(*random_angles(rng))
    tf[:3, 3] = shift
    m.apply_transform(tf)
    return MeshObstacle(m)


def make_target(kind: str, rng: np.random.Generator) -> Target:
    if kind == "flat_ellipsoid":  # axes ratio 1000:1
        a = rng.uniform(50, 200)
        axes = np.array([a, rng.uniform(0.5, 1.0) * a, a / 1000])
        return Target(Ellipsoid(rng.uniform(-50, 50, 3), rng.permutation(axes),
                                *random_angles(rng)))
    if kind == "mesh_stepped":
        return Target(MeshObstacle(trimesh.load(MESHES / "stepped.stl")))
    if kind == "torus":
        torus = trimesh.creation.torus(100, 30, major_sections=12, minor_sections=6)
        return Target(_rotated_mesh(torus, rng, rng.uniform(-50, 50, 3)))
    return Target(random_primitive(kind, rng))


def fcl_distances(obj: fcl.CollisionObject, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    out = np.empty(p0.shape[0])
    for i in range(p0.shape[0]):
        out[i] = fcl.distance(obj, fcl_segment(p0[i], p1[i]), fcl.DistanceRequest(),
                              fcl.DistanceResult())
    return out


def _bvh(mesh: trimesh.Trimesh) -> fcl.CollisionObject:
    m = fcl.BVHModel()
    m.beginModel(len(mesh.vertices), len(mesh.faces))
    m.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
    m.endModel()
    return fcl.CollisionObject(m, fcl.Transform())


# -- against FCL ---------------------------------------------------------------------
@pytest.mark.parametrize("kind", CONVEX + MESH_KINDS)
def test_segment_distances_agree_with_fcl(kind: str) -> None:
    rng = np.random.default_rng(sum(map(ord, kind)) + 11)
    poses = POSES if kind in CONVEX else 5
    per = SEGMENTS_PER_KIND // poses
    total = collided = 0
    worst_gap = 0.0
    for _ in range(poses):
        tgt = make_target(kind, rng)
        prim, size = tgt.prim, tgt.size
        p0, p1 = random_segments(prim, per, rng)
        ours, alpha = tgt.seg(p0, p1)
        assert np.all((alpha >= 0) & (alpha <= 1))
        assert np.all(ours >= 0)
        band = REL_TOL * size
        theirs = fcl_distances(prim.to_fcl(), p0, p1)
        hit = theirs <= 0
        if kind == "frustum":
            # circumscribed polygon: a superset; it may collide where we are outside
            # by up to its radial error
            poly_err = (1 / np.cos(np.pi / 64) - 1) * max(prim.radius_bottom, prim.radius_top)
            assert np.all(ours[hit] <= poly_err + band)
            free = ~hit
            assert np.all(ours[free] >= theirs[free] - EXACT_TOL * size)
            inner = fcl_distances(_bvh(prim.to_trimesh()), p0, p1)
            outside_inner = ~mesh_contains(p0, np.array(prim.to_trimesh().triangles))
            ok = outside_inner & (inner > 0)
            assert np.all(ours[ok] <= inner[ok] + EXACT_TOL * size)
            assert np.all(theirs[ours == 0] <= band)
        else:
            assert np.all(ours[hit] <= band), (kind, prim)
            free = ~hit
            if kind in MESH_KINDS:
                inside = mesh_contains(p0, prim.triangles)
                # a segment inside the solid is 0 for us, > 0 (to the surface) for FCL
                assert np.all(ours[inside] == 0)
                free &= ~inside
                lo_tol = EXACT_TOL
            else:
                lo_tol = EXACT_TOL if kind in ("cuboid", "pyramid") else GJK_TOL
            gap = theirs[free] - ours[free]
            assert np.all(gap >= -EXACT_TOL * size), (kind, prim, gap.min())
            assert np.all(gap <= lo_tol * size), (kind, prim, gap.max())
            assert np.all(theirs[free][ours[free] == 0] <= band)
            worst_gap = max(worst_gap, float(gap.max(initial=0)) / size)
        # zero-length segments are points
        zero = np.all(p0 == p1, axis=1)
        assert zero.any()
        np.testing.assert_allclose(ours[zero], tgt.pt(p0[zero]), rtol=0, atol=1e-12 * size)
        total += per
        collided += int(hit.sum())
    print(f"{kind}: {total} segments, {collided} colliding, FCL above ours by <= "
          f"{worst_gap:.1e} R")
    assert 0.05 * total < collided < 0.8 * total  # a fair mix of both answers


@pytest.mark.parametrize("kind", CONVEX + MESH_KINDS)
def test_alpha_gives_the_distance(kind: str) -> None:
    """The point at ``alpha`` is at the returned distance."""
    rng = np.random.default_rng(sum(map(ord, kind)) + 3)
    for _ in range(5 if kind in CONVEX else 2):
        tgt = make_target(kind, rng)
        p0, p1 = random_segments(tgt.prim, 2000, rng)
        d, a = tgt.seg(p0, p1)
        at = tgt.pt(p0 + a[:, None] * (p1 - p0))
        np.testing.assert_allclose(at, d, rtol=0, atol=1e-11 * tgt.size)


# -- the ellipsoid's iterative root against extended precision ----------------------
def _reference_ellipsoid_distance(x: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Point-ellipsoid distance by 300 bisections of the Lagrange root in long double."""
    ld = np.longdouble
    x = np.abs(x.astype(ld))
    e2 = e.astype(ld) ** 2
    a = np.sqrt(e2) * x

    def excess(t):
        return ((a / (t[:, None] + e2)) ** 2).sum(1) - 1

    lo = np.zeros(len(x), ld)
    hi = np.where(excess(lo) > 0, np.sqrt((a * a).sum(1)), 0).astype(ld)
    for _ in range(300):
        mid = (lo + hi) / 2
        pos = excess(mid) > 0
        lo, hi = np.where(pos, mid, lo), np.where(pos, hi, mid)
    return np.sqrt(((lo[:, None] * x / (lo[:, None] + e2)) ** 2).sum(1)).astype(float)


@pytest.mark.parametrize("axes", [(100, 60, 30), (100, 100, 0.1), (100, 0.1, 0.1), (5, 5, 5)])
@pytest.mark.parametrize("offset", [0.0, 1e5])
def test_ellipsoid_point_distance_is_exact(axes, offset) -> None:
    """Near the surface (1e-9 .. 1e-1 of the size), far away, on the principal planes
    and axes (zero components), against a long-double reference: 1e-13 R."""
    rng = np.random.default_rng(int(sum(axes)))
    e = np.array(axes, float)
    n = 600
    x = rng.normal(size=(n, 3)) * e * rng.uniform(0.5, 20, (n, 1))
    near = _unit(rng.normal(size=(200, 3))) * e
    near *= 1 + np.exp(rng.uniform(np.log(1e-9), np.log(1e-1), (200, 1)))
    x[:200] = near
    x[np.arange(200, 300), rng.integers(0, 3, 100)] = 0.0  # on principal planes
    x[300:330] *= np.eye(3)[rng.integers(0, 3, 30)]  # on the axes
    rot = rotation(*random_angles(rng))
    center = np.array([offset, -offset, 0.5 * offset])
    pts = x @ rot + center
    got = ellipsoid_point_distance(pts, center, rot, e)
    ref = _reference_ellipsoid_distance((pts - center) @ rot.T, e)
    tol = 1e-13 * e.max() + 4e-16 * offset
    assert np.all(np.abs(got - ref) <= tol), float(np.abs(got - ref).max() / e.max())
    assert np.all(got <= ref + tol)  # never above


# -- against dense sampling ----------------------------------------------------------
@pytest.mark.parametrize("kind", CONVEX + MESH_KINDS)
def test_segment_distance_is_the_sampled_minimum(kind: str) -> None:
    rng = np.random.default_rng(sum(map(ord, kind)) + 5)
    convex = kind in CONVEX
    n_seg, k = (60, 2000) if convex else (12, 2000)
    for _ in range(2):
        tgt = make_target(kind, rng)
        p0, p1 = random_segments(tgt.prim, n_seg, rng)
        p0, p1 = p0[n_seg // 10 :], p1[n_seg // 10 :]  # skip the zero-length ones
        ours, _ = tgt.seg(p0, p1)
        d = p1 - p0
        length = np.linalg.norm(d, axis=1)
        grid = np.linspace(0, 1, k)
        coarse = tgt.pt((p0[:, None, :] + grid[None, :, None] * d[:, None, :]).reshape(-1, 3))
        coarse = coarse.reshape(-1, k)
        tiny = 1e-12 * tgt.size
        assert np.all(ours <= coarse.min(1) + tiny)
        if convex:
            # the minimizer of a convex function lies between the coarse argmin's
            # neighbours: sample that bracket again
            j = coarse.argmin(1)
            lo = grid[np.maximum(j - 1, 0)]
            hi = grid[np.minimum(j + 1, k - 1)]
            fine_a = lo[:, None] + (hi - lo)[:, None] * grid[None, :]
            fine = tgt.pt((p0[:, None, :] + fine_a[..., None] * d[:, None, :]).reshape(-1, 3))
            fine = fine.reshape(-1, k)
            assert np.all(ours <= fine.min(1) + tiny)
            gap = length * (hi - lo) / (k - 1) / 2
            assert np.all(ours >= fine.min(1) - gap - tiny)
            assert gap.max() < 1e-4 * tgt.size
        else:
            gap = length / (k - 1) / 2
            assert np.all(ours >= coarse.min(1) - gap - tiny)


# -- segments at exactly m -------------------------------------------------------------
def _world(prim, local: np.ndarray) -> np.ndarray:
    anchor = np.array(getattr(prim, "center", None) or prim.base)
    return np.asarray(local, float) @ prim.rot + anchor


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _tangent(n: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    t = rng.normal(size=n.shape)
    return _unit(t - (t * n).sum(-1, keepdims=True) * n)


def _offset_segments(y, n, t, m, rng):
    """Segments in the tangent plane at ``y`` offset by ``m`` along the outward unit
    normal ``n`` (a convex body lies behind that plane), centred on ``y + m n``."""
    half = rng.uniform(1, 300, (len(y), 1))
    mid = y + m[:, None] * n
    return mid - half * t, mid + half * t


def _surface_samples(kind: str, prim, rng: np.random.Generator, n: int):
    """Local surface points with outward unit normals and in-plane tangents."""
    if isinstance(prim, Ellipsoid):
        e = np.array(prim.semi_axes)
        y = _unit(rng.normal(size=(n, 3))) * e
        nrm = _unit(y / e**2)
        return y, nrm, _tangent(nrm, rng)
    if isinstance(prim, Cuboid):
        half = 0.5 * np.array(prim.size)
        axis = rng.integers(0, 3, n)
        sign = rng.choice([-1.0, 1.0], n)
        y = rng.uniform(-1, 1, (n, 3)) * half
        nrm = np.zeros((n, 3))
        nrm[np.arange(n), axis] = sign
        y[np.arange(n), axis] = sign * half[axis]
        return y, nrm, _tangent(nrm, rng)
    if isinstance(prim, Pyramid):
        v = prim.local_vertices()
        normals, _ = prim.planes()
        side = rng.integers(0, 4, n)
        w = rng.dirichlet([1, 1, 1], n)
        y = w[:, :1] * v[side] + w[:, 1:2] * v[(side + 1) % 4] + w[:, 2:] * v[4]
        # face (side, side + 1, apex): outward normal = the plane whose offset it meets
        nrm = np.empty((n, 3))
        for i in range(n):
            on = np.abs(normals[1:] @ y[i] - prim.planes()[1][1:])
            nrm[i] = normals[1 + int(on.argmin())]
        return y, nrm, _tangent(nrm, rng)
    assert isinstance(prim, Cylinder)
    rb, rt, L = prim.radius_bottom, prim.radius_top, prim.height
    ang = rng.uniform(0, 2 * np.pi, n)
    radial = np.stack([np.cos(ang), np.sin(ang), np.zeros(n)], 1)
    h = rng.uniform(0.05, 0.95, n) * L
    r = rb + (rt - rb) * h / L
    y = radial * r[:, None] + np.array([0, 0, 1.0]) * h[:, None]
    nrm = _unit(radial * L + np.array([0, 0, 1.0]) * (rb - rt))
    # tangents: along the generatrix or around the axis (both in the tangent plane)
    gen = _unit(radial * (rt - rb) + np.array([0, 0, 1.0]) * L)
    circ = np.stack([-np.sin(ang), np.cos(ang), np.zeros(n)], 1)
    t = np.where(rng.random((n, 1)) < 0.5, gen, circ)
    return y, nrm, t


@pytest.mark.parametrize("kind", ["ellipsoid", "sphere", "flat_ellipsoid", "cuboid", "pyramid",
                                  "cylinder", "cone", "inverted_cone", "frustum"])
@pytest.mark.parametrize("far", [False, True], ids=["near", "huge"])
def test_segments_at_exactly_the_margin(kind: str, far: bool) -> None:
    rng = np.random.default_rng(len(kind) + 100 * far)
    for _ in range(5):
        if kind == "sphere":
            r = rng.uniform(20, 200)
            prim = Ellipsoid(rng.uniform(-50, 50, 3), (r, r, r), *random_angles(rng))
        else:
            prim = make_target(kind, rng).prim
        if far:  # the same shape near 1e5
            shift = np.array([1e5, -1e5, 5e4])
            prim = type(prim)(**{**_fields(prim), _anchor_name(prim):
                                 np.array(getattr(prim, _anchor_name(prim))) + shift})
        tgt = Target(prim)
        y, nrm, t = _surface_samples(kind, prim, rng, 200)
        m = np.exp(rng.uniform(np.log(0.01), np.log(50), 200))
        a, b = _offset_segments(y, nrm, t, m, rng)
        got, alpha = tgt.seg(_world(prim, a), _world(prim, b))
        tol = 1e-9 * tgt.size if far else 1e-12 * np.maximum(m, 1.0)
        err = np.abs(got - m)
        assert np.all(err <= tol), (kind, prim, float((err / tol).max()))
        if isinstance(prim, Ellipsoid) and not far:  # strictly convex: the middle
            np.testing.assert_allclose(alpha, 0.5, atol=1e-6)
        # and touching (m = 0) is 0 up to rounding
        a, b = _offset_segments(y, nrm, t, np.zeros(200), rng)
        got, _ = tgt.seg(_world(prim, a), _world(prim, b))
        assert np.all(got <= (1e-9 if far else 1e-12) * tgt.size)


def _anchor_name(prim) -> str:
    return "center" if hasattr(prim, "center") else "base"


def _fields(prim) -> dict:
    from dataclasses import fields

    return {f.name: getattr(prim, f.name) for f in fields(prim)}


def test_cone_caps_apex_and_axis() -> None:
    """Points on the axis beyond either end, segments across the axis beyond them
    (over an apex the apex is nearest), segments through the apex."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        phi, theta, _ = random_angles(rng)
        base = rng.uniform(-100, 100, 3)
        cone = Cylinder(base, 80, 0, 150, phi, theta)
        inverted = Cylinder(base, 0, 60, 120, phi, theta)
        frustum = Cylinder(base, 90, 40, 100, phi, theta)
        m = np.array([0.0, 1e-6, 0.3, 7.0, 42.0])
        z = np.zeros_like(m)
        for prim in (cone, inverted, frustum):
            tgt = Target(prim)
            L = prim.height
            # points on the axis below the bottom and above the top
            below = _world(prim, np.stack([z, z, -m], 1))
            above = _world(prim, np.stack([z, z, L + m], 1))
            np.testing.assert_allclose(tgt.pt(below), m, atol=1e-12 * L)
            np.testing.assert_allclose(tgt.pt(above), m, atol=1e-12 * L)
            assert np.all(tgt.pt(_world(prim, [[0, 0, 0.5 * L]])) == 0)
            # horizontal segments across the axis above the top and below the bottom
            half = 200.0
            for h in (L + m, -m):
                a = _world(prim, np.stack([z - half, z, h], 1))
                b = _world(prim, np.stack([z + half, z, h], 1))
                got, alpha = tgt.seg(a, b)
                np.testing.assert_allclose(got, m, atol=1e-12 * L)
                if (prim.radius_top == 0 and h[0] > L) or (prim.radius_bottom == 0 and h[0] < 0):
                    np.testing.assert_allclose(alpha, 0.5, atol=1e-9)  # the apex is nearest
        # through the apex from outside to outside: touching only there
        d = np.array([1.0, 0, 0.2])  # flatter than the side (slope 150 / 80)
        a = _world(cone, np.array([[0, 0, 150.0]]) - 100 * d)
        b = _world(cone, np.array([[0, 0, 150.0]]) + 100 * d)
        got, _ = Target(cone).seg(a, b)
        assert got[0] <= 1e-12 * 150
        # along the axis through the apex: inside, exactly 0
        a, b = _world(cone, [[0, 0, 100.0]]), _world(cone, [[0, 0, 300.0]])
        got, alpha = Target(cone).seg(a, b)
        assert got[0] == 0 and Target(cone).pt(a + alpha[0] * (b - a))[0] == 0


def test_segments_inside_or_through_are_zero() -> None:
    rng = np.random.default_rng(8)
    for kind in CONVEX + MESH_KINDS:
        tgt = make_target(kind, rng)
        box = tgt.aabb()
        p0, p1 = random_segments(tgt.prim, 3000, rng)
        d, a = tgt.seg(p0, p1)
        hit = tgt.prim.segments_hit(p0, p1)
        if isinstance(tgt.prim, MeshObstacle):  # conservative: touching within 1e-9 counts
            assert np.all(d[hit] <= 1e-9 * tgt.size), kind
        else:  # the open interior is met: exactly 0
            assert np.all(d[hit] == 0), kind
        at = tgt.pt(p0[hit] + a[hit, None] * (p1 - p0)[hit])
        assert np.all(at <= 1e-12 * tgt.size), kind
        assert np.all(d[~hit] >= 0) and 0.05 < hit.mean() < 0.9
        assert box.shape == (2, 3)


def test_mesh_parallel_faces_exact() -> None:
    """The tower (a 200 x 200 x 800 box as a mesh), rotated: segments parallel to its
    roof and to a wall at m give m; inside the roof's extent and beyond its edge."""
    rng = np.random.default_rng(2)
    tower = trimesh.load(MESHES / "tower.stl")
    for _ in range(3):
        rot = rotation(*random_angles(rng))
        shift = rng.uniform(-100, 100, 3)
        obst = _rotated_like(tower, rot, shift)
        m = np.exp(rng.uniform(np.log(0.01), np.log(50), 100))
        xy = rng.uniform(-90, 90, (100, 2))
        t = _unit(np.concatenate([rng.normal(size=(100, 2)), np.zeros((100, 1))], 1))
        roof = np.concatenate([xy, (800 + m)[:, None]], 1)
        wall = np.stack([100 + m, xy[:, 0], rng.uniform(10, 790, 100)], 1)
        t_wall = _unit(np.concatenate([np.zeros((100, 1)), rng.normal(size=(100, 2))], 1))
        for mid, tt in ((roof, t), (wall, t_wall)):
            half = rng.uniform(1, 50, (100, 1))
            a = (mid - half * tt) @ rot + shift
            b = (mid + half * tt) @ rot + shift
            got, _ = mesh_segment_distance(a, b, obst.triangles)
            assert np.all(np.abs(got - m) <= 1e-12 * np.maximum(m, 1))
        # beyond the roof's edge: the edge is nearest
        a = np.array([[110.0, -300, 810], [110.0, 300, 810]]) @ rot + shift
        got, _ = mesh_segment_distance(a[:1], a[1:], obst.triangles)
        np.testing.assert_allclose(got, np.hypot(10, 10), rtol=1e-12)


def _rotated_like(mesh, rot, shift) -> MeshObstacle:
    m = mesh.copy()
    tf = np.eye(4)
    tf[:3, :3] = rot.T
    tf[:3, 3] = shift
    m.apply_transform(tf)
    return MeshObstacle(m)


def test_box_edges_parallel_and_nearly_parallel() -> None:
    """Segments along a box edge, offset diagonally by m: parallel (exact m) and
    tilted by 1e-12 .. 1e-4 rad (against a golden-section search of the closed-form
    point distance)."""
    rng = np.random.default_rng(6)
    box = Cuboid((10, 20, 30), (200, 100, 50), *random_angles(rng))
    tgt = Target(box)
    m = np.array([0.0, 1e-9, 1e-3, 0.5, 12.0])
    diag = _unit(np.array([0.0, 1.0, 1.0]))
    edge = np.array([0.0, 50.0, 25.0])
    for length in (50.0, 400.0):  # within the edge, and beyond both ends
        mid = edge + m[:, None] * diag
        a = mid - [length / 2, 0, 0]
        b = mid + [length / 2, 0, 0]
        got, _ = tgt.seg(_world(box, a), _world(box, b))
        np.testing.assert_allclose(got, m, rtol=0, atol=1e-12 * 100)
    for tilt in (1e-12, 1e-8, 1e-4):
        u = np.array([1.0, tilt, -tilt * 0.5])
        mid = edge + m[:, None] * diag
        a, b = _world(box, mid - 150 * u), _world(box, mid + 150 * u)
        got, _ = tgt.seg(a, b)
        ref = _golden(tgt.pt, a, b)
        assert np.all(got <= ref + 1e-12 * 100)
        assert np.all(got >= ref - 1e-10 * 100)


def _golden(pt, a, b, iters: int = 120) -> np.ndarray:
    g = (np.sqrt(5) - 1) / 2
    lo, hi = np.zeros(len(a)), np.ones(len(a))

    def f(s):
        return pt(a + s[:, None] * (b - a))

    for _ in range(iters):
        c, d = hi - g * (hi - lo), lo + g * (hi - lo)
        left = f(c) < f(d)
        hi, lo = np.where(left, d, hi), np.where(left, lo, c)
    return np.minimum.reduce([f(np.zeros(len(a))), f(np.ones(len(a))), f(0.5 * (lo + hi))])


# -- conventions ---------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["ellipsoid", "cuboid", "pyramid", "frustum", "cone"])
def test_per_row_parameters_match_one_at_a_time(kind: str) -> None:
    rng = np.random.default_rng(len(kind))
    prims = [make_target(kind, rng).prim for _ in range(6)]
    segs = [random_segments(p, 50, rng) for p in prims]
    p0 = np.concatenate([s[0] for s in segs])
    p1 = np.concatenate([s[1] for s in segs])
    fns, _ = _kernel_args(prims[0])
    rows = [_kernel_args(p)[1] for p in prims]
    per_row = []
    for j in range(len(rows[0])):
        per_row.append(np.concatenate([np.broadcast_to(np.asarray(r[j], float)[None],
                                                       (50,) + np.shape(r[j])) for r in rows]))
    d, a = fns[0](p0, p1, *per_row)
    pd = fns[1](p0, *per_row)
    for i, r in enumerate(rows):
        sl = slice(50 * i, 50 * (i + 1))
        di, ai = fns[0](p0[sl], p1[sl], *r)
        np.testing.assert_allclose(d[sl], di, rtol=0, atol=1e-12 * prims[i].bounding_radius)
        np.testing.assert_allclose(pd[sl], fns[1](p0[sl], *r), rtol=0, atol=1e-12 * 300)
        pa = fns[1](p0[sl] + a[sl, None] * (p1 - p0)[sl], *r)
        np.testing.assert_allclose(pa, d[sl], rtol=0, atol=1e-11 * prims[i].bounding_radius)


def _params_row(prim) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(anchor, dims, angles)`` of a primitive as :mod:`.kinds` reads them."""
    if isinstance(prim, Ellipsoid):
        return np.array(prim.center), np.array(prim.semi_axes), np.array(
            [prim.phi, prim.theta, prim.psi])
    if isinstance(prim, Cuboid):
        return np.array(prim.center), np.array(prim.size), np.array(
            [prim.phi, prim.theta, prim.psi])
    if isinstance(prim, Pyramid):
        return np.array(prim.base), np.array([*prim.base_size, prim.height]), np.array(
            [prim.phi, prim.theta, prim.psi])
    return np.array(prim.base), np.array([prim.radius_bottom, prim.radius_top, prim.height]), \
        np.array([prim.phi, prim.theta, 0.0])


@pytest.mark.parametrize("kind", ["ellipsoid", "cuboid", "pyramid", "cylinder"])
def test_kind_tables_take_the_kinds_kernel_arguments(kind: str) -> None:
    """``KINDS[kind].segment_distance(p0, p1, *KINDS[kind].args(params))``: one obstacle per
    row (a moving obstacle at many times), as the world calls the hit kernels."""
    rng = np.random.default_rng(len(kind) + 40)
    src = {"cylinder": "frustum"}.get(kind, kind)
    prims = [make_target(src, rng).prim for _ in range(4)]
    segs = [random_segments(p, 40, rng) for p in prims]
    p0 = np.concatenate([s[0] for s in segs])
    p1 = np.concatenate([s[1] for s in segs])
    cols = [np.repeat(np.stack([_params_row(p)[j] for p in prims]), 40, axis=0)
            for j in range(3)]
    args = KINDS[kind].args(ObstacleParams(*cols))
    d, a = KINDS[kind].segment_distance(p0, p1, *args)
    pd = KINDS[kind].point_distance(p0, *args)
    for i, prim in enumerate(prims):
        sl = slice(40 * i, 40 * (i + 1))
        tgt = Target(prim)
        di, _ = tgt.seg(p0[sl], p1[sl])
        np.testing.assert_allclose(d[sl], di, rtol=0, atol=1e-11 * tgt.size)
        np.testing.assert_allclose(pd[sl], tgt.pt(p0[sl]), rtol=0, atol=1e-11 * tgt.size)
        at = tgt.pt(p0[sl] + a[sl, None] * (p1 - p0)[sl])
        np.testing.assert_allclose(at, d[sl], rtol=0, atol=1e-11 * tgt.size)


def test_chunking_does_not_change_results(monkeypatch) -> None:
    """The mesh distances split rows into chunks of ``_CHUNK_ELEMS`` pairs (the numpy
    references' row chunks are held in test_distance_kernels.py)."""
    rng = np.random.default_rng(1)
    tgt = make_target("torus", rng)
    p0, p1 = random_segments(tgt.prim, 500, rng)
    d, a = tgt.seg(p0, p1)
    pts = tgt.pt(p0)
    monkeypatch.setattr(dist_mod, "_CHUNK_ELEMS", 1000)
    d2, a2 = tgt.seg(p0, p1)
    assert np.array_equal(d, d2) and np.array_equal(a, a2)
    assert np.array_equal(pts, tgt.pt(p0))


def test_empty_and_degenerate_input_without_warnings() -> None:
    rng = np.random.default_rng(0)
    with np.errstate(all="raise"):
        for kind in CONVEX + ["mesh_stepped"]:
            tgt = make_target(kind, rng)
            z = np.zeros((0, 3))
            d, a = tgt.seg(z, z)
            assert d.shape == a.shape == (0,) and tgt.pt(z).shape == (0,)
            # the anchor itself (centre, cone base centre: on the axis), zero-length
            c = np.array(getattr(tgt.prim, "center", None) or getattr(tgt.prim, "base", None)
                         or [0.0, 0.0, 0.0])[None]
            far = c + 1e4
            pts = np.concatenate([c, far])
            d, a = tgt.seg(pts, pts)
            assert np.all(np.isfinite(d)) and np.all((a >= 0) & (a <= 1))
            np.testing.assert_allclose(d, tgt.pt(pts))
            # segments along the local axes through the anchor
            prim = tgt.prim
            if not isinstance(prim, MeshObstacle):
                ax = _world(prim, np.eye(3) * 500)
                d, _ = tgt.seg(np.repeat(c, 3, 0), ax)
                assert np.all(np.isfinite(d))
