"""A prism's footprint: a simple polygon checked and split into convex parts.

Shapely (the well-kept library for planar geometry) says whether the polygon is
simple and triangulates it (``constrained_delaunay_triangles``: no new
vertices); the triangles are then merged into convex parts, Hertel-Mehlhorn
style (a diagonal goes while the two parts beside it form a convex polygon), so
a footprint of ``n`` vertices becomes at most ``n - 2`` parts and usually far
fewer (one for a convex footprint).

The parts' *open* interiors miss the diagonals between them, where the prism's
own open interior is. Each diagonal therefore also gets a **cover**: the convex
quadrilateral of its two ends and a point on either side, inside the two parts
beside it, whose open interior holds the open diagonal. The union of the open
parts and covers is the open polygon exactly (the parts tile the polygon, and
every vertex of the split is a vertex of the polygon, on its boundary); the
union of the closed parts is the closed polygon.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

Point = tuple[float, float]


class FootprintError(ValueError):
    """A polygon that is not a prism's footprint; the text is the rule broken."""


@dataclass(frozen=True, eq=False)
class Footprint:
    """A simple polygon, counter-clockwise, as convex parts and covers.

    ``vertices (n, 2)``; ``parts``: vertex index lists of the convex parts,
    counter-clockwise; ``covers (c, 4, 2)``: one convex quadrilateral per diagonal
    between two parts, counter-clockwise.
    """

    vertices: np.ndarray
    parts: tuple[tuple[int, ...], ...]
    covers: np.ndarray

    @property
    def convex(self) -> bool:
        return len(self.parts) == 1

    def part_points(self) -> list[np.ndarray]:
        """Each part's corners ``(k, 2)``, counter-clockwise."""
        return [self.vertices[list(p)] for p in self.parts]


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def checked_polygon(points: tuple[Point, ...]) -> np.ndarray:
    """The polygon's vertices ``(n, 2)`` counter-clockwise, or :class:`FootprintError`.

    A repeated closing vertex (the first again at the end) is dropped; any other
    repeated vertex, a polygon crossing or touching itself, or one of no area is
    refused. A vertex on the straight line between its neighbours is dropped (it
    adds no corner).
    """
    import shapely

    pts = np.asarray(points, float).reshape(-1, 2)
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise FootprintError(f"must have at least 3 distinct vertices (got {len(pts)})")
    if not np.all(np.isfinite(pts)):
        raise FootprintError("must hold finite numbers")
    seen: dict[Point, int] = {}
    for i, p in enumerate(map(tuple, pts.tolist())):
        if p in seen:
            raise FootprintError(f"vertex {i} repeats vertex {seen[p]} {_pt(p)}: the polygon"
                                 " must be simple (each vertex once)")
        seen[p] = i
    turns = [_cross(pts[i - 1], pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    if not any(turns):
        raise FootprintError("must have a non-zero area (its vertices lie on one line)")
    poly = shapely.Polygon(pts)
    if not poly.is_valid:
        reason = shapely.is_valid_reason(poly)
        where = ""
        if "[" in reason:
            xy = reason[reason.index("[") + 1:reason.rindex("]")].split()
            where = f" at {_pt((float(xy[0]), float(xy[1])))}"
        raise FootprintError(f"must be a simple polygon: its edges cross or touch{where}")
    pts = pts[[i for i, turn in enumerate(turns) if turn != 0.0]]
    return pts if _signed_area(pts) > 0 else pts[::-1].copy()


def _pt(p: Point) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def _signed_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _triangles(pts: np.ndarray) -> list[list[int]]:
    """Counter-clockwise vertex index triples of a triangulation without new vertices."""
    import shapely

    index = {p: i for i, p in enumerate(map(tuple, pts.tolist()))}
    tris = []
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(shapely.Polygon(pts))):
        corners = np.asarray(tri.exterior.coords)[:3]
        try:
            ids = [index[tuple(c)] for c in corners.tolist()]
        except KeyError:  # pragma: no cover - GEOS adds no vertex to a polygon's triangulation
            raise AssertionError("the triangulation added a vertex") from None
        if _cross(pts[ids[0]], pts[ids[1]], pts[ids[2]]) < 0:
            ids.reverse()
        tris.append(ids)
    tris.sort()  # deterministic whatever order GEOS returns them in
    return tris


def _is_convex(pts: np.ndarray, ring: list[int]) -> bool:
    k = len(ring)
    return all(_cross(pts[ring[i - 1]], pts[ring[i]], pts[ring[(i + 1) % k]]) > 0
               for i in range(k))


def _merged(a: list[int], b: list[int], u: int, v: int) -> list[int]:
    """Ring ``a`` (holding the edge ``u -> v``) joined with ring ``b`` (``v -> u``)."""
    i = a.index(v)
    a_ = a[i:] + a[:i]  # v ... u
    j = b.index(u)
    b_ = b[j:] + b[:j]  # u ... v
    return a_ + b_[1:-1]


def _diagonals(rings: list[list[int]]) -> dict[tuple[int, int], tuple[int, int]]:
    """Each edge two rings share, ``(lo, hi)`` -> the two rings' positions."""
    owner: dict[tuple[int, int], int] = {}
    shared: dict[tuple[int, int], tuple[int, int]] = {}
    for r, ring in enumerate(rings):
        for i in range(len(ring)):
            e = (ring[i], ring[(i + 1) % len(ring)])
            key = (min(e), max(e))
            if key in owner:
                shared[key] = (owner[key], r)
            else:
                owner[key] = r
    return shared


def _convex_parts(pts: np.ndarray) -> list[list[int]]:
    """Triangles merged across diagonals while the union stays strictly convex."""
    rings = _triangles(pts)
    merged = True
    while merged and len(rings) > 1:
        merged = False
        for (lo, hi), (ra, rb) in sorted(_diagonals(rings).items()):
            a, b = rings[ra], rings[rb]
            u, v = (lo, hi) if _has_edge(a, lo, hi) else (hi, lo)
            ring = _merged(a, b, u, v)
            if _is_convex(pts, ring):
                rings = [r for k, r in enumerate(rings) if k not in (ra, rb)] + [ring]
                merged = True
                break
    return sorted(_start_low(r) for r in rings)


def _has_edge(ring: list[int], u: int, v: int) -> bool:
    k = ring.index(u)
    return ring[(k + 1) % len(ring)] == v


def _start_low(ring: list[int]) -> list[int]:
    k = ring.index(min(ring))
    return ring[k:] + ring[:k]


def _apex(pts: np.ndarray, ring: list[int], mid: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """A point strictly inside the convex ring: half-way from ``mid`` (on one of its
    edges) to the ring's boundary along ``inward``."""
    reach = np.inf
    for i in range(len(ring)):
        p, q = pts[ring[i]], pts[ring[(i + 1) % len(ring)]]
        out = np.array([q[1] - p[1], p[0] - q[0]])  # outward normal of a ccw edge
        den = float(out @ inward)
        if den > 0:
            reach = min(reach, float(out @ (p - mid)) / den)
    return mid + 0.5 * reach * inward


def _covers(pts: np.ndarray, rings: list[list[int]]) -> np.ndarray:
    out = []
    for (lo, hi), (ra, rb) in sorted(_diagonals(rings).items()):
        a, b = rings[ra], rings[rb]
        u, v = (lo, hi) if _has_edge(a, lo, hi) else (hi, lo)  # a lies left of u -> v
        pu, pv = pts[u], pts[v]
        mid = 0.5 * (pu + pv)
        e = pv - pu
        left = np.array([-e[1], e[0]]) / np.hypot(e[0], e[1])
        out.append([pu, _apex(pts, b, mid, -left), pv, _apex(pts, a, mid, left)])
    return np.array(out, float).reshape(-1, 4, 2)


@lru_cache(maxsize=4096)
def footprint(points: tuple[Point, ...]) -> Footprint:
    """The checked polygon split into convex parts and covers (cached: a prism's
    footprint is split once, however often it is asked for)."""
    pts = checked_polygon(points)
    pts.setflags(write=False)
    rings = _convex_parts(pts)
    covers = _covers(pts, rings)
    covers.setflags(write=False)
    return Footprint(pts, tuple(tuple(r) for r in rings), covers)
