"""Admissible cost-to-go of eq. 60-79, vectorized over many states.

The heuristic is ``kd * d + kt * t_f`` with ``d`` the straight-line distance to
the goal grid point (eq. 60) and ``t_f`` the shortest time-to-go of a vehicle
that flies the maximum-speed profile along that line: eq. 61-63 without a goal
speed, eq. 64-79 with one. Both underestimate the true cost, because no
trajectory is shorter than the line and none is faster than the bang-bang speed
profile.

Speed fields (PAPER-NOTES 12): ``v_max`` is the highest speed any search state
can hold (the maximum of the field over the grid points, where successor speeds
are clipped), so the profile is never slower than the vehicle can be and the
heuristic stays admissible.

Arrival cap: without a goal speed, the vehicle still cannot arrive faster than
``v_max`` read at the goal grid point (successor speeds are clipped there).
When that is below the field's maximum, the profile of eq. 64-79 is flown with
the cap as the goal speed, read as an upper bound: a vehicle slower than the
cap that cannot reach it within ``d`` simply accelerates all the way (eq. 62),
and one faster than the cap must at least decelerate to it. Fig. 13's field is
100 ft/s at the goal and 300 ft/s at the sides: the bound from the start rises
from 62 s to 73 s of the 84 s flown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Heuristic:
    kd: float
    kt: float
    v_max: float  # an upper bound of v_max over the search space
    a_max: float
    a_min: float  # < 0
    goal: np.ndarray  # (3,) goal grid point
    goal_speed: float | None = None
    arrival_cap: float | None = None  # an upper bound of any arrival speed at the goal

    def time_to_go(self, d: np.ndarray, vc: np.ndarray) -> np.ndarray:
        """Shortest time over distance ``d`` from speed ``vc`` (eq. 61-79)."""
        d = np.asarray(d, float)
        vc = np.minimum(np.asarray(vc, float), self.v_max)
        if self.goal_speed is not None:
            return self._to_goal_speed(d, vc, min(self.goal_speed, self.v_max))
        cap = self.arrival_cap
        if cap is None or cap >= self.v_max:
            return self._free_arrival(d, vc)
        # the cap read as an upper bound of the goal speed: a vehicle below it that
        # cannot reach it within d accelerates all the way (eq. 62)
        return self._to_goal_speed(d, vc, max(cap, 0.0), at_most=True)

    def _free_arrival(self, d: np.ndarray, vc: np.ndarray) -> np.ndarray:
        """Eq. 61-63: accelerate to v_max and hold it, any arrival speed."""
        vmax, amax = self.v_max, self.a_max
        d_cr0 = (vmax**2 - vc**2) / (2 * amax)  # eq. 61
        v_g = np.sqrt(np.maximum(vc**2 + 2 * amax * d, 0.0))  # eq. 62
        short = (v_g - vc) / amax
        long = (vmax - vc) / amax + (d - d_cr0) / vmax  # eq. 63
        return np.where(d < d_cr0, short, long)

    def _to_goal_speed(self, d: np.ndarray, vc: np.ndarray, vg: float,
                       at_most: bool = False) -> np.ndarray:
        """Eq. 64-79: arrive at exactly ``vg`` (``at_most``: at no more than ``vg``)."""
        vmax, amax, amin = self.v_max, self.a_max, self.a_min
        faster = vg > vc
        # eq. 64: distance needed to change speed from vc to vg
        d_cr1 = np.where(faster, (vg**2 - vc**2) / (2 * amax), (vg**2 - vc**2) / (2 * amin))
        d_cr1 = np.where(vg == vc, 0.0, d_cr1)
        # eq. 65: accelerate to vmax, then decelerate to vg
        d_cr2 = (vmax**2 - vc**2) / (2 * amax) + (vg**2 - vmax**2) / (2 * amin)
        # eq. 66: one phase; below an upper-bound goal speed, accelerating all the way
        # over d (eq. 62) is as fast as it gets
        if at_most:
            up = (np.sqrt(np.maximum(vc**2 + 2 * amax * d, 0.0)) - vc) / amax
        else:
            up = (vg - vc) / amax
        t_one = np.where(faster, up, (vg - vc) / amin)
        # eq. 67-72: accelerate to vm, decelerate to vg
        vm_sq = (2 * d * amax * amin + vc**2 * amin - vg**2 * amax) / (amin - amax)
        vm = np.sqrt(np.maximum(vm_sq, 0.0))
        vm = np.clip(vm, np.maximum(vc, vg), vmax)
        t_two = (vm - vc) / amax + (vg - vm) / amin
        # eq. 73-79: accelerate, cruise at vmax, decelerate
        t1 = (vmax - vc) / amax
        d1 = vc * t1 + 0.5 * amax * t1**2
        t3 = (vg - vmax) / amin
        d3 = vmax * t3 + 0.5 * amin * t3**2
        t_three = t1 + (d - d1 - d3) / vmax + t3
        return np.where(d < d_cr1, t_one, np.where(d < d_cr2, t_two, t_three))

    def distance_to_goal(self, points: np.ndarray) -> np.ndarray:
        """Eq. 60 for (n, 3) points."""
        return np.linalg.norm(np.asarray(points, float) - self.goal, axis=-1)

    def cost(self, points: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        """``kd * d + kt * t_f`` at (n, 3) points with speeds (n,)."""
        d = self.distance_to_goal(points)
        return self.cost_from_distance(d, speeds)

    def cost_from_distance(self, d: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        t = self.time_to_go(d, speeds)
        return self.kd * d + self.kt * np.maximum(t, 0.0)
