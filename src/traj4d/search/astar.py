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

The open list is a heap of *pushes*: the successors of one expansion, sorted by
f once in numpy; the heap holds each push's next entry, and superseded or
closed records are skipped when popped. This keeps per-successor Python work
to zero.

Batches: once a search has gone past ``BATCH_AFTER`` expansions, it pops up to
``MAX_BATCH`` best states and expands them in one vectorized pass, but only
states that cannot reach one another (:class:`_Batch`). Reaching Y from X over
a distance d takes a later time index, at least ``T / dt`` more of them where T
is the shortest time over d from X's speed (accelerating at a_max up to the
field's maximum speed: every step's increment m is at least its own shortest
time over dt, eq. 48-49), and costs at least ``kd * d + kt * T``; a state that
returns to its own grid point flies at least two of the shortest steps. A state
joins the batch only if no member could improve it, or be improved by it,
within those bounds. A state that could goes back on the heap for a later
batch, and the batch steps over up to ``MAX_WAITING`` such states, taking later
ones that can interact neither with its members nor with the states it stepped
over. The members' expansions cannot change one another, so expanding them
together is expanding them in turn; only the order in which their successors
join the open list differs from one state at a time, which at weight 1 changes
how many states are expanded, not the cost found (the tests hold the result to
the exhaustive search's, and batched to one at a time).
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..scenario import Scenario
from .heuristic import Heuristic
from .relaxed import relaxed_cost_to_go
from .space import SearchSpace
from .successors import SuccessorGenerator
from .table import CellTable

PROOF_AFTER_SECONDS = 1.0  # search time before the unreachability proofs run
BATCH_AFTER = 16  # expansions one state at a time before expanding in batches
MAX_BATCH = 64  # states expanded together, in one vectorized pass, once the search goes long
MAX_WAITING = 8  # states a batch steps over (they could interact with it) before it closes


@dataclass(frozen=True, slots=True)
class SearchOptions:
    """How the search runs and when it stops (termination as values, DESIGN 7)."""

    weight: float = 1.0
    dynamic_weight: tuple[float, float, float] | None = None  # (far, near, radius)
    time_limit: float | None = None  # seconds
    max_expansions: int | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.weight) and self.weight > 0):
            raise ValueError(f"weight must be a finite number > 0, got {self.weight!r}")
        if self.dynamic_weight is not None:
            far, near, radius = self.dynamic_weight
            if not all(math.isfinite(x) for x in (far, near, radius)):
                raise ValueError(f"dynamic_weight must be finite, got {self.dynamic_weight!r}")
            if far <= 0 or near <= 0 or radius < 0:
                raise ValueError(
                    "dynamic_weight needs far, near > 0 and radius >= 0,"
                    f" got {self.dynamic_weight!r}"
                )
        if self.time_limit is not None and not (self.time_limit > 0):
            raise ValueError(f"time_limit must be > 0 seconds or None, got {self.time_limit!r}")
        if self.max_expansions is not None and self.max_expansions < 1:
            raise ValueError(f"max_expansions must be >= 1 or None, got {self.max_expansions!r}")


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


class _StateStore:
    """Compact store for the states actually reached (not arrays over the 4-D grid).

    A dense int32 map from grid point to a row, allocated on first reach, and
    per row the current record of each time index; per record, 1-D growing
    arrays (append-only: a record never changes once written, but for its
    closed / superseded flags).
    """

    def __init__(self, n_cells: int, nt: int) -> None:
        self._table = CellTable(n_cells, nt + 1, -1, np.int64)
        self.rows = self._table.rows
        self._scratch: tuple[np.ndarray, np.ndarray] | None = None
        cap = 1024
        self.g = np.zeros(cap)
        self.v = np.zeros(cap)
        self.t = np.zeros(cap)
        self.heading = np.zeros(cap, dtype=np.int64)  # offset index of the arriving step
        self.parent = np.zeros(cap, dtype=np.int64)
        self.cell = np.zeros(cap, dtype=np.int64)
        self.l = np.zeros(cap, dtype=np.int64)
        self.closed = np.zeros(cap, dtype=bool)
        self.superseded = np.zeros(cap, dtype=bool)  # a better arrival replaced this record
        self.unit_weight = np.zeros(cap, dtype=bool)  # pushed with weight <= 1: may be batched
        self.n = 0

    @property
    def slots(self) -> np.ndarray:
        """(rows, nt + 1): the current record of each (grid point, time index), or -1."""
        return self._table.data

    def scratch(self) -> tuple[np.ndarray, np.ndarray]:
        """A float and an int array shaped like ``slots``, for scatter tricks (contents
        arbitrary)."""
        if self._scratch is None or self._scratch[0].shape[0] < self.slots.shape[0]:
            self._scratch = (np.empty(self.slots.shape), np.empty(self.slots.shape, np.int64))
        return self._scratch

    def allocate(self, k: int) -> np.ndarray:
        while self.n + k > self.g.size:
            for name in ("g", "v", "t", "heading", "parent", "cell", "l", "closed", "superseded",
                         "unit_weight"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.zeros_like(a)]))
        out = np.arange(self.n, self.n + k)
        self.n += k
        return out


def plan_search(
    scenario: Scenario,
    options: SearchOptions | None = None,
    *,
    progress: Callable[[dict], None] | None = None,
) -> SearchOutcome:
    """Run the A* search of the paper on ``scenario``."""
    opts = options or SearchOptions(weight=scenario.search.weight)
    clock = time.perf_counter
    t_start = clock()
    space = SearchSpace.from_scenario(scenario)
    gen = SuccessorGenerator(scenario, space)
    veh = scenario.vehicle
    kd, kt = scenario.cost.kd, scenario.cost.kt
    # PAPER-NOTES 12: the heuristic flies at the highest speed any state can hold.
    # Successor speeds are clipped to v_max read at grid points, so the maximum
    # over the grid bounds every speed the search can produce.
    if veh.v_max.is_constant:
        v_bound = float(veh.v_max.constant)
    else:
        pts = space.all_points()
        v_bound = float(np.max(veh.v_max.value(pts[:, 0], pts[:, 1], pts[:, 2])))
    heur = Heuristic(
        kd=kd,
        kt=kt,
        v_max=v_bound,
        a_max=veh.a_max,
        a_min=veh.a_min,
        goal=space.goal_point[0] if space.goal_point.ndim == 2 else space.goal_point,
        goal_speed=scenario.goal.v,
        arrival_cap=_arrival_cap(veh, gen),
    )
    dyn = opts.dynamic_weight

    def weights(d: np.ndarray) -> np.ndarray | float:
        if dyn is None:
            return opts.weight
        far, near, radius = dyn
        return np.where(d > radius, far, near)

    stats = {"expansions": 0, "pushed": 0, "popped": 0, "stale": 0, "reopened": 0,
             "dominated": 0, "cells_cached": 0}
    start_cell = int(space.cell_id(*space.start_index))
    goal_cell = gen.goal_cell

    def finish(status: str, message: str, **extra) -> SearchOutcome:
        stats["cells_cached"] = gen.cells_cached
        stats["seconds"] = clock() - t_start
        return SearchOutcome(status=status, message=message, stats=stats, **extra)

    # cheap proofs of unreachability before any search
    reason = _unreachable(scenario, space, gen, heur, start_cell, goal_cell)
    if reason:
        return finish("no_path", reason)
    deadline = t_start + opts.time_limit if opts.time_limit is not None else math.inf
    # the obstacle-aware bound of relaxed.py, for states pushed with weight 1 (or
    # below), where a better bound changes only how fast the optimum is found;
    # weighted states keep eq. 60-79 as their guide, as in the paper
    relaxed = None
    if min(dyn[:2] if dyn is not None else (opts.weight,)) <= 1:
        relaxed = relaxed_cost_to_go(scenario, space, gen, deadline=deadline)
        if relaxed is None:
            return finish("timeout", f"stopped by the time limit ({opts.time_limit:g} s)")
        if not np.isfinite(relaxed[start_cell]):
            return finish("no_path", "the goal is not connected to the start through"
                                     " the free grid points")

    store = _StateStore(space.n_cells, space.nt)
    s0 = store.allocate(1)[0]
    store.slots[store.rows(np.array([start_cell]))[0], 0] = s0
    store.g[s0], store.v[s0], store.t[s0] = 0.0, scenario.start.v, 0.0
    store.heading[s0], store.parent[s0], store.cell[s0], store.l[s0] = -1, -1, start_cell, 0

    heap: list = []
    # per push: (f sorted, records, first insertion number); with a stable sort, an
    # entry's insertion number is the first one plus its position
    pushes: list = []
    d0 = heur.distance_to_goal(space.start_point)
    f0 = float(heur.cost_from_distance(np.array([d0]), np.array([scenario.start.v]))[0])
    if relaxed is not None and float(np.max(weights(np.array([d0])))) <= 1:
        f0 = max(f0, float(relaxed[start_cell]))
    pushes.append(([f0], [s0], 0))
    heapq.heappush(heap, (f0, 0, 0, 0))
    seq = 1
    max_exp = opts.max_expansions if opts.max_expansions is not None else math.inf
    next_report = t_start + 1.0
    proof_at = t_start + PROOF_AFTER_SECONDS
    moving = gen.moving_world
    closed = store.closed
    # weighted states are expanded one at a time: which states a weighted search
    # expands depends on the order, and a batch would expand states the greedy order
    # never reaches. Only states pushed with weight <= 1 (A*) are batched.
    dominance: dict | None = {} if gen.moving_world is None else None
    batch = _Batch(kd, kt, v_bound, veh.a_max, space.dt, float(gen.length.min()))
    plane = space.shape[1] * space.shape[2]
    nk = space.shape[2]

    while heap:
        # -- pop a batch of the best open states (one, until the search goes long)
        size = 1 if stats["expansions"] < BATCH_AFTER else MAX_BATCH
        size = int(min(size, max_exp - stats["expansions"]))
        picked: list[int] = []
        waiting: list[tuple] = []
        batch.clear()
        f_best = math.inf
        while heap and len(picked) < max(size, 1):
            f, sq, b, pos = heapq.heappop(heap)
            fl, sl, base = pushes[b]
            if pos + 1 < len(fl):
                heapq.heappush(heap, (fl[pos + 1], base + pos + 1, b, pos + 1))
            else:
                pushes[b] = None  # free the finished push
            slot = sl[pos]
            stats["popped"] += 1
            if closed[slot] or store.superseded[slot]:
                stats["stale"] += 1
                continue
            if store.cell[slot] == goal_cell:  # PAPER-NOTES 11: goal test on pop, at any l
                if not picked:
                    return finish("ok", "", **_path(store, slot, space, gen))
                # the goal is not the best open state yet: back on the heap
                pushes.append(([f], [slot], sq))
                heapq.heappush(heap, (f, sq, len(pushes) - 1, 0))
                break
            if size < 1:
                return finish("timeout", f"stopped by the expansion limit ({int(max_exp)})")
            g = float(store.g[slot])
            li = int(store.l[slot])
            ci, rem = divmod(int(store.cell[slot]), plane)
            here = (ci * space.dl, (rem // nk) * space.dd, (rem % nk) * space.dh)
            vi = float(store.v[slot])
            if picked and (not store.unit_weight[slot] or batch.could_interact(here, g, li, vi)):
                # it could improve a state of the batch or be improved by one: not together.
                # It waits for the next batch; the states after it may still join this
                # one, but only if they cannot interact with it either
                waiting.append((f, sq, slot))
                if not store.unit_weight[slot] or len(waiting) >= MAX_WAITING:
                    break
                batch.add(here, g, li, vi)
                continue
            if dominance is not None and store.unit_weight[slot]:
                key = (int(store.cell[slot]), int(store.heading[slot]), vi)
                ti = float(store.t[slot])
                earlier = dominance.setdefault(key, [])
                if any(l1 < li and t1 <= ti and g1 <= g for l1, t1, g1 in earlier):
                    closed[slot] = True  # an expanded arrival flies all it can, sooner
                    stats["dominated"] += 1
                    continue
                earlier.append((li, ti, g))
            batch.add(here, g, li, vi)
            closed[slot] = True
            picked.append(slot)
            f_best = min(f_best, f)
            if not store.unit_weight[slot]:
                break
        for f_w, sq_w, slot_w in waiting:  # back on the heap, in their places
            pushes.append(([f_w], [slot_w], sq_w))
            heapq.heappush(heap, (f_w, sq_w, len(pushes) - 1, 0))
        if not picked:
            continue
        now = clock()
        if now > deadline:
            return finish("timeout", f"stopped by the time limit ({opts.time_limit:g} s)")
        if now > proof_at:
            proof_at = math.inf
            reason = _disconnected(space, gen, start_cell, goal_cell)
            if reason:
                return finish("no_path", reason)
        if progress is not None and now >= next_report:
            progress({"expansions": stats["expansions"], "elapsed": now - t_start, "f": f_best})
            next_report = now + 1.0
        stats["expansions"] += len(picked)
        par = np.array(picked, dtype=np.int64)
        p_cell, p_t, p_v = store.cell[par], store.t[par], store.v[par]
        succ = gen.expand_many(p_cell, store.l[par], p_v, store.heading[par], p_t)
        if len(succ) == 0:
            continue
        target = succ.target
        g_new = store.g[par][succ.parent] + kd * succ.step_length + kt * succ.step_time  # eq. 59
        rows = store.rows(target)
        existing = store.slots[rows, succ.l]
        seen = existing >= 0
        ex = np.where(seen, existing, 0)
        g_old = store.g[ex]
        margin = 1e-9 * np.abs(g_new)
        better = ~seen | (g_new < g_old - margin)
        better |= seen & (np.abs(g_new - g_old) <= margin) & (succ.v > store.v[ex] + 1e-12)
        if relaxed is not None:  # the goal cannot be reached from there: no arrival
            dead = ~np.isfinite(relaxed[target])
            if dyn is not None:
                dead &= weights(succ.goal_distance) <= 1
            better &= ~dead
        sel = np.flatnonzero(better)
        if sel.size == 0:
            continue
        if len(picked) > 1:  # the same state reached from two parents: keep the better
            sel = _best_per_state(store, rows, succ.l, g_new, succ.v, sel)
        parent = succ.parent[sel]
        t0 = p_t[parent]
        if moving is not None:
            p0 = gen.points[p_cell[parent]]
            p1 = p0 + gen.disp[succ.offset[sel]]
            free = moving.segments_free(
                p0, p1, t0, t0 + succ.step_time[sel], p_v[parent], succ.v[sel]
            )
            sel, parent, t0 = sel[free], parent[free], t0[free]
            if sel.size == 0:
                continue
        # every arrival is a new, immutable record: descendants of a replaced arrival
        # keep pointing at the record they were computed from, so any path read back
        # through parent records is exactly the path that was costed and checked
        old = existing[sel]
        replaced = old[old >= 0]
        if replaced.size:
            stats["reopened"] += int(np.count_nonzero(closed[replaced]))
            store.superseded[replaced] = True
        slots = store.allocate(sel.size)
        closed = store.closed
        store.slots[rows[sel], succ.l[sel]] = slots
        g_s = g_new[sel]
        v_s = succ.v[sel]
        store.g[slots] = g_s
        store.v[slots] = v_s
        store.t[slots] = t0 + succ.step_time[sel]
        store.heading[slots] = succ.offset[sel]
        store.parent[slots] = par[parent]
        store.cell[slots] = target[sel]
        store.l[slots] = succ.l[sel]
        d = succ.goal_distance[sel]
        w = weights(d)
        store.unit_weight[slots] = w <= 1
        h_s = heur.cost_from_distance(d, v_s)
        if relaxed is not None:
            h_s = np.where(w <= 1, np.maximum(h_s, relaxed[target[sel]]), h_s)
        f_s = g_s + w * h_s  # eq. 54
        order = np.argsort(f_s, kind="stable")
        # ties between equal f: the stable sort keeps insertion order within a push,
        # and later pushes get larger numbers
        pushes.append((f_s[order].tolist(), slots[order].tolist(), seq))
        heapq.heappush(heap, (float(f_s[order[0]]), seq, len(pushes) - 1, 0))
        seq += sel.size
        stats["pushed"] += int(sel.size)
    return finish("no_path", "the search space holds no feasible trajectory (search exhausted)")


class _Batch:
    """The states of one batch, and whether another could interact with them.

    Two states interact when one could improve the other: the later one (by time
    index) is reachable from the earlier one, and their past costs differ by at
    least the cheapest way there. Both are bounded from below (module docstring):
    over a distance d from speed v, the time is at least ``T(d, v)``, the fastest
    profile accelerating at a_max up to ``v_bound`` (eq. 61-63); the time index
    grows by at least ``T / dt`` and at least one per step; the cost is at least
    ``kd * d + kt * T``. A state back at its own grid point has flown out and
    back: two steps, at least twice the shortest step.
    """

    SLACK = 1e-6  # relative: the successor rule rounds increments with a 1e-9 tolerance

    def __init__(self, kd: float, kt: float, v_bound: float, a_max: float, dt: float,
                 min_step: float) -> None:
        self.kd, self.kt, self.v_bound, self.a_max, self.dt = kd, kt, v_bound, a_max, dt
        self.loop = 2.0 * min_step * (1 - self.SLACK)
        self.members: list[tuple] = []

    def clear(self) -> None:
        self.members = []

    def add(self, here: tuple, g: float, l: int, v: float) -> None:
        v = min(v, self.v_bound)  # speeds never exceed it (clipped to v_max at grid points)
        self.members.append((*here, g, l, v, self._crest(v)))

    def _crest(self, v: float) -> float:
        """Distance at which the fastest profile from ``v`` reaches v_bound (eq. 61)."""
        return (self.v_bound ** 2 - v * v) / (2 * self.a_max)

    def could_interact(self, here: tuple, g: float, l: int, v: float) -> bool:
        # scalar Python: a batch holds at most MAX_BATCH states, and most pairs fail one
        # of the cheap necessary conditions first (no square root): a later time index,
        # a cheaper earlier state, within v_bound's reach, a cost gap of at least
        # (kd + kt / v_bound) * distance; then the fastest time of eq. 61-63
        x, y, h = here
        slack = 1 + self.SLACK
        vb, a, dt, kd, kt = self.v_bound, self.a_max, self.dt, self.kd, self.kt
        reach = dt * vb * slack  # the farthest one time index can go
        per_length = (kd + kt / vb) ** 2  # cost per length, squared
        v = min(v, vb)
        own_crest = self._crest(v)
        for mx, my, mh, mg, ml, mv, m_crest in self.members:
            if ml < l:
                steps, gap, v0, crest = l - ml, g - mg, mv, m_crest
            elif ml > l:
                steps, gap, v0, crest = ml - l, mg - g, v, own_crest
            else:
                continue  # the time index grows with every step
            if gap <= 0.0:
                continue  # the earlier state is no cheaper: it cannot improve the later one
            d2 = (x - mx) ** 2 + (y - my) ** 2 + (h - mh) ** 2
            if d2 > (steps * reach) ** 2 or gap * gap * slack * slack < per_length * d2:
                continue
            if d2 == 0.0:  # the same grid point: out and back
                if steps < 2:
                    continue
                dist = self.loop
            else:
                dist = math.sqrt(d2)
            if dist < crest:
                t_min = (math.sqrt(v0 * v0 + 2 * a * dist) - v0) / a
            else:
                t_min = (vb - v0) / a + (dist - crest) / vb
            if steps * dt * slack >= t_min and gap * slack >= kd * dist + kt * t_min:
                return True
        return False


def _best_per_state(store: _StateStore, rows, l, g, v, sel) -> np.ndarray:
    """The members of ``sel`` that are the best arrival (lowest g, then highest v)
    at their state (row, l) among ``sel``, in ``sel``'s order; of exact ties, the first.

    Scatter-reduces into flat scratch arrays shaped like the state slots (no sorting).
    """
    best, first = (a.reshape(-1) for a in store.scratch())
    key = rows[sel] * store.slots.shape[1] + l[sel]
    gs, vs = g[sel], v[sel]
    best[key] = np.inf
    np.minimum.at(best, key, gs)
    idx = np.flatnonzero(gs <= best[key])  # the lowest past cost at its state
    key = key[idx]
    best[key] = -np.inf
    np.maximum.at(best, key, vs[idx])
    up = vs[idx] >= best[key]  # of those, the highest speed
    idx, key = idx[up], key[up]
    first[key[::-1]] = idx[::-1]  # written last to first: the first one stays
    return sel[idx[first[key] == idx]]


def _arrival_cap(vehicle, gen: SuccessorGenerator) -> float | None:
    """v_max at the goal grid point, where arrivals are clipped (None when constant)."""
    if vehicle.v_max.is_constant:
        return None
    x, y, h = (np.array([c]) for c in np.ravel(gen.goal_point))
    return float(vehicle.v_max.value(x, y, h)[0])


def _path(store: _StateStore, slot: int, space: SearchSpace, gen: SuccessorGenerator) -> dict:
    chain = []
    s = slot
    while s >= 0:
        chain.append(s)
        s = int(store.parent[s])
    chain.reverse()
    chain = np.array(chain)
    i, j, k = space.unravel(store.cell[chain])
    return {
        "t": store.t[chain].copy(),
        "points": space.to_world(i, j, k),
        "v": store.v[chain].copy(),
        "grid_l": store.l[chain].copy(),
    }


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


def _disconnected(space, gen, start_cell, goal_cell) -> str:
    """A proof that no path exists in a superset of the search graph, or ''.

    Run once a search has gone long (``PROOF_AFTER_SECONDS``): first over
    free grid points alone, then over obstacle-free segments.
    """
    if not _connected(space, gen.point_free, space.shape, start_cell, goal_cell, gen):
        return "the goal is not connected to the start through the free grid points"
    if not _moves_connected(gen, start_cell, goal_cell):
        return "the goal is not connected to the start by obstacle-free grid segments"
    return ""


def _connected(space, free_flat, shape, start_cell, goal_cell, gen) -> bool:
    """Whether the goal is reachable in a superset of the search graph.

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


def _moves_connected(gen: SuccessorGenerator, start_cell: int, goal_cell: int) -> bool:
    """Whether the goal is reachable through obstacle-free static segments.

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
    while heap:
        _, cell = heapq.heappop(heap)
        if cell == goal_cell:
            return True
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
