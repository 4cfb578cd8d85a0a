"""The vehicle's flight along a batch of straight segments (docs/result-format.md).

Each segment is flown from ``t0`` to ``t1`` with speed linear in time from ``v0``
to ``v1`` (constant acceleration); :meth:`Flight.position` gives where the
vehicle is at any time, normalized to reach ``p1`` at ``t1`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        acc = np.where(dt > 0, (v1 - v0) / np.where(dt > 0, dt, 1.0), 0.0)
        s_total = 0.5 * (v0 + v1) * np.maximum(dt, 0.0)
        return Flight(p0, p1, t0, t1, v0, acc, s_total)

    def subset(self, idx: np.ndarray) -> Flight:
        return Flight(*(getattr(self, k)[idx] for k in
                         ("p0", "p1", "t0", "t1", "v0", "acc", "s_total")))

    def position(self, seg: np.ndarray, t: np.ndarray) -> np.ndarray:
        """``(k, 3)`` positions of segments ``seg`` at times ``t`` (clipped to the flight)."""
        t0, t1 = self.t0[seg], self.t1[seg]
        dt = t1 - t0
        tau = np.clip(t - t0, 0.0, np.maximum(dt, 0.0))
        s = self.v0[seg] * tau + 0.5 * self.acc[seg] * tau * tau
        st = self.s_total[seg]
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(st > 0, s / np.where(st > 0, st, 1.0),
                            np.where(dt > 0, tau / np.where(dt > 0, dt, 1.0), 0.0))
        frac = np.clip(frac, 0.0, 1.0)
        a = self.p0[seg]
        return a + frac[:, None] * (self.p1[seg] - a)

