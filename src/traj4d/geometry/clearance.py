"""Clearance: how close a trajectory comes to each obstacle, and when.

A trajectory flies straight between its samples with speed linear in time
(:mod:`traj4d.kinematics`). Against a **static** obstacle the closest approach
is exact: the exact segment distances of the obstacle's kind
(:mod:`.distance`), the smallest over the segments, the time recovered from
the time law. Against a **moving** obstacle it is a guaranteed lower bound,
never overstated: the flight is cut into time slices; over a slice the vehicle
stays on the straight sub-segment it flies and every pose of the obstacle lies
within ``delta`` (a proven bound of how far any of its points moves, the one the
moving checks use) of its envelope at the slice's midpoint, so the slice's
distance is at least ``segment distance to that envelope - delta``. Slices whose
bound is not within ``tolerance`` of a distance actually reached (the exact
distance at a slice's midpoint instant) are halved, up to ``MAX_ROUNDS`` times;
the reported distance is the smallest bound, so it can understate the true
clearance by at most the remaining gap. Where the moving test of :mod:`.moving`
proves the flight keeps the obstacle's margin, the bound is at least the margin.

Only obstacles whose boxes come near the flight are measured exactly: a box
distance bounds each obstacle's clearance from below, and obstacles are taken
in that order until the bound passes both the best distance so far and the
obstacle's own margin.

An obstacle with a time window is measured over the part of the flight inside
it only (the exact sub-segments of :meth:`Flight.sub_segments`; for a moving one,
its slices start and end there); a trajectory never flown while it exists has no
approach to it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .flight import Flight

if TYPE_CHECKING:
    from .world import World

MAX_ROUNDS = 24  # halvings of a moving obstacle's slices
TOLERANCE = 1e-3  # length units: how far a moving obstacle's bound may sit below a reached distance
_CHUNK = 2048  # obstacles per box-distance pass (memory: chunk x segments x 3 floats)


@dataclass(frozen=True)
class Approach:
    """The closest approach to one obstacle: ``distance`` (length; exact for a static
    obstacle, a lower bound for a moving one), ``obstacle`` (its index in the
    world), ``time`` (s from the start) where it happens."""

    distance: float
    obstacle: int
    time: float


@dataclass(frozen=True)
class Clearance:
    """``closest``: the smallest approach over every obstacle (None without obstacles);
    ``breaches``: every obstacle approached closer than its margin, closest first."""

    closest: Approach | None
    breaches: tuple[Approach, ...]


def time_at_fraction(t0: np.ndarray, t1: np.ndarray, v0: np.ndarray, v1: np.ndarray,
                     frac: np.ndarray) -> np.ndarray:
    """When a segment flown from ``t0`` to ``t1`` (speed ``v0 -> v1``, linear in time)
    has covered the fraction ``frac`` of its length: ``s = v0 tau + a tau^2 / 2``
    solved as ``tau = 2 s / (v0 + sqrt(v0^2 + 2 a s))`` (no cancellation)."""
    dt = np.maximum(t1 - t0, 0.0)
    total = 0.5 * (v0 + v1) * dt
    s = np.clip(frac, 0.0, 1.0) * total
    with np.errstate(divide="ignore", invalid="ignore"):
        acc = np.where(dt > 0, (v1 - v0) / np.where(dt > 0, dt, 1.0), 0.0)
        root = np.sqrt(np.maximum(v0 * v0 + 2.0 * acc * s, 0.0))
        tau = np.where(v0 + root > 0, 2.0 * s / (v0 + root), frac * dt)
    return t0 + np.clip(np.nan_to_num(tau), 0.0, dt)


def _box_distances(boxes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Smallest distance from each box ``(n, 2, 3)`` to any of the boxes ``[lo, hi]``
    ``(k, 3)``: a lower bound of every distance between their contents."""
    out = np.empty(boxes.shape[0])
    for a in range(0, boxes.shape[0], _CHUNK):
        b = boxes[a:a + _CHUNK]
        gap = np.maximum(np.maximum(b[:, None, 0] - hi[None], lo[None] - b[:, None, 1]), 0.0)
        out[a:a + _CHUNK] = np.sqrt((gap * gap).sum(-1)).min(axis=1)
    return out


def measure(world: World, t: np.ndarray, p: np.ndarray, v: np.ndarray) -> Clearance:
    """The clearance of the trajectory ``t (n,)``, ``p (n, 3)``, ``v (n,)`` in ``world``."""
    t, p, v = (np.asarray(a, float) for a in (t, p, v))
    if not world.specs:
        return Clearance(None, ())
    if p.shape[0] < 2:  # a single point: its own zero-length segment
        t, p, v = np.repeat(t[:1], 2), np.repeat(p[:1], 2, axis=0), np.repeat(v[:1], 2)
    p0, p1 = p[:-1], p[1:]
    found: list[Approach] = []
    statics = world.static_ids
    if statics:
        found += _static(world, statics, t[:-1], t[1:], v[:-1], v[1:], p0, p1)
    flight = Flight.make(p0, p1, t[:-1], t[1:], v[:-1], v[1:])
    for w in world.windowed:
        rows, lo, hi = flight.within(w.on, w.off)
        if rows.size:
            q0, q1, w0, w1 = flight.sub_segments(rows, lo, hi)
            found += [Approach(a.distance, w.ids[a.obstacle], a.time) for a in
                      _static(w.world, w.world.static_ids, lo, hi, w0, w1, q0, q1)]
    for mv in world.moving:
        d, when = mv.clearance_bound(flight, TOLERANCE, MAX_ROUNDS)
        if not np.isfinite(d):
            continue  # never flown while it exists
        if mv.margin > d and not mv.segments_hit(flight).any():
            d = mv.margin  # the swept test proved the margin kept: a bound as good
        found.append(Approach(d, mv.index, when))
    closest = min(found, key=lambda a: (a.distance, a.obstacle)) if found else None
    margins = [world.specs[a.obstacle].margin for a in found]
    breaches = sorted((a for a, m in zip(found, margins, strict=True) if a.distance < m),
                      key=lambda a: (a.distance, a.obstacle))
    return Clearance(closest, tuple(breaches))


def _static(world: World, ids: list[int], t0, t1, v0, v1, p0, p1) -> list[Approach]:
    """Exact closest approaches to the static obstacles ``ids`` of segments ``p0 -> p1``
    flown from ``t0`` to ``t1`` with speeds ``v0 -> v1`` (``(k,)`` each)."""
    lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
    boxes = np.stack([world.static_box(i) for i in ids])
    bound = _box_distances(boxes, lo, hi)
    margins = np.array([world.specs[i].margin for i in ids])
    out: list[Approach] = []
    best = np.inf
    for j in np.argsort(bound, kind="stable"):
        if bound[j] >= best and bound[j] >= margins[j]:
            continue  # neither the closest nor a breach
        d, alpha = world.static_segment_distances(ids[j], p0, p1)
        k = int(np.argmin(d))
        when = time_at_fraction(t0[k:k + 1], t1[k:k + 1], v0[k:k + 1], v1[k:k + 1],
                                alpha[k:k + 1])
        out.append(Approach(float(d[k]), ids[j], float(when[0])))
        best = min(best, float(d[k]))
    return out


def clearance_metrics(world, t: np.ndarray, p: np.ndarray, v: np.ndarray, *,
                      key: str = "clearance") -> dict[str, float | str | None]:
    """``clearance``, ``clearance_obstacle`` (name) and ``clearance_time`` of a
    trajectory (docs/result-format.md); ``None`` without obstacles or samples.
    ``world``: a :class:`World` or any validator with ``clearance`` and ``names``
    (``traj4d.validity.MotionValidator``); ``key`` names the three entries
    (``separation`` for other vehicles: ``separation_obstacle`` is the vehicle)."""
    closest = world.clearance(t, p, v).closest if len(t) else None
    if closest is None:
        return {key: None, f"{key}_obstacle": None, f"{key}_time": None}
    return {key: closest.distance, f"{key}_obstacle": world.names[closest.obstacle],
            f"{key}_time": closest.time}
