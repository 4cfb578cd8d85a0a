"""Candidate successors and the dynamic constraints of eq. 36-53, vectorized.

This module is the one place the search's motion rule lives (DESIGN.md
principle 2). For a current state C = (grid point, grid time index l, speed
V_c, heading psi_pc, real time t_c) it returns every successor S that passes:

* eq. 36: a grid point within depth N_s on each axis, inside the grid;
* eq. 38 / PAPER-NOTES 7: |dh| <= tan(max_path_angle) * horizontal step;
* eq. 39-40: |dh| <= climb_rate_max * dd / V_c (no bound when V_c = 0,
  PAPER-NOTES 9) and, PAPER-NOTES 8, |dh| <= climb_rate_max * (eq. 57 step
  time), because eq. 39's dd / V_c overestimates the step time when the
  vehicle accelerates;
* eq. 41-43: heading change |psi_cs - psi_pc| (atan2, wrapped to +-180 deg) <=
  min(yaw_rate_max * dd / V_c, max_heading_change); none at the start, none
  for a vertical parent step;
* eq. 46-51: grid time increments tau = m dt, m from ceil(tau_min / dt) (at
  least 1) to floor(tau_max / dt), capped so l + m <= nt (PAPER-NOTES 3, 4);
* eq. 52-53: V_s = 2 dd / tau - V_c clipped to [v_min, v_max] read at S, then
  eq. 44-45 on the clipped speed (PAPER-NOTES 6);
* the segment C -> S outside every static obstacle (exact test, computed once
  per grid point and offset when the search first asks for it, all the new
  moves of the states next in line in one call) and, in ``astar.py``, outside
  every moving obstacle at the times it is flown.

Compiled (numba): :func:`state_successors` is the rule for one state, called by
the search loop (``core.py``) and, through :meth:`SuccessorGenerator.expand`,
by anything else that needs a state's successors; a loop over one state's
offsets and increments costs far less than the numpy calls it replaces.

Two clocks (PAPER-NOTES 3). A successor has a *grid* time index l + m (eq. 46),
which identifies the search state and bounds tau_max by T - l dt (eq. 50), and
a *real* time t_c + 2 dd / (V_c + V_s) (eq. 56-57), which is what the cost, the
output trajectory, the horizon check and the moving-obstacle checks use. After
the clip of eq. 53 the two differ (the clipped speed flies the step in a time
other than m dt); the search never uses the grid time for anything physical,
so the path it outputs is exactly the path it checked.

Clipped copies (PAPER-NOTES 5): every tau that clips V_s to the same bound
gives the same real arrival (speed, time, cost) at different grid indices. Only
the smallest m of each (offset, clipped bound) is kept: it dominates the others
(same physical state, more grid horizon left), so nothing is lost and the open
list is not flooded with copies.

Goal speed: when the scenario fixes an arrival speed, a step into the goal
grid point is generated once per offset, with V_s = goal speed exactly (its grid
index the nearest increment), and the other arrivals there are dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry.world import World
from ..scenario import Scenario
from .space import SearchSpace
from .table import CellTable

TOL = 1e-9


@dataclass(frozen=True, slots=True)
class StaticMoves:
    """The static moves from one grid point: offsets, target grid points, eq. 60 there."""

    offset: np.ndarray
    target: np.ndarray
    goal_distance: np.ndarray


@dataclass(frozen=True, slots=True)
class Successors:
    """Parallel arrays describing the successors of one state."""

    parent: np.ndarray  # index of the expanded state within its batch
    offset: np.ndarray  # indices into the generator's offset table (heading, displacement)
    target: np.ndarray  # target cell ids
    goal_distance: np.ndarray  # eq. 60 at the target
    l: np.ndarray  # grid time indices (eq. 46)
    v: np.ndarray  # speeds at the successor (eq. 52-53)
    step_time: np.ndarray  # eq. 57 time of the step
    step_length: np.ndarray  # eq. 40

    def __len__(self) -> int:
        return int(self.l.shape[0])


class SuccessorGenerator:
    """Generates the feasible successors of search states (eq. 36-53)."""

    def __init__(self, scenario: Scenario, space: SearchSpace) -> None:
        self.space = space
        # static obstacles are checked once per grid point (cached), moving ones per step
        static = tuple(o for o in scenario.obstacles if o.is_static)
        moving = tuple(o for o in scenario.obstacles if not o.is_static)
        self.static_world = World(static) if static else None
        self.moving_world = World(moving) if moving else None
        veh = scenario.vehicle
        self.a_min = veh.a_min
        self.a_max = veh.a_max
        self.yaw_rate_max = veh.yaw_rate_max
        self.climb_rate_max = veh.climb_rate_max
        self.max_heading_change = veh.max_heading_change
        self.goal_cell = int(space.cell_id(*space.goal_index))
        self.goal_point = space.to_world(*space.goal_index)
        self.goal_speed = scenario.goal.v
        n = scenario.grid.depth
        r = np.arange(-n, n + 1)
        di, dj, dk = (a.ravel() for a in np.meshgrid(r, r, r, indexing="ij"))
        keep = (di != 0) | (dj != 0) | (dk != 0)  # eq. 36: (2N+1)^3 - 1 offsets
        di, dj, dk = di[keep], dj[keep], dk[keep]
        disp = space.offset_to_world(di, dj, dk)
        horiz = np.hypot(disp[:, 0], disp[:, 1])
        dh = np.abs(disp[:, 2])
        # eq. 38 with dH_max = tan(max_path_angle) * horizontal step (PAPER-NOTES 7)
        keep = dh <= veh.tan_path_angle * horiz * (1 + TOL) + TOL
        heading = np.arctan2(disp[:, 0], disp[:, 1])  # eq. 41-42 via atan2
        order = np.flatnonzero(keep)
        order = order[np.argsort(heading[order], kind="stable")]  # by heading
        self.di, self.dj, self.dk = di[order], dj[order], dk[order]
        self.disp = disp[order]
        self.length = np.linalg.norm(self.disp, axis=1)  # eq. 40
        self.dh_abs = dh[order]
        self.heading = heading[order]
        self.vmin_const = veh.v_min.constant
        self.vmax_const = veh.v_max.constant
        self.cell_step = (self.di * space.shape[1] + self.dj) * space.shape[2] + self.dk
        self.windows = self._turn_windows()
        # the turn windows as one index array: heading h's window is
        # win_idx[win_ptr[h]:win_ptr[h + 1]], and heading -1 (none yet) the last
        starts = self.windows[:, [0, 2]].ravel()  # each window's two ranges, in order
        runs = (self.windows[:, [1, 3]] - self.windows[:, [0, 2]]).ravel()
        first = np.repeat(starts - (np.cumsum(runs) - runs), runs)
        self.win_idx = np.arange(int(runs.sum()), dtype=np.int64) + first
        self.win_ptr = np.r_[0, np.cumsum(runs.reshape(-1, 2).sum(axis=1))].astype(np.int64)
        self._point_state = np.full(space.n_cells, -1, dtype=np.int8)  # -1 unknown, 0, 1
        # static move status per (grid point, offset), filled lazily: -1 unknown, 0, 1
        # (the compiled search loop reads it)
        self.static_table = CellTable(space.n_cells, self.heading.size, -1, np.int8)
        pts = space.all_points()
        self.points = pts  # (n_cells, 3) world coordinates of every grid point
        d = pts - self.goal_point  # eq. 60; the sum written out is np.linalg.norm's, 4x faster
        self.goal_distance_at = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
        # float64 always, so that the compiled rule is compiled for one set of types
        self.vmin_at = None if veh.v_min.is_constant else np.asarray(
            veh.v_min.value(*pts.T), dtype=float)
        self.vmax_at = None if veh.v_max.is_constant else np.asarray(
            veh.v_max.value(*pts.T), dtype=float)

    # -- static part, cached per grid point ---------------------------------
    def points_free(self, cells: np.ndarray) -> np.ndarray:
        """Whether grid points are outside every static obstacle, computed once each.

        Lazily, for the points the search actually reaches: a greedy search
        touches a few thousand of the grid's points.
        """
        cells = np.asarray(cells, dtype=np.int64)
        known = self._point_state[cells]
        todo = known < 0
        if todo.any():
            fresh = np.unique(cells[todo])
            if self.static_world is None:
                self._point_state[fresh] = 1
            else:
                self._point_state[fresh] = self.static_world.points_free(self.points[fresh], 0.0)
            known = self._point_state[cells]
        return known > 0

    @property
    def point_free(self) -> np.ndarray:
        """(n_cells,) whether each grid point is outside every static obstacle (all of them)."""
        todo = np.flatnonzero(self._point_state < 0)
        chunk = 200_000
        for a in range(0, todo.size, chunk):
            self.points_free(todo[a : a + chunk])
        return self._point_state > 0

    @property
    def cells_cached(self) -> int:
        """Grid points whose static moves have been (partly) computed."""
        return self.static_table.n_rows

    def moves_from(self, cell: int) -> StaticMoves:
        """Moves from ``cell`` to free grid points in range, along obstacle-free segments."""
        off = np.arange(self.heading.size)
        off = off[self.static_ok(np.full(off.size, cell, dtype=np.int64), off)]
        target = cell + self.cell_step[off]
        return StaticMoves(offset=off, target=target, goal_distance=self.goal_distance_at[target])

    def static_ok(self, cells: np.ndarray, off: np.ndarray) -> np.ndarray:
        """Whether each move (grid point, offset) stays in the grid and ends at a free
        grid point along an obstacle-free segment: computed once per pair, when the
        search first asks for it, all new pairs in one vectorized pass (one point test
        and one segment test for all of them)."""
        table = self.static_table
        rows = table.rows(cells)
        status = table.data[rows, off]
        if (status < 0).any():
            # each new pair once; the ones that leave the grid are settled on the way
            new_rows, cell, o = new_moves(np.asarray(cells, np.int64), rows,
                                           np.asarray(off, np.int64), table.data, self.di,
                                           self.dj, self.dk, self.space.shape)
            if cell.size:
                ok = self.points_free(cell + self.cell_step[o])
                q = np.flatnonzero(ok)
                if self.static_world is not None and q.size:
                    p0 = self.points[cell[q]]
                    ok[q] = self.static_world.segments_free_static(p0, p0 + self.disp[o[q]])
                table.data[new_rows, o] = ok
            status = table.data[rows, off]
        return status > 0

    def _turn_windows(self) -> np.ndarray:
        """(n_offsets + 1, 4): per offset, the ranges of the (heading-sorted) offset
        table within max_heading_change of its heading, [a, b) + [c, d); the last row,
        which heading -1 (none yet, at the start) indexes, is every offset."""
        lim = self.max_heading_change * (1 + TOL) + TOL
        h = self.heading
        n = h.size
        if lim >= math.pi:
            return np.tile(np.array([0, n, 0, 0]), (n + 1, 1))
        a = np.searchsorted(h, h - lim, side="left")
        b = np.searchsorted(h, h + lim, side="right")
        low = h - lim < -math.pi  # wraps past -pi: add the top end
        high = h + lim > math.pi  # wraps past +pi: add the bottom end
        c = np.where(low, np.searchsorted(h, h - lim + 2 * math.pi, side="left"), 0)
        d = np.where(low, n, np.where(high, np.searchsorted(h, h + lim - 2 * math.pi,
                                                              side="right"), 0))
        win = np.stack([a, b, c, d], axis=1)
        return np.concatenate([win, [[0, n, 0, 0]]]).astype(np.int64)

    def window(self, heading: int) -> np.ndarray:
        """The offsets within the turn window of ``heading`` (-1: every offset)."""
        h = heading if heading >= 0 else self.win_ptr.size - 2
        return self.win_idx[self.win_ptr[h]:self.win_ptr[h + 1]]

    @property
    def rule(self) -> tuple:
        """The tables :func:`state_successors` reads (per offset, per grid point)."""
        empty = np.zeros(0)
        return (self.cell_step, self.length, self.dh_abs, self.heading,
                empty if self.vmin_at is None else self.vmin_at,
                empty if self.vmax_at is None else self.vmax_at)

    @property
    def limits(self) -> np.ndarray:
        """The numbers :func:`state_successors` reads, by its ``L_*`` indices."""
        sp = self.space
        nan = math.nan
        return np.array([
            nan if self.vmin_const is None else self.vmin_const,
            nan if self.vmax_const is None else self.vmax_const,
            self.a_max, self.a_min, self.yaw_rate_max, self.climb_rate_max,
            self.max_heading_change, sp.dt, sp.horizon, sp.nt, self.goal_cell,
            nan if self.goal_speed is None else self.goal_speed,
        ], dtype=float)

    def max_successors(self) -> int:
        """An upper bound of one state's successors: per offset, at most the lead and
        tail increments and one per remaining grid time index."""
        return self.heading.size * (self.space.nt + 2)

    # -- dynamic part, compiled ------------------------------------------------
    def expand(self, cell: int, l: int, vc: float, heading: int, t_real: float) -> Successors:
        """Successors of one state (cell, l) with speed ``vc``, arrived by offset ``heading``
        (an index of the offset table; -1 at the start: no heading yet)."""
        return self.expand_many(
            np.array([cell]), np.array([l]), np.array([vc]), np.array([heading]), np.array([t_real])
        )

    def expand_many(self, cells, ls, vcs, headings, ts) -> Successors:
        """Successors of a batch of states (:func:`state_successors` for each, in turn).

        ``Successors.parent`` says which state of the batch each comes from.
        """
        cells = np.asarray(cells, dtype=np.int64)
        headings = np.asarray(headings, dtype=np.int64)
        for c, h in zip(cells.tolist(), headings.tolist(), strict=True):
            off = self.window(h)
            self.static_ok(np.full(off.size, c, dtype=np.int64), off)
        rows = self.static_table.rows(cells)
        cap = cells.size * self.max_successors()
        out = (np.empty(cap, np.int64), np.empty(cap, np.int64), np.empty(cap, np.int64),
               np.empty(cap), np.empty(cap))
        parent = np.empty(cap, np.int64)
        n = _expand_states(cells, np.asarray(ls, np.int64), np.asarray(vcs, float), headings,
                           np.asarray(ts, float), rows, self.static_table.data, self.win_ptr,
                           self.win_idx, self.rule, self.limits, out, parent)
        if n == 0:
            return _EMPTY
        offset, target, l, v, step_time = (a[:n] for a in out)
        return Successors(parent=parent[:n].copy(), offset=offset.copy(), target=target.copy(),
                          goal_distance=self.goal_distance_at[target], l=l.copy(), v=v.copy(),
                          step_time=step_time.copy(), step_length=self.length[offset])


# -- the motion rule, compiled: one state's successors ---------------------------
# ``limits`` (float64): the vehicle and grid numbers the rule reads, by these indices
L_VMIN, L_VMAX, L_AMAX, L_AMIN, L_YAW, L_CLIMB, L_TURN, L_DT, L_HORIZON, L_NT, L_GOAL, \
    L_GOAL_SPEED = range(12)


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
    ``rule``: (cell_step, length, dh_abs, heading, vmin_at, vmax_at), the per-cell
    speed limits empty when constant; ``out``: (offset, target, l, v, step_time).
    Every constraint on a step is a bound on the successor speed V_s, and V_s falls
    as the time increment m grows (eq. 52), so the feasible increments of an offset
    form at most three runs: the first increment when it clips to v_max, the
    unclipped increments, and the first increment that clips to v_min.
    """
    cell_step, length, dh_abs, heading, vmin_at, vmax_at = rule
    o_off, o_target, o_l, o_v, o_time = out
    amax, amin = limits[L_AMAX], limits[L_AMIN]
    climb, dt, horizon = limits[L_CLIMB], limits[L_DT], limits[L_HORIZON]
    nt, goal_cell, goal_speed = int(limits[L_NT]), int(limits[L_GOAL]), limits[L_GOAL_SPEED]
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
            limit = _fmin(limits[L_TURN], (limits[L_YAW] / vc) * dd)  # eq. 43
        else:
            limit = limits[L_TURN]  # no rate bound when V_c = 0
        if came >= 0:
            turn = abs((heading[o] - heading[came] + math.pi) % (2 * math.pi) - math.pi)
            if not (turn <= limit * (1 + TOL) + TOL):
                continue
        if has_goal_speed and target == goal_cell:
            into = o  # arrivals at the goal only at exactly the goal speed, after the rest
            continue
        vmin = limits[L_VMIN] if vmin_at.size == 0 else vmin_at[target]
        vmax = limits[L_VMAX] if vmax_at.size == 0 else vmax_at[target]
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
        vmin = limits[L_VMIN] if vmin_at.size == 0 else vmin_at[goal_cell]
        vmax = limits[L_VMAX] if vmax_at.size == 0 else vmax_at[goal_cell]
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


# arguments of the types static_ok passes to new_moves, for core.prepare
NEW_MOVES_TYPES = (np.zeros(1, np.int64), np.zeros(1, np.int32), np.zeros(1, np.int64),
                   np.zeros((1, 1), np.int8), np.zeros(1, np.int64), np.zeros(1, np.int64),
                   np.zeros(1, np.int64), (1, 1, 1))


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
def _expand_states(cells, ls, vcs, headings, ts, rows, status, win_ptr, win_idx, rule, limits,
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


_EMPTY = Successors(
    parent=np.zeros(0, np.int64),
    offset=np.zeros(0, np.int64),
    target=np.zeros(0, np.int64),
    goal_distance=np.zeros(0),
    l=np.zeros(0, np.int64),
    v=np.zeros(0),
    step_time=np.zeros(0),
    step_length=np.zeros(0),
)
