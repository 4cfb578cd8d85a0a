"""The iterative exact distances of :mod:`.distance`, compiled row by row.

The safety margins call the exact distances on small batches, once per obstacle
kind per batch. Vectorized in numpy, the ellipsoid's root (44 bisections and 3
Newton steps, several roots per segment) and the cone's bisection (48 steps)
would pay numpy's call overhead on every step, whatever the row count; here each
row runs the same steps in compiled code (docs/architecture.md, "Measurements
behind the geometry code").

Every kernel is, for one row, the algorithm of its numpy twin in
``tests/geometry/reference_distance.py`` (named ``reference_distance`` below):
the same brackets, iteration counts, candidates and guards, so the results agree
with the numpy versions to rounding and keep their "never above the true
distance" property (``tests/geometry/test_distance_kernels.py`` compares the
two). The ``np.minimum``/``np.maximum``/``np.clip`` of the numpy code become
:func:`_min`, :func:`_max` and :func:`_clip01`, which propagate NaN the same way.

Like ``search/core.py`` this file imports nothing of the project, and every
constant its kernels read is defined here: numba keys a cached function on its
own file and freezes the globals it reads into the machine code. The wrappers
of :mod:`.distance` pass every argument as a float64 C-contiguous array with one
leading dimension of 1 (shared by all rows) or ``n`` (one per row), so each
kernel has one specialization; :data:`PREPARE` holds arguments of those types,
for the search to load the machine code before its clock starts
(``search/astar.py``, ``core.prepare``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# the numpy versions' iteration counts (reference_distance.py keeps its own copies;
# a test holds the two equal)
BISECT_ROOT = 44  # bisections of the ellipsoid root bracket (then Newton polishes)
NEWTON_ROOT = 3
BISECT_CONE = 48  # bisections of alpha for the cone: 2^-48 of the segment


# -- numpy's elementwise semantics ------------------------------------------------
@njit(cache=True, error_model="numpy")
def _min(a, b):
    """``np.minimum``: NaN if either is."""
    return a if (a <= b or a != a) else b


@njit(cache=True, error_model="numpy")
def _max(a, b):
    """``np.maximum``: NaN if either is."""
    return a if (a >= b or a != a) else b


@njit(cache=True, error_model="numpy")
def _clip01(a):
    """``np.clip(a, 0, 1)``."""
    return _min(_max(a, 0.0), 1.0)


@njit(cache=True, error_model="numpy")
def _row(i, m):
    """The row of a parameter with ``m`` rows (1: shared) for data row ``i``."""
    return i if m > 1 else 0


@njit(cache=True, error_model="numpy")
def _rotate(rot, j, v0, v1, v2):
    """``rot[j] @ v``."""
    return (rot[j, 0, 0] * v0 + rot[j, 0, 1] * v1 + rot[j, 0, 2] * v2,
            rot[j, 1, 0] * v0 + rot[j, 1, 1] * v1 + rot[j, 1, 2] * v2,
            rot[j, 2, 0] * v0 + rot[j, 2, 1] * v1 + rot[j, 2, 2] * v2)


@njit(cache=True, error_model="numpy")
def _local(p, i, center, rot, jc, jr):
    """Principal-frame components of point ``p[i]``: ``rot @ (p - center)``."""
    return _rotate(rot, jr, p[i, 0] - center[jc, 0], p[i, 1] - center[jc, 1],
                   p[i, 2] - center[jc, 2])


@njit(cache=True, error_model="numpy")
def _local_row(p0, p1, i, center, rot, jc, jr, points):
    """Row ``i``'s segment in the shape's frame: its ends ``x0``, ``x1`` and ``d``, the
    rotated ``p1 - p0`` (``points``: the point ``p0[i]``, ``x1 = x0`` and ``d = 0``)."""
    x00, x01, x02 = _local(p0, i, center, rot, jc, jr)
    if points:
        return x00, x01, x02, x00, x01, x02, 0.0, 0.0, 0.0
    x10, x11, x12 = _local(p1, i, center, rot, jc, jr)
    d0, d1, d2 = _rotate(rot, jr, p1[i, 0] - p0[i, 0], p1[i, 1] - p0[i, 1],
                         p1[i, 2] - p0[i, 2])
    return x00, x01, x02, x10, x11, x12, d0, d1, d2


# -- ellipsoid -------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _excess3(t, a0, a1, a2, e0, e1, e2):
    r0 = a0 / (t + e0)
    r1 = a1 / (t + e1)
    r2 = a2 / (t + e2)
    return r0 * r0 + r1 * r1 + r2 * r2 - 1.0


@njit(cache=True, error_model="numpy")
def _quadric_root3(a0, a1, a2, e0, e1, e2):
    """``reference_distance._quadric_root`` in 3-D: ``t >= 0`` with
    ``sum (a_i / (t + e_i))^2 = 1`` where the sum at 0 exceeds 1, else 0; never above
    the root."""
    a0, a1, a2 = abs(a0), abs(a1), abs(a2)
    outside = _excess3(0.0, a0, a1, a2, e0, e1, e2) > 0
    if not outside:
        return 0.0
    lo = _max(_max(a0 - e0, a1 - e1), a2 - e2)
    norm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    emin = _min(_min(e0, e1), e2)
    lo = _max(lo, 0.0)
    hi = _max(norm - emin, lo)
    for _ in range(BISECT_ROOT):
        mid = 0.5 * (lo + hi)
        if _excess3(mid, a0, a1, a2, e0, e1, e2) > 0:
            lo = mid
        else:
            hi = mid
    t = lo
    for _ in range(NEWTON_ROOT):
        s0, s1, s2 = t + e0, t + e1, t + e2
        r0, r1, r2 = a0 / s0, a1 / s1, a2 / s2
        f = r0 * r0 + r1 * r1 + r2 * r2 - 1.0
        fp = -2.0 * (r0 * r0 / s0 + r1 * r1 / s1 + r2 * r2 / s2)
        step = f / fp if f > 0 else 0.0
        t = _min(t - step, hi)
    return t


@njit(cache=True, error_model="numpy")
def _excess2(t, a0, a1, e0, e1):
    r0 = a0 / (t + e0)
    r1 = a1 / (t + e1)
    return r0 * r0 + r1 * r1 - 1.0


@njit(cache=True, error_model="numpy")
def _quadric_root2(a0, a1, e0, e1):
    """:func:`_quadric_root3` in 2-D (the shadow ellipse of a line)."""
    a0, a1 = abs(a0), abs(a1)
    outside = _excess2(0.0, a0, a1, e0, e1) > 0
    if not outside:
        return 0.0
    lo = _max(a0 - e0, a1 - e1)
    norm = math.sqrt(a0 * a0 + a1 * a1)
    emin = _min(e0, e1)
    lo = _max(lo, 0.0)
    hi = _max(norm - emin, lo)
    for _ in range(BISECT_ROOT):
        mid = 0.5 * (lo + hi)
        if _excess2(mid, a0, a1, e0, e1) > 0:
            lo = mid
        else:
            hi = mid
    t = lo
    for _ in range(NEWTON_ROOT):
        s0, s1 = t + e0, t + e1
        r0, r1 = a0 / s0, a1 / s1
        f = r0 * r0 + r1 * r1 - 1.0
        fp = -2.0 * (r0 * r0 / s0 + r1 * r1 / s1)
        step = f / fp if f > 0 else 0.0
        t = _min(t - step, hi)
    return t


@njit(cache=True, error_model="numpy")
def _ellipsoid_local(x0, x1, x2, e0, e1, e2):
    """Distance from a principal-frame point to the closed ellipsoid (squared axes ``e``)."""
    t = _quadric_root3(math.sqrt(e0) * x0, math.sqrt(e1) * x1, math.sqrt(e2) * x2,
                       e0, e1, e2)
    q0 = t * x0 / (t + e0)
    q1 = t * x1 / (t + e1)
    q2 = t * x2 / (t + e2)
    return math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)


@njit(cache=True, error_model="numpy")
def ellipsoid_point(points, center, rot, axes):
    """``distance.ellipsoid_point_distance``: ``points (n, 3)``, ``center (m, 3)``,
    ``rot (m, 3, 3)``, ``axes (m, 3)`` with ``m`` 1 or ``n``."""
    n = points.shape[0]
    out = np.empty(n)
    for i in range(n):
        ja = _row(i, axes.shape[0])
        x0, x1, x2 = _local(points, i, center, rot, _row(i, center.shape[0]),
                            _row(i, rot.shape[0]))
        e0 = axes[ja, 0] * axes[ja, 0]
        e1 = axes[ja, 1] * axes[ja, 1]
        e2 = axes[ja, 2] * axes[ja, 2]
        out[i] = _ellipsoid_local(x0, x1, x2, e0, e1, e2)
    return out


@njit(cache=True, error_model="numpy")
def _perpendicular_basis(ux, uy, uz):
    """Two unit vectors completing the unit ``u`` to an orthonormal frame."""
    ax, ay, az = abs(ux), abs(uy), abs(uz)
    if ax <= ay and ax <= az:
        wx, wy, wz = 0.0, uz, -uy
    elif ay <= az:
        wx, wy, wz = -uz, 0.0, ux
    else:
        wx, wy, wz = uy, -ux, 0.0
    nn = math.sqrt(wx * wx + wy * wy + wz * wz)
    v1x, v1y, v1z = wx / nn, wy / nn, wz / nn
    return (v1x, v1y, v1z,
            uy * v1z - uz * v1y, uz * v1x - ux * v1z, ux * v1y - uy * v1x)


@njit(cache=True, error_model="numpy")
def _ellipsoid_line(x0, x1, x2, d0, d1, d2, dl2, e0, e1, e2):
    """``reference_distance._ellipsoid_line`` for one row: the line's distance, the
    ``alpha`` of its closest point and whether it meets the closed ellipsoid."""
    dl = math.sqrt(dl2)
    u0, u1, u2 = d0 / dl, d1 / dl, d2 / dl
    v1x, v1y, v1z, v2x, v2y, v2z = _perpendicular_basis(u0, u1, u2)
    px = v1x * x0 + v1y * x1 + v1z * x2
    py = v2x * x0 + v2y * x1 + v2z * x2
    s11 = e0 * v1x * v1x + e1 * v1y * v1y + e2 * v1z * v1z
    s22 = e0 * v2x * v2x + e1 * v2y * v2y + e2 * v2z * v2z
    s12 = e0 * v1x * v2x + e1 * v1y * v2y + e2 * v1z * v2z
    disc = math.hypot(s11 - s22, 2.0 * s12)
    lam1 = 0.5 * (s11 + s22 + disc)
    det = e0 * e1 * e2 * (u0 * u0 / e0 + u1 * u1 / e1 + u2 * u2 / e2)
    lam2 = det / lam1
    if s11 >= s22:
        w1, w2 = 0.5 * (s11 - s22 + disc), s12
    else:
        w1, w2 = s12, 0.5 * (s22 - s11 + disc)
    wn = math.hypot(w1, w2)
    if wn == 0:
        c, s = 1.0, 0.0
    else:
        c, s = w1 / wn, w2 / wn
    r1 = c * px + s * py
    r2 = c * py - s * px
    meets = r1 * r1 / lam1 + r2 * r2 / lam2 <= 1.0
    t = _quadric_root2(math.sqrt(lam1) * r1, math.sqrt(lam2) * r2, lam1, lam2)
    line_d = math.hypot(t * r1 / (t + lam1), t * r2 / (t + lam2))
    n1 = r1 / (t + lam1)
    n2 = r2 / (t + lam2)
    m1 = c * n1 - s * n2
    m2 = s * n1 + c * n2
    nv0 = m1 * v1x + m2 * v2x
    nv1 = m1 * v1y + m2 * v2y
    nv2 = m1 * v1z + m2 * v2z
    scale = math.sqrt(e0 * nv0 * nv0 + e1 * nv1 * nv1 + e2 * nv2 * nv2)
    y0, y1, y2 = e0 * nv0 / scale, e1 * nv1 / scale, e2 * nv2 / scale
    line_a = ((y0 - x0) * d0 + (y1 - x1) * d1 + (y2 - x2) * d2) / dl2
    return line_d, line_a, meets


@njit(cache=True, error_model="numpy")
def _ellipsoid_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2, e0, e1, e2):
    """One row of :func:`ellipsoid_segment` in the principal frame: from ``x0`` to
    ``x1`` (``d``: the rotated ``p1 - p0``), squared semi-axes ``e``; ``(dist, alpha)``."""
    # the scaled quadratic: its minimum over [0, 1] tells whether the segment meets
    s0, s1, s2 = math.sqrt(e0), math.sqrt(e1), math.sqrt(e2)
    q0, q1, q2 = x00 / s0, x01 / s1, x02 / s2
    dq0, dq1, dq2 = d0 / s0, d1 / s1, d2 / s2
    dd = dq0 * dq0 + dq1 * dq1 + dq2 * dq2
    qd = q0 * dq0 + q1 * dq1 + q2 * dq2
    aq = _clip01(-qd / dd if dd > 0 else 0.0)
    h0, h1, h2 = q0 + aq * dq0, q1 + aq * dq1, q2 + aq * dq2
    if h0 * h0 + h1 * h1 + h2 * h2 <= 1.0:
        return 0.0, aq
    f0 = _ellipsoid_local(x00, x01, x02, e0, e1, e2)
    f1 = _ellipsoid_local(x10, x11, x12, e0, e1, e2)
    best = _min(f0, f1)
    a = 1.0 if f1 < f0 else 0.0
    dl2 = d0 * d0 + d1 * d1 + d2 * d2
    if dl2 > 0:
        line_d, line_a, meets = _ellipsoid_line(x00, x01, x02, d0, d1, d2, dl2,
                                                e0, e1, e2)
        if meets:
            # the line meets the ellipsoid (or is within rounding of it): try the
            # segment's most-inside point too
            fq = _ellipsoid_local(x00 + aq * d0, x01 + aq * d1, x02 + aq * d2,
                                  e0, e1, e2)
            if fq < best:
                best, a = fq, aq
        elif line_a >= 0.0 and line_a <= 1.0 and line_d < best:
            best, a = line_d, line_a
    return best, a


@njit(cache=True, error_model="numpy")
def ellipsoid_segment(p0, p1, center, rot, axes):
    """``distance.ellipsoid_segment_distance``: ``(dist, alpha)``, arguments as
    :func:`ellipsoid_point`."""
    n = p0.shape[0]
    dist = np.empty(n)
    alpha = np.empty(n)
    for i in range(n):
        jc, jr, ja = _row(i, center.shape[0]), _row(i, rot.shape[0]), _row(i, axes.shape[0])
        x00, x01, x02 = _local(p0, i, center, rot, jc, jr)
        x10, x11, x12 = _local(p1, i, center, rot, jc, jr)
        d0, d1, d2 = _rotate(rot, jr, p1[i, 0] - p0[i, 0], p1[i, 1] - p0[i, 1],
                             p1[i, 2] - p0[i, 2])
        e0 = axes[ja, 0] * axes[ja, 0]
        e1 = axes[ja, 1] * axes[ja, 1]
        e2 = axes[ja, 2] * axes[ja, 2]
        dist[i], alpha[i] = _ellipsoid_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2,
                                                     e0, e1, e2)
    return dist, alpha


# -- an ellipsoid's margin, decided -----------------------------------------------
#: relative slack of the cheap margin bounds: a bound decides a row only when it holds
#: by more than this, and the exact distance decides the rest (a segment at exactly
#: the margin, which a bound would decide within rounding, among them)
BOUND_HAIR = 1e-9


@njit(cache=True, error_model="numpy")
def _segment_min_norm2(x0, x1, x2, d0, d1, d2, k0, k1, k2):
    """The least of ``|(x + alpha d) / k|^2`` over alpha in [0, 1]."""
    q0, q1, q2 = x0 / k0, x1 / k1, x2 / k2
    dq0, dq1, dq2 = d0 / k0, d1 / k1, d2 / k2
    dd = dq0 * dq0 + dq1 * dq1 + dq2 * dq2
    a = _clip01(-(q0 * dq0 + q1 * dq1 + q2 * dq2) / dd if dd > 0 else 0.0)
    h0, h1, h2 = q0 + a * dq0, q1 + a * dq1, q2 + a * dq2
    return h0 * h0 + h1 * h1 + h2 * h2


@njit(cache=True, error_model="numpy")
def _misses_box(x0, x1, x2, d0, d1, d2, k0, k1, k2):
    """Whether the segment from ``x`` along ``d`` misses the box ``|x_i| <= k_i`` (grown
    by BOUND_HAIR) for sure."""
    lo, hi = 0.0, 1.0
    for x, d, k in ((x0, d0, k0), (x1, d1, k1), (x2, d2, k2)):
        k = k * (1.0 + BOUND_HAIR) + BOUND_HAIR
        if d == 0.0:
            if abs(x) > k:
                return True
            continue
        t1, t2 = (-k - x) / d, (k - x) / d
        if t1 > t2:
            t1, t2 = t2, t1
        lo = _max(lo, t1)
        hi = _min(hi, t2)
        if lo > hi:
            return True
    return False


@njit(cache=True, error_model="numpy")
def _ellipsoid_bounds(x0, x1, x2, d0, d1, d2, a0, a1, a2, m):
    """Whether the segment from principal-frame ``x`` along ``d`` comes closer than
    ``m > 0`` to the ellipsoid of semi-axes ``a``, where a cheap bound tells: 1 yes,
    0 no, -1 not told. The ellipsoid grown by ``m`` lies between the ellipsoid of
    semi-axes ``a + m`` (its support is at most the grown one's) and both the box of
    half-sizes ``a + m`` and the ellipsoid scaled by ``1 + m / min(a)``: a segment
    that clearly enters the first comes too close, one that clearly misses either of
    the others does not."""
    g0, g1, g2 = a0 + m, a1 + m, a2 + m
    if _segment_min_norm2(x0, x1, x2, d0, d1, d2, g0, g1, g2) < 1.0 - BOUND_HAIR:
        return 1
    if _misses_box(x0, x1, x2, d0, d1, d2, g0, g1, g2):
        return 0
    s = 1.0 + m / _min(_min(a0, a1), a2)
    if _segment_min_norm2(x0, x1, x2, d0, d1, d2, s * a0, s * a1, s * a2) > 1.0 + BOUND_HAIR:
        return 0
    return -1


@njit(cache=True, error_model="numpy")
def ellipsoid_within(p0, p1, center, rot, axes, margin, points):
    """The rows of ``p0`` to ``p1`` (``points``: ``p0`` alone, as points) closer than
    ``margin`` (``(1|n,)``, each > 0) to the ellipsoid, most decided by
    :func:`_ellipsoid_bounds` instead of the distance."""
    n = p0.shape[0]
    out = np.empty(n, np.bool_)
    for i in range(n):
        jc, jr, ja = _row(i, center.shape[0]), _row(i, rot.shape[0]), _row(i, axes.shape[0])
        m = margin[_row(i, margin.shape[0])]
        x00, x01, x02, x10, x11, x12, d0, d1, d2 = _local_row(p0, p1, i, center, rot, jc, jr,
                                                              points)
        a0, a1, a2 = axes[ja, 0], axes[ja, 1], axes[ja, 2]
        told = _ellipsoid_bounds(x00, x01, x02, d0, d1, d2, a0, a1, a2, m)
        if told >= 0:
            out[i] = told == 1
        elif points:
            out[i] = _ellipsoid_local(x00, x01, x02, a0 * a0, a1 * a1, a2 * a2) < m
        else:
            dist, _ = _ellipsoid_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2,
                                               a0 * a0, a1 * a1, a2 * a2)
            out[i] = dist < m
    return out


# -- truncated cone --------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _trapezoid_closest(rho, h, rb, rt, L):
    """``reference_distance._trapezoid_closest``: the closest point ``(rho', h')`` of
    the meridian trapezoid to ``(rho, h)``, ``rho >= 0``; itself inside."""
    k = rt - rb
    if h >= 0 and h <= L and rho <= rb + k * (h / L):
        return rho, h
    cb = _min(rho, rb)
    db = (rho - cb) * (rho - cb) + h * h
    ct = _min(rho, rt)
    dt = (rho - ct) * (rho - ct) + (h - L) * (h - L)
    s = _clip01(((rho - rb) * k + h * L) / (k * k + L * L))
    cs_r = rb + s * k
    cs_h = s * L
    ds = (rho - cs_r) * (rho - cs_r) + (h - cs_h) * (h - cs_h)
    if db <= dt and db <= ds:
        return cb, 0.0
    if dt <= ds:
        return ct, L
    return cs_r, cs_h


@njit(cache=True, error_model="numpy")
def _cone_local(x0, x1, x2, rb, rt, L):
    rho = math.hypot(x0, x1)
    cr, ch = _trapezoid_closest(rho, x2, rb, rt, L)
    return math.hypot(rho - cr, x2 - ch)


@njit(cache=True, error_model="numpy")
def cone_point(points, base, rot, dims):
    """``distance.cone_point_distance``: ``dims (m, 3)`` holds ``(r_bottom, r_top,
    height)``; the rest as :func:`ellipsoid_point`."""
    n = points.shape[0]
    out = np.empty(n)
    for i in range(n):
        jd = _row(i, dims.shape[0])
        x0, x1, x2 = _local(points, i, base, rot, _row(i, base.shape[0]),
                            _row(i, rot.shape[0]))
        out[i] = _cone_local(x0, x1, x2, dims[jd, 0], dims[jd, 1], dims[jd, 2])
    return out


@njit(cache=True, error_model="numpy")
def _big_d(a, px, py, dx, dy, r0, kd):
    x, y, r = px + a * dx, py + a * dy, r0 - kd * a
    return x * x + y * y - r * r


@njit(cache=True, error_model="numpy")
def _cone_deepest(px, py, ph, dx, dy, dh, rb, rt, L):
    """``reference_distance._cone_deepest`` for one row: whether the segment meets the
    open cone, and the ``alpha`` of its most-inside point."""
    if dh == 0.0:
        in_slab = ph > 0 and ph < L
        lo, hi = 0.0, 1.0
    else:
        aa, ab = -ph / dh, (L - ph) / dh
        a_in, a_out = _min(aa, ab), _max(aa, ab)
        in_slab = a_out > 0 and a_in < 1.0
        lo, hi = _clip01(a_in), _clip01(a_out)
    k = (rb - rt) / L
    r0 = rb - k * ph
    kd = k * dh
    a0 = dx * dx + dy * dy - kd * kd
    a1 = 2.0 * (px * dx + py * dy + kd * r0)
    av = -a1 / (2.0 * a0) if a0 > 0 else lo
    av = _min(_max(av, lo), hi)
    best, value = lo, _big_d(lo, px, py, dx, dy, r0, kd)
    v = _big_d(hi, px, py, dx, dy, r0, kd)
    if v < value:
        best = hi
    value = _min(v, value)
    v = _big_d(av, px, py, dx, dy, r0, kd)
    if v < value:
        best = av
    value = _min(v, value)
    return in_slab and value < 0, best


@njit(cache=True, error_model="numpy")
def _cone_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2, rb, rt, L):
    """One row of :func:`cone_segment` in the cone's frame: from ``x0`` to ``x1``
    (``d``: the rotated ``p1 - p0``); ``(dist, alpha)``."""
    hit, deepest = _cone_deepest(x00, x01, x02, d0, d1, d2, rb, rt, L)
    if hit:  # a segment through the open interior is exactly 0, at its most-inside point
        return 0.0, deepest
    lo, hi = 0.0, 1.0
    for _ in range(BISECT_CONE):
        mid = 0.5 * (lo + hi)
        x, y, h = x00 + mid * d0, x01 + mid * d1, x02 + mid * d2
        rho = math.hypot(x, y)
        cr, ch = _trapezoid_closest(rho, h, rb, rt, L)
        shrink = 1.0 - cr / rho if rho > 0 else 0.0
        g = (d0 * x + d1 * y) * shrink + d2 * (h - ch)
        if g < 0:
            lo = mid
        else:
            hi = mid
    fm = _cone_local(x00 + hi * d0, x01 + hi * d1, x02 + hi * d2, rb, rt, L)
    f0 = _cone_local(x00, x01, x02, rb, rt, L)
    f1 = _cone_local(x10, x11, x12, rb, rt, L)
    return (_min(_min(f0, f1), fm),
            0.0 if f0 <= _min(f1, fm) else (1.0 if f1 <= fm else hi))


@njit(cache=True, error_model="numpy")
def cone_segment(p0, p1, base, rot, dims):
    """``distance.cone_segment_distance``: ``(dist, alpha)``, arguments as
    :func:`cone_point`."""
    n = p0.shape[0]
    dist = np.empty(n)
    alpha = np.empty(n)
    for i in range(n):
        jc, jr, jd = _row(i, base.shape[0]), _row(i, rot.shape[0]), _row(i, dims.shape[0])
        rb, rt, L = dims[jd, 0], dims[jd, 1], dims[jd, 2]
        x00, x01, x02 = _local(p0, i, base, rot, jc, jr)
        x10, x11, x12 = _local(p1, i, base, rot, jc, jr)
        d0, d1, d2 = _rotate(rot, jr, p1[i, 0] - p0[i, 0], p1[i, 1] - p0[i, 1],
                             p1[i, 2] - p0[i, 2])
        dist[i], alpha[i] = _cone_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2,
                                                rb, rt, L)
    return dist, alpha


@njit(cache=True, error_model="numpy")
def _cone_bounds(x0, x1, x2, d0, d1, d2, rb, rt, L, m):
    """Whether the segment from cone-frame ``x`` along ``d`` comes closer than ``m > 0``
    to the cone, where a cheap bound tells: 1 yes, 0 no, -1 not told (as
    :func:`_ellipsoid_bounds`). Each bound is a cylinder or slab whose open interior
    :func:`_cone_deepest` tests, with a hair ``e`` to spare:

    * outer: the cylinder of radius ``max(rb, rt) + m + e`` over ``-m - e < h <
      L + m + e`` holds every point within ``m``;
    * inner: the slab ``0 < h < L`` within both radii grown by ``m - e`` (closer
      than ``m`` across to the side at its height), and the cylinder of radius
      ``min(rb, rt) - e`` over ``-m + e < h < L + m - e`` (inside, or closer than
      ``m`` straight across a cap)."""
    e = BOUND_HAIR * (m + _max(rb, rt) + L)
    far = m + e
    if not _cone_deepest(x0, x1, x2 + far, d0, d1, d2, _max(rb, rt) + far, _max(rb, rt) + far,
                         L + 2.0 * far)[0]:
        return 0
    grow = m - e
    if grow > 0:
        if _cone_deepest(x0, x1, x2, d0, d1, d2, rb + grow, rt + grow, L)[0]:
            return 1
        r = _min(rb, rt) - e
        if r > 0 and _cone_deepest(x0, x1, x2 + grow, d0, d1, d2, r, r, L + 2.0 * grow)[0]:
            return 1
    return -1


@njit(cache=True, error_model="numpy")
def cone_within(p0, p1, base, rot, dims, margin, points):
    """The rows of ``p0`` to ``p1`` (``points``: ``p0`` alone, as points) closer than
    ``margin`` to the cone, most decided by :func:`_cone_bounds` instead of the
    distance."""
    n = p0.shape[0]
    out = np.empty(n, np.bool_)
    for i in range(n):
        jc, jr, jd = _row(i, base.shape[0]), _row(i, rot.shape[0]), _row(i, dims.shape[0])
        rb, rt, L = dims[jd, 0], dims[jd, 1], dims[jd, 2]
        m = margin[_row(i, margin.shape[0])]
        x00, x01, x02, x10, x11, x12, d0, d1, d2 = _local_row(p0, p1, i, base, rot, jc, jr,
                                                              points)
        told = _cone_bounds(x00, x01, x02, d0, d1, d2, rb, rt, L, m)
        if told >= 0:
            out[i] = told == 1
        elif points:
            out[i] = _cone_local(x00, x01, x02, rb, rt, L) < m
        else:
            dist, _ = _cone_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2, rb, rt, L)
            out[i] = dist < m
    return out


# -- convex polytope ----------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _unit_planes(normals, offsets, jn, jo, nh, bh):
    """``reference_distance._unit_planes`` of one row into ``nh (k, 3)``, ``bh (k,)``."""
    for p in range(nh.shape[0]):
        a, b, c = normals[jn, p, 0], normals[jn, p, 1], normals[jn, p, 2]
        size = math.sqrt(a * a + b * b + c * c)
        if size > 0:
            nh[p, 0], nh[p, 1], nh[p, 2] = a / size, b / size, c / size
            bh[p] = offsets[jo, p] / size
        else:
            nh[p, 0], nh[p, 1], nh[p, 2] = 0.0, 0.0, 0.0
            bh[p] = 1.0


@njit(cache=True, error_model="numpy")
def _polytope_edges(nh, bh, ea, eab, evalid):
    """``reference_distance._polytope_edges``: every plane pair's common line clipped
    by the other (closed) half-spaces, into ends ``ea (E, 3)``, directions
    ``eab (E, 3)`` and ``evalid (E,)``, the pairs in ``np.triu_indices`` order."""
    k = nh.shape[0]
    e = 0
    for i in range(k):
        ax, ay, az = nh[i, 0], nh[i, 1], nh[i, 2]
        for j in range(i + 1, k):
            bx, by, bz = nh[j, 0], nh[j, 1], nh[j, 2]
            wx, wy, wz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
            w2 = wx * wx + wy * wy + wz * wz
            line = w2 > 1e-24
            inv = 1.0 / (w2 if line else 1.0)
            bi, bj = bh[i] * inv, bh[j] * inv
            x0 = bi * (by * wz - bz * wy) + bj * (wy * az - wz * ay)
            x1 = bi * (bz * wx - bx * wz) + bj * (wz * ax - wx * az)
            x2 = bi * (bx * wy - by * wx) + bj * (wx * ay - wy * ax)
            upper, lower = np.inf, -np.inf
            outside = False
            for p in range(k):
                if p == i or p == j:
                    continue
                den = wx * nh[p, 0] + wy * nh[p, 1] + wz * nh[p, 2]
                num = bh[p] - (x0 * nh[p, 0] + x1 * nh[p, 1] + x2 * nh[p, 2])
                ratio = num / (1.0 if den == 0 else den)
                if den > 0:
                    upper = _min(upper, ratio)
                elif den < 0:
                    lower = _max(lower, ratio)
                elif den == 0 and num < 0:
                    outside = True
            valid = (line and not outside and lower <= upper and math.isfinite(lower)
                     and math.isfinite(upper))
            lo = lower if valid else 0.0
            span = (upper if valid else 0.0) - lo
            ea[e, 0], ea[e, 1], ea[e, 2] = x0 + lo * wx, x1 + lo * wy, x2 + lo * wz
            eab[e, 0], eab[e, 1], eab[e, 2] = span * wx, span * wy, span * wz
            evalid[e] = valid
            e += 1


@njit(cache=True, error_model="numpy")
def _gram(nh, gram):
    k = nh.shape[0]
    for i in range(k):
        for j in range(k):
            gram[i, j] = 1.0 if i == j else (nh[i, 0] * nh[j, 0] + nh[i, 1] * nh[j, 1]
                                             + nh[i, 2] * nh[j, 2])


@njit(cache=True, error_model="numpy")
def _point_segment(x0, x1, x2, ea, eab, e):
    """Distance from a point to edge ``e`` (``distance._point_segment``)."""
    wx, wy, wz = x0 - ea[e, 0], x1 - ea[e, 1], x2 - ea[e, 2]
    bx, by, bz = eab[e, 0], eab[e, 1], eab[e, 2]
    ll = bx * bx + by * by + bz * bz
    s = _clip01((wx * bx + wy * by + wz * bz) / (ll if ll > 0 else 1.0))
    wx, wy, wz = wx - s * bx, wy - s * by, wz - s * bz
    return math.sqrt(wx * wx + wy * wy + wz * wz)


@njit(cache=True, error_model="numpy")
def _polytope_local(x0, x1, x2, nh, bh, gram, ea, eab, evalid, sd):
    """``reference_distance._Polytope.point_distance`` for one principal-frame point
    (``sd``: scratch ``(k,)``)."""
    k = nh.shape[0]
    inside = True
    for p in range(k):
        sd[p] = x0 * nh[p, 0] + x1 * nh[p, 1] + x2 * nh[p, 2] - bh[p]
        inside = inside and sd[p] <= 0
    if inside:
        return 0.0
    # the projection on plane i lies in the polytope: sd_j - sd_i g_ij <= 0 for all j
    face = np.inf
    for p in range(k):
        if not sd[p] > 0:
            continue
        fits = True
        for q in range(k):
            if not sd[q] - sd[p] * gram[p, q] <= 0:
                fits = False
                break
        if fits:
            face = _min(face, sd[p])
    edge = np.inf
    for e in range(evalid.shape[0]):
        if evalid[e]:
            edge = _min(edge, _point_segment(x0, x1, x2, ea, eab, e))
    return _min(face, edge)


@njit(cache=True, error_model="numpy")
def _segment_edge(px, py, pz, ux, uy, uz, ea, eab, e):
    """Distance between the segment ``p + s u`` and edge ``e``, and ``s``
    (``distance._segment_segment``)."""
    qx, qy, qz = ea[e, 0], ea[e, 1], ea[e, 2]
    vx, vy, vz = eab[e, 0], eab[e, 1], eab[e, 2]
    nx = uy * vz - uz * vy
    ny = uz * vx - ux * vz
    nz = ux * vy - uy * vx
    n2 = nx * nx + ny * ny + nz * nz
    wx, wy, wz = qx - px, qy - py, qz - pz
    num = (wy * vz - wz * vy) * nx + (wz * vx - wx * vz) * ny + (wx * vy - wy * vx) * nz
    vv = vx * vx + vy * vy + vz * vz
    uu = ux * ux + uy * uy + uz * uz
    s = _clip01(num / n2 if n2 > 0 else 0.0)
    t = _clip01(((s * ux - wx) * vx + (s * uy - wy) * vy + (s * uz - wz) * vz)
                / (vv if vv > 0 else 1.0))
    ax, ay, az = wx + t * vx, wy + t * vy, wz + t * vz
    s = _clip01((ax * ux + ay * uy + az * uz) / (uu if uu > 0 else 1.0))
    ax, ay, az = ax - s * ux, ay - s * uy, az - s * uz
    return math.sqrt(ax * ax + ay * ay + az * az), s


@njit(cache=True, error_model="numpy")
def _same_planes(normals, offsets, jn, jo, last_n, last_o):
    """Whether row ``(jn, jo)``'s planes equal those of the last row set up."""
    for p in range(last_o.shape[0]):
        if offsets[jo, p] != last_o[p]:
            return False
        for c in range(3):
            if normals[jn, p, c] != last_n[p, c]:
                return False
    return True


@njit(cache=True, error_model="numpy")
def _set_planes(normals, offsets, jn, jo, last_n, last_o, nh, bh, gram, ea, eab, evalid):
    for p in range(last_o.shape[0]):
        last_o[p] = offsets[jo, p]
        for c in range(3):
            last_n[p, c] = normals[jn, p, c]
    _unit_planes(normals, offsets, jn, jo, nh, bh)
    _polytope_edges(nh, bh, ea, eab, evalid)
    _gram(nh, gram)


@njit(cache=True, error_model="numpy")
def _plane_scratch(k):
    """The polytope kernels' scratch for ``k`` planes: the unit planes ``nh``, ``bh``,
    the last row's planes (set up again only on a change), their Gram matrix, the
    signed distances, and the edges ``ea``, ``eab``, ``evalid``."""
    ne = k * (k - 1) // 2
    return (np.empty((k, 3)), np.empty(k), np.empty((k, 3)), np.empty(k), np.empty((k, k)),
            np.empty(k), np.empty((ne, 3)), np.empty((ne, 3)), np.zeros(ne, np.bool_))


@njit(cache=True, error_model="numpy")
def polytope_point(points, center, rot, normals, offsets):
    """``distance.polytope_point_distance``: ``normals (m, k, 3)``, ``offsets
    (m, k)`` (each ``m`` 1 or ``n``); the rest as :func:`ellipsoid_point`. A row's
    edges are set up again only when its planes differ from the previous row's."""
    n = points.shape[0]
    k = normals.shape[1]
    out = np.empty(n)
    nh, bh, last_n, last_o, gram, sd, ea, eab, evalid = _plane_scratch(k)
    for i in range(n):
        jn, jo = _row(i, normals.shape[0]), _row(i, offsets.shape[0])
        if i == 0 or not _same_planes(normals, offsets, jn, jo, last_n, last_o):
            _set_planes(normals, offsets, jn, jo, last_n, last_o, nh, bh, gram, ea, eab, evalid)
        x0, x1, x2 = _local(points, i, center, rot, _row(i, center.shape[0]),
                            _row(i, rot.shape[0]))
        out[i] = _polytope_local(x0, x1, x2, nh, bh, gram, ea, eab, evalid, sd)
    return out


@njit(cache=True, error_model="numpy")
def _polytope_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2, nh, bh, gram, ea, eab,
                            evalid, sd):
    """One row of :func:`polytope_segment` in the polytope's frame, its unit planes
    and edges set up (:func:`_set_planes`); ``(dist, alpha)``."""
    k = nh.shape[0]
    # closed Cyrus-Beck clipping, n . d from the ends to keep the two consistent
    upper, lower = np.inf, -np.inf
    hit = True
    for p in range(k):
        s0 = x00 * nh[p, 0] + x01 * nh[p, 1] + x02 * nh[p, 2] - bh[p]
        s1 = x10 * nh[p, 0] + x11 * nh[p, 1] + x12 * nh[p, 2] - bh[p]
        num = -s0
        den = s1 + num
        ratio = num / (1.0 if den == 0 else den)
        if den > 0:
            upper = _min(upper, ratio)
        elif den < 0:
            lower = _max(lower, ratio)
        hit = hit and (den != 0 or num >= 0)
    upper = _min(upper, 1.0)
    lower = _max(lower, 0.0)
    if hit and lower <= upper:
        return 0.0, 0.5 * (lower + upper)
    f0 = _polytope_local(x00, x01, x02, nh, bh, gram, ea, eab, evalid, sd)
    f1 = _polytope_local(x10, x11, x12, nh, bh, gram, ea, eab, evalid, sd)
    # the nearest edge, np.argmin's way: the first least, NaN first
    edge, edge_a = np.inf, np.inf
    first = True
    for e in range(ea.shape[0]):
        if evalid[e]:
            de, se = _segment_edge(x00, x01, x02, d0, d1, d2, ea, eab, e)
        else:
            de, se = np.inf, np.inf
        if first or de < edge or (de != de and edge == edge):
            edge, edge_a = de, se
            first = False
    return (_min(_min(f0, f1), edge),
            0.0 if f0 <= _min(f1, edge) else (1.0 if f1 <= edge else edge_a))


@njit(cache=True, error_model="numpy")
def polytope_segment(p0, p1, center, rot, normals, offsets):
    """``distance.polytope_segment_distance``: ``(dist, alpha)``, arguments as
    :func:`polytope_point`."""
    n = p0.shape[0]
    k = normals.shape[1]
    dist = np.empty(n)
    alpha = np.empty(n)
    nh, bh, last_n, last_o, gram, sd, ea, eab, evalid = _plane_scratch(k)
    for i in range(n):
        jn, jo = _row(i, normals.shape[0]), _row(i, offsets.shape[0])
        if i == 0 or not _same_planes(normals, offsets, jn, jo, last_n, last_o):
            _set_planes(normals, offsets, jn, jo, last_n, last_o, nh, bh, gram, ea, eab, evalid)
        jc, jr = _row(i, center.shape[0]), _row(i, rot.shape[0])
        x00, x01, x02 = _local(p0, i, center, rot, jc, jr)
        x10, x11, x12 = _local(p1, i, center, rot, jc, jr)
        d0, d1, d2 = _rotate(rot, jr, p1[i, 0] - p0[i, 0], p1[i, 1] - p0[i, 1],
                             p1[i, 2] - p0[i, 2])
        dist[i], alpha[i] = _polytope_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2,
                                                    nh, bh, gram, ea, eab, evalid, sd)
    return dist, alpha


@njit(cache=True, error_model="numpy")
def _polytope_far(x00, x01, x02, x10, x11, x12, nh, bh, m):
    """Whether the segment from ``x0`` to ``x1`` misses the polytope with every unit
    plane pushed out by ``m`` and a hair (which holds every point within ``m``):
    clearly farther than ``m``."""
    lower, upper = 0.0, 1.0
    for p in range(nh.shape[0]):
        if nh[p, 0] == 0.0 and nh[p, 1] == 0.0 and nh[p, 2] == 0.0:
            continue  # a padding row (no plane)
        b = bh[p] + m + BOUND_HAIR * (m + abs(bh[p]))
        s0 = x00 * nh[p, 0] + x01 * nh[p, 1] + x02 * nh[p, 2] - b
        s1 = x10 * nh[p, 0] + x11 * nh[p, 1] + x12 * nh[p, 2] - b
        if s0 > 0 and s1 > 0:
            return True
        if s0 > 0:
            lower = _max(lower, s0 / (s0 - s1))
        elif s1 > 0:
            upper = _min(upper, s0 / (s0 - s1))
        if lower > upper:
            return True
    return False


@njit(cache=True, error_model="numpy")
def polytope_within(p0, p1, center, rot, normals, offsets, margin, points):
    """The rows of ``p0`` to ``p1`` (``points``: ``p0`` alone, as points) closer than
    ``margin`` to the polytope; the rows that miss it grown by the margin
    (:func:`_polytope_far`) decided without the distance."""
    n = p0.shape[0]
    k = normals.shape[1]
    out = np.empty(n, np.bool_)
    nh, bh, last_n, last_o, gram, sd, ea, eab, evalid = _plane_scratch(k)
    for i in range(n):
        jn, jo = _row(i, normals.shape[0]), _row(i, offsets.shape[0])
        if i == 0 or not _same_planes(normals, offsets, jn, jo, last_n, last_o):
            _set_planes(normals, offsets, jn, jo, last_n, last_o, nh, bh, gram, ea, eab, evalid)
        jc, jr = _row(i, center.shape[0]), _row(i, rot.shape[0])
        m = margin[_row(i, margin.shape[0])]
        x00, x01, x02, x10, x11, x12, d0, d1, d2 = _local_row(p0, p1, i, center, rot, jc, jr,
                                                              points)
        if _polytope_far(x00, x01, x02, x10, x11, x12, nh, bh, m):
            out[i] = False
        elif points:
            out[i] = _polytope_local(x00, x01, x02, nh, bh, gram, ea, eab, evalid, sd) < m
        else:
            dist, _ = _polytope_segment_local(x00, x01, x02, x10, x11, x12, d0, d1, d2, nh,
                                              bh, gram, ea, eab, evalid, sd)
            out[i] = dist < m
    return out


# -- arguments of the types the wrappers pass, for the search's prepare() ----------
_P = np.zeros((1, 3))
_R = np.eye(3)[None].copy()
PREPARE = (
    (ellipsoid_point, (_P, _P, _R, _P)),
    (ellipsoid_segment, (_P, _P, _P, _R, _P)),
    (ellipsoid_within, (_P, _P, _P, _R, _P, np.ones(1), False)),
    (cone_point, (_P, _P, _R, _P)),
    (cone_segment, (_P, _P, _P, _R, _P)),
    (cone_within, (_P, _P, _P, _R, _P, np.ones(1), False)),
    (polytope_point, (_P, _P, _R, np.zeros((1, 6, 3)), np.zeros((1, 6)))),
    (polytope_segment, (_P, _P, _P, _R, np.zeros((1, 6, 3)), np.zeros((1, 6)))),
    (polytope_within, (_P, _P, _P, _R, np.zeros((1, 6, 3)), np.zeros((1, 6)), np.ones(1),
                       False)),
)
