"""An obstacle-aware lower bound of the cost-to-go: a shortest path in a relaxed graph.

The closed-form heuristic of eq. 60-79 flies the straight line to the goal, so
in a cluttered space its error is the whole detour around the obstacles, and
under ``kd``-heavy costs (fig. 14) every arrival time at every grid point near
the line looks as good as the next. This bound sees the obstacles.

The relaxed graph keeps only what every search step must satisfy anyway:
nodes are the grid points outside every static obstacle, edges are the depth-N
offsets of eq. 36 that pass eq. 38 (the successor generator's offset table),
and an edge of length L and climb |dH| costs at least

    kd * L + kt * max(L / max(v_max(p), v_max(q)), |dH| / climb_rate_max, t_grid)

because a step flies at constant acceleration between its end speeds, which
the search clips to ``v_max`` read at the grid points (the start's own speed
counts at the start), and climbs at no more than ``climb_rate_max`` over its
real time (PAPER-NOTES 8). ``t_grid`` is what the time grid adds
(``core.step_time_bound``): a step not clipped to ``v_min`` lasts a whole
number m of grid steps (eq. 52-53), m at least L / (v_max(q) dt), or longer
when clipped to ``v_max``; a step clipped to ``v_min`` lasts 2 L / (v_c +
v_min(q)); the step into the goal at its speed 2 L / (v_g + v_c). Where a cell
takes 0.84 s at ``v_max`` and the grid step is 1 s (fig10 on a 120^3 grid),
that is a fifth more than L / v_max, and the W = 1 search expands 288,232
states instead of 679,470. Speeds, headings, time and moving obstacles are
dropped, and segments may cross obstacles but for one test: an edge with a
sample point (its midpoint, or its quarter points) inside a static obstacle or
closer than its margin is removed, since the exact segment test refuses that
step too (the point is tested by that same compiled test, as the segment from
the point to itself). Every search path is therefore a
path of this graph at no less cost: the graph's shortest path to the goal is an
admissible cost-to-go. The search takes the larger of it and eq. 60-79.

The points a k-th r-th of the way along every edge lie on the lattice r times
finer than the grid, so one point test of that lattice decides every edge; only
its points inside some obstacle's box grown by its margin are tested (all others
are free). r is 4 where that lattice has few such points (FINE_BUDGET), else 2,
and the test is skipped when even the midpoints' lattice has too many
(LATTICE_BUDGET). Without it an edge may jump over a margin or a thin obstacle
between two free grid points, and the bound misses the whole detour: on fig. 14
the midpoint test cuts the W = 1 expansions about threefold at equal optimal
cost, and with a 100 ft margin the quarter points cut them from 4,549 to 165
(measured with edges costing L / v_max, before the time grid's bound).

Computed by Dijkstra's algorithm backward from the goal, in buckets: every
edge costs at least ``delta`` (the cheapest edge), so the grid points whose
tentative cost lies within ``delta`` of the smallest open one are final
together, and each bucket relaxes all their edges at once (``core.relax_buckets``,
compiled: about 300 edges per grid point, half a billion on a 120^3 grid, far too
many for a numpy pass per bucket). The grid is padded by N unusable points on every side so
that flat index arithmetic never wraps around an edge of the grid.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..scenario import Scenario
from .core import (
    Costing,
    Edges,
    Frontier,
    Lattice,
    entry_point,
    relax_buckets,
    step_time_bound,
)
from .space import SearchSpace
from .successors import SuccessorGenerator

#: arguments of the types relaxed_cost_to_go passes to core.relax_buckets (core.prepare)
_I, _F = np.zeros(1, np.int64), np.zeros(1)
RELAX_TYPES = (Frontier(_F, np.zeros(1, bool), _I, _I, _I), Edges(_I, _F, _F, _F, _F, _F),
               Lattice(np.zeros(1, bool), _I, 2), Costing(1.0, 1.0, 1.0, 1.0, 0.0, _F, 1, 1.0),
               1)
SAFETY = 1e-9  # relative: the bound is shaded down so float rounding never overestimates
ROUNDS = 32  # buckets settled between two looks at the clock


def relaxed_cost_to_go(scenario: Scenario, space: SearchSpace, gen: SuccessorGenerator,
                       *, deadline: float = math.inf, lengths: bool = False
                       ) -> np.ndarray | None:
    """(n_cells,) the relaxed graph's cheapest cost from each grid point to the goal
    grid point (inf where the goal cannot be reached even there); None when the
    ``time.perf_counter()`` deadline passes first. ``lengths``: the shortest path's
    length instead (edges cost their length), which the speed-chain bound of
    ``chains.py`` pairs with its own least time."""
    return RelaxedJob(scenario, space, gen, lengths=lengths).advance(deadline)


class RelaxedJob:
    """:func:`relaxed_cost_to_go` as work that a deadline may interrupt and a later
    call continue: :meth:`advance` goes on from where the last call stopped, and
    each call makes progress (at least one part of the work) before it looks at the
    clock. The result does not depend on where the calls stopped."""

    def __init__(self, scenario: Scenario, space: SearchSpace, gen: SuccessorGenerator,
                 *, lengths: bool = False) -> None:
        self._steps = _relaxed_steps(scenario, space, gen, lengths)
        self.result: np.ndarray | None = None

    def advance(self, deadline: float = math.inf) -> np.ndarray | None:
        """The bound once computed; None when ``deadline`` passed first (call again)."""
        while self.result is None:
            try:
                next(self._steps)
            except StopIteration as done:
                self.result = done.value
                break
            if time.perf_counter() > deadline:
                return None
        return self.result


def _relaxed_steps(scenario: Scenario, space: SearchSpace, gen: SuccessorGenerator,
                   lengths: bool):
    """The work of :class:`RelaxedJob`, yielding where it may stop; returns the bound."""
    veh = scenario.vehicle
    kd, kt = (1.0, 0.0) if lengths else (scenario.cost.kd, scenario.cost.kt)
    ni, nj, nk = space.shape
    n = int(max(np.max(np.abs(gen.di)), np.max(np.abs(gen.dj)), np.max(np.abs(gen.dk)), 1))
    shape = (ni + 2 * n, nj + 2 * n, nk + 2 * n)
    inner = (slice(n, n + ni), slice(n, n + nj), slice(n, n + nk))

    free_box = np.zeros(shape, dtype=bool)
    free_box[inner] = gen.point_free.reshape(space.shape)
    free = free_box.ravel()
    step = (gen.di * shape[1] + gen.dj) * shape[2] + gen.dk  # flat offset p -> q

    # per-point speed cap: v_max read at the grid point, the start speed at the start
    v_const = veh.v_max.constant  # None for a speed field
    if v_const is not None:
        cap_inner = np.full(space.shape, float(v_const))
    else:  # the generator has read the field at every grid point already
        cap_inner = np.asarray(gen.vmax_at).reshape(space.shape).copy()
    cap_inner[space.start_index] = max(cap_inner[space.start_index], scenario.start.v)
    inv_cap_box = np.zeros(shape)
    inv_cap_box[inner] = 1.0 / np.maximum(cap_inner, 1e-12)
    inv_cap = inv_cap_box.ravel()
    climb_time = gen.dh_abs / veh.climb_rate_max

    # v_min per point (the step clipped to it is the fastest slow step)
    vmin_c = veh.v_min.constant
    vmin_at = np.zeros(0)
    if vmin_c is None:
        vmin_box = np.zeros(shape)
        vmin_box[inner] = np.asarray(gen.vmin_at).reshape(space.shape)
        vmin_at = vmin_box.ravel()
    vg = math.nan if scenario.goal.v is None else float(scenario.goal.v)
    gi, gj, gk = space.goal_index
    goal = ((gi + n) * shape[1] + gj + n) * shape[2] + gk + n
    dt = float(space.dt)

    const_cost, goal_cost = None, None
    if v_const is not None and vmin_c is not None and scenario.start.v <= v_const:
        inv = 1.0 / max(float(v_const), 1e-12)

        def offset_costs(v_goal: float) -> np.ndarray:
            t = [step_time_bound(float(ln), float(c), inv, inv, float(vmin_c), dt, v_goal)
                 for ln, c in zip(gen.length.tolist(), climb_time.tolist(), strict=True)]
            return kd * gen.length + kt * np.array(t)

        const_cost = offset_costs(math.nan)
        if not math.isnan(vg):
            goal_cost = offset_costs(vg)
    v_top = float(1.0 / inv_cap[free].min()) if free.any() else 1.0
    delta = float(np.min(kd * gen.length + kt * np.maximum(gen.length / v_top, climb_time)))

    samples, lattice_free = sample_lattice(space, gen, n, shape)
    lattice = _lattice_index(shape, samples) if lattice_free is not None else None
    yield

    h = np.full(free.size, np.inf)
    h[goal] = 0.0
    settled = ~free
    frontier = np.empty(free.size, np.int64)  # each point enters once, when first reached
    frontier[0] = goal
    state = Frontier(h, settled, frontier, np.array([1 if free[goal] else 0], np.int64),
                     np.empty_like(frontier))
    edges = Edges(step.astype(np.int64), gen.length.astype(float), climb_time.astype(float),
                  inv_cap, const_cost if const_cost is not None else np.zeros(0),
                  goal_cost if goal_cost is not None else np.zeros(0))
    on_lattice = Lattice(lattice_free if lattice_free is not None else np.zeros(0, bool),
                         lattice if lattice is not None else np.zeros(0, np.int64), samples)
    costing = Costing(float(kd), float(kt), delta, dt, float(vmin_c or 0.0), vmin_at,
                      int(goal), vg)
    args = (state, edges, on_lattice, costing, ROUNDS)
    relax = entry_point(relax_buckets, args)  # numba's typing of the tuples once, not per call
    while not relax(*args):
        yield
    out = h.reshape(shape)[inner].ravel()
    return out * (1.0 - SAFETY)


#: an edge is tested at the fractions 1/r, ..., (r-1)/r of its length, r = 4 (quarter
#: points) when at most FINE_BUDGET points of that lattice lie near obstacles, else 2
#: (midpoints) when at most LATTICE_BUDGET do, else not at all. Quarter points prune
#: far more around margins (docs/architecture.md, "Lower bounds at W <= 1")
#: but test 8 times the points: on 60^3 worlds that was about a second more, so they
#: are kept to the small grids where they cost tens of milliseconds
FINE_BUDGET = 150_000
LATTICE_BUDGET = 2_000_000
FINE_ARRAY = 2**25  # the quarter points' lattice is held whole: at most this many points


def bytes_needed(space: SearchSpace, gen: SuccessorGenerator) -> int:
    """About the most memory :func:`relaxed_cost_to_go` holds at once: per padded grid
    point its cost, flags, queues and lattice index (41 bytes) and its lattice points
    (64 or 8 flags), and the indices and coordinates of the lattice points near
    obstacles (at most LATTICE_BUDGET of them, about 160 bytes each); the point tests'
    own temporaries are bounded by the world (``geometry.world.PAIR_BUDGET``)."""
    n = int(max(np.max(np.abs(gen.di)), np.max(np.abs(gen.dj)), np.max(np.abs(gen.dk)), 1))
    points = math.prod(m + 2 * n for m in space.shape)
    lattice = 64 if 64 * points <= FINE_ARRAY else 8
    near = 0
    if gen.static_world is not None:
        boxes = gen.static_world.kept_out_boxes()
        if boxes.shape[0]:
            fine = np.array([2 * (m - 1) + 1 for m in space.shape])
            near = int(min(_index_boxes(space, boxes, fine, 2)[2].sum() * 8, LATTICE_BUDGET))
    return points * (41 + lattice) + 160 * near


def sample_lattice(space: SearchSpace, gen: SuccessorGenerator, n: int,
                   shape: tuple[int, int, int]) -> tuple[int, np.ndarray | None]:
    """The samples per edge r and the r-times finer lattice's free points (flat over the
    padded grid, :func:`_lattice_free`), or (2, None) when no lattice is tested."""
    for r, budget in ((4, FINE_BUDGET), (2, LATTICE_BUDGET)):
        if r > 2 and r**3 * math.prod(shape) > FINE_ARRAY:
            continue  # the quarter points' lattice of a large grid is too large to hold
        free = _lattice_free(space, gen, n, shape, r, budget)
        if free is not None:
            return r, free
    return 2, None


def _lattice_free(space: SearchSpace, gen: SuccessorGenerator, n: int,
                  shape: tuple[int, int, int], r: int,
                  budget: int = LATTICE_BUDGET) -> np.ndarray | None:
    """Whether each point of the lattice ``r`` times finer than the grid is free (flat
    over the padded grid refined ``r`` times, see :func:`_lattice_index`); None when
    there are no static obstacles or the lattice points near them are over ``budget``.

    Only the lattice points inside some obstacle's box grown by its margin are
    tested: every other point is free, so a city of small buildings tests a few
    points per building, not r^3 times the grid."""
    world = gen.static_world
    if world is None:
        return None
    fine = np.array([r * (m - 1) + 1 for m in space.shape])
    near = _lattice_indices_near(space, world.kept_out_boxes(), fine, r, budget)
    if near is None:
        return None
    return _free_lattice(space, world, near, fine, n, shape, r)


def _free_lattice(space: SearchSpace, world, near: np.ndarray, fine: np.ndarray, n: int,
                  shape: tuple[int, int, int], r: int) -> np.ndarray:
    """The padded fine lattice's free points, testing only ``near`` (flat fine indices)."""
    free = np.ones(r * np.array(shape), bool)
    if near.size:
        a, b, c = np.unravel_index(near, tuple(fine))
        pts = np.ascontiguousarray(space.to_world(a / r, b / r, c / r))
        # each point as the segment to itself: the search's own exact static test, which
        # refuses a point inside an obstacle, within its margin, or touching a mesh
        blocked = ~world.segments_free_static(pts, pts)
        free[a[blocked] + r * n, b[blocked] + r * n, c[blocked] + r * n] = False
    return free.ravel()


def _lattice_indices_near(space: SearchSpace, boxes: np.ndarray, fine: np.ndarray, r: int,
                          budget: int = LATTICE_BUDGET) -> np.ndarray | None:
    """Flat indices into the fine lattice (shape ``fine``, spacing 1/r of the grid's) of
    its points inside any of ``boxes`` ``(m, 2, 3)`` (world), or None when they number
    over ``budget``."""
    if boxes.shape[0] == 0:
        return np.zeros(0, np.int64)
    lo, hi, counts = _index_boxes(space, boxes, fine, r)
    if counts.sum() > budget:
        return None
    # marked on the lattice (no larger than the free lattice the caller holds), read in
    # order: the sorted indices of the points in any box
    marked = np.zeros(tuple(fine), bool)
    for (l0, l1, l2), (h0, h1, h2) in zip(lo[counts > 0], hi[counts > 0], strict=True):
        marked[l0:h0 + 1, l1:h1 + 1, l2:h2 + 1] = True
    return np.flatnonzero(marked)


def _index_boxes(space: SearchSpace, boxes: np.ndarray, fine: np.ndarray, r: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per box ``(m, 2, 3)`` (world), the fine lattice's index box [lo, hi] holding it
    and how many lattice points that is."""
    # the boxes' corners in grid index coordinates (the frame turns x, y only)
    corners = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), -1).reshape(-1, 3)
    pts = boxes[:, corners, [0, 1, 2]]  # (m, 8, 3)
    X, Y = space.frame.xy_to_frame(pts[..., 0], pts[..., 1])
    idx = np.stack([X / space.dl, Y / space.dd + space.j0, pts[..., 2] / space.dh], -1)
    lo = np.maximum(np.ceil(r * idx.min(axis=1) - 1e-9), 0).astype(np.int64)
    hi = np.minimum(np.floor(r * idx.max(axis=1) + 1e-9), fine - 1).astype(np.int64)
    return lo, hi, np.prod(np.maximum(hi - lo + 1, 0), axis=1)


def _lattice_index(shape: tuple[int, int, int], r: int) -> np.ndarray:
    """For each flat padded grid point (i, j, k), the flat index of (r i, r j, r k) in
    the padded grid refined ``r`` times: linear, so the point a fraction k / r of the
    way from p to q is at ``(r - k) d[p] + k d[q]``."""
    i, j, k = np.indices(shape).reshape(3, -1)
    return (i * (r * shape[1]) + j) * (r * shape[2]) + k
