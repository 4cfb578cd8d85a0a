"""Shared helpers for the geometry tests: random poses, FCL ground truth, tolerance bands."""

from __future__ import annotations

import fcl
import numpy as np
import pytest

from traj4d.geometry.primitives import (
    CONE_SIDES,
    ConvexPolytope,
    Cuboid,
    Cylinder,
    Ellipsoid,
    Pyramid,
    fcl_segment,
)

# Near-tangency band, relative to the obstacle's bounding radius: a segment whose
# answer changes when the obstacle shrinks or grows by this much is "near tangent"
# and skipped in the comparisons with FCL (FCL's GJK works to about 1e-6).
REL_TOL = 1e-6


def random_angles(rng: np.random.Generator) -> tuple[float, float, float]:
    return tuple(float(a) for a in rng.uniform(-np.pi, np.pi, 3))


def random_primitive(kind: str, rng: np.random.Generator):
    """A primitive of ``kind`` near the origin with a random pose (all three angles)."""
    phi, theta, psi = random_angles(rng)
    c = rng.uniform(-50, 50, 3)
    if kind == "ellipsoid":
        return Ellipsoid(c, rng.uniform(20, 200, 3), phi, theta, psi)
    if kind == "cuboid":
        return Cuboid(c, rng.uniform(20, 300, 3), phi, theta, psi)
    if kind == "cylinder":
        r = rng.uniform(20, 150)
        return Cylinder(c, r, r, rng.uniform(20, 300), phi, theta)
    if kind == "cone":
        return Cylinder(c, rng.uniform(20, 150), 0.0, rng.uniform(20, 300), phi, theta)
    if kind == "inverted_cone":
        return Cylinder(c, 0.0, rng.uniform(20, 150), rng.uniform(20, 300), phi, theta)
    if kind == "frustum":
        rb, rt = rng.uniform(10, 150, 2)
        return Cylinder(c, rb, rt, rng.uniform(20, 300), phi, theta)
    if kind == "pyramid":
        return Pyramid(c, rng.uniform(20, 300, 2), rng.uniform(20, 300), phi, theta, psi)
    raise ValueError(kind)


def random_segments(prim, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Segments of random length (zero to a few sizes) around ``prim``."""
    box = prim.aabb()
    c = 0.5 * (box[0] + box[1])
    half = 0.5 * (box[1] - box[0]) * 1.4
    p0 = c + rng.uniform(-1, 1, (n, 3)) * half
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    length = np.exp(rng.uniform(np.log(1.0), np.log(3 * half.max()), n))
    length[: n // 50] = 0.0  # some zero-length segments
    return p0, p0 + d * length[:, None]


def shrunk(prim, eps: float):
    """A shape inside ``prim`` whose surface is within about ``eps`` of prim's."""
    if isinstance(prim, Ellipsoid):
        return Ellipsoid(prim.center, np.array(prim.semi_axes) - eps, prim.phi, prim.theta,
                         prim.psi)
    if isinstance(prim, Cuboid):
        return Cuboid(prim.center, np.array(prim.size) - 2 * eps, prim.phi, prim.theta, prim.psi)
    if isinstance(prim, Cylinder):
        # move every surface in by at least eps: caps along the axis, side horizontally
        s = (prim.radius_bottom - prim.radius_top) / prim.height
        side = eps * np.sqrt(1 + s * s)
        base = np.array(prim.base) + eps * prim.axis
        rb = max(prim.radius_bottom - s * eps - side, 0.0)
        rt = max(prim.radius_top + s * eps - side, 0.0)
        return Cylinder(base, max(rb, 1e-12), rt, prim.height - 2 * eps, prim.phi, prim.theta)
    if isinstance(prim, Pyramid):
        poly = prim.as_polytope()
        return ConvexPolytope(poly.anchor, poly.normals, poly.offsets - eps, poly.phi,
                              poly.theta, poly.psi)
    raise TypeError(type(prim))


def grown(prim, eps: float, fcl_form: bool = False):
    """A shape holding ``prim`` (and, with ``fcl_form``, its FCL polygonal form)."""
    if fcl_form and isinstance(prim, Cylinder) and prim.radius_top not in (
        0.0, prim.radius_bottom) and prim.radius_bottom != 0.0:
        k = 1.0 / np.cos(np.pi / CONE_SIDES)
        prim = Cylinder(prim.base, prim.radius_bottom * k, prim.radius_top * k, prim.height,
                        prim.phi, prim.theta)
    return prim.inflated(eps)


def fcl_hits(prim, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """FCL's answer per segment: the segment as a degenerate-triangle BVH."""
    obj = prim.to_fcl()
    out = np.empty(p0.shape[0], bool)
    req = fcl.CollisionRequest()
    for i in range(p0.shape[0]):
        out[i] = fcl.collide(obj, fcl_segment(p0[i], p1[i]), req, fcl.CollisionResult()) > 0
    return out


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
