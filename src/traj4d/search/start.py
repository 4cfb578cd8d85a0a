"""Where a search starts: the start state placed in the grid, and its first steps.

The scenario's own start is the grid's origin point, at rest in no direction,
at t = 0: the search starts there as the paper does (record 0 on its grid
point, every offset open). A :class:`~traj4d.problem.PlanningProblem` may start
elsewhere, mid-flight:

* **A time.** The start record's real time is the start's ``t`` and its grid
  time index ``floor(t / dt)`` (PAPER-NOTES 3: the grid time identifies a state
  and caps the step times by the horizon; the real time is what every physical
  test reads, so a moving obstacle is met where it is then).
* **A heading.** The first step obeys the heading-change rule of eq. 41-43 from
  the start's heading, as any later step does from its parent step's: the
  start's heading joins the heading table as one more entry, whose turn window
  (the offsets within ``max_heading_change`` of it) joins the windows, and the
  start record arrives "from" it.
* **A point between grid points.** The start is never moved onto the grid. Its
  first steps go from the start itself to the grid points within the search
  depth N of its nearest grid point, each a straight segment tested exactly
  against the static world (and later, with the others, against the moving
  one), each flown under the successor rule of eq. 36-53 with its own length,
  climb and heading: the rule is the compiled one, given a table of these
  first steps in place of the grid's offsets. The steps that pass are the
  search's first arrivals; each arrives with its step's heading, which joins the
  heading table like the start's (one entry per distinct heading: the steps to
  grid points above and below one another share one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..state import State
from . import core
from .core import TOL, Rule
from .space import SearchSpace
from .successors import SuccessorGenerator

#: a start closer than this to a grid point, relative to the smallest spacing, is on it
ON_GRID = 1e-9

_I, _F = np.zeros(1, np.int64), np.zeros(1)
#: arguments of the types the first steps pass to ``core.expand_states`` (core.prepare)
EXPAND_TYPES = (_I, _I, _F, _I, _F, np.zeros(1, np.int32), np.zeros((1, 1), np.int8), _I, _I,
                Rule(_I, _F, _F, _F, _F, _F), _F, core.allocate(core.Moves, 1), _I)


@dataclass(frozen=True)
class FirstSteps:
    """The first arrivals of a start that is not a grid point: per arrival, its grid
    point, grid time index, speed, step time, past cost, heading (radians), length,
    and the heading it flies as an index of ``step_heading`` (``step``: the
    candidate steps' distinct headings)."""

    target: np.ndarray
    l: np.ndarray
    v: np.ndarray
    step_time: np.ndarray
    g: np.ndarray
    heading: np.ndarray
    length: np.ndarray
    step: np.ndarray
    step_heading: np.ndarray


@dataclass(frozen=True)
class Placement:
    """A start in the grid: its point and nearest grid point, its grid time index, the
    heading table and turn windows the search runs with, and the start record's
    arriving entry in that table (-1: none, every offset open)."""

    state: State
    point: np.ndarray  # (3,) the start itself
    cell: int  # the nearest grid point
    on_grid: bool
    l0: int
    heading: np.ndarray  # the offsets' headings, then the start's and its first steps'
    win_ptr: np.ndarray
    win_idx: np.ndarray
    came: int  # the start's entry in ``heading`` (-1: no heading)
    first: FirstSteps | None  # off the grid: its first steps (None on a grid point)
    first_heading: int  # the first steps' entries begin here in ``heading``

    def window(self, entry: int) -> np.ndarray:
        """The offsets within the turn window of heading ``entry`` (-1: every offset)."""
        w = entry if entry >= 0 else self.win_ptr.size - 2
        return self.win_idx[self.win_ptr[w]:self.win_ptr[w + 1]]


def place(start: State, space: SearchSpace, gen: SuccessorGenerator, *, tan_path_angle: float,
          kd: float, kt: float, moving_free=None) -> Placement:
    """``start`` in the grid of ``space``, with the vehicle's ``tan_path_angle`` (eq. 38)
    and the cost weights ``kd``, ``kt``; ``moving_free(p0, p1, t0, t1, v0, v1)`` tests
    the first steps against what moves (None: nothing does)."""
    point = np.array([start.x, start.y, start.h], float)
    i, j, k = (int(np.asarray(a).reshape(-1)[0]) for a in space.nearest(*point))
    cell = int(space.cell_id(i, j, k))
    spacing = min(space.dl, space.dd, space.dh)
    on_grid = float(np.linalg.norm(gen.points[cell] - point)) <= ON_GRID * spacing
    l0 = int(math.floor(start.t / space.dt + TOL))
    extra: list[float] = []
    came = -1
    if start.heading is not None and (start.path_angle is None or abs(start.path_angle) < 90):
        came = gen.heading.size
        extra.append(_heading_rad(start.heading))
    first = None
    first_heading = gen.heading.size + len(extra)
    if not on_grid:
        first = _first_steps(start, point, (i, j, k), l0, space, gen, bool(extra),
                             tan_path_angle, kd, kt, moving_free)
        extra.extend(first.step_heading.tolist())
    heading = np.concatenate([gen.heading, np.asarray(extra, float)])
    win_ptr, win_idx = _windows(gen, np.asarray(extra, float))
    return Placement(start, point, cell, on_grid, l0, heading, win_ptr, win_idx, came, first,
                     first_heading)


def _heading_rad(degrees: float) -> float:
    """A heading in degrees clockwise from north as the offsets' radians (atan2(dx, dy))."""
    return (math.radians(degrees) + math.pi) % (2 * math.pi) - math.pi


def _windows(gen: SuccessorGenerator, extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The generator's turn windows with one more per ``extra`` heading, before the
    last (every offset) row, in the generator's index form."""
    if extra.size == 0:
        return gen.win_ptr, gen.win_idx
    h = gen.heading
    lim = gen.max_heading_change * (1 + TOL) + TOL
    # every offset within the turn limit of each extra heading, in offset order
    turn = np.abs((h[None, :] - extra[:, None] + math.pi) % (2 * math.pi) - math.pi)
    within = turn <= lim if lim < math.pi else np.ones(turn.shape, bool)
    _, cols = np.nonzero(within)
    ptr, idx = gen.win_ptr, gen.win_idx
    every = idx[ptr[-2]:ptr[-1]]  # the last row: every offset (heading -1)
    sizes = within.sum(axis=1)
    win_ptr = np.concatenate([ptr[:-1], ptr[-2] + np.cumsum(sizes),
                              [ptr[-2] + sizes.sum() + every.size]]).astype(np.int64)
    win_idx = np.concatenate([idx[:ptr[-2]], cols, every]).astype(np.int64)
    return win_ptr, win_idx


def _first_steps(start: State, point: np.ndarray, nearest: tuple[int, int, int], l0: int,
                 space: SearchSpace, gen: SuccessorGenerator, has_heading: bool,
                 tan_path_angle: float, kd: float, kt: float, moving_free) -> FirstSteps:
    """The successor rule from an off-grid start to the grid points within depth N of
    its nearest grid point, each step tested exactly (module docstring)."""
    n = int(max(np.max(np.abs(gen.di)), np.max(np.abs(gen.dj)), np.max(np.abs(gen.dk))))
    axes = [np.arange(max(c - n, 0), min(c + n, size - 1) + 1)
            for c, size in zip(nearest, space.shape, strict=True)]
    ii, jj, kk = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
    cells = np.asarray(space.cell_id(ii, jj, kk), np.int64)
    disp = gen.points[cells] - point
    length = np.linalg.norm(disp, axis=1)
    horiz = np.hypot(disp[:, 0], disp[:, 1])
    dh = np.abs(disp[:, 2])
    keep = (length > 0) & (dh <= tan_path_angle * horiz * (1 + TOL) + TOL)  # eq. 38
    cells, disp, length, dh = cells[keep], disp[keep], length[keep], dh[keep]
    heading = np.arctan2(disp[:, 0], disp[:, 1])
    m = cells.size
    free = np.ones(m, bool)
    if gen.static_world is not None and m:
        free = gen.static_world.segments_free_static(np.repeat(point[None], m, 0),
                                                     gen.points[cells])
    # the compiled rule over a table of these steps: grid point 0 plus ``cell_step``
    # is each target; the start's heading, when it has one, is entry m, past them
    start_entry = np.zeros(0)
    if has_heading:
        assert start.heading is not None
        start_entry = np.array([_heading_rad(start.heading)])
    rule = Rule(cell_step=cells, length=length, dh_abs=dh,
                heading=np.concatenate([heading, start_entry]),
                vmin_at=gen.rule.vmin_at, vmax_at=gen.rule.vmax_at)
    status = np.zeros((1, m + 1), np.int8)
    status[0, :m] = free
    every = np.arange(m, dtype=np.int64)
    # turn windows: entry m (the start's heading) and -1 (none) both open every step
    win_ptr = np.r_[np.zeros(m + 1, np.int64), m, 2 * m].astype(np.int64)
    win_idx = np.concatenate([every, every])
    cap = max(gen.max_successors(), m * (space.nt + 2), 1)
    out = core.allocate(core.Moves, cap, filled=False)
    parent = np.empty(cap, np.int64)
    k = core.expand_states(np.zeros(1, np.int64), np.array([l0], np.int64),
                           np.array([float(start.v)]), np.array([m if has_heading else -1]),
                           np.array([float(start.t)]), np.zeros(1, np.int32), status,
                           win_ptr, win_idx, rule, gen.limits, out, parent)
    off, target = out.offset[:k], out.target[:k]
    lv, vs, step_time = out.l[:k], out.v[:k], out.step_time[:k]
    ok = np.ones(k, bool)
    if moving_free is not None and k:
        p0 = np.repeat(point[None], k, 0)
        ok = np.asarray(moving_free(p0, gen.points[target], np.full(k, float(start.t)),
                                    float(start.t) + step_time, np.full(k, float(start.v)),
                                    vs), bool)
    g = kd * length[off] + kt * step_time
    # steps to the grid points above and below one another share a heading: the
    # heading table (and the turn window each entry gets) holds each heading once
    step_heading, entry = np.unique(heading, return_inverse=True)
    return FirstSteps(target[ok].copy(), lv[ok].copy(), vs[ok].copy(), step_time[ok].copy(),
                      g[ok].copy(), heading[off[ok]].copy(), length[off[ok]].copy(),
                      entry[off[ok]].astype(np.int64), step_heading)
