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
budget, and gives up (no claim) when either ends it.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np
from numba import njit, typed, types

from ..options import Stopwatch
from .core import Limit, Moves, allocate, prepare, state_successors

if TYPE_CHECKING:
    from .astar import Search, SearchOptions, SearchOutcome

#: the most (grid point x offset) entries of a bound table (float64 each)
MAX_TABLE = 20_000_000
BUDGET = 20_000  # expansions between two looks at the clock
INITIAL_RECORDS = 1 << 16
#: relative shading of the step bounds against rounding, and the slack on the
#: horizon beyond the rule's own tolerances (core.TOL): pruning less is sound
SHADE, HORIZON_SLACK = 1e-6, 1e-4

# outcomes of one call of _run
GOAL, EXHAUSTED, YIELD, FULL = 0, 1, 2, 3
LIMIT, STOPPED = 4, 5  # of _search: the expansion limit, the clock or the memory budget
# registers of _run
NREC, HEAP, SEQ, EXPANSIONS, RESULT, PRUNED, DOMINATED = range(7)


def settle(setup: Search, opts: SearchOptions, watch: Stopwatch,
           stats: dict) -> SearchOutcome | None:
    """The complete, bounded search of ``setup`` (an ``astar.Search``) with ``opts``
    (``astar.SearchOptions``: its weights, its expansion limit): a ``SearchOutcome``
    (``ok`` with its path, or ``no_path`` with its proof), or None when it cannot
    settle the question (the grid too large for the tables, a limit ended it first,
    or it found a path through the static world only). ``stats``: the earlier
    search's, added to."""
    from .astar import _NO_PROOF, SearchOutcome  # noqa: F811 (the search this one completes)

    space, gen, scenario = setup.space, setup.gen, setup.scenario
    n_off = gen.heading.size
    n_states = space.n_cells * (n_off + 1)
    # two tables of float64, and the Dijkstra's heap and positions (int64) beside one
    if n_states > MAX_TABLE or watch.memory_reason(32 * n_states):
        return None
    clock = time.perf_counter
    t0 = clock()
    if not _all_static(gen, watch.deadline):
        return None
    veh, cost = scenario.vehicle, scenario.cost
    v_field = gen.vmax_at if gen.vmax_at is not None else np.array([gen.vmax_const], float)
    v_top = max(float(np.max(v_field)), float(scenario.start.v), float(scenario.goal.v or 0.0))
    climb_time = np.maximum(gen.dh_abs - SHADE * (1 + gen.dh_abs), 0.0) / veh.climb_rate_max
    step_time = np.maximum(gen.length / v_top, climb_time) * (1 - SHADE)
    step_cost = (cost.kd * gen.length + cost.kt * step_time) * (1 - SHADE)
    rows, data = gen.static_table.row_of_cell, gen.static_table.data
    rev_ptr, rev_idx = _reverse_windows(gen)
    tables = []
    for weight in (step_time, step_cost):
        args = (weight, rows, data, gen.cell_step, rev_ptr, rev_idx, space.n_cells,
                gen.goal_cell)
        watch.pause(prepare(_to_goal, args))
        tables.append(_to_goal(*args))
    time_to_go, cost_to_go = tables
    start = int(space.cell_id(*space.start_index))
    if opts.dynamic_weight is None:
        weight_at = np.full(space.n_cells, float(opts.weight))
    else:
        far, near, radius = opts.dynamic_weight
        weight_at = np.where(gen.goal_distance_at > radius, float(far), float(near))
    budget = math.inf
    if opts.max_expansions is not None:
        budget = opts.max_expansions - stats.get("expansions", 0)
    horizon = float(space.horizon)
    cut = horizon * (1 + HORIZON_SLACK) + HORIZON_SLACK
    code, recs, reg = _search(gen, start, float(scenario.start.v), cost.kd, cost.kt,
                              time_to_go, cost_to_go, weight_at, cut, watch, budget)
    stats["merged_pass_expansions"] = stats.get("expansions", 0)
    stats["expansions"] = int(reg[EXPANSIONS])
    stats["pruned_by_horizon"] = int(reg[PRUNED])
    stats["seconds"] = stats.get("seconds", 0.0) + clock() - t0
    if code == LIMIT:
        return SearchOutcome("timeout", f"{_NO_PROOF} the search keeping every arrival then"
                             f" stopped by the expansion limit ({opts.max_expansions})",
                             stats=stats)
    if code not in (GOAL, EXHAUSTED):
        return None  # stopped by the clock or the memory budget: the caller says which
    if code == GOAL:
        if gen.moving_world is not None:
            return None  # a path through the static world: the moving obstacles may bar it
        return SearchOutcome("ok", "", stats=stats, **_path(recs, int(reg[RESULT]), space))
    return SearchOutcome("no_path", (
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
    follow), as ``rev_idx[rev_ptr[o]:rev_ptr[o + 1]]``."""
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


@njit(cache=True)
def _to_goal(weight, rows, data, cell_step, rev_ptr, rev_idx, n_cells, goal_cell):
    """Least sum of ``weight[o]`` over the steps o of a path from (grid point c, arrived
    by offset o) to the goal grid point, ``out[c, o]`` (inf: none); column n_off is
    the start's "no heading yet". Dijkstra backward from the goal, an indexed heap."""
    n_off = weight.size
    width = n_off + 1
    n_states = n_cells * width
    dist = np.full(n_states, np.inf)  # by state c * width + o
    pos = np.full(n_states, -1, np.int64)  # heap position, -1 not in it, -2 done
    heap = np.empty(n_states, np.int64)
    n = 0
    for o in range(width):
        s = goal_cell * width + o
        dist[s] = 0.0
        heap[n] = s
        pos[s] = n
        n += 1
    while n > 0:
        s = heap[0]
        n -= 1
        pos[s] = -2
        if n > 0:
            heap[0] = heap[n]
            pos[heap[0]] = 0
            _down(heap, pos, dist, n, 0)
        c, o = s // width, s % width
        if o == n_off:
            continue  # no step arrives without a heading
        h = dist[s] + weight[o]
        p = c - cell_step[o]
        if p < 0 or p >= n_cells or rows[p] < 0 or data[rows[p], o] != 1:
            continue  # no static move from p by o (it checks p + o is in the grid)
        for q in range(rev_ptr[o], rev_ptr[o + 1] + 1):
            o2 = rev_idx[q] if q < rev_ptr[o + 1] else n_off  # and from the start
            s2 = p * width + o2
            if pos[s2] == -2 or h >= dist[s2]:
                continue
            dist[s2] = h
            if pos[s2] == -1:
                heap[n] = s2
                pos[s2] = n
                n += 1
            _up(heap, pos, dist, pos[s2])
    return dist.reshape((n_cells, width))


@njit(cache=True)
def _up(heap, pos, key, i):
    while i > 0:
        up = (i - 1) >> 1
        if key[heap[i]] >= key[heap[up]]:
            break
        heap[i], heap[up] = heap[up], heap[i]
        pos[heap[i]], pos[heap[up]] = i, up
        i = up


@njit(cache=True)
def _down(heap, pos, key, n, i):
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        if a + 1 < n and key[heap[a + 1]] < key[heap[a]]:
            a += 1
        if key[heap[a]] >= key[heap[i]]:
            break
        heap[i], heap[a] = heap[a], heap[i]
        pos[heap[i]], pos[heap[a]] = i, a
        i = a


def _search(gen, start: int, v0: float, kd: float, kt: float, time_to_go, cost_to_go,
            weight_at, cut: float, watch: Stopwatch, most: float = math.inf):
    """Run :func:`_run` to its end: (code, records, registers), the code GOAL or
    EXHAUSTED, or LIMIT (``most`` expansions) or STOPPED (the clock, the memory budget)
    when they end it first."""
    cap = INITIAL_RECORDS
    recs = _records(cap)
    recs[1][0], recs[3][0], recs[4][0], recs[5][0] = v0, start, -1, -1  # v, cell, heading, parent
    heap: tuple[np.ndarray, ...] = (np.zeros(cap), np.zeros(cap, np.int64),
                                    np.zeros(cap, np.int64))  # f, seq, record
    reg = np.zeros(7, np.int64)
    reg[NREC], reg[HEAP], reg[SEQ] = 1, 1, 1
    dom = typed.Dict.empty(types.Tuple((types.int64, types.int64, types.float64)), types.int64)
    out = allocate(Moves, gen.max_successors(), filled=False)
    st = gen.static_table
    rest = (dom, st.row_of_cell, st.data, gen.win_ptr, gen.win_idx, gen.rule, gen.limits,
            time_to_go, cost_to_go, np.asarray(weight_at, float), kd, kt, cut, out)
    while True:
        budget = int(min(BUDGET, most - reg[EXPANSIONS]))
        if budget <= 0:
            return LIMIT, recs, reg
        args = (reg, *recs, *heap, *rest, budget)
        watch.pause(prepare(_run, args))
        code = _run(*args)
        if code in (GOAL, EXHAUSTED):
            return code, recs, reg
        if watch.reason():
            return STOPPED, recs, reg
        if code == FULL:
            more = 2 * cap
            per_record = sum(a.itemsize for a in recs) + sum(a.itemsize for a in heap)
            if watch.memory_reason(per_record * more):
                return STOPPED, recs, reg
            recs = tuple(_grown(a, more) for a in recs)
            heap = tuple(_grown(a, more) for a in heap)
            cap = more


def _records(cap: int) -> tuple:
    """g, v, t, cell, heading, parent, l, dom_next: one entry per arrival."""
    return (*(np.zeros(cap) for _ in range(3)), *(np.zeros(cap, np.int64) for _ in range(5)))


def _grown(a: np.ndarray, size: int) -> np.ndarray:
    b = np.empty(size, a.dtype)
    b[:a.size] = a
    return b


def _path(recs: tuple, rec: int, space) -> dict:
    """The path to record ``rec``, read back through parent records."""
    _, v, t, cell, _, parent, l, _ = recs
    back = []
    while rec >= 0:
        back.append(rec)
        rec = int(parent[rec])
    chain = np.array(back[::-1])
    return {"t": t[chain].copy(), "points": space.to_world(*space.unravel(cell[chain])),
            "v": v[chain].copy(), "grid_l": l[chain].astype(np.int64)}


@njit(cache=True)
def _run(reg, g, v, t, cell, heading, parent, l, dom_next, heap_f, heap_s, heap_r, dom,
         st_row, st_data, win_ptr, win_idx, rule, limits, time_to_go, cost_to_go, weight_at,
         kd, kt, cut, out, budget):
    """Expand up to ``budget`` arrivals of the bounded complete search (module
    docstring); return GOAL (``reg[RESULT]``), EXHAUSTED, YIELD or FULL (grow)."""
    goal_cell = int(limits[Limit.GOAL])
    length = rule.length
    done = 0
    while True:
        if reg[HEAP] == 0:
            return EXHAUSTED
        if done >= budget:
            return YIELD
        if reg[NREC] + out.offset.size > g.size:
            return FULL
        r = heap_r[0]
        reg[HEAP] = _heap_pop(heap_f, heap_s, heap_r, reg[HEAP])
        c = cell[r]
        if c == goal_cell and r != 0:
            reg[RESULT] = r
            return GOAL
        if _dominated(dom, dom_next, l, t, g, c, heading[r], v[r], l[r], t[r], g[r]):
            reg[DOMINATED] += 1
            continue
        key = (c, heading[r], v[r])
        dom_next[r] = dom[key] if key in dom else -1
        dom[key] = r
        done += 1
        reg[EXPANSIONS] += 1
        came = heading[r]
        w = came if came >= 0 else win_ptr.size - 2
        offs = win_idx[win_ptr[w]:win_ptr[w + 1]]
        n = state_successors(c, l[r], v[r], came, t[r], offs, st_data[st_row[c]], rule, limits,
                             out, 0)
        for i in range(n):
            tg, o, vs, ls = out.target[i], out.offset[i], out.v[i], out.l[i]
            tt = t[r] + out.step_time[i]
            if not tt + time_to_go[tg, o] <= cut:
                reg[PRUNED] += 1
                continue
            gg = g[r] + kd * length[o] + kt * out.step_time[i]
            if _dominated(dom, dom_next, l, t, g, tg, o, vs, ls, tt, gg):
                reg[DOMINATED] += 1
                continue
            s = reg[NREC]
            g[s], v[s], t[s], cell[s], heading[s], parent[s], l[s] = gg, vs, tt, tg, o, r, ls
            dom_next[s] = -1
            reg[NREC] = s + 1
            f = gg + weight_at[tg] * cost_to_go[tg, o]
            reg[HEAP] = _heap_push(heap_f, heap_s, heap_r, reg[HEAP], f, reg[SEQ], s)
            reg[SEQ] += 1


@njit(cache=True)
def _dominated(dom, dom_next, l, t, g, c, o, vs, ls, ts, gs):
    """Whether an expanded arrival at grid point ``c`` with the same arriving offset and
    speed, an earlier or equal time index, real time and past cost flies all this one
    can (the dominance rule of ``astar.py``, in a static world)."""
    key = (c, o, vs)
    e = dom[key] if key in dom else -1
    while e >= 0:
        if l[e] <= ls and t[e] <= ts and g[e] <= gs:
            return True
        e = dom_next[e]
    return False


@njit(cache=True)
def _heap_less(hf, hs, i, j):
    return hf[i] < hf[j] or (hf[i] == hf[j] and hs[i] < hs[j])


@njit(cache=True)
def _heap_swap(hf, hs, hr, i, j):
    hf[i], hf[j] = hf[j], hf[i]
    hs[i], hs[j] = hs[j], hs[i]
    hr[i], hr[j] = hr[j], hr[i]


@njit(cache=True)
def _heap_push(hf, hs, hr, n, f, seq, rec):
    """Push (f, seq, rec) on the heap of ``n`` entries ordered by (f, seq); the new size."""
    hf[n], hs[n], hr[n] = f, seq, rec
    i = n
    while i > 0:
        up = (i - 1) >> 1
        if not _heap_less(hf, hs, i, up):
            break
        _heap_swap(hf, hs, hr, i, up)
        i = up
    return n + 1


@njit(cache=True)
def _heap_pop(hf, hs, hr, n):
    """Drop the top of the heap of ``n`` entries; the new size."""
    n -= 1
    hf[0], hs[0], hr[0] = hf[n], hs[n], hr[n]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        if a + 1 < n and _heap_less(hf, hs, a + 1, a):
            a += 1
        if not _heap_less(hf, hs, a, i):
            break
        _heap_swap(hf, hs, hr, i, a)
        i = a
    return n
