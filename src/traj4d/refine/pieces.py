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

from .. import kinematics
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
    ``start``: the first node's time on the scenario's clock (the start's ``t``).
    """

    long: bool
    first: float  # seconds
    count: int  # pieces per interval in long mode (>= 2); 1 in short mode
    fixed: bool
    start: float = 0.0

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

    Each node interval is flown straight with constant acceleration
    (:mod:`traj4d.kinematics`) in time ``2 |dp| / (v0 + v1)``; it is cut at the times
    ``pieces.boundaries(time)``, so the pieces obey the same law exactly (the
    distance covered by time ``tau`` is ``v0 tau + a tau^2 / 2``, its share of the
    interval normalized by the interval's length) and are at most 1 s long. The
    first sample is at ``pieces.start``.
    """
    p = np.asarray(points, float)
    v = np.maximum(np.asarray(speeds, float), 0.0)
    d = p[1:] - p[:-1]
    # one row at a time, as the 1-D norm rounds (a (m, 3) norm sums in its own way)
    length = np.array([np.linalg.norm(row) for row in d], dtype=float)
    v0, v1 = v[:-1], v[1:]
    stopped = np.flatnonzero(v0 + v1 <= 0)
    if stopped.size:
        raise ValueError(f"segment {stopped[0]}: both end speeds are 0")
    dt = kinematics.duration(length, v0, v1)
    acc = kinematics.acceleration(v0, v1, dt)
    t_node = pieces.start + np.concatenate([[0.0], np.cumsum(dt)])
    # the inner cut times of each interval, and the interval each belongs to
    inner = [pieces.boundaries(x)[1:-1] for x in dt]
    counts = np.array([a.size for a in inner], dtype=int)
    seg = np.repeat(np.arange(dt.size), counts)
    tau = np.concatenate(inner) if inner else np.zeros(0)
    s = kinematics.distance(v0[seg], acc[seg], tau)
    moved = length[seg] > 0
    frac = kinematics.fraction(s, length[seg], clip=False)
    p_in = np.where(moved[:, None], kinematics.along(p[:-1][seg], p[1:][seg], frac), p[:-1][seg])
    # interleave: node 0, the inner samples of interval 0, node 1, ...
    is_node = np.zeros(1 + counts.sum() + counts.size, dtype=bool)
    is_node[np.concatenate([[0], np.cumsum(counts + 1)])] = True
    ts = np.empty(is_node.size)
    ps = np.empty((is_node.size, 3))
    vs = np.empty(is_node.size)
    ts[is_node], ps[is_node], vs[is_node] = t_node, p, v
    ts[~is_node] = t_node[seg] + tau
    ps[~is_node] = p_in
    vs[~is_node] = kinematics.speed(v0[seg], acc[seg], tau)
    return Trajectory.from_points(ts, ps, vs)
