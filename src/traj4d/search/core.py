"""The search's compiled code: the A* loop of ``astar.py``, the successor rule, the heuristic.

Every ``@njit`` function of the search lives in this one file, with every
constant and structure they read. numba keys a cached function on the file it
is defined in (its modification time and size) and freezes the globals it
reads into the machine code, so a cached loop that had compiled into it a rule
or a constant from another file would load as current after an edit of that
file. With the compiled code in one file, an edit anywhere in it retires the
whole cache, and numba's own invalidation is all that is needed
(``tests/search/test_core.py`` holds the search to that). The Python around the kernels
(``successors.py``, ``heuristic.py``, ``astar.py``) imports them from here.

The protocol between ``astar.py`` and the loop is named here once: the return
codes (:class:`Code`), the registers (:class:`Reg`), the search's numbers
(:class:`Par`), the rule's numbers (:class:`Limit`), and the layout of every
table (a ``NamedTuple`` per table whose fields carry their dtype and fill,
:func:`allocate`). numba compiles ``IntEnum`` members as constants and reads
a ``NamedTuple`` of arrays field by field, so the names cost nothing at run time.

``astar.py`` owns the search (what a state is, the heuristics, the statuses,
the proofs, the time limit); :func:`run` is its inner loop, in numba, because a
loop in Python with numpy calls per state costs several hundred microseconds of
call overhead per expansion, far more than the arithmetic. The loop returns to
Python whenever it needs something only Python has:

* ``NEED_STATIC``: the static move status of the next state's turn window is
  not known yet. The loop asks for it, and for up to ``reg[Reg.PREFETCH]``
  unknown windows of the states next in line (the next ``PER_RUN`` entries of
  the runs at the top of the heap array: a prefetch that only fills a cache),
  without popping anything; ``astar.py`` runs the exact segment tests and
  calls again.
* ``NEED_MOVING``: the candidate successors of the state just expanded wait
  for the moving-obstacle test (``Buffer.free``), which runs in Python.
* ``GROW``: a table is full; ``astar.py`` doubles it and calls again.
* ``YIELD``: ``budget`` expansions are done; the caller checks its clock.
* ``GOAL``, ``EXHAUSTED``: the search ends. ``LIMIT``: the expansion limit is
  reached; the next state stays on the heap, so a call with a higher limit goes on.

Every return leaves the search in a state from which a call resumes it
exactly: the loop keeps its position in ``reg`` (the phase, the state whose
successors wait, the buffer length), so the sequence of states expanded does
not depend on where it returned.

The open list is ordered by (f, insertion number); a state's successors get
their numbers in the order of a stable sort by f, so ties go to insertion
order, as in networkx's A*. It is stored as *runs*: each expansion's pushed
successors, sorted by f once, form one run, and a binary heap holds each
unfinished run's next entry (f, number, run). Popping takes a run's head and
puts its next entry in its place. The order of pops is exactly that of a heap
of every pushed entry, but the heap holds one entry per expansion rather than
one per successor, so it stays in cache.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from enum import IntEnum
from typing import Annotated, Any, NamedTuple, TypeVar, get_type_hints

import numba
import numpy as np
from numba import njit

MAX_EXPANSIONS = 2**62  # no expansion limit (the counters are int64)
TOL = 1e-9  # relative and absolute slack of the successor rule's comparisons


class Code(IntEnum):
    """What :func:`run` returns (module docstring)."""

    GOAL = 0
    EXHAUSTED = 1
    NEED_STATIC = 2
    NEED_MOVING = 3
    GROW = 4
    YIELD = 5
    LIMIT = 6
    BOUND = 7  # the least f on the open list reached ``Par.INCUMBENT`` (a unit-weight search)


class Reg(IntEnum):
    """The integer registers ``reg`` of :func:`run`: counters, sizes, its position."""

    NREC = 0  # records written
    HEAP = 1  # heap entries
    SEQ = 2  # insertion numbers handed out
    EXPANSIONS = 3
    PUSHED = 4
    POPPED = 5
    STALE = 6  # popped closed or superseded
    REOPENED = 7
    DOMINATED = 8
    PHASE = 9  # IDLE, AWAIT_MOVING or READY
    PARENT = 10  # the record whose successors wait in the buffer
    NBUF = 11  # successors waiting in the buffer
    RESULT = 12  # the goal record, on GOAL
    NROWS = 13  # rows of ``Store.slots`` handed out
    NREQ = 14  # requests written, on NEED_STATIC
    BUDGET = 15  # expansions per call
    MAX_EXP = 16  # the expansion limit
    PREFETCH = 17  # most requests per NEED_STATIC
    NRUNS = 18  # runs written
    MERGED = 19  # arrivals eq. 59 dropped (refused, or superseding one not yet expanded)
    PRUNED = 20  # successors (or offsets, _hopeful_offsets) a proof keeping every arrival
    # never records: g + h >= incumbent
    DOM_KEYS = 21  # entries of ``Store.dom_table`` in use


N_REG = len(Reg)
# the float registers ``fr``
F_BEST = 0  # the f of the last state expanded
F_DROPPED = 1  # the least g + h of an arrival eq. 59 dropped unexpanded (with Par.BOUND)
F_PROVEN = 2  # a proven lower bound on the optimum (with Par.BOUND, at weights <= 1)
N_FREG = 3


class Par(IntEnum):
    """The search's numbers ``par`` (float64) of :func:`run`."""

    KD = 0
    KT = 1
    W_FAR = 2  # eq. 54's weight beyond RADIUS of the goal
    W_NEAR = 3  # and within
    RADIUS = 4
    RELAXED = 5  # > 0: the relaxed bound is in use for unit-weight states
    DOMINANCE = 6  # > 0: the dominance rule is on (static worlds)
    MOVING = 7  # > 0: successors wait for the moving-obstacle test
    MERGE = 8  # > 0: eq. 59 keeps one arrival per (grid point, time index); 0: every one
    CHAIN = 9  # > 0: the speed-chain bound is in use for unit-weight states, 1 / bin width
    BOUND = 10  # > 0: keep the registers of a lower bound (F_DROPPED, F_PROVEN)
    GUIDE_ALL = 11  # > 0: the relaxed and chain bounds guide weighted states too
    INCUMBENT = 12  # a unit-weight search stops (Code.BOUND) when the least f reaches it


class Limit(IntEnum):
    """The vehicle and grid numbers ``limits`` (float64) the successor rule reads."""

    VMIN = 0  # NaN when v_min varies (``Rule.vmin_at``)
    VMAX = 1  # NaN when v_max varies (``Rule.vmax_at``)
    AMAX = 2
    AMIN = 3
    YAW = 4
    CLIMB = 5
    TURN = 6
    DT = 7
    HORIZON = 8
    NT = 9
    GOAL = 10  # the goal grid point
    GOAL_SPEED = 11  # NaN: any arrival speed


class Arrival(IntEnum):
    """How the heuristic's speed profile arrives (``Profile.mode``)."""

    FREE = 0  # at any speed
    EXACT = 1  # at exactly vg
    AT_MOST = 2  # at vg or below


PER_RUN = 4  # entries of one run looked at by the static prefetch
CHAIN_SAFETY = 1e-9  # relative: the speed-chain bound is shaded down against rounding

# record flags
CLOSED, SUPERSEDED, UNIT_WEIGHT = 1, 2, 4

# phases of ``reg[Reg.PHASE]``
IDLE, AWAIT_MOVING, READY = 0, 1, 2


# -- the tables: one NamedTuple of arrays each, a field's dtype and fill beside it --
I64 = Annotated[np.ndarray, np.int64, 0]
I32 = Annotated[np.ndarray, np.int32, 0]
F64 = Annotated[np.ndarray, np.float64, 0.0]
#: the most records the 32-bit columns can index (record + 1 in ``Store.slots`` too);
#: the scenario limits keep grid points (MAX_SPATIAL_POINTS), time indices and
#: offsets (MAX_DEPTH) far below their columns' ranges
MAX_RECORDS = 2**31 - 2


class Records(NamedTuple):
    """One entry per arrival, append-only but for ``flags``; the last two columns hold
    the runs: each run's records sorted by f, and their f. The integer columns are as
    narrow as their ranges allow (55 bytes a record, not 81): at W = 1 on a large grid
    the records are most of the search's memory."""

    g: F64  # past cost
    v: F64  # speed
    t: F64  # real time
    heading: Annotated[np.ndarray, np.int16, 0]  # arriving offset (-1: the start)
    parent: I32  # parent record (-1: the start)
    cell: I32  # grid point
    l: I32  # grid time index
    flags: Annotated[np.ndarray, np.uint8, 0]  # CLOSED | SUPERSEDED | UNIT_WEIGHT
    dom_next: Annotated[np.ndarray, np.int32, -1]  # next expanded arrival, same key (Store)
    order: I32  # records in run order
    order_f: F64  # their f


class Heap(NamedTuple):
    """A binary heap of the unfinished runs' next entries, by (f, seq)."""

    f: F64
    seq: I64  # insertion number
    run: I64


class Runs(NamedTuple):
    """Per run: its next entry and its end in ``Records.order``; insertion number
    minus position."""

    pos: I64
    end: I64
    base: I64


class Store(NamedTuple):
    """The current record of each (grid point, time index), for the grid points reached."""

    row_of_cell: np.ndarray  # (n_cells,) int32: the grid point's row, -1: none yet
    slots: np.ndarray  # (rows, nt + 1) int32: record + 1 (0: none, so zeros are empty)
    #: the dominance chains: an open-addressing table, a power of two in size and at
    #: most half full (``Reg.DOM_KEYS``), of the last expanded arrival of each (grid
    #: point, arriving offset, speed); -1: empty (:func:`dom_slot`)
    dom_table: np.ndarray  # int32


class Static(NamedTuple):
    """The static move table (``table.CellTable``): per grid point and offset,
    1 allowed, 0 not, -1 unknown."""

    row_of_cell: np.ndarray  # (n_cells,) int32
    status: np.ndarray  # (rows, n_offsets) int8


class Moves(NamedTuple):
    """Successors written by :func:`state_successors`, one per entry."""

    offset: I64
    target: I64  # grid point
    l: I64  # grid time index
    v: F64
    step_time: F64


class Buffer(NamedTuple):
    """The successors of the state just expanded, waiting to be pushed
    (the first five fields as :class:`Moves`)."""

    offset: I64
    target: I64
    l: I64
    v: F64
    step_time: F64
    g: F64  # past cost
    replaced: I64  # the record this arrival supersedes (-1: none)
    free: Annotated[np.ndarray, np.bool_, False]  # passes the moving-obstacle test


class Requests(NamedTuple):
    """The states whose static moves :func:`run` asks for on NEED_STATIC."""

    cell: I64
    heading: I64


class Rule(NamedTuple):
    """The per-offset and per-grid-point tables of the successor rule."""

    cell_step: np.ndarray  # int64: target grid point minus the grid point
    length: np.ndarray  # step length
    dh_abs: np.ndarray  # |altitude step|
    heading: np.ndarray  # heading (rad), offsets sorted by it
    vmin_at: np.ndarray  # v_min per grid point, empty when constant
    vmax_at: np.ndarray  # v_max per grid point, empty when constant


class Chains(NamedTuple):
    """The speed-chain bound (``chains.ChainBound``): per measure of distance (the
    straight line, then along the grid's three axes) and speed bin, the sustainable
    rate (0: no bound) and the excess distance; and how to read a grid point's
    distances along the axes to the goal."""

    rate: np.ndarray  # (4, bins)
    excess: np.ndarray  # (4, bins)
    spacing: np.ndarray  # (3,) float: the grid's spacings dL, dD, dH
    goal: np.ndarray  # (3,) int64: the goal grid point's indices
    strides: np.ndarray  # (2,) int64: ny * nh, nh
    path_length: np.ndarray  # (n_cells,) the relaxed graph's shortest path length (empty: none)


class Profile(NamedTuple):
    """The heuristic's speed profile: the numbers of :func:`time_to_go_one`."""

    v_max: float
    a_max: float
    a_min: float
    vg: float
    mode: int  # an Arrival


T = TypeVar("T", bound=tuple)


def allocate(table: type[T], size: int, *, filled: bool = True) -> T:
    """A ``table`` (one of the NamedTuples of 1-D columns above) of ``size`` entries,
    each column of its declared dtype and, when ``filled``, its declared fill
    (else unwritten, for columns always written before they are read)."""
    columns = []
    for dtype, fill in _columns(table):
        columns.append(np.full(size, fill, dtype) if filled else np.empty(size, dtype))
    return table(*columns)


@functools.cache
def _columns(table: type) -> tuple[tuple[Any, Any], ...]:
    """Each column's (dtype, fill) of a table, in field order (from its annotations,
    read once: resolving them costs more than a short search's allocations)."""
    hints = get_type_hints(table, include_extras=True)
    return tuple(tuple(hints[name].__metadata__)
                 for name in table._fields)  # type: ignore[attr-defined]


def prepare(dispatcher, args: tuple) -> float:
    """Load ``dispatcher``'s machine code for the types of ``args`` without running it
    (from numba's cache, or compiled on a machine's first use); the seconds it took,
    0 when this process has it already. The search keeps this out of its own time.

    Each kernel is called with one set of types (a test holds them to one
    specialization), so a kernel with any machine code is taken as ready: typing
    the arguments costs milliseconds, more than a short search."""
    if dispatcher.overloads:
        return 0.0
    sig = tuple(numba.typeof(a) for a in args)
    t0 = time.perf_counter()
    dispatcher.compile(sig)
    return time.perf_counter() - t0


def entry_point(dispatcher, args: tuple) -> Callable[..., Code]:
    """``dispatcher``'s machine code for the types of ``args`` (compiled if need be),
    called without numba's type dispatch: only with arguments of these types.

    numba types the arguments of every call of a dispatcher, and a NamedTuple of
    arrays costs it far more than the machine code's own unboxing. The loop
    returns to Python once per expansion when obstacles move, so the search
    looks its code up once per search and calls it directly; the tables' types
    never change within a search (a table grows with its own dtypes).

    numba's own typing of the arguments costs milliseconds for :func:`run`'s
    tables, a large part of a short weighted search, so the entry point is kept per
    ``_type_key`` of the arguments: the facts numba's type of an array depends on
    (dtype, dimensions, layout, writability, alignment), structure for tuples,
    the Python type for scalars."""
    key = (id(dispatcher), _type_key(args))
    found = _ENTRY_POINTS.get(key)
    if found is None:
        sig = tuple(numba.typeof(a) for a in args)
        if sig not in dispatcher.overloads:
            dispatcher.compile(sig)
        found = _ENTRY_POINTS[key] = dispatcher.overloads[sig].entry_point
    return found


_ENTRY_POINTS: dict[tuple, Callable[..., Code]] = {}


def load_entry_point(dispatcher, args: tuple) -> tuple[Callable[..., Code], float]:
    """:func:`prepare` then :func:`entry_point`: the machine code and the seconds its
    load took, 0 when this process had it for these argument types already (the
    search keeps those seconds out of its own time)."""
    t0 = time.perf_counter()
    known = len(_ENTRY_POINTS)
    loaded = prepare(dispatcher, args)
    found = entry_point(dispatcher, args)
    fresh = loaded > 0 or len(_ENTRY_POINTS) > known
    return found, (time.perf_counter() - t0) if fresh else 0.0


def _type_key(a: object) -> object:
    """What numba's type of ``a`` depends on, cheaply (see :func:`entry_point`)."""
    if isinstance(a, np.ndarray):
        f = a.flags
        return (a.dtype.str, a.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    if isinstance(a, tuple):
        return (type(a), tuple(_type_key(x) for x in a))
    return type(a)


@njit(cache=True)
def _less(hf, hs, a, b):
    return hf[a] < hf[b] or (hf[a] == hf[b] and hs[a] < hs[b])


@njit(cache=True)
def _swap(hf, hs, hr, a, b):
    hf[a], hf[b] = hf[b], hf[a]
    hs[a], hs[b] = hs[b], hs[a]
    hr[a], hr[b] = hr[b], hr[a]


# arguments of the types the search passes to heap_push, for prepare()
HEAP_PUSH_TYPES = (allocate(Heap, 1), 0, 0.0, 0, 0)


@njit(cache=True)
def heap_push(heap, n, f, seq, run):
    """Push (f, seq, run) onto the :class:`Heap` of ``n`` entries; return the new size."""
    hf, hs, hr = heap.f, heap.seq, heap.run
    i = n
    hf[i], hs[i], hr[i] = f, seq, run
    while i > 0:
        up = (i - 1) >> 1
        if not _less(hf, hs, i, up):
            break
        _swap(hf, hs, hr, i, up)
        i = up
    return n + 1


@njit(cache=True)
def _consume(heap, n, runs, order_f):
    """Move the top run of the heap of ``n`` entries past its head; return the new size."""
    hf, hs, hr = heap.f, heap.seq, heap.run
    run_pos, run_end, run_base = runs.pos, runs.end, runs.base
    top = hr[0]
    p = run_pos[top] + 1
    run_pos[top] = p
    if p < run_end[top]:  # the run's next entry takes its place
        hf[0], hs[0] = order_f[p], run_base[top] + p
    else:  # the run is done
        n -= 1
        hf[0], hs[0], hr[0] = hf[n], hs[n], hr[n]
    _sift_down(heap, n)
    return n


@njit(cache=True)
def _sift_down(heap, n):
    hf, hs, hr = heap.f, heap.seq, heap.run
    i = 0
    while True:
        left = 2 * i + 1
        if left >= n:
            break
        best = left
        if left + 1 < n and _less(hf, hs, left + 1, left):
            best = left + 1
        if not _less(hf, hs, best, i):
            break
        _swap(hf, hs, hr, i, best)
        i = best


@njit(cache=True)
def _weight(d, par):
    """The weight of eq. 54 (dynamic weighting, section VII: far beyond the radius)."""
    return par[Par.W_FAR] if d > par[Par.RADIUS] else par[Par.W_NEAR]


@njit(cache=True)
def _window_known(srow, st_data, offs):
    if srow < 0:
        return False
    for o in offs:
        if st_data[srow, o] < 0:
            return False
    return True


@njit(cache=True)
def _window(win_ptr, win_idx, heading):
    w = heading if heading >= 0 else win_ptr.size - 2
    return win_idx[win_ptr[w]:win_ptr[w + 1]]


@njit(cache=True, error_model="numpy")
def _dom_hash(c, o, vs):
    """A mix of a dominance key (grid point, arriving offset, speed): equal keys, equal
    hashes (the speed enters in 1/4096ths of its unit; the key's own test is exact)."""
    x = (np.int64(c) * np.int64(0x9E3779B1) + np.int64(o + 1) * np.int64(0x85EBCA77)
         + np.int64(math.floor(vs * 4096.0)) * np.int64(0xC2B2AE3D))
    return x ^ (x >> np.int64(29))


@njit(cache=True, error_model="numpy")
def dom_slot(table, cell, heading, v, c, o, vs):
    """The slot of ``table`` (``Store.dom_table``) holding the chain of key (``c``,
    ``o``, ``vs``), or the empty slot where it would go: linear probing from its hash,
    each slot's key read from its chain's head record."""
    mask = table.size - 1
    i = _dom_hash(c, o, vs) & mask
    while True:
        e = table[i]
        if e < 0 or (cell[e] == c and heading[e] == o and v[e] == vs):
            return i
        i = (i + 1) & mask


@njit(cache=True, error_model="numpy")
def dom_rehash(table, size, cell, heading, v):
    """``table``'s chains in a table of ``size`` slots (a power of two, more than twice
    the keys), each at its key's slot there: the chains themselves are unchanged."""
    out = np.full(size, -1, np.int32)
    for e in table:
        if e >= 0:
            out[dom_slot(out, cell, heading, v, cell[e], heading[e], v[e])] = e
    return out


@njit(cache=True, error_model="numpy")
def _hopeful_offsets(offs, status, c, g0, vc, rule, limits, goal_dist, relaxed, use_relaxed,
                     kd, kt, incumbent, reg):
    """The offsets of ``offs`` whose cheapest successor may still beat ``incumbent``.

    A step of length L into grid point q lasts at least 2 L / (V_c + v_max(q)) (its end
    speed is clipped to v_max(q), or is the goal speed), and from q on every path
    costs at least ``kd`` times the distance to the goal, or the relaxed bound: a lower
    bound of every successor's g + h through the offset, taken a hair above the test
    each successor would meet, so an offset is skipped only where each of its
    successors would be. Each offset skipped so counts as one pruned successor; an
    offset that is no move (``status`` not 1) is left out uncounted, as the rule would.
    """
    cell_step, length, vmax_at = rule.cell_step, rule.length, rule.vmax_at
    goal_speed = limits[Limit.GOAL_SPEED]
    fast = limits[Limit.VMAX]
    keep = np.empty(offs.size, np.int64)
    n = 0
    for o in offs:
        if status[o] != 1:
            continue  # not a move: the successor rule would skip it too
        q = c + cell_step[o]
        vq = fast if vmax_at.size == 0 else vmax_at[q]
        if goal_speed == goal_speed and goal_speed > vq:
            vq = goal_speed
        dd = length[o]
        h = kd * goal_dist[q]
        if use_relaxed and relaxed[q] > h:
            h = relaxed[q]
        low = g0 + kd * dd + kt * (2 * dd / (vc + vq)) + h
        if low > incumbent * (1 + 1e-12) + 1e-12:
            reg[Reg.PRUNED] += 1
            continue
        keep[n] = o
        n += 1
    return keep[:n]


@njit(cache=True, error_model="numpy")
def _chain_cost(chains, cell, d, v, inv_bin, n_bins, kd, kt):
    """The speed-chain bound's least cost to go (chains.py) from grid point ``cell`` at
    straight-line distance ``d`` from the goal and speed ``v``: ``kd`` times the
    path's least length (``d``, or the relaxed graph's shortest path) plus ``kt``
    times the most of the chains' least times over the measures."""
    kb = int(v * inv_bin)
    if kb >= n_bins:
        return 0.0
    far = d
    if chains.path_length.size > 0:
        far = max(far, chains.path_length[cell])
    i = cell // chains.strides[0]
    j = (cell - i * chains.strides[0]) // chains.strides[1]
    k = cell - i * chains.strides[0] - j * chains.strides[1]
    if i == chains.goal[0] and j == chains.goal[1] and k == chains.goal[2]:
        return 0.0  # there: no step to take (the chains' bound is for one or more)
    best = 0.0
    for a in range(4):
        rate = chains.rate[a, kb]
        if rate <= 0:
            continue
        if a == 0:
            x = far
        elif a == 1:
            x = abs(i - chains.goal[0]) * chains.spacing[0]
        elif a == 2:
            x = abs(j - chains.goal[1]) * chains.spacing[1]
        else:
            x = abs(k - chains.goal[2]) * chains.spacing[2]
        best = max(best, (x - chains.excess[a, kb]) / rate)
    return (kd * far + kt * best) * (1.0 - CHAIN_SAFETY)


class SearchState(NamedTuple):
    """Everything :func:`run` changes: its registers and its tables. Between two calls
    it is the whole search (``search/session.py`` keeps it)."""
    reg: np.ndarray  # the :class:`Reg` registers (int64)
    fr: np.ndarray  # the float registers (``F_BEST``, ``F_DROPPED``, ``F_PROVEN``)
    recs: Records
    heap: Heap
    runs: Runs
    store: Store
    buf: Buffer
    req: Requests


class MoveRule(NamedTuple):
    """The successor rule :func:`run` expands states by."""
    static: Static  # the static move table
    rule: Rule
    limits: np.ndarray  # by :class:`Limit`
    win_ptr: np.ndarray  # the turn windows of the offsets (the last: every offset)
    win_idx: np.ndarray


class Guide(NamedTuple):
    """What orders the open list: per grid point, the distance to the goal and the
    relaxed cost-to-go (empty: none); the speed-chain bound (used when
    ``par[Par.CHAIN] > 0``); the heuristic's speed profile."""
    goal_dist: np.ndarray
    relaxed: np.ndarray
    chains: Chains
    profile: Profile


@njit(cache=True, error_model="numpy")
def run(state, moves, guide, par):
    """Run the search until it needs Python or ends; return a :class:`Code`.

    ``state``: the :class:`SearchState` (registers and tables) it advances;
    ``moves``: the :class:`MoveRule`; ``guide``: the :class:`Guide` bounds;
    ``par``: the :class:`Par` numbers.
    """
    reg, fr, recs, heap, runs, store, buf, req = (state.reg, state.fr, state.recs, state.heap,
                                                  state.runs, state.store, state.buf,
                                                  state.req)
    static, rule, limits, win_ptr, win_idx = (moves.static, moves.rule, moves.limits,
                                              moves.win_ptr, moves.win_idx)
    goal_dist, relaxed, chains, profile = (guide.goal_dist, guide.relaxed, guide.chains,
                                           guide.profile)
    g, v, t, heading, parent, cell, l, flags = (recs.g, recs.v, recs.t, recs.heading,
                                                recs.parent, recs.cell, recs.l, recs.flags)
    dom_next, order, order_f = recs.dom_next, recs.order, recs.order_f
    run_pos, run_end, run_base = runs.pos, runs.end, runs.base
    row_of_cell, slots, dom_table = store.row_of_cell, store.slots, store.dom_table
    st_row, st_data = static.row_of_cell, static.status
    b_off, b_target, b_l, b_v, b_time = buf.offset, buf.target, buf.l, buf.v, buf.step_time
    b_g, b_ex, b_free = buf.g, buf.replaced, buf.free
    out = Moves(b_off, b_target, b_l, b_v, b_time)
    length = rule.length
    kd, kt = par[Par.KD], par[Par.KT]
    v_max, a_max, a_min, vg, mode = (profile.v_max, profile.a_max, profile.a_min, profile.vg,
                                     profile.mode)
    goal_cell = int(limits[Limit.GOAL])
    use_relaxed = par[Par.RELAXED] > 0
    guide_all = par[Par.GUIDE_ALL] > 0
    bound = par[Par.BOUND] > 0
    proving = bound and par[Par.W_FAR] <= 1 and par[Par.W_NEAR] <= 1
    # a proof keeping every arrival records no successor that cannot beat the incumbent
    # (h is admissible): such a state would only be popped once the bound is proven.
    # With merging, an arrival's record also stands for those it replaced: not there
    incumbent = par[Par.INCUMBENT]
    prune = proving and par[Par.MERGE] <= 0 and incumbent < np.inf
    inv_bin = par[Par.CHAIN]
    n_bins = chains.rate.shape[1] if inv_bin > 0 else 0
    done = 0
    while True:
        phase = reg[Reg.PHASE]
        if phase == AWAIT_MOVING:  # keep the successors the moving-obstacle test let through
            k = 0
            for i in range(reg[Reg.NBUF]):
                if b_free[i]:
                    b_off[k], b_target[k], b_l[k], b_v[k] = b_off[i], b_target[i], b_l[i], b_v[i]
                    b_time[k], b_g[k], b_ex[k] = b_time[i], b_g[i], b_ex[i]
                    k += 1
            reg[Reg.NBUF] = k
            reg[Reg.PHASE] = READY if k > 0 else IDLE  # no run for an empty push
            continue
        if phase == READY:  # push the waiting successors
            k = reg[Reg.NBUF]
            if (reg[Reg.NREC] + k > g.size or reg[Reg.NRUNS] + 1 > run_pos.size
                    or reg[Reg.NROWS] + k > slots.shape[0]):
                return Code.GROW
            r = reg[Reg.PARENT]
            f_new = np.empty(k)
            first = reg[Reg.NREC]
            for i in range(k):
                ex = b_ex[i]
                if ex >= 0:
                    if flags[ex] & CLOSED:
                        reg[Reg.REOPENED] += 1
                    elif bound and g[ex] + (relaxed[cell[ex]] if use_relaxed else 0.0) < fr[
                            F_DROPPED]:  # dropped unexpanded (and h >= relaxed >= 0)
                        ce = cell[ex]
                        he = kd * goal_dist[ce] + kt * max(time_to_go_one(
                            goal_dist[ce], v[ex], v_max, a_max, a_min, vg, mode), 0.0)
                        if use_relaxed:
                            he = max(he, relaxed[ce])
                        fr[F_DROPPED] = min(fr[F_DROPPED], g[ex] + he)
                    flags[ex] |= SUPERSEDED
                s = first + i
                tg = b_target[i]
                g[s], v[s], t[s] = b_g[i], b_v[i], t[r] + b_time[i]
                heading[s], parent[s], cell[s], l[s] = b_off[i], r, tg, b_l[i]
                d = goal_dist[tg]
                w = _weight(d, par)
                flags[s] = UNIT_WEIGHT if w <= 1 else 0
                dom_next[s] = -1
                row = row_of_cell[tg]
                if row < 0:
                    row = reg[Reg.NROWS]
                    row_of_cell[tg] = row
                    reg[Reg.NROWS] += 1
                slots[row, b_l[i]] = s + 1
                h = kd * d + kt * max(time_to_go_one(d, b_v[i], v_max, a_max, a_min, vg, mode),
                                      0.0)
                if w <= 1 or guide_all:
                    if use_relaxed:
                        h = max(h, relaxed[tg])
                    if n_bins > 0:
                        h = max(h, _chain_cost(chains, tg, d, b_v[i], inv_bin, n_bins, kd, kt))
                f_new[i] = b_g[i] + w * h  # eq. 54
            reg[Reg.NREC] = first + k
            # one run: the new records sorted by f (stable), numbered in that order
            j = first
            for i in np.argsort(f_new, kind="mergesort"):
                order[j], order_f[j] = first + i, f_new[i]
                j += 1
            seq, run_id = reg[Reg.SEQ], reg[Reg.NRUNS]
            run_pos[run_id], run_end[run_id], run_base[run_id] = first, first + k, seq - first
            reg[Reg.HEAP] = heap_push(heap, reg[Reg.HEAP], order_f[first], seq, run_id)
            reg[Reg.SEQ], reg[Reg.NRUNS] = seq + k, run_id + 1
            reg[Reg.PUSHED] += k
            reg[Reg.PHASE] = IDLE
            continue
        # -- pop the best open state
        if reg[Reg.HEAP] == 0:
            if prune and reg[Reg.PRUNED] > 0:
                # every state that could beat the incumbent was expanded: none reached the
                # goal, and every arrival was kept, so the incumbent is optimal
                fr[F_PROVEN] = max(fr[F_PROVEN], incumbent)
                return Code.BOUND
            return Code.EXHAUSTED
        if done >= reg[Reg.BUDGET]:
            return Code.YIELD
        if par[Par.DOMINANCE] > 0 and 2 * (reg[Reg.DOM_KEYS] + 1) > dom_table.size:
            reg[Reg.NBUF] = 0  # no successor waits (read again only once one does)
            return Code.GROW  # the dominance table keeps under half full
        r = order[run_pos[heap.run[0]]]
        f = heap.f[0]
        if flags[r] & (CLOSED | SUPERSEDED):
            reg[Reg.HEAP] = _consume(heap, reg[Reg.HEAP], runs, order_f)
            reg[Reg.POPPED] += 1
            reg[Reg.STALE] += 1
            continue
        if proving:
            # the least f on the open list, or the least g + h of an arrival dropped
            # unexpanded, is at most the optimum (PAPER-NOTES 15)
            lb = min(f, fr[F_DROPPED])
            if lb > fr[F_PROVEN]:
                fr[F_PROVEN] = lb
            if lb >= par[Par.INCUMBENT]:
                return Code.BOUND  # the state stays at the top
        # PAPER-NOTES 11: goal test on pop, at any l. The start (record 0) is not an
        # arrival: when it already meets the goal the caller answers before the loop
        # (astar._at_goal_already); otherwise the goal is reached by coming back
        if cell[r] == goal_cell and r != 0:
            reg[Reg.HEAP] = _consume(heap, reg[Reg.HEAP], runs, order_f)
            reg[Reg.POPPED] += 1
            reg[Reg.RESULT] = r
            return Code.GOAL
        if reg[Reg.EXPANSIONS] >= reg[Reg.MAX_EXP]:
            return Code.LIMIT  # the state stays at the top: a call with a higher limit goes on
        c = cell[r]
        offs = _window(win_ptr, win_idx, heading[r])
        srow = st_row[c]
        if not _window_known(srow, st_data, offs):
            # ask for this window and for the unknown ones of the states next in line
            # (the next PER_RUN entries of the runs at the top of the heap array)
            req_cell, req_heading = req.cell, req.heading
            n_req, cap = 0, min(reg[Reg.PREFETCH], req_cell.size)
            for j in range(reg[Reg.HEAP]):
                run_id = heap.run[j]
                for p in range(run_pos[run_id], min(run_end[run_id], run_pos[run_id] + PER_RUN)):
                    q = order[p]
                    if flags[q] & (CLOSED | SUPERSEDED) or (cell[q] == goal_cell and q != 0):
                        continue
                    if _window_known(st_row[cell[q]], st_data,
                                     _window(win_ptr, win_idx, heading[q])):
                        continue
                    req_cell[n_req], req_heading[n_req] = cell[q], heading[q]
                    n_req += 1
                    if n_req >= cap:
                        break
                if n_req >= cap or j + 1 >= cap:
                    break
            reg[Reg.NREQ] = n_req
            return Code.NEED_STATIC
        reg[Reg.HEAP] = _consume(heap, reg[Reg.HEAP], runs, order_f)
        reg[Reg.POPPED] += 1
        if par[Par.DOMINANCE] > 0 and flags[r] & UNIT_WEIGHT:
            # an expanded arrival at this grid point, same speed and arriving offset,
            # earlier and no costlier, flies all this one can (astar.py)
            slot = dom_slot(dom_table, cell, heading, v, c, heading[r], v[r])
            e = dom_table[slot]
            dominated = False
            while e >= 0:  # the chain of this grid point, arriving offset and speed
                if l[e] <= l[r] and t[e] <= t[r] and g[e] <= g[r]:
                    dominated = True
                    break
                e = dom_next[e]
            if dominated:
                flags[r] |= CLOSED
                reg[Reg.DOMINATED] += 1
                continue
            if dom_table[slot] < 0:
                reg[Reg.DOM_KEYS] += 1
            dom_next[r] = dom_table[slot]
            dom_table[slot] = r
        flags[r] |= CLOSED
        reg[Reg.EXPANSIONS] += 1
        done += 1
        fr[F_BEST] = f
        if prune:
            offs = _hopeful_offsets(offs, st_data[srow], c, g[r], v[r], rule, limits,
                                    goal_dist, relaxed, use_relaxed, kd, kt, incumbent, reg)
        n = state_successors(c, l[r], v[r], heading[r], t[r], offs, st_data[srow], rule,
                             limits, out, 0)
        # the better arrival at each target state (eq. 59), in place
        k = 0
        g0 = g[r]
        for i in range(n):
            tg, li = b_target[i], b_l[i]
            g_new = g0 + kd * length[b_off[i]] + kt * b_time[i]
            if use_relaxed and not np.isfinite(relaxed[tg]) and (
                    guide_all or _weight(goal_dist[tg], par) <= 1):
                continue  # the goal cannot be reached from there: no arrival
            if prune:  # the unit-weight h of the push below
                d = goal_dist[tg]
                h = kd * d + kt * max(time_to_go_one(d, b_v[i], v_max, a_max, a_min, vg, mode),
                                      0.0)
                if use_relaxed:
                    h = max(h, relaxed[tg])
                if n_bins > 0:
                    h = max(h, _chain_cost(chains, tg, d, b_v[i], inv_bin, n_bins, kd, kt))
                if g_new + h >= incumbent:
                    reg[Reg.PRUNED] += 1
                    continue
            row = row_of_cell[tg]
            ex = slots[row, li] - 1 if row >= 0 and par[Par.MERGE] > 0 else -1
            if ex >= 0:
                margin = 1e-9 * abs(g_new)
                if not (g_new < g[ex] - margin
                        or (abs(g_new - g[ex]) <= margin and b_v[i] > v[ex] + 1e-12)):
                    reg[Reg.MERGED] += 1  # this arrival's own successors are never seen
                    if bound and g_new + (relaxed[tg] if use_relaxed else 0.0) < fr[
                            F_DROPPED]:  # (h >= relaxed >= 0: else no lower)
                        ht = kd * goal_dist[tg] + kt * max(time_to_go_one(
                            goal_dist[tg], b_v[i], v_max, a_max, a_min, vg, mode), 0.0)
                        if use_relaxed:
                            ht = max(ht, relaxed[tg])
                        fr[F_DROPPED] = min(fr[F_DROPPED], g_new + ht)
                    continue
                if not flags[ex] & CLOSED:
                    reg[Reg.MERGED] += 1  # nor those of the one it supersedes
            b_off[k], b_target[k], b_l[k], b_v[k], b_time[k] = b_off[i], tg, li, b_v[i], b_time[i]
            b_g[k], b_ex[k] = g_new, ex
            k += 1
        if k == 0:
            continue
        reg[Reg.PARENT], reg[Reg.NBUF] = r, k
        if par[Par.MOVING] > 0:
            reg[Reg.PHASE] = AWAIT_MOVING
            return Code.NEED_MOVING
        reg[Reg.PHASE] = READY


# -- the successor rule (successors.py): one state's successors, eq. 36-53 -------


@njit(cache=True, error_model="numpy")
def _fmax(a: float, b: float) -> float:
    """np.maximum for two floats (NaN in, NaN out)."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


@njit(cache=True, error_model="numpy")
def _fmin(a: float, b: float) -> float:
    """np.minimum for two floats (NaN in, NaN out)."""
    if a != a or b != b:
        return math.nan
    return a if a <= b else b


@njit(cache=True, error_model="numpy")
def state_successors(cell, l, vc, came, t_s, offs, status, rule, limits, out, n):
    """Append the successors of one state (eq. 36-53) to ``out`` from row ``n`` on;
    return the new row count.

    ``offs``: the offsets of the state's turn window; ``status``: the static move
    status of its grid point per offset (1: allowed, all of ``offs`` known);
    ``rule``: the :class:`Rule`; ``limits``: by :class:`Limit`; ``out``: the
    :class:`Moves` written.
    Every constraint on a step is a bound on the successor speed V_s, and V_s falls
    as the time increment m grows (eq. 52), so the feasible increments of an offset
    form at most three runs: the first increment when it clips to v_max, the
    unclipped increments, and the first increment that clips to v_min.
    """
    cell_step, length, dh_abs, heading = rule.cell_step, rule.length, rule.dh_abs, rule.heading
    vmin_at, vmax_at = rule.vmin_at, rule.vmax_at
    o_off, o_target, o_l, o_v, o_time = out.offset, out.target, out.l, out.v, out.step_time
    amax, amin = limits[Limit.AMAX], limits[Limit.AMIN]
    climb, dt, horizon = limits[Limit.CLIMB], limits[Limit.DT], limits[Limit.HORIZON]
    nt, goal_cell = int(limits[Limit.NT]), int(limits[Limit.GOAL])
    goal_speed = limits[Limit.GOAL_SPEED]
    has_goal_speed = goal_speed == goal_speed
    vc2 = vc * vc
    t_left = horizon - l * dt  # eq. 50's cap uses the grid time
    into = -1
    for o in offs:
        if status[o] != 1:
            continue
        target = cell + cell_step[o]
        dd, dh = length[o], dh_abs[o]
        if vc > 0:
            if not (dh * vc <= climb * dd * (1 + TOL)):  # eq. 39
                continue
            limit = _fmin(limits[Limit.TURN], (limits[Limit.YAW] / vc) * dd)  # eq. 43
        else:
            limit = limits[Limit.TURN]  # no rate bound when V_c = 0
        if came >= 0:
            turn = abs((heading[o] - heading[came] + math.pi) % (2 * math.pi) - math.pi)
            if not (turn <= limit * (1 + TOL) + TOL):
                continue
        if has_goal_speed and target == goal_cell:
            into = o  # arrivals at the goal only at exactly the goal speed, after the rest
            continue
        vmin = limits[Limit.VMIN] if vmin_at.size == 0 else vmin_at[target]
        vmax = limits[Limit.VMAX] if vmax_at.size == 0 else vmax_at[target]
        two_d = 2 * dd
        # eq. 48-49: shortest step time (accelerate at a_max, then hold v_max)
        v_acc = math.sqrt(vc2 + (2 * amax) * dd)
        d_t1 = (vmax * vmax - vc2) / (2 * amax)
        if dd <= d_t1:
            tau_min = (v_acc - vc) / amax
        else:
            tau_min = (vmax - vc) / amax + (dd - d_t1) / vmax
        # eq. 50-51: longest step time (decelerate at a_min, then hold v_min)
        v_dec = math.sqrt(max(vc2 + (2 * amin) * dd, 0.0))
        d_t2 = (vmin * vmin - vc2) / (2 * amin)
        if dd <= d_t2:
            tau_max = (v_dec - vc) / amin
        else:
            tau_max = (vmin - vc) / amin + (dd - d_t2) / vmin  # inf when v_min = 0
        m_lo = _fmax(1.0, np.ceil(tau_min / dt - TOL))
        m_hi = _fmin(np.floor(_fmin(tau_max, t_left) / dt + TOL), float(nt - l))
        # bounds on V_s: eq. 44-45, the real climb rate (PAPER-NOTES 8), the horizon
        v_up = v_acc * (1 + TOL) + TOL
        v_up = _fmin(v_up, two_d * climb / dh * (1 + TOL) + TOL - vc)
        v_low = _fmax(v_dec, two_d / (horizon - t_s) - vc)
        v_low = v_low * (1 - TOL) - TOL
        if vc <= 0:
            v_low = _fmax(v_low, 1e-12)  # V_s + V_c > 0
        # runs of m: raw V_s > v_max below m_he, < v_min from m_le on (eq. 52-53)
        step_dt = two_d / dt
        m_he = np.ceil(step_dt / (vmax + vc) - TOL)
        m_le = np.floor(step_dt / (vmin + vc) + TOL) + 1
        lead = (m_lo < m_he) and (m_lo <= m_hi) and (vmax >= v_low) and (vmax <= v_up)
        a = _fmax(_fmax(m_lo, m_he), np.ceil(step_dt / (v_up + vc) - TOL))
        b = _fmin(_fmin(m_hi, m_le - 1), np.floor(step_dt / (v_low + vc) + TOL))
        tail_m = _fmax(m_le, m_lo)
        tail = (tail_m <= m_hi) and (vmin >= v_low) and (vmin <= v_up)
        n_mid = _fmax(b - a + 1, 0.0)
        if not math.isfinite(n_mid):
            n_mid = 0.0
        # each offset's increments, in order: [m_lo if lead], a, a + 1, .., b, [tail_m]
        k_end = int(lead) + int(n_mid) + int(tail)
        for k in range(k_end):
            if k == 0 and lead:
                m = m_lo
            elif k == k_end - 1 and tail:
                m = tail_m
            else:
                m = a + (k - int(lead))
            vs = _fmin(_fmax(step_dt / m - vc, vmin), vmax)  # eq. 52-53
            o_off[n], o_target[n], o_l[n], o_v[n] = o, target, l + int(m), vs
            o_time[n] = two_d / (vc + vs)  # eq. 56-57
            n += 1
    if into >= 0:  # the step into the goal grid point at exactly the goal speed
        o, vg, dd = into, goal_speed, length[into]
        vmin = limits[Limit.VMIN] if vmin_at.size == 0 else vmin_at[goal_cell]
        vmax = limits[Limit.VMAX] if vmax_at.size == 0 else vmax_at[goal_cell]
        ok = (vg >= vmin * (1 - TOL)) and (vg <= vmax * (1 + TOL)) and (vg + vc > 0)
        ok = ok and vg * vg >= (vc2 + 2 * amin * dd) * (1 - TOL) - TOL  # eq. 44
        ok = ok and vg * vg <= (vc2 + 2 * amax * dd) * (1 + TOL) + TOL  # eq. 45
        step = 2 * dd / max(vg + vc, 1e-300)
        ok = ok and dh_abs[o] <= climb * step * (1 + TOL) + TOL
        ok = ok and t_s + step <= horizon * (1 + TOL)
        if ok:
            m = max(1, int(np.rint(step / dt)))
            if l + m <= nt:
                o_off[n], o_target[n], o_l[n], o_v[n], o_time[n] = o, goal_cell, l + m, vg, step
                n += 1
    return n


@njit(cache=True)
def new_moves(cells, rows, off, status, di, dj, dk, shape):
    """The (grid point, offset) pairs among these whose static status is unknown (-1),
    each once, in first-seen order, as (row, grid point, offset) arrays. They are
    marked pending (-2); a pair whose target leaves the grid is settled (0) instead."""
    ni, nj, nk = shape
    out_r = np.empty(cells.size, np.int64)
    out_c = np.empty(cells.size, np.int64)
    out_o = np.empty(cells.size, np.int64)
    n = 0
    for i in range(cells.size):
        r, o = rows[i], off[i]
        if status[r, o] != -1:
            continue
        c = cells[i]
        ti, tj, tk = c // (nj * nk) + di[o], (c // nk) % nj + dj[o], c % nk + dk[o]
        if ti < 0 or ti >= ni or tj < 0 or tj >= nj or tk < 0 or tk >= nk:
            status[r, o] = 0
            continue
        status[r, o] = -2
        out_r[n], out_c[n], out_o[n] = r, c, o
        n += 1
    return out_r[:n], out_c[:n], out_o[:n]


@njit(cache=True, error_model="numpy")
def expand_states(cells, ls, vcs, headings, ts, rows, status, win_ptr, win_idx, rule, limits,
                   out, parent):
    """:func:`state_successors` of each state in turn; ``parent`` gets the state index."""
    n = 0
    for i in range(cells.size):
        h = headings[i]
        w = h if h >= 0 else win_ptr.size - 2
        offs = win_idx[win_ptr[w]:win_ptr[w + 1]]
        m = state_successors(cells[i], ls[i], vcs[i], h, ts[i], offs, status[rows[i]], rule,
                             limits, out, n)
        parent[n:m] = i
        n = m
    return n


# -- the heuristic (heuristic.py): shortest time to go, eq. 61-79 ---------------
@njit(cache=True, error_model="numpy")
def time_to_go_one(d: float, vc: float, v_max: float, a_max: float, a_min: float,
                   vg: float, mode: int) -> float:
    """Shortest time over distance ``d`` from speed ``vc`` (eq. 61-79), one state.

    ``mode``: an :class:`Arrival`, FREE (eq. 61-63, any arrival speed), EXACT (eq.
    64-79, arrive at ``vg``) or AT_MOST (eq. 64-79 with ``vg`` an upper bound of the arrival
    speed). Compiled, because the search calls it for every successor it pushes.
    """
    if vc > v_max:
        vc = v_max
    if mode == Arrival.FREE:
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
        if mode == Arrival.AT_MOST:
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


# -- the relaxed bound (relaxed.py): Dijkstra backward from the goal, in buckets ------
STEP_SLACK = 1e-7  # relative: a step clipped to v_min may be a rounding shorter than m dt


@njit(cache=True, error_model="numpy")
def step_time_bound(length, climb_time, inv_cap_p, inv_cap_q, vmin_q, dt, vg):
    """The least real time of any step of ``length`` from p to q (:func:`state_successors`):

    * a step whose speed is not clipped lasts exactly m dt, and one clipped to
      ``v_max`` longer (it is clipped because 2 L / (m dt) exceeds v_c + v_max); m is
      at least the shortest physical time over ``dt`` (eq. 48-49), which is at least
      L / v_max(q): so at least ``dt * max(1, ceil(L / (v_max(q) dt)))``;
    * a step clipped to ``v_min`` lasts 2 L / (v_c + v_min(q)), v_c at most p's cap;
    * the step into the goal at its speed ``vg`` (NaN: none) 2 L / (vg + v_c);
    * and never less than L / max cap nor than the climb over the climb rate.

    With a grid step of a second and cells that a step at ``v_max`` crosses in 0.84 s
    (fig10 on 120^3), the first bound is a fifth above L / v_max."""
    cap_p = 1.0 / inv_cap_p
    k = math.ceil(length * inv_cap_q / dt - TOL)
    t = dt * max(k, 1.0) * (1.0 - STEP_SLACK)
    t = min(t, 2.0 * length / (cap_p + vmin_q))
    if vg == vg:
        t = min(t, 2.0 * length / (vg + cap_p))
    return max(t, length * min(inv_cap_p, inv_cap_q), climb_time)


class Frontier(NamedTuple):
    """The relaxed Dijkstra's state (:func:`relax_buckets`), over the padded grid."""
    h: np.ndarray  # (points,) tentative cost-to-go
    settled: np.ndarray  # (points,) bool: final, or unusable
    frontier: np.ndarray  # (points,) int64: the reached points not settled, ``[:n_open[0]]``
    n_open: np.ndarray  # (1,) int64
    bucket: np.ndarray  # (points,) int64 scratch


class Edges(NamedTuple):
    """The relaxed graph's edges ``p -> p + step[o]``, one per offset ``o``."""
    step: np.ndarray  # int64: flat offset on the padded grid
    length: np.ndarray
    climb_time: np.ndarray  # |altitude step| / climb rate
    inv_cap: np.ndarray  # (points,) 1 / the speed cap at each point
    const_cost: np.ndarray  # per offset, with a constant v_max (empty: computed per edge)
    goal_cost: np.ndarray  # per offset into the goal, with a goal speed (empty: none)


class Lattice(NamedTuple):
    """Sample points along the edges that must be free (``free`` empty: no test)."""
    free: np.ndarray  # bool, over the lattice of ``samples`` points per grid step
    at: np.ndarray  # int64 (points,): a grid point's lattice index
    samples: int


class Costing(NamedTuple):
    """The numbers an edge's cost is read with (:func:`step_time_bound`)."""
    kd: float
    kt: float
    delta: float  # the cheapest edge: the bucket width
    dt: float
    vmin: float  # v_min when constant
    vmin_at: np.ndarray  # v_min per point (empty: constant)
    goal: int  # the goal's padded index
    vg: float  # the goal speed (NaN: any)


@njit(cache=True, error_model="numpy")
def relax_buckets(state, edges, lattice, costing, max_rounds):
    """Up to ``max_rounds`` buckets of relaxed.py's Dijkstra; return True when done.

    ``state`` (:class:`Frontier`): the tentative cost-to-go ``h`` per padded grid
    point, the settled points, and the reached points not yet settled, each once.
    A round settles every open point within ``delta`` (the cheapest edge) of the
    lowest, all at once (none of them can improve another), then relaxes each
    edge ``p -> q = p + step[o]`` (:class:`Edges`) into them from an unsettled
    ``p``: cost ``const_cost[o]`` when given (a constant ``v_max``; ``goal_cost[o]``
    into the goal when given), else ``kd * L + kt *`` :func:`step_time_bound` with
    the caps ``1 / inv_cap`` and ``v_min`` (:class:`Costing`).
    With a :class:`Lattice`, an edge whose sample points ``k / samples`` of the
    way (``(samples - k) * at[p] + k * at[q]``) are not all free is no edge.
    The operations are those of a plain bucketed Dijkstra, so the result does not
    depend on ``max_rounds``."""
    h, settled, frontier, count, bucket = (state.h, state.settled, state.frontier,
                                           state.n_open, state.bucket)
    step, length, climb_time, inv_cap = edges.step, edges.length, edges.climb_time, edges.inv_cap
    const_cost, goal_cost = edges.const_cost, edges.goal_cost
    lattice_free, lattice_index, samples = lattice.free, lattice.at, lattice.samples
    kd, kt, delta, dt = costing.kd, costing.kt, costing.delta, costing.dt
    vmin, vmin_at, goal, vg = costing.vmin, costing.vmin_at, costing.goal, costing.vg
    use_const = const_cost.size > 0
    use_lattice = lattice_free.size > 0
    n_front = count[0]
    for _ in range(max_rounds):
        if n_front == 0:
            count[0] = 0
            return True
        tau = math.inf
        arg = -1
        for i in range(n_front):
            x = h[frontier[i]]
            if x < tau:
                tau, arg = x, i
        # `<=`: the lowest itself settles even when tau + delta rounds to tau
        thr = tau + delta if delta > 0 else tau
        nb, keep = 0, 0
        for i in range(n_front):
            p = frontier[i]
            if (delta > 0 and h[p] <= thr) or i == arg:
                bucket[nb] = p
                nb += 1
                settled[p] = True
            else:
                frontier[keep] = p
                keep += 1
        n_front = keep
        for b in range(nb):
            q = bucket[b]
            hq = h[q]
            lq = lattice_index[q] if use_lattice else 0
            for o in range(step.size):
                p = q - step[o]
                if settled[p]:
                    continue
                if use_lattice:
                    lp = lattice_index[p]
                    ok = True
                    for k in range(1, samples):
                        if not lattice_free[(samples - k) * lp + k * lq]:
                            ok = False
                            break
                    if not ok:
                        continue
                if use_const:
                    if q == goal and goal_cost.size > 0:
                        cand = hq + goal_cost[o]
                    else:
                        cand = hq + const_cost[o]
                else:
                    ln = length[o]
                    vq_min = vmin_at[q] if vmin_at.size > 0 else vmin
                    t = step_time_bound(ln, climb_time[o], inv_cap[p], inv_cap[q], vq_min, dt,
                                        vg if q == goal else math.nan)
                    cand = hq + (kd * ln + kt * t)
                if cand < h[p]:
                    if h[p] == math.inf:
                        frontier[n_front] = p
                        n_front += 1
                    h[p] = cand
    count[0] = n_front
    return n_front == 0


# -- the speed-chain bound (chains.py): the time grid's sustainable speed -------------
CHAIN_SLACK = 1e-7  # relative: the chains' tests admit a little more than the rule


@njit(cache=True)
def _chain_bin(v, w, nb):
    return min(int(max(v, 0.0) / w), nb - 1)


@njit(cache=True, error_model="numpy")
def chain_edges(length, climb_time, nb, w, vmin, vmax, amax, amin, dt, nt, best):
    """The steps between speed bins that :func:`state_successors` can take: their least
    time, ``best[k, k2, p]`` from bin k to bin k2 by step p (inf: none).

    Bin k holds the speeds [k w, (k + 1) w). For each step (its ``length`` and least
    ``climb_time``) and bin, every increment m whose rule (eq. 39, 44-53,
    the real climb rate) holds for *some* speed of the bin gives an edge to every
    bin its successor speeds can fall in, with its least real time: m dt when not
    clipped, 2 L / (v + v_max) clipped to v_max (the lead), 2 L / (v + v_min)
    clipped to v_min (the tail), v the bin's top. Each test is taken at the speed of
    the bin most favourable to it, so every step of the rule is an edge (or a faster
    one)."""
    up, down = 1.0 + CHAIN_SLACK, 1.0 - CHAIN_SLACK
    for p in range(length.size):
        d, tc = length[p], climb_time[p]
        two_d = 2.0 * d
        for k in range(nb):
            a, b = k * w, (k + 1) * w
            if tc * a > d * up:  # eq. 39 at the bin's lowest speed
                continue
            v_acc = math.sqrt(b * b + 2.0 * amax * d)
            v_dec = math.sqrt(max(a * a + 2.0 * amin * d, 0.0))
            # eq. 48-49 at its least: the shortest step time falls with V_c up to v_max
            # and rises above it
            vt = min(b, vmax)
            d_t1 = (vmax * vmax - vt * vt) / (2.0 * amax)
            if d <= d_t1:
                tau_min = (math.sqrt(vt * vt + 2.0 * amax * d) - vt) / amax
            else:
                tau_min = (vmax - vt) / amax + (d - d_t1) / vmax
            # eq. 50-51 at its most: the longest rises with V_c up to v_min, then falls
            vl = min(max(a, vmin), b)
            d_t2 = (vmin * vmin - vl * vl) / (2.0 * amin)
            if d <= d_t2:
                tau_max = (math.sqrt(max(vl * vl + 2.0 * amin * d, 0.0)) - vl) / amin
            elif vmin > 0:
                tau_max = (vmin - vl) / amin + (d - d_t2) / vmin
            else:
                tau_max = math.inf
            m_lo = max(1, int(math.ceil(tau_min * down / dt - TOL)))
            m_hi = nt
            if tau_max * up / dt + TOL < nt:
                m_hi = int(math.floor(tau_max * up / dt + TOL))
            slow = a + max(vmin, v_dec)
            if slow > 0:
                m_hi = min(m_hi, int(math.floor(two_d * up / (dt * slow) + TOL)) + 1)
            for m in range(m_lo, m_hi + 1):  # not clipped: V_s = 2 L / (m dt) - V_c
                if m * dt < tc * down:
                    continue
                s = two_d / (m * dt)
                lo = max(max(s - b, vmin), v_dec) * down
                hi = min(min(s - a, vmax), v_acc) * up
                if lo > hi:
                    continue
                t = m * dt * down
                for k2 in range(_chain_bin(lo, w, nb), _chain_bin(hi, w, nb) + 1):
                    best[k, k2, p] = min(best[k, k2, p], t)
            # clipped to v_max: some m >= m_lo with 2 L / (m dt) above v_c + v_max, so
            # the step lasts 2 L / (v_c + v_max), more than m dt
            if vmax <= v_acc * up and m_lo * dt * (vmax + a) < two_d * up:
                k2 = _chain_bin(vmax, w, nb)
                t = max(two_d / (b + vmax), m_lo * dt, tc) * down
                best[k, k2, p] = min(best[k, k2, p], t)
            # clipped to v_min
            if vmin >= v_dec * down and b + vmin > 0:
                k2 = _chain_bin(vmin, w, nb)
                t = max(two_d / (b + vmin), tc) * down
                best[k, k2, p] = min(best[k, k2, p], t)


@njit(cache=True, error_model="numpy")
def chain_excess(src, dst, dist, tau, rate, start):
    """Per bin, the most ``start[end] + sum(L - rate[src] * t)`` over the walks of these
    edges from it (``start``: what the walk's end adds), and whether that settled.

    Bellman-Ford for longest paths: with every cycle losing (no cycle's L / t above
    its bins' rate) it settles within a pass per bin; not settled after one more,
    some cycle gains."""
    nb = start.size
    e = start.copy()
    for _ in range(nb + 1):
        changed = False
        for i in range(src.size):
            k = src[i]
            x = dist[i] - rate[k] * tau[i] + e[dst[i]]
            if x > e[k]:
                e[k] = x
                changed = True
        if not changed:
            return e, True
    return e, False


@njit(cache=True)
def chain_reach(src, dst, nb):
    """(nb, nb) bool: bin j is reachable from bin k (by zero or more steps)."""
    step = np.zeros((nb, nb), np.bool_)
    for i in range(src.size):
        step[src[i], dst[i]] = True
    reach = np.zeros((nb, nb), np.bool_)
    stack = np.empty(nb, np.int64)
    for k in range(nb):
        reach[k, k] = True
        stack[0], top = k, 1
        while top > 0:  # each bin enters the stack once, when first reached
            top -= 1
            u = stack[top]
            for v in range(nb):
                if step[u, v] and not reach[k, v]:
                    reach[k, v] = True
                    stack[top] = v
                    top += 1
    return reach


@njit(cache=True)
def chain_front(best, gain):
    """The edges of ``best`` (:func:`chain_edges`) that no other between the same bins
    beats (as much gain, from ``gain`` per step, and no slower), as (src, dst, gain,
    time) sorted by source: a step that gains more in no more time gains more at
    every rate."""
    nb, n_steps = best.shape[0], best.shape[2]
    by_gain = np.argsort(-gain, kind="mergesort")
    keep = np.zeros(best.shape, np.bool_)
    n = 0
    for k in range(nb):
        for k2 in range(nb):
            fastest = math.inf
            for q in range(n_steps):
                p = by_gain[q]
                if best[k, k2, p] < fastest:
                    fastest = best[k, k2, p]
                    keep[k, k2, p] = True
                    n += 1
    src, dst = np.empty(n, np.int64), np.empty(n, np.int64)
    dist, tau = np.empty(n), np.empty(n)
    i = 0
    for k in range(nb):
        for k2 in range(nb):
            for p in range(n_steps):
                if keep[k, k2, p]:
                    src[i], dst[i], dist[i], tau[i] = k, k2, gain[p], best[k, k2, p]
                    i += 1
    return src, dst, dist, tau


# -- the bounded complete search (bounded.py): every arrival kept, cut at the horizon --
class BoundedCode(IntEnum):
    """What :func:`bounded_run` returns."""

    GOAL = 0  # the goal record is ``reg[BoundedReg.RESULT]``
    EXHAUSTED = 1
    YIELD = 2  # ``budget`` expansions done: the caller checks its clock
    FULL = 3  # the records or the heap may not hold the next successors: grow them


class BoundedReg(IntEnum):
    """The integer registers ``reg`` of :func:`bounded_run`."""

    NREC = 0  # records written
    HEAP = 1  # heap entries
    SEQ = 2  # insertion numbers handed out
    EXPANSIONS = 3
    RESULT = 4  # the goal record, on GOAL
    PRUNED = 5  # successors that cannot reach the goal within the horizon
    DOMINATED = 6


class BoundedRecords(NamedTuple):
    """One entry per arrival of the bounded search, append-only."""

    g: F64  # past cost
    v: F64  # speed
    t: F64  # real time
    cell: I64  # grid point
    heading: Annotated[np.ndarray, np.int64, -1]  # arriving offset (-1: the start)
    parent: Annotated[np.ndarray, np.int64, -1]  # parent record (-1: the start)
    l: I64  # grid time index
    dom_next: Annotated[np.ndarray, np.int64, -1]  # the next expanded arrival, same key


class BoundedState(NamedTuple):
    """Everything :func:`bounded_run` changes; its open list is a :class:`Heap` whose
    ``run`` column holds the record."""

    reg: np.ndarray  # the :class:`BoundedReg` registers (int64)
    recs: BoundedRecords
    heap: Heap
    dom: object  # numba typed Dict: (grid point, offset, speed) -> last expanded record
    out: Moves  # one expansion's successors


class BoundedGuide(NamedTuple):
    """The bounds and numbers of :func:`bounded_run`: per (grid point, arriving offset)
    the least time and cost to go (``bounded_to_goal``), eq. 54's weight per grid
    point, the cost weights, and the latest real time plus time to go kept."""

    time_to_go: np.ndarray  # (n_cells, n_offsets + 1)
    cost_to_go: np.ndarray  # (n_cells, n_offsets + 1)
    weight_at: np.ndarray  # (n_cells,)
    kd: float
    kt: float
    cut: float


class BoundedSteps(NamedTuple):
    """The graph :func:`bounded_to_goal` runs backward on: the static move table, each
    offset's grid point step, and for each offset o the offsets whose turn window
    holds o (the steps o may follow), ``before_idx[before_ptr[o]:before_ptr[o + 1]]``."""

    static: Static
    cell_step: np.ndarray
    before_ptr: np.ndarray
    before_idx: np.ndarray


@njit(cache=True)
def bounded_to_goal(weight, steps, goal_cell):
    """Least sum of ``weight[o]`` over the steps o of a path from (grid point c, arrived
    by offset o) to the goal grid point, ``out[c, o]`` (inf: none); column n_off is
    the start's "no heading yet". Dijkstra backward from the goal, an indexed heap."""
    rows, data, cell_step = steps.static.row_of_cell, steps.static.status, steps.cell_step
    before_ptr, before_idx = steps.before_ptr, steps.before_idx
    n_cells = rows.size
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
            _bounded_sift_down(heap, pos, dist, n, 0)
        c, o = s // width, s % width
        if o == n_off:
            continue  # no step arrives without a heading
        h = dist[s] + weight[o]
        p = c - cell_step[o]
        if p < 0 or p >= n_cells or rows[p] < 0 or data[rows[p], o] != 1:
            continue  # no static move from p by o (it checks p + o is in the grid)
        for q in range(before_ptr[o], before_ptr[o + 1] + 1):
            o2 = before_idx[q] if q < before_ptr[o + 1] else n_off  # and from the start
            s2 = p * width + o2
            if pos[s2] == -2 or h >= dist[s2]:
                continue
            dist[s2] = h
            if pos[s2] == -1:
                heap[n] = s2
                pos[s2] = n
                n += 1
            _bounded_sift_up(heap, pos, dist, pos[s2])
    return dist.reshape((n_cells, width))


@njit(cache=True)
def _bounded_sift_up(heap, pos, key, i):
    while i > 0:
        up = (i - 1) >> 1
        if key[heap[i]] >= key[heap[up]]:
            break
        heap[i], heap[up] = heap[up], heap[i]
        pos[heap[i]], pos[heap[up]] = i, up
        i = up


@njit(cache=True)
def _bounded_sift_down(heap, pos, key, n, i):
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


@njit(cache=True, error_model="numpy")
def bounded_run(state, moves, guide, budget):
    """Expand up to ``budget`` arrivals of the bounded complete search (bounded.py's
    docstring); return a :class:`BoundedCode`.

    ``state``: the :class:`BoundedState` it advances; ``moves``: the
    :class:`MoveRule` (the turn windows of the scenario's start); ``guide``: the
    :class:`BoundedGuide`. Every return leaves a state a call resumes exactly.
    """
    reg, recs, heap, dom, out = state.reg, state.recs, state.heap, state.dom, state.out
    g, v, t, cell, heading, parent, l, dom_next = recs
    st_row, st_data = moves.static.row_of_cell, moves.static.status
    rule, limits, win_ptr, win_idx = moves.rule, moves.limits, moves.win_ptr, moves.win_idx
    time_to_go, cost_to_go, weight_at = guide.time_to_go, guide.cost_to_go, guide.weight_at
    kd, kt, cut = guide.kd, guide.kt, guide.cut
    goal_cell = int(limits[Limit.GOAL])
    length = rule.length
    done = 0
    while True:
        if reg[BoundedReg.HEAP] == 0:
            return BoundedCode.EXHAUSTED
        if done >= budget:
            return BoundedCode.YIELD
        if (reg[BoundedReg.NREC] + out.offset.size > g.size
                or reg[BoundedReg.HEAP] + out.offset.size > heap.f.size):
            return BoundedCode.FULL
        r = heap.run[0]
        n = reg[BoundedReg.HEAP] - 1  # pop: the last entry to the top, sifted down
        heap.f[0], heap.seq[0], heap.run[0] = heap.f[n], heap.seq[n], heap.run[n]
        _sift_down(heap, n)
        reg[BoundedReg.HEAP] = n
        c = cell[r]
        if c == goal_cell and r != 0:
            reg[BoundedReg.RESULT] = r
            return BoundedCode.GOAL
        if _bounded_dominated(dom, recs, c, heading[r], v[r], l[r], t[r], g[r]):
            reg[BoundedReg.DOMINATED] += 1
            continue
        key = (c, heading[r], v[r])
        dom_next[r] = dom[key] if key in dom else -1
        dom[key] = r
        done += 1
        reg[BoundedReg.EXPANSIONS] += 1
        came = heading[r]
        w = came if came >= 0 else win_ptr.size - 2
        offs = win_idx[win_ptr[w]:win_ptr[w + 1]]
        k = state_successors(c, l[r], v[r], came, t[r], offs, st_data[st_row[c]], rule,
                             limits, out, 0)
        for i in range(k):
            tg, o, vs, ls = out.target[i], out.offset[i], out.v[i], out.l[i]
            tt = t[r] + out.step_time[i]
            if not tt + time_to_go[tg, o] <= cut:
                reg[BoundedReg.PRUNED] += 1
                continue
            gg = g[r] + kd * length[o] + kt * out.step_time[i]
            if _bounded_dominated(dom, recs, tg, o, vs, ls, tt, gg):
                reg[BoundedReg.DOMINATED] += 1
                continue
            s = reg[BoundedReg.NREC]
            g[s], v[s], t[s], cell[s], heading[s], parent[s], l[s] = gg, vs, tt, tg, o, r, ls
            dom_next[s] = -1
            reg[BoundedReg.NREC] = s + 1
            f = gg + weight_at[tg] * cost_to_go[tg, o]
            reg[BoundedReg.HEAP] = heap_push(heap, reg[BoundedReg.HEAP], f,
                                             reg[BoundedReg.SEQ], s)
            reg[BoundedReg.SEQ] += 1


@njit(cache=True)
def _bounded_dominated(dom, recs, c, o, vs, ls, ts, gs):
    """Whether an expanded arrival at grid point ``c`` with the same arriving offset and
    speed, an earlier or equal time index, real time and past cost flies all this one
    can (the dominance rule of ``astar.py``, in a static world)."""
    key = (c, o, vs)
    e = dom[key] if key in dom else -1
    while e >= 0:
        if recs.l[e] <= ls and recs.t[e] <= ts and recs.g[e] <= gs:
            return True
        e = recs.dom_next[e]
    return False
