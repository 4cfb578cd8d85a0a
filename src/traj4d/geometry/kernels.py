"""Vectorized point and segment tests over per-row obstacle parameters (eq. 6-25).

Every function takes points or segments ``(n, 3) float`` and obstacle parameters
that broadcast against the rows: one obstacle for all rows (``center (3,)``,
``rot (3, 3)``) or one per row (``center (n, 3)``, ``rot (n, 3, 3)``), so a
moving obstacle evaluated at many times uses the same code as a static one.

Interiors are open (PAPER-NOTES 13): a point on the surface is outside, and a
segment that only touches the surface does not hit. The segment tests are exact
in exact arithmetic; in floating point a segment within rounding error of
tangency may go either way.

Three kernels cover the four primitives: the ellipsoid (a quadric, eq. 16-17),
the convex polytope ``A X < b`` (cuboid eq. 7 and pyramid eq. 10-12, clipped
with open half-spaces, eq. 22-25) and the truncated cone (eq. 9, 18-21).
"""

from __future__ import annotations

import numpy as np

_INF = np.inf


def apply_rotation(rot: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``rot @ v`` row by row: ``rot`` ``(3, 3)`` or ``(n, 3, 3)``, ``v`` ``(n, 3)``."""
    if rot.ndim == 2:
        return v @ rot.T
    return np.einsum("nij,nj->ni", rot, v)


def _local_segment(p0, p1, center, rot):
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    x0 = apply_rotation(rot, p0 - center)
    d = apply_rotation(rot, p1 - p0)
    return x0, d


# -- ellipsoid (eq. 6, 16-17) ------------------------------------------------
def ellipsoid_contains(points: np.ndarray, center, rot, axes) -> np.ndarray:
    """Eq. 6 negated: ``(n,) bool``, True strictly inside."""
    q = apply_rotation(rot, np.asarray(points, float) - center) / axes
    return np.einsum("ni,ni->n", q, q) < 1.0


def ellipsoid_min_d(p0, p1, center, rot, axes) -> np.ndarray:
    """``min over alpha in [0, 1]`` of ``D(alpha) + 1`` (eq. 16), i.e. the smallest
    ``X^2/a^2 + Y^2/b^2 + H^2/c^2`` along each segment, ``(n,) float``."""
    x0, d = _local_segment(p0, p1, center, rot)
    return unit_sphere_min(x0 / axes, d / axes)


def unit_sphere_min(q0: np.ndarray, dq: np.ndarray, axis: int = -1) -> np.ndarray:
    """``min over alpha in [0, 1] of |q0 + alpha dq|^2``; ``axis`` holds the 3 components."""
    return unit_sphere_min_xyz(*_components(q0, axis), *_components(dq, axis))


def _components(a: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three components of ``a`` along ``axis`` (views for the last axis)."""
    if axis in (-1, a.ndim - 1):
        return a[..., 0], a[..., 1], a[..., 2]
    x, y, z = (np.take(a, k, axis=axis) for k in range(3))
    return x, y, z


def unit_sphere_min_xyz(qx, qy, qz, dx, dy, dz) -> np.ndarray:
    """:func:`unit_sphere_min` on separate components (any equal shapes)."""
    dd = dx * dx + dy * dy + dz * dz
    qd = qx * dx + qy * dy + qz * dz
    pos = dd > 0
    alpha = np.where(pos, -qd / np.where(pos, dd, 1.0), 0.0)
    alpha = np.minimum(np.maximum(alpha, 0.0), 1.0)
    x = qx + alpha * dx
    y = qy + alpha * dy
    z = qz + alpha * dz
    return x * x + y * y + z * z


def ellipsoid_segments_hit(p0, p1, center, rot, axes) -> np.ndarray:
    """Eq. 16-17: True iff some point of the closed segment is strictly inside.

    The minimum of the quadratic over [0, 1] sits at an end or at the vertex.
    """
    with np.errstate(all="ignore"):
        return ellipsoid_min_d(p0, p1, center, rot, axes) < 1.0


def ellipsoid_inflate(axes: np.ndarray, delta) -> np.ndarray:
    """Semi-axes of an ellipsoid holding the ellipsoid grown by a ball of radius delta.

    A convex body holding the ball of radius ``r`` about its centre satisfies
    ``K + B(delta) subset (1 + delta / r) K``; for an ellipsoid ``r`` is its
    smallest semi-axis.
    """
    axes = np.asarray(axes, float)
    delta = np.asarray(delta, float)
    return axes * (1.0 + delta / axes.min(axis=-1))[..., None]


# -- convex polytope A X < b (eq. 7, 10-12, 22-25) ----------------------------
CUBOID_NORMALS = np.array(
    [[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0], [0, 0, 1.0], [0, 0, -1.0]]
)
CUBOID_NORMALS.setflags(write=False)


def cuboid_planes(size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals ``(6, 3)`` and offsets ``(..., 6)`` of a cuboid with full
    edges ``size (..., 3)`` (eq. 7): inside iff ``normals @ X < offsets``."""
    half = 0.5 * np.asarray(size, float)
    return CUBOID_NORMALS, np.repeat(half, 2, axis=-1)


def pyramid_planes(a, b, height) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals ``(..., 5, 3)`` and offsets ``(..., 5)`` of a square-based
    pyramid (eq. 10-11): base ``a x b`` (full edges) centred at the origin in the
    plane H = 0, apex at ``(0, 0, height)``. Eq. 10 lists the inward normals of a
    pyramid whose ``a, b`` are half edges; here they are full edges."""
    a, b, L = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float),
                                  np.asarray(height, float))
    ha, hb = 0.5 * a, 0.5 * b
    na = np.hypot(L, ha)
    nb = np.hypot(L, hb)
    z, o = np.zeros_like(L), np.ones_like(L)
    normals = np.stack(
        [
            np.stack([z, z, -o], -1),
            np.stack([L / na, z, ha / na], -1),
            np.stack([-L / na, z, ha / na], -1),
            np.stack([z, L / nb, hb / nb], -1),
            np.stack([z, -L / nb, hb / nb], -1),
        ],
        -2,
    )
    # offsets as n . apex, so the apex lies exactly on every side plane
    offsets = np.stack([z, (ha / na) * L, (ha / na) * L, (hb / nb) * L, (hb / nb) * L], -1)
    return normals, offsets


def polytope_contains(points, center, rot, normals, offsets) -> np.ndarray:
    """Eq. 7 / 11 negated: strictly inside every open half-space ``n_i . X < b_i``."""
    x = apply_rotation(rot, np.asarray(points, float) - center)
    s = x @ normals.T if normals.ndim == 2 else np.einsum("nmi,ni->nm", normals, x)
    return np.all(s < offsets, axis=-1)


def _plane_terms(x0, d, normals, offsets):
    if normals.ndim == 2:
        return offsets - x0 @ normals.T, d @ normals.T
    return (offsets - np.einsum("nmi,ni->nm", normals, x0),
            np.einsum("nmi,ni->nm", normals, d))


def polytope_segments_hit(p0, p1, center, rot, normals, offsets) -> np.ndarray:
    """Eq. 22-25 as Cyrus-Beck clipping with open half-spaces.

    ``normals`` ``(m, 3)`` or ``(n, m, 3)`` outward (need not be unit; a zero row
    with a positive offset is a padding plane), ``offsets`` ``(m,)`` or ``(n, m)``.
    With ``num_i = b_i - n_i . X_0`` and ``den_i = n_i . dX`` the open interior
    holds ``{alpha : alpha den_i < num_i for all i}``; the segment hits iff that set
    meets [0, 1]: lower < upper, lower < 1, upper > 0, and every plane parallel to
    the segment (den_i = 0) has it strictly inside (num_i > 0).
    """
    x0, d = _local_segment(p0, p1, center, rot)
    num, den = _plane_terms(x0, d, normals, offsets)
    with np.errstate(all="ignore"):
        return clip_open(num, den)


def clip_open(num: np.ndarray, den: np.ndarray, axis: int = -1) -> np.ndarray:
    """Whether ``{alpha in [0, 1] : alpha den_i < num_i for all i}`` is non-empty;
    ``axis`` indexes the planes."""
    parallel = den == 0.0
    ratio = num / np.where(parallel, 1.0, den)
    upper = np.where(den > 0, ratio, _INF).min(axis=axis)
    lower = np.where(den < 0, ratio, -_INF).max(axis=axis)
    inside_parallel = np.all(~parallel | (num > 0), axis=axis)
    return inside_parallel & (lower < upper) & (lower < 1.0) & (upper > 0.0)


# -- truncated cone (eq. 8-9, 18-21) -----------------------------------------
def cone_contains(points, base, rot, r_bottom, r_top, height) -> np.ndarray:
    """Eq. 9 negated: ``0 < H < L`` and ``X^2 + Y^2 < r(H)^2``."""
    x = apply_rotation(rot, np.asarray(points, float) - base)
    return cone_local_contains(x, r_bottom, r_top, height)


def cone_local_contains(x: np.ndarray, r_bottom, r_top, height, axis: int = -1) -> np.ndarray:
    """:func:`cone_contains` in the principal frame, components along ``axis``."""
    xx, yy, h = _components(x, axis)
    L = np.asarray(height, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = r_bottom - (r_bottom - r_top) * (h / L)
    return (h > 0) & (h < L) & (xx * xx + yy * yy < r * r)


def cone_min_d(p0, p1, base, rot, r_bottom, r_top, height) -> tuple[np.ndarray, np.ndarray]:
    """``(in_slab, dmin)``: whether the segment meets the open slab ``0 < H < L`` and
    the minimum of ``D(alpha)`` (eq. 20) over the closed alpha-interval where it does."""
    x0, d = _local_segment(p0, p1, base, rot)
    return cone_local_min(x0, d, r_bottom, r_top, height)


def cone_local_min(x0: np.ndarray, d: np.ndarray, r_bottom, r_top, height, axis: int = -1):
    """:func:`cone_min_d` in the principal frame: ``x0, d`` with the components
    along ``axis``; the radii and height broadcast against the other axes."""
    return cone_local_min_xyz(*_components(x0, axis), *_components(d, axis),
                              r_bottom, r_top, height)


def cone_local_min_xyz(x0x, x0y, h0, dx, dy, dh, r_bottom, r_top, height):
    """:func:`cone_local_min` on separate components."""
    rb = np.asarray(r_bottom, float)
    rt = np.asarray(r_top, float)
    L = np.asarray(height, float)
    flat = dh == 0.0
    safe = np.where(flat, 1.0, dh)
    aa = -h0 / safe
    ab = (L - h0) / safe
    k = (rb - rt) / L
    a_in, a_out = np.minimum(aa, ab), np.maximum(aa, ab)
    in_slab = np.where(flat, (h0 > 0) & (h0 < L), (a_out > 0) & (a_in < 1.0)) & (L > 0)
    lo = np.where(flat, 0.0, np.maximum(a_in, 0.0))
    hi = np.where(flat, 1.0, np.minimum(a_out, 1.0))
    r0 = rb - k * h0
    kd = k * dh
    a0 = dx * dx + dy * dy - kd * kd
    a1 = 2.0 * (x0x * dx + x0y * dy + kd * r0)
    pos = a0 > 0
    av = np.where(pos, -a1 / (2.0 * np.where(pos, a0, 1.0)), lo)
    av = np.minimum(np.maximum(av, lo), hi)

    def dval(a):
        x = x0x + a * dx
        y = x0y + a * dy
        r = r0 - kd * a
        return x * x + y * y - r * r

    dmin = np.minimum(np.minimum(dval(lo), dval(hi)), dval(av))
    return in_slab, dmin


def cone_segments_hit(p0, p1, base, rot, r_bottom, r_top, height) -> np.ndarray:
    """Eq. 18-21 with the caps: True iff some point of the closed segment has
    ``0 < H < L`` and ``D < 0``. On the closed alpha-interval where the segment is
    in the open slab, ``D``'s minimum sits at an end or at the vertex; an end on a
    cap plane with ``D < 0`` has interior points next to it."""
    with np.errstate(all="ignore"):
        in_slab, dmin = cone_min_d(p0, p1, base, rot, r_bottom, r_top, height)
    return in_slab & (dmin < 0.0)


def cone_inflate(base, axis, r_bottom, r_top, height, delta):
    """Parameters of a truncated cone holding the cone grown by a ball of radius delta.

    The side moves out by ``delta * sqrt(1 + s^2)`` horizontally (``s`` the radius
    slope per unit height) and each cap by ``delta`` along the axis. ``axis`` is the
    cone's unit axis in world coordinates. Returns ``(base, r_bottom, r_top, height)``.
    """
    rb = np.asarray(r_bottom, float)
    rt = np.asarray(r_top, float)
    L = np.asarray(height, float)
    delta = np.asarray(delta, float)
    s = (rb - rt) / L
    side = delta * np.sqrt(1.0 + s * s)
    new_base = np.asarray(base, float) - np.asarray(delta)[..., None] * axis
    return new_base, rb + s * delta + side, rt - s * delta + side, L + 2.0 * delta


# -- triangle meshes -----------------------------------------------------------
def winding_numbers(points: np.ndarray, triangles: np.ndarray, chunk: int = 20000) -> np.ndarray:
    """Generalized winding number of a closed triangle mesh at each point, ``(n,)``.

    ``triangles`` ``(m, 3, 3)``. Sum of the signed solid angles (Van Oosterom and
    Strackee) over ``4 pi``: about +-1 inside a closed mesh, 0 outside, 1/2 on it.
    """
    points = np.asarray(points, float)
    out = np.empty(points.shape[0])
    m = triangles.shape[0]
    step = max(1, chunk // max(m, 1))
    for s in range(0, points.shape[0], step):
        p = points[s : s + step]
        a = triangles[None, :, 0, :] - p[:, None, :]
        b = triangles[None, :, 1, :] - p[:, None, :]
        c = triangles[None, :, 2, :] - p[:, None, :]
        la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
        det = np.einsum("nmi,nmi->nm", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("nmi,nmi->nm", a, b) * lc
               + np.einsum("nmi,nmi->nm", a, c) * lb + np.einsum("nmi,nmi->nm", b, c) * la)
        out[s : s + step] = np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)
    return out


def mesh_contains(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Inside a closed mesh by winding number (|w| > 1/2); points within rounding of
    the surface may go either way. ``(n,) bool``."""
    if points.shape[0] == 0:
        return np.zeros(0, bool)
    return np.abs(winding_numbers(points, triangles)) > 0.5


def segments_cross_triangles(p0: np.ndarray, p1: np.ndarray, triangles: np.ndarray,
                             tol: float = 1e-9, chunk: int = 40000) -> np.ndarray:
    """Whether each closed segment meets (or passes within rounding of) some triangle.

    Moeller-Trumbore with a relative tolerance ``tol`` on the barycentric and segment
    parameters, so touching counts (conservative). A segment lying in a triangle's
    plane is not counted: it can enter the solid only through a face it crosses.
    ``(n,) bool``.
    """
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    n = p0.shape[0]
    out = np.zeros(n, bool)
    m = triangles.shape[0]
    if n == 0 or m == 0:
        return out
    v0 = triangles[:, 0, :]
    e1 = triangles[:, 1, :] - v0
    e2 = triangles[:, 2, :] - v0
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    step = max(1, chunk // m)
    for s in range(0, n, step):
        a, b = p0[s : s + step], p1[s : s + step]
        d = (b - a)[:, None, :]
        pvec = np.cross(d, e2[None])
        det = np.einsum("mi,nmi->nm", e1, pvec)
        dlen = np.linalg.norm(d, axis=-1)
        ok = np.abs(det) > 1e-12 * scale[None] * dlen
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / np.where(ok, det, 1.0)
        sv = a[:, None, :] - v0[None]
        u = np.einsum("nmi,nmi->nm", sv, pvec) * inv
        q = np.cross(sv, e1[None])
        v = np.einsum("nmi,nmi->nm", d, q) * inv
        t = np.einsum("mi,nmi->nm", e2, q) * inv
        hit = ok & (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & (t >= -tol) & (t <= 1 + tol)
        out[s : s + step] = hit.any(axis=1)
    return out


def mesh_segments_hit(p0: np.ndarray, p1: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Conservative segment test for a closed mesh: the segment meets the surface
    (touching counts) or lies wholly inside (its start is inside). ``(n,) bool``."""
    hit = segments_cross_triangles(p0, p1, triangles)
    rest = ~hit
    if rest.any():
        hit[rest] = mesh_contains(np.asarray(p0, float)[rest], triangles)
    return hit


# -- support functions (how far a shape reaches along a direction) ---------------
def ellipsoid_support(axes: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``max over the ellipsoid of x . u`` in its principal frame: ``|diag(axes) u|``.

    ``axes (n, 3)``, unit directions ``u (n, K, 3)`` -> ``(n, K)``.
    """
    return np.sqrt(np.einsum("nki,nki->nk", u * axes[:, None, :], u * axes[:, None, :]))


def cuboid_support(size: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Support of a centred cuboid with full edges ``size (n, 3)``: ``(n, K)``."""
    return np.einsum("nki,ni->nk", np.abs(u), 0.5 * size)


def pyramid_support(dims: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Support of a pyramid ``(a, b, height)`` (base centred at the origin in H = 0,
    apex at ``(0, 0, height)``): the larger of a base corner and the apex."""
    half = 0.5 * dims[:, None, :2]
    base = np.abs(u[..., 0]) * half[..., 0] + np.abs(u[..., 1]) * half[..., 1]
    return np.maximum(base, u[..., 2] * dims[:, None, 2])


def cone_support(dims: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Support of a truncated cone ``(r_bottom, r_top, height)`` (bottom disc centred
    at the origin in H = 0, axis H): the larger of the bottom and the top disc."""
    r = np.hypot(u[..., 0], u[..., 1])
    with np.errstate(invalid="ignore"):
        top = u[..., 2] * dims[:, None, 2] + r * dims[:, None, 1]
    return np.maximum(r * dims[:, None, 0], top)


def box_support(w: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``max over c in the box [lo, hi] of w . c``: ``w (n, K, 3)``, ``lo, hi (n, 3)``
    -> ``(n, K)``. The exact reach of a point known only to lie in the box."""
    return np.maximum(w * lo[:, None, :], w * hi[:, None, :]).sum(-1)
