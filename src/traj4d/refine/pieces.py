"""Output sampling: how each NLP interval is cut into samples at most 1 s apart.

The NLP's intervals are straight constant-acceleration segments; the result
format wants samples at most :data:`SAMPLE_SPACING` apart. :class:`Pieces` says
where each interval is cut (the NLP imposes the yaw, climb and speed-field limits
on exactly those samples), :func:`samples_from_nodes` makes the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..trajectory import Trajectory

SAMPLE_SPACING = 1.0
"""Seconds: the refined samples are at most this far apart (docs/result-format.md)."""


@dataclass(frozen=True, slots=True)
class Pieces:
    """How each NLP interval (time ``dt``) is cut into output sample intervals.

    ``long`` mode (``dt >= first`` enforced): a first piece of exactly ``first``
    seconds, then the rest of the interval in equal pieces of at most ``first``
    seconds — exactly ``count - 1`` of them when ``fixed`` (speed fields, whose
    limits the NLP imposes at those very samples), else as few as possible.
    ``short`` mode (``dt <= first`` enforced): one piece, the whole interval.
    The yaw rate at a node is the heading change over the first piece.
    """

    long: bool
    first: float  # seconds
    count: int  # pieces per interval in long mode (>= 2); 1 in short mode
    fixed: bool

    def boundaries(self, dt: float) -> np.ndarray:
        """Piece boundary times ``0 = tau_0 < ... = dt`` of an interval of ``dt`` s."""
        if not self.long or dt <= self.first:
            return np.array([0.0, dt])
        n = self.count - 1 if self.fixed else max(1, math.ceil((dt - self.first) / self.first
                                                                - 1e-9))
        rest = self.first + (dt - self.first) * np.arange(1, n + 1) / n
        return np.concatenate([[0.0, self.first], rest])


def choose_pieces(t_f: float, nodes: int, horizon: float, fixed: bool,
                  max_count: int = 12) -> Pieces:
    """The sampling scheme for ``nodes`` intervals of a flight of about ``t_f`` s.

    Long mode when the intervals are at least 1.5 s; its piece count lets
    ``t_f`` grow to the horizon (capped at ``max_count``, which then caps ``t_f``).
    """
    first = SAMPLE_SPACING * (1 - 1e-9)
    if t_f / nodes >= 1.5 * first:
        count = int(np.clip(math.ceil(horizon / (nodes * first) - 1e-9), 2, max_count))
        return Pieces(True, first, count, fixed)
    return Pieces(False, first, 1, fixed)


def node_count(t_f: float, preferred: int) -> int:
    """Intervals for a flight of about ``t_f`` s: ``preferred``, but no more than keep
    them 1.5 s long (long mode) while that leaves at least 8; very short flights get
    intervals of about 0.7 s (short mode)."""
    long_max = math.floor(t_f / 1.5)
    if long_max >= 8:
        return max(2, min(preferred, long_max))
    return int(max(2, min(preferred, math.ceil(1.5 * t_f))))



def samples_from_nodes(points: np.ndarray, speeds: np.ndarray, pieces: Pieces) -> Trajectory:
    """docs/result-format.md samples from node positions ``(N+1, 3)`` and speeds ``(N+1,)``.

    Each node interval is flown straight with constant acceleration in time
    ``2 |dp| / (v0 + v1)``; it is cut at the times ``pieces.boundaries(time)``, so
    the pieces obey the same rule exactly (the distance covered by time ``tau`` is
    ``v0 tau + a tau^2 / 2``) and are at most 1 s long.
    """
    p = np.asarray(points, float)
    v = np.maximum(np.asarray(speeds, float), 0.0)
    ts, ps, vs = [0.0], [p[0]], [v[0]]
    t = 0.0
    for k in range(len(p) - 1):
        d = p[k + 1] - p[k]
        length = float(np.linalg.norm(d))
        vsum = v[k] + v[k + 1]
        if vsum <= 0:
            raise ValueError(f"segment {k}: both end speeds are 0")
        dt = 2.0 * length / vsum
        acc = (v[k + 1] - v[k]) / dt if dt > 0 else 0.0
        taus = pieces.boundaries(dt)
        for tau in taus[1:-1]:
            s = v[k] * tau + 0.5 * acc * tau * tau
            ts.append(t + tau)
            ps.append(p[k] + (s / length) * d if length > 0 else p[k])
            vs.append(v[k] + acc * tau)
        t += dt
        ts.append(t)
        ps.append(p[k + 1])
        vs.append(v[k + 1])
    return Trajectory.from_points(np.array(ts), np.array(ps), np.array(vs))
