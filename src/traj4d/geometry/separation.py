"""How far apart two flights stay on a piece of time, exactly: the sphere and the aviation rule.

On a *piece* (a time interval on which each of two vehicles flies one segment of
the flight law of :class:`~.flight.Flight`) both positions are quadratic in time,
so with the piece's time scaled to ``w in [0, 1]`` their difference is
``e(w) = e0 + e1 w + e2 w^2`` (:func:`taylor` gives the terms). Two rules of
keeping apart are measured on it:

* **A sphere** of radius ``S``: the distance ``|e(w)|``. Its square is a quartic;
  :func:`interior_minima` lists its interior minima (the monotone stretches of its
  derivative, a cubic, lie between the roots of its second derivative, a
  quadratic in closed form; each stretch on which the derivative rises through 0
  holds one minimum, bisected to the last bit).
* **The aviation rule** :class:`Separation` ``(lateral D, vertical H)``: the two
  *lose* separation at an instant when their horizontal distance is below ``D``
  and their height difference below ``H`` at once; exactly at either is kept. Its
  measure is the *separation ratio* ``r(w) = max(f, g)``, ``f = horizontal / D``,
  ``g = |dh| / H``: separation is lost exactly where ``r < 1``.
  :func:`ratio_minimum` finds the minimum of ``r`` over a piece exactly (see
  there for why its candidates are all the candidates).

Every candidate instant is evaluated by the flight law itself (not by the
polynomial), so the value reported is one actually reached, and the minimum is
exact up to rounding; no polynomial solver's conditioning is involved, and
degenerate pieces (no length, no duration, constant relative motion) need no
branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

import numpy as np

from ..errors import ArgumentError
from .flight import Flight

#: bisection steps for a root on a stretch of ``[0, 1]``: 2**-54 is below the
#: spacing of doubles near 1, so further steps change nothing
BISECTIONS = 54


@dataclass(frozen=True)
class Separation:
    """The aviation separation rule: two vehicles lose separation at an instant when
    they are less than ``lateral`` apart horizontally (in ``x, y``) **and** less than
    ``vertical`` apart in height ``h``; exactly ``lateral`` or exactly ``vertical``
    is kept. Both finite and > 0, in the scenario's length unit."""

    lateral: float
    vertical: float

    def __post_init__(self) -> None:
        for name in ("lateral", "vertical"):
            value = getattr(self, name)
            if (isinstance(value, bool) or not isinstance(value, Real)
                    or not math.isfinite(value) or value <= 0):
                raise ArgumentError(name, f"must be a finite number > 0 (got {value!r})")

    def ratio(self, horizontal, vertical) -> np.ndarray:
        """The separation ratio ``max(horizontal / lateral, |vertical| / vertical)``:
        below 1 exactly where separation is lost."""
        return np.maximum(np.asarray(horizontal, float) / self.lateral,
                          np.abs(np.asarray(vertical, float)) / self.vertical)


def taylor(fl: Flight, seg: np.ndarray, t: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and half the acceleration ``(k, 3)`` of segments ``seg`` at
    times ``t`` (inside their flights): the flight law as ``q + u vel + u^2 half``."""
    t0 = fl.t0[seg]
    dt = np.maximum(fl.t1[seg] - t0, 0.0)
    tau = np.clip(t - t0, 0.0, dt)
    total = fl.s_total[seg]
    by_profile = total > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        # d(fraction)/dt: the speed over the profile's distance, or 1 / dt where the
        # profile covers nothing (the flight goes by time), or 0 for an instant
        per = np.where(by_profile, 1.0 / np.where(by_profile, total, 1.0),
                       np.where(dt > 0, 1.0 / np.where(dt > 0, dt, 1.0), 0.0))
    rate = np.where(by_profile, fl.v0[seg] + fl.acc[seg] * tau, 1.0) * per
    curve = np.where(by_profile, 0.5 * fl.acc[seg], 0.0) * per
    d = fl.p1[seg] - fl.p0[seg]
    return fl.position(seg, t), d * rate[:, None], d * curve[:, None]


def relative_terms(fa: Flight, sa: np.ndarray, fb: Flight, sb: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``e0, e1, e2 (k, 3)``: where ``fa``'s segments ``sa`` are relative to ``fb``'s
    ``sb`` over ``[lo, hi]`` scaled to ``w in [0, 1]``, as ``e0 + e1 w + e2 w^2``."""
    q, vel, half = taylor(fa, sa, lo)
    r, rvel, rhalf = taylor(fb, sb, lo)
    span = (hi - lo)[:, None]
    return q - r, (vel - rvel) * span, (half - rhalf) * (span * span)


def _cubic(c: tuple[np.ndarray, ...], w: np.ndarray) -> np.ndarray:
    """``c3 w^3 + c2 w^2 + c1 w + c0`` (Horner) with ``c = (c0, c1, c2, c3)``."""
    c0, c1, c2, c3 = c
    return ((c3 * w + c2) * w + c1) * w + c0


def _quartic(c: tuple[np.ndarray, ...], w: np.ndarray) -> np.ndarray:
    """``c4 w^4 + ... + c0`` (Horner) with ``c = (c0, ..., c4)``."""
    c0, c1, c2, c3, c4 = c
    return (((c4 * w + c3) * w + c2) * w + c1) * w + c0


def _quadratic_roots(qa: np.ndarray, qb: np.ndarray, qc: np.ndarray) -> np.ndarray:
    """``(k, 2)`` the real roots of ``qa w^2 + qb w + qc`` inside ``(0, 1)``, by the
    stable formula; 0 stands for a missing root (a vanishing leading term gives an
    infinite root, dropped)."""
    disc = qb * qb - 4.0 * qa * qc
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -0.5 * (qb + np.copysign(np.sqrt(np.maximum(disc, 0.0)), qb))
        r = np.stack([q / qa, qc / q], axis=1)
    return np.where((disc >= 0)[:, None] & np.isfinite(r) & (r > 0) & (r < 1), r, 0.0)


def _stretches(cuts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``[0, 1]`` cut at ``cuts (k, c)`` (values in ``[0, 1]``): the stretches' lower
    and upper ends ``(k, c + 1)`` each, in order."""
    k = cuts.shape[0]
    ends = np.sort(np.column_stack([np.zeros(k), cuts, np.ones(k)]), axis=1)
    return ends[:, :-1], ends[:, 1:]


def _bisect(f, a: np.ndarray, b: np.ndarray, rising: np.ndarray) -> np.ndarray:
    """The root of ``f`` on each ``[a, b]`` where it is monotone (rising or not) and
    changes sign (ends included), to the last bit."""
    sign = np.where(rising, 1.0, -1.0)
    for _ in range(BISECTIONS):
        mid = 0.5 * (a + b)
        up = sign * f(mid) >= 0
        b = np.where(up, mid, b)
        a = np.where(up, a, mid)
    return 0.5 * (a + b)


def interior_minima(e0: np.ndarray, e1: np.ndarray, e2: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Every interior minimum ``w in [0, 1]`` of ``Q(w) = |e0 + e1 w + e2 w^2|^2``
    (``(k, d)`` rows, any dimension ``d``), as ``(row, w)`` pairs: ``Q'`` is a cubic,
    monotone on each stretch between the real roots of ``Q''`` (a quadratic), and
    each stretch on which it rises through 0 holds one minimum, bisected to the last
    bit. With the ends of ``[0, 1]`` these are all the candidates for the smallest
    ``Q``."""
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    e01, e02, e11, e12, e22 = dot(e0, e1), dot(e0, e2), dot(e1, e1), dot(e1, e2), dot(e2, e2)
    slope = (e01, e11 + 2.0 * e02, 3.0 * e12, 2.0 * e22)  # Q'(w) / 2, from c0 up
    lo, hi = _stretches(_quadratic_roots(6.0 * e22, 6.0 * e12, e11 + 2.0 * e02))
    cols = tuple(c[:, None] for c in slope)
    rises = (_cubic(cols, lo) <= 0) & (_cubic(cols, hi) >= 0) & (hi > lo)
    row, stretch = np.nonzero(rises)
    cs = tuple(c[row] for c in slope)
    w = _bisect(lambda m: _cubic(cs, m), lo[row, stretch], hi[row, stretch],
                np.ones(row.size, bool))
    return row, w


def _square_coefficients(e0: np.ndarray, e1: np.ndarray, e2: np.ndarray
                         ) -> tuple[np.ndarray, ...]:
    """``(c0, ..., c4)`` of ``|e0 + e1 w + e2 w^2|^2``."""
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    return (dot(e0, e0), 2.0 * dot(e0, e1), dot(e1, e1) + 2.0 * dot(e0, e2),
            2.0 * dot(e1, e2), dot(e2, e2))


def quartic_crossings(c: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Every ``w in [0, 1]`` where the quartic ``P`` with coefficients ``c = (c0, ...,
    c4)`` (``(k,)`` each) changes sign, as ``(row, w)`` pairs. ``P''`` is a quadratic
    (its roots in closed form) between whose roots ``P'`` (a cubic) is monotone; each
    of those stretches on which ``P'`` changes sign holds one critical point of
    ``P``, bisected; between the critical points ``P`` is monotone, and each such
    stretch on which it changes sign holds one crossing, bisected. A crossing at a
    stretch's end (a critical point) is found too, the sign tests including ends."""
    c0, c1, c2, c3, c4 = c
    slope = (c1, 2.0 * c2, 3.0 * c3, 4.0 * c4)
    lo, hi = _stretches(_quadratic_roots(12.0 * c4, 6.0 * c3, 2.0 * c2))
    cols = tuple(x[:, None] for x in slope)
    s_lo, s_hi = _cubic(cols, lo), _cubic(cols, hi)
    turns = (hi > lo) & (np.minimum(s_lo, s_hi) <= 0) & (np.maximum(s_lo, s_hi) >= 0)
    row, stretch = np.nonzero(turns)
    cs = tuple(x[row] for x in slope)
    crit = _bisect(lambda m: _cubic(cs, m), lo[row, stretch], hi[row, stretch],
                   s_lo[row, stretch] <= s_hi[row, stretch])
    k = c0.size
    cuts = np.zeros((k, 3))
    cuts[row, stretch] = crit  # at most one per stretch of P'; 0 stands for none
    lo, hi = _stretches(cuts)
    cols = tuple(x[:, None] for x in c)
    v_lo, v_hi = _quartic(cols, lo), _quartic(cols, hi)
    cross = (hi >= lo) & (np.minimum(v_lo, v_hi) <= 0) & (np.maximum(v_lo, v_hi) >= 0) & (
        (v_lo != 0) | (v_hi != 0) | (hi > lo))
    row, stretch = np.nonzero(cross)
    cs = tuple(x[row] for x in c)
    w = _bisect(lambda m: _quartic(cs, m), lo[row, stretch], hi[row, stretch],
                v_lo[row, stretch] <= v_hi[row, stretch])
    return row, w


def gaps(fa: Flight, sa: np.ndarray, fb: Flight, sb: np.ndarray, t: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal distance and height difference ``(k,)`` of ``fa``'s segments ``sa``
    from ``fb``'s ``sb`` at times ``t``, by the flight law."""
    d = fa.position(sa, t) - fb.position(sb, t)
    return np.hypot(d[:, 0], d[:, 1]), d[:, 2]


def ratio_minimum(fa: Flight, sa: np.ndarray, fb: Flight, sb: np.ndarray, lo: np.ndarray,
                  hi: np.ndarray, lateral: np.ndarray, vertical: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The smallest separation ratio of ``fa``'s segments ``sa`` to ``fb``'s ``sb``
    over the pieces ``[lo, hi]`` (``(k,)`` each, ``lo <= hi``, inside both flights),
    per piece: ``ratio, time, horizontal, vertical`` (``|dh|``) there, the earliest
    of equal ratios.

    **Why these candidates are all.** ``f = horizontal / D`` and ``g = |dh| / H`` are
    continuous; let ``w*`` minimize ``max(f, g)``. If ``f(w*) > g(w*)``, then
    ``max(f, g) = f`` near ``w*``, so ``w*`` is an end of the piece or a local minimum
    of ``f``, that is of the quartic ``(D f)^2``: one of :func:`interior_minima` of
    the horizontal terms. If ``g(w*) > f(w*)``, likewise a local minimum of the
    quartic ``(H g)^2 = dh^2``. Otherwise ``f(w*) = g(w*)``: ``w*`` is a root of
    ``P = f^2 - g^2`` (a quartic). Where ``P`` changes sign there, it is one of
    :func:`quartic_crossings`; where it does not (it touches 0 or vanishes near
    ``w*``), one of ``f >= g``, ``g >= f`` holds on a neighbourhood, so ``max`` is
    ``f`` (or ``g``) there and ``w*`` is again a local minimum of that one, listed
    already. So the ends, both sets of minima and the crossings hold ``w*``; each is
    evaluated by the flight law, and the smallest value is the minimum up to
    rounding."""
    k = lo.size
    if k == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0)
    e0, e1, e2 = relative_terms(fa, sa, fb, sb, lo, hi)
    rows = [np.arange(k), np.arange(k)]
    ws = [np.zeros(k), np.ones(k)]
    for axes in (slice(0, 2), slice(2, 3)):
        r, w = interior_minima(e0[:, axes], e1[:, axes], e2[:, axes])
        rows.append(r)
        ws.append(w)
    ch = _square_coefficients(e0[:, :2], e1[:, :2], e2[:, :2])
    cv = _square_coefficients(e0[:, 2:], e1[:, 2:], e2[:, 2:])
    d2, h2 = lateral * lateral, vertical * vertical
    r, w = quartic_crossings(tuple(a / d2 - b / h2 for a, b in zip(ch, cv, strict=True)))
    rows.append(r)
    ws.append(w)
    row, w = np.concatenate(rows), np.concatenate(ws)
    t = np.where(w >= 1.0, hi[row], np.minimum(lo[row] + w * (hi - lo)[row], hi[row]))
    horizontal, dh = gaps(fa, sa[row], fb, sb[row], t)
    vert = np.abs(dh)
    ratio = np.maximum(horizontal / lateral[row], vert / vertical[row])
    order = np.lexsort((t, ratio, row))
    first = order[np.r_[True, row[order][1:] != row[order][:-1]]]
    return ratio[first], t[first], horizontal[first], vert[first]


def box_ratio_floor(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray,
                    lateral: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    """``(k,)`` a lower bound of the separation ratio between anything in the boxes
    ``[lo_a, hi_a]`` and anything in ``[lo_b, hi_b]`` (``(k, 3)`` each)."""
    gap = np.maximum(np.maximum(lo_a - hi_b, lo_b - hi_a), 0.0)
    return np.maximum(np.hypot(gap[:, 0], gap[:, 1]) / lateral, gap[:, 2] / vertical)
