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
  :func:`piece_minimum` finds the minimum of either measure over a batch of
  pieces exactly (its docstring says why its candidates are all the candidates).

Every candidate instant is evaluated by the flight law itself (not by the
polynomial), so the value reported is one actually reached, and the minimum is
exact up to rounding; no polynomial solver's conditioning is involved, and
degenerate pieces (no length, no duration, constant relative motion) need no
branch. :func:`law_terms`, :func:`relative_at` and :func:`relative_box` give cheap
bounds (from the law's terms, grown by a hair far above its rounding) that settle
most pairs of pieces before any bisection.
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


def law_terms(fl: Flight) -> tuple[np.ndarray, ...]:
    """Each segment's flight law as ``p0 + d (k1 tau + k2 tau^2)`` for ``tau = t - t0``
    in ``[0, t1 - t0]``: ``p0, d`` ``(k, 3)``, ``t0, dt, k1, k2`` ``(k,)`` (the terms of
    :func:`taylor`, computed once for a whole flight), and ``size`` ``(k,)``, a bound
    of the coordinates' magnitude (what rounding is relative to)."""
    dt = np.maximum(fl.t1 - fl.t0, 0.0)
    by_profile = fl.s_total > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        per = np.where(by_profile, 1.0 / np.where(by_profile, fl.s_total, 1.0),
                       np.where(dt > 0, 1.0 / np.where(dt > 0, dt, 1.0), 0.0))
    k1 = np.where(by_profile, fl.v0, 1.0) * per
    k2 = np.where(by_profile, 0.5 * fl.acc, 0.0) * per
    d = fl.p1 - fl.p0
    return fl.p0, d, fl.t0, dt, k1, k2, np.abs(fl.p0).max(axis=1) + np.abs(d).max(axis=1)


def relative_at(la: tuple[np.ndarray, ...], sa: np.ndarray, lb: tuple[np.ndarray, ...],
                sb: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``(k, 3)`` the largest the components of where segments ``sa`` (of the flight
    with :func:`law_terms` ``la``) are relative to ``sb`` (``lb``) at times ``t`` can
    be in magnitude: the law's terms gathered per pair, grown by a hair of the
    positions' size (far above the rounding of the law). A cheap bound for pruning."""
    out = np.zeros((t.size, 3))
    size = np.zeros(t.size)
    for (p0, d, t0, dt, k1, k2, big), seg, sign in ((la, sa, 1.0), (lb, sb, -1.0)):
        tau = np.clip(t - t0[seg], 0.0, dt[seg])
        out += (p0[seg] + d[seg] * ((k1[seg] + k2[seg] * tau) * tau)[:, None]) * sign
        size += big[seg]
    return np.abs(out) + (1e-9 * (1.0 + size))[:, None]


def relative_box(la: tuple[np.ndarray, ...], sa: np.ndarray, lb: tuple[np.ndarray, ...],
                 sb: np.ndarray, lo: np.ndarray, hi: np.ndarray, parts: int = 1
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where segments ``sa`` (of the flight with :func:`law_terms` ``la``) are relative
    to segments ``sb`` (``lb``) over ``[lo, hi]`` cut into ``parts`` equal stretches,
    as bounds for pruning, from the law's terms gathered per pair: ``corner`` ``(k,
    parts + 1, 3)``, the largest the relative position's components can be (in
    magnitude) at the stretches' ends, and ``box_lo, box_hi`` ``(k, parts, 3)``, a box
    it stays in over each stretch (the difference is quadratic in time, so per axis
    its extremes are at the ends or the vertex). All grown by a hair of the
    positions' size, far above the rounding of the law."""
    e = [np.zeros((lo.size, 1, 3)) for _ in range(3)]
    size = np.zeros(lo.size)
    for (p0, d, t0, dt, k1, k2, big), seg, sign in ((la, sa, 1.0), (lb, sb, -1.0)):
        tau = np.clip(lo - t0[seg], 0.0, dt[seg])
        c1, c2 = k1[seg], k2[seg]
        dd = (d[seg] * sign)[:, None]
        e[0] += (p0[seg] * sign)[:, None] + dd * ((c1 + c2 * tau) * tau)[:, None, None]
        e[1] += dd * (c1 + 2.0 * c2 * tau)[:, None, None]
        e[2] += dd * c2[:, None, None]
        size += big[seg]
    at = lambda u: e[0] + (e[1] + e[2] * u) * u  # noqa: E731
    u = (hi - lo)[:, None, None] * (np.arange(parts + 1) / parts)[None, :, None]
    ends = at(u)
    u0, u1 = u[:, :-1], u[:, 1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = -e[1] / (2.0 * e[2])
    inside = np.isfinite(v) & (v > u0) & (v < u1)
    vertex = np.where(inside, at(np.where(inside, v, 0.0)), ends[:, :-1])
    pad = (1e-9 * (1.0 + size))[:, None, None]
    first, last = ends[:, :-1], ends[:, 1:]
    return (np.abs(ends) + pad, np.minimum(np.minimum(first, last), vertex) - pad,
            np.maximum(np.maximum(first, last), vertex) + pad)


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


def _brackets(slope: tuple[np.ndarray, ...], rising_only: bool
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where the cubics ``slope = (c0, ..., c3)`` (``(k,)`` each) have their roots on
    ``[0, 1]``: each cubic is monotone on the stretches between the real roots of its
    derivative (a quadratic, in closed form), and each stretch on which it crosses 0
    (``rising_only``: rises through 0) holds one root. ``row, stretch, lo, hi,
    rising`` ``(r,)`` per such stretch (``stretch`` 0-2 in order)."""
    c0, c1, c2, c3 = slope
    lo, hi = _stretches(_quadratic_roots(3.0 * c3, 2.0 * c2, c1))
    cols = tuple(x[:, None] for x in slope)
    s_lo, s_hi = _cubic(cols, lo), _cubic(cols, hi)
    if rising_only:
        take = (s_lo <= 0) & (s_hi >= 0) & (hi > lo)
    else:
        take = (hi > lo) & (np.minimum(s_lo, s_hi) <= 0) & (np.maximum(s_lo, s_hi) >= 0)
    row, stretch = np.nonzero(take)
    return row, stretch, lo[row, stretch], hi[row, stretch], s_lo[row, stretch] <= s_hi[
        row, stretch]


def _slope_of_square(e0: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> tuple[np.ndarray, ...]:
    """``Q'(w) / 2`` of ``Q = |e0 + e1 w + e2 w^2|^2`` (``(k, d)`` rows), from c0 up."""
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    return (dot(e0, e1), dot(e1, e1) + 2.0 * dot(e0, e2), 3.0 * dot(e1, e2), 2.0 * dot(e2, e2))


def _bisect_cubics(parts: list[tuple[tuple[np.ndarray, ...], tuple]]) -> list[np.ndarray]:
    """Bisect every bracket of every ``(slope, brackets)`` part (:func:`_brackets`)
    in one batch; the roots, part by part."""
    sizes = [br[0].size for _, br in parts]
    cs = tuple(np.concatenate([sl[i][br[0]] for sl, br in parts]) for i in range(4))
    w = _bisect(lambda m: _cubic(cs, m), np.concatenate([br[2] for _, br in parts]),
                np.concatenate([br[3] for _, br in parts]),
                np.concatenate([br[4] for _, br in parts]))
    return np.split(w, np.cumsum(sizes)[:-1])


def interior_minima(e0: np.ndarray, e1: np.ndarray, e2: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Every interior minimum ``w in [0, 1]`` of ``Q(w) = |e0 + e1 w + e2 w^2|^2``
    (``(k, d)`` rows, any dimension ``d``), as ``(row, w)`` pairs: ``Q'`` is a cubic,
    monotone on each stretch between the real roots of ``Q''`` (a quadratic), and
    each stretch on which it rises through 0 holds one minimum, bisected to the last
    bit. With the ends of ``[0, 1]`` these are all the candidates for the smallest
    ``Q``."""
    slope = _slope_of_square(e0, e1, e2)
    br = _brackets(slope, rising_only=True)
    return br[0], _bisect_cubics([(slope, br)])[0]


def _square_coefficients(e0: np.ndarray, e1: np.ndarray, e2: np.ndarray
                         ) -> tuple[np.ndarray, ...]:
    """``(c0, ..., c4)`` of ``|e0 + e1 w + e2 w^2|^2``."""
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    return (dot(e0, e0), 2.0 * dot(e0, e1), dot(e1, e1) + 2.0 * dot(e0, e2),
            2.0 * dot(e1, e2), dot(e2, e2))


def _crossings(c: tuple[np.ndarray, ...], turns: tuple, crit: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Every ``w in [0, 1]`` where the quartic ``P`` (coefficients ``c``) changes sign,
    as ``(row, w)``, given its critical points ``crit`` in the stretches ``turns`` of
    :func:`_brackets` of ``P'``: between them ``P`` is monotone, and each such stretch
    on which it changes sign (ends included) holds one crossing, bisected."""
    cuts = np.zeros((c[0].size, 3))
    cuts[turns[0], turns[1]] = crit  # at most one per stretch of P'; 0 stands for none
    lo, hi = _stretches(cuts)
    cols = tuple(x[:, None] for x in c)
    v_lo, v_hi = _quartic(cols, lo), _quartic(cols, hi)
    cross = (hi >= lo) & (np.minimum(v_lo, v_hi) <= 0) & (np.maximum(v_lo, v_hi) >= 0)
    row, stretch = np.nonzero(cross)
    cs = tuple(x[row] for x in c)
    w = _bisect(lambda m: _quartic(cs, m), lo[row, stretch], hi[row, stretch],
                v_lo[row, stretch] <= v_hi[row, stretch])
    return row, w


def quartic_crossings(c: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Every ``w in [0, 1]`` where the quartic ``P`` with coefficients ``c = (c0, ...,
    c4)`` (``(k,)`` each) changes sign, as ``(row, w)`` pairs: the critical points of
    ``P`` are the roots of the cubic ``P'``, one per monotone stretch of ``P'`` on
    which it changes sign (:func:`_brackets`), bisected; between them ``P`` is
    monotone and each stretch on which it changes sign holds one crossing."""
    slope = (c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4])
    turns = _brackets(slope, rising_only=False)
    return _crossings(c, turns, _bisect_cubics([(slope, turns)])[0])


def gaps(fa: Flight, sa: np.ndarray, fb: Flight, sb: np.ndarray, t: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal distance and height difference ``(k,)`` of ``fa``'s segments ``sa``
    from ``fb``'s ``sb`` at times ``t``, by the flight law."""
    d = fa.position(sa, t) - fb.position(sb, t)
    return np.hypot(d[:, 0], d[:, 1]), d[:, 2]


def piece_minimum(fa: Flight, sa: np.ndarray, fb: Flight, sb: np.ndarray, lo: np.ndarray,
                  hi: np.ndarray, lateral: np.ndarray, vertical: np.ndarray,
                  sphere: np.ndarray, terms: tuple[np.ndarray, ...] | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The closest approach of ``fa``'s segments ``sa`` to ``fb``'s ``sb`` over the
    pieces ``[lo, hi]`` (``(k,)`` each, ``lo <= hi``, inside both flights), per piece,
    under each piece's rule: where ``sphere``, the smallest distance (``lateral`` is
    unused); elsewhere the smallest separation ratio of :class:`Separation`
    ``(lateral, vertical)``. Returns ``value, time, horizontal, vertical`` (``|dh|``)
    at it, the earliest of equal values (``terms``: :func:`relative_terms` of the
    pieces, when already at hand).

    **Why the candidates are all.** For a sphere, the ends and the interior minima of
    the squared distance (:func:`interior_minima`). For the ratio, ``f = horizontal /
    D`` and ``g = |dh| / H`` are continuous; let ``w*`` minimize ``max(f, g)``. If
    ``f(w*) > g(w*)``, then ``max(f, g) = f`` near ``w*``, so ``w*`` is an end of the
    piece or a local minimum of ``f``, that is of the quartic ``(D f)^2``: an
    interior minimum of the horizontal terms. If ``g(w*) > f(w*)``, likewise a local
    minimum of the quartic ``(H g)^2 = dh^2``. Otherwise ``f(w*) = g(w*)``: ``w*`` is
    a root of the quartic ``P = f^2 - g^2``. Where ``P`` changes sign there, it is
    one of its crossings (:func:`quartic_crossings`); where it does not (it touches
    0, or vanishes around ``w*``), one of ``f >= g``, ``g >= f`` holds on a
    neighbourhood, so ``max`` is that one there and ``w*`` is again one of its local
    minima, listed already. So the ends, both sets of minima and the crossings hold
    ``w*``; each is evaluated by the flight law, and the smallest value is the
    minimum up to rounding. All the cubic roots (the minima and ``P``'s critical
    points) are bisected in one batch, the crossings in a second."""
    k = lo.size
    if k == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0)
    e0, e1, e2 = relative_terms(fa, sa, fb, sb, lo, hi) if terms is None else terms
    ball, rule = np.flatnonzero(sphere), np.flatnonzero(~sphere)
    flat = slice(0, 2), slice(2, 3)
    slopes = [_slope_of_square(e0[ball], e1[ball], e2[ball])]
    slopes += [_slope_of_square(e0[rule][:, ax], e1[rule][:, ax], e2[rule][:, ax])
               for ax in flat]
    ch = _square_coefficients(e0[rule][:, :2], e1[rule][:, :2], e2[rule][:, :2])
    cv = _square_coefficients(e0[rule][:, 2:], e1[rule][:, 2:], e2[rule][:, 2:])
    d2, h2 = (lateral[rule] * lateral[rule], vertical[rule] * vertical[rule])
    c = tuple(x / d2 - y / h2 for x, y in zip(ch, cv, strict=True))
    slopes.append((c[1], 2.0 * c[2], 3.0 * c[3], 4.0 * c[4]))
    brackets = [_brackets(sl, rising_only=i < 3) for i, sl in enumerate(slopes)]
    roots = _bisect_cubics(list(zip(slopes, brackets, strict=True)))
    cr, cw = _crossings(c, brackets[3], roots[3])
    row = np.concatenate([np.arange(k), np.arange(k), ball[brackets[0][0]],
                          rule[brackets[1][0]], rule[brackets[2][0]], rule[cr]])
    w = np.concatenate([np.zeros(k), np.ones(k), roots[0], roots[1], roots[2], cw])
    t = np.where(w >= 1.0, hi[row], np.minimum(lo[row] + w * (hi - lo)[row], hi[row]))
    d = fa.position(sa[row], t) - fb.position(sb[row], t)
    horizontal, vert = np.hypot(d[:, 0], d[:, 1]), np.abs(d[:, 2])
    value = np.where(sphere[row], np.linalg.norm(d, axis=1),
                     np.maximum(horizontal / lateral[row], vert / vertical[row]))
    order = np.lexsort((t, value, row))
    first = order[np.r_[True, row[order][1:] != row[order][:-1]]]
    return value[first], t[first], horizontal[first], vert[first]


def ratio_minimum(fa: Flight, sa: np.ndarray, fb: Flight, sb: np.ndarray, lo: np.ndarray,
                  hi: np.ndarray, lateral: np.ndarray, vertical: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The smallest separation ratio of ``fa``'s segments ``sa`` to ``fb``'s ``sb``
    over the pieces ``[lo, hi]`` under :class:`Separation` ``(lateral, vertical)``
    (``(k,)`` each): ``ratio, time, horizontal, vertical`` (:func:`piece_minimum`)."""
    return piece_minimum(fa, sa, fb, sb, lo, hi, lateral, vertical, np.zeros(lo.size, bool))


def box_ratio_floor(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray,
                    lateral: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    """``(k,)`` a lower bound of the separation ratio between anything in the boxes
    ``[lo_a, hi_a]`` and anything in ``[lo_b, hi_b]`` (``(k, 3)`` each)."""
    gap = np.maximum(np.maximum(lo_a - hi_b, lo_b - hi_a), 0.0)
    return np.maximum(np.hypot(gap[:, 0], gap[:, 1]) / lateral, gap[:, 2] / vertical)
