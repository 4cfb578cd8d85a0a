"""The flight law between two samples: a straight segment, speed linear in time.

docs/result-format.md (eq. 56-57) fixes how the vehicle flies from ``p0`` to
``p1``: straight, its speed changing at a constant rate from ``v0`` to ``v1``,
so the segment takes ``2 |p1 - p0| / (v0 + v1)``, the distance flown by time
``tau`` after its start is ``v0 tau + a tau^2 / 2`` with ``a = (v1 - v0) / dt``,
and the vehicle is at ``p0 + (s / S) (p1 - p0)``. This module owns that law, once,
for every caller: ``Trajectory`` (timing and interpolation of samples),
``geometry.flight.Flight`` (the moving-obstacle checks) and ``refine.pieces``
(the refined output samples). It sits below all of them and imports only numpy.

The callers normalize the fraction ``s / S`` differently, and each keeps its own
rule (:func:`fraction`'s arguments):

* samples whose times come from their positions (``Trajectory``, ``refine.pieces``)
  divide by the segment's straight length, 0 for a segment of no length;
* a flight given by its times (``Flight``) divides by the distance its speed
  profile covers, ``(v0 + v1) dt / 2`` (:func:`profile_distance`), so that it
  reaches ``p1`` at ``t1`` whatever the times say, and goes by time, ``tau / dt``,
  where that distance is 0;
* the fraction is clipped to ``[0, 1]``, except for ``refine.pieces``, whose cut
  times lie inside the interval.

Every function is elementwise over numpy arrays (or scalars) of matching shapes.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np

Values: TypeAlias = "np.ndarray | float"
"""An array of values, or one value (numpy scalars included)."""

__all__ = ["acceleration", "along", "distance", "duration", "fraction", "profile_distance",
           "speed"]


def duration(length: Values, v0: Values, v1: Values) -> Values:
    """Time to fly ``length`` with speed linear in time from ``v0`` to ``v1`` (eq. 57):
    ``2 length / (v0 + v1)``; the caller keeps ``v0 + v1 > 0``."""
    return 2.0 * length / (v0 + v1)


def acceleration(v0: Values, v1: Values, dt: Values) -> np.ndarray:
    """The constant rate ``(v1 - v0) / dt`` of a segment flown in ``dt``; 0 where ``dt <= 0``."""
    ok = dt > 0
    return np.where(ok, (v1 - v0) / np.where(ok, dt, 1.0), 0.0)


def distance(v0: Values, acc: Values, tau: Values, *, square_first: bool = False) -> Values:
    """Distance flown by ``tau`` after the start: ``v0 tau + acc tau^2 / 2``.

    Evaluated as ``v0 tau + ((acc / 2) tau) tau``, or as ``v0 tau + (acc / 2) (tau
    tau)`` with ``square_first``. Both are the same law and may differ in the last
    bit; each caller keeps one order, so that its positions are reproducible
    (``Trajectory.position_at`` and the export samples square first)."""
    if square_first:
        return v0 * tau + 0.5 * acc * (tau * tau)
    return v0 * tau + 0.5 * acc * tau * tau


def speed(v0: Values, acc: Values, tau: Values) -> Values:
    """Speed ``tau`` after the start: ``v0 + acc tau``."""
    return v0 + acc * tau


def profile_distance(v0: Values, v1: Values, dt: Values) -> np.ndarray:
    """Distance the speed profile covers in ``dt``: ``(v0 + v1) / 2 * dt``, 0 for ``dt <= 0``."""
    return 0.5 * (v0 + v1) * np.maximum(dt, 0.0)


def fraction(s: Values, total: Values, fallback: Values = 0.0, *, clip: bool = True
             ) -> np.ndarray:
    """The share ``s / total`` of the segment flown, ``fallback`` where ``total <= 0``;
    clipped to ``[0, 1]`` (the vehicle stays on the segment) unless ``clip`` is False."""
    ok = total > 0
    f = np.where(ok, s / np.where(ok, total, 1.0), fallback)
    return np.clip(f, 0.0, 1.0) if clip else f


def along(p0: np.ndarray, p1: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """``(n, 3)`` points ``p0 + frac (p1 - p0)`` on segments ``(n, 3)`` at fractions ``(n,)``."""
    return p0 + frac[:, None] * (p1 - p0)
