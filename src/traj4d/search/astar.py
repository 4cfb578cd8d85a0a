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
happens (0 reopenings), so their results are those of the notes. The price: two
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
heading), has already been expanded with an earlier time index, an earlier or
equal real time and no higher past cost. Every step open to the later arrival
is open to the earlier one: the successor rule depends on the grid point,
speed and heading, and the time only through the horizon, which binds the
earlier arrival no sooner; without moving obstacles the step is as free at any
time, and costs the same. So whatever the later arrival could reach, the
earlier one reaches at no higher cost. With moving obstacles the rule is off,
and it applies only to states pushed with weight <= 1, so weighted searches
expand what they did. On fig14 it skips a quarter of the expansions (8,933 ->
6,713); on 180 seeded random static scenarios the cost equals the exhaustive
search's.

Heuristic: eq. 60-79 (``heuristic.py``, with the arrival cap under a speed
field). States pushed with weight <= 1 take the larger of it and the relaxed
graph's cost-to-go (``relaxed.py``), and are not pushed at all where that graph
cannot reach the goal; both bounds are admissible, so the search stays optimal
over its state graph and only expands fewer states. Weighted states keep eq.
60-79 alone: a different guide would change which path a weighted search finds,
and the paper's W = 100 results are read with its heuristic.

Determinism: the open list orders by (f, insertion order), like networkx's A*
with its ``itertools.count()`` tie breaker, so equal inputs give equal outputs.

The loop itself (pop, goal test, dominance, successors, better arrival, push)
is compiled (``core.py``): one state at a time, with the open list ordered by
(f, insertion number) and stored as one sorted run per expansion under a
binary heap of the runs' heads. It returns to this module for what
only Python has: the exact static segment tests of states about to be
expanded (cached per grid point and offset in the successor generator), the
moving-obstacle test of each expansion's successors, larger tables, and the
clock (time limit, progress, unreachability proofs) every ``budget``
expansions, a budget sized so that a call lasts about ``CALL_SECONDS``.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TypeVar

import numpy as np

from ..geometry import distance_kernels
from ..options import (
    StopCondition,
    Stopwatch,
    check_max_expansions,
    check_time_limit,
    check_weight,
)
from ..scenario import Scenario
from . import core
from .bounded import settle
from .chains import CHAIN_KERNELS, ChainBound, chain_bound
from .core import Code, Par, Reg
from .heuristic import TIME_TO_GO_TYPES, Heuristic
from .relaxed import RELAX_TYPES, bytes_needed, relaxed_cost_to_go
from .space import SearchSpace
from .successors import NEW_MOVES_TYPES, SuccessorGenerator

PROOF_AFTER_SECONDS = 1.0  # search time before the unreachability proofs run
PROGRESS_SECONDS = 1.0  # between progress reports (the first after this long)
CALL_SECONDS = 0.02  # how long one call of the compiled loop should last, about
FIRST_BUDGET, MIN_BUDGET = 64, 16  # expansions per call: the first call's, the fewest
INITIAL_CAPACITY = 4096  # records, heap entries and grid point rows before the first doubling
# heap entries whose static moves are computed together when one is missing: at
# W <= 1 the search floods the states near the top of the heap and expands most of
# them, a weighted search dives and expands few
PREFETCH_ASTAR, PREFETCH_WEIGHTED = 1024, 4
#: the speed-chain bound (chains.py) at W <= 1 is built for grids of at least this
#: many points: it takes 10-30 ms, more than it saves on a 30^3 grid, where a W = 1
#: search of a paper example lasts about 0.1 s (a huge number: never)
CHAIN_MIN_POINTS = 100_000
#: the relaxed path lengths are computed for the chain bound when its rate from the
#: start's speed is this fraction of v_max or less
CHAIN_WORTH = 0.9
STATIC_CHUNK = 128  # prefetched windows whose exact tests run between two looks at the clock


@dataclass(frozen=True, slots=True)
class SearchOptions:
    """How the search runs and when it stops (termination as values, docs/architecture.md)."""

    weight: float = 1.0
    dynamic_weight: tuple[float, float, float] | None = None  # (far, near, radius)
    time_limit: float | None = None  # seconds
    max_expansions: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "weight", check_weight(self.weight))
        if self.dynamic_weight is not None:
            far, near, radius = self.dynamic_weight
            check_weight(far, "dynamic_weight.far")
            check_weight(near, "dynamic_weight.near")
            if not (math.isfinite(radius) and radius >= 0):
                raise ValueError(f"dynamic_weight.radius must be finite and >= 0, got {radius!r}")
        object.__setattr__(self, "time_limit", check_time_limit(self.time_limit))
        object.__setattr__(self, "max_expansions", check_max_expansions(self.max_expansions))


@dataclass(frozen=True)
class SearchOutcome:
    """What the search found. ``status``: ok, no_path or timeout."""

    status: str
    message: str
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    v: np.ndarray = field(default_factory=lambda: np.zeros(0))
    grid_l: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    stats: dict = field(default_factory=dict)
    exhausted: bool = False  # no_path because the search ran out of states (no other proof)


class _Tables:
    """The tables the compiled loop works on (``core.run``; their layout is in
    ``core.py``), doubled when one is full.

    Records are arrivals, append-only (a record never changes once written, but
    for its flags). ``store.slots`` holds the current record (plus one, 0 for
    none) of each (grid point, time index) for the grid points reached only: a
    dense map from grid point to a row, rows handed out on first reach (not
    arrays over the 4-D grid).
    """

    def __init__(self, n_cells: int, nt: int, buffer: int) -> None:
        cap = INITIAL_CAPACITY
        self.recs = core.allocate(core.Records, cap)
        runs = max(cap // 16, 1)  # one per expansion that pushed anything
        self.heap = core.allocate(core.Heap, runs)
        self.runs = core.allocate(core.Runs, runs)
        rows = max(cap // 16, 1)  # a row is a whole grid time axis
        self.store = core.Store(row_of_cell=np.full(n_cells, -1, np.int32),
                                slots=np.zeros((rows, nt + 1), np.int32),  # record + 1
                                dom_head=np.full(rows, -1, np.int32))
        self.buf = core.allocate(core.Buffer, buffer, filled=False)
        self.req = core.allocate(core.Requests, max(PREFETCH_ASTAR, PREFETCH_WEIGHTED))

    def nbytes(self) -> int:
        """Bytes the growing tables hold now (doubling takes at most as many more)."""
        return sum(int(a.nbytes) for t in (self.recs, self.runs, self.heap) for a in t) + int(
            self.store.slots.nbytes + self.store.dom_head.nbytes)

    def grow(self, reg: np.ndarray) -> None:
        """Room for the ``reg[Reg.NBUF]`` successors waiting to be pushed."""
        k = int(reg[Reg.NBUF])
        # records and heap entries are written before they are read: the new halves
        # stay unwritten (np.empty), and only the part in use is copied
        self.recs = _doubled(self.recs, int(reg[Reg.NREC]), k, limit=core.MAX_RECORDS)
        # a run per expansion that pushed; the heap holds at most one entry per run
        n_runs, in_heap = int(reg[Reg.NRUNS]), int(reg[Reg.HEAP])
        self.runs = _doubled(self.runs, n_runs, 1)
        self.heap = _doubled(self.heap, in_heap, n_runs + 1 - in_heap)
        n_rows = int(reg[Reg.NROWS])
        slots, dom_head = self.store.slots, self.store.dom_head
        while n_rows + k > slots.shape[0]:
            bigger = np.zeros((2 * slots.shape[0], slots.shape[1]), slots.dtype)
            bigger[:n_rows] = slots[:n_rows]
            slots = bigger
            dom_head = np.concatenate([dom_head, np.full_like(dom_head, -1)])
        self.store = self.store._replace(slots=slots, dom_head=dom_head)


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


def plan_search(
    scenario: Scenario,
    options: SearchOptions | None = None,
    *,
    progress: Callable[[dict], None] | None = None,
    stopwatch: Stopwatch | None = None,
) -> SearchOutcome:
    """Run the A* search of the paper on ``scenario`` (a one-off :class:`Search`)."""
    return Search(scenario).run(options, progress=progress, stopwatch=stopwatch)


class Search:
    """The search for one scenario: set up once, run as often as asked.

    The set-up (the grid, the successor generator with its cache of exact static
    segment tests, the heuristic, and at W <= 1 the relaxed bound) is built on
    the first :meth:`run` and kept, so later runs with other options (another
    weight, a longer budget: replanning, anytime search) pay only for the search.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self._ready = False
        self._relaxed: np.ndarray | None = None
        self._chains: ChainBound | None = None
        self._chains_done = False
        self._path_length: np.ndarray | None = None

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

    def _relaxed_bound(self, deadline: float) -> np.ndarray | None:
        """relaxed.py's cost-to-go, computed once (None: the deadline passed first).

        Where the speed chains are well below v_max from the start (chains.py), the
        relaxed graph's shortest path lengths L are computed instead, for the chain
        bound to pair with its least time, and the cost-to-go taken from them is
        ``kd L + kt L / v_top``: one Dijkstra, not two, and the chains' time is
        the stronger there."""
        if self._relaxed is None:
            scenario, chains = self.scenario, self._chain_bound()
            if chains is not None and chains.slower_than(scenario.start.v, CHAIN_WORTH):
                lengths = relaxed_cost_to_go(scenario, self.space, self.gen,
                                             deadline=deadline, lengths=True)
                if lengths is None:
                    return None
                v_top = max(chains.v_max, scenario.start.v)
                cost = scenario.cost
                self._path_length = lengths
                self._relaxed = (cost.kd + cost.kt / v_top) * lengths
            else:
                self._relaxed = relaxed_cost_to_go(scenario, self.space, self.gen,
                                                   deadline=deadline)
        return self._relaxed

    def _chain_bound(self) -> ChainBound | None:
        """chains.py's bound, computed once (None where it does not apply)."""
        if not self._chains_done:
            big = self.space.n_cells >= CHAIN_MIN_POINTS
            self._chains = chain_bound(self.gen) if big else None
            self._chains_done = True
        return self._chains

    def run(
        self,
        options: SearchOptions | None = None,
        *,
        progress: Callable[[dict], None] | None = None,
        stopwatch: Stopwatch | None = None,
    ) -> SearchOutcome:
        """One search with ``options``.

        ``stopwatch``: a running stop condition shared with the caller's other
        stages; without one the options' own limits start counting now.
        """
        scenario = self.scenario
        opts = options or SearchOptions(weight=scenario.search.weight)
        watch = stopwatch or StopCondition(opts.time_limit, opts.max_expansions).start()
        # the compiled helpers' load (or first compile) is not search time
        compile_seconds = core.prepare(core.heap_push, core.HEAP_PUSH_TYPES)
        compile_seconds += core.prepare(core.time_to_go_many, TIME_TO_GO_TYPES)
        compile_seconds += core.prepare(core.new_moves, NEW_MOVES_TYPES)
        compile_seconds += core.prepare(core.relax_buckets, RELAX_TYPES)
        for kernel, types in CHAIN_KERNELS:
            compile_seconds += core.prepare(kernel, types)
        # and the exact distances' (geometry/distance_kernels.py: the safety margins)
        for kernel, types in distance_kernels.PREPARE:
            compile_seconds += core.prepare(kernel, types)
        watch.pause(compile_seconds)
        t_start = time.perf_counter()
        if not self._ready:
            self._setup()
        out = _search(self, opts, watch, progress, t_start, compile_seconds)
        if out.exhausted and out.stats["merged"] > 0:
            # eq. 59 dropped arrivals whose own successors were never seen, so running
            # out of states proves nothing: search again keeping every arrival, on what
            # is left of the budget. Its exhaustion is a proof; a limit is a timeout.
            # First the complete search bounded by the horizon (bounded.py, PAPER-NOTES 14)
            settled = settle(self, opts, watch, dict(out.stats))
            if settled is not None:
                return settled
            first = out.stats
            rest = opts
            if opts.max_expansions is not None:  # the limit holds for both searches together
                left = opts.max_expansions - first["expansions"]
                if left <= 0:
                    return replace(out, status="timeout", exhausted=False, message=(
                        f"{_NO_PROOF} the expansion limit ({opts.max_expansions}) leaves no"
                        " room to search again keeping every arrival"))
                rest = replace(opts, max_expansions=left)
            out = _search(self, rest, watch, progress, time.perf_counter(), 0.0, merge=False,
                          limit_shown=opts.max_expansions)
            out.stats["merged_pass_expansions"] = first["expansions"]
            out.stats["seconds"] += first["seconds"]
            if out.status == "timeout":
                out = replace(out, message=f"{_NO_PROOF} the search keeping every arrival"
                                           f" then {out.message}")
        return out


#: why a search that ran out of states after eq. 59 dropped arrivals is not a no_path
_NO_PROOF = ("the search ran out of states, but keeping one arrival per grid point and time"
             " step (eq. 59) had dropped some, which proves nothing;")


def _search(setup: Search, opts: SearchOptions, watch: Stopwatch,
            progress: Callable[[dict], None] | None, t_start: float,
            compile_seconds: float, *, merge: bool = True,
            limit_shown: int | None = None) -> SearchOutcome:
    """The A* loop of one :meth:`Search.run`, on ``setup``'s prepared parts.

    ``merge``: eq. 59 keeps one arrival per (grid point, time index), the paper's
    rule (PAPER-NOTES 10); off, every arrival is kept and expanded, so that running
    out of states is a proof that the grid holds no feasible trajectory.
    ``limit_shown``: the expansion limit messages name (the caller's, when this
    search has only what an earlier one left of it)."""
    clock = time.perf_counter
    scenario, space, gen, heur = setup.scenario, setup.space, setup.gen, setup.heur
    kd, kt = scenario.cost.kd, scenario.cost.kt
    dyn = opts.dynamic_weight

    def weights(d: np.ndarray) -> np.ndarray | float:
        if dyn is None:
            return opts.weight
        far, near, radius = dyn
        return np.where(d > radius, far, near)

    stats = {"expansions": 0, "pushed": 0, "popped": 0, "stale": 0, "reopened": 0,
             "dominated": 0, "merged": 0, "cells_cached": 0,
             "compile_seconds": compile_seconds}
    start_cell = setup.start_cell
    goal_cell = gen.goal_cell

    def finish(status: str, message: str, **extra) -> SearchOutcome:
        stats["cells_cached"] = gen.cells_cached
        stats["seconds"] = clock() - t_start
        return SearchOutcome(status=status, message=message, stats=stats, **extra)

    if start_cell == goal_cell and _meets_goal_speed(scenario):
        # the nearest grid point to the goal is the start's: the coarse path is the
        # start alone (the refinement flies the rest to the exact goal)
        return finish("ok", "", t=np.zeros(1), points=space.start_point.reshape(1, 3),
                      v=np.array([scenario.start.v]), grid_l=np.zeros(1, np.int64))
    # cheap proofs of unreachability before any search
    reason = _unreachable(scenario, space, gen, heur, start_cell, goal_cell)
    if reason:
        return finish("no_path", reason)
    # the obstacle-aware bound of relaxed.py, for states pushed with weight 1 (or
    # below), where a better bound changes only how fast the optimum is found;
    # weighted states keep eq. 60-79 as their guide, as in the paper
    relaxed = None
    unit = wants_unit = min(dyn[:2] if dyn is not None else (opts.weight,)) <= 1
    if unit and setup._relaxed is None and watch.memory_reason(bytes_needed(space, gen)):
        # over the memory budget, the search goes on with eq. 60-79 alone (admissible
        # too, so the same optimum, found with more expansions)
        stats["relaxed_skipped"] = 1  # over the memory budget
        unit = False
    if unit:
        relaxed = setup._relaxed_bound(watch.deadline)
        if relaxed is None:
            return finish("timeout", watch.reason() or "stopped by the time limit")
        if not np.isfinite(relaxed[start_cell]):
            return finish("no_path", "the goal is not connected to the start through"
                                     " the free grid points")

    # the speed-chain bound of chains.py, for the same states (with the relaxed
    # graph's path lengths where it took them)
    chains = setup._chain_bound() if wants_unit else None
    path_length = setup._path_length if relaxed is not None else None
    d0 = heur.distance_to_goal(space.start_point)
    f0 = float(heur.cost_from_distance(np.array([d0]), np.array([scenario.start.v]))[0])
    if relaxed is not None and float(np.max(weights(np.array([d0])))) <= 1:
        f0 = max(f0, float(relaxed[start_cell]))
    tables = _Tables(space.n_cells, space.nt, gen.max_successors())
    reg = np.zeros(core.N_REG, np.int64)
    fr = np.zeros(1)
    # the start: record 0, its own grid point's row 0, the first heap entry
    recs = tables.recs
    recs.v[0], recs.heading[0], recs.parent[0] = scenario.start.v, -1, -1
    recs.cell[0], recs.order[0], recs.order_f[0] = start_cell, 0, f0
    tables.store.row_of_cell[start_cell] = 0
    tables.store.slots[0, 0] = 1  # record 0
    tables.runs.pos[0], tables.runs.end[0], tables.runs.base[0] = 0, 1, 0  # run 0: record 0
    reg[Reg.HEAP] = core.heap_push(tables.heap, 0, f0, 0, 0)
    reg[Reg.NREC], reg[Reg.NROWS], reg[Reg.SEQ], reg[Reg.NRUNS] = 1, 1, 1, 1
    reg[Reg.BUDGET] = FIRST_BUDGET
    reg[Reg.PREFETCH] = PREFETCH_ASTAR if relaxed is not None else PREFETCH_WEIGHTED
    reg[Reg.MAX_EXP] = opts.max_expansions if opts.max_expansions is not None else 2**62
    par = np.zeros(len(Par))
    par[Par.KD], par[Par.KT] = kd, kt
    if dyn is None:
        par[Par.W_FAR] = par[Par.W_NEAR] = opts.weight
        par[Par.RADIUS] = math.inf
    else:
        par[Par.W_FAR], par[Par.W_NEAR], par[Par.RADIUS] = dyn
    moving = gen.moving_world
    par[Par.RELAXED] = relaxed is not None
    par[Par.DOMINANCE], par[Par.MOVING] = moving is None, moving is not None
    par[Par.MERGE] = merge
    static = core.Static(gen.static_table.row_of_cell, gen.static_table.data)
    relaxed_arr = relaxed if relaxed is not None else np.zeros(0)
    par[Par.CHAIN] = 1.0 / chains.bin_width if chains is not None else 0.0
    chain_arrays = chains.arrays(path_length) if chains is not None else core.Chains(
        np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(3), np.zeros(3, np.int64),
        np.ones(2, np.int64), np.zeros(0))
    rule, limits, profile = gen.rule, gen.limits, heur.profile
    next_report = t_start + PROGRESS_SECONDS
    proof_at = t_start + PROOF_AFTER_SECONDS

    loop = None  # core.run's machine code, called directly (core.entry_point)
    while True:
        static = static._replace(status=gen.static_table.data)  # a CellTable doubles too
        args = (reg, fr, tables.recs, tables.heap, tables.runs, tables.store, static, rule,
                limits, gen.win_ptr, gen.win_idx, gen.goal_distance_at, relaxed_arr,
                chain_arrays, par, profile, tables.buf, tables.req)
        if loop is None:  # the compiled loop's load (or first compile) is not search time
            extra = core.prepare(core.run, args)
            stats["compile_seconds"] += extra
            watch.pause(extra)
            t_start += extra
            next_report, proof_at = next_report + extra, proof_at + extra
            loop = core.entry_point(core.run, args)
        t_call = clock()
        code = Code(loop(*args))
        _copy_stats(reg, stats)
        if code == Code.GOAL:
            return finish("ok", "", **_path(tables, int(reg[Reg.RESULT]), space))
        if code == Code.EXHAUSTED:
            kept = "" if merge else ", every arrival kept"
            return finish("no_path", "the search space holds no feasible trajectory"
                                     f" (search exhausted{kept})", exhausted=True)
        if code == Code.LIMIT:
            shown = limit_shown if limit_shown is not None else opts.max_expansions
            return finish("timeout", f"stopped by the expansion limit ({shown})")
        if code == Code.GROW:
            stop = watch.memory_reason(tables.nbytes())  # growing may double the tables
            if not stop and reg[Reg.NREC] + reg[Reg.NBUF] > core.MAX_RECORDS:
                stop = (f"stopped by the table size: the search holds at most"
                        f" {core.MAX_RECORDS:,} arrivals")
            if stop:
                return finish("timeout", stop)
            tables.grow(reg)
        elif code == Code.NEED_STATIC:
            # the state at the top first (request 0), then the prefetch, a chunk at a
            # time so that a time limit is honoured within a chunk's exact tests
            n = int(reg[Reg.NREQ])
            for a in range(0, n, STATIC_CHUNK):
                b = min(a + STATIC_CHUNK, n)
                cells, heads = tables.req.cell[a:b], tables.req.heading[a:b]
                wins = [gen.window(h) for h in heads.tolist()]
                gen.static_ok(np.repeat(cells, [w.size for w in wins]), np.concatenate(wins))
                if clock() > watch.deadline:
                    break
        elif code == Code.NEED_MOVING:
            tables.buf.free[: reg[Reg.NBUF]] = _moving_free(tables, reg, gen)
        now = clock()
        if code == Code.YIELD:  # size the next call to last about CALL_SECONDS
            rate = reg[Reg.BUDGET] / max(now - t_call, 1e-6)
            reg[Reg.BUDGET] = int(min(max(rate * CALL_SECONDS, MIN_BUDGET), 1 << 20))
        stop = watch.reason()
        if stop:
            return finish("timeout", stop)
        if now > proof_at:
            proof_at = math.inf
            reason = _disconnected(space, gen, start_cell, goal_cell, watch.deadline)
            if reason:
                return finish("no_path", reason)
        if progress is not None and now >= next_report:
            progress({"expansions": stats["expansions"], "elapsed": now - t_start,
                      "f": float(fr[core.F_BEST])})
            next_report = now + PROGRESS_SECONDS


_STAT_REGISTERS = {"expansions": Reg.EXPANSIONS, "pushed": Reg.PUSHED,
                   "popped": Reg.POPPED, "stale": Reg.STALE,
                   "reopened": Reg.REOPENED, "dominated": Reg.DOMINATED,
                   "merged": Reg.MERGED}


def _copy_stats(reg: np.ndarray, stats: dict) -> None:
    for name, i in _STAT_REGISTERS.items():
        stats[name] = int(reg[i])


def _moving_free(tables: _Tables, reg: np.ndarray, gen: SuccessorGenerator) -> np.ndarray:
    """Whether each waiting successor's step misses every moving obstacle, flown
    from the parent's real time and speed (eq. 56-57)."""
    k, r = int(reg[Reg.NBUF]), int(reg[Reg.PARENT])
    buf, recs = tables.buf, tables.recs
    off, vs, step_time = buf.offset[:k], buf.v[:k], buf.step_time[:k]
    p0 = np.repeat(gen.points[recs.cell[r]][None, :], k, axis=0)
    t0 = float(recs.t[r])
    world = gen.moving_world
    assert world is not None, "the loop asks for moving tests only when obstacles move"
    return world.segments_free(p0, p0 + gen.disp[off], np.full(k, t0), t0 + step_time,
                               np.full(k, recs.v[r]), vs)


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


def _path(tables: _Tables, rec: int, space: SearchSpace) -> dict:
    """The path to record ``rec``, read back through parent records."""
    recs = tables.recs
    parent = recs.parent
    back: list[int] = []
    s = rec
    while s >= 0:
        back.append(s)
        s = int(parent[s])
    chain = np.array(back[::-1])
    i, j, k = space.unravel(recs.cell[chain])
    return {
        "t": recs.t[chain].copy(),
        "points": space.to_world(i, j, k),
        "v": recs.v[chain].copy(),
        "grid_l": recs.l[chain].astype(np.int64),
    }


def _meets_goal_speed(scenario: Scenario) -> bool:
    """Whether the start speed is an arrival speed the goal accepts (any, or goal.v)."""
    vg = scenario.goal.v
    return vg is None or math.isclose(scenario.start.v, vg, rel_tol=1e-9, abs_tol=1e-12)


def _unreachable(scenario, space, gen, heur, start_cell, goal_cell) -> str:
    """A reason the goal cannot be reached, proven at once and cheaply, or ''."""
    if not gen.points_free(np.array([goal_cell]))[0]:
        return "the goal grid point lies inside a static obstacle"
    d0 = float(heur.distance_to_goal(space.start_point))
    t_min = float(heur.time_to_go(np.array([d0]), np.array([scenario.start.v]))[0])
    if t_min > space.horizon * (1 + 1e-9):
        return (
            f"the goal is {d0:.1f} away: even the fastest speed profile needs {t_min:.1f} s,"
            f" more than the horizon of {space.horizon:g} s"
        )
    return ""


def _disconnected(space, gen, start_cell, goal_cell, deadline: float) -> str:
    """A proof that no path exists in a superset of the search graph, or ''.

    Run once a search has gone long (``PROOF_AFTER_SECONDS``): first over
    free grid points alone, then over obstacle-free segments. Each proof gives
    up (no claim, the search goes on) when the ``perf_counter`` deadline passes.
    """
    if _connected(space, gen.point_free, space.shape, start_cell, goal_cell, gen,
                  deadline) is False:
        return "the goal is not connected to the start through the free grid points"
    if _moves_connected(gen, start_cell, goal_cell, deadline) is False:
        return "the goal is not connected to the start by obstacle-free grid segments"
    return ""


def _connected(space, free_flat, shape, start_cell, goal_cell, gen,
               deadline: float = math.inf) -> bool | None:
    """Whether the goal is reachable in a superset of the search graph (None: out of time).

    Grid points are joined when both are free of static obstacles and within
    depth N_s on every axis (segments and dynamics ignored), so a False here
    proves that no path exists. Grown by separable max-filters (a cube dilation).
    """
    free = free_flat.reshape(shape)
    n = gen.di.max() if gen.di.size else 0
    reach = np.zeros(shape, dtype=bool)
    reach[np.unravel_index(start_cell, shape)] = True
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


def _moves_connected(gen: SuccessorGenerator, start_cell: int, goal_cell: int,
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
    seen[start_cell] = True
    heap = [(0.0, start_cell)]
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
