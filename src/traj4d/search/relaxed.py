"""An obstacle-aware lower bound of the cost-to-go: a shortest path in a relaxed graph.

The closed-form heuristic of eq. 60-79 flies the straight line to the goal, so
in a cluttered space its error is the whole detour around the obstacles, and
under ``kd``-heavy costs (fig. 14) every arrival time at every grid point near
the line looks as good as the next. This bound sees the obstacles.

The relaxed graph keeps only what every search step must satisfy anyway:
nodes are the grid points outside every static obstacle, edges are the depth-N
offsets of eq. 36 that pass eq. 38 (the successor generator's offset table),
and an edge of length L and climb |dH| costs at least

    kd * L + kt * max(L / max(v_max(p), v_max(q)), |dH| / climb_rate_max)

because a step flies at constant acceleration between its end speeds, which
the search clips to ``v_max`` read at the grid points (the start's own speed
counts at the start), and climbs at no more than ``climb_rate_max`` over its
real time (PAPER-NOTES 8). Speeds, headings, time and moving obstacles are
dropped, and segments may cross obstacles but for one test: an edge whose
midpoint is inside a static obstacle or closer than its margin is removed, since
the exact segment test refuses that step too. Every search path is therefore a
path of this graph at no less cost: the graph's shortest path to the goal is an
admissible cost-to-go. The search takes the larger of it and eq. 60-79.

The midpoints of all edges lie on the half-spaced lattice of the grid, so one
point test of that lattice decides every edge; only its points inside some
obstacle's box grown by its margin are tested (all others are free), and the
test is skipped when those number over ``LATTICE_BUDGET``. Without it an edge may jump over a
margin or a thin obstacle between two free grid points, and the bound misses
the whole detour: on fig. 14 the midpoint test cuts the W = 1 expansions about
threefold at equal optimal cost.

Computed by Dijkstra's algorithm backward from the goal, in buckets: every
edge costs at least ``delta`` (the cheapest edge), so the grid points whose
tentative cost lies within ``delta`` of the smallest open one are final
together, and each bucket relaxes all their edges in one numpy pass
(``np.minimum.at``). The grid is padded by N unusable points on every side so
that flat index arithmetic never wraps around an edge of the grid.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..scenario import Scenario
from .space import SearchSpace
from .successors import SuccessorGenerator

SAFETY = 1e-9  # relative: the bound is shaded down so float rounding never overestimates
CHUNK = 4096  # grid points of a bucket relaxed in one numpy pass


def relaxed_cost_to_go(scenario: Scenario, space: SearchSpace, gen: SuccessorGenerator,
                       *, deadline: float = math.inf) -> np.ndarray | None:
    """(n_cells,) the relaxed graph's cheapest cost from each grid point to the goal
    grid point (inf where the goal cannot be reached even there); None when the
    ``time.perf_counter()`` deadline passes first."""
    veh = scenario.vehicle
    kd, kt = scenario.cost.kd, scenario.cost.kt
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

    def edge_cost(p: np.ndarray, q: np.ndarray, off: np.ndarray) -> np.ndarray:
        length = gen.length[off]
        t = np.maximum(length * np.minimum(inv_cap[p], inv_cap[q]), climb_time[off])
        return kd * length + kt * t

    const_cost = None
    if v_const is not None and scenario.start.v <= v_const:
        const_cost = kd * gen.length + kt * np.maximum(gen.length / float(v_const), climb_time)
    v_top = float(1.0 / inv_cap[free].min()) if free.any() else 1.0
    delta = float(np.min(kd * gen.length + kt * np.maximum(gen.length / v_top, climb_time)))

    lattice_free = _lattice_free(space, gen, n, shape, SAMPLES)
    lattice = _lattice_index(shape, SAMPLES) if lattice_free is not None else None

    h = np.full(free.size, np.inf)
    gi, gj, gk = space.goal_index
    goal = ((gi + n) * shape[1] + gj + n) * shape[2] + gk + n
    h[goal] = 0.0
    settled = ~free
    offsets = np.arange(step.size)
    while True:
        if time.perf_counter() > deadline:
            return None
        open_h = np.where(settled, np.inf, h)
        tau = open_h.min()
        if not np.isfinite(tau):
            break
        # every open point within delta of the lowest is final (no edge costs less than
        # delta); `<=` keeps the lowest itself in the bucket when tau + delta rounds to
        # tau (tau huge against delta), which would otherwise settle nothing, for ever
        bucket = (np.flatnonzero(open_h <= tau + delta) if delta > 0
                  else np.array([open_h.argmin()]))
        settled[bucket] = True
        # every p with an edge p -> q into the bucket (q = p + step), a slice of the
        # bucket at a time so that a wide bucket on a large grid stays small in memory
        for a in range(0, bucket.size, CHUNK):
            q = bucket[a : a + CHUNK]
            p = q[:, None] - step[None, :]
            usable = ~settled[p]
            if lattice_free is not None and lattice is not None:
                lp, lq = lattice[p], lattice[q][:, None]
                for k in range(1, SAMPLES):  # the edge's inner sample points
                    usable &= lattice_free[(SAMPLES - k) * lp + k * lq]
            pp = p[usable]
            if pp.size == 0:
                continue
            if const_cost is not None:  # a constant v_max: an edge's cost is its offset's
                cand = (h[q][:, None] + const_cost[None, :])[usable]
            else:
                qq = np.broadcast_to(q[:, None], p.shape)[usable]
                off = np.broadcast_to(offsets[None, :], p.shape)[usable]
                cand = h[qq] + edge_cost(pp, qq, off)
            np.minimum.at(h, pp, cand)
    out = h.reshape(shape)[inner].ravel()
    return out * (1.0 - SAFETY)


LATTICE_BUDGET = 2_000_000  # lattice points tested at most (else edges are kept)
#: an edge is tested at the fractions 1/SAMPLES, ..., (SAMPLES-1)/SAMPLES of its length.
#: 4 (quarter points) prunes far more around margins (fig14 with margin 100 at W = 1:
#: 4,549 -> 165 expansions) but tests 8 times the lattice points: 60^3 worlds paid
#: about 1 s more (60/6/1: 0.98 -> 1.9 s; 60/1000/1: 2.0 -> 2.9 s), so midpoints it is
SAMPLES = 2


def _lattice_free(space: SearchSpace, gen: SuccessorGenerator, n: int,
                  shape: tuple[int, int, int], r: int) -> np.ndarray | None:
    """Whether each point of the lattice ``r`` times finer than the grid is free (flat
    over the padded grid refined ``r`` times, see :func:`_lattice_index`); None when
    there are no static obstacles or the lattice points near them are over budget.

    Only the lattice points inside some obstacle's box grown by its margin are
    tested: every other point is free, so a city of small buildings tests a few
    points per building, not r^3 times the grid."""
    world = gen.static_world
    if world is None:
        return None
    fine = np.array([r * (m - 1) + 1 for m in space.shape])
    near = _lattice_indices_near(space, world.kept_out_boxes(), fine, r)
    if near is None:
        return None
    free = np.ones(r * np.array(shape), bool)
    if near.size:
        a, b, c = np.unravel_index(near, tuple(fine))
        pts = space.to_world(a / r, b / r, c / r)
        blocked = ~world.points_free(pts, 0.0)
        free[a[blocked] + r * n, b[blocked] + r * n, c[blocked] + r * n] = False
    return free.ravel()


def _lattice_indices_near(space: SearchSpace, boxes: np.ndarray, fine: np.ndarray, r: int
                          ) -> np.ndarray | None:
    """Flat indices into the fine lattice (shape ``fine``, spacing 1/r of the grid's) of
    its points inside any of ``boxes`` ``(m, 2, 3)`` (world), or None when they number
    over the budget."""
    if boxes.shape[0] == 0:
        return np.zeros(0, np.int64)
    # the boxes' corners in grid index coordinates (the frame turns x, y only)
    corners = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), -1).reshape(-1, 3)
    pts = boxes[:, corners, [0, 1, 2]]  # (m, 8, 3)
    X, Y = space.frame.xy_to_frame(pts[..., 0], pts[..., 1])
    idx = np.stack([X / space.dl, Y / space.dd + space.j0, pts[..., 2] / space.dh], -1)
    lo = np.maximum(np.ceil(r * idx.min(axis=1) - 1e-9), 0).astype(np.int64)
    hi = np.minimum(np.floor(r * idx.max(axis=1) + 1e-9), fine - 1).astype(np.int64)
    counts = np.prod(np.maximum(hi - lo + 1, 0), axis=1)
    if counts.sum() > LATTICE_BUDGET:
        return None
    out = []
    for (l0, l1, l2), (h0, h1, h2) in zip(lo[counts > 0], hi[counts > 0], strict=True):
        a, b, c = np.meshgrid(np.arange(l0, h0 + 1), np.arange(l1, h1 + 1),
                              np.arange(l2, h2 + 1), indexing="ij")
        out.append(((a * fine[1] + b) * fine[2] + c).ravel())
    return np.unique(np.concatenate(out)) if out else np.zeros(0, np.int64)


def _lattice_index(shape: tuple[int, int, int], r: int) -> np.ndarray:
    """For each flat padded grid point (i, j, k), the flat index of (r i, r j, r k) in
    the padded grid refined ``r`` times: linear, so the point a fraction k / r of the
    way from p to q is at ``(r - k) d[p] + k d[q]``."""
    i, j, k = np.indices(shape).reshape(3, -1)
    return (i * (r * shape[1]) + j) * (r * shape[2]) + k
