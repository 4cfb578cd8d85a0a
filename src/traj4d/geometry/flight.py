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

