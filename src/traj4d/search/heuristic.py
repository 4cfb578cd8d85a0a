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

The formulas are compiled (``core.time_to_go_one``, with all of the search's
compiled code), because the search loop calls them for every successor it pushes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import Arrival, Profile, time_to_go_many

# arguments of the types Heuristic.time_to_go passes to time_to_go_many (core.prepare)
TIME_TO_GO_TYPES = (np.zeros(1), np.zeros(1), 1.0, 1.0, -1.0, 0.0, int(Arrival.FREE))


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
    def profile(self) -> Profile:
        """The arguments of ``core.time_to_go_one`` after ``d`` and ``vc``."""
        # floats always, and the mode a plain int, so that the compiled code is
        # compiled for one set of types
        limits = (float(self.v_max), float(self.a_max), float(self.a_min))
        if self.goal_speed is not None:
            return Profile(*limits, float(min(self.goal_speed, self.v_max)), int(Arrival.EXACT))
        cap = self.arrival_cap
        if cap is None or cap >= self.v_max:
            return Profile(*limits, 0.0, int(Arrival.FREE))
        # the cap read as an upper bound of the goal speed: a vehicle below it that
        # cannot reach it within d accelerates all the way (eq. 62)
        return Profile(*limits, float(max(cap, 0.0)), int(Arrival.AT_MOST))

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
