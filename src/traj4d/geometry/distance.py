"""Exact distances from points and segments to each obstacle kind.

A safety margin asks that, at every instant, the vehicle stays at least
``margin`` from an obstacle's surface. For a straight segment ``p0 -> p1``
these functions give the minimum distance to the closed obstacle set (0 when
the segment touches it or passes inside) and ``alpha`` in [0, 1], the parameter
of a closest point ``p0 + alpha (p1 - p0)``.

Arguments follow :mod:`.kernels` (and :mod:`.kinds`' adapters): points or
segments ``(n, 3)``, obstacle parameters broadcasting against the rows
(``center (3,) | (n, 3)``, ``rot (3, 3) | (n, 3, 3)``), local frame
``x = rot @ (p - center)``.

How each kind is solved, and why it is exact up to rounding:

* Point to ellipsoid: the Lagrange root ``t`` of
  ``sum (e_i p_i / (t + e_i^2))^2 = 1``, bracketed in closed form, bisected a
  fixed number of times and polished by Newton steps from the left (the
  function is convex and decreasing, so the iterate stays below the root and the
  distance never comes out too large).
* Segment to ellipsoid: the distance from the segment's line is the 2-D
  distance from its projection to the ellipsoid's shadow ellipse along the line
  (same root, in 2-D); the distance along the line is convex, so the segment's
  minimum is at the line's closest point if that lies on the segment and at an
  end otherwise.
* Convex polytope ``normals @ x <= offsets`` (cuboid, pyramid): closed form.
  A point's nearest point is its projection on a face plane when that lies in
  the polytope, else on an edge; a segment that misses the polytope has its
  nearest pair at one of its ends or on an edge (segment-segment distance).
  Edges are the plane pairs' lines clipped by the other planes.
* Truncated cone: a point's distance is the 2-D distance from ``(rho, h)`` to
  the trapezoid of the meridian half-plane; for a segment, the derivative of the
  squared distance along it is monotone (convex body), so its sign is bisected a
  fixed number of times (2^-48 of the segment).
* Closed triangle mesh: min over triangles of the segment-triangle distance
  (zero where the segment crosses a triangle; else ends to faces and the
  segment to each unique edge), zero when the segment lies inside (winding
  number of its start). Rows are chunked to bound the temporaries.

The iterative kinds (ellipsoid, cone) and the polytope run compiled, row by row
(:mod:`.distance_kernels`): vectorized in numpy, their fixed bisections would pay
numpy's call overhead on every step, which dominates on the small batches the
search checks. The numpy versions of the same algorithms are the tests' reference
(``tests/geometry/reference_distance.py``). The kernels' module imports numba, so
it is loaded on the first call (``import traj4d.geometry`` stays free of numba).
The meshes' distances are numpy here: one pass over a chunk of rows and every
triangle, with no iteration to compile.
"""

from __future__ import annotations

import numpy as np

from .kernels import mesh_contains

__all__ = [
    "ellipsoid_point_distance",
    "ellipsoid_segment_distance",
    "polytope_point_distance",
    "polytope_segment_distance",
    "cone_point_distance",
    "cone_segment_distance",
    "mesh_point_distance",
    "mesh_segment_distance",
]

_CHUNK_ELEMS = 150_000  # rows x triangles per mesh chunk: ~1.2 MB per temporary

Comps = tuple[np.ndarray, np.ndarray, np.ndarray]


def _kernels():
    """:mod:`.distance_kernels`, imported on first use (it imports numba)."""
    from . import distance_kernels

    return distance_kernels


def _fixed(a: np.ndarray) -> np.ndarray:
    """``a`` as float64, C order, aligned and writable (copied if need be): what
    numba's array type depends on, fixed, so that each kernel has one specialization."""
    return np.require(a, np.float64, ("C", "A", "W"))


def _rows_of(points) -> np.ndarray:
    """Points or segment ends as the kernels take them: float64 ``(n, 3)``, C order."""
    return _fixed(np.asarray(points, float).reshape(-1, 3))


def _per_row(a, n: int, base: int, what: str) -> np.ndarray:
    """A parameter as the kernels take it: its shared form (``ndim == base``) with a
    leading axis of 1, or one per row (``n`` of them), float64 in C order."""
    a = np.asarray(a, float)
    if a.ndim == base:
        a = a[None]
    if a.ndim != base + 1 or a.shape[0] not in (1, n):
        raise ValueError(f"{what} of shape {np.shape(a)} does not broadcast against {n} rows")
    return _fixed(a)


def _cone_dims(r_bottom, r_top, height, n: int) -> np.ndarray:
    """``(r_bottom, r_top, height)`` (each scalar or ``(n,)``) as one ``(1|n, 3)`` array."""
    dims = np.stack(np.broadcast_arrays(*_cone_params(r_bottom, r_top, height)), axis=-1)
    return _per_row(dims, n, 1, "cone dimensions")


# -- ellipsoid -------------------------------------------------------------------
def ellipsoid_point_distance(points, center, rot, axes) -> np.ndarray:
    """Distance from each point to the closed ellipsoid (0 inside), ``(n,)``."""
    pts = _rows_of(points)
    n = pts.shape[0]
    return _kernels().ellipsoid_point(pts, _per_row(center, n, 1, "center"),
                                      _per_row(rot, n, 2, "rot"), _per_row(axes, n, 1, "axes"))


def ellipsoid_segment_distance(p0, p1, center, rot, axes) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each segment to the closed ellipsoid and the ``alpha`` of a
    closest point, ``((n,), (n,))``.

    Candidates, each the distance at an actual point of the segment (or the
    line's exact distance): both ends; the line's closest point when it lies on
    the segment and the line misses the ellipsoid; and, when the line meets it,
    the segment's most-inside point (0 if inside).
    """
    a, b = _rows_of(p0), _rows_of(p1)
    n = a.shape[0]
    return _kernels().ellipsoid_segment(a, b, _per_row(center, n, 1, "center"),
                                        _per_row(rot, n, 2, "rot"),
                                        _per_row(axes, n, 1, "axes"))


def ellipsoid_segment_within(p0, p1, margin, center, rot, axes) -> np.ndarray:
    """``(n,) bool``: :func:`ellipsoid_segment_distance` below ``margin`` (a number or
    one per segment, each > 0), most rows decided by cheap bounds (the ellipsoids of
    semi-axes ``a + m`` and ``a (1 + m / min a)``, the box ``a + m``) without it."""
    a, b = _rows_of(p0), _rows_of(p1)
    n = a.shape[0]
    return _kernels().ellipsoid_within(
        a, b, _per_row(center, n, 1, "center"), _per_row(rot, n, 2, "rot"),
        _per_row(axes, n, 1, "axes"), _per_row(margin, n, 0, "margin"), False)


def ellipsoid_point_within(points, margin, center, rot, axes) -> np.ndarray:
    """``(n,) bool``: :func:`ellipsoid_point_distance` below ``margin``, decided as
    :func:`ellipsoid_segment_within` decides a segment."""
    pts = _rows_of(points)
    n = pts.shape[0]
    return _kernels().ellipsoid_within(
        pts, pts, _per_row(center, n, 1, "center"), _per_row(rot, n, 2, "rot"),
        _per_row(axes, n, 1, "axes"), _per_row(margin, n, 0, "margin"), True)


# -- distances to many segments at once (a mesh's edges) ------------------------------
def _point_segment(x: Comps, a, ab, valid) -> np.ndarray:
    """Distances ``(n, E)`` from points ``(n,)`` to segments ``a + s ab`` (``(E,)`` or
    ``(n, E)`` components); invalid segments give inf."""
    wx = x[0][:, None] - a[0]
    wy = x[1][:, None] - a[1]
    wz = x[2][:, None] - a[2]
    ll = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip((wx * ab[0] + wy * ab[1] + wz * ab[2]) / np.where(ll > 0, ll, 1.0), 0, 1)
    wx = wx - s * ab[0]
    wy = wy - s * ab[1]
    wz = wz - s * ab[2]
    return np.where(valid, np.sqrt(wx * wx + wy * wy + wz * wz), np.inf)


def _segment_segment(p: Comps, u: Comps, q, v, valid) -> tuple[np.ndarray, np.ndarray]:
    """Distances ``(n, E)`` between segments ``p + s u`` (rows) and ``q + t v``
    (``(E,)`` or ``(n, E)`` components) and the ``s`` of a closest pair.

    The line-line ``s`` (from ``u x v``, which keeps near-parallel pairs
    accurate), clamped; ``t`` best for it, clamped; ``s`` best for that ``t``,
    clamped (exact for the box-constrained convex quadratic; parallel pairs too).
    """
    px, py, pz = (c[:, None] for c in p)
    ux, uy, uz = (c[:, None] for c in u)
    qx, qy, qz = q
    vx, vy, vz = v
    nx = uy * vz - uz * vy
    ny = uz * vx - ux * vz
    nz = ux * vy - uy * vx
    n2 = nx * nx + ny * ny + nz * nz
    wx, wy, wz = qx - px, qy - py, qz - pz
    # ((q - p) x v) . n
    num = (wy * vz - wz * vy) * nx + (wz * vx - wx * vz) * ny + (wx * vy - wy * vx) * nz
    vv = vx * vx + vy * vy + vz * vz
    uu = ux * ux + uy * uy + uz * uz
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(np.where(n2 > 0, num / np.where(n2 > 0, n2, 1.0), 0.0), 0.0, 1.0)
        # t = clamp(((p + s u) - q) . v / |v|^2)
        t = np.clip(((s * ux - wx) * vx + (s * uy - wy) * vy + (s * uz - wz) * vz)
                    / np.where(vv > 0, vv, 1.0), 0.0, 1.0)
        # s = clamp(((q + t v) - p) . u / |u|^2)
        ax, ay, az = wx + t * vx, wy + t * vy, wz + t * vz
        s = np.clip((ax * ux + ay * uy + az * uz) / np.where(uu > 0, uu, 1.0), 0.0, 1.0)
    ax = ax - s * ux
    ay = ay - s * uy
    az = az - s * uz
    return np.where(valid, np.sqrt(ax * ax + ay * ay + az * az), np.inf), s


# -- convex polytope ----------------------------------------------------------------
def polytope_point_distance(points, center, rot, normals, offsets) -> np.ndarray:
    """Distance from each point to the closed convex polytope ``normals @ x <= offsets``
    (local frame; normals need not be unit, zero rows are padding), ``(n,)``."""
    pts = _rows_of(points)
    n = pts.shape[0]
    return _kernels().polytope_point(
        pts, _per_row(center, n, 1, "center"), _per_row(rot, n, 2, "rot"),
        _per_row(normals, n, 2, "normals"), _per_row(offsets, n, 1, "offsets"))


def polytope_segment_distance(p0, p1, center, rot, normals, offsets
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each segment to the closed convex polytope and the ``alpha``
    of a closest point, ``((n,), (n,))``. Arguments as
    :func:`.kernels.polytope_segments_hit` (the cuboid's and pyramid's planes).

    A segment meeting the closed polytope (closed Cyrus-Beck clipping) is at 0,
    with ``alpha`` mid-way along the part inside; else the nearest of its ends
    (point distances) and the segment-edge distances.
    """
    a, b = _rows_of(p0), _rows_of(p1)
    n = a.shape[0]
    return _kernels().polytope_segment(
        a, b, _per_row(center, n, 1, "center"), _per_row(rot, n, 2, "rot"),
        _per_row(normals, n, 2, "normals"), _per_row(offsets, n, 1, "offsets"))


def polytope_point_within(points, margin, center, rot, normals, offsets) -> np.ndarray:
    """``(n,) bool``: :func:`polytope_point_distance` below ``margin`` (a number or one
    per point, each > 0); the points outside the polytope with every plane pushed out
    by the margin decided without the distance."""
    pts = _rows_of(points)
    n = pts.shape[0]
    return _kernels().polytope_within(
        pts, pts, _per_row(center, n, 1, "center"), _per_row(rot, n, 2, "rot"),
        _per_row(normals, n, 2, "normals"), _per_row(offsets, n, 1, "offsets"),
        _per_row(margin, n, 0, "margin"), True)


def polytope_segment_within(p0, p1, margin, center, rot, normals, offsets) -> np.ndarray:
    """``(n,) bool``: :func:`polytope_segment_distance` below ``margin``, decided as
    :func:`polytope_point_within` decides a point."""
    a, b = _rows_of(p0), _rows_of(p1)
    n = a.shape[0]
    return _kernels().polytope_within(
        a, b, _per_row(center, n, 1, "center"), _per_row(rot, n, 2, "rot"),
        _per_row(normals, n, 2, "normals"), _per_row(offsets, n, 1, "offsets"),
        _per_row(margin, n, 0, "margin"), False)


# -- truncated cone --------------------------------------------------------------
def cone_point_distance(points, base, rot, r_bottom, r_top, height) -> np.ndarray:
    """Distance from each point to the closed truncated cone (axis local H from 0
    to ``height``, radius linear from ``r_bottom`` to ``r_top``), ``(n,)``."""
    pts = _rows_of(points)
    n = pts.shape[0]
    return _kernels().cone_point(pts, _per_row(base, n, 1, "base"), _per_row(rot, n, 2, "rot"),
                                 _cone_dims(r_bottom, r_top, height, n))


def cone_point_within(points, margin, base, rot, r_bottom, r_top, height) -> np.ndarray:
    """``(n,) bool``: :func:`cone_point_distance` below ``margin`` (a number or one per
    point, each > 0), most points decided by the cone's box grown by the margin and the
    slab with both radii grown by it."""
    pts = _rows_of(points)
    n = pts.shape[0]
    return _kernels().cone_within(
        pts, pts, _per_row(base, n, 1, "base"), _per_row(rot, n, 2, "rot"),
        _cone_dims(r_bottom, r_top, height, n), _per_row(margin, n, 0, "margin"), True)


def cone_segment_within(p0, p1, margin, base, rot, r_bottom, r_top, height) -> np.ndarray:
    """``(n,) bool``: :func:`cone_segment_distance` below ``margin``, decided as
    :func:`cone_point_within` decides a point."""
    a, b = _rows_of(p0), _rows_of(p1)
    n = a.shape[0]
    return _kernels().cone_within(
        a, b, _per_row(base, n, 1, "base"), _per_row(rot, n, 2, "rot"),
        _cone_dims(r_bottom, r_top, height, n), _per_row(margin, n, 0, "margin"), False)


def _cone_params(r_bottom, r_top, height):
    return (np.asarray(r_bottom, float), np.asarray(r_top, float), np.asarray(height, float))


def cone_segment_distance(p0, p1, base, rot, r_bottom, r_top, height
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each segment to the closed truncated cone and the ``alpha`` of
    a closest point, ``((n,), (n,))``. ``r_top`` or ``r_bottom`` may be 0.

    ``g(alpha) = d . (x - P(x))``, the derivative of half the squared distance
    along the segment (``P`` the projection on the cone), is non-decreasing: its
    sign change is bisected; the ends are candidates too (exact when the minimum
    is there). Where the segment passes inside, ``g = 0`` and the bisection stops
    on an inside point.
    """
    a, b = _rows_of(p0), _rows_of(p1)
    n = a.shape[0]
    return _kernels().cone_segment(a, b, _per_row(base, n, 1, "base"),
                                   _per_row(rot, n, 2, "rot"),
                                   _cone_dims(r_bottom, r_top, height, n))


# -- closed triangle meshes ----------------------------------------------------------
class _Mesh:
    """Per-triangle planes and in-plane edge normals, and the unique edges."""

    def __init__(self, triangles: np.ndarray):
        tri = np.asarray(triangles, float)
        self.tri = tri
        v0, v1, v2 = tri[:, 0], tri[:, 1], tri[:, 2]
        nt = np.cross(v1 - v0, v2 - v0)
        nn = np.linalg.norm(nt, axis=1)
        self.ok = nn > 0
        self.nt = [np.ascontiguousarray(nt[:, i]) for i in range(3)]
        self.nn = np.where(self.ok, nn, 1.0)
        self.off = np.einsum("mi,mi->m", nt, v0)
        # inward in-plane normals of the three edges and their offsets
        self.m = []
        for a, b in ((v0, v1), (v1, v2), (v2, v0)):
            m = np.cross(nt, b - a)
            self.m.append(([np.ascontiguousarray(m[:, i]) for i in range(3)],
                           np.einsum("mi,mi->m", m, a)))
        edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
        a, b = edges[:, 0], edges[:, 1]
        swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (
            (a[:, 1] > b[:, 1]) | ((a[:, 1] == b[:, 1]) & (a[:, 2] > b[:, 2]))))
        a, b = np.where(swap[:, None], b, a), np.where(swap[:, None], a, b)
        uniq = np.unique(np.concatenate([a, b], 1), axis=0)
        self.ea = [np.ascontiguousarray(uniq[:, i]) for i in range(3)]
        self.eab = [np.ascontiguousarray(uniq[:, 3 + i] - uniq[:, i]) for i in range(3)]
        self.evalid = np.ones(uniq.shape[0], bool)
        # +1 if the triangles wind outward (positive signed volume), -1 inward
        self.orientation = float(np.sign(np.einsum("mi,mi->", v0, np.cross(v1, v2))))

    def in_prism(self, x) -> np.ndarray:
        """Whether points project into the (closed) triangles, ``(n, m)``: points
        ``(n,)`` against every triangle, or ``(n, m)``, one per pair."""
        if x[0].ndim == 1:
            x = tuple(c[:, None] for c in x)
        out = self.ok[None, :]
        for m, c in self.m:
            out = out & (x[0] * m[0] + x[1] * m[1] + x[2] * m[2] >= c)
        return out

    def plane(self, x: Comps) -> np.ndarray:
        """``nt . x - nt . v0`` (unnormalized), ``(n, m)``."""
        nt = self.nt
        return x[0][:, None] * nt[0] + x[1][:, None] * nt[1] + x[2][:, None] * nt[2] - self.off

    def surface_distance(self, x: Comps) -> tuple[np.ndarray, np.ndarray]:
        """Distance from points to the surface (not the solid), ``(n,)``, and the
        side: +1 outside, -1 inside, 0 unknown (the nearest point on an edge).

        When a face interior is strictly nearer than every edge, the nearest
        point is inside that face and the face's plane tells the side (for a
        closed, consistently oriented mesh); else the winding number must.
        """
        if self.tri.shape[0] == 0:
            return np.full(x[0].shape, np.inf), np.zeros(x[0].shape)
        signed = self.plane(x) / self.nn
        face = np.where(self.in_prism(x), np.abs(signed), np.inf)
        j = face.argmin(-1)[:, None]
        near_face = np.take_along_axis(face, j, -1)[:, 0]
        edge = _point_segment(x, self.ea, self.eab, self.evalid).min(-1, initial=np.inf)
        side = np.where(near_face < edge * (1.0 - 1e-9),
                        np.sign(np.take_along_axis(signed, j, -1)[:, 0]) * self.orientation, 0.0)
        return np.minimum(near_face, edge), side

    def clear_inside(self, points: np.ndarray, dist: np.ndarray, side: np.ndarray) -> np.ndarray:
        """Rows (indices) of points at ``dist > 0`` from the surface that are inside
        the solid: by ``side`` where known, else by winding number."""
        unknown = np.nonzero((dist > 0) & (side == 0))[0]
        inside = (dist > 0) & (side < 0)
        if unknown.size:
            inside[unknown[mesh_contains(points[unknown], self.tri)]] = True
        return np.nonzero(inside)[0]

    def chunk(self) -> int:
        return max(1, _CHUNK_ELEMS // max(self.tri.shape[0], self.ea[0].shape[0], 1))


def mesh_point_distance(points, triangles: np.ndarray) -> np.ndarray:
    """Distance from each point to the closed solid bounded by the triangle mesh
    ``(m, 3, 3)`` (0 inside), ``(n,)``."""
    points = np.asarray(points, float)
    mesh = _Mesh(triangles)
    out = np.empty(points.shape[0])
    side = np.empty(points.shape[0])
    step = mesh.chunk()
    for s in range(0, points.shape[0], step):
        p = points[s : s + step]
        out[s : s + step], side[s : s + step] = mesh.surface_distance(
            tuple(np.ascontiguousarray(p.T)))
    out[mesh.clear_inside(points, out, side)] = 0.0
    return out


def mesh_segment_distance(p0, p1, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each segment to the closed solid bounded by the triangle mesh
    ``(m, 3, 3)`` and the ``alpha`` of a closest point, ``((n,), (n,))``.

    Zero where the segment crosses a (closed) triangle or starts inside; else
    the nearest of its ends to the surface and the segment to every unique edge
    (a segment clear of a triangle has its nearest pair at one of its ends or on
    the triangle's boundary). Rows are chunked (~``_CHUNK_ELEMS`` pairs).
    """
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    mesh = _Mesh(triangles)
    n = p0.shape[0]
    dist = np.empty(n)
    alpha = np.empty(n)
    side = np.empty(n)
    step = mesh.chunk()
    for s in range(0, n, step):
        a = tuple(np.ascontiguousarray(p0[s : s + step].T))
        b = tuple(np.ascontiguousarray(p1[s : s + step].T))
        d = tuple(b[i] - a[i] for i in range(3))
        sa, sb = mesh.plane(a), mesh.plane(b)
        straddle = (((sa <= 0) & (sb >= 0)) | ((sa >= 0) & (sb <= 0))) & (sa != sb)
        with np.errstate(divide="ignore", invalid="ignore"):
            ac = np.where(straddle, sa / np.where(straddle, sa - sb, 1.0), 0.0)
        xc = tuple(a[i][:, None] + ac * d[i][:, None] for i in range(3))
        cross = straddle & mesh.in_prism(xc)
        f0, side[s : s + step] = mesh.surface_distance(a)
        f1, _ = mesh.surface_distance(b)
        de, se = _segment_segment(a, d, mesh.ea, mesh.eab, mesh.evalid)
        k = de.argmin(-1)
        edge = np.take_along_axis(de, k[:, None], -1)[:, 0]
        edge_a = np.take_along_axis(se, k[:, None], -1)[:, 0]
        dd = np.minimum(np.minimum(f0, f1), edge)
        aa = np.where(f0 <= np.minimum(f1, edge), 0.0, np.where(f1 <= edge, 1.0, edge_a))
        any_cross = cross.any(-1)
        first = cross.argmax(-1)
        dd = np.where(any_cross, 0.0, dd)
        aa = np.where(any_cross, np.take_along_axis(ac, first[:, None], -1)[:, 0], aa)
        dist[s : s + step] = dd
        alpha[s : s + step] = aa
    # clear of the surface: wholly inside or wholly outside, as its start
    inside = mesh.clear_inside(p0, dist, side)
    dist[inside] = 0.0
    alpha[inside] = 0.0
    return dist, alpha

