"""Obstacle primitives (paper section V.A): parameters plus derived forms.

Each primitive is a frozen dataclass of its paper parameters (angles in radians)
with exact vectorized tests (``contains``, ``segments_hit``; open interiors,
PAPER-NOTES 13), a grown superset (``inflated``), an axis-aligned box, a
bounding radius about its anchor, and its FCL and trimesh forms. The hot-path
work is done by the functions of :mod:`.kernels` (re-exported here), which take
per-row parameter arrays so moving obstacles can use them at many times.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import fcl
import numpy as np

from .frames import rotation
from .kernels import (
    cone_contains,
    cone_inflate,
    cone_segments_hit,
    cuboid_planes,
    ellipsoid_contains,
    ellipsoid_inflate,
    ellipsoid_segments_hit,
    mesh_contains,
    mesh_segments_hit,
    polytope_contains,
    polytope_segments_hit,
    pyramid_planes,
)

if TYPE_CHECKING:  # trimesh is imported when a mesh form is first needed
    import trimesh

__all__ = [
    "Ellipsoid",
    "Cuboid",
    "Cylinder",
    "Pyramid",
    "ConvexPolytope",
    "MeshObstacle",
    "Primitive",
    "ellipsoid_segments_hit",
    "ellipsoid_contains",
    "polytope_segments_hit",
    "polytope_contains",
    "cuboid_segments_hit",
    "pyramid_segments_hit",
    "cone_segments_hit",
    "cone_contains",
    "fcl_segment",
    "fcl_transform",
    "CONE_SIDES",
]

CONE_SIDES = 64  # sides of the polygonal frustum used for a truncated cone in FCL


def cuboid_segments_hit(p0, p1, center, rot, size) -> np.ndarray:
    """Eq. 7 for segments: ``(n,) bool``; ``size`` full edges ``(3,)`` or ``(n, 3)``."""
    normals, offsets = cuboid_planes(size)
    return polytope_segments_hit(p0, p1, center, rot, normals, offsets)


def pyramid_segments_hit(p0, p1, base, rot, a, b, height) -> np.ndarray:
    """Eq. 10-12 for segments: ``(n,) bool``; base edges ``a, b`` (full), ``height``."""
    normals, offsets = pyramid_planes(a, b, height)
    return polytope_segments_hit(p0, p1, base, rot, normals, offsets)


def _vec3(v: Any, name: str) -> tuple[float, float, float]:
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return (float(a[0]), float(a[1]), float(a[2]))


def _positive(v: float, name: str, allow_zero: bool = False) -> float:
    v = float(v)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {v!r}")
    return v


def fcl_transform(rot: np.ndarray, anchor: np.ndarray) -> fcl.Transform:
    """FCL pose of a shape whose principal frame is ``X = rot @ (p - anchor)``."""
    return fcl.Transform(np.ascontiguousarray(np.asarray(rot, float).T),
                         np.asarray(anchor, float))


def fcl_segment(p0: np.ndarray, p1: np.ndarray) -> fcl.CollisionObject:
    """A segment for FCL: a BVH of one degenerate triangle ``(p0, p1, p1)``."""
    m = fcl.BVHModel()
    m.beginModel(3, 1)
    m.addSubModel(np.array([p0, p1, p1], float), np.array([[0, 1, 2]], np.int32))
    m.endModel()
    return fcl.CollisionObject(m, fcl.Transform())


def _fcl_convex(vertices: np.ndarray, faces: list[list[int]]) -> fcl.Convex:
    flat: list[int] = []
    for f in faces:
        flat.append(len(f))
        flat.extend(int(i) for i in f)
    return fcl.Convex(np.ascontiguousarray(vertices, float), len(faces), np.array(flat, np.int32))


def _homogeneous(rot: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rot.T
    m[:3, 3] = anchor
    return m


def _to_world(rot: np.ndarray, anchor, local: np.ndarray) -> np.ndarray:
    return np.asarray(local, float) @ rot + np.asarray(anchor, float)


class _Rigid:
    """Shared pieces of the analytic primitives (anchor + orientation)."""

    __slots__ = ()
    phi: float
    theta: float

    def _hull_points(self) -> np.ndarray:
        """``(n, 3)`` world points whose convex hull holds the shape."""
        raise NotImplementedError

    def fcl_geometry(self) -> tuple[Any, fcl.Transform]:
        """The FCL geometry and its transform."""
        raise NotImplementedError

    @property
    def rot(self) -> np.ndarray:
        """``(3, 3)`` world -> principal rotation (eq. 2, 8)."""
        return rotation(self.phi, self.theta, getattr(self, "psi", 0.0))

    def aabb(self) -> np.ndarray:
        """``(2, 3)`` [min, max] corners of a box holding the shape."""
        v = self._hull_points()
        return np.stack([v.min(0), v.max(0)])

    def to_fcl(self) -> fcl.CollisionObject:
        """The FCL collision object (see :meth:`fcl_geometry`)."""
        geom, tf = self.fcl_geometry()
        return fcl.CollisionObject(geom, tf)


@dataclass(frozen=True, slots=True)
class Ellipsoid(_Rigid):
    """Eq. 2-6: centre, semi-axes ``(a, b, c)`` and orientation (radians)."""

    center: tuple[float, float, float]
    semi_axes: tuple[float, float, float]
    phi: float = 0.0
    theta: float = 0.0
    psi: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(self.center, "center"))
        axes = _vec3(self.semi_axes, "semi_axes")
        for i, a in enumerate(axes):
            _positive(a, f"semi_axes[{i}]")
        object.__setattr__(self, "semi_axes", axes)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """``(n, 3)`` points -> ``(n,) bool`` strictly inside (eq. 6 negated)."""
        return ellipsoid_contains(np.atleast_2d(points), np.array(self.center), self.rot,
                                  np.array(self.semi_axes))

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """``(n, 3), (n, 3) -> (n,) bool``: some point strictly inside (eq. 16-17)."""
        return ellipsoid_segments_hit(np.atleast_2d(p0), np.atleast_2d(p1),
                                      np.array(self.center), self.rot, np.array(self.semi_axes))

    def inflated(self, delta: float) -> Ellipsoid:
        """Semi-axes scaled by ``1 + delta / min axis``: holds the shape plus a ball."""
        axes = ellipsoid_inflate(np.array(self.semi_axes), delta)
        return Ellipsoid(self.center, tuple(axes), self.phi, self.theta, self.psi)

    @property
    def bounding_radius(self) -> float:
        return float(max(self.semi_axes))

    def aabb(self) -> np.ndarray:
        half = np.sqrt(((self.rot * np.array(self.semi_axes)[:, None]) ** 2).sum(0))
        c = np.array(self.center)
        return np.stack([c - half, c + half])

    def _hull_points(self) -> np.ndarray:
        return self.aabb()

    def fcl_geometry(self):
        return fcl.Ellipsoid(*self.semi_axes), fcl_transform(self.rot, self.center)

    def to_trimesh(self, subdivisions: int = 3) -> trimesh.Trimesh:
        """An icosphere scaled to the semi-axes (vertices on the surface)."""
        import trimesh

        s = trimesh.creation.icosphere(subdivisions=subdivisions)
        v = s.vertices * np.array(self.semi_axes)
        return trimesh.Trimesh(_to_world(self.rot, self.center, v), s.faces, process=False)


@dataclass(frozen=True, slots=True)
class ConvexPolytope(_Rigid):
    """``{X : normals @ X < offsets}`` in a principal frame at ``anchor`` (eq. 22-25).

    The grown form of a pyramid; ``normals`` ``(m, 3)`` outward unit vectors.
    """

    anchor: tuple[float, float, float]
    normals: np.ndarray
    offsets: np.ndarray
    phi: float = 0.0
    theta: float = 0.0
    psi: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "anchor", _vec3(self.anchor, "anchor"))
        n = np.array(self.normals, float).reshape(-1, 3)
        o = np.array(self.offsets, float).reshape(-1)
        n.setflags(write=False)
        o.setflags(write=False)
        object.__setattr__(self, "normals", n)
        object.__setattr__(self, "offsets", o)

    def contains(self, points: np.ndarray) -> np.ndarray:
        return polytope_contains(np.atleast_2d(points), np.array(self.anchor), self.rot,
                                 self.normals, self.offsets)

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        return polytope_segments_hit(np.atleast_2d(p0), np.atleast_2d(p1),
                                     np.array(self.anchor), self.rot, self.normals, self.offsets)

    def inflated(self, delta: float) -> ConvexPolytope:
        """Every plane moved out by ``delta`` (unit normals)."""
        scale = np.linalg.norm(self.normals, axis=1)
        return ConvexPolytope(self.anchor, self.normals, self.offsets + delta * scale,
                              self.phi, self.theta, self.psi)

    def local_vertices(self) -> tuple[np.ndarray, list[list[int]]]:
        """Vertices ``(k, 3)`` in the principal frame and outward-ordered faces."""
        return _polytope_vertices(self.normals, self.offsets)

    @property
    def bounding_radius(self) -> float:
        v, _ = self.local_vertices()
        return float(np.linalg.norm(v, axis=1).max())

    def _hull_points(self) -> np.ndarray:
        return _to_world(self.rot, self.anchor, self.local_vertices()[0])

    def fcl_geometry(self):
        v, faces = self.local_vertices()
        return _fcl_convex(v, faces), fcl_transform(self.rot, self.anchor)

    def to_trimesh(self) -> trimesh.Trimesh:
        import trimesh

        v, faces = self.local_vertices()
        return trimesh.Trimesh(_to_world(self.rot, self.anchor, v), _fan(faces), process=False)


def _polytope_vertices(normals: np.ndarray, offsets: np.ndarray):
    """Vertices of a bounded ``{N X <= b}`` by plane triples, faces ordered outward."""
    m = normals.shape[0]
    pts = []
    scale = float(np.abs(offsets).max()) + 1.0
    for i in range(m):
        for j in range(i + 1, m):
            for k in range(j + 1, m):
                a = normals[[i, j, k]]
                if abs(np.linalg.det(a)) < 1e-12:
                    continue
                x = np.linalg.solve(a, offsets[[i, j, k]])
                if np.all(normals @ x <= offsets + 1e-9 * scale):
                    pts.append(x)
    v = np.array(pts)
    # merge duplicates (several triples can meet at one vertex, e.g. a pyramid apex)
    uniq: list[np.ndarray] = []
    for p in v:
        if not any(np.linalg.norm(p - q) <= 1e-9 * scale for q in uniq):
            uniq.append(p)
    v = np.array(uniq)
    faces = []
    for i in range(m):
        on = np.nonzero(np.abs(v @ normals[i] - offsets[i]) <= 1e-9 * scale)[0]
        if on.size < 3:
            continue
        c = v[on].mean(0)
        n = normals[i]
        u = v[on[0]] - c
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        ang = np.arctan2((v[on] - c) @ w, (v[on] - c) @ u)
        faces.append([int(x) for x in on[np.argsort(ang)]])  # counter-clockwise about n
    return v, faces


def _fan(faces: list[list[int]]) -> np.ndarray:
    tris = [[f[0], f[i], f[i + 1]] for f in faces for i in range(1, len(f) - 1)]
    return np.array(tris, dtype=np.int64)


@dataclass(frozen=True, slots=True)
class Cuboid(_Rigid):
    """Eq. 7: centre, full edges ``(a, b, c)`` and orientation (radians)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    phi: float = 0.0
    theta: float = 0.0
    psi: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(self.center, "center"))
        size = _vec3(self.size, "size")
        for i, a in enumerate(size):
            _positive(a, f"size[{i}]")
        object.__setattr__(self, "size", size)

    def contains(self, points: np.ndarray) -> np.ndarray:
        n, o = cuboid_planes(np.array(self.size))
        return polytope_contains(np.atleast_2d(points), np.array(self.center), self.rot, n, o)

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        return cuboid_segments_hit(np.atleast_2d(p0), np.atleast_2d(p1), np.array(self.center),
                                   self.rot, np.array(self.size))

    def inflated(self, delta: float) -> Cuboid:
        """Edges grown by ``2 delta``: the box of the shape plus a ball."""
        return Cuboid(self.center, tuple(np.array(self.size) + 2.0 * delta), self.phi,
                      self.theta, self.psi)

    @property
    def bounding_radius(self) -> float:
        return float(0.5 * np.linalg.norm(self.size))

    def _corners(self) -> np.ndarray:
        s = 0.5 * np.array(self.size)
        g = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
        return g * s

    def _hull_points(self) -> np.ndarray:
        return _to_world(self.rot, self.center, self._corners())

    def fcl_geometry(self):
        return fcl.Box(*self.size), fcl_transform(self.rot, self.center)

    def to_trimesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.box(extents=self.size,
                                    transform=_homogeneous(self.rot, np.array(self.center)))


@dataclass(frozen=True, slots=True)
class Cylinder(_Rigid):
    """Eq. 8-9: a truncated cone; base centre, radii, height, ``phi`` and ``theta``.

    ``radius_top`` (or ``radius_bottom``) may be 0: a cone.
    """

    base: tuple[float, float, float]
    radius_bottom: float
    radius_top: float
    height: float
    phi: float = 0.0
    theta: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", _vec3(self.base, "base"))
        object.__setattr__(self, "radius_bottom",
                           _positive(self.radius_bottom, "radius_bottom", True))
        object.__setattr__(self, "radius_top", _positive(self.radius_top, "radius_top", True))
        object.__setattr__(self, "height", _positive(self.height, "height"))
        if self.radius_bottom == 0 and self.radius_top == 0:
            raise ValueError("radius_bottom and radius_top cannot both be 0")

    @property
    def psi(self) -> float:
        return 0.0

    @property
    def axis(self) -> np.ndarray:
        """``(3,)`` unit axis (base to top) in world coordinates."""
        return self.rot[2].copy()

    def _args(self):
        return np.array(self.base), self.rot, self.radius_bottom, self.radius_top, self.height

    def contains(self, points: np.ndarray) -> np.ndarray:
        return cone_contains(np.atleast_2d(points), *self._args())

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """Eq. 18-21 with both caps: ``(n,) bool``."""
        return cone_segments_hit(np.atleast_2d(p0), np.atleast_2d(p1), *self._args())

    def inflated(self, delta: float) -> Cylinder:
        """Side out by ``delta sqrt(1 + s^2)``, both caps out by ``delta``."""
        b, rb, rt, L = cone_inflate(np.array(self.base), self.axis, self.radius_bottom,
                                    self.radius_top, self.height, delta)
        return Cylinder(tuple(b), float(rb), float(rt), float(L), self.phi, self.theta)

    @property
    def bounding_radius(self) -> float:
        return float(max(self.radius_bottom, np.hypot(self.radius_top, self.height)))

    def aabb(self) -> np.ndarray:
        n = self.axis
        ext = np.sqrt(np.clip(1.0 - n * n, 0.0, None))
        b = np.array(self.base)
        t = b + self.height * n
        lo = np.minimum(b - self.radius_bottom * ext, t - self.radius_top * ext)
        hi = np.maximum(b + self.radius_bottom * ext, t + self.radius_top * ext)
        return np.stack([lo, hi])

    def _hull_points(self) -> np.ndarray:
        return self.aabb()

    def _frustum_local(self, sides: int, circumscribed: bool):
        k = 1.0 / np.cos(np.pi / sides) if circumscribed else 1.0
        ang = 2 * np.pi * np.arange(sides) / sides
        ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(sides)], 1)
        verts: list[Any] = []  # rings (arrays) and apex points (lists)
        faces: list[list[int]] = []
        rb, rt, L = self.radius_bottom * k, self.radius_top * k, self.height
        if rb > 0:
            verts.extend(ring * rb)
        else:
            verts.append([0.0, 0.0, 0.0])
        off = len(verts)
        if rt > 0:
            verts.extend(ring * rt + [0.0, 0.0, L])
        else:
            verts.append([0.0, 0.0, L])
        nb, nt = off, len(verts) - off
        if nb > 1:
            faces.append(list(range(nb - 1, -1, -1)))  # bottom, outward -H
        if nt > 1:
            faces.append(list(range(off, off + nt)))  # top, outward +H
        for i in range(sides):
            j = (i + 1) % sides
            bi, bj = (i, j) if nb > 1 else (0, 0)
            ti, tj = (off + i, off + j) if nt > 1 else (off, off)
            f = [bi, bj, tj, ti]
            dedup = [x for n_, x in enumerate(f) if x not in f[:n_]]
            faces.append(dedup)
        return np.array(verts, float), faces

    def fcl_geometry(self):
        """``fcl.Cylinder`` (equal radii), ``fcl.Cone`` (a zero radius) or, for a
        truncated cone, an ``fcl.Convex`` circumscribed ``CONE_SIDES``-gon frustum
        (a superset, radially at most ``1 / cos(pi / CONE_SIDES)`` too large)."""
        tf_mid = fcl_transform(self.rot, np.array(self.base) + 0.5 * self.height * self.axis)
        if self.radius_bottom == self.radius_top:
            return fcl.Cylinder(self.radius_bottom, self.height), tf_mid
        if self.radius_top == 0:
            return fcl.Cone(self.radius_bottom, self.height), tf_mid
        if self.radius_bottom == 0:
            flip = np.diag([1.0, -1.0, -1.0]) @ self.rot
            return fcl.Cone(self.radius_top, self.height), fcl_transform(
                flip, np.array(self.base) + 0.5 * self.height * self.axis)
        v, faces = self._frustum_local(CONE_SIDES, circumscribed=True)
        return _fcl_convex(v, faces), fcl_transform(self.rot, np.array(self.base))

    def to_trimesh(self, sides: int = CONE_SIDES) -> trimesh.Trimesh:
        """A polygonal frustum with vertices on the surface (inscribed)."""
        import trimesh

        v, faces = self._frustum_local(sides, circumscribed=False)
        return trimesh.Trimesh(_to_world(self.rot, self.base, v), _fan(faces), process=False)


@dataclass(frozen=True, slots=True)
class Pyramid(_Rigid):
    """Eq. 10-12: base centre, base edges ``(a, b)`` (full), height, orientation."""

    base: tuple[float, float, float]
    base_size: tuple[float, float]
    height: float
    phi: float = 0.0
    theta: float = 0.0
    psi: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", _vec3(self.base, "base"))
        bs = np.asarray(self.base_size, float).reshape(-1)
        if bs.shape != (2,):
            raise ValueError(f"base_size must be 2 numbers, got {self.base_size!r}")
        object.__setattr__(self, "base_size", (_positive(bs[0], "base_size[0]"),
                                               _positive(bs[1], "base_size[1]")))
        object.__setattr__(self, "height", _positive(self.height, "height"))

    def planes(self) -> tuple[np.ndarray, np.ndarray]:
        """Outward unit normals ``(5, 3)`` and offsets ``(5,)`` in the principal frame."""
        return pyramid_planes(self.base_size[0], self.base_size[1], self.height)

    def contains(self, points: np.ndarray) -> np.ndarray:
        n, o = self.planes()
        return polytope_contains(np.atleast_2d(points), np.array(self.base), self.rot, n, o)

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        n, o = self.planes()
        return polytope_segments_hit(np.atleast_2d(p0), np.atleast_2d(p1), np.array(self.base),
                                     self.rot, n, o)

    def as_polytope(self) -> ConvexPolytope:
        n, o = self.planes()
        return ConvexPolytope(self.base, n, o, self.phi, self.theta, self.psi)

    def inflated(self, delta: float) -> ConvexPolytope:
        """Every plane moved out by ``delta``."""
        return self.as_polytope().inflated(delta)

    def local_vertices(self) -> np.ndarray:
        a, b = 0.5 * self.base_size[0], 0.5 * self.base_size[1]
        return np.array([[-a, -b, 0], [a, -b, 0], [a, b, 0], [-a, b, 0], [0, 0, self.height]])

    @property
    def bounding_radius(self) -> float:
        return float(max(0.5 * np.hypot(*self.base_size), self.height))

    def _hull_points(self) -> np.ndarray:
        return _to_world(self.rot, self.base, self.local_vertices())

    _FACES = ([3, 2, 1, 0], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4])

    def fcl_geometry(self):
        return (_fcl_convex(self.local_vertices(), [list(f) for f in self._FACES]),
                fcl_transform(self.rot, self.base))

    def to_trimesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.Trimesh(_to_world(self.rot, self.base, self.local_vertices()),
                               _fan([list(f) for f in self._FACES]), process=False)


@dataclass(frozen=True, slots=True)
class MeshObstacle:
    """A closed triangle mesh in world coordinates (``trimesh.Trimesh``).

    Tests are conservative: a segment touching the surface counts as a hit.
    ``margin > 0`` (from :meth:`inflated`) grows the solid by that distance,
    tested with FCL distances.
    """

    mesh: Any
    margin: float = 0.0
    _tri: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        tri = np.array(self.mesh.triangles, float)
        tri.setflags(write=False)
        object.__setattr__(self, "_tri", tri)

    @property
    def triangles(self) -> np.ndarray:
        """``(m, 3, 3)`` triangle corners."""
        return self._tri

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Inside by winding number; with a margin, also within ``margin`` of the surface."""
        points = np.atleast_2d(np.asarray(points, float))
        inside = mesh_contains(points, self._tri)
        if self.margin > 0:
            inside |= self._distances(points, points) < self.margin
        return inside

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """Conservative: crosses or touches the surface, or starts inside."""
        p0 = np.atleast_2d(np.asarray(p0, float))
        p1 = np.atleast_2d(np.asarray(p1, float))
        hit = mesh_segments_hit(p0, p1, self._tri)
        if self.margin > 0 and (~hit).any():
            rest = ~hit
            hit[rest] = self._distances(p0[rest], p1[rest]) <= self.margin
        return hit

    def _distances(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        obj = self.to_fcl()
        out = np.empty(p0.shape[0])
        for i in range(p0.shape[0]):
            out[i] = fcl.distance(obj, fcl_segment(p0[i], p1[i]), fcl.DistanceRequest(),
                                  fcl.DistanceResult())
        return out

    def inflated(self, delta: float) -> MeshObstacle:
        return MeshObstacle(self.mesh, self.margin + float(delta))

    def aabb(self) -> np.ndarray:
        v = self._tri.reshape(-1, 3)
        return np.stack([v.min(0) - self.margin, v.max(0) + self.margin])

    @property
    def bounding_radius(self) -> float:
        """About the centre of its box."""
        box = self.aabb()
        c = 0.5 * (box[0] + box[1])
        return float(np.linalg.norm(self._tri.reshape(-1, 3) - c, axis=1).max() + self.margin)

    def to_fcl(self) -> fcl.CollisionObject:
        """An ``fcl.BVHModel`` (OBBRSS) of the triangles (the margin is not included)."""
        m = fcl.BVHModel()
        v = np.asarray(self.mesh.vertices, float)
        f = np.asarray(self.mesh.faces, np.int32)
        m.beginModel(len(v), len(f))
        m.addSubModel(v, f)
        m.endModel()
        return fcl.CollisionObject(m, fcl.Transform())

    def to_trimesh(self) -> trimesh.Trimesh:
        return self.mesh


Primitive = Ellipsoid | Cuboid | Cylinder | Pyramid | ConvexPolytope | MeshObstacle
