"""The static groups' segment test, compiled: one segment and one member at a time.

A static group (``world._Group``) folds the world -> test-coordinate rows of its
members into one matrix; :mod:`.kinds.families` evaluates a batch of segments
against every member densely in numpy (two matrix products, then the family's
array operations). On the search's batches (a few hundred segments from a few
grid points, against a handful of obstacles) that costs its fixed price per
call many times over, and on large batches it builds ``(members, rows)``
temporaries. This kernel walks the segments instead: per segment, each candidate
member whose box (grown by a hair, as :func:`.broadphase.boxes_meeting` grows it)
meets the segment's box, then the member's exact test, with the same arithmetic
as the numpy kernels of :mod:`.kernels`:

* quadric (ellipsoids): the least ``|q0 + alpha dq|^2`` over ``alpha in [0, 1]``
  below 1 (``unit_sphere_min``);
* polytope (cuboids, pyramids, prisms' parts): Cyrus-Beck clipping with open
  half-spaces (``clip_open``);
* cone (cylinders, truncated cones): the segment in the open slab and the least
  of eq. 20 there below 0 (``cone_local_min_xyz``).

Interiors are open (PAPER-NOTES 13). ``min`` and ``max`` propagate NaN as
numpy's ``minimum`` and ``maximum`` do, so a degenerate member decides the same
way; the products of a row with a point are summed in the order x, y, z (the
numpy path's matrix product may fuse them, so a segment within a rounding of
tangency may be decided the other way: the search, the verifier and every other
caller of the world's static test use this kernel alike).
"""

from __future__ import annotations

import numpy as np
from numba import njit

QUADRIC, POLYTOPE, CONE = 0, 1, 2
CODES = {"ellipsoid": QUADRIC, "polytope": POLYTOPE, "cylinder": CONE}


@njit(cache=True, inline="always")
def _nmin(a, b):
    """``np.minimum`` of two floats: NaN when either is."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@njit(cache=True, inline="always")
def _nmax(a, b):
    """``np.maximum`` of two floats: NaN when either is."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit(cache=True, inline="always")
def _row(mat, off, r, x, y, z, dx, dy, dz):
    """Row ``r`` of a member's test coordinates: at the segment's start, and its change."""
    return (mat[r, 0] * x + mat[r, 1] * y + mat[r, 2] * z - off[r],
            mat[r, 0] * dx + mat[r, 1] * dy + mat[r, 2] * dz)


@njit(cache=True, inline="always")
def _quadric_hit(mat, off, base, x, y, z, dx, dy, dz):
    qx, ex = _row(mat, off, base, x, y, z, dx, dy, dz)
    qy, ey = _row(mat, off, base + 1, x, y, z, dx, dy, dz)
    qz, ez = _row(mat, off, base + 2, x, y, z, dx, dy, dz)
    dd = ex * ex + ey * ey + ez * ez
    qd = qx * ex + qy * ey + qz * ez
    alpha = -qd / dd if dd > 0 else 0.0
    alpha = _nmin(_nmax(alpha, 0.0), 1.0)
    px, py, pz = qx + alpha * ex, qy + alpha * ey, qz + alpha * ez
    return px * px + py * py + pz * pz < 1.0


@njit(cache=True, inline="always")
def _polytope_hit(mat, off, base, k, x, y, z, dx, dy, dz):
    upper, lower = np.inf, -np.inf
    for r in range(base, base + k):
        a, den = _row(mat, off, r, x, y, z, dx, dy, dz)
        num = -a
        if den == 0.0:
            if not num > 0:
                return False  # parallel to a plane and not strictly inside it
            continue
        ratio = num / den
        if den > 0:
            upper = _nmin(upper, ratio)
        elif den < 0:
            lower = _nmax(lower, ratio)
    return lower < upper and lower < 1.0 and upper > 0.0


@njit(cache=True, inline="always")
def _cone_value(x0x, x0y, dx, dy, r0, kd, a):
    px = x0x + a * dx
    py = x0y + a * dy
    r = r0 - kd * a
    return px * px + py * py - r * r


@njit(cache=True, inline="always")
def _cone_hit(mat, off, base, extra, j, x, y, z, dx, dy, dz):
    x0x, ex = _row(mat, off, base, x, y, z, dx, dy, dz)
    x0y, ey = _row(mat, off, base + 1, x, y, z, dx, dy, dz)
    h0, eh = _row(mat, off, base + 2, x, y, z, dx, dy, dz)
    rb, rt, L = extra[j, 0], extra[j, 1], extra[j, 2]
    flat = eh == 0.0
    safe = 1.0 if flat else eh
    aa = -h0 / safe
    ab = (L - h0) / safe
    k = (rb - rt) / L
    a_in, a_out = _nmin(aa, ab), _nmax(aa, ab)
    if flat:
        in_slab = h0 > 0 and h0 < L
    else:
        in_slab = a_out > 0 and a_in < 1.0
    if not (in_slab and L > 0):
        return False
    lo = 0.0 if flat else _nmax(a_in, 0.0)
    hi = 1.0 if flat else _nmin(a_out, 1.0)
    r0 = rb - k * h0
    kd = k * eh
    a0 = ex * ex + ey * ey - kd * kd
    a1 = 2.0 * (x0x * ex + x0y * ey + kd * r0)
    av = -a1 / (2.0 * a0) if a0 > 0 else lo
    av = _nmin(_nmax(av, lo), hi)
    dmin = _nmin(_nmin(_cone_value(x0x, x0y, ex, ey, r0, kd, lo),
                       _cone_value(x0x, x0y, ex, ey, r0, kd, hi)),
                 _cone_value(x0x, x0y, ex, ey, r0, kd, av))
    return dmin < 0.0


@njit(cache=True, error_model="numpy")
def group_segments_hit(code, mat, off, extra, k, box_lo, box_hi, members, p0, p1, hit):
    """Mark ``hit[s]`` for each segment ``p0[s] -> p1[s]`` not marked yet that enters
    the open interior of one of ``members`` (indices into the group: ``mat`` ``(m k,
    3)`` and ``off`` ``(m k,)`` its rows, ``extra`` ``(m, e)`` a cone's radii and
    height, ``box_lo``, ``box_hi`` ``(m, 3)`` its boxes grown by a hair)."""
    for s in range(p0.shape[0]):
        if hit[s]:
            continue
        x, y, z = p0[s, 0], p0[s, 1], p0[s, 2]
        dx, dy, dz = p1[s, 0] - x, p1[s, 1] - y, p1[s, 2] - z
        lox, hix = min(x, p1[s, 0]), max(x, p1[s, 0])
        loy, hiy = min(y, p1[s, 1]), max(y, p1[s, 1])
        loz, hiz = min(z, p1[s, 2]), max(z, p1[s, 2])
        for jj in range(members.size):
            j = members[jj]
            if not (lox <= box_hi[j, 0] and hix >= box_lo[j, 0] and loy <= box_hi[j, 1]
                    and hiy >= box_lo[j, 1] and loz <= box_hi[j, 2] and hiz >= box_lo[j, 2]):
                continue
            base = j * k
            if code == QUADRIC:
                inside = _quadric_hit(mat, off, base, x, y, z, dx, dy, dz)
            elif code == POLYTOPE:
                inside = _polytope_hit(mat, off, base, k, x, y, z, dx, dy, dz)
            else:
                inside = _cone_hit(mat, off, base, extra, j, x, y, z, dx, dy, dz)
            if inside:
                hit[s] = True
                break


_P3 = np.zeros((1, 3))
#: arguments of the types the world passes, for the search to load the code early
PREPARE = ((group_segments_hit, (0, _P3, np.zeros(1), _P3, 1, _P3, _P3,
                                 np.zeros(1, np.int64), _P3, _P3, np.zeros(1, bool))),)
