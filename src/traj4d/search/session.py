"""A resumable search: the A* loop's state kept between calls (OMPL's ``Planner::solve(ptc)``).

A :class:`SearchSession` is one search of a :class:`~traj4d.search.astar.Search`'s
set-up with one :class:`Weighting`. :meth:`SearchSession.solve` runs it until it
finds the goal, proves there is no path, or its stop condition fires; in the
last case the session keeps every table and register, and the next ``solve``
goes on from there. The compiled loop (``core.run``) leaves the search, at
every return, in a state from which a call resumes it exactly, and an
expansion limit leaves the next state on the heap, so a search stopped and
continued expands the same states in the same order as one uninterrupted
search, and ends with the same path, cost and expansion count.

The search runs in up to two passes. The first keeps one arrival per (grid
point, time index), the paper's eq. 59 (PAPER-NOTES 10). When it runs out of
states after dropping arrivals, that proves nothing, and the search keeping
every arrival runs: first bounded by the horizon (``bounded.py``, PAPER-NOTES
14), then, where that cannot settle the question, as a second pass of this
loop; either's exhaustion is a proof. A stop condition's expansion budget
counts the expansions of one ``solve`` call, over every pass.

The loop returns to Python for what only Python has: the exact static segment
tests of states about to be expanded (cached per grid point and offset in the
successor generator), the moving-obstacle test of each expansion's
successors, larger tables, and the clock (time limit, progress,
unreachability proofs) every ``budget`` expansions, a budget sized so that a
call lasts about ``CALL_SECONDS``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypeVar, cast

import numpy as np

from ..geometry import distance_kernels, group_kernels, translation_kernels
from ..options import StopCondition, Stopwatch, check_weight
from ..problem import PlanningProblem
from ..result import Status
from ..validity import Combined, MotionValidator
from . import core
from .chains import CHAIN_KERNELS
from .core import Code, Par, Reg
from .heuristic import TIME_TO_GO_TYPES
from .relaxed import RELAX_TYPES, bytes_needed
from .start import EXPAND_TYPES, Placement, place
from .successors import NEW_MOVES_TYPES, SuccessorGenerator

if TYPE_CHECKING:
    from .astar import Search

PROOF_AFTER_SECONDS = 1.0  # search time before the unreachability proofs run
PROGRESS_SECONDS = 1.0  # between progress reports (the first after this long)
CALL_SECONDS = 0.02  # how long one call of the compiled loop should last, about
FIRST_BUDGET, MIN_BUDGET = 64, 16  # expansions per call: the first call's, the fewest
INITIAL_CAPACITY = 4096  # records, heap entries and grid point rows before the first doubling
DOM_TABLE_SIZE = 1024  # slots of the dominance table before the first doubling
#: arguments of the types _Tables passes to core.dom_rehash (prepare_kernels)
DOM_REHASH_TYPES = (np.zeros(1, np.int32), 2, np.zeros(1, np.int32), np.zeros(1, np.int16),
                    np.zeros(1))
# heap entries whose static moves are computed together when one is missing: at
# W <= 1 the search floods the states near the top of the heap and expands most of
# them, a weighted search dives and expands few
PREFETCH_ASTAR, PREFETCH_WEIGHTED = 1024, 4
#: how fast growing the tables copies them, at the least (for the deadline's sake)
COPY_BYTES_PER_SECOND = 5e8
STATIC_CHUNK = 128  # prefetched windows whose exact tests run between two looks at the clock

#: why a search that ran out of states after eq. 59 dropped arrivals is not a no_path
NO_PROOF = ("the search ran out of states, but keeping one arrival per grid point and time"
            " step (eq. 59) had dropped some, which proves nothing;")


@dataclass(frozen=True, slots=True)
class Weighting:
    """How states are weighted (eq. 54): one ``weight`` W, or a dynamic weighting
    ``(far, near, radius)``: W = far beyond ``radius`` of the goal, near within."""

    weight: float = 1.0
    dynamic_weight: tuple[float, float, float] | None = None
    #: the obstacle-aware bounds (relaxed, speed chains) guide every state, not only
    #: those of weight 1 or below (the anytime search's later passes)
    guided: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "weight", check_weight(self.weight))
        if self.dynamic_weight is not None:
            far, near, radius = self.dynamic_weight
            check_weight(far, "dynamic_weight.far")
            check_weight(near, "dynamic_weight.near")
            if not (math.isfinite(radius) and radius >= 0):
                raise ValueError(f"dynamic_weight.radius must be finite and >= 0, got {radius!r}")

    @property
    def uses_bounds(self) -> bool:
        """Whether the search builds the obstacle-aware bounds to guide some states."""
        return self.guided or self.lowest <= 1

    @property
    def highest(self) -> float:
        """The highest weight any state gets."""
        dyn = self.dynamic_weight
        return max(dyn[:2]) if dyn is not None else self.weight

    @property
    def lowest(self) -> float:
        """The lowest weight any state gets."""
        dyn = self.dynamic_weight
        return min(dyn[:2]) if dyn is not None else self.weight

    def at(self, d: np.ndarray) -> np.ndarray | float:
        """The weight of states ``d`` from the goal."""
        if self.dynamic_weight is None:
            return self.weight
        far, near, radius = self.dynamic_weight
        return np.where(d > radius, far, near)


@dataclass(frozen=True)
class SearchOutcome:
    """Where a search stands: ``status`` ok, no_path or timeout (resumable)."""

    status: Status
    message: str
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    v: np.ndarray = field(default_factory=lambda: np.zeros(0))
    grid_l: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    stats: dict = field(default_factory=dict)
    exhausted: bool = False  # no_path because the search ran out of states (no other proof)
    #: a proven lower bound on the cost of every trajectory the grid holds from the
    #: start to the goal, every arrival kept (PAPER-NOTES 15); 0 when none is known
    lower_bound: float = 0.0
    #: ``ok``: the path's cost (its g); with an incumbent, no_path means "none cheaper"
    cost: float = math.nan


class _Tables:
    """The tables the compiled loop works on (``core.SearchState``; their layout is
    in ``core.py``), doubled when one is full.

    Records are arrivals, append-only (a record never changes once written, but
    for its flags). ``store.slots`` holds the current record (plus one, 0 for
    none) of each (grid point, time index) for the grid points reached only: a
    dense map from grid point to a row, rows handed out on first reach (not
    arrays over the 4-D grid).
    """

    def __init__(self, n_cells: int, nt: int, buffer: int) -> None:
        cap = INITIAL_CAPACITY
        self.reg = np.zeros(core.N_REG, np.int64)
        self.fr = np.zeros(core.N_FREG)
        self.fr[core.F_DROPPED], self.fr[core.F_PROVEN] = math.inf, 0.0
        self.recs = core.allocate(core.Records, cap)
        runs = max(cap // 16, 1)  # one per expansion that pushed anything
        self.heap = core.allocate(core.Heap, runs)
        self.runs = core.allocate(core.Runs, runs)
        rows = max(cap // 16, 1)  # a row is a whole grid time axis
        self.store = core.Store(row_of_cell=np.full(n_cells, -1, np.int32),
                                slots=np.zeros((rows, nt + 1), np.int32),  # record + 1
                                dom_table=np.full(DOM_TABLE_SIZE, -1, np.int32))
        self.buf = core.allocate(core.Buffer, buffer, filled=False)
        self.req = core.allocate(core.Requests, max(PREFETCH_ASTAR, PREFETCH_WEIGHTED))

    def state(self) -> core.SearchState:
        """The tables as the loop takes them (rebuilt after a table grows)."""
        return core.SearchState(self.reg, self.fr, self.recs, self.heap, self.runs,
                                self.store, self.buf, self.req)

    def nbytes(self) -> int:
        """Bytes the growing tables hold now (doubling takes at most as many more)."""
        return sum(int(a.nbytes) for t in (self.recs, self.runs, self.heap) for a in t) + int(
            self.store.slots.nbytes + self.store.dom_table.nbytes)

    def grow(self) -> None:
        """Room for the ``reg[Reg.NBUF]`` successors waiting to be pushed, and for one
        more key in the dominance table."""
        reg = self.reg
        k = int(reg[Reg.NBUF])
        self._grow_dominance()
        # records and heap entries are written before they are read: the new halves
        # stay unwritten (np.empty), and only the part in use is copied
        self.recs = _doubled(self.recs, int(reg[Reg.NREC]), k, limit=core.MAX_RECORDS)
        # a run per expansion that pushed; the heap holds at most one entry per run
        n_runs, in_heap = int(reg[Reg.NRUNS]), int(reg[Reg.HEAP])
        self.runs = _doubled(self.runs, n_runs, 1)
        self.heap = _doubled(self.heap, in_heap, n_runs + 1 - in_heap)
        n_rows = int(reg[Reg.NROWS])
        slots = self.store.slots
        while n_rows + k > slots.shape[0]:
            bigger = np.zeros((2 * slots.shape[0], slots.shape[1]), slots.dtype)
            bigger[:n_rows] = slots[:n_rows]
            slots = bigger
        self.store = self.store._replace(slots=slots)

    def _grow_dominance(self) -> None:
        table = self.store.dom_table
        size = table.size
        while 2 * (int(self.reg[Reg.DOM_KEYS]) + 1) > size:
            size *= 2
        if size > table.size:
            recs = self.recs
            self.store = self.store._replace(dom_table=core.dom_rehash(
                table, size, recs.cell, recs.heading, recs.v))


_Columns = TypeVar("_Columns", core.Records, core.Heap, core.Runs)


def _doubled(arrays: _Columns, used: int, more: int, limit: int | None = None) -> _Columns:
    """``arrays`` with room for ``more`` beyond ``used``, doubling their size as needed
    (to at most ``limit`` entries, when that is room enough: the caller checks it)."""
    size = arrays[0].size
    if used + more <= size:
        return arrays
    while used + more > size:
        size *= 2
    if limit is not None and used + more <= limit:
        size = min(size, limit)
    out = []
    for a in arrays:
        b = np.empty(size, a.dtype)
        b[:used] = a[:used]
        out.append(b)
    return type(arrays)(*out)


def prepare_kernels() -> float:
    """Load (or, on a machine's first use, compile) the search's compiled helpers, the
    exact distances of the safety margins, the static obstacles' segment test and the
    translating ellipsoid's; the seconds it took (0 once loaded)."""
    seconds = core.prepare(core.heap_push, core.HEAP_PUSH_TYPES)
    seconds += core.prepare(core.time_to_go_many, TIME_TO_GO_TYPES)
    seconds += core.prepare(core.new_moves, NEW_MOVES_TYPES)
    seconds += core.prepare(core.relax_buckets, RELAX_TYPES)
    seconds += core.prepare(core.expand_states, EXPAND_TYPES)
    seconds += core.prepare(core.dom_rehash, DOM_REHASH_TYPES)
    for kernel, types in CHAIN_KERNELS:
        seconds += core.prepare(kernel, types)
    for kernel, types in (*distance_kernels.PREPARE, *group_kernels.PREPARE,
                          *translation_kernels.PREPARE):
        seconds += core.prepare(kernel, types)
    return seconds + _read_tables()


_TABLES_READ = False


def _read_tables() -> float:
    """Read each search table's columns from its annotations, once per process (typing
    resolves them slowly, more than a short search's allocations); the seconds it took."""
    global _TABLES_READ
    if _TABLES_READ:
        return 0.0
    t0 = time.perf_counter()
    for table in (core.Records, core.Runs, core.Buffer, core.Requests, core.BoundedRecords):
        core.allocate(table, 1)
    _TABLES_READ = True
    return time.perf_counter() - t0


class _Pass:
    """One pass of the loop: its tables, its numbers, and its bounds."""

    def __init__(self, setup: Search, start: Placement, mover: MotionValidator | None,
                 weighting: Weighting, relaxed: np.ndarray | None, merge: bool,
                 incumbent: float = math.inf) -> None:
        scenario, space, gen, heur = setup.scenario, setup.space, setup.gen, setup.heur
        self.merge = merge
        self.start = start
        self.mover = mover
        self.relaxed = relaxed
        self.heur = heur
        self.proving = weighting.highest <= 1  # its least f popped bounds the optimum
        v0 = float(start.state.v)
        start_bound = float(heur.cost_from_distance(
            np.array([heur.distance_to_goal(start.point)]), np.array([v0]))[0])
        if relaxed is not None and start.on_grid:
            start_bound = max(start_bound, float(relaxed[start.cell]))
        self.start_bound = start_bound if math.isfinite(start_bound) else 0.0
        chains = setup.chain_bound() if weighting.uses_bounds else None
        path_length = setup.path_length if relaxed is not None else None
        self.tables = tables = _Tables(space.n_cells, space.nt, gen.max_successors())
        par = self.par = np.zeros(len(Par))
        par[Par.KD], par[Par.KT] = scenario.cost.kd, scenario.cost.kt
        dyn = weighting.dynamic_weight
        if dyn is None:
            par[Par.W_FAR] = par[Par.W_NEAR] = weighting.weight
            par[Par.RADIUS] = math.inf
        else:
            par[Par.W_FAR], par[Par.W_NEAR], par[Par.RADIUS] = dyn
        par[Par.RELAXED] = relaxed is not None
        par[Par.DOMINANCE], par[Par.MOVING] = mover is None, mover is not None
        par[Par.MERGE] = merge
        par[Par.BOUND] = 1.0
        par[Par.GUIDE_ALL] = weighting.guided
        par[Par.INCUMBENT] = incumbent
        par[Par.CHAIN] = 1.0 / chains.bin_width if chains is not None else 0.0
        chain_arrays = chains.arrays(path_length) if chains is not None else core.Chains(
            np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(3), np.zeros(3, np.int64),
            np.ones(2, np.int64), np.zeros(0))
        self.guide = core.Guide(gen.goal_distance_at,
                                relaxed if relaxed is not None else np.zeros(0),
                                chain_arrays, heur.profile)
        self.gen = gen
        self.rule = gen.rule._replace(heading=start.heading)
        self.loop: Callable[..., int] | None = None  # core.run's machine code
        reg = tables.reg
        # the start: record 0
        recs = tables.recs
        v0, t0 = float(start.state.v), float(start.state.t)
        recs.v[0], recs.heading[0], recs.parent[0] = v0, start.came, -1
        recs.t[0], recs.l[0], recs.cell[0] = t0, start.l0, start.cell
        reg[Reg.BUDGET] = FIRST_BUDGET
        reg[Reg.PREFETCH] = PREFETCH_ASTAR if relaxed is not None else PREFETCH_WEIGHTED
        reg[Reg.MAX_EXP] = core.MAX_EXPANSIONS
        if start.on_grid:
            # on its grid point: its own row 0, the first heap entry, expanded first
            d0 = heur.distance_to_goal(start.point)
            f0 = float(heur.cost_from_distance(np.array([d0]), np.array([v0]))[0])
            if relaxed is not None and float(np.max(weighting.at(np.array([d0])))) <= 1:
                f0 = max(f0, float(relaxed[start.cell]))
            recs.order[0], recs.order_f[0] = 0, f0
            tables.store.row_of_cell[start.cell] = 0
            tables.store.slots[0, start.l0] = 1  # record 0
            tables.runs.pos[0], tables.runs.end[0], tables.runs.base[0] = 0, 1, 0
            reg[Reg.HEAP] = core.heap_push(tables.heap, 0, f0, 0, 0)
            reg[Reg.NREC], reg[Reg.NROWS], reg[Reg.SEQ], reg[Reg.NRUNS] = 1, 1, 1, 1
            return
        # between grid points: its first steps are the first arrivals, run 0
        first = start.first
        assert first is not None
        reg[Reg.NREC], reg[Reg.NROWS], reg[Reg.SEQ], reg[Reg.NRUNS] = 1, 0, 0, 0
        keep = np.ones(first.target.size, bool)
        if relaxed is not None:
            unit = np.asarray(weighting.at(gen.goal_distance_at[first.target])) <= 1
            keep = ~(unit & ~np.isfinite(relaxed[first.target]))  # no arrival: no way on
        idx = np.flatnonzero(keep)
        k = idx.size
        if k == 0:
            return  # an empty heap: the loop reports the search exhausted
        while k + 1 > recs.g.size:
            reg[Reg.NBUF] = k
            tables.grow()
            recs = tables.recs
        target = first.target[idx]
        d = gen.goal_distance_at[target]
        h = heur.cost_from_distance(d, first.v[idx])
        w = np.broadcast_to(np.asarray(weighting.at(d), float), d.shape)
        # the least cost to go of each (for the lower bound when eq. 59 drops one)
        h_least = h if relaxed is None else np.maximum(h, relaxed[target])
        if relaxed is not None:
            h = np.where((w <= 1) | weighting.guided, h_least, h)
        f = first.g[idx] + w * h
        rec = 1 + np.arange(k)
        recs.g[rec], recs.v[rec] = first.g[idx], first.v[idx]
        recs.t[rec] = t0 + first.step_time[idx]
        recs.heading[rec] = start.first_heading + first.step[idx]
        recs.parent[rec], recs.cell[rec], recs.l[rec] = 0, target, first.l[idx]
        recs.flags[rec] = np.where(w <= 1, core.UNIT_WEIGHT, 0)
        recs.dom_next[rec] = -1
        store = tables.store
        while k > store.slots.shape[0]:
            reg[Reg.NBUF] = k
            tables.grow()
            store, recs = tables.store, tables.recs
        rows = 0
        for r, c, li in zip(rec.tolist(), target.tolist(), first.l[idx].tolist(), strict=True):
            row = int(store.row_of_cell[c])
            if row < 0:
                row = store.row_of_cell[c] = rows
                rows += 1
            old = int(store.slots[row, li]) - 1 if merge else -1
            if old < 0 or recs.g[r] < recs.g[old]:  # eq. 59 among the first arrivals
                dropped = old
                store.slots[row, li] = r + 1
            else:
                dropped = r
            if dropped >= 0:
                recs.flags[dropped] |= core.SUPERSEDED
                reg[Reg.MERGED] += 1
                tables.fr[core.F_DROPPED] = min(float(tables.fr[core.F_DROPPED]), float(
                    recs.g[dropped] + h_least[dropped - 1]))
        order = np.argsort(f, kind="mergesort")
        recs.order[1:1 + k], recs.order_f[1:1 + k] = rec[order], f[order]
        tables.runs.pos[0], tables.runs.end[0], tables.runs.base[0] = 1, 1 + k, -1
        reg[Reg.HEAP] = core.heap_push(tables.heap, 0, float(f[order[0]]), 0, 0)
        reg[Reg.NREC], reg[Reg.NROWS], reg[Reg.SEQ], reg[Reg.NRUNS] = 1 + k, rows, k, 1
        reg[Reg.PUSHED], reg[Reg.NBUF] = k, 0

    def lower_bound(self, found: float = math.inf) -> float:
        """A proven lower bound on the cost of every trajectory the grid holds from the
        start to the goal (PAPER-NOTES 15), from where this pass stands; ``found``: the
        cost of the path it has just popped at the goal, if any.

        A pass whose weights are all at most 1 keeps it in the loop (``F_PROVEN``: the
        least f it popped or the least g + h eq. 59 dropped, whichever is lower, at
        its highest); a weighted pass's open list is ordered by its weighted f, so the
        least g + h over its open list is read here. Neither is below the start's
        own bound."""
        tables = self.tables
        fr = tables.fr
        if self.proving:
            least = float(fr[core.F_PROVEN])
        else:
            least = min(self._open_least_cost(), float(fr[core.F_DROPPED]), found)
            if not math.isfinite(least):
                least = 0.0  # nothing open: the search is about to end, no bound from it
        return max(least, self.start_bound)

    def _open_least_cost(self) -> float:
        """The least g + h (admissible) over the open list and the successors waiting to
        be pushed (between a state's expansion and the push, its successors are
        nowhere else)."""
        tables = self.tables
        reg, recs, buf = tables.reg, tables.recs, tables.buf
        cells, speeds, costs = [], [], []
        k = int(reg[Reg.NBUF])
        if int(reg[Reg.PHASE]) != core.IDLE and k > 0:
            cells.append(buf.target[:k])
            speeds.append(buf.v[:k])
            costs.append(buf.g[:k])
        n = int(reg[Reg.HEAP])
        live = tables.heap.run[:n]
        pos, end = tables.runs.pos[live], tables.runs.end[live]
        lens = end - pos
        total = int(lens.sum())
        if total > 0:
            first = np.cumsum(lens) - lens
            r = recs.order[np.repeat(pos - first, lens) + np.arange(total)]
            r = r[(recs.flags[r] & (core.CLOSED | core.SUPERSEDED)) == 0]
            cells.append(recs.cell[r])
            speeds.append(recs.v[r])
            costs.append(recs.g[r])
        if not cells or sum(c.size for c in cells) == 0:
            return math.inf
        at = np.concatenate(cells)
        h = self.heur.cost_from_distance(self.gen.goal_distance_at[at], np.concatenate(speeds))
        if self.relaxed is not None:
            h = np.maximum(h, self.relaxed[at])
        return float(np.min(np.concatenate(costs) + h))

    def args(self) -> tuple:
        """``core.run``'s arguments now (the tables and the static table may have grown)."""
        gen, start = self.gen, self.start
        static = core.Static(gen.static_table.row_of_cell, gen.static_table.data)
        moves = core.MoveRule(static, self.rule, gen.limits, start.win_ptr, start.win_idx)
        return (self.tables.state(), moves, self.guide, self.par)


class SearchSession:
    """One search of ``setup`` with ``weighting``, solved in as many calls as asked.

    ``solve(stop)`` returns a :class:`SearchOutcome`: ``ok`` with the path,
    ``no_path`` with the proof, or ``timeout`` with the reason it stopped; after
    a timeout, ``solve`` again goes on where it stopped. After ``ok`` or
    ``no_path`` the outcome is final, and ``solve`` returns it again.
    """

    def __init__(self, setup: Search, weighting: Weighting, *,
                 problem: PlanningProblem | None = None,
                 progress: Callable[[dict], None] | None = None,
                 every_arrival: bool = False, incumbent: float = math.inf) -> None:
        self.setup = setup
        #: keep every arrival from the first pass on (no eq. 59): its least f popped at
        #: weight 1 bounds the optimum over every trajectory the grid holds
        self.every_arrival = every_arrival
        #: the cost of a path already known: at weights <= 1 the search stops
        #: (``no_path``, "none cheaper") once its lower bound reaches it
        self.incumbent = incumbent
        self.problem = problem or PlanningProblem.from_scenario(setup.scenario)
        self.weighting = weighting
        self._start: Placement | None = None
        self._mover: MotionValidator | None = None
        self.progress = progress
        self.stats: dict = {"expansions": 0, "pushed": 0, "popped": 0, "stale": 0,
                            "reopened": 0, "dominated": 0, "merged": 0, "cells_cached": 0,
                            "compile_seconds": 0.0, "seconds": 0.0}
        self._pass: _Pass | None = None
        self._final: SearchOutcome | None = None
        self._earlier_expansions = 0  # of a first pass that gave way to a second
        self._relaxed: np.ndarray | None = None
        self._search_seconds = 0.0  # over every call: when the proofs run
        self._proofs_done = False
        self._sources: list[int] = []

    def lower_incumbent(self, cost: float) -> None:
        """A path of ``cost`` is known now: a search at weights <= 1 stops once its lower
        bound reaches it (a lower incumbent only ends the search sooner)."""
        self.incumbent = min(self.incumbent, cost)
        if self._pass is not None:
            self._pass.par[Par.INCUMBENT] = self.incumbent

    @property
    def done(self) -> bool:
        """Whether the search has ended (found the goal or proven there is no path)."""
        return self._final is not None

    def solve(self, stop: StopCondition | Stopwatch | None = None) -> SearchOutcome:
        """Run until the goal, a proof, or ``stop`` (a condition started now, or a
        running :class:`~traj4d.options.Stopwatch` shared with later stages)."""
        if self._final is not None:
            return self._final
        watch = stop if isinstance(stop, Stopwatch) else (stop or StopCondition()).start()
        compile_seconds = prepare_kernels()  # not search time
        self.stats["compile_seconds"] += compile_seconds
        watch.pause(compile_seconds)
        setup = self.setup
        calls = _Call(self, watch)  # the set-up, on a first solve, counts as search time
        t0 = time.perf_counter()
        setup.ready()
        out = self._first_call(calls) if self._pass is None else None
        if "setup_seconds" not in self.stats:
            # what this search spent before its loop: the shared set-up when it was
            # built now, the start's placement, the proofs and the bounds
            self.stats["setup_seconds"] = time.perf_counter() - t0
        if out is None:
            out = self._run(calls)
        if out.status != Status.TIMEOUT:
            self._final = out
        return out

    # -- the start of a search: proofs before any loop, the bounds, the first pass
    def _first_call(self, calls: _Call) -> SearchOutcome | None:
        from .astar import meets_goal_speed, unreachable

        setup, weighting, problem = self.setup, self.weighting, self.problem
        space, gen = setup.space, setup.gen
        # what is tested at the times flown: the moving obstacles and the problem's parts
        parts = [cast(MotionValidator, p) for p in (gen.moving_world, problem.extra_world)
                 if p is not None]
        mover: MotionValidator | None = None
        if parts:
            mover = parts[0] if len(parts) == 1 else cast(MotionValidator, Combined(*parts))
        self._mover = mover
        start = self._start = place(problem.start, space, gen,
                                    tan_path_angle=setup.scenario.vehicle.tan_path_angle,
                                    kd=setup.scenario.cost.kd, kt=setup.scenario.cost.kt,
                                    moving_free=None if mover is None else mover.segments_free)
        st = problem.start
        if start.on_grid and start.cell == gen.goal_cell and meets_goal_speed(
                setup.scenario, st.v):
            # the nearest grid point to the goal is the start's: the coarse path is the
            # start alone (the refinement flies the rest to the exact goal)
            return calls.finish(Status.OK, "", t=np.array([float(st.t)]),
                                points=start.point.reshape(1, 3),
                                v=np.array([st.v]), grid_l=np.array([start.l0], np.int64),
                                cost=0.0)
        reason = unreachable(setup, st, start.point)  # cheap proofs before any search
        if not reason and mover is not None and not mover.points_free(
                start.point.reshape(1, 3), float(st.t))[0]:
            reason = (f"the start itself is not free at t = {st.t:g} s: it is inside a moving"
                      " obstacle, a margin or another vehicle's separation")
        if reason:
            return calls.finish(Status.NO_PATH, reason)
        self._sources = [start.cell] if start.on_grid else (
            sorted(set(start.first.target.tolist())) if start.first is not None else [])
        if not self._sources:
            return calls.finish(Status.NO_PATH, "no first step from the start is feasible:"
                                " every one breaks a limit or meets an obstacle")
        # the obstacle-aware bound of relaxed.py, for states pushed with weight 1 (or
        # below), where a better bound changes only how fast the optimum is found;
        # weighted states keep eq. 60-79 as their guide, as in the paper
        relaxed = None
        unit = weighting.uses_bounds
        if unit and not setup.has_relaxed_bound and calls.watch.memory_reason(
                bytes_needed(space, gen)):
            # over the memory budget, the search goes on with eq. 60-79 alone (admissible
            # too, so the same optimum, found with more expansions)
            self.stats["relaxed_skipped"] = 1
            unit = False
        if unit:
            relaxed = setup.relaxed_bound(calls.watch.deadline)
            if relaxed is None:
                return calls.finish(Status.TIMEOUT,
                                    calls.watch.reason() or "stopped by the time limit")
            if not np.isfinite(relaxed[self._sources]).any():
                return calls.finish(Status.NO_PATH, "the goal is not connected to the start"
                                                    " through the free grid points")
        self._relaxed = relaxed
        self._pass = _Pass(setup, start, mover, weighting, relaxed,
                           merge=not self.every_arrival, incumbent=self.incumbent)
        return None

    def _run(self, calls: _Call) -> SearchOutcome:
        assert self._pass is not None
        out = calls.loop(self._pass)
        if out.exhausted and self._pass.merge and self.stats["merged"] > 0:
            # eq. 59 dropped arrivals whose own successors were never seen, so running
            # out of states proves nothing: search again keeping every arrival, first
            # bounded by the horizon (bounded.py), then, when that cannot settle it,
            # unbounded. Either's exhaustion is a proof; a limit is a timeout.
            settled = self._bounded(calls)
            if settled is not None:
                return settled
            self._earlier_expansions = int(self.stats["expansions"])
            # (the bounded search's expansions, when it ran, are in the count)
            self.stats.setdefault("merged_pass_expansions", self._earlier_expansions)
            assert self._start is not None
            self._pass = _Pass(self.setup, self._start, self._mover, self.weighting,
                               self._relaxed, merge=False, incumbent=self.incumbent)
            out = calls.loop(self._pass)
        if (out.status == Status.TIMEOUT and not self._pass.merge and not self.every_arrival
                and not out.message.startswith(NO_PROOF)):
            out = calls.with_message(out, f"{NO_PROOF} the search keeping every arrival"
                                          f" then {out.message}")
        return out

    def _bounded(self, calls: _Call) -> SearchOutcome | None:
        """The bounded complete search (bounded.py) after a first pass exhausted with
        merges: its outcome (``ok``, ``no_path``, or ``timeout`` when this call's stop
        condition or expansion budget ends it), or None when it cannot settle the
        question and the unbounded second pass is to run.

        It keeps no state between calls: a call resumed after its timeout runs the
        first pass's end again (no expansion: its heap is empty) and the bounded
        search from its start."""
        from .bounded import settle

        if not self.problem.is_scenario_start:
            # the bounded search starts at the scenario's own start (its grid point, at
            # time 0, no heading yet): a start placed elsewhere, later or with a heading
            # goes straight to the second pass
            return None
        most = None
        if calls.limit is not None:
            most = calls.limit - (int(self.stats["expansions"]) - calls.expanded_before)
            if most <= 0:
                return calls.finish(Status.TIMEOUT, f"{NO_PROOF} the expansion limit"
                                    f" ({calls.limit}) leaves no room to search again"
                                    " keeping every arrival")
        out = settle(self.setup, self.weighting, calls.watch, most=most,
                     moving=self._mover is not None, stats=self.stats, loaded=calls.loaded)
        return None if out is None else calls.stamped(out)


class _Call:
    """One :meth:`SearchSession.solve` call: its clock, its expansion budget, its stats."""

    def __init__(self, session: SearchSession, watch: Stopwatch) -> None:
        self.session = session
        self.watch = watch
        self.t_start = time.perf_counter()
        self.expanded_before = session._earlier_expansions + _expansions(session)
        limit = watch.condition.max_expansions
        self.limit = limit
        self.reported = self.t_start + PROGRESS_SECONDS

    def finish(self, status: Status, message: str, **extra) -> SearchOutcome:
        session = self.session
        if "lower_bound" not in extra and status is Status.TIMEOUT and session._pass:
            extra["lower_bound"] = session._pass.lower_bound()
        stats = session.stats
        stats["cells_cached"] = session.setup.gen.cells_cached
        now = time.perf_counter()
        stats["seconds"] += now - self.t_start
        session._search_seconds += now - self.t_start
        self.t_start = now
        return SearchOutcome(status=status, message=message, stats=dict(stats), **extra)

    def loaded(self, seconds: float) -> None:
        """``seconds`` spent loading (or compiling) a kernel: not search time."""
        self.session.stats["compile_seconds"] += seconds
        self.watch.pause(seconds)
        self.t_start += seconds
        self.reported += seconds

    def stamped(self, out: SearchOutcome) -> SearchOutcome:
        """``out`` (built by another search) with this call's time in its stats."""
        return self.finish(out.status, out.message, t=out.t, points=out.points, v=out.v,
                           grid_l=out.grid_l, exhausted=out.exhausted,
                           lower_bound=out.lower_bound, cost=out.cost)

    def with_message(self, out: SearchOutcome, message: str) -> SearchOutcome:
        return dataclasses.replace(out, message=message)

    def loop(self, p: _Pass) -> SearchOutcome:
        """Run ``p`` until it ends or this call must stop."""
        session, watch = self.session, self.watch
        setup = session.setup
        gen, space = setup.gen, setup.space
        tables = p.tables
        reg = tables.reg
        stats = session.stats
        clock = time.perf_counter
        earlier = session._earlier_expansions if not p.merge else 0
        if self.limit is not None:  # this call's expansions, over both passes
            done_here = earlier + int(reg[Reg.EXPANSIONS]) - self.expanded_before
            left = self.limit - done_here
            if left <= 0:
                return self.finish(Status.TIMEOUT, self._limit_message(p, no_room=True))
            reg[Reg.MAX_EXP] = int(reg[Reg.EXPANSIONS]) + left
        else:
            reg[Reg.MAX_EXP] = core.MAX_EXPANSIONS
        proof_at = math.inf if session._proofs_done else (
            self.t_start + max(PROOF_AFTER_SECONDS - session._search_seconds, 0.0))
        while True:
            args = p.args()
            if p.loop is None:
                # the compiled loop's load (or first compile) and the one-time typing of
                # its arguments in this process are not search time
                p.loop, extra = core.load_entry_point(core.run, args)
                self.loaded(extra)
                proof_at += extra
            t_call = clock()
            code = Code(p.loop(*args))
            _copy_stats(reg, stats, earlier)
            if code == Code.GOAL:
                goal = int(reg[Reg.RESULT])
                cost = float(tables.recs.g[goal])
                return self.finish(Status.OK, "", cost=cost, lower_bound=p.lower_bound(cost),
                                   **_path(tables, goal, space, p.start))
            if code == Code.BOUND:
                return self.finish(Status.NO_PATH, f"no trajectory the grid holds costs less"
                                   f" than {session.incumbent:.6g}: the search's lower bound"
                                   " reached it", lower_bound=p.lower_bound())
            if code == Code.EXHAUSTED:
                kept = "" if p.merge else ", every arrival kept"
                return self.finish(Status.NO_PATH, "the search space holds no feasible"
                                   f" trajectory (search exhausted{kept})", exhausted=True)
            if code == Code.LIMIT:
                return self.finish(Status.TIMEOUT, self._limit_message(p))
            if code == Code.GROW:
                stop = watch.memory_reason(tables.nbytes())  # growing may double the tables
                if not stop and reg[Reg.NREC] + reg[Reg.NBUF] > core.MAX_RECORDS:
                    stop = (f"stopped by the table size: the search holds at most"
                            f" {core.MAX_RECORDS:,} arrivals")
                if not stop and (clock() + tables.nbytes() / COPY_BYTES_PER_SECOND
                                 > watch.final_deadline):
                    # doubling copies the tables: a copy that would end past the plan's
                    # deadline is not begun (one past a slice's end is: refusing it would
                    # stop every later slice at the same place)
                    stop = f"stopped by the time limit ({watch.condition.time_limit:g} s)"
                if stop:
                    return self.finish(Status.TIMEOUT, stop)
                tables.grow()
            elif code == Code.NEED_STATIC:
                # the state at the top first (request 0), then the prefetch, a chunk at a
                # time so that a time limit is honoured within a chunk's exact tests
                n = int(reg[Reg.NREQ])
                for a in range(0, n, STATIC_CHUNK):
                    b = min(a + STATIC_CHUNK, n)
                    cells, heads = tables.req.cell[a:b], tables.req.heading[a:b]
                    wins = [p.start.window(h) for h in heads.tolist()]
                    gen.fill_static(cells, [w.size for w in wins], np.concatenate(wins))
                    if clock() > watch.deadline:
                        break
            elif code == Code.NEED_MOVING:
                assert p.mover is not None, "the loop asks for moving tests only when some"
                tables.buf.free[: reg[Reg.NBUF]] = _moving_free(tables, gen, p.mover)
            now = clock()
            if code == Code.YIELD:  # size the next call to last about CALL_SECONDS
                rate = reg[Reg.BUDGET] / max(now - t_call, 1e-6)
                reg[Reg.BUDGET] = int(min(max(rate * CALL_SECONDS, MIN_BUDGET), 1 << 20))
            stop = watch.reason()
            if stop:
                return self.finish(Status.TIMEOUT, stop)
            if now > proof_at:
                proof_at = math.inf
                session._proofs_done = True  # the proofs run once a session
                from .astar import disconnected

                reason = disconnected(setup, session._sources, watch.deadline)
                if reason:
                    return self.finish(Status.NO_PATH, reason)
            if session.progress is not None and now >= self.reported:
                session.progress({"expansions": stats["expansions"],
                                  "elapsed": stats["seconds"] + now - self.t_start,
                                  "f": float(tables.fr[core.F_BEST]),
                                  "lower_bound": p.lower_bound()})
                self.reported = now + PROGRESS_SECONDS

    def _limit_message(self, p: _Pass, no_room: bool = False) -> str:
        if no_room and not p.merge:
            return (f"{NO_PROOF} the expansion limit ({self.limit}) leaves no room to search"
                    " again keeping every arrival")
        return f"stopped by the expansion limit ({self.limit})"


_STAT_REGISTERS = {"expansions": Reg.EXPANSIONS, "pushed": Reg.PUSHED,
                   "popped": Reg.POPPED, "stale": Reg.STALE,
                   "reopened": Reg.REOPENED, "dominated": Reg.DOMINATED,
                   "merged": Reg.MERGED, "pruned": Reg.PRUNED}


def _expansions(session: SearchSession) -> int:
    p = session._pass
    return 0 if p is None else int(p.tables.reg[Reg.EXPANSIONS])


def _copy_stats(reg: np.ndarray, stats: dict, earlier: int) -> None:
    """The pass's counters as the session's (``earlier``: a first pass's expansions)."""
    for name, i in _STAT_REGISTERS.items():
        stats[name] = int(reg[i])
    stats["expansions"] += earlier


def _moving_free(tables: _Tables, gen: SuccessorGenerator, mover: MotionValidator
                 ) -> np.ndarray:
    """Whether each waiting successor's step misses every moving obstacle, flown
    from the parent's real time and speed (eq. 56-57)."""
    reg = tables.reg
    k, r = int(reg[Reg.NBUF]), int(reg[Reg.PARENT])
    buf, recs = tables.buf, tables.recs
    off, vs, step_time = buf.offset[:k], buf.v[:k], buf.step_time[:k]
    p0 = np.repeat(gen.points[recs.cell[r]][None, :], k, axis=0)
    t0 = float(recs.t[r])
    return mover.segments_free(p0, p0 + gen.disp[off], np.full(k, t0), t0 + step_time,
                               np.full(k, recs.v[r]), vs)


def _path(tables: _Tables, rec: int, space, start: Placement) -> dict:
    """The path to record ``rec``, read back through parent records (from the start
    itself, which is record 0)."""
    recs = tables.recs
    parent = recs.parent
    back: list[int] = []
    s = rec
    while s >= 0:
        back.append(s)
        s = int(parent[s])
    chain = np.array(back[::-1])
    i, j, k = space.unravel(recs.cell[chain])
    points = space.to_world(i, j, k)
    points[0] = start.point  # exactly the start, on its grid point or not
    return {
        "t": recs.t[chain].copy(),
        "points": points,
        "v": recs.v[chain].copy(),
        "grid_l": recs.l[chain].astype(np.int64),
    }
