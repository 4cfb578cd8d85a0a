"""Other vehicles' planned trajectories as something to keep away from, exactly.

:class:`Traffic` answers the same questions as :class:`~.world.World` (``points_free``,
``segments_free``, ``segment_collisions``, ``clearance``; the interface of
:mod:`traj4d.validity`) for a set of other vehicles, each an :class:`OtherVehicle`:
a name, its planned samples ``t, x, y, h, v`` and a separation ``S > 0``.

**The rule.** A segment of our flight is free when, at every instant of its time
interval at which the other vehicle is there, the distance between the two vehicles
is at least ``S``; exactly ``S`` is free, as a segment at exactly an obstacle's margin
is free in the World. Both vehicles fly the flight law of :mod:`traj4d.kinematics`
in the form of :class:`~.flight.Flight`: straight between samples, speed linear in
time, the position normalized by the distance the speed profile covers so that each
sample is reached at its time exactly (where both speeds are 0 the vehicle moves
linearly in time: on a segment of no length, it holds its position).

**Before and after.** By default another vehicle holds its first position before
its first sample and its last position after its last (``hold_start``,
``hold_end``): a vehicle waiting on its pad or landed at its goal is still there,
and assuming it is can only refuse more, never less. A vehicle that enters and
leaves the airspace (a transit) sets them False and is absent outside the closed
interval of its samples.

**Exact, not sampled.** Each of our segments is cut at every sample time of the
other vehicle. On each piece both positions are quadratic in ``t``, so the squared
distance ``Q`` is a quartic; with the piece's time scaled to ``w in [0, 1]``, ``Q'``
is a cubic whose monotone stretches lie between the real roots of ``Q''`` (a
quadratic, solved in closed form), and each stretch on which ``Q'`` rises through 0
holds one minimum, found by bisection to the last bit. The smallest distance over
the piece's ends and those minima, each evaluated by the flight law itself, is the
piece's minimum up to rounding: no sampling, and no dependence on a polynomial
solver's conditioning (degenerate pieces, constant relative motion, zero length or
zero duration, need no branch). Everything is vectorized over segments and pieces;
pieces that cannot hold a segment's minimum (their bounding boxes farther apart
than a distance already reached, or than ``S`` where only ``S`` matters) are left
out before the minima are sought.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any, Protocol

import numpy as np

from ..errors import ArgumentError
from .clearance import Approach, Clearance
from .flight import Flight

#: bisection steps for a minimum on a stretch of ``[0, 1]``: 2**-54 is below the
#: spacing of doubles near 1, so further steps change nothing
BISECTIONS = 54


class Samples(Protocol):
    """Parallel sample arrays ``t, x, y, h, v`` (a :class:`traj4d.trajectory.Trajectory`)."""

    t: Any
    x: Any
    y: Any
    h: Any
    v: Any


@dataclass(frozen=True)
class OtherVehicle:
    """Another vehicle: ``name``, its planned ``trajectory`` (samples ``t, x, y, h, v``
    flown by the flight law), the ``separation`` (> 0, scenario length units) to keep
    from it, and whether it is there before its first sample (``hold_start``: at its
    first position) and after its last (``hold_end``: at its last position); False:
    absent then."""

    name: str
    trajectory: Samples
    separation: float
    hold_start: bool = True
    hold_end: bool = True


class _Track:
    """One other vehicle's motion as pieces: a hold at its first position over
    ``(-inf, t[0]]``, its segments, a hold at its last position over ``[t[-1], inf)``.

    ``bounds (m + 1,)`` are the pieces' times (``-inf``, the sample times, ``inf``);
    ``flight`` holds the ``m`` pieces, the holds as segments of no length and no
    duration (the flight clips a time to its segment, so they hold everywhere).
    """

    def __init__(self, index: int, vehicle: OtherVehicle) -> None:
        where = f"vehicles[{index}]"
        if not isinstance(vehicle.name, str) or not vehicle.name:
            raise ArgumentError(f"{where}.name",
                                f"must be a non-empty string (got {vehicle.name!r})")
        s = vehicle.separation
        if isinstance(s, bool) or not isinstance(s, Real) or not math.isfinite(s) or s <= 0:
            raise ArgumentError(f"{where}.separation", f"must be a finite number > 0 (got {s!r})")
        for flag in ("hold_start", "hold_end"):
            if not isinstance(getattr(vehicle, flag), bool):
                raise ArgumentError(f"{where}.{flag}",
                                    f"must be True or False (got {getattr(vehicle, flag)!r})")
        t, p, v = _samples(f"{where}.trajectory", vehicle.trajectory)
        self.index: int = index
        self.name: str = vehicle.name
        self.separation: float = float(s)
        self.start: float = float(t[0])
        self.end: float = float(t[-1])
        self.hold_start: bool = vehicle.hold_start
        self.hold_end: bool = vehicle.hold_end
        self.bounds: np.ndarray = np.concatenate([[-np.inf], t, [np.inf]])
        zero = np.zeros(1)
        self.flight: Flight = Flight.make(
            np.concatenate([p[:1], p[:-1], p[-1:]]), np.concatenate([p[:1], p[1:], p[-1:]]),
            np.concatenate([t[:1], t[:-1], t[-1:]]), np.concatenate([t[:1], t[1:], t[-1:]]),
            np.concatenate([zero, v[:-1], zero]), np.concatenate([zero, v[1:], zero]))
        # (m, 3) each: a box holding each piece
        self.boxes: tuple[np.ndarray, np.ndarray] = (
            np.minimum(self.flight.p0, self.flight.p1), np.maximum(self.flight.p0, self.flight.p1))

    def present(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``[lo, hi]`` clipped to the times the vehicle is there (``lo > hi``: never)."""
        if not self.hold_start:
            lo = np.maximum(lo, self.start)
        if not self.hold_end:
            hi = np.minimum(hi, self.end)
        return lo, hi

    def positions(self, t: np.ndarray) -> np.ndarray:
        """``(n, 3)`` where the vehicle is at times ``t`` ``(n,)`` (holds included)."""
        piece = np.clip(np.searchsorted(self.bounds, t, "right") - 1, 0, self.bounds.size - 2)
        return self.flight.position(piece, t)


def _samples(field: str, traj: Samples) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A trajectory's ``t (n,)``, ``p (n, 3)``, ``v (n,)``, checked: at least one sample,
    finite, ``t`` strictly increasing, ``v >= 0``."""
    try:
        cols = [np.asarray(getattr(traj, k), dtype=float) for k in ("t", "x", "y", "h", "v")]
    except (AttributeError, TypeError, ValueError) as exc:
        raise ArgumentError(field, f"must have arrays t, x, y, h, v ({exc})") from None
    if any(c.ndim != 1 for c in cols) or len({c.shape for c in cols}) != 1 or cols[0].size == 0:
        raise ArgumentError(field, "t, x, y, h, v must be 1-D arrays of one length >= 1 "
                                   f"(got shapes {[c.shape for c in cols]})")
    for key, c in zip("txyhv", cols, strict=True):
        if not np.isfinite(c).all():
            raise ArgumentError(f"{field}.{key}", "must be finite")
    t, x, y, h, v = cols
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ArgumentError(f"{field}.t", f"must increase strictly (t[{k}] = {t[k]!r}, "
                                          f"t[{k + 1}] = {t[k + 1]!r})")
    if np.any(v < 0):
        k = int(np.flatnonzero(v < 0)[0])
        raise ArgumentError(f"{field}.v", f"must be >= 0 (v[{k}] = {v[k]!r})")
    return t, np.stack([x, y, h], axis=1), v


def _taylor(fl: Flight, seg: np.ndarray, t: np.ndarray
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


def _pieces(lo: np.ndarray, hi: np.ndarray, bounds: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every (row, piece) whose closed times meet, the closed intervals ``[lo, hi]``
    cut at ``bounds`` (which start at -inf and end at inf): ``rows, pieces, a, b``,
    grouped by row, each row's pieces in time order, ``a <= b``."""
    first = np.searchsorted(bounds, lo, "right") - 1
    last = np.maximum(np.searchsorted(bounds, hi, "left") - 1, first)
    count = last - first + 1
    rows = np.repeat(np.arange(lo.size), count)
    starts = np.cumsum(count) - count
    piece = first[rows] + (np.arange(rows.size) - starts[rows])
    a = np.maximum(lo[rows], bounds[piece])
    b = np.maximum(np.minimum(hi[rows], bounds[piece + 1]), a)
    return rows, piece, a, b


def _cubic(c: tuple[np.ndarray, ...], w: np.ndarray) -> np.ndarray:
    """``c3 w^3 + c2 w^2 + c1 w + c0`` (Horner) with ``c = (c0, c1, c2, c3)``."""
    c0, c1, c2, c3 = c
    return ((c3 * w + c2) * w + c1) * w + c0


def _interior_minima(e0: np.ndarray, e1: np.ndarray, e2: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Every interior minimum ``w in [0, 1]`` of ``Q(w) = |e0 + e1 w + e2 w^2|^2``
    (``(k, 3)`` rows), as ``(row, w)`` pairs: ``Q'`` is a cubic, monotone on each
    stretch between the real roots of ``Q''`` (a quadratic, by the stable formula:
    a vanishing leading term gives an infinite root, dropped), and each stretch on
    which it rises through 0 holds one minimum, bisected to the last bit. With the
    ends of ``[0, 1]`` these are all the candidates for the smallest ``Q``."""
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    e01, e02, e11, e12, e22 = dot(e0, e1), dot(e0, e2), dot(e1, e1), dot(e1, e2), dot(e2, e2)
    slope = (e01, e11 + 2.0 * e02, 3.0 * e12, 2.0 * e22)  # Q'(w) / 2, from c0 up
    qa, qb, qc = 6.0 * e22, 6.0 * e12, e11 + 2.0 * e02  # Q''(w) / 2 = qa w^2 + qb w + qc
    disc = qb * qb - 4.0 * qa * qc
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -0.5 * (qb + np.copysign(np.sqrt(np.maximum(disc, 0.0)), qb))
        r = np.stack([q / qa, qc / q], axis=1)
    r = np.where((disc >= 0)[:, None] & np.isfinite(r) & (r > 0) & (r < 1), r, 0.0)
    k = e0.shape[0]
    ends = np.sort(np.column_stack([np.zeros(k), r, np.ones(k)]), axis=1)  # (k, 4)
    lo, hi = ends[:, :-1], ends[:, 1:]  # three stretches each
    cols = tuple(c[:, None] for c in slope)
    rises = (_cubic(cols, lo) <= 0) & (_cubic(cols, hi) >= 0) & (hi > lo)
    row, stretch = np.nonzero(rises)
    a, b = lo[row, stretch], hi[row, stretch]
    cs = tuple(c[row] for c in slope)
    for _ in range(BISECTIONS):
        mid = 0.5 * (a + b)
        up = _cubic(cs, mid) >= 0
        b = np.where(up, mid, b)
        a = np.where(up, a, mid)
    return row, 0.5 * (a + b)


def _row_minimum(row: np.ndarray, value: np.ndarray, n: int) -> np.ndarray:
    """``(n,)`` the smallest ``value`` of each row (``inf`` for a row without any)."""
    out = np.full(n, np.inf)
    np.minimum.at(out, row, value)
    return out


class Traffic:
    """Other vehicles' trajectories, each kept ``separation`` away from; ``True`` = free.

    ``vehicles``: :class:`OtherVehicle` entries with distinct names. ``names[i]``
    names vehicle ``i``; :class:`~.clearance.Approach` ``obstacle`` indices refer to
    it. See the module docstring for the rule and the flight law.
    """

    def __init__(self, vehicles: Sequence[OtherVehicle]) -> None:
        self._tracks = [_Track(i, veh) for i, veh in enumerate(vehicles)]
        names = [tr.name for tr in self._tracks]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise ArgumentError(f"vehicles[{i}].name", f"must be unique ({name!r} repeats)")
        self.vehicles: tuple[OtherVehicle, ...] = tuple(vehicles)
        self.names: tuple[str, ...] = tuple(names)
        self.separations: tuple[float, ...] = tuple(tr.separation for tr in self._tracks)

    # -- the exact closest approach ---------------------------------------------------
    def _approach(self, tr: _Track, fl: Flight, rows: np.ndarray, below: float | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """Closest approach ``(k,)`` distances and times of the flights ``rows`` to one
        vehicle (``inf``, ``nan`` where never flown while it is there).

        Pieces that cannot hold a row's minimum are left out: those whose bounding
        boxes are farther apart than the smaller end distance of one of the row's
        pieces. With ``below``, only whether a distance is under ``below`` matters:
        pieces whose boxes are that far apart are left out, and so are the rows whose
        end distances already fall under it (their distance is then one of those)."""
        n = rows.size
        dist, when = np.full(n, np.inf), np.full(n, np.nan)
        t0 = fl.t0[rows]
        lo, hi = tr.present(t0, np.maximum(fl.t1[rows], t0))
        there = np.flatnonzero(lo <= hi)
        if there.size == 0:
            return dist, when
        local, piece, a, b = _pieces(lo[there], hi[there], tr.bounds)
        row = there[local]
        seg = rows[row]
        p0, p1 = fl.p0[seg], fl.p1[seg]
        gap = np.maximum(np.maximum(np.minimum(p0, p1) - tr.boxes[1][piece],
                                    tr.boxes[0][piece] - np.maximum(p0, p1)), 0.0)
        floor = np.sqrt(np.einsum("ij,ij->i", gap, gap))  # no distance on the piece is less
        if below is not None:
            keep = floor < below
            row, seg, piece, a, b, floor = (x[keep] for x in (row, seg, piece, a, b, floor))
            if row.size == 0:
                return dist, when
        q, vel, half = _taylor(fl, seg, a)
        r, rvel, rhalf = _taylor(tr.flight, piece, a)
        ends = np.stack([np.linalg.norm(q - r, axis=1), np.linalg.norm(
            fl.position(seg, b) - tr.flight.position(piece, b), axis=1)], axis=1)
        end = np.argmin(ends, axis=1)
        pd = ends[np.arange(end.size), end]
        pt = np.where(end == 0, a, b)
        # the interior minima of the pieces that may still hold their row's minimum
        bound = _row_minimum(row, pd, n)
        open_ = floor <= bound[row]
        if below is not None:
            open_ &= bound[row] >= below
        k = np.flatnonzero(open_)
        span = (b - a)[k]
        e0 = (q - r)[k]
        e1 = (vel - rvel)[k] * span[:, None]
        e2 = (half - rhalf)[k] * (span * span)[:, None]
        j, w = _interior_minima(e0, e1, e2)
        j = k[j]
        tm = np.minimum(a[j] + w * (b - a)[j], b[j])
        dm = np.linalg.norm(fl.position(seg[j], tm) - tr.flight.position(piece[j], tm), axis=1)
        row, pd, pt = np.concatenate([row, row[j]]), np.concatenate([pd, dm]), np.concatenate(
            [pt, tm])
        # each row's smallest, the earliest of equals
        order = np.lexsort((pt, pd, row))
        first = order[np.r_[True, row[order][1:] != row[order][:-1]]]
        dist[row[first]] = pd[first]
        when[row[first]] = pt[first]
        return dist, when

    def distances(self, p0, p1, t0, t1, v0, v1) -> tuple[np.ndarray, np.ndarray]:
        """The exact closest approach of each flight (``segments_free``'s arguments) to
        each vehicle: distances and times ``(n, m)`` (``inf`` and ``nan`` where a flight
        is never flown while the vehicle is there)."""
        fl = _flight(p0, p1, t0, t1, v0, v1)
        n = fl.p0.shape[0]
        dist = np.full((n, len(self._tracks)), np.inf)
        when = np.full((n, len(self._tracks)), np.nan)
        for j, tr in enumerate(self._tracks):
            dist[:, j], when[:, j] = self._approach(tr, fl, np.arange(n))
        return dist, when

    # -- the validity interface -------------------------------------------------------
    def points_free(self, points: np.ndarray, t: float | np.ndarray = 0.0) -> np.ndarray:
        """``(n, 3)`` points, time ``t`` scalar or ``(n,)`` -> ``(n,) bool``: True when
        at least each vehicle's separation from it at that time (or it is absent)."""
        pts = np.atleast_2d(np.asarray(points, float))
        tt = np.broadcast_to(np.asarray(t, float), (pts.shape[0],))
        free = np.ones(pts.shape[0], bool)
        for tr in self._tracks:
            lo, hi = tr.present(tt, tt)
            rows = np.flatnonzero(lo <= hi)
            if rows.size:
                gap = pts[rows] - tr.positions(tt[rows])
                free[rows[np.sqrt(np.einsum("ij,ij->i", gap, gap)) < tr.separation]] = False
        return free

    def segments_free(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1) -> np.ndarray:
        """``(n, 3), (n, 3)``, times and speeds scalar or ``(n,)`` -> ``(n,) bool``: the
        flight (docs/result-format.md's law, reaching ``p1`` at ``t1``) keeps at least
        each vehicle's separation at every instant both are there. Exact; a flight with
        ``t1 < t0`` is the instant ``t0`` at ``p0``, as in the World."""
        fl = _flight(p0, p1, t0, t1, v0, v1)
        free = np.ones(fl.p0.shape[0], bool)
        for tr in self._tracks:
            rows = np.flatnonzero(free)
            if rows.size == 0:
                break
            d, _ = self._approach(tr, fl, rows, below=tr.separation)
            free[rows[d < tr.separation]] = False
        return free

    def segment_collisions(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1
                           ) -> list[tuple[int, str]]:
        """``(segment index, vehicle name)`` for every flight and vehicle it comes closer
        to than the separation, sorted."""
        fl = _flight(p0, p1, t0, t1, v0, v1)
        rows = np.arange(fl.p0.shape[0])
        out: list[tuple[int, str]] = []
        for tr in self._tracks:
            d, _ = self._approach(tr, fl, rows, below=tr.separation)
            out += [(int(k), tr.name) for k in np.flatnonzero(d < tr.separation)]
        out.sort()
        return out

    def clearance(self, t: np.ndarray, p: np.ndarray, v: np.ndarray) -> Clearance:
        """The exact closest approach of the trajectory ``t (n,)``, ``p (n, 3)``,
        ``v (n,)`` to each vehicle it is flown beside (a single sample: that instant);
        ``breaches``: those closer than their separation, closest first."""
        t, p, v = (np.asarray(a, float) for a in (t, p, v))
        if not self._tracks or t.size == 0:
            return Clearance(None, ())
        if t.size < 2:
            t, p, v = np.repeat(t[:1], 2), np.repeat(p[:1], 2, axis=0), np.repeat(v[:1], 2)
        fl = Flight.make(p[:-1], p[1:], t[:-1], t[1:], v[:-1], v[1:])
        found = []
        for tr in self._tracks:
            d, when = self._approach(tr, fl, np.arange(fl.p0.shape[0]))
            if np.isfinite(d).any():
                k = int(np.argmin(d))
                found.append(Approach(float(d[k]), tr.index, float(when[k])))
        closest = min(found, key=lambda a: (a.distance, a.obstacle)) if found else None
        breaches = sorted((a for a in found if a.distance < self.separations[a.obstacle]),
                          key=lambda a: (a.distance, a.obstacle))
        return Clearance(closest, tuple(breaches))


def _flight(p0, p1, t0, t1, v0, v1) -> Flight:
    p0 = np.atleast_2d(np.asarray(p0, float))
    p1 = np.atleast_2d(np.asarray(p1, float))
    return Flight.make(p0, p1, t0, t1, v0, v1)
