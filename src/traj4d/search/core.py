"""The A* loop of ``astar.py``, compiled: pop, test, expand, push, one state at a time.

``astar.py`` owns the search (what a state is, the heuristics, the statuses,
the proofs, the time limit); this module is its inner loop, in numba, because a
loop in Python with numpy calls per state costs several hundred microseconds of
call overhead per expansion, far more than the arithmetic. The loop returns to
Python whenever it needs something only Python has:

* ``NEED_STATIC``: the static move status of the next state's turn window is
  not known yet. The loop asks for it, and for up to ``reg[R_PREFETCH]``
  unknown windows of the states next in line (the next ``PER_RUN`` entries of
  the runs at the top of the heap array: a prefetch that only fills a cache),
  without popping anything; ``astar.py`` runs the exact segment tests and
  calls again.
* ``NEED_MOVING``: the candidate successors of the state just expanded wait
  for the moving-obstacle test (``b_free``), which runs in Python.
* ``GROW``: a table is full; ``astar.py`` doubles it and calls again.
* ``YIELD``: ``budget`` expansions are done; the caller checks its clock.
* ``GOAL``, ``EXHAUSTED``, ``LIMIT``: the search ends.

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
one per successor (fig14: thousands instead of 1.6 million), so it stays in
cache.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

from .heuristic import time_to_go_one
from .successors import L_GOAL, state_successors

# files whose compiled code the loop contains: numba keys a cached function on its own
# file only, so a loop cached before an edit of successors.py would load as current
SOURCES = ("core.py", "successors.py", "heuristic.py")


def drop_stale_cache(folder: Path, sources: tuple[str, ...] = SOURCES,
                     prefix: str = "core") -> bool:
    """Delete ``prefix``'s numba cache files in ``folder/__pycache__`` unless they were
    written from the current ``sources`` (a digest kept beside them); True if deleted.
    Does nothing where the folder cannot be written (an installed copy: never edited)."""
    cache = folder / "__pycache__"
    digest = hashlib.sha256(b"".join((folder / n).read_bytes() for n in sources)).hexdigest()
    stamp = cache / f"{prefix}.sources"
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass  # no digest yet: whatever is cached is of unknown sources
    try:
        stale = list(cache.glob(f"{prefix}.*.nbi")) + list(cache.glob(f"{prefix}.*.nbc"))
        for f in stale:
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return bool(stale)


drop_stale_cache(Path(__file__).parent)

# return codes
GOAL, EXHAUSTED, NEED_STATIC, NEED_MOVING, GROW, YIELD, LIMIT = range(7)

# integer registers, ``reg``
(R_NREC, R_HEAP, R_SEQ, R_EXPANSIONS, R_PUSHED, R_POPPED, R_STALE, R_REOPENED,
 R_DOMINATED, R_PHASE, R_PARENT, R_NBUF, R_RESULT, R_NROWS, R_NREQ, R_BUDGET,
 R_MAX_EXP, R_PREFETCH, R_NRUNS) = range(19)
N_REG = 19
# float registers, ``fr``: the f of the last state expanded
F_BEST = 0

# ``par``: the search's numbers
P_KD, P_KT, P_W_FAR, P_W_NEAR, P_RADIUS, P_RELAXED, P_DOMINANCE, P_MOVING = range(8)

PER_RUN = 4  # entries of one run looked at by the static prefetch

# record flags
CLOSED, SUPERSEDED, UNIT_WEIGHT = 1, 2, 4

# phases of ``reg[R_PHASE]``
IDLE, AWAIT_MOVING, READY = 0, 1, 2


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


@njit(cache=True)
def _less(hf, hs, a, b):
    return hf[a] < hf[b] or (hf[a] == hf[b] and hs[a] < hs[b])


@njit(cache=True)
def _swap(hf, hs, hr, a, b):
    hf[a], hf[b] = hf[b], hf[a]
    hs[a], hs[b] = hs[b], hs[a]
    hr[a], hr[b] = hr[b], hr[a]


# arguments of the types the search passes to heap_push, for prepare()
HEAP_PUSH_TYPES = ((np.zeros(1), np.zeros(1, np.int64), np.zeros(1, np.int64)), 0, 0.0, 0, 0)


@njit(cache=True)
def heap_push(heap, n, f, seq, run):
    """Push (f, seq, run) onto the heap of ``n`` entries; return the new size."""
    hf, hs, hr = heap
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
    hf, hs, hr = heap
    run_pos, run_end, run_base = runs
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
    hf, hs, hr = heap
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
    return par[P_W_FAR] if d > par[P_RADIUS] else par[P_W_NEAR]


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
def run(reg, fr, recs, heap, runs, store, static, rule, limits, win_ptr, win_idx, goal_dist,
        relaxed, par, profile, buf, req):
    """Run the search until it needs Python or ends; return a code (module docstring).

    ``recs``: (g, v, t, heading, parent, cell, l, flags, dom_next, order, order_f)
    per arrival, the last two the runs' records sorted by f and their f; ``heap``:
    (f, insertion number, run); ``runs``: (position of the next entry, end, insertion
    number minus position) per run; ``store``: (row_of_cell, slots,
    dom_head), the record + 1 of each (grid point, time index) (0: none, so a
    new table is zeros, which costs nothing until touched) and the last expanded
    arrival per grid point (dominance chains); ``static``: (row_of_cell, status)
    of the static move table; ``buf``: (offset, target, l, v, step_time, g,
    replaced record, free); ``req``: (cells, headings) asked for on NEED_STATIC.
    """
    g, v, t, heading, parent, cell, l, flags, dom_next, order, order_f = recs
    run_pos, run_end, run_base = runs
    row_of_cell, slots, dom_head = store
    st_row, st_data = static
    b_off, b_target, b_l, b_v, b_time, b_g, b_ex, b_free = buf
    out = (b_off, b_target, b_l, b_v, b_time)
    length = rule[1]
    kd, kt = par[P_KD], par[P_KT]
    v_max, a_max, a_min, vg, mode = profile
    goal_cell = int(limits[L_GOAL])
    use_relaxed = par[P_RELAXED] > 0
    done = 0
    while True:
        phase = reg[R_PHASE]
        if phase == AWAIT_MOVING:  # keep the successors the moving-obstacle test let through
            k = 0
            for i in range(reg[R_NBUF]):
                if b_free[i]:
                    b_off[k], b_target[k], b_l[k], b_v[k] = b_off[i], b_target[i], b_l[i], b_v[i]
                    b_time[k], b_g[k], b_ex[k] = b_time[i], b_g[i], b_ex[i]
                    k += 1
            reg[R_NBUF] = k
            reg[R_PHASE] = READY if k > 0 else IDLE  # no run for an empty push
            continue
        if phase == READY:  # push the waiting successors
            k = reg[R_NBUF]
            if (reg[R_NREC] + k > g.size or reg[R_NRUNS] + 1 > run_pos.size
                    or reg[R_NROWS] + k > slots.shape[0]):
                return GROW
            r = reg[R_PARENT]
            f_new = np.empty(k)
            first = reg[R_NREC]
            for i in range(k):
                ex = b_ex[i]
                if ex >= 0:
                    if flags[ex] & CLOSED:
                        reg[R_REOPENED] += 1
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
                    row = reg[R_NROWS]
                    row_of_cell[tg] = row
                    reg[R_NROWS] += 1
                slots[row, b_l[i]] = s + 1
                h = kd * d + kt * max(time_to_go_one(d, b_v[i], v_max, a_max, a_min, vg, mode),
                                      0.0)
                if use_relaxed and w <= 1:
                    h = max(h, relaxed[tg])
                f_new[i] = b_g[i] + w * h  # eq. 54
            reg[R_NREC] = first + k
            # one run: the new records sorted by f (stable), numbered in that order
            j = first
            for i in np.argsort(f_new, kind="mergesort"):
                order[j], order_f[j] = first + i, f_new[i]
                j += 1
            seq, run_id = reg[R_SEQ], reg[R_NRUNS]
            run_pos[run_id], run_end[run_id], run_base[run_id] = first, first + k, seq - first
            reg[R_HEAP] = heap_push(heap, reg[R_HEAP], order_f[first], seq, run_id)
            reg[R_SEQ], reg[R_NRUNS] = seq + k, run_id + 1
            reg[R_PUSHED] += k
            reg[R_PHASE] = IDLE
            continue
        # -- pop the best open state
        if reg[R_HEAP] == 0:
            return EXHAUSTED
        if done >= reg[R_BUDGET]:
            return YIELD
        r = order[run_pos[heap[2][0]]]
        f = heap[0][0]
        if flags[r] & (CLOSED | SUPERSEDED):
            reg[R_HEAP] = _consume(heap, reg[R_HEAP], runs, order_f)
            reg[R_POPPED] += 1
            reg[R_STALE] += 1
            continue
        # PAPER-NOTES 11: goal test on pop, at any l. The start (record 0) is not an
        # arrival: when it already meets the goal the caller answers before the loop
        # (astar._at_goal_already); otherwise the goal is reached by coming back
        if cell[r] == goal_cell and r != 0:
            reg[R_HEAP] = _consume(heap, reg[R_HEAP], runs, order_f)
            reg[R_POPPED] += 1
            reg[R_RESULT] = r
            return GOAL
        if reg[R_EXPANSIONS] >= reg[R_MAX_EXP]:
            reg[R_HEAP] = _consume(heap, reg[R_HEAP], runs, order_f)
            reg[R_POPPED] += 1
            return LIMIT
        c = cell[r]
        offs = _window(win_ptr, win_idx, heading[r])
        srow = st_row[c]
        if not _window_known(srow, st_data, offs):
            # ask for this window and for the unknown ones of the states next in line
            # (the next PER_RUN entries of the runs at the top of the heap array)
            req_cell, req_heading = req
            n_req, cap = 0, min(reg[R_PREFETCH], req_cell.size)
            for j in range(reg[R_HEAP]):
                run_id = heap[2][j]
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
            reg[R_NREQ] = n_req
            return NEED_STATIC
        reg[R_HEAP] = _consume(heap, reg[R_HEAP], runs, order_f)
        reg[R_POPPED] += 1
        if par[P_DOMINANCE] > 0 and flags[r] & UNIT_WEIGHT:
            # an expanded arrival at this grid point, same speed and arriving offset,
            # earlier and no costlier, flies all this one can (astar.py)
            row = row_of_cell[c]
            e = dom_head[row]
            dominated = False
            while e >= 0:
                if (heading[e] == heading[r] and v[e] == v[r] and l[e] < l[r]
                        and t[e] <= t[r] and g[e] <= g[r]):
                    dominated = True
                    break
                e = dom_next[e]
            if dominated:
                flags[r] |= CLOSED
                reg[R_DOMINATED] += 1
                continue
            dom_next[r] = dom_head[row]
            dom_head[row] = r
        flags[r] |= CLOSED
        reg[R_EXPANSIONS] += 1
        done += 1
        fr[F_BEST] = f
        n = state_successors(c, l[r], v[r], heading[r], t[r], offs, st_data[srow], rule,
                             limits, out, 0)
        # the better arrival at each target state (eq. 59), in place
        k = 0
        g0 = g[r]
        for i in range(n):
            tg, li = b_target[i], b_l[i]
            g_new = g0 + kd * length[b_off[i]] + kt * b_time[i]
            if use_relaxed and not np.isfinite(relaxed[tg]) and _weight(goal_dist[tg], par) <= 1:
                continue  # the goal cannot be reached from there: no arrival
            row = row_of_cell[tg]
            ex = slots[row, li] - 1 if row >= 0 else -1
            if ex >= 0:
                margin = 1e-9 * abs(g_new)
                if not (g_new < g[ex] - margin
                        or (abs(g_new - g[ex]) <= margin and b_v[i] > v[ex] + 1e-12)):
                    continue
            b_off[k], b_target[k], b_l[k], b_v[k], b_time[k] = b_off[i], tg, li, b_v[i], b_time[i]
            b_g[k], b_ex[k] = g_new, ex
            k += 1
        if k == 0:
            continue
        reg[R_PARENT], reg[R_NBUF] = r, k
        if par[P_MOVING] > 0:
            reg[R_PHASE] = AWAIT_MOVING
            return NEED_MOVING
        reg[R_PHASE] = READY
