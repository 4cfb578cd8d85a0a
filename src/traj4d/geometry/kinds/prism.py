"""The vertical prism: a simple polygon (convex or not) from ``floor`` to ``ceiling``.

Static by definition (no expressions, track or angles): its spec's anchor is the
world origin, its dims ``(floor, ceiling)`` and its polygon ``spec.polygon``.
The footprint is split at load into convex parts and covers (:mod:`..footprint`);
each becomes a convex polytope (its sides' vertical planes, the floor and the
ceiling), tested, measured and refined by the polytope machinery
(:mod:`..parts`). An edge two parts share gets the same plane on both sides
(negated exactly), so the parts meet without a gap or an overlap.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ..footprint import Footprint, Point, footprint
from ..motion import Constant, ObstacleSpec
from ..parts import ConvexParts
from .base import ObstacleKind, Param
from .polytope import PolytopeKind

_DOWN = np.array([0.0, 0.0, -1.0])
_UP = np.array([0.0, 0.0, 1.0])


def _side_planes(pts: np.ndarray, ring: list[int] | None, floor: float, ceiling: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Unit outward planes of a convex ccw ring of ``pts`` (all of ``pts`` when ``ring``
    is None) between floor and ceiling. A ring's edge ``u -> v`` takes its plane from
    the lower-numbered end, so the part across a shared edge gets its exact negation."""
    idx = list(range(len(pts))) if ring is None else list(ring)
    normals, offsets = [], []
    for k, u in enumerate(idx):
        v = idx[(k + 1) % len(idx)]
        lo, hi = (u, v) if ring is None or u < v else (v, u)
        e = pts[hi] - pts[lo]
        n = np.array([e[1], -e[0], 0.0]) / np.hypot(e[0], e[1])  # right of lo -> hi
        b = float(n[0] * pts[lo][0] + n[1] * pts[lo][1])
        sign = 1.0 if lo == u else -1.0
        normals.append(sign * n)
        offsets.append(sign * b)
    normals += [_DOWN, _UP]
    offsets += [-floor, ceiling]
    return np.array(normals), np.array(offsets)


def _corners(pts: np.ndarray, floor: float, ceiling: float) -> np.ndarray:
    k = pts.shape[0]
    return np.concatenate([np.column_stack([pts, np.full(k, floor)]),
                           np.column_stack([pts, np.full(k, ceiling)])])


@lru_cache(maxsize=4096)
def prism_parts(polygon: tuple[Point, ...], floor: float, ceiling: float) -> ConvexParts:
    """The prism as convex parts (solid) and covers (:mod:`..parts`), cached."""
    fp = footprint(polygon)
    planes, vertices = [], []
    for ring in fp.parts:
        planes.append(_side_planes(fp.vertices, list(ring), floor, ceiling))
        vertices.append(_corners(fp.vertices[list(ring)], floor, ceiling))
    for quad in fp.covers:
        planes.append(_side_planes(quad, None, floor, ceiling))
        vertices.append(_corners(quad, floor, ceiling))
    solid = np.arange(len(planes)) < len(fp.parts)
    return ConvexParts(tuple(planes), tuple(vertices), solid)


def prism_spec(name: str, polygon, floor: float, ceiling: float, margin: float = 0.0
               ) -> ObstacleSpec:
    """The :class:`ObstacleSpec` of a prism (the scenario loader builds the same)."""
    zero = Constant(0.0)
    return ObstacleSpec(kind="prism", name=name, anchor=(zero, zero, zero),
                        dims=(Constant(float(floor)), Constant(float(ceiling))),
                        angles=(zero, zero, zero), margin=float(margin),
                        polygon=tuple((float(x), float(y)) for x, y in polygon))


@dataclass(frozen=True, eq=False)
class Prism:
    """A vertical prism as a primitive: exact tests (open interior), box, FCL forms."""

    polygon: tuple[Point, ...]
    floor: float
    ceiling: float
    parts: ConvexParts = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.floor < self.ceiling:
            raise ValueError(f"floor {self.floor!r} must be below ceiling {self.ceiling!r}")
        poly = tuple((float(x), float(y)) for x, y in self.polygon)
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "parts", prism_parts(poly, float(self.floor),
                                                      float(self.ceiling)))

    @property
    def footprint(self) -> Footprint:
        return footprint(self.polygon)

    def contains(self, points: np.ndarray) -> np.ndarray:
        return self.parts.contains(np.asarray(points, float))

    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        return self.parts.segments_hit(np.asarray(p0, float), np.asarray(p1, float))

    def aabb(self) -> np.ndarray:
        return self.parts.box()

    @property
    def bounding_radius(self) -> float:
        """About the centre of its box."""
        box = self.aabb()
        return float(0.5 * np.linalg.norm(box[1] - box[0]))

    def to_trimesh(self) -> Any:
        """The closed surface: both caps (a triangulation of the footprint) and the walls."""
        import shapely
        import trimesh

        pts = self.footprint.vertices
        index = {p: i for i, p in enumerate(map(tuple, pts.tolist()))}
        tris = []
        for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(
                shapely.Polygon(pts))):
            tris.append([index[tuple(c)] for c in np.asarray(tri.exterior.coords)[:3].tolist()])
        mesh = trimesh.creation.extrude_triangulation(pts, np.array(tris),
                                                      self.ceiling - self.floor)
        mesh.apply_translation([0.0, 0.0, self.floor])
        return mesh

    def to_fcl(self) -> Any:
        """An ``fcl.BVHModel`` of :meth:`to_trimesh` (a surface: FCL sees no interior)."""
        import fcl

        mesh = self.to_trimesh()
        m = fcl.BVHModel()
        v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32)
        m.beginModel(len(v), len(f))
        m.addSubModel(v, f)
        m.endModel()
        return fcl.CollisionObject(m, fcl.Transform())


class PrismKind(PolytopeKind):
    """Tested as its convex parts, each a member of the polytope group (the world
    names the prism); refined per solid part (:mod:`traj4d.refine.shapes`)."""

    name = "prism"
    anchor = None
    anchor_means = "none: the polygon is in world x, y"
    sizes = (Param("floor", rule="any", varies=False), Param("ceiling", rule="any", varies=False))
    angles = ()
    polygon = "polygon"
    convex = False  # drawn face by face; a convex footprint is still one part
    parted = True

    def parts(self, spec: Any) -> ConvexParts:
        floor, ceiling = (float(f.c) for f in spec.dims)
        return prism_parts(spec.polygon, floor, ceiling)

    def primitive(self, anchor, dims, angles, mesh=None):
        if mesh is None:
            raise ValueError("a prism needs its polygon")
        return Prism(mesh, float(dims[0]), float(dims[1]))

    def check(self, polygon: tuple[Point, ...]) -> None:
        """Raise ``ValueError`` (the rule) unless ``polygon`` is a prism's footprint."""
        footprint(polygon)

    def hit(self, p0, p1, *args):
        return args[0].segments_hit(p0, p1)

    def contains(self, points, *args):
        return args[0].contains(points)

    # its parts' distances (ConvexParts), not one polytope's planes: the plain tests
    bounds_within = False
    segments_within = ObstacleKind.segments_within
    points_within = ObstacleKind.points_within

    def segment_distance(self, p0, p1, *args):
        return args[0].segment_distance(p0, p1)

    def point_distance(self, points, *args):
        return args[0].point_distance(points)

    def inflate(self, args, delta):
        return (args[0].grown(delta),)

    def local_polygons(self, dims, mesh=None):
        if mesh is None:
            raise ValueError("a prism needs its polygon")
        pts = footprint(tuple(mesh)).vertices
        lo, hi = float(dims[0]), float(dims[1])
        k = pts.shape[0]
        bottom = np.column_stack([pts, np.full(k, lo)])[::-1]
        top = np.column_stack([pts, np.full(k, hi)])
        walls = [np.array([[*pts[i], lo], [*pts[(i + 1) % k], lo], [*pts[(i + 1) % k], hi],
                           [*pts[i], hi]]) for i in range(k)]
        return [bottom, top, *walls]
