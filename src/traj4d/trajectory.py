"""A trajectory: samples (t, x, y, h, v) flown with constant acceleration between them.

docs/result-format.md fixes the motion between two samples: the straight segment,
speed changing linearly in time, so ``t[k+1] - t[k] = 2 |p[k+1] - p[k]| /
(v[k] + v[k+1])`` (eq. 56-57); :mod:`traj4d.kinematics` owns that law. This module
applies it to samples: timing them from their positions, interpolation at any
time (normalized by each segment's straight length), per-segment quantities and
the metrics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Parallel arrays of samples; ``t`` starts at 0 and increases."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    v: np.ndarray

    def __post_init__(self) -> None:
        arrays = [_readonly(getattr(self, k)) for k in ("t", "x", "y", "h", "v")]
        n = {a.shape for a in arrays}
        if len(n) != 1 or arrays[0].ndim != 1:
            raise ValueError(f"trajectory arrays must be 1-D and of equal length, got {n}")
        for k, a in zip(("t", "x", "y", "h", "v"), arrays, strict=True):
            object.__setattr__(self, k, a)

    @classmethod
    def empty(cls) -> Trajectory:
        z = np.zeros(0)
        return cls(z, z, z, z, z)

    @classmethod
    def from_points(cls, t, points, v) -> Trajectory:
        p = np.asarray(points, float)
        return cls(np.asarray(t, float), p[:, 0], p[:, 1], p[:, 2], np.asarray(v, float))

    @classmethod
    def from_path(cls, points, speeds) -> Trajectory:
        """Samples at ``points`` (n, 3) with ``speeds`` (n,), timed by the constant-
        acceleration rule: ``t[k+1] - t[k] = 2 |p[k+1] - p[k]| / (v[k] + v[k+1])``."""
        p = np.asarray(points, float)
        v = np.asarray(speeds, float)
        lengths = np.linalg.norm(np.diff(p, axis=0), axis=1)
        t = np.concatenate([[0.0], np.cumsum(kinematics.duration(lengths, v[:-1], v[1:]))])
        return cls.from_points(t, p, v)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def is_empty(self) -> bool:
        return len(self) == 0

    @property
    def points(self) -> np.ndarray:
        """(n, 3) positions."""
        return np.stack([self.x, self.y, self.h], axis=1)

    @property
    def segment_lengths(self) -> np.ndarray:
        """(n-1,) straight-line lengths."""
        return np.linalg.norm(np.diff(self.points, axis=0), axis=1)

    @property
    def distance(self) -> float:
        return float(self.segment_lengths.sum()) if len(self) > 1 else 0.0

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self) else 0.0

    def cost(self, kd: float, kt: float) -> float:
        """Eq. 1: ``kd * distance + kt * time``."""
        return kd * self.distance + kt * self.duration

    def metrics(self, kd: float, kt: float) -> dict[str, float]:
        return {"distance": self.distance, "time": self.duration, "cost": self.cost(kd, kt)}

    def position_at(self, times: np.ndarray) -> np.ndarray:
        """(m, 3) positions at ``times`` under constant acceleration per segment.

        Times outside the samples are clamped to the first or last segment's ends;
        the distance flown is normalized by the segment's straight length (0 for
        a segment of no length) and clipped to the segment."""
        times = np.asarray(times, float)
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, max(len(self) - 2, 0))
        if len(self) < 2:
            return np.repeat(self.points[:1], times.size, axis=0)
        dt = self.t[k + 1] - self.t[k]
        tau = np.clip(times - self.t[k], 0.0, dt)
        v0 = self.v[k]
        acc = kinematics.acceleration(v0, self.v[k + 1], dt)
        s = kinematics.distance(v0, acc, tau, square_first=True)
        frac = kinematics.fraction(s, self.segment_lengths[k])
        p = self.points
        return kinematics.along(p[k], p[k + 1], frac)
