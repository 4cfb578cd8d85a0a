"""An exhaustive uniform-cost search over the same state graph, written plainly.

It shares the successor generator (the one motion rule) with the A* search but
none of its open-list, store or heuristic machinery: a dict of states and a
heapq of (g, counter, key). Tests compare its optimum with A* at W = 1.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np

from traj4d.search.astar import meets_goal_speed
from traj4d.search.space import SearchSpace
from traj4d.search.successors import SuccessorGenerator


def uniform_cost(scenario, max_states: int = 2_000_000, *, complete: bool = False):
    """Lowest past cost to the goal grid point (inf when unreachable), and states closed.

    Same state identity as the A* search: one arrival per (grid point, time
    index), the lowest past cost, ties toward the higher speed. ``complete``: every
    arrival is a state of its own (grid point, time index, speed, arriving offset,
    time), so that "unreachable" is a proof, as the search's own second pass does
    when the first dropped arrivals (docs/paper-notes.md, note 10).
    """
    space = SearchSpace.from_scenario(scenario)
    gen = SuccessorGenerator(scenario, space)
    kd, kt = scenario.cost.kd, scenario.cost.kt
    start = (int(space.cell_id(*space.start_index)), 0)
    if complete:
        start = (*start, float(scenario.start.v), -1, 0.0)
    best = {start: (0.0, scenario.start.v, -1, 0.0)}  # g, v, arriving offset, t
    closed = set()
    tie = itertools.count()
    heap = [(0.0, next(tie), start)]
    moving = gen.moving_world
    while heap:
        g, _, key = heapq.heappop(heap)
        if key in closed or g != best[key][0]:
            continue
        closed.add(key)
        if len(closed) > max_states:
            raise RuntimeError("reference search too large")
        cell, l = key[:2]
        # the start is the goal only when it meets the goal speed (as in the search)
        if cell == gen.goal_cell and (key != start or meets_goal_speed(scenario)):
            return g, len(closed)
        _, v, psi, t = best[key]
        succ = gen.expand(cell, l, v, psi, t)
        if len(succ) == 0:
            continue
        target = succ.target
        free = np.ones(len(succ), dtype=bool)
        if moving is not None:
            p0 = space.to_world(*space.unravel(cell))
            p1 = p0 + gen.disp[succ.offset]
            n = len(succ)
            free = moving.segments_free(
                np.broadcast_to(p0, p1.shape), p1, np.full(n, t), t + succ.step_time,
                np.full(n, v), succ.v,
            )
        for q in range(len(succ)):
            if not free[q]:
                continue
            nk = (int(target[q]), int(succ.l[q]))
            if complete:
                nk = (*nk, float(succ.v[q]), int(succ.offset[q]), t + float(succ.step_time[q]))
            if nk in closed:
                continue
            ng = g + kd * succ.step_length[q] + kt * succ.step_time[q]
            old = best.get(nk)
            if (
                old is None
                or ng < old[0] - 1e-9 * abs(ng)
                or (abs(ng - old[0]) <= 1e-9 * abs(ng) and succ.v[q] > old[1] + 1e-12)
            ):
                best[nk] = (ng, float(succ.v[q]), int(succ.offset[q]), t + succ.step_time[q])
                heapq.heappush(heap, (ng, next(tie), nk))
    return math.inf, len(closed)
