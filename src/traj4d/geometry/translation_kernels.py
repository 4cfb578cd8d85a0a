"""A flight against an ellipsoid that translates at constant velocity, decided at once.

The vehicle flies a segment ``p0 -> p1`` from ``t0`` to ``t1`` with speed linear in
time (docs/result-format.md): ``p(tau) = p0 + (p1 - p0) s(tau) / S`` with
``s(tau) = v0 tau + acc tau^2 / 2`` and ``S`` the distance the profile covers.
An ellipsoid whose centre is ``a + b t``, whose semi-axes and angles are constant,
holds a point ``x`` at time ``t`` strictly inside iff ``|M (x - a - b t)| < 1``
(``M`` = the axes' inverse times the rotation, world to unit ball). In that frame
the vehicle is at ``q(tau) = Q0 + Q1 tau + Q2 tau^2``, so ``f = |q|^2`` is a quartic
in ``tau`` and its least value over ``[0, t1 - t0]`` is at an end or where ``f'``
vanishes: ``f''`` (a quadratic) splits the flight into at most three pieces on
which ``f'`` is monotone, and a piece whose ends differ in sign holds one root,
found by bisection. Every end, split point and root is a candidate; ``f`` is
evaluated there from ``q``.

The verdict leaves a band around the surface to the caller: ``FREE`` when the least
value is above ``1 + tol``, ``HIT`` when it is below ``1 - tol`` (the vehicle is
strictly inside at that instant), ``OPEN`` otherwise and for a flight that stands
still or lasts no time, with ``tol`` (:data:`BAND` times the square of the largest
term of ``q``) far above the rounding of these sums. A touch, where the rules of
what touching is belong to the bisection of :mod:`.moving`, is always ``OPEN``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FREE, HIT, OPEN = 0, 1, 2
#: the band around the surface left to the caller, relative to the square of the
#: largest term of q (rounding of these sums is about 1e-15 of it)
BAND = 1e-7
ROOT_STEPS = 80  # bisection steps for a root of f' (the piece's length over 2^80)


@njit(cache=True, inline="always")
def _f(q0, q1, q2, tau):
    """|q(tau)|^2 and (f' / 2) = q . q' at ``tau``."""
    s0 = q0[0] + tau * (q1[0] + tau * q2[0])
    s1 = q0[1] + tau * (q1[1] + tau * q2[1])
    s2 = q0[2] + tau * (q1[2] + tau * q2[2])
    d0 = q1[0] + 2.0 * tau * q2[0]
    d1 = q1[1] + 2.0 * tau * q2[1]
    d2 = q1[2] + 2.0 * tau * q2[2]
    return s0 * s0 + s1 * s1 + s2 * s2, s0 * d0 + s1 * d1 + s2 * d2


@njit(cache=True)
def _least(q0, q1, q2, span):
    """The least of ``f`` over the candidates of ``[0, span]`` (module docstring)."""
    # f'' / 2 = A + B tau + C tau^2
    dot02 = q0[0] * q2[0] + q0[1] * q2[1] + q0[2] * q2[2]
    dot11 = q1[0] * q1[0] + q1[1] * q1[1] + q1[2] * q1[2]
    dot12 = q1[0] * q2[0] + q1[1] * q2[1] + q1[2] * q2[2]
    dot22 = q2[0] * q2[0] + q2[1] * q2[1] + q2[2] * q2[2]
    A, B, C = dot11 + 2.0 * dot02, 6.0 * dot12, 6.0 * dot22
    cuts = np.empty(4)
    cuts[0] = 0.0
    n = 1
    if C > 0.0:
        disc = B * B - 4.0 * A * C
        if disc > 0.0:
            r = math.sqrt(disc)
            for x in ((-B - r) / (2.0 * C), (-B + r) / (2.0 * C)):
                if 0.0 < x < span:
                    cuts[n] = x
                    n += 1
    elif B != 0.0:
        x = -A / B
        if 0.0 < x < span:
            cuts[n] = x
            n += 1
    cuts[n] = span
    n += 1
    best = math.inf
    for k in range(n - 1):
        lo, hi = cuts[k], cuts[k + 1]
        f_lo, g_lo = _f(q0, q1, q2, lo)
        f_hi, g_hi = _f(q0, q1, q2, hi)
        best = min(best, f_lo, f_hi)
        if g_lo < 0.0 < g_hi:  # f falls, then rises: its least value inside
            for _ in range(ROOT_STEPS):
                mid = 0.5 * (lo + hi)
                if not (lo < mid < hi):
                    break
                f_mid, g_mid = _f(q0, q1, q2, mid)
                best = min(best, f_mid)
                if g_mid < 0.0:
                    lo = mid
                else:
                    hi = mid
    return best


@njit(cache=True, error_model="numpy")
def translating_ellipsoid(p0, p1, t0, t1, v0, acc, s_total, m, a, b, out):
    """``out[i]``: FREE, HIT or OPEN for flight ``i`` (the module docstring) against
    the ellipsoid of world-to-unit-ball matrix ``m`` (3, 3) and centre ``a + b t``."""
    q0 = np.empty(3)
    q1 = np.empty(3)
    q2 = np.empty(3)
    for i in range(p0.shape[0]):
        span, total = t1[i] - t0[i], s_total[i]
        if not (span > 0.0 and total > 0.0 and math.isfinite(span)):
            out[i] = OPEN
            continue
        k1, k2 = v0[i] / total, 0.5 * acc[i] / total
        scale = 0.0
        for r in range(3):
            x = y = z = 0.0
            for c in range(3):
                e = p1[i, c] - p0[i, c]
                x += m[r, c] * (p0[i, c] - (a[c] + b[c] * t0[i]))
                y += m[r, c] * (e * k1 - b[c])
                z += m[r, c] * (e * k2)
            q0[r], q1[r], q2[r] = x, y, z
            scale = max(scale, abs(x), abs(y) * span, abs(z) * span * span)
        tol = BAND * (1.0 + scale) * (1.0 + scale)
        least = _least(q0, q1, q2, span)
        if least > 1.0 + tol:
            out[i] = FREE
        elif least < 1.0 - tol:
            out[i] = HIT
        else:
            out[i] = OPEN


_V = np.zeros(1)
#: arguments of the types the moving test passes, for the search to load the code early
PREPARE = ((translating_ellipsoid, (np.zeros((1, 3)), np.zeros((1, 3)), _V, _V, _V, _V, _V,
                                    np.eye(3), np.zeros(3), np.zeros(3),
                                    np.zeros(1, np.int8))),)
