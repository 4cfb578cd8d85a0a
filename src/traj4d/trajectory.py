"""A trajectory: samples (t, x, y, h, v) flown with constant acceleration between them.

docs/result-format.md fixes the motion between two samples: the straight segment,
speed changing linearly in time, so ``t[k+1] - t[k] = 2 |p[k+1] - p[k]| /
(v[k] + v[k+1])`` (eq. 56-57); :mod:`traj4d.kinematics` owns that law. This module
applies it to samples: timing them from their positions, interpolation at any
time (normalized by each segment's straight length), the vehicle's
:class:`~traj4d.state.State` at any instant, cutting and joining flights at an
instant (replanning), per-segment quantities and the metrics.

A trajectory's times are on the scenario's clock: they increase, and start
wherever its flight starts (0 for a flight from a scenario's start at t = 0, the
start's ``t`` for a replanned one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics
from .state import State, heading_of, path_angle_of


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Parallel arrays of samples; ``t`` increases (from any time: the flight's start)."""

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
    def from_path(cls, points, speeds, t0: float = 0.0) -> Trajectory:
        """Samples at ``points`` (n, 3) with ``speeds`` (n,), timed by the constant-
        acceleration rule: ``t[k+1] - t[k] = 2 |p[k+1] - p[k]| / (v[k] + v[k+1])``,
        from ``t[0] = t0``."""
        p = np.asarray(points, float)
        v = np.asarray(speeds, float)
        lengths = np.linalg.norm(np.diff(p, axis=0), axis=1)
        t = np.concatenate([[0.0], np.cumsum(kinematics.duration(lengths, v[:-1], v[1:]))])
        return cls.from_points(t + t0 if t0 else t, p, v)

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
        """The flight time ``t[-1] - t[0]`` (0 for no samples)."""
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    def cost(self, kd: float, kt: float) -> float:
        """Eq. 1: ``kd * distance + kt * time``."""
        return kd * self.distance + kt * self.duration

    def metrics(self, kd: float, kt: float) -> dict[str, float]:
        return {"distance": self.distance, "time": self.duration, "cost": self.cost(kd, kt)}

    def speed_at(self, times: np.ndarray) -> np.ndarray:
        """Speeds at ``times``: linear in time on each segment (constant acceleration),
        clamped to the first and last samples as :meth:`position_at` is."""
        times = np.asarray(times, float)
        if len(self) < 2:
            return np.repeat(self.v[:1], times.size).reshape(times.shape)
        return np.interp(times, self.t, self.v)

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

    # -- the state at an instant; cutting and joining flights (replanning) -------------------

    def state_at(self, t: float) -> State:
        """The vehicle's :class:`State` at the instant ``t`` (``t[0] <= t <= t[-1]``).

        Position and speed by the time law (:mod:`traj4d.kinematics`, the position
        normalized by the segment's straight length, as :meth:`position_at`); at a
        sample instant, the sample itself. Heading and path angle are those of the
        segment being flown: at a sample instant the segment that starts there,
        except at the last sample, which the last segment ends at. A segment with no
        horizontal motion has no heading, one with no length neither (None), and a
        trajectory of one sample has no segment. Raises ``ValueError`` for a ``t``
        outside the samples' times or a trajectory with no samples.
        """
        if self.is_empty:
            raise ValueError("a trajectory with no samples has no state")
        t = float(t)
        first, last = float(self.t[0]), float(self.t[-1])
        if not first <= t <= last:
            raise ValueError(f"t {t!r} lies outside the trajectory's times [{first!r}, {last!r}]")
        n = len(self)
        at = np.flatnonzero(self.t == t)
        if n == 1:
            return State(float(self.x[0]), float(self.y[0]), float(self.h[0]),
                         float(self.v[0]), t=t)
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, n - 2))
        if at.size:
            j = int(at[0])
            position, speed = self.points[j], float(self.v[j])
        else:
            position = self.position_at(np.array([t]))[0]
            dt = self.t[k + 1] - self.t[k]
            acc = kinematics.acceleration(self.v[k], self.v[k + 1], dt)
            speed = max(float(kinematics.speed(self.v[k], acc, t - self.t[k])), 0.0)
        d = self.points[k + 1] - self.points[k]
        dx, dy, dh = float(d[0]), float(d[1]), float(d[2])
        return State(float(position[0]), float(position[1]), float(position[2]), speed,
                     heading=heading_of(dx, dy), path_angle=path_angle_of(dx, dy, dh), t=t)

    def until(self, t: float) -> Trajectory:
        """The flight up to the instant ``t``: the samples before ``t``, then the
        vehicle's state at ``t`` (the sample itself when ``t`` is a sample's time).
        Its last segment is the part of the one flown at ``t``, on the same time law."""
        state = self.state_at(t)
        k = int(np.searchsorted(self.t, state.t, side="left"))
        return self._joined(slice(0, k), state, first=False)

    def after(self, t: float) -> Trajectory:
        """The flight from the instant ``t``: the vehicle's state at ``t`` (the sample
        itself when ``t`` is a sample's time), then the samples after ``t``."""
        state = self.state_at(t)
        k = int(np.searchsorted(self.t, state.t, side="right"))
        return self._joined(slice(k, None), state, first=True)

    def _joined(self, keep: slice, state: State, *, first: bool) -> Trajectory:
        cols = []
        for name in ("t", "x", "y", "h", "v"):
            own, new = getattr(self, name)[keep], np.array([getattr(state, name)])
            cols.append(np.concatenate([new, own] if first else [own, new]))
        return Trajectory(*cols)

    def splice(self, other: Trajectory, *, tol: float = 1e-9) -> Trajectory:
        """This flight up to ``other``'s first instant, then ``other``: a replanned
        flight joined to the plan it replaces.

        ``other`` must start within this flight's times, at this flight's state there:
        its first sample's position within ``tol`` times the larger of 1 and the
        largest coordinate, and its speed within ``tol`` times the larger of 1 and the
        speed, else ``ValueError`` says what differs. The joined samples are this
        flight's before that instant, then every sample of ``other`` (its first one
        standing for the state at the joint).
        """
        if other.is_empty:
            raise ValueError("the flight to splice in has no samples")
        state = self.state_at(float(other.t[0]))
        scale = max(1.0, float(np.max(np.abs(self.points))), float(np.max(np.abs(other.points))))
        off = float(np.linalg.norm(other.points[0] - state.position))
        if off > tol * scale:
            raise ValueError(f"the second flight starts {off!r} away from the first one's"
                             f" position at t {state.t!r}")
        if abs(float(other.v[0]) - state.v) > tol * max(1.0, state.v):
            raise ValueError(f"the second flight starts at speed {float(other.v[0])!r}, the"
                             f" first one flies {state.v!r} at t {state.t!r}")
        head = self.until(state.t)
        return Trajectory(*(np.concatenate([getattr(head, k)[:-1], getattr(other, k)])
                            for k in ("t", "x", "y", "h", "v")))
