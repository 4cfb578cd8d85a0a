"""Obstacle surfaces as triangle meshes: what a plotly ``Mesh3d`` trace draws.

The polygons come from the plots' own surfaces (:func:`traj4d.plotting.surfaces.
obstacle_surface`), so the viewer draws the same shapes the figures and the
geometry use. Each polygon is cut into triangles in its own plane: a convex one
as a fan, a concave one (a prism's roof or floor) by ear clipping. Many static
obstacles are joined into one mesh, so a city of thousands of buildings is one
trace for the browser to draw, not thousands.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..plotting.surfaces import Surface


@dataclass(frozen=True)
class TriangleMesh:
    """``vertices (n, 3)``, ``triangles (m, 3)`` indices into them, and ``names (n,)``:
    the obstacle each vertex belongs to (the hover text)."""

    vertices: np.ndarray
    triangles: np.ndarray
    names: tuple[str, ...]

    @property
    def is_empty(self) -> bool:
        return self.triangles.shape[0] == 0


def _polygon_normal(p: np.ndarray) -> np.ndarray:
    """Newell's normal of a planar polygon ``(k, 3)`` (its length twice the area)."""
    q = np.roll(p, -1, axis=0)
    return np.array([
        np.sum((p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2])),
        np.sum((p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0])),
        np.sum((p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])),
    ])


def _in_plane(p: np.ndarray) -> np.ndarray:
    """The polygon ``(k, 3)`` in 2-D coordinates of its plane, counter-clockwise."""
    n = _polygon_normal(p)
    drop = int(np.argmax(np.abs(n)))
    keep = [i for i in range(3) if i != drop]
    uv = p[:, keep]
    # keep the winding: dropping an axis flips it when that axis' normal is negative
    # (and for the y axis, whose remaining pair (x, z) is the mirrored order)
    if (n[drop] < 0) != (drop == 1):
        uv = uv[:, ::-1]
    return uv


def _cross2(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _is_convex(uv: np.ndarray) -> bool:
    k = uv.shape[0]
    return all(_cross2(uv[i], uv[(i + 1) % k], uv[(i + 2) % k]) >= -1e-12 for i in range(k))


def _ear_clip(uv: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles of a simple counter-clockwise polygon ``(k, 2)`` (ear clipping)."""
    left = list(range(uv.shape[0]))
    out: list[tuple[int, int, int]] = []
    while len(left) > 3:
        for n in range(len(left)):
            a, b, c = left[n - 1], left[n], left[(n + 1) % len(left)]
            if _cross2(uv[a], uv[b], uv[c]) <= 0:
                continue  # a reflex (or flat) corner is no ear
            if any(_inside(uv[m], uv[a], uv[b], uv[c]) for m in left if m not in (a, b, c)):
                continue
            out.append((a, b, c))
            left.pop(n)
            break
        else:  # numerically degenerate: close with a fan rather than loop forever
            out += [(left[0], left[m], left[m + 1]) for m in range(1, len(left) - 1)]
            return out
    out.append((left[0], left[1], left[2]))
    return out


def _inside(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    return _cross2(a, b, p) >= 0 and _cross2(b, c, p) >= 0 and _cross2(c, a, p) >= 0


def polygon_triangles(polygon: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles ``(a, b, c)`` (indices into ``polygon (k, 3)``) covering the planar
    polygon, wound as it is: a fan when convex, ear clipping when not."""
    k = polygon.shape[0]
    if k == 3:
        return [(0, 1, 2)]
    uv = _in_plane(polygon)
    if _is_convex(uv):
        return [(0, m, m + 1) for m in range(1, k - 1)]
    return _ear_clip(uv)


def surface_mesh(surface: Surface, *, keep_underground: bool) -> TriangleMesh:
    """One obstacle's surface as triangles.

    ``keep_underground`` False (a static obstacle): the polygons wholly under the
    ground (h = 0) are dropped, each corner kept once (:func:`shared_corners`) and
    lifted to the ground where it lies below. True (a time-dependent one): every
    polygon is kept as it is, so that its mesh has the same triangles at every
    instant and only its vertices move; the caller lifts them (:func:`lifted`) once
    it has matched them across instants.
    """
    vertices: list[np.ndarray] = []
    triangles: list[np.ndarray] = []
    base = 0
    for p in surface.polygons:
        if not keep_underground and np.all(p[:, 2] <= 0):
            continue
        k = p.shape[0]
        vertices.append(p)
        triangles.append(np.asarray(polygon_triangles(p), dtype=np.int64).reshape(-1, 3) + base)
        base += k
    if not vertices:
        return TriangleMesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64), ())
    v = np.concatenate(vertices).astype(float)
    tri = np.concatenate(triangles)
    if not keep_underground:
        keep, inverse = shared_corners(v)
        v, tri = lifted(v[keep]), inverse[tri]
    return TriangleMesh(v, tri, (surface.name,) * v.shape[0])


def shared_corners(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Polygons that meet at a corner each repeat it: ``keep``, the index of one copy
    of each corner (to 1e-6), and ``inverse``, each vertex's corner in ``keep``."""
    _, keep, inverse = np.unique(np.round(vertices, 6), axis=0, return_index=True,
                                 return_inverse=True)
    return keep, inverse.reshape(-1)


def lifted(vertices: np.ndarray) -> np.ndarray:
    """``vertices (n, 3)`` with those below the ground (h < 0) raised onto it."""
    out = np.array(vertices, dtype=float, copy=True)
    out[:, 2] = np.maximum(out[:, 2], 0.0)
    return out


def merged(meshes: Iterable[TriangleMesh]) -> TriangleMesh:
    """The meshes as one: vertices concatenated, triangle indices shifted to match."""
    parts: Sequence[TriangleMesh] = [m for m in meshes if not m.is_empty]
    if not parts:
        return TriangleMesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64), ())
    offsets = np.cumsum([0] + [m.vertices.shape[0] for m in parts[:-1]])
    return TriangleMesh(
        np.concatenate([m.vertices for m in parts]),
        np.concatenate([m.triangles + off for m, off in zip(parts, offsets, strict=True)]),
        tuple(name for m in parts for name in m.names),
    )
