"""The vehicle's flight along a batch of straight segments (docs/result-format.md).

Each segment is flown from ``t0`` to ``t1`` with speed linear in time from ``v0``
to ``v1`` (constant acceleration, the law of :mod:`traj4d.kinematics`);
:meth:`Flight.position` gives where the vehicle is at any time, normalized by the
distance the speed profile covers so that it reaches ``p1`` at ``t1`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics


@dataclass(frozen=True)
class Flight:
    """Straight segments flown from ``t0`` to ``t1`` with speed linear in time."""

    p0: np.ndarray
    p1: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    v0: np.ndarray
    acc: np.ndarray
    s_total: np.ndarray  # distance covered by the speed profile (normalizes the fraction)

    @staticmethod
    def make(p0, p1, t0, t1, v0, v1) -> Flight:
        n = p0.shape[0]
        t0, t1, v0, v1 = (np.broadcast_to(np.asarray(a, float), (n,)).copy()
                          for a in (t0, t1, v0, v1))
        dt = t1 - t0
        acc = kinematics.acceleration(v0, v1, dt)
        s_total = kinematics.profile_distance(v0, v1, dt)
        return Flight(p0, p1, t0, t1, v0, acc, s_total)

    def subset(self, idx: np.ndarray) -> Flight:
        return Flight(*(getattr(self, k)[idx] for k in
                         ("p0", "p1", "t0", "t1", "v0", "acc", "s_total")))

    def within(self, on: float, off: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The segments flown at some time of the closed window ``[on, off]``, and when
        each is inside it: ``rows (k,)``, ``lo (k,)``, ``hi (k,)`` with ``[lo, hi] =
        [t0, t1] & [on, off]`` (a single instant where the two only touch)."""
        lo = np.maximum(self.t0, on)
        hi = np.minimum(np.maximum(self.t1, self.t0), off)
        rows = np.flatnonzero(lo <= hi)
        return rows, lo[rows], hi[rows]

    def sub_segments(self, rows: np.ndarray, lo: np.ndarray, hi: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What segments ``rows`` fly from ``lo`` to ``hi`` (inside their flights): the
        straight sub-segments ``q0 -> q1`` ``(k, 3)`` and the speeds ``(k,)`` at both
        ends. Exact: the vehicle flies straight, so the positions at the two times bound
        everything it passes in between; a sub-flight that ends where its flight ends
        takes the segment's own end point (no rounding of the law there)."""
        q0 = self.position(rows, lo)
        q1 = self.position(rows, hi)
        q0 = np.where((lo <= self.t0[rows])[:, None], self.p0[rows], q0)
        q1 = np.where((hi >= self.t1[rows])[:, None], self.p1[rows], q1)
        w0 = kinematics.speed(self.v0[rows], self.acc[rows], lo - self.t0[rows])
        w1 = kinematics.speed(self.v0[rows], self.acc[rows], hi - self.t0[rows])
        return q0, q1, np.maximum(w0, 0.0), np.maximum(w1, 0.0)

    def position(self, seg: np.ndarray, t: np.ndarray) -> np.ndarray:
        """``(k, 3)`` positions of segments ``seg`` at times ``t`` (clipped to the flight).

        A segment whose speed profile covers no distance (both speeds 0) moves
        linearly in time instead."""
        t0, t1 = self.t0[seg], self.t1[seg]
        dt = t1 - t0
        tau = np.clip(t - t0, 0.0, np.maximum(dt, 0.0))
        s = kinematics.distance(self.v0[seg], self.acc[seg], tau)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = kinematics.fraction(s, self.s_total[seg], fallback=kinematics.fraction(tau, dt))
        return kinematics.along(self.p0[seg], self.p1[seg], frac)

