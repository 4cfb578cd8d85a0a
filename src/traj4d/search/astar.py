"""Weighted and dynamically weighted A* over the 4-D grid (paper section VI, eq. 54-59).

State identity (PAPER-NOTES 10): a search state is a grid point and a grid
time index, (i, j, k, l). The paper keys states this way although a state's
speed, heading and real time depend on the path that reached it; each state
keeps the single arrival with the lowest past cost (eq. 59), ties broken
toward the higher speed so that the kept arrival does not depend on the order
in which arrivals are generated, and a better arrival replaces an open one.

Departure from PAPER-NOTES 10: a better arrival also *reopens* a closed state.
The heuristic depends on the arrival speed, not only on the state key, so it
is not consistent over a state's arrivals; without reopening, A* at W = 1
could close a state with an arrival that an exhaustive uniform-cost search
would replace, and return a costlier path. On the paper's examples this never
happens, so their results are those of the notes. The price: two
arrivals at the same (i, j, k, l) with different speeds or headings are merged,
so an arrival with a higher past cost but a speed or heading that would have
made a cheaper continuation possible is lost. With W = 1 the search is
therefore optimal over this state graph (the one an exhaustive uniform-cost
search over the same keys explores), not over all continuous speed profiles.

Arrivals are immutable records (grid point, time index, speed, heading, real
time, past cost, parent record). A state points at its best record; a better
arrival adds a record and supersedes the old one, whose descendants keep
pointing at it. So a path read back through parent records is always exactly
the path whose cost and collisions were computed.

Dominance (static worlds only): an arrival is not expanded when an arrival at
the same grid point, with the same speed and arriving offset (so the same
heading), has already been expanded with an earlier or equal time index, an
earlier or equal real time and no higher past cost (found through a hash table
of these keys, since a search keeping every arrival expands tens of thousands
at one grid point). Every step open to the later arrival
is open to the earlier one: the successor rule depends on the grid point,
speed and heading, and the time only through the horizon, which binds the
earlier arrival no sooner; without moving obstacles the step is as free at any
time, and costs the same. So whatever the later arrival could reach, the
earlier one reaches at no higher cost. With moving obstacles the rule is off,
and it applies only to states pushed with weight <= 1, so weighted searches
expand what they did.

Heuristic: eq. 60-79 (``heuristic.py``, with the arrival cap under a speed
field). States pushed with weight <= 1 take the larger of it and the relaxed
graph's cost-to-go (``relaxed.py``), and are not pushed at all where that graph
cannot reach the goal; both bounds are admissible, so the search stays optimal
over its state graph and only expands fewer states. Weighted states keep eq.
60-79 alone: a different guide would change which path a weighted search finds,
and the paper's W = 100 results are read with its heuristic.

Determinism: the open list orders by (f, insertion order), like networkx's A*
with its ``itertools.count()`` tie breaker, so equal inputs give equal outputs.

This module is the search's set-up (:class:`Search`: the grid, the successor
generator, the heuristic and the bounds, built once and shared by every search
of a scenario) and its proofs of unreachability. The loop itself (pop, goal
test, dominance, successors, better arrival, push) is compiled (``core.py``),
and ``session.py`` drives it and keeps its state between calls.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable

import numpy as np

from ..options import StopCondition, Stopwatch
from ..problem import PlanningProblem
from ..scenario import Scenario
from ..state import State
from .chains import ChainBound, chain_bound
from .heuristic import Heuristic
from .relaxed import RelaxedJob
from .session import SearchOutcome, SearchSession, Weighting
from .space import SearchSpace
from .successors import SuccessorGenerator

__all__ = ["Search", "SearchOutcome", "SearchSession", "Weighting", "plan_search"]

#: the speed-chain bound (chains.py) at W <= 1 is built for grids of at least this
#: many points: on small grids building it costs more than it saves (a huge number:
#: never; docs/architecture.md, "Lower bounds at W <= 1")
CHAIN_MIN_POINTS = 100_000
#: the relaxed path lengths are computed for the chain bound when its rate from the
#: start's speed is this fraction of v_max or less
CHAIN_WORTH = 0.9


def plan_search(
    scenario: Scenario,
    weighting: Weighting | None = None,
    *,
    stop: StopCondition | Stopwatch | None = None,
    progress: Callable[[dict], None] | None = None,
) -> SearchOutcome:
    """Run the A* search of the paper on ``scenario`` (a one-off :class:`Search`)."""
    return Search(scenario).run(weighting, stop=stop, progress=progress)


class Search:
    """The search for one scenario: set up once, run as often as asked.

    The set-up (the grid, the successor generator with its cache of exact static
    segment tests, the heuristic, and at W <= 1 the relaxed bound) is built on
    the first search and kept, so later searches with other weights, and
    sessions continued with a longer budget, pay only for the search.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self._ready = False
        self._relaxed: np.ndarray | None = None
        self._chains: ChainBound | None = None
        self._chains_done = False
        self._path_length: np.ndarray | None = None
        self._relaxed_job: RelaxedJob | None = None

    def ready(self) -> None:
        """Build the set-up, once."""
        if not self._ready:
            self._setup()

    @property
    def has_relaxed_bound(self) -> bool:
        """Whether the relaxed bound is computed already."""
        return self._relaxed is not None

    @property
    def path_length(self) -> np.ndarray | None:
        """The relaxed graph's shortest path lengths, where the bound took them."""
        return self._path_length

    def _setup(self) -> None:
        scenario = self.scenario
        self.space = space = SearchSpace.from_scenario(scenario)
        self.gen = gen = SuccessorGenerator(scenario, space)
        veh = scenario.vehicle
        # PAPER-NOTES 12: the heuristic flies at the highest speed any state can hold.
        # Successor speeds are clipped to v_max read at grid points, so the maximum
        # over the grid bounds every speed the search can produce.
        v_const = veh.v_max.constant  # None for a speed field, read at every grid point
        v_bound = float(v_const) if v_const is not None else float(np.max(_field(gen)))
        self.heur = Heuristic(
            kd=scenario.cost.kd,
            kt=scenario.cost.kt,
            v_max=v_bound,
            a_max=veh.a_max,
            a_min=veh.a_min,
            goal=space.goal_point[0] if space.goal_point.ndim == 2 else space.goal_point,
            goal_speed=scenario.goal.v,
            arrival_cap=_arrival_cap(veh, gen),
        )
        self.start_cell = int(space.cell_id(*space.start_index))
        self._ready = True

    def relaxed_bound(self, deadline: float) -> np.ndarray | None:
        """relaxed.py's cost-to-go, computed once (None: the deadline passed first; a
        later call goes on with the work where this one stopped).

        Where the speed chains are well below v_max from the start (chains.py), the
        relaxed graph's shortest path lengths L are computed instead, for the chain
        bound to pair with its least time, and the cost-to-go taken from them is
        ``kd L + kt L / v_top``: one Dijkstra, not two, and the chains' time is
        the stronger there."""
        if self._relaxed is None:
            scenario, chains = self.scenario, self.chain_bound()
            by_length = chains is not None and chains.slower_than(scenario.start.v,
                                                                  CHAIN_WORTH)
            if self._relaxed_job is None:
                self._relaxed_job = RelaxedJob(scenario, self.space, self.gen,
                                               lengths=by_length)
            found = self._relaxed_job.advance(deadline)
            if found is None:
                return None
            self._relaxed_job = None
            if by_length:
                assert chains is not None
                v_top = max(chains.v_max, scenario.start.v)
                cost = scenario.cost
                self._path_length = found
                self._relaxed = (cost.kd + cost.kt / v_top) * found
            else:
                self._relaxed = found
        return self._relaxed

    def chain_bound(self) -> ChainBound | None:
        """chains.py's bound, computed once (None where it does not apply)."""
        if not self._chains_done:
            big = self.space.n_cells >= CHAIN_MIN_POINTS
            self._chains = chain_bound(self.gen) if big else None
            self._chains_done = True
        return self._chains

    @classmethod
    def for_problem(cls, problem: PlanningProblem) -> Search:
        """The set-up of ``problem``'s scenario, shared by every problem derived from it."""
        if problem.shared.search is None:
            problem.shared.search = cls(problem.scenario)
        return problem.shared.search

    def session(self, weighting: Weighting | None = None, *,
                problem: PlanningProblem | None = None,
                progress: Callable[[dict], None] | None = None) -> SearchSession:
        """A new, resumable search with ``weighting`` (the scenario's W by default) on
        this set-up, for ``problem`` (the scenario's own by default: one derived from
        this set-up's scenario)."""
        if problem is not None and problem.scenario is not self.scenario:
            raise ValueError("the problem must be derived from this set-up's scenario")
        return SearchSession(self, weighting or Weighting(self.scenario.search.weight),
                             problem=problem, progress=progress)

    def run(self, weighting: Weighting | None = None, *,
            stop: StopCondition | Stopwatch | None = None,
            problem: PlanningProblem | None = None,
            progress: Callable[[dict], None] | None = None) -> SearchOutcome:
        """One search with ``weighting``, run until found, proven or ``stop``."""
        return self.session(weighting, problem=problem, progress=progress).solve(stop)


def _arrival_cap(vehicle, gen: SuccessorGenerator) -> float | None:
    """v_max at the goal grid point, where arrivals are clipped (None when constant)."""
    if vehicle.v_max.is_constant:
        return None
    return float(_field(gen)[gen.goal_cell])


def _field(gen: SuccessorGenerator) -> np.ndarray:
    """v_max read at every grid point (a speed field's scenario only)."""
    if gen.vmax_at is None:
        raise ValueError("a constant v_max is not read at the grid points")
    return gen.vmax_at


def meets_goal_speed(scenario: Scenario, v: float | None = None) -> bool:
    """Whether speed ``v`` (the scenario's start speed by default) is an arrival speed
    the goal accepts (any, or goal.v)."""
    vg = scenario.goal.v
    v = scenario.start.v if v is None else v
    return vg is None or math.isclose(v, vg, rel_tol=1e-9, abs_tol=1e-12)


def unreachable(setup: Search, start: State, point: np.ndarray) -> str:
    """A reason the goal cannot be reached from ``start`` (at ``point``), proven at once
    and cheaply, or ''."""
    space, gen, heur = setup.space, setup.gen, setup.heur
    goal_cell = gen.goal_cell
    if not gen.points_free(np.array([goal_cell]))[0]:
        return "the goal grid point lies inside a static obstacle"
    d0 = float(heur.distance_to_goal(point))
    t_min = float(heur.time_to_go(np.array([d0]), np.array([start.v]))[0])
    left = space.horizon - start.t
    if t_min > left * (1 + 1e-9):
        at = f" from t = {start.t:g} s" if start.t else ""
        return (
            f"the goal is {d0:.1f} away: even the fastest speed profile needs {t_min:.1f} s,"
            f" more than the {left:g} s left{at} to the horizon of {space.horizon:g} s"
        )
    return ""


def disconnected(setup: Search, sources: list[int], deadline: float) -> str:
    """A proof that no path exists in a superset of the search graph, or ''.

    Run once a search has gone long (``PROOF_AFTER_SECONDS``): first over
    free grid points alone, then over obstacle-free segments. Each proof gives
    up (no claim, the search goes on) when the ``perf_counter`` deadline passes.
    """
    space, gen = setup.space, setup.gen
    goal_cell = gen.goal_cell
    if _connected(space, gen.point_free, space.shape, sources, goal_cell, gen,
                  deadline) is False:
        return "the goal is not connected to the start through the free grid points"
    if _moves_connected(gen, sources, goal_cell, deadline) is False:
        return "the goal is not connected to the start by obstacle-free grid segments"
    return ""


def _connected(space, free_flat, shape, sources: list[int], goal_cell, gen,
               deadline: float = math.inf) -> bool | None:
    """Whether the goal is reachable in a superset of the search graph (None: out of time).

    Grid points are joined when both are free of static obstacles and within
    depth N_s on every axis (segments and dynamics ignored), so a False here
    proves that no path exists. Grown by separable max-filters (a cube dilation).
    """
    free = free_flat.reshape(shape)
    n = gen.di.max() if gen.di.size else 0
    reach = np.zeros(shape, dtype=bool)
    reach[np.unravel_index(np.asarray(sources, np.int64), shape)] = True
    goal = np.unravel_index(goal_cell, shape)
    while True:
        if time.perf_counter() > deadline:
            return None
        grown = reach
        for axis in range(3):
            grown = _dilate(grown, axis, int(n))
        grown &= free
        grown |= reach
        if grown[goal]:
            return True
        if np.array_equal(grown, reach):
            return False
        reach = grown


def _moves_connected(gen: SuccessorGenerator, sources: list[int], goal_cell: int,
                     deadline: float = math.inf) -> bool | None:
    """Whether the goal is reachable through obstacle-free static segments (None: out of time).

    A superset of the search graph (speed, turn, climb and time ignored, moving
    obstacles too), so False proves there is no path, including through walls
    thinner than a grid cell that the point test of :func:`_connected` cannot
    see. Costs one cached static-move computation per reachable grid point,
    which the search reuses, so it runs only once a search has gone long.
    """
    # greedy best-first toward the goal: quick to find a connection when there is
    # one, exhaustive over the start's component when there is none
    seen = np.zeros(gen.space.n_cells, dtype=bool)
    seen[sources] = True
    heap = [(0.0, int(c)) for c in sources]
    heapq.heapify(heap)
    popped = 0
    while heap:
        _, cell = heapq.heappop(heap)
        if cell == goal_cell:
            return True
        popped += 1
        if popped % 64 == 0 and time.perf_counter() > deadline:
            return None
        moves = gen.moves_from(cell)
        fresh = ~seen[moves.target]
        if fresh.any():
            targets = moves.target[fresh]
            seen[targets] = True
            for d, c in zip(moves.goal_distance[fresh].tolist(), targets.tolist(), strict=True):
                heapq.heappush(heap, (d, c))
    return False


def _dilate(a: np.ndarray, axis: int, n: int) -> np.ndarray:
    out = a.copy()
    size = a.shape[axis]
    for s in range(1, n + 1):
        if s >= size:
            break
        src = [slice(None)] * 3
        dst = [slice(None)] * 3
        src[axis], dst[axis] = slice(0, size - s), slice(s, size)
        out[tuple(dst)] |= a[tuple(src)]
        out[tuple(src)] |= a[tuple(dst)]
    return out
