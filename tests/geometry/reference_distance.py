"""The numpy twins of the compiled exact distances of :mod:`traj4d.geometry.distance`.

The library computes the ellipsoid, cone and polytope distances with the compiled
row loops of :mod:`traj4d.geometry.distance_kernels`; these functions run the same
algorithms (the module docstring of ``distance.py`` says how each kind is solved)
vectorized over rows in numpy, and are the reference the tests compare the
compiled ones against (``test_distance_kernels.py``). They take the arguments of the
public functions of the same names. Nothing in ``src/`` imports this module.
"""

from __future__ import annotations

import numpy as np

from traj4d.geometry.distance import Comps, _cone_params, _point_segment, _segment_segment
from traj4d.geometry.kernels import apply_rotation

# the iteration counts; distance_kernels.py has its own (numba freezes the globals of
# its file), test_distance_kernels.py holds the two equal
BISECT_ROOT = 44  # bisections of the ellipsoid root bracket (then Newton polishes)
NEWTON_ROOT = 3
BISECT_CONE = 48  # bisections of alpha for the cone: 2^-48 of the segment
ROWS = 16384  # rows per chunk: temporaries under ~60 MB


def _local(points, center, rot) -> Comps:
    """Principal-frame components of ``points`` as three contiguous ``(n,)`` arrays."""
    x = apply_rotation(rot, np.asarray(points, float) - center)
    xt = np.ascontiguousarray(x.T)
    return xt[0], xt[1], xt[2]


def _vec(rot, v) -> Comps:
    x = apply_rotation(rot, v)
    xt = np.ascontiguousarray(x.T)
    return xt[0], xt[1], xt[2]


def _by_rows(impl, rows: tuple, params: tuple, base: tuple[int, ...], outs: int):
    """``impl(*rows, *params)`` over chunks of ``ROWS`` rows; a parameter whose
    ``ndim`` exceeds its shared form's (``base``) is per row and sliced along."""
    rows = tuple(np.asarray(r, float) for r in rows)
    n = rows[0].shape[0]
    if n <= ROWS:
        return impl(*rows, *params)
    params = tuple(np.asarray(p, float) for p in params)
    per_row = [p.ndim > b for p, b in zip(params, base, strict=True)]
    res = [np.empty(n) for _ in range(outs)]
    for s in range(0, n, ROWS):
        sl = slice(s, s + ROWS)
        got = impl(*(r[sl] for r in rows),
                   *(p[sl] if pr else p for p, pr in zip(params, per_row, strict=True)))
        for out, g in zip(res, got if outs > 1 else (got,), strict=True):
            out[sl] = g
    return tuple(res) if outs > 1 else res[0]


def _param(a, k: int) -> list[np.ndarray]:
    """The ``k`` components of a ``(k,)`` or ``(n, k)`` parameter (scalars or ``(n,)``)."""
    a = np.asarray(a, float)
    return [a[..., i] for i in range(k)]


def _quadric_root(a: list[np.ndarray], e2: list[np.ndarray]) -> np.ndarray:
    """``t >= 0`` with ``sum (a_i / (t + e2_i))^2 = 1`` where the sum at 0 exceeds 1
    (a point outside an ellipse/ellipsoid with squared semi-axes ``e2`` and
    ``a_i = e_i p_i``), else 0. Never above the root (a lower estimate).

    Bracket: every term is at most 1 at the root, so ``t >= |a_i| - e2_i``; and
    the sum is at most ``|a|^2 / (t + min e2)^2``, so ``t <= |a| - min e2``.
    """
    aa = [np.abs(x) for x in a]

    def excess(t):
        s = (aa[0] / (t + e2[0])) ** 2
        for x, e in zip(aa[1:], e2[1:], strict=True):
            s = s + (x / (t + e)) ** 2
        return s - 1.0

    outside = excess(0.0) > 0
    lo = aa[0] - e2[0]
    for x, e in zip(aa[1:], e2[1:], strict=True):
        lo = np.maximum(lo, x - e)
    norm = np.sqrt(sum(x * x for x in aa))
    emin = e2[0]
    for e in e2[1:]:
        emin = np.minimum(emin, e)
    lo = np.where(outside, np.maximum(lo, 0.0), 0.0)
    hi = np.where(outside, np.maximum(norm - emin, lo), 0.0)
    for _ in range(BISECT_ROOT):
        mid = 0.5 * (lo + hi)
        pos = excess(mid) > 0
        lo = np.where(pos, mid, lo)
        hi = np.where(pos, hi, mid)
    t = lo
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(NEWTON_ROOT):
            r = [x / (t + e) for x, e in zip(aa, e2, strict=True)]
            f = sum(x * x for x in r) - 1.0
            fp = -2.0 * sum(x * x / (t + e) for x, e in zip(r, e2, strict=True))
            step = np.where(f > 0, f / np.where(f > 0, fp, -1.0), 0.0)
            t = np.minimum(t - step, hi)
    return t


def _ellipsoid_local_distance(x: Comps, e2: list[np.ndarray]) -> np.ndarray:
    """Distance from principal-frame points to the (closed) ellipsoid."""
    e = [np.sqrt(v) for v in e2]
    t = _quadric_root([ei * xi for ei, xi in zip(e, x, strict=True)], e2)
    s = sum((t * xi / (t + ei)) ** 2 for xi, ei in zip(x, e2, strict=True))
    return np.sqrt(s)


def ellipsoid_point_distance(points, center, rot, axes) -> np.ndarray:
    """:func:`traj4d.geometry.distance.ellipsoid_point_distance`, in numpy."""
    return _by_rows(_ellipsoid_point, (points,), (center, rot, axes), (1, 2, 1), 1)


def _ellipsoid_point(points, center, rot, axes):
    x = _local(points, center, rot)
    e2 = [v * v for v in _param(axes, 3)]
    return _ellipsoid_local_distance(x, e2)


def _perpendicular_basis(ux, uy, uz):
    """Two unit vectors completing the unit ``u`` to an orthonormal frame."""
    ax, ay, az = np.abs(ux), np.abs(uy), np.abs(uz)
    kx = (ax <= ay) & (ax <= az)
    ky = ~kx & (ay <= az)
    # u x e_k for the axis least aligned with u
    wx = np.where(kx, 0.0, np.where(ky, -uz, uy))
    wy = np.where(kx, uz, np.where(ky, 0.0, -ux))
    wz = np.where(kx, -uy, np.where(ky, ux, 0.0))
    n = np.sqrt(wx * wx + wy * wy + wz * wz)
    v1 = (wx / n, wy / n, wz / n)
    v2 = (uy * v1[2] - uz * v1[1], uz * v1[0] - ux * v1[2], ux * v1[1] - uy * v1[0])
    return v1, v2


def ellipsoid_segment_distance(p0, p1, center, rot, axes) -> tuple[np.ndarray, np.ndarray]:
    """:func:`traj4d.geometry.distance.ellipsoid_segment_distance`, in numpy."""
    return _by_rows(_ellipsoid_segment, (p0, p1), (center, rot, axes), (1, 2, 1), 2)


def _ellipsoid_segment(p0, p1, center, rot, axes):
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    n = p0.shape[0]
    x0 = _local(p0, center, rot)
    x1 = _local(p1, center, rot)
    d = _vec(rot, p1 - p0)
    e2 = [np.broadcast_to(v * v, (n,)) for v in _param(axes, 3)]
    with np.errstate(divide="ignore", invalid="ignore"):
        # the scaled quadratic: its minimum over [0, 1] tells whether the segment meets
        q0 = [xi / np.sqrt(ei) for xi, ei in zip(x0, e2, strict=True)]
        dq = [di / np.sqrt(ei) for di, ei in zip(d, e2, strict=True)]
        dd = sum(v * v for v in dq)
        qd = sum(a * b for a, b in zip(q0, dq, strict=True))
        aq = np.clip(np.where(dd > 0, -qd / np.where(dd > 0, dd, 1.0), 0.0), 0.0, 1.0)
        hit = sum((a + aq * b) ** 2 for a, b in zip(q0, dq, strict=True)) <= 1.0

        f0 = _ellipsoid_local_distance(x0, e2)
        f1 = _ellipsoid_local_distance(x1, e2)
        dist = np.minimum(f0, f1)
        alpha = np.where(f1 < f0, 1.0, 0.0)

        dl2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        rows = np.nonzero(~hit & (dl2 > 0))[0]
        if rows.size:
            line_d, line_a, meets = _ellipsoid_line(
                [c[rows] for c in x0], [c[rows] for c in d], dl2[rows], [c[rows] for c in e2])
            use = ~meets & (line_a >= 0.0) & (line_a <= 1.0) & (line_d < dist[rows])
            dist[rows] = np.where(use, line_d, dist[rows])
            alpha[rows] = np.where(use, line_a, alpha[rows])
            # the line meets the ellipsoid (or is within rounding of it): try the
            # segment's most-inside point too
            sub = rows[meets]
            if sub.size:
                a = aq[sub]
                xq = tuple(x0[i][sub] + a * d[i][sub] for i in range(3))
                fq = _ellipsoid_local_distance(xq, [c[sub] for c in e2])
                better = fq < dist[sub]
                dist[sub] = np.where(better, fq, dist[sub])
                alpha[sub] = np.where(better, a, alpha[sub])
    dist = np.where(hit, 0.0, dist)
    alpha = np.where(hit, aq, alpha)
    return dist, alpha


def _ellipsoid_line(x0, d, dl2, e2):
    """The line ``x0 + alpha d``'s distance to the ellipsoid via its shadow ellipse
    on the plane normal to ``d``; ``alpha`` of the line's closest point and
    whether the line meets the (closed) ellipsoid."""
    dl = np.sqrt(dl2)
    u = [c / dl for c in d]
    v1, v2 = _perpendicular_basis(*u)
    px = sum(a * b for a, b in zip(v1, x0, strict=True))
    py = sum(a * b for a, b in zip(v2, x0, strict=True))
    s11 = sum(e * a * a for e, a in zip(e2, v1, strict=True))
    s22 = sum(e * a * a for e, a in zip(e2, v2, strict=True))
    s12 = sum(e * a * b for e, a, b in zip(e2, v1, v2, strict=True))
    # eigenvalues of the shadow's shape matrix without cancellation: the determinant
    # is prod(e2) * sum(u_i^2 / e2_i) (Cauchy-Binet)
    disc = np.hypot(s11 - s22, 2.0 * s12)
    lam1 = 0.5 * (s11 + s22 + disc)
    det = e2[0] * e2[1] * e2[2] * sum(c * c / e for c, e in zip(u, e2, strict=True))
    lam2 = det / lam1
    big = s11 >= s22
    w1 = np.where(big, 0.5 * (s11 - s22 + disc), s12)
    w2 = np.where(big, s12, 0.5 * (s22 - s11 + disc))
    wn = np.hypot(w1, w2)
    round_ = wn == 0
    c = np.where(round_, 1.0, w1 / np.where(round_, 1.0, wn))
    s = np.where(round_, 0.0, w2 / np.where(round_, 1.0, wn))
    r1 = c * px + s * py
    r2 = c * py - s * px
    meets = r1 * r1 / lam1 + r2 * r2 / lam2 <= 1.0
    t = _quadric_root([np.sqrt(lam1) * r1, np.sqrt(lam2) * r2], [lam1, lam2])
    line_d = np.hypot(t * r1 / (t + lam1), t * r2 / (t + lam2))
    # the outward normal at the shadow's closest point, lifted to the ellipsoid's
    # support point in that direction: the line's closest pair
    n1 = r1 / (t + lam1)
    n2 = r2 / (t + lam2)
    m1 = c * n1 - s * n2
    m2 = s * n1 + c * n2
    nv = [m1 * a + m2 * b for a, b in zip(v1, v2, strict=True)]
    scale = np.sqrt(sum(e * v * v for e, v in zip(e2, nv, strict=True)))
    y = [e * v / scale for e, v in zip(e2, nv, strict=True)]
    line_a = sum((yi - xi) * di for yi, xi, di in zip(y, x0, d, strict=True)) / dl2
    return line_d, line_a, meets


def _unit_planes(normals, offsets):
    """Unit normals and offsets; zero rows (padding) become ``0 . x <= 1``."""
    nrm = np.asarray(normals, float)
    off = np.asarray(offsets, float)
    size = np.linalg.norm(nrm, axis=-1)
    ok = size > 0
    safe = np.where(ok, size, 1.0)
    return np.where(ok[..., None], nrm / safe[..., None], 0.0), np.where(ok, off / safe, 1.0)


def _polytope_edges(nh: np.ndarray, bh: np.ndarray):
    """The edges of a bounded convex polytope ``nh @ x <= bh`` (unit normals
    ``(k, 3) | (n, k, 3)``, offsets ``(k,) | (n, k)``), as components.

    For every pair of planes, their common line clipped by the other (closed)
    half-spaces: ends ``a``, direction ``ab`` (3 arrays ``(..., E)``) and ``valid``;
    E = k (k - 1) / 2 pairs, some empty (invalid) or a single vertex (harmless:
    every point returned lies on the polytope).
    """
    k = nh.shape[-2]
    ii, jj = np.triu_indices(k, 1)
    nx, ny, nz = (np.ascontiguousarray(nh[..., i]) for i in range(3))
    ax, ay, az = nx[..., ii], ny[..., ii], nz[..., ii]
    bx, by, bz = nx[..., jj], ny[..., jj], nz[..., jj]
    wx, wy, wz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    w2 = wx * wx + wy * wy + wz * wz
    line = w2 > 1e-24
    inv = 1.0 / np.where(line, w2, 1.0)
    bi, bj = bh[..., ii] * inv, bh[..., jj] * inv
    # a point of both planes: (b_i (n_j x w) + b_j (w x n_i)) / |w|^2
    x0 = (bi * (by * wz - bz * wy) + bj * (wy * az - wz * ay),
          bi * (bz * wx - bx * wz) + bj * (wz * ax - wx * az),
          bi * (bx * wy - by * wx) + bj * (wx * ay - wy * ax))
    upper = np.full(np.broadcast(x0[0], bh[..., :1]).shape, np.inf)
    lower = -upper
    outside = np.zeros(upper.shape, bool)
    for p in range(k):
        den = wx * nx[..., p, None] + wy * ny[..., p, None] + wz * nz[..., p, None]
        num = bh[..., p, None] - (x0[0] * nx[..., p, None] + x0[1] * ny[..., p, None]
                                  + x0[2] * nz[..., p, None])
        other = (ii != p) & (jj != p)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = num / np.where(den == 0, 1.0, den)
        upper = np.where(other & (den > 0), np.minimum(upper, ratio), upper)
        lower = np.where(other & (den < 0), np.maximum(lower, ratio), lower)
        outside |= other & (den == 0) & (num < 0)
    valid = line & ~outside & (lower <= upper) & np.isfinite(lower) & np.isfinite(upper)
    lo = np.where(valid, lower, 0.0)
    span = np.where(valid, upper, 0.0) - lo
    a = [c + lo * w for c, w in zip(x0, (wx, wy, wz), strict=True)]
    ab = [span * w for w in (wx, wy, wz)]
    return a, ab, valid


def _collapse(a: np.ndarray, base: int) -> np.ndarray:
    """A per-row parameter whose rows are all equal, as its shared form."""
    if a.ndim > base and a.shape[0] > 0 and (a == a[:1]).all():
        return a[0]
    return a


class _Polytope:
    """Unit planes, their Gram matrix and edges, per row or shared (2-D normals)."""

    def __init__(self, normals, offsets):
        nh, bh = _unit_planes(normals, offsets)
        self.nh, self.bh = _collapse(nh, 2), _collapse(bh, 1)
        a, ab, valid = _polytope_edges(self.nh, self.bh)
        if valid.ndim == 1:  # shared by all rows: keep the real edges only
            a, ab = [c[valid] for c in a], [c[valid] for c in ab]
            valid = np.ones(a[0].shape[0], bool)
        self.a = [np.ascontiguousarray(c) for c in a]
        self.ab = [np.ascontiguousarray(c) for c in ab]
        self.valid = valid
        k = self.nh.shape[-2]
        gram = np.einsum("...ki,...li->...kl", self.nh, self.nh)
        self.gram = np.where(np.eye(k, dtype=bool), 1.0, gram)
        self.shared = self.nh.ndim == 2

    def signed(self, x: Comps) -> np.ndarray:
        """``n_i . x - b_i`` per row and plane, ``(n, k)``."""
        nh = self.nh
        if self.shared:
            return (x[0][:, None] * nh[:, 0] + x[1][:, None] * nh[:, 1]
                    + x[2][:, None] * nh[:, 2] - self.bh)
        return (x[0][:, None] * nh[..., 0] + x[1][:, None] * nh[..., 1]
                + x[2][:, None] * nh[..., 2] - self.bh)

    def point_distance(self, x: Comps) -> np.ndarray:
        sd = self.signed(x)
        inside = (sd <= 0).all(-1)
        # the projection on plane i lies in the polytope: sd_j - sd_i g_ij <= 0 for all j
        fits = (sd[:, None, :] - sd[:, :, None] * self.gram <= 0).all(-1) & (sd > 0)
        face = np.where(fits, sd, np.inf).min(-1)
        edge = _point_segment(x, self.a, self.ab, self.valid).min(-1, initial=np.inf)
        return np.where(inside, 0.0, np.minimum(face, edge))


def polytope_point_distance(points, center, rot, normals, offsets) -> np.ndarray:
    """:func:`traj4d.geometry.distance.polytope_point_distance`, in numpy."""
    return _by_rows(_polytope_point, (points,), (center, rot, normals, offsets), (1, 2, 2, 1), 1)


def _polytope_point(points, center, rot, normals, offsets):
    return _Polytope(normals, offsets).point_distance(_local(points, center, rot))


def polytope_segment_distance(p0, p1, center, rot, normals, offsets
                              ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`traj4d.geometry.distance.polytope_segment_distance`, in numpy."""
    return _by_rows(_polytope_segment, (p0, p1), (center, rot, normals, offsets),
                    (1, 2, 2, 1), 2)


def _polytope_segment(p0, p1, center, rot, normals, offsets):
    poly = _Polytope(normals, offsets)
    x0 = _local(p0, center, rot)
    x1 = _local(p1, center, rot)
    d = _vec(rot, np.asarray(p1, float) - np.asarray(p0, float))
    num = -poly.signed(x0)
    den = poly.signed(x1) + num  # n . d, from the ends to keep the two consistent
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = num / np.where(den == 0, 1.0, den)
        upper = np.minimum(np.where(den > 0, ratio, np.inf).min(-1), 1.0)
        lower = np.maximum(np.where(den < 0, ratio, -np.inf).max(-1), 0.0)
    hit = ((den != 0) | (num >= 0)).all(-1) & (lower <= upper)
    f0 = poly.point_distance(x0)
    f1 = poly.point_distance(x1)
    de, se = _segment_segment(x0, d, poly.a, poly.ab, poly.valid)
    if de.shape[-1]:
        k = de.argmin(-1)
        edge = np.take_along_axis(de, k[:, None], -1)[:, 0]
        edge_a = np.take_along_axis(se, k[:, None], -1)[:, 0]
    else:
        edge = edge_a = np.full(x0[0].shape, np.inf)
    dist = np.minimum(np.minimum(f0, f1), edge)
    alpha = np.where(f0 <= np.minimum(f1, edge), 0.0, np.where(f1 <= edge, 1.0, edge_a))
    return np.where(hit, 0.0, dist), np.where(hit, 0.5 * (lower + upper), alpha)


def _trapezoid_closest(rho, h, rb, rt, L):
    """Closest point ``(rho', h')`` of the meridian trapezoid (bottom ``[0, rb]`` at 0,
    top ``[0, rt]`` at ``L``, side between) to ``(rho, h)``, ``rho >= 0``; itself inside."""
    # bottom and top edges
    cb = np.minimum(rho, rb)
    db = (rho - cb) ** 2 + h * h
    ct = np.minimum(rho, rt)
    dt = (rho - ct) ** 2 + (h - L) ** 2
    # side from (rb, 0) to (rt, L)
    k = rt - rb
    s = np.clip(((rho - rb) * k + h * L) / (k * k + L * L), 0.0, 1.0)
    cs_r = rb + s * k
    cs_h = s * L
    ds = (rho - cs_r) ** 2 + (h - cs_h) ** 2
    use_b = (db <= dt) & (db <= ds)
    use_t = ~use_b & (dt <= ds)
    cr = np.where(use_b, cb, np.where(use_t, ct, cs_r))
    ch = np.where(use_b, 0.0, np.where(use_t, L, cs_h))
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = (h >= 0) & (h <= L) & (rho <= rb + k * (h / L))
    return np.where(inside, rho, cr), np.where(inside, h, ch)


def _cone_local_distance(x: Comps, rb, rt, L) -> np.ndarray:
    rho = np.hypot(x[0], x[1])
    cr, ch = _trapezoid_closest(rho, x[2], rb, rt, L)
    return np.hypot(rho - cr, x[2] - ch)


def cone_point_distance(points, base, rot, r_bottom, r_top, height) -> np.ndarray:
    """:func:`traj4d.geometry.distance.cone_point_distance`, in numpy."""
    return _by_rows(_cone_point, (points,), (base, rot, r_bottom, r_top, height),
                    (1, 2, 0, 0, 0), 1)


def _cone_point(points, base, rot, r_bottom, r_top, height):
    x = _local(points, base, rot)
    return _cone_local_distance(x, *_cone_params(r_bottom, r_top, height))


def cone_segment_distance(p0, p1, base, rot, r_bottom, r_top, height
                          ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`traj4d.geometry.distance.cone_segment_distance`, in numpy."""
    return _by_rows(_cone_segment, (p0, p1), (base, rot, r_bottom, r_top, height),
                    (1, 2, 0, 0, 0), 2)


def _cone_segment(p0, p1, base, rot, r_bottom, r_top, height):
    rb, rt, L = _cone_params(r_bottom, r_top, height)
    x0 = _local(p0, base, rot)
    x1 = _local(p1, base, rot)
    d = _vec(rot, np.asarray(p1, float) - np.asarray(p0, float))
    n = x0[0].shape[0]
    lo = np.zeros(n)
    hi = np.ones(n)
    for _ in range(BISECT_CONE):
        mid = 0.5 * (lo + hi)
        x, y, h = (x0[i] + mid * d[i] for i in range(3))
        rho = np.hypot(x, y)
        cr, ch = _trapezoid_closest(rho, h, rb, rt, L)
        with np.errstate(divide="ignore", invalid="ignore"):
            shrink = np.where(rho > 0, 1.0 - cr / np.where(rho > 0, rho, 1.0), 0.0)
        g = (d[0] * x + d[1] * y) * shrink + d[2] * (h - ch)
        down = g < 0
        lo = np.where(down, mid, lo)
        hi = np.where(down, hi, mid)
    xm = tuple(x0[i] + hi * d[i] for i in range(3))
    fm = _cone_local_distance(xm, rb, rt, L)
    f0 = _cone_local_distance(x0, rb, rt, L)
    f1 = _cone_local_distance(x1, rb, rt, L)
    dist = np.minimum(np.minimum(f0, f1), fm)
    alpha = np.where(f0 <= np.minimum(f1, fm), 0.0, np.where(f1 <= fm, 1.0, hi))
    # a segment through the open interior is exactly 0, at its most-inside point
    hit, deepest = _cone_deepest(x0, d, rb, rt, L)
    return np.where(hit, 0.0, dist), np.where(hit, deepest, alpha)


def _cone_deepest(x0: Comps, d: Comps, rb, rt, L):
    """Whether the segment meets the open cone, and the ``alpha`` where
    ``D = X^2 + Y^2 - r(H)^2`` is least over the part in the slab ``0 <= H <= L``
    (eq. 18-21: a quadratic; its least value is at an end or at the vertex)."""
    (px, py, ph), (dx, dy, dh) = x0, d
    flat = dh == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        safe = np.where(flat, 1.0, dh)
        aa, ab = -ph / safe, (L - ph) / safe
        a_in, a_out = np.minimum(aa, ab), np.maximum(aa, ab)
        in_slab = np.where(flat, (ph > 0) & (ph < L), (a_out > 0) & (a_in < 1.0))
        lo = np.where(flat, 0.0, np.clip(a_in, 0.0, 1.0))
        hi = np.where(flat, 1.0, np.clip(a_out, 0.0, 1.0))
        k = (rb - rt) / L
        r0 = rb - k * ph
        kd = k * dh
        a0 = dx * dx + dy * dy - kd * kd
        a1 = 2.0 * (px * dx + py * dy + kd * r0)
        pos = a0 > 0
        av = np.clip(np.where(pos, -a1 / (2.0 * np.where(pos, a0, 1.0)), lo), lo, hi)

    def big_d(a):
        x, y, r = px + a * dx, py + a * dy, r0 - kd * a
        return x * x + y * y - r * r

    best, value = lo, big_d(lo)
    for a in (hi, av):
        v = big_d(a)
        best, value = np.where(v < value, a, best), np.minimum(v, value)
    return in_slab & (value < 0), best
