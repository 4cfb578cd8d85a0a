"""Flown tracks: a track read from CSV, checked against the world, compared with its plan
(``traj4d verify SCENARIO track.csv [--plan RESULT]``; docs/result-format.md, Flying a
plan in BlueSky).

A track is a ``t,x,y,h,v`` CSV (the ``csv`` export's and ``traj4d simulate``'s
columns; others are ignored) in the scenario's units, joined by straight lines with
speed linear in time, as a result's samples are. Its check is the verifier's
collision test (:func:`traj4d.verification.verify`, every obstacle at every instant
between the samples, its safety margin included) and its closest approach (as
:func:`traj4d.geometry.clearance.clearance_metrics` measures a result's), nothing
else: a flown track keeps no vehicle limit exactly, and it ends where the aircraft
stopped being guided.

Against a plan (its best trajectory):

* cross-track: each flown point's horizontal distance to the plan's path;
* vertical: its height minus the plan's at the nearest point of the path;
* along-track lag: how far along the path the plan was at each flown instant minus
  how far the track was (> 0: behind), and the time lag: the flown instant minus the
  plan's time at the flown point (> 0: late; large where the plan is slow or waits);
* arrival: the track's last time minus the plan's.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .scenario import Scenario
from .trajectory import Trajectory

__all__ = ["PlanDeviation", "TrackCheck", "check_track", "compare_with_plan", "read_track"]

COLUMNS = ("t", "x", "y", "h", "v")


def read_track(path: str | os.PathLike[str]) -> Trajectory:
    """The ``t,x,y,h,v`` columns of a track CSV; ``InputError`` names the column and row."""
    name = os.fspath(path)
    with open(path, encoding="utf-8", newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise InputError(name, missing[0], "is a required column of a track (t, x, y, h, v)")
        values: dict[str, list[float]] = {c: [] for c in COLUMNS}
        for row_number, row in enumerate(reader, start=2):
            for c in COLUMNS:
                try:
                    value = float(row[c])
                except (TypeError, ValueError):
                    value = math.nan
                if not math.isfinite(value):
                    raise InputError(name, c, f"must be a finite number (row {row_number}:"
                                              f" {row[c]!r})")
                values[c].append(value)
    t = np.array(values["t"])
    if t.size == 0:
        raise InputError(name, "t", "the track has no rows")
    if np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise InputError(name, "t", f"must increase from row to row (rows {k + 2} and {k + 3})")
    return Trajectory(t, np.array(values["x"]), np.array(values["y"]), np.array(values["h"]),
                      np.array(values["v"]))


@dataclass(frozen=True)
class TrackCheck:
    """The track's collisions (the verifier's lines) and its closest approach."""

    collisions: tuple[str, ...]
    clearance: float | None
    clearance_obstacle: str | None
    clearance_time: float | None

    @property
    def ok(self) -> bool:
        return not self.collisions


def check_track(scenario: Scenario, track: Trajectory) -> TrackCheck:
    """Whether ``track`` keeps out of every obstacle and its margin at every instant
    (``safety.margin``, not the tracking allowance the plan kept on top of it)."""
    from .geometry.clearance import clearance_metrics
    from .verification import verify

    # a flown track keeps the margins alone: the tracking allowance is the plan's
    world = scenario.flown_world if scenario.obstacles else None
    found = verify(scenario, track, kind="refined", to_goal=False, world=world).violations
    collisions = tuple(v.message for v in found if v.rule == "collision")
    if world is None:
        return TrackCheck(collisions, None, None, None)
    m = clearance_metrics(world, track.t, track.points, track.v)
    if m["clearance"] is None:
        return TrackCheck(collisions, None, None, None)
    return TrackCheck(collisions, float(m["clearance"]), str(m["clearance_obstacle"]),
                      float(m["clearance_time"]))


@dataclass(frozen=True)
class PlanDeviation:
    """How the track strayed from the plan: the largest cross-track distance, vertical
    difference and along-track lag (scenario units; signed, the largest in size: > 0
    above, behind), the largest time lag (seconds, > 0 late) and the arrival time
    difference (seconds, > 0 late)."""

    cross_track: float
    vertical: float
    lag: float
    time_lag: float
    arrival: float


@dataclass(frozen=True)
class _Projection:
    """Points projected on the plan's path (horizontally): their distance to it, the
    plan's height, its horizontal along-track distance and its time there."""

    distance: np.ndarray
    h: np.ndarray
    along: np.ndarray
    t: np.ndarray


def _project(plan: Trajectory, q: np.ndarray) -> _Projection:
    from .geometry.clearance import time_at_fraction

    p = plan.points
    a, b = p[:-1, :2], p[1:, :2]
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    rel = q[:, None, :2] - a[None]
    frac = np.einsum("nij,ij->ni", rel, ab) / np.where(length2 > 0, length2, 1.0)
    frac = np.clip(np.where(length2 > 0, frac, 0.0), 0.0, 1.0)
    foot = a[None] + frac[..., None] * ab[None]
    dist = np.linalg.norm(q[:, None, :2] - foot, axis=2)
    k = np.argmin(dist, axis=1)
    rows = np.arange(len(q))
    f = frac[rows, k]
    horizontal = np.sqrt(length2)
    start = np.concatenate([[0.0], np.cumsum(horizontal)])
    return _Projection(
        dist[rows, k],
        p[k, 2] + f * (p[k + 1, 2] - p[k, 2]),
        start[k] + f * horizontal[k],
        time_at_fraction(plan.t[k], plan.t[k + 1], plan.v[k], plan.v[k + 1], f),
    )


def _signed_largest(values: np.ndarray) -> float:
    return float(values[int(np.argmax(np.abs(values)))])


def compare_with_plan(track: Trajectory, plan: Trajectory) -> PlanDeviation:
    """The track's deviation from ``plan`` (see the module's text): the along-track lag
    is how far along the path the plan was at each flown instant minus how far the
    track was; the time lag, each flown instant minus the plan's time at the flown
    point (large where the plan is slow, even for a small lag)."""
    if len(plan) < 2:
        raise ValueError("the plan needs at least two samples")
    flown = _project(plan, track.points)
    planned = _project(plan, plan.position_at(track.t))
    return PlanDeviation(float(np.max(flown.distance)), _signed_largest(track.h - flown.h),
                         _signed_largest(planned.along - flown.along),
                         _signed_largest(track.t - flown.t),
                         float(track.t[-1] - plan.t[-1]))
