"""Other vehicles' planned trajectories as something to keep away from, exactly.

:class:`Traffic` answers the same questions as :class:`~.world.World` (``points_free``,
``segments_free``, ``segment_collisions``, ``clearance``; the interface of
:mod:`traj4d.validity`) for a set of other vehicles, each an :class:`OtherVehicle`:
a name, its planned samples ``t, x, y, h, v`` and a separation: a number ``S > 0``
(a sphere) or a :class:`~.separation.Separation` (the aviation rule).

**The rules.** With a sphere, a segment of our flight is free when, at every
instant of its time interval at which the other vehicle is there, the distance
between the two vehicles is at least ``S``; exactly ``S`` is free, as a segment at
exactly an obstacle's margin is free in the World. With a ``Separation(lateral D,
vertical H)`` separation is lost only at an instant when the horizontal distance is
below ``D`` **and** the height difference below ``H``; exactly at either is kept.
Both vehicles fly the flight law of :mod:`traj4d.kinematics` in the form of
:class:`~.flight.Flight`: straight between samples, speed linear in time, the
position normalized by the distance the speed profile covers so that each sample is
reached at its time exactly (where both speeds are 0 the vehicle moves linearly in
time: on a segment of no length, it holds its position).

**Clearance under the aviation rule.** A :class:`~.clearance.Approach` has one
distance, compared with one threshold; for a ``Separation`` it is the *clearance
distance* ``r * D``, ``r = min over time of max(horizontal / D, |dh| / H)`` (the
separation ratio, :mod:`.separation`): a length that is the horizontal distance
itself wherever the lateral minimum is what keeps the two apart, is below ``D``
exactly when separation is lost (a breach), and orders vehicles by how near they
come to losing it. ``distances`` reports the same.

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
zero duration, need no branch). The aviation rule's minimum on a piece is found
the same way (:func:`~.separation.piece_minimum` says why its candidates are all).

**Many vehicles.** Every vehicle's pieces are one batch, boxed in space and time
(each box grown by its vehicle's rule: ``S`` on every axis, or ``D`` in ``x, y``
and ``H`` in ``h``) and indexed by a uniform grid over time
(:class:`~.broadphase.TimeBoxes`): ``segments_free`` and ``segment_collisions``
pair each flight only with the pieces whose boxes meet its own, for every vehicle
at once, then settle most pairs by cheap bounds before any exact minimum
(:meth:`Traffic._losses`). ``distances`` and ``clearance`` go vehicle by vehicle,
leaving out the pieces whose bounding boxes are farther apart than a distance
already reached. :func:`pairwise_approaches` (and :func:`closest_approach` for one
pair) measures planned trajectories against each other under a ``Separation``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any, Protocol

import numpy as np

from ..errors import ArgumentError
from .broadphase import TimeBoxes
from .clearance import Approach, Clearance
from .flight import Flight
from .separation import (
    BISECTIONS,
    Separation,
    box_ratio_floor,
    gaps,
    law_terms,
    piece_minimum,
    ratio_minimum,
    relative_at,
    relative_box,
    relative_terms,
)
from .separation import interior_minima as _interior_minima
from .separation import taylor as _taylor

__all__ = ["BISECTIONS", "OtherVehicle", "PairApproach", "Separation", "Traffic",
           "closest_approach", "pairwise_approaches"]

class Samples(Protocol):
    """Parallel sample arrays ``t, x, y, h, v`` (a :class:`traj4d.trajectory.Trajectory`)."""

    @property
    def t(self) -> Any: ...
    @property
    def x(self) -> Any: ...
    @property
    def y(self) -> Any: ...
    @property
    def h(self) -> Any: ...
    @property
    def v(self) -> Any: ...


@dataclass(frozen=True)
class OtherVehicle:
    """Another vehicle: ``name``, its planned ``trajectory`` (samples ``t, x, y, h, v``
    flown by the flight law), the ``separation`` to keep from it (a number ``S > 0``:
    a sphere of that radius, scenario length units; or a :class:`Separation`: the
    aviation rule, lateral and vertical), and whether it is there before its first
    sample (``hold_start``: at its first position) and after its last
    (``hold_end``: at its last position); False: absent then."""

    name: str
    trajectory: Samples
    separation: float | Separation
    hold_start: bool = True
    hold_end: bool = True


class _Track:
    """One other vehicle's motion as pieces: a hold at its first position over
    ``(-inf, t[0]]``, its segments, a hold at its last position over ``[t[-1], inf)``.

    ``bounds (m + 1,)`` are the pieces' times (``-inf``, the sample times, ``inf``);
    ``flight`` holds the ``m`` pieces, the holds as segments of no length and no
    duration (the flight clips a time to its segment, so they hold everywhere).
    """

    def __init__(self, index: int, vehicle: OtherVehicle, where: str | None = None) -> None:
        where = where or f"vehicles[{index}]"
        if not isinstance(vehicle.name, str) or not vehicle.name:
            raise ArgumentError(f"{where}.name",
                                f"must be a non-empty string (got {vehicle.name!r})")
        s = vehicle.separation
        if not isinstance(s, Separation) and (isinstance(s, bool) or not isinstance(s, Real)
                                              or not math.isfinite(s) or s <= 0):
            raise ArgumentError(f"{where}.separation", "must be a finite number > 0 or a "
                                                       f"Separation (got {s!r})")
        for flag in ("hold_start", "hold_end"):
            if not isinstance(getattr(vehicle, flag), bool):
                raise ArgumentError(f"{where}.{flag}",
                                    f"must be True or False (got {getattr(vehicle, flag)!r})")
        t, p, v = _samples(f"{where}.trajectory", vehicle.trajectory)
        self.index: int = index
        self.name: str = vehicle.name
        self.rule: float | Separation = s if isinstance(s, Separation) else float(s)
        #: the sphere's radius, or (for a Separation) the lateral separation: the
        #: length a clearance distance is compared with
        self.separation: float = s.lateral if isinstance(s, Separation) else float(s)
        self.sphere: bool = not isinstance(s, Separation)
        #: how far each piece's box grows to hold every point closer than the rule
        self.grow: np.ndarray = (np.full(3, self.separation) if self.sphere else
                                 np.array([s.lateral, s.lateral, s.vertical]))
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


def _row_minimum(row: np.ndarray, value: np.ndarray, n: int) -> np.ndarray:
    """``(n,)`` the smallest ``value`` of each row (``inf`` for a row without any)."""
    out = np.full(n, np.inf)
    np.minimum.at(out, row, value)
    return out


class _Fleet:
    """Every piece of several tracks as one batch: ``flight`` (the pieces, track after
    track) and, per piece, its ``vehicle``, its time bounds ``t_lo, t_hi`` (the
    track's ``bounds``), the times its vehicle is there ``there_lo, there_hi``
    (``-inf, inf`` where it holds), its box ``box_lo, box_hi`` ``(m, 3)``, how far
    that box grows under its vehicle's rule (``grow`` ``(m, 3)``), and the rule as
    ``sphere`` (bool), ``lateral`` (the sphere's radius, or the lateral separation),
    ``vertical`` (the sphere's radius, or the vertical separation)."""

    def __init__(self, tracks: Sequence[_Track]) -> None:
        count = [tr.bounds.size - 1 for tr in tracks]
        cat = lambda f: np.concatenate([f(tr) for tr in tracks]) if tracks else np.zeros(0)  # noqa: E731
        each = lambda f: cat(lambda tr: np.full(tr.bounds.size - 1, f(tr)))  # noqa: E731
        self.flight: Flight = Flight(*(
            np.concatenate([getattr(tr.flight, k) for tr in tracks]) if tracks else
            np.zeros((0, 3) if k in ("p0", "p1") else 0)
            for k in ("p0", "p1", "t0", "t1", "v0", "acc", "s_total")))
        self.vehicle: np.ndarray = np.repeat(np.arange(len(tracks)), count)
        self.t_lo: np.ndarray = cat(lambda tr: tr.bounds[:-1])
        self.t_hi: np.ndarray = cat(lambda tr: tr.bounds[1:])
        self.there_lo: np.ndarray = each(lambda tr: -np.inf if tr.hold_start else tr.start)
        self.there_hi: np.ndarray = each(lambda tr: np.inf if tr.hold_end else tr.end)
        self.box_lo: np.ndarray = np.concatenate([tr.boxes[0] for tr in tracks]).reshape(-1, 3) \
            if tracks else np.zeros((0, 3))
        self.box_hi: np.ndarray = np.concatenate([tr.boxes[1] for tr in tracks]).reshape(-1, 3) \
            if tracks else np.zeros((0, 3))
        self.grow: np.ndarray = np.repeat(np.array([tr.grow for tr in tracks]).reshape(-1, 3),
                                          count, axis=0)
        self.sphere: np.ndarray = each(lambda tr: tr.sphere).astype(bool)
        self.lateral: np.ndarray = each(lambda tr: tr.separation)
        self.vertical: np.ndarray = each(lambda tr: tr.grow[2])

    def boxes(self, t_min: float = -np.inf, t_max: float = np.inf, *, grown: bool
              ) -> TimeBoxes:
        """The pieces as space-time boxes: each over the times it is flown while its
        vehicle is there (within ``[t_min, t_max]``), grown by its rule or not."""
        g = self.grow if grown else 0.0
        return TimeBoxes(self.box_lo - g, self.box_hi + g,
                         np.maximum(np.maximum(self.t_lo, self.there_lo), t_min),
                         np.minimum(np.minimum(self.t_hi, self.there_hi), t_max))


class Traffic:
    """Other vehicles' trajectories, each kept ``separation`` away from; ``True`` = free.

    ``vehicles``: :class:`OtherVehicle` entries with distinct names. ``names[i]``
    names vehicle ``i``; :class:`~.clearance.Approach` ``obstacle`` indices refer to
    it; ``separations[i]`` is its rule as given (a number or a :class:`Separation`).
    See the module docstring for the rules, the flight law and the broadphase.
    """

    def __init__(self, vehicles: Sequence[OtherVehicle]) -> None:
        self._tracks = [_Track(i, veh) for i, veh in enumerate(vehicles)]
        names = [tr.name for tr in self._tracks]
        for i, name in enumerate(names):
            if name in names[:i]:
                raise ArgumentError(f"vehicles[{i}].name", f"must be unique ({name!r} repeats)")
        self.vehicles: tuple[OtherVehicle, ...] = tuple(vehicles)
        self.names: tuple[str, ...] = tuple(names)
        self.separations: tuple[float | Separation, ...] = tuple(tr.rule for tr in self._tracks)
        self._fleet = _Fleet(self._tracks)
        self._index = self._fleet.boxes(grown=True)
        self._law = law_terms(self._fleet.flight)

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

    def _ratio_approach(self, tr: _Track, fl: Flight, rows: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
        """The smallest separation ratio ``(k,)`` of the flights ``rows`` to a vehicle
        kept by a :class:`Separation`, and when (``inf``, ``nan`` where never flown
        while it is there). Pieces whose boxes' ratio floor is above a ratio already
        reached at a piece's end are left out."""
        n = rows.size
        ratio, when = np.full(n, np.inf), np.full(n, np.nan)
        t0 = fl.t0[rows]
        lo, hi = tr.present(t0, np.maximum(fl.t1[rows], t0))
        there = np.flatnonzero(lo <= hi)
        if there.size == 0:
            return ratio, when
        local, piece, a, b = _pieces(lo[there], hi[there], tr.bounds)
        row = there[local]
        seg = rows[row]
        lat, vert = np.full(row.size, tr.grow[0]), np.full(row.size, tr.grow[2])
        p0, p1 = fl.p0[seg], fl.p1[seg]
        floor = box_ratio_floor(np.minimum(p0, p1), np.maximum(p0, p1), tr.boxes[0][piece],
                                tr.boxes[1][piece], lat, vert)
        ends = [np.maximum(hz / lat, np.abs(dh) / vert)
                for hz, dh in (gaps(fl, seg, tr.flight, piece, t) for t in (a, b))]
        k = np.flatnonzero(floor <= _row_minimum(row, np.minimum(*ends), n)[row])
        r, t, _, _ = ratio_minimum(fl, seg[k], tr.flight, piece[k], a[k], b[k], lat[k], vert[k])
        order = np.lexsort((t, r, row[k]))
        first = order[np.r_[True, row[k][order][1:] != row[k][order][:-1]]]
        ratio[row[k][first]] = r[first]
        when[row[k][first]] = t[first]
        return ratio, when

    def _closest(self, tr: _Track, fl: Flight, rows: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each flight's clearance to one vehicle: ``distance, time, breached`` ``(k,)``
        (the sphere: the distance, breached below ``S``; a :class:`Separation`: the
        separation ratio times the lateral separation, breached where the ratio is
        below 1)."""
        if tr.sphere:
            d, when = self._approach(tr, fl, rows)
            return d, when, d < tr.separation
        ratio, when = self._ratio_approach(tr, fl, rows)
        return ratio * tr.separation, when, ratio < 1.0

    def distances(self, p0, p1, t0, t1, v0, v1) -> tuple[np.ndarray, np.ndarray]:
        """The exact closest approach of each flight (``segments_free``'s arguments) to
        each vehicle: distances and times ``(n, m)`` (``inf`` and ``nan`` where a flight
        is never flown while the vehicle is there). For a vehicle kept by a
        :class:`Separation`, the distance is its clearance distance (the module
        docstring): the smallest separation ratio times the lateral separation."""
        fl = _flight(p0, p1, t0, t1, v0, v1)
        n = fl.p0.shape[0]
        dist = np.full((n, len(self._tracks)), np.inf)
        when = np.full((n, len(self._tracks)), np.nan)
        for j, tr in enumerate(self._tracks):
            dist[:, j], when[:, j], _ = self._closest(tr, fl, np.arange(n))
        return dist, when

    def _losses(self, p0, p1, t0, t1, v0, v1, by_vehicle: bool) -> np.ndarray:
        """The flights that break some vehicle's rule at some instant, as sorted keys:
        the flight's index, or (``by_vehicle``) ``flight * vehicles + vehicle``.

        The broadphase pairs each flight with the pieces of every vehicle whose
        space-time boxes, grown by their rule, meet its own; the same time rule as
        the exact distances (each piece whose half-open time interval meets the
        flight's, :func:`_pieces`) keeps the pairs flown at one instant. Then, from
        the cheapest test up, each settling keys so that their other pairs drop out:
        the farthest the two can be apart at a pair's start (from the law's terms,
        grown by a hair) breaking the rule breaks it for sure; of the rest, a pair
        whose box of relative positions keeps the rule is kept; the pair's ends by
        the flight law; and last the exact minimum over the piece
        (:func:`~.separation.piece_minimum`: the distance for a sphere, the
        separation ratio for a :class:`Separation`)."""
        fleet = self._fleet
        p0 = np.atleast_2d(np.asarray(p0, float))
        p1 = np.atleast_2d(np.asarray(p1, float))
        n = p0.shape[0]
        lo_t = np.broadcast_to(np.asarray(t0, float), (n,))
        hi_t = np.maximum(np.broadcast_to(np.asarray(t1, float), (n,)), lo_t)
        seg, g = self._index.candidates(np.minimum(p0, p1), np.maximum(p0, p1), lo_t, hi_t)
        if seg.size == 0:
            return seg
        fl = Flight.make(p0, p1, t0, t1, v0, v1)
        lo = np.maximum(lo_t[seg], fleet.there_lo[g])
        hi = np.minimum(hi_t[seg], fleet.there_hi[g])
        bk, bk1 = fleet.t_lo[g], fleet.t_hi[g]
        flown = (lo <= hi) & (((bk <= lo) & (lo < bk1)) | ((lo < bk) & (bk < hi)))
        seg, g, lo, hi, bk, bk1 = (x[flown] for x in (seg, g, lo, hi, bk, bk1))
        a = np.maximum(lo, bk)
        b = np.maximum(np.minimum(hi, bk1), a)
        key = seg * len(self._tracks) + fleet.vehicle[g] if by_vehicle else seg
        lat, vert = fleet.lateral[g], fleet.vertical[g]
        sphere = fleet.sphere[g]

        def broken(x: np.ndarray) -> np.ndarray:
            """Whether the relative positions ``x`` ``(pairs, ..., 3)`` break the pairs'
            rules (``(pairs, ...)``)."""
            s_, l_, v_ = (r.reshape(r.shape + (1,) * (x.ndim - 2)) for r in (sphere, lat, vert))
            return np.where(s_, np.linalg.norm(x, axis=-1) < l_,
                            (np.hypot(x[..., 0], x[..., 1]) < l_) & (x[..., 2] < v_))

        def keep(mask: np.ndarray) -> None:
            nonlocal seg, g, a, b, key, lat, vert, sphere
            seg, g, a, b, key, lat, vert, sphere = (x[mask] for x in (
                seg, g, a, b, key, lat, vert, sphere))

        # cheap bounds from the law's terms, each settling keys so that their other
        # pairs drop out: the farthest the two can be apart at a pair's start (then at
        # its end, then at eight points of it) breaking the rule breaks it for sure;
        # a pair whose box of relative positions (over the pair, then over each
        # eighth) keeps the rule keeps it
        law = law_terms(fl)
        lost = np.zeros(fl.p0.shape[0] * (len(self._tracks) if by_vehicle else 1), bool)
        lost[key[broken(relative_at(law, seg, self._law, g, a))]] = True
        keep(~lost[key])
        for parts in (1, 8):
            if seg.size == 0:
                return np.flatnonzero(lost)
            corner, gap_lo, gap_hi = relative_box(law, seg, self._law, g, a, b, parts)
            lost[key[broken(corner).any(axis=1)]] = True
            gap = np.maximum(np.maximum(gap_lo, -gap_hi), 0.0)
            keep(broken(gap).any(axis=1) & ~lost[key])
        if seg.size == 0:
            return np.flatnonzero(lost)
        terms = relative_terms(fl, seg, fleet.flight, g, a, b)
        # the ends, by the flight law (e0 is the gap at a): one broken settles its key
        da, db = terms[0], fl.position(seg, b) - fleet.flight.position(g, b)
        ends = np.where(sphere, np.minimum(np.linalg.norm(da, axis=1), np.linalg.norm(db, axis=1))
                        < lat, np.minimum(*(np.maximum(np.hypot(d[:, 0], d[:, 1]) / lat,
                                                       np.abs(d[:, 2]) / vert) for d in (da, db)))
                        < 1)
        lost[key[ends]] = True
        i = np.flatnonzero(~lost[key])
        value, _, _, _ = piece_minimum(fl, seg[i], fleet.flight, g[i], a[i], b[i], lat[i],
                                       vert[i], sphere[i], tuple(x[i] for x in terms))
        lost[key[i[value < np.where(sphere[i], lat[i], 1.0)]]] = True
        return np.flatnonzero(lost)

    # -- the validity interface -------------------------------------------------------
    def points_free(self, points: np.ndarray, t: float | np.ndarray = 0.0) -> np.ndarray:
        """``(n, 3)`` points, time ``t`` scalar or ``(n,)`` -> ``(n,) bool``: True when
        each vehicle's rule holds at that time (or it is absent): at least its
        separation away, or for a :class:`Separation` at least the lateral separation
        away horizontally or the vertical one in height."""
        pts = np.atleast_2d(np.asarray(points, float))
        tt = np.broadcast_to(np.asarray(t, float), (pts.shape[0],))
        free = np.ones(pts.shape[0], bool)
        for tr in self._tracks:
            lo, hi = tr.present(tt, tt)
            rows = np.flatnonzero(lo <= hi)
            if rows.size:
                gap = pts[rows] - tr.positions(tt[rows])
                if tr.sphere:
                    lost = np.sqrt(np.einsum("ij,ij->i", gap, gap)) < tr.separation
                else:
                    lost = ((np.hypot(gap[:, 0], gap[:, 1]) < tr.grow[0])
                            & (np.abs(gap[:, 2]) < tr.grow[2]))
                free[rows[lost]] = False
        return free

    def segments_free(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1) -> np.ndarray:
        """``(n, 3), (n, 3)``, times and speeds scalar or ``(n,)`` -> ``(n,) bool``: the
        flight (docs/result-format.md's law, reaching ``p1`` at ``t1``) keeps each
        vehicle's rule at every instant both are there. Exact; a flight with
        ``t1 < t0`` is the instant ``t0`` at ``p0``, as in the World."""
        free = np.ones(np.atleast_2d(np.asarray(p0)).shape[0], bool)
        free[self._losses(p0, p1, t0, t1, v0, v1, by_vehicle=False)] = False
        return free

    def segment_collisions(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1
                           ) -> list[tuple[int, str]]:
        """``(segment index, vehicle name)`` for every flight and vehicle whose rule it
        breaks, sorted."""
        m = len(self._tracks)
        out = [(int(k // m), self.names[int(k % m)])
               for k in self._losses(p0, p1, t0, t1, v0, v1, by_vehicle=True)]
        out.sort()
        return out

    def clearance(self, t: np.ndarray, p: np.ndarray, v: np.ndarray) -> Clearance:
        """The exact closest approach of the trajectory ``t (n,)``, ``p (n, 3)``,
        ``v (n,)`` to each vehicle it is flown beside (a single sample: that instant);
        ``breaches``: those whose rule it breaks, closest first. For a vehicle kept by
        a :class:`Separation` the distance is the clearance distance of the module
        docstring (the smallest separation ratio times the lateral separation)."""
        t, p, v = (np.asarray(a, float) for a in (t, p, v))
        if not self._tracks or t.size == 0:
            return Clearance(None, ())
        if t.size < 2:
            t, p, v = np.repeat(t[:1], 2), np.repeat(p[:1], 2, axis=0), np.repeat(v[:1], 2)
        fl = Flight.make(p[:-1], p[1:], t[:-1], t[1:], v[:-1], v[1:])
        found, breaches = [], []
        for tr in self._tracks:
            d, when, breached = self._closest(tr, fl, np.arange(fl.p0.shape[0]))
            if np.isfinite(d).any():
                k = int(np.argmin(d))
                found.append(Approach(float(d[k]), tr.index, float(when[k])))
                if breached.any():
                    breaches.append(found[-1])
        key = lambda a: (a.distance, a.obstacle)  # noqa: E731
        closest = min(found, key=key) if found else None
        return Clearance(closest, tuple(sorted(breaches, key=key)))


def _flight(p0, p1, t0, t1, v0, v1) -> Flight:
    p0 = np.atleast_2d(np.asarray(p0, float))
    p1 = np.atleast_2d(np.asarray(p1, float))
    return Flight.make(p0, p1, t0, t1, v0, v1)


@dataclass(frozen=True)
class PairApproach:
    """The closest approach of two flights under a :class:`Separation`: the ``time``
    (s) of the smallest separation ratio, the ``horizontal`` distance and the height
    difference ``vertical`` (``>= 0``) then, the ``ratio`` itself
    (``max(horizontal / lateral, vertical / vertical)``, its minimum over time) and
    whether separation is ``lost`` (``ratio < 1``: at some instant closer than both
    minima at once). Two flights never there at one instant: ``time`` nan, the rest
    ``inf`` and not lost."""

    time: float
    horizontal: float
    vertical: float
    ratio: float
    lost: bool


def pairwise_approaches(trajectories: Sequence[Samples], separation: Separation,
                        hold_start: bool = True, hold_end: bool = True
                        ) -> list[tuple[int, int, PairApproach]]:
    """The exact closest approach (:class:`PairApproach`) of every pair ``i < j`` of
    ``trajectories`` (samples ``t, x, y, h, v`` flown by the flight law) that are
    there at one instant at least, sorted by ``(i, j)``. Before its first sample and
    after its last each holds its position (``hold_start``, ``hold_end``) or is
    absent.

    All pieces of all trajectories go into one batch: outside the span of all the
    samples every trajectory is still or absent, so holds are cut to that span; the
    pieces' time boxes are swept in time order (:meth:`~.broadphase.TimeBoxes.
    pairs_in_time`) for the pairs of pieces of two trajectories flown at one
    instant; the ratio at both ends of each such pair bounds its pair of
    trajectories' minimum from above, and only the pairs of pieces whose boxes' ratio
    floor is not above that bound are measured exactly
    (:func:`~.separation.ratio_minimum`)."""
    if not isinstance(separation, Separation):
        raise ArgumentError("separation", f"must be a Separation (got {separation!r})")
    for flag, value in (("hold_start", hold_start), ("hold_end", hold_end)):
        if not isinstance(value, bool):
            raise ArgumentError(flag, f"must be True or False (got {value!r})")
    tracks = [_Track(i, OtherVehicle(str(i), traj, separation, hold_start, hold_end),
                     where=f"trajectories[{i}]") for i, traj in enumerate(trajectories)]
    if len(tracks) < 2:
        return []
    fleet = _Fleet(tracks)
    t_min = min(tr.start for tr in tracks)
    t_max = max(tr.end for tr in tracks)
    boxes = fleet.boxes(t_min, t_max, grown=False)
    p, q = boxes.pairs_in_time()
    va, vb = fleet.vehicle[p], fleet.vehicle[q]
    other = (va != vb) & (boxes.ta[p] <= boxes.tb[p]) & (boxes.ta[q] <= boxes.tb[q])
    p, q, va, vb = p[other], q[other], va[other], vb[other]
    if p.size == 0:
        return []
    swap = va > vb
    p, q = np.where(swap, q, p), np.where(swap, p, q)
    va, vb = np.minimum(va, vb), np.maximum(va, vb)
    a = np.maximum(boxes.ta[p], boxes.ta[q])
    b = np.maximum(np.minimum(boxes.tb[p], boxes.tb[q]), a)
    pair, group = np.unique(va * len(tracks) + vb, return_inverse=True)
    lat = np.full(p.size, separation.lateral)
    vert = np.full(p.size, separation.vertical)
    floor = box_ratio_floor(fleet.box_lo[p], fleet.box_hi[p], fleet.box_lo[q], fleet.box_hi[q],
                            lat, vert)
    ends = [separation.ratio(*gaps(fleet.flight, p, fleet.flight, q, t)) for t in (a, b)]
    k = np.flatnonzero(floor <= _row_minimum(group, np.minimum(*ends), pair.size)[group])
    r, t, hz, vt = ratio_minimum(fleet.flight, p[k], fleet.flight, q[k], a[k], b[k], lat[k],
                                 vert[k])
    order = np.lexsort((t, r, group[k]))
    first = order[np.r_[True, group[k][order][1:] != group[k][order][:-1]]]
    out = []
    for f in first:
        i, j = divmod(int(pair[group[k][f]]), len(tracks))
        out.append((i, j, PairApproach(float(t[f]), float(hz[f]), float(vt[f]), float(r[f]),
                                       bool(r[f] < 1.0))))
    return out


def closest_approach(a: Samples, b: Samples, separation: Separation, hold_start: bool = True,
                     hold_end: bool = True) -> PairApproach:
    """The exact closest approach of two trajectories under ``separation``: the
    smallest over time of the separation ratio (:func:`pairwise_approaches` for the
    pair, whose rules it follows; ``hold_start``, ``hold_end`` for both)."""
    out = pairwise_approaches([a, b], separation, hold_start, hold_end)
    return out[0][2] if out else PairApproach(math.nan, math.inf, math.inf, math.inf, False)
