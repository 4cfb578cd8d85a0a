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

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

FREE, EXACT, AT_MOST = 0, 1, 2  # how the profile arrives: any speed, exactly vg, at most vg


@njit(cache=True, error_model="numpy")
def time_to_go_one(d: float, vc: float, v_max: float, a_max: float, a_min: float,
                   vg: float, mode: int) -> float:
    """Shortest time over distance ``d`` from speed ``vc`` (eq. 61-79), one state.

    ``mode``: FREE (eq. 61-63, any arrival speed), EXACT (eq. 64-79, arrive at
    ``vg``) or AT_MOST (eq. 64-79 with ``vg`` an upper bound of the arrival
    speed). Compiled, because the search calls it for every successor it pushes.
    """
    if vc > v_max:
        vc = v_max
    if mode == FREE:
        d_cr0 = (v_max * v_max - vc * vc) / (2 * a_max)  # eq. 61
        if d < d_cr0:
            return (math.sqrt(max(vc * vc + 2 * a_max * d, 0.0)) - vc) / a_max  # eq. 62
        return (v_max - vc) / a_max + (d - d_cr0) / v_max  # eq. 63
    # eq. 64: distance needed to change speed from vc to vg
    faster = vg > vc
    if vg == vc:
        d_cr1 = 0.0
    elif faster:
        d_cr1 = (vg * vg - vc * vc) / (2 * a_max)
    else:
        d_cr1 = (vg * vg - vc * vc) / (2 * a_min)
    if d < d_cr1:
        # eq. 66: one phase; below an upper-bound goal speed, accelerating all the
        # way over d (eq. 62) is as fast as it gets
        if not faster:
            return (vg - vc) / a_min
        if mode == AT_MOST:
            return (math.sqrt(max(vc * vc + 2 * a_max * d, 0.0)) - vc) / a_max
        return (vg - vc) / a_max
    # eq. 65: accelerate to v_max, then decelerate to vg
    d_cr2 = (v_max * v_max - vc * vc) / (2 * a_max) + (vg * vg - v_max * v_max) / (2 * a_min)
    if d < d_cr2:
        # eq. 67-72: accelerate to vm, decelerate to vg
        vm_sq = (2 * d * a_max * a_min + vc * vc * a_min - vg * vg * a_max) / (a_min - a_max)
        vm = math.sqrt(max(vm_sq, 0.0))
        vm = min(max(vm, max(vc, vg)), v_max)
        return (vm - vc) / a_max + (vg - vm) / a_min
    # eq. 73-79: accelerate, cruise at v_max, decelerate
    t1 = (v_max - vc) / a_max
    d1 = vc * t1 + 0.5 * a_max * (t1 * t1)
    t3 = (vg - v_max) / a_min
    d3 = v_max * t3 + 0.5 * a_min * (t3 * t3)
    return t1 + (d - d1 - d3) / v_max + t3


@njit(cache=True)
def time_to_go_many(d, vc, v_max, a_max, a_min, vg, mode):
    out = np.empty(d.size)
    for i in range(d.size):
        out[i] = time_to_go_one(d[i], vc[i], v_max, a_max, a_min, vg, mode)
    return out


# arguments of the types Heuristic.time_to_go passes to time_to_go_many (core.prepare)
TIME_TO_GO_TYPES = (np.zeros(1), np.zeros(1), 1.0, 1.0, -1.0, 0.0, FREE)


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

    @property
    def profile(self) -> tuple[float, float, float, float, int]:
        """(v_max, a_max, a_min, vg, mode): the arguments of :func:`time_to_go_one`."""
        # floats always, so that the compiled code is compiled for one set of types
        limits = (float(self.v_max), float(self.a_max), float(self.a_min))
        if self.goal_speed is not None:
            return (*limits, float(min(self.goal_speed, self.v_max)), EXACT)
        cap = self.arrival_cap
        if cap is None or cap >= self.v_max:
            return (*limits, 0.0, FREE)
        # the cap read as an upper bound of the goal speed: a vehicle below it that
        # cannot reach it within d accelerates all the way (eq. 62)
        return (*limits, float(max(cap, 0.0)), AT_MOST)

    def time_to_go(self, d: np.ndarray, vc: np.ndarray) -> np.ndarray:
        """Shortest time over distance ``d`` from speed ``vc`` (eq. 61-79)."""
        d, vc = np.broadcast_arrays(np.asarray(d, float), np.asarray(vc, float))
        flat = time_to_go_many(np.ascontiguousarray(d).ravel(),
                                np.ascontiguousarray(vc).ravel(), *self.profile)
        return flat.reshape(d.shape)

    def distance_to_goal(self, points: np.ndarray) -> np.ndarray:
        """Eq. 60 for (n, 3) points."""
        return np.linalg.norm(np.asarray(points, float) - self.goal, axis=-1)

    def cost(self, points: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        """``kd * d + kt * t_f`` at (n, 3) points with speeds (n,)."""
        d = self.distance_to_goal(points)
        return self.cost_from_distance(d, speeds)

    def cost_from_distance(self, d: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        t = self.time_to_go(d, speeds)
        return self.kd * np.asarray(d, float) + self.kt * np.maximum(t, 0.0)
