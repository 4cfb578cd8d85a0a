"""A lower bound of the time to go that knows the time grid: the speed chains.

A step that is not clipped to a speed limit lasts exactly m grid steps, and its
end speed is ``2 L / (m dt) - V_c`` (eq. 52): the next speed is fixed by the
present one, the step length and an integer. On a fine grid with a coarse time
step this chain cannot hold every speed. Fig. 10's vehicle on a 120^3 grid (cells
of 83 ft, steps of at most 265 ft, dt = 1 s) starting at 60 ft/s never flies
faster than 72 ft/s: from 60 the fastest step ends at 72.5, and from 72.5 every
step ends at 60 or below. Its best path takes 161 s where eq. 60-79 bound 100 s,
and at W = 1 every state within that slack was expanded (288,232 of them).

The bound: speeds are put in ``BINS`` bins, and a step from bin k to bin k' that
takes at least t seconds is an edge (``core.chain_edges``: every test of the
successor rule taken at the speed of the bin most favourable to it, so every
step of the rule is an edge, or a faster one). Each step is credited a gain g:
in the straight-line measure its length, in the measure along a grid axis its
extent along that axis (:data:`MEASURES`); a path to the goal gains at least
the straight-line distance D, or the distance along the axis. Per bin k,
``rate[k]`` is (just above) the highest g / t of any cycle of edges reachable from
k, and ``excess[k]`` the most ``sum(g - rate[k] t)`` over walks of one or more
steps from k, a last step into the goal included. Then every path from a speed
in bin k that gains D lasts at least

    (D - excess[k]) / rate[k]

since no walk gains more than ``excess`` on that rate (bins reached later have
no faster cycle: what they reach, k reaches). ``excess`` is below 0 where every
first step loses, which is what a slow start costs. The search takes, for states
of weight <= 1, ``kd`` times the least path length (the straight line, or the
relaxed graph's shortest path where ``astar.py`` asked for it) plus ``kt`` times
the largest of the four measures' times, and the larger of that and its other
bounds. On the case above the bound from the start is 159 s.

Dropped, so only lower: headings, the climb limits but for eq. 39 at the bin's
lowest speed and the real climb rate, the horizon, obstacles. At the goal grid
point the bound is 0 (no step to take). Off (no bound) under a speed field,
where the limits differ per grid point. Tested in ``tests/search/test_chains.py``
against every successor of the rule and against walks of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .core import (
    CHAIN_SAFETY,
    CHAIN_SLACK,
    Chains,
    chain_edges,
    chain_excess,
    chain_front,
    chain_reach,
)
from .successors import SuccessorGenerator

BINS = 128  # speed bins over [0, v_max]: a bin is under 1 ft/s for fig10's vehicle
BISECTIONS = 16  # halvings of the rate's interval: to 2^-16 of it
MIN_RATE = 1e-3  # of the fastest step: the least rate a bin with a cycle is given
RATE_SLACK = 1e-6  # relative: the rate used is above the cycle found, so walks settle

_I, _F = np.zeros(1, np.int64), np.zeros(1)
#: the kernels chain_bound calls, with arguments of the types it passes (core.prepare)
CHAIN_KERNELS: tuple[tuple[Any, tuple], ...] = (
    (chain_edges, (_F, _F, 2, 1.0, 0.0, 1.0, 1.0, -1.0, 1.0, 2, np.zeros((1, 1, 1)))),
    (chain_excess, (_I, _I, _F, _F, _F, _F)),
    (chain_reach, (_I, _I, 2)),
    (chain_front, (np.zeros((1, 1, 1)), _F)))


#: the measures of distance to the goal a path must cover: the straight line, and
#: its extents along the grid's axes (a step covers at most its length, and at most
#: its own extent along each axis)
MEASURES = ("line", "along x", "along y", "along h")


@dataclass(frozen=True)
class ChainBound:
    """Per measure of distance (:data:`MEASURES`) and speed bin of width
    ``bin_width``: the fastest sustainable ``rate`` (0: no bound from there) and the
    ``excess`` distance a walk can gain on it; the grid's spacings and goal indices."""

    bin_width: float
    rate: np.ndarray  # (4, BINS)
    excess: np.ndarray  # (4, BINS)
    spacing: np.ndarray  # (3,) dL, dD, dH
    goal: np.ndarray  # (3,) the goal grid point's indices
    strides: np.ndarray  # (2,) flat index strides of i and j

    def arrays(self, path_length: np.ndarray | None = None) -> Chains:
        """The compiled loop's view (``core.Chains``), with the relaxed graph's shortest
        path lengths per grid point when given (a path is no shorter)."""
        lengths = path_length if path_length is not None else np.zeros(0)
        return Chains(self.rate, self.excess, self.spacing, self.goal, self.strides, lengths)

    @property
    def v_max(self) -> float:
        """The vehicle's v_max: the last bin's bottom."""
        return self.bin_width * (self.rate.shape[1] - 1)

    def slower_than(self, v: float, fraction: float) -> bool:
        """Whether the straight line's rate from speed ``v`` is at most ``fraction`` of
        v_max."""
        k = int(max(v, 0.0) / self.bin_width)
        return k < self.rate.shape[1] and 0 < self.rate[0, k] <= fraction * self.v_max

    def cost_to_go(self, cells: np.ndarray, d: np.ndarray, v: np.ndarray, kd: float,
                   kt: float, path_length: np.ndarray | None = None) -> np.ndarray:
        """The bound's least cost to go from grid points ``cells`` at straight-line
        distance ``d`` from the goal and speed ``v`` (``core._chain_cost``, vectorized):
        ``kd`` times the least length (``d``, or the relaxed graph's shortest path
        ``path_length`` per grid point) plus ``kt`` times the chains' least time."""
        cells, d, v = np.broadcast_arrays(np.asarray(cells, np.int64), np.asarray(d, float),
                                          np.asarray(v, float))
        far = d if path_length is None else np.maximum(d, path_length[cells])
        i, rest = np.divmod(cells, self.strides[0])
        j, k = np.divmod(rest, self.strides[1])
        along = [far, *(np.abs(x - g) * s for x, g, s in
                        zip((i, j, k), self.goal.tolist(), self.spacing.tolist(), strict=True))]
        kb = np.floor(np.maximum(v, 0.0) / self.bin_width).astype(np.int64)
        inside = kb < self.rate.shape[1]
        kb = np.minimum(kb, self.rate.shape[1] - 1)
        best = np.zeros(d.shape)
        for a, dist in enumerate(along):  # rates are 0 or well above 0 (MIN_RATE)
            rate, excess = self.rate[a, kb], self.excess[a, kb]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(rate > 0, (dist - excess) / rate, 0.0)
            best = np.maximum(best, t)
        at_goal = (i == self.goal[0]) & (j == self.goal[1]) & (k == self.goal[2])
        return np.where(inside & ~at_goal, (kd * far + kt * best) * (1.0 - CHAIN_SAFETY), 0.0)


def chain_bound(gen: SuccessorGenerator) -> ChainBound | None:
    """The speed-chain bound of ``gen``'s rule, or None where it does not apply
    (a speed field, or a vehicle that cannot move)."""
    if gen.vmin_const is None or gen.vmax_const is None or not float(gen.vmax_const) > 0:
        return None
    rate, excess = np.zeros((len(MEASURES), BINS)), np.zeros((len(MEASURES), BINS))
    table = step_table(gen)
    for a in range(len(MEASURES)):
        found = _measure(gen, table, a)
        if found is None:  # a cycle above its rate: the bisection was wrong, no bound
            return None
        rate[a], excess[a] = found
    sp = gen.space
    ny, nh = sp.shape[1], sp.shape[2]
    return ChainBound(bin_width=_bin_width(gen), rate=rate, excess=excess,
                      spacing=np.array([sp.dl, sp.dd, sp.dh], float),
                      goal=np.array(sp.goal_index, np.int64),
                      strides=np.array([ny * nh, nh], np.int64))


def _bin_width(gen: SuccessorGenerator) -> float:
    return _speed_limits(gen)[1] / (BINS - 1)  # the last bin holds v_max


def _speed_limits(gen: SuccessorGenerator) -> tuple[float, float]:
    """The constant v_min and v_max (the bound needs both)."""
    if gen.vmin_const is None or gen.vmax_const is None:
        raise ValueError("the speed-chain bound needs a constant v_min and v_max")
    return float(gen.vmin_const), float(gen.vmax_const)


def step_table(gen: SuccessorGenerator
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The least time of a step between speed bins (``core.chain_edges``),
    ``best[k, k2, p]``, per kind of step p (each distinct length, least climb time
    and extents along the axes): those lengths, climb times and (kinds, 4) gains in
    each of :data:`MEASURES`."""
    sp = gen.space
    extents = np.abs(np.c_[gen.di, gen.dj, gen.dk]) * np.array([sp.dl, sp.dd, sp.dh], float)
    climb = gen.dh_abs / gen.climb_rate_max
    kinds = np.unique(np.c_[gen.length, climb, extents], axis=0)
    length, climb_time = np.ascontiguousarray(kinds[:, 0]), np.ascontiguousarray(kinds[:, 1])
    gains = np.c_[length, kinds[:, 2:]]
    best = np.full((BINS, BINS, length.size), np.inf)
    chain_edges(length, climb_time, BINS, _bin_width(gen), *_speed_limits(gen),
                float(gen.a_max), float(gen.a_min), float(sp.dt),
                int(sp.nt), best)
    return best, length, climb_time, gains


def _measure(gen: SuccessorGenerator, table: tuple, measure: int
             ) -> tuple[np.ndarray, np.ndarray] | None:
    """One measure's (rate, excess) per bin, from the :func:`step_table`."""
    best, length, climb_time, gains = table
    gain = np.ascontiguousarray(gains[:, measure])
    if not np.any(gain > 0):  # no step moves along this axis (a flat grid): no bound
        return np.zeros(BINS), np.zeros(BINS)
    w, vmax = _bin_width(gen), _speed_limits(gen)[1]
    src, dst, dist, tau = chain_front(best, gain)
    reach = chain_reach(src, dst, BINS)
    rate = _cycle_rates(src, dst, dist, tau, reach)
    # what a last step adds: into the goal at any speed it can reach, crediting its
    # whole gain; no step of length L from a speed below the bin's top is faster
    top = (np.arange(BINS) + 1.0) * w
    v_end = np.minimum(vmax, np.sqrt(top[:, None] ** 2 + 2 * gen.a_max * length[None, :]))
    t_last = np.maximum(2 * length[None, :] / (top[:, None] + v_end), climb_time[None, :])
    last = (gain[None, :] - rate[:, None] * t_last * (1 - CHAIN_SLACK)).max(axis=1)
    # the most a walk gains from each bin, stopping anywhere (the empty walk gains 0)
    walk, settled = chain_excess(src, dst, dist, tau, rate, np.maximum(last, 0.0))
    if not settled:
        return None
    # a path to the goal takes at least one step: the most a first step and any walk
    # after it gain, which is below 0 where every step loses (a slow start); the
    # edges come sorted by source, so one reduceat per bin that has any
    excess = last.copy()
    if src.size:
        starts = np.flatnonzero(np.r_[True, src[1:] != src[:-1]])
        first = np.maximum.reduceat(dist - rate[src] * tau + walk[dst], starts)
        excess[src[starts]] = np.maximum(excess[src[starts]], first)
    return rate, excess


def _cycle_rates(src: np.ndarray, dst: np.ndarray, dist: np.ndarray, tau: np.ndarray,
                 reach: np.ndarray) -> np.ndarray:
    """Per bin, above the highest L / t of any cycle reachable from it (0: none)."""
    nb = reach.shape[0]
    mutual = reach & reach.T
    comp = np.argmax(mutual, axis=1)  # each bin's strongly connected component: its least bin
    own = np.zeros(nb)
    for c in np.unique(comp):
        inner = (comp[src] == c) & (comp[dst] == c)
        if not inner.any():
            continue  # a lone bin without a step back to itself: no cycle
        own[comp == c] = _component_rate(src[inner], dst[inner], dist[inner], tau[inner], nb)
    # the fastest cycle reachable: the most over the components a bin reaches (0:
    # none). A rate near 0 (cycles that gain nothing along this measure) is raised to
    # MIN_RATE of the fastest step, which only weakens the bound (what a walk can gain
    # is taken at the same rate) and keeps it finite
    rate = (reach * own[None, :]).max(axis=1)
    return np.where(rate > 0, np.maximum(rate, MIN_RATE * float(np.max(dist / tau))), 0.0)


def _component_rate(src: np.ndarray, dst: np.ndarray, dist: np.ndarray, tau: np.ndarray,
                    nb: int) -> float:
    """Above the highest cycle ratio L / t of these edges (one strongly connected
    component): the least rate, by bisection, at which no cycle gains."""
    # a step from a bin back into it is a cycle: the fastest is a rate reached
    loops = src == dst
    lo = float(np.max(dist[loops] / tau[loops])) if loops.any() else 0.0
    hi = float(np.max(dist / tau)) * (1 + RATE_SLACK)
    zeros = np.zeros(nb)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        if chain_excess(src, dst, dist, tau, np.full(nb, mid), zeros)[1]:
            hi = mid
        else:
            lo = mid
    return hi * (1 + RATE_SLACK) + math.ulp(hi)
