"""Candidate successors and the dynamic constraints of eq. 36-53, vectorized.

This module is the one place the search's motion rule lives (docs/architecture.md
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

Compiled (numba, in ``core.py`` with all of the search's compiled code):
``core.state_successors`` is the rule for one state, called by the search
loop and, through :meth:`SuccessorGenerator.expand`,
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
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..geometry.world import World
from ..scenario import Scenario
from .core import TOL, Limit, Moves, Rule, allocate, expand_states, new_moves
from .space import SearchSpace
from .table import CellTable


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
        # the scenario's own world (built once, shared with the verifier), without movers
        self.static_world = scenario.world.static_view() if static else None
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
        self.goal_distance_at = _goal_distances(pts, space.shape, self.goal_point)  # eq. 60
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
            self._test_points(np.unique(cells[todo]))
            known = self._point_state[cells]
        return known > 0

    def _test_points(self, fresh: np.ndarray) -> None:
        """Test grid points not tested yet, each once (``fresh``: distinct)."""
        if self.static_world is None:
            self._point_state[fresh] = 1
        else:
            self._point_state[fresh] = self.static_world.points_free(self.points[fresh], 0.0)

    @property
    def point_free(self) -> np.ndarray:
        """(n_cells,) whether each grid point is outside every static obstacle (all of them)."""
        todo = np.flatnonzero(self._point_state < 0)
        chunk = 200_000
        for a in range(0, todo.size, chunk):  # distinct already: no np.unique
            self._test_points(todo[a : a + chunk])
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
        search first asks for it, all new pairs in one vectorized pass (one segment
        test for all of them)."""
        table = self.static_table
        rows = table.rows(cells)
        status = table.data[rows, off]
        if (status < 0).any():
            self._settle(np.asarray(cells, np.int64), rows, np.asarray(off, np.int64))
            status = table.data[rows, off]
        return status > 0

    def fill_static(self, cells: np.ndarray, counts: Sequence[int] | np.ndarray,
                    off: np.ndarray) -> None:
        """Compute the static status of the moves of each grid point ``cells[i]`` along
        its next ``counts[i]`` offsets of ``off`` (the search's requests: a few hundred
        grid points and their turn windows), as :meth:`static_ok` does, without
        reading them back."""
        cells = np.asarray(cells, np.int64)
        rows = np.repeat(self.static_table.rows(cells), counts)
        self._settle(np.repeat(cells, counts), rows, np.asarray(off, np.int64))

    def _settle(self, cells: np.ndarray, rows: np.ndarray, off: np.ndarray) -> None:
        """Test and record the pairs (grid point, offset) among these not known yet."""
        table = self.static_table
        # each new pair once; the ones that leave the grid are settled on the way
        new_rows, cell, o = new_moves(cells, rows, off, table.data, self.di, self.dj, self.dk,
                                       self.space.shape)
        if cell.size:
            # the segment test decides alone: a closed segment ending inside an
            # obstacle (or its margin) meets it, so a target's own point test would
            # only repeat it. A target already known to be blocked (the relaxed
            # bound tests every grid point) skips its segment test.
            ok = self._point_state[cell + self.cell_step[o]] != 0
            q = np.flatnonzero(ok)
            if self.static_world is not None and q.size:
                p0 = self.points[cell[q]]
                ok[q] = self.static_world.segments_free_static(p0, p0 + self.disp[o[q]])
            table.data[new_rows, o] = ok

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
    def rule(self) -> Rule:
        """The tables ``core.state_successors`` reads (per offset, per grid point)."""
        empty = np.zeros(0)
        return Rule(cell_step=self.cell_step, length=self.length, dh_abs=self.dh_abs,
                    heading=self.heading,
                    vmin_at=empty if self.vmin_at is None else self.vmin_at,
                    vmax_at=empty if self.vmax_at is None else self.vmax_at)

    @property
    def limits(self) -> np.ndarray:
        """The numbers ``core.state_successors`` reads, by :class:`core.Limit`."""
        sp = self.space
        nan = math.nan
        limits = np.full(len(Limit), nan)
        limits[Limit.VMIN] = nan if self.vmin_const is None else self.vmin_const
        limits[Limit.VMAX] = nan if self.vmax_const is None else self.vmax_const
        limits[Limit.AMAX], limits[Limit.AMIN] = self.a_max, self.a_min
        limits[Limit.YAW], limits[Limit.CLIMB] = self.yaw_rate_max, self.climb_rate_max
        limits[Limit.TURN] = self.max_heading_change
        limits[Limit.DT], limits[Limit.HORIZON], limits[Limit.NT] = sp.dt, sp.horizon, sp.nt
        limits[Limit.GOAL] = self.goal_cell
        limits[Limit.GOAL_SPEED] = nan if self.goal_speed is None else self.goal_speed
        return limits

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
        """Successors of a batch of states (``core.state_successors`` for each, in turn).

        ``Successors.parent`` says which state of the batch each comes from.
        """
        cells = np.asarray(cells, dtype=np.int64)
        headings = np.asarray(headings, dtype=np.int64)
        for c, h in zip(cells.tolist(), headings.tolist(), strict=True):
            off = self.window(h)
            self.static_ok(np.full(off.size, c, dtype=np.int64), off)
        rows = self.static_table.rows(cells)
        cap = cells.size * self.max_successors()
        out = allocate(Moves, cap, filled=False)
        parent = np.empty(cap, np.int64)
        n = expand_states(cells, np.asarray(ls, np.int64), np.asarray(vcs, float), headings,
                           np.asarray(ts, float), rows, self.static_table.data, self.win_ptr,
                           self.win_idx, self.rule, self.limits, out, parent)
        if n == 0:
            return _EMPTY
        offset, target, l, v, step_time = (a[:n] for a in out)
        return Successors(parent=parent[:n].copy(), offset=offset.copy(), target=target.copy(),
                          goal_distance=self.goal_distance_at[target], l=l.copy(), v=v.copy(),
                          step_time=step_time.copy(), step_length=self.length[offset])


# arguments of the types static_ok passes to core.new_moves, for core.prepare
NEW_MOVES_TYPES = (np.zeros(1, np.int64), np.zeros(1, np.int32), np.zeros(1, np.int64),
                   np.zeros((1, 1), np.int8), np.zeros(1, np.int64), np.zeros(1, np.int64),
                   np.zeros(1, np.int64), (1, 1, 1))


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


def _goal_distances(points: np.ndarray, shape: tuple[int, int, int], goal: np.ndarray
                    ) -> np.ndarray:
    """Eq. 60 at every grid point (``points``: :meth:`SearchGrid.all_points`), from the
    squared horizontal distance per (i, j) column and the squared climb per level: the
    same sums, in the same order, as per point, with one temporary of the grid's size."""
    ni, nj, nk = shape
    grid = points.reshape(ni, nj, nk, 3)
    goal = np.asarray(goal, float).reshape(3)
    dx, dy = grid[:, :, 0, 0] - goal[0], grid[:, :, 0, 1] - goal[1]
    dz = grid[0, 0, :, 2] - goal[2]
    return np.sqrt((dx * dx + dy * dy)[:, :, None] + (dz * dz)[None, None, :]).ravel()
