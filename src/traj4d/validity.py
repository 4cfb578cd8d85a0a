"""The validity interface: what the search, the verifier and the clearance ask of a world.

:class:`MotionValidator` states it; the scenario's :class:`~traj4d.geometry.world.World`
(obstacles) and :class:`~traj4d.geometry.traffic.Traffic` (other vehicles) both
satisfy it structurally, and :class:`Combined` joins several into one (free where
each part is free), so a scenario's obstacles and its traffic go to the verifier as
one world.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .geometry.clearance import Approach, Clearance


@runtime_checkable
class MotionValidator(Protocol):
    """Where the vehicle may be, and fly, at which times; ``True`` = free.

    **The time law.** A segment ``p0 -> p1`` is flown from ``t0`` to ``t1`` straight,
    with its speed changing linearly in time from ``v0 >= 0`` to ``v1 >= 0``
    (docs/result-format.md, eq. 56-57; :mod:`traj4d.kinematics` owns it); the
    position is normalized by the distance that speed profile covers, so that the
    vehicle reaches ``p1`` at ``t1`` exactly (:class:`traj4d.geometry.flight.Flight`),
    and where both speeds are 0 it moves linearly in time (on a segment of no length:
    it holds its position). Times and speeds are scalars or ``(n,)`` arrays.

    ``names[i]`` names thing ``i`` (an obstacle, another vehicle):
    ``segment_collisions`` reports names, ``clearance`` indices into ``names``.
    """

    @property
    def names(self) -> Sequence[str]: ...

    def points_free(self, points: np.ndarray, t: float | np.ndarray = 0.0) -> np.ndarray:
        """``(n, 3)`` points at times ``t`` (scalar or ``(n,)``) -> ``(n,) bool``."""
        ...

    def segments_free(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1) -> np.ndarray:
        """``(n, 3), (n, 3)`` segments flown by the time law -> ``(n,) bool``: free at
        every instant of ``[t0, t1]``."""
        ...

    def segment_collisions(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1
                           ) -> list[tuple[int, str]]:
        """``(segment index, name)`` for every segment and thing it breaches, sorted."""
        ...

    def clearance(self, t: np.ndarray, p: np.ndarray, v: np.ndarray) -> Clearance:
        """The closest approach of the trajectory ``t (n,)``, ``p (n, 3)``, ``v (n,)``
        (its samples flown by the time law) and every breach."""
        ...


def _rows(value, n: int, idx: np.ndarray) -> np.ndarray:
    """The entries ``idx`` of a time or speed given as a scalar or ``(n,)``."""
    return np.broadcast_to(np.asarray(value, float), (n,))[idx]


class Combined:
    """Several validators as one: free where every part is free; collisions are the
    union, the clearance the smallest of the parts'. ``names`` is the parts' names in
    order, so part ``j``'s thing ``i`` is ``names[offset_j + i]``."""

    def __init__(self, *parts: MotionValidator) -> None:
        for j, part in enumerate(parts):
            if not isinstance(part, MotionValidator):
                raise TypeError(f"parts[{j}]: must be a MotionValidator (points_free, "
                                f"segments_free, segment_collisions, clearance, names); "
                                f"got {type(part).__name__}")
        self.parts: tuple[MotionValidator, ...] = parts
        self._offsets = np.cumsum([0, *(len(p.names) for p in parts)])[:-1].tolist()
        self.names: tuple[str, ...] = tuple(n for p in parts for n in p.names)

    def points_free(self, points: np.ndarray, t: float | np.ndarray = 0.0) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, float))
        free = np.ones(pts.shape[0], bool)
        for part in self.parts:
            free &= np.asarray(part.points_free(pts, t), bool)
        return free

    def segments_free(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1) -> np.ndarray:
        """Each part asked only about the segments still free after the ones before it."""
        p0 = np.atleast_2d(np.asarray(p0, float))
        p1 = np.atleast_2d(np.asarray(p1, float))
        n = p0.shape[0]
        free = np.ones(n, bool)
        for part in self.parts:
            idx = np.flatnonzero(free)
            if idx.size == 0:
                break
            ok = np.asarray(part.segments_free(p0[idx], p1[idx], *(_rows(a, n, idx) for a in
                                                                    (t0, t1, v0, v1))), bool)
            free[idx[~ok]] = False
        return free

    def segment_collisions(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1
                           ) -> list[tuple[int, str]]:
        return sorted(hit for part in self.parts
                      for hit in part.segment_collisions(p0, p1, t0, t1, v0, v1))

    def clearance(self, t: np.ndarray, p: np.ndarray, v: np.ndarray) -> Clearance:
        """The closest of the parts' closest approaches and all their breaches, closest
        first (ties by index in :attr:`names`)."""
        closest: list[Approach] = []
        breaches: list[Approach] = []
        for part, offset in zip(self.parts, self._offsets, strict=True):
            c = part.clearance(t, p, v)
            shift = lambda a, o=offset: Approach(a.distance, a.obstacle + o, a.time)  # noqa: E731
            if c.closest is not None:
                closest.append(shift(c.closest))
            breaches += [shift(a) for a in c.breaches]
        key = lambda a: (a.distance, a.obstacle)  # noqa: E731
        return Clearance(min(closest, key=key) if closest else None,
                         tuple(sorted(breaches, key=key)))


def all_of(*parts: MotionValidator) -> Combined:
    """The validator that is free where each of ``parts`` is free."""
    return Combined(*parts)
