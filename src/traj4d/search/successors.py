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
  per grid point and offset when the search first asks for it, a whole batch's
  new moves in one call) and, in ``astar.py``, outside every moving obstacle at
  the times it is flown.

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
        self.v_min_field = veh.v_min
        self.v_max_field = veh.v_max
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
        self._window_offsets = [np.r_[np.arange(a, b), np.arange(c, d)].astype(np.int64)
                                for a, b, c, d in self.windows.tolist()]
        self._point_state = np.full(space.n_cells, -1, dtype=np.int8)  # -1 unknown, 0, 1
        # static move status per (grid point, offset), filled lazily: -1 unknown, 0, 1
        self._status = CellTable(space.n_cells, self.heading.size, -1, np.int8)
        pts = space.all_points()
        self.points = pts  # (n_cells, 3) world coordinates of every grid point
        self.goal_distance_at = np.linalg.norm(pts - self.goal_point, axis=1)  # eq. 60
        self.vmin_at = None if veh.v_min.is_constant else veh.v_min.value(*pts.T)
        self.vmax_at = None if veh.v_max.is_constant else veh.v_max.value(*pts.T)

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
                pts = self.space.to_world(*self.space.unravel(fresh))
                self._point_state[fresh] = self.static_world.points_free(pts, 0.0)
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
        return self._status.n_rows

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
        table = self._status
        rows = table.rows(cells)
        status = table.data[rows, off]
        todo = np.flatnonzero(status < 0)
        if todo.size:
            n_off = self.heading.size
            key = np.unique(cells[todo] * n_off + off[todo])  # each new pair once
            cell, o = key // n_off, key % n_off
            ni, nj, nk = self.space.shape
            ci, cj, ck = self.space.unravel(cell)
            ti, tj, tk = ci + self.di[o], cj + self.dj[o], ck + self.dk[o]
            ok = (ti >= 0) & (ti < ni) & (tj >= 0) & (tj < nj) & (tk >= 0) & (tk < nk)
            q = np.flatnonzero(ok)
            free = self.points_free(cell[q] + self.cell_step[o[q]])
            ok[q[~free]] = False
            q = q[free]
            if self.static_world is not None and q.size:
                p0 = self.points[cell[q]]
                ok[q] = self.static_world.segments_free_static(p0, p0 + self.disp[o[q]])
            table.data[table.rows(cell), o] = ok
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

    def _window_moves(self, headings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(state, offset) for every offset in each state's turn window, state by state
        and, within one, the window's first range then its second."""
        offs = [self._window_offsets[h] for h in headings.tolist()]  # -1: every offset
        off = np.concatenate(offs) if len(offs) > 1 else offs[0]
        state = np.repeat(np.arange(len(offs)), [o.size for o in offs])
        return state, off

    # -- dynamic part, per batch of states -----------------------------------
    def expand(self, cell: int, l: int, vc: float, heading: int, t_real: float) -> Successors:
        """Successors of one state (cell, l) with speed ``vc``, arrived by offset ``heading``
        (an index of the offset table; -1 at the start: no heading yet)."""
        return self.expand_many(
            np.array([cell]), np.array([l]), np.array([vc]), np.array([heading]), np.array([t_real])
        )

    def expand_many(self, cells, ls, vcs, headings, ts) -> Successors:
        """Successors of a batch of states, in one vectorized pass.

        ``Successors.parent`` says which state of the batch each comes from.
        Every constraint on a step is a bound on the successor speed V_s, and V_s
        falls as the time increment m grows (eq. 52), so the feasible increments
        of each offset form at most three runs, computed per offset before any
        successor is enumerated: the first increment when it clips to v_max, the
        unclipped increments, and the first increment that clips to v_min.
        """
        # every move in each state's turn window that the static world allows
        state, off = self._window_moves(np.asarray(headings, dtype=np.int64))
        ok = self.static_ok(np.asarray(cells, dtype=np.int64)[state], off)
        state, off = state[ok], off[ok]
        if off.size == 0:
            return _EMPTY
        target = np.asarray(cells, dtype=np.int64)[state] + self.cell_step[off]
        goal_d = self.goal_distance_at[target]
        vmin = self.vmin_const if self.vmin_const is not None else self.vmin_at[target]
        vmax = self.vmax_const if self.vmax_const is not None else self.vmax_at[target]
        vc, came = vcs[state], headings[state]
        dd, dh = self.length[off], self.dh_abs[off]
        moving = bool((vcs > 0).all())
        with np.errstate(divide="ignore", invalid="ignore"):
            if moving:
                keep = dh * vc <= self.climb_rate_max * dd * (1 + TOL)  # eq. 39
                limit = np.minimum(self.max_heading_change, (self.yaw_rate_max / vc) * dd)
            else:
                keep = (vc <= 0) | (dh * vc <= self.climb_rate_max * dd * (1 + TOL))
                limit = np.where(
                    vc > 0,
                    np.minimum(self.max_heading_change, (self.yaw_rate_max / vc) * dd),
                    self.max_heading_change,
                )  # eq. 43; no rate bound when V_c = 0
            turn = np.abs((self.heading[off] - self.heading[came] + math.pi) % (2 * math.pi)
                          - math.pi)
            ok = turn <= limit * (1 + TOL) + TOL
            if (headings < 0).any():  # no heading yet at the start: no turn limit
                ok |= came < 0
            keep &= ok
        sel = np.flatnonzero(keep)
        if sel.size == 0:
            return _EMPTY
        off, target, goal_d, state = off[sel], target[sel], goal_d[sel], state[sel]
        dd, dh, vc = dd[sel], dh[sel], vc[sel]
        if not np.isscalar(vmin):
            vmin = vmin[sel]
        if not np.isscalar(vmax):
            vmax = vmax[sel]
        l_s = ls[state]
        t_s = ts[state]
        dt = self.space.dt
        amax, amin = self.a_max, self.a_min
        vc2 = vc * vc
        t_left = self.space.horizon - l_s * dt  # eq. 50's cap uses the grid time
        with np.errstate(divide="ignore", invalid="ignore"):
            # eq. 48-49: shortest step time (accelerate at a_max, then hold v_max)
            v_acc = np.sqrt(vc2 + (2 * amax) * dd)
            d_t1 = (vmax * vmax - vc2) / (2 * amax)
            tau_min = np.where(
                dd <= d_t1, (v_acc - vc) / amax, (vmax - vc) / amax + (dd - d_t1) / vmax
            )
            # eq. 50-51: longest step time (decelerate at a_min, then hold v_min)
            v_dec = np.sqrt(np.maximum(vc2 + (2 * amin) * dd, 0.0))
            d_t2 = (vmin * vmin - vc2) / (2 * amin)
            tau_hold = (vmin - vc) / amin + (dd - d_t2) / vmin  # inf when v_min = 0
            tau_max = np.where(dd <= d_t2, (v_dec - vc) / amin, tau_hold)
            m_lo = np.maximum(1.0, np.ceil(tau_min / dt - TOL))
            m_hi = np.minimum(np.floor(np.minimum(tau_max, t_left) / dt + TOL), self.space.nt - l_s)
            # bounds on V_s: eq. 44-45, the real climb rate (PAPER-NOTES 8), the horizon
            two_d = 2 * dd
            v_up = v_acc * (1 + TOL) + TOL
            v_up = np.minimum(v_up, two_d * self.climb_rate_max / dh * (1 + TOL) + TOL - vc)
            v_low = np.maximum(v_dec, two_d / (self.space.horizon - t_s) - vc)
            v_low = v_low * (1 - TOL) - TOL
            v_low = np.where(vc <= 0, np.maximum(v_low, 1e-12), v_low)  # V_s + V_c > 0
            # runs of m: raw V_s > v_max below m_he, < v_min from m_le on (eq. 52-53)
            step_dt = two_d / dt
            m_he = np.ceil(step_dt / (vmax + vc) - TOL)
            m_le = np.floor(step_dt / (vmin + vc) + TOL) + 1
            lead = (m_lo < m_he) & (m_lo <= m_hi) & (vmax >= v_low) & (vmax <= v_up)
            a = np.maximum(np.maximum(m_lo, m_he), np.ceil(step_dt / (v_up + vc) - TOL))
            b = np.minimum(np.minimum(m_hi, m_le - 1), np.floor(step_dt / (v_low + vc) + TOL))
            tail_m = np.maximum(m_le, m_lo)
            tail = (tail_m <= m_hi) & (vmin >= v_low) & (vmin <= v_up)
            n_mid = np.maximum(b - a + 1, 0.0)
        n_mid = np.where(np.isfinite(n_mid), n_mid, 0.0)
        if self.goal_speed is not None:
            # arrivals at the goal only at exactly the goal speed (below)
            into = target == self.goal_cell
            lead, tail = lead & ~into, tail & ~into
            n_mid = np.where(into, 0.0, n_mid)
        counts = (lead + n_mid + tail).astype(np.int64)
        ends = np.cumsum(counts)
        starts = ends - counts
        total = int(ends[-1])
        grp = np.repeat(np.arange(counts.size), counts)
        # each offset's increments, in order: [m_lo if lead], a, a + 1, .., b, [tail_m if tail]
        with np.errstate(invalid="ignore"):
            m = np.arange(total, dtype=float) + (a - lead - starts)[grp]
        first, last = lead & (counts > 0), tail & (counts > 0)
        m[starts[first]] = m_lo[first]
        m[ends[last] - 1] = tail_m[last]
        v0 = vc[grp]
        lo = vmin if np.isscalar(vmin) else vmin[grp]
        hi = vmax if np.isscalar(vmax) else vmax[grp]
        vs = np.minimum(np.maximum(step_dt[grp] / m - v0, lo), hi)  # eq. 52-53
        out = Successors(
            parent=state[grp],
            offset=off[grp],
            target=target[grp],
            goal_distance=goal_d[grp],
            l=l_s[grp] + m.astype(np.int64),
            v=vs,
            step_time=two_d[grp] / (v0 + vs),  # eq. 56-57
            step_length=dd[grp],
        )
        if self.goal_speed is not None:
            out = _concat(out, self._goal_arrivals(into, state, off, target, goal_d, dd, dh,
                                                   vc, vmin, vmax, l_s, t_s))
        return out

    def _goal_arrivals(self, into, state, off, target, goal_d, dd, dh, vc, vmin, vmax, l_s, t_s):
        """Steps into the goal grid point at exactly the goal speed (one per offset)."""
        sel = np.flatnonzero(into)
        if sel.size == 0:
            return _EMPTY
        vg = float(self.goal_speed)
        d, h, v0 = dd[sel], dh[sel], vc[sel]
        lo = vmin if np.isscalar(vmin) else vmin[sel]
        hi = vmax if np.isscalar(vmax) else vmax[sel]
        ok = (vg >= lo * (1 - TOL)) & (vg <= hi * (1 + TOL)) & (vg + v0 > 0)
        ok &= vg * vg >= (v0 * v0 + 2 * self.a_min * d) * (1 - TOL) - TOL  # eq. 44
        ok &= vg * vg <= (v0 * v0 + 2 * self.a_max * d) * (1 + TOL) + TOL  # eq. 45
        step = 2 * d / np.maximum(vg + v0, 1e-300)
        ok &= h <= self.climb_rate_max * step * (1 + TOL) + TOL
        ok &= t_s[sel] + step <= self.space.horizon * (1 + TOL)
        m = np.maximum(1, np.rint(step / self.space.dt)).astype(np.int64)
        ok &= l_s[sel] + m <= self.space.nt
        s = sel[ok]
        return Successors(
            parent=state[s], offset=off[s], target=target[s], goal_distance=goal_d[s],
            l=l_s[s] + m[ok], v=np.full(s.size, vg), step_time=step[ok], step_length=d[ok],
        )


def _concat(a: Successors, b: Successors) -> Successors:
    if len(b) == 0:
        return a
    if len(a) == 0:
        return b
    return Successors(
        *(np.concatenate([getattr(a, f), getattr(b, f)]) for f in Successors.__slots__)
    )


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
