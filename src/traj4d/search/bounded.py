"""Settling a search that ran out of states after eq. 59 dropped arrivals.

Keeping one arrival per (grid point, time index) (eq. 59, PAPER-NOTES 10) loses
the arrivals whose speed or heading a path needed; running out of states then
proves nothing. Keeping every arrival instead is a proof, but its state space
(every speed and real time a sequence of steps can produce) is unbounded in
practice: a goal in the start's grid point, to be reached at another speed, has
to be flown to by a loop out and back, and a search guided by the distance to
the goal floods every arrival near the start until the memory is gone.

This module bounds that complete search first (PAPER-NOTES 14), by two tables
over (grid point, arriving offset), each the least sum over the steps of a path
to the goal grid point in a graph that holds every path of the search:

* the grid's static moves (every obstacle-free segment, ``SuccessorGenerator.static_ok``),
* each step within ``max_heading_change`` of the one before (the yaw-rate term of
  eq. 43 only narrows the turn, so it is dropped), the first step free,
* a step of length L and climb |dh| lasting at least max(L / v_top, |dh| / climb_rate)
  (eq. 57 with both speeds at most v_top, the largest v_max of the grid points, the
  start speed and the goal speed; PAPER-NOTES 8), and costing at least
  kd L + kt times that.

Speeds, the climb-rate estimate of eq. 39, moving obstacles and time windows are
ignored there, so the tables are lower bounds of the time and of the cost to go
of every arrival. An arrival whose real time plus its least time to go passes
the horizon can reach the goal on no path, and is dropped. What is left is
searched with every arrival kept (no state merges two arrivals), by the one
successor rule (``core.state_successors``), ordered by f = g + W x the least
cost to go (admissible, so at W = 1 the path found is optimal over every arrival
and above W times the optimum never), and pruned only by exact dominance: an
expanded arrival at the same grid point with the same speed and arriving offset,
an earlier or equal time index, real time and past cost flies all that a later
one can (``astar.py``). Its exhaustion proves that no trajectory of the grid
reaches the goal within the horizon. With moving obstacles the search is run on
the static world (a superset of the search graph): its exhaustion is still a
proof, a path it finds proves nothing and is not returned.

The tables take (grid points) x (offsets) entries each, so this runs only on
grids where they fit :data:`MAX_TABLE` entries (a few hundred MB); the search
returns to Python every ``BUDGET`` expansions for the clock and the memory
budget: either ending it is a ``timeout`` (no claim).

The compiled kernels (``bounded_to_goal``, ``bounded_run``) live in ``core.py`` with
the rest of the search's compiled code; this module builds their tables and reads
their results.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np
from numba import typed, types

from ..options import Stopwatch
from ..result import Status
from . import core
from .core import BoundedCode, BoundedReg

if TYPE_CHECKING:
    from .astar import Search
    from .session import SearchOutcome, Weighting

#: the most (grid point x offset) entries of a bound table (float64 each)
MAX_TABLE = 20_000_000
BUDGET = 20_000  # expansions between two looks at the clock
INITIAL_RECORDS = 1 << 16
#: relative shading of the step bounds against rounding, and the slack on the
#: horizon beyond the rule's own tolerances (core.TOL): pruning less is sound
SHADE, HORIZON_SLACK = 1e-6, 1e-4


class _End(Enum):
    """How :func:`_search` ended."""

    GOAL = "goal"
    EXHAUSTED = "exhausted"
    LIMIT = "limit"  # the expansion budget
    STOPPED = "stopped"  # the stop condition (time, cancel, memory)


def settle(setup: Search, weighting: Weighting, watch: Stopwatch, *,
           most: int | None = None, moving: bool | None = None, stats: dict | None = None,
           loaded: Callable[[float], None] | None = None) -> SearchOutcome | None:
    """The complete, bounded search of ``setup`` (an ``astar.Search``, ready) from the
    scenario's own start with ``weighting``: a ``SearchOutcome`` ``ok`` with its path,
    ``no_path`` with its proof, or ``timeout`` when ``watch`` says stop or ``most``
    expansions are done first; None when it cannot settle the question (the grid too
    large for the tables, or a path found through the static world while something
    moves: ``moving``, by default whether the scenario has moving obstacles).

    ``stats`` (the earlier search's) is added to and is the outcome's; ``loaded``
    is told the seconds spent loading the kernels (by default the watch is paused
    for them), which are not search time."""
    from .session import NO_PROOF, SearchOutcome

    stats = {} if stats is None else stats
    if loaded is None:
        loaded = watch.pause
    space, gen, scenario = setup.space, setup.gen, setup.scenario
    if moving is None:
        moving = gen.moving_world is not None
    n_off = gen.heading.size
    n_states = space.n_cells * (n_off + 1)
    # two tables of float64, and the Dijkstra's heap and positions (int64) beside one
    if n_states > MAX_TABLE or watch.memory_reason(32 * n_states):
        return None
    if not _all_static(gen, watch.deadline):
        why = watch.reason() or "stopped by the time limit"
        return SearchOutcome(Status.TIMEOUT, f"{NO_PROOF} the search keeping every arrival"
                             f" then {why}", stats=stats)
    veh, cost = scenario.vehicle, scenario.cost
    v_field = gen.vmax_at if gen.vmax_at is not None else np.array([gen.vmax_const], float)
    v_top = max(float(np.max(v_field)), float(scenario.start.v), float(scenario.goal.v or 0.0))
    climb_time = np.maximum(gen.dh_abs - SHADE * (1 + gen.dh_abs), 0.0) / veh.climb_rate_max
    step_time = np.maximum(gen.length / v_top, climb_time) * (1 - SHADE)
    step_cost = (cost.kd * gen.length + cost.kt * step_time) * (1 - SHADE)
    static = core.Static(gen.static_table.row_of_cell, gen.static_table.data)
    steps = core.BoundedSteps(static, gen.cell_step, *_reverse_windows(gen))
    tables = []
    for weight in (step_time, step_cost):
        args = (weight, steps, int(gen.goal_cell))
        loaded(core.prepare(core.bounded_to_goal, args))
        tables.append(core.bounded_to_goal(*args))
    time_to_go, cost_to_go = tables
    weight_at = np.broadcast_to(np.asarray(weighting.at(gen.goal_distance_at), float),
                                (space.n_cells,)).copy()
    horizon = float(space.horizon)
    cut = horizon * (1 + HORIZON_SLACK) + HORIZON_SLACK
    guide = core.BoundedGuide(time_to_go, cost_to_go, weight_at, float(cost.kd),
                              float(cost.kt), float(cut))
    start = int(space.cell_id(*space.start_index))
    end, state, why = _search(setup, start, float(scenario.start.v), guide, watch, loaded,
                              math.inf if most is None else most)
    reg = state.reg
    merged = int(stats.get("expansions", 0))
    stats["merged_pass_expansions"] = merged
    stats["bounded_expansions"] = int(reg[BoundedReg.EXPANSIONS])
    stats["expansions"] = merged + int(reg[BoundedReg.EXPANSIONS])
    stats["pruned_by_horizon"] = int(reg[BoundedReg.PRUNED])
    if end is _End.LIMIT:
        return SearchOutcome(Status.TIMEOUT, f"{NO_PROOF} the search keeping every arrival"
                             f" then stopped by the expansion limit"
                             f" ({watch.condition.max_expansions or most})", stats=stats)
    if end is _End.STOPPED:
        return SearchOutcome(Status.TIMEOUT, f"{NO_PROOF} the search keeping every arrival"
                             f" then {why}", stats=stats)
    if end is _End.GOAL:
        if moving:
            return None  # a path through the static world: the moving obstacles may bar it
        return SearchOutcome(Status.OK, "", stats=stats,
                             **_path(state.recs, int(reg[BoundedReg.RESULT]), space))
    return SearchOutcome(Status.NO_PATH, (
        "the search space holds no feasible trajectory (search exhausted, every arrival"
        " kept but those that could not reach the goal grid point within the horizon of"
        f" {horizon:g} s even at speed {v_top:g} with turns of at most"
        f" {math.degrees(veh.max_heading_change):g} deg)"), stats=stats, exhausted=True)


def _all_static(gen, deadline: float) -> bool:
    """Every (grid point, offset) static move computed (False: the deadline came first)."""
    n_off = gen.heading.size
    off = np.arange(n_off, dtype=np.int64)
    chunk = max(1, 200_000 // n_off)
    cells = np.arange(gen.space.n_cells, dtype=np.int64)
    for a in range(0, cells.size, chunk):
        part = cells[a:a + chunk]
        gen.static_ok(np.repeat(part, n_off), np.tile(off, part.size))
        if time.perf_counter() > deadline:
            return False
    return True


def _reverse_windows(gen) -> tuple[np.ndarray, np.ndarray]:
    """For each offset o, the offsets o' whose turn window holds o (the steps o may
    follow), as ``before_idx[before_ptr[o]:before_ptr[o + 1]]``."""
    n_off = gen.heading.size
    before, after = [], []
    for o in range(n_off):
        w = gen.window(o)
        before.append(np.full(w.size, o, np.int64))
        after.append(w)
    b, a = np.concatenate(before), np.concatenate(after)
    order = np.argsort(a, kind="stable")
    counts = np.bincount(a, minlength=n_off)
    return np.r_[0, np.cumsum(counts)].astype(np.int64), b[order].astype(np.int64)


def _search(setup: Search, start: int, v0: float, guide: core.BoundedGuide, watch: Stopwatch,
            loaded: Callable[[float], None], most: float
            ) -> tuple[_End, core.BoundedState, str]:
    """Run ``core.bounded_run`` from grid point ``start`` at speed ``v0`` to its end, or
    until ``most`` expansions (LIMIT) or the stop condition (STOPPED, and why)."""
    gen = setup.gen
    cap = INITIAL_RECORDS
    recs = core.allocate(core.BoundedRecords, cap)
    recs.v[0], recs.cell[0] = v0, start  # record 0: the start, at time 0 and index 0
    heap = core.allocate(core.Heap, cap)  # its ``run`` column holds the record
    reg = np.zeros(len(BoundedReg), np.int64)
    reg[BoundedReg.NREC] = 1
    reg[BoundedReg.HEAP] = core.heap_push(heap, 0, 0.0, 0, 0)
    reg[BoundedReg.SEQ] = 1
    dom = typed.Dict.empty(types.Tuple((types.int64, types.int64, types.float64)), types.int64)
    out = core.allocate(core.Moves, gen.max_successors(), filled=False)
    st = gen.static_table
    moves = core.MoveRule(core.Static(st.row_of_cell, st.data), gen.rule, gen.limits,
                          gen.win_ptr, gen.win_idx)
    while True:
        state = core.BoundedState(reg, recs, heap, dom, out)
        budget = int(min(BUDGET, most - reg[BoundedReg.EXPANSIONS]))
        if budget <= 0:
            return _End.LIMIT, state, ""
        args = (state, moves, guide, budget)
        loaded(core.prepare(core.bounded_run, args))
        code = BoundedCode(core.bounded_run(*args))
        if code == BoundedCode.GOAL:
            return _End.GOAL, state, ""
        if code == BoundedCode.EXHAUSTED:
            return _End.EXHAUSTED, state, ""
        why = watch.reason()
        if why:
            return _End.STOPPED, state, why
        if code == BoundedCode.FULL:
            more = 2 * cap
            per_record = sum(a.itemsize for a in recs) + sum(a.itemsize for a in heap)
            why = watch.memory_reason(per_record * more)
            if why:
                return _End.STOPPED, state, why
            recs = core.BoundedRecords(*(_grown(a, more) for a in recs))
            heap = core.Heap(*(_grown(a, more) for a in heap))
            cap = more


def _grown(a: np.ndarray, size: int) -> np.ndarray:
    b = np.empty(size, a.dtype)
    b[:a.size] = a
    return b


def _path(recs: core.BoundedRecords, rec: int, space) -> dict:
    """The path to record ``rec``, read back through parent records."""
    back = []
    while rec >= 0:
        back.append(rec)
        rec = int(recs.parent[rec])
    chain = np.array(back[::-1])
    return {"t": recs.t[chain].copy(), "points": space.to_world(*space.unravel(recs.cell[chain])),
            "v": recs.v[chain].copy(), "grid_l": recs.l[chain].astype(np.int64)}
