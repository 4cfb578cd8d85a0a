"""Keep-out terms: a separating plane per (segment, obstacle) pair near the path.

For each pair (segment ``k``, obstacle ``j``) near the warm start the NLP carries
a plane ``n . x = b`` (``n``, ``b`` decision variables) with::

    n . p_k >= b + margin,   n . p_{k+1} >= b + margin,   |n|^2 <= 1,
    (margin = the obstacle's safety margin + the solver's small buffer)
    support_j(n, t) <= b     for t = t_k and t = t_{k+1}

``support_j(n, t) = max over the obstacle at time t of n . x`` (:mod:`.shapes`).
Both segment ends lie at distance >= margin on the free side (``|n| <= 1``), the
obstacle on the other, so by convexity the *whole segment* keeps that distance
(not only the nodes), and the condition is exact: a straight segment keeps a
distance from a convex body iff such a plane exists.

A moving obstacle is evaluated at both ends of the segment's time interval
(which depends on ``t_f``). For a rigid translation linear in time over the
interval the swept body is the convex hull of those two poses, so the segment
stays outside at every time; for other motions (track knots inside an interval,
rotation, growth) the plane holds at the interval ends only and the margin plus
the verifier close the gap (the smoother re-solves with larger margins).

With a trust region (``NlpOptions.trust_radius``, :mod:`.corridor`) exactly the
pairs that can bind in it are kept: a fixed obstacle farther from a warm segment
than the region's radius plus its plane margin cannot be reached by that
segment. Without one, pairs far from the warm start (further than
``NlpOptions.neighbourhood`` times the reference length) are left out, the
verifier catching what that misses. Every moving obstacle is paired with every
segment. An obstacle with a time window (``ObstacleSpec.active``) is paired only
with the segments whose times on a path (padded by ``index_window`` of its
duration and one node interval, as the nodes slide in time too) can meet its
window: outside it there is nothing to keep out of. A plane cannot say "only
during the window", so a warm-start segment that crosses a fixed windowed
obstacle (flown while it is absent) gets no plane but a time constraint instead:
it is flown wholly after the window closes (or wholly before it opens, whichever
side the warm start is on). A solution whose timing slides past the padding is
caught by the verifier (exact on the window) and retried, or ``refine_failed``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING, Any, Protocol

import casadi as ca
import numpy as np

from ..geometry.motion import ObstacleSpec
from ..geometry.world import World
from ..trajectory import Trajectory
from .corridor import (
    add_trust_region,
    point_segment_distances,
    segment_box_distances,
    shape_box,
    trust_centres,
)
from .shapes import Shape, shapes_of

if TYPE_CHECKING:
    from .nlp import RefineNLP


NARROWINGS = 6  # halvings of the neighbourhood a crowded world may take (down to 1/64)
#: a trust radius whose bounding spheres meet more than this many times the pair budget
#: is halved before any box is computed (the spheres overcount the boxes' pairs)
SPHERE_SLACK = 4


class PairBudgetError(ValueError):
    """The NLP would hold more (segment, obstacle) pairs than ``NlpOptions.max_pairs``."""

    def __init__(self, pairs: int, budget: int) -> None:
        super().__init__(f"the NLP would hold {pairs:,} keep-out pairs, more than its budget"
                         f" of {budget:,}")
        self.pairs, self.budget = pairs, budget


def add_separating_planes(nlp: RefineNLP, paths: tuple[Trajectory, ...]) -> int:
    """Add the planes of every obstacle to ``nlp``'s problem; return the pair count.

    ``paths``: the warm start's path first, then more paths whose neighbourhoods
    also get planes (their nodes resampled uniformly in time; with a trust region
    only the warm start's counts, as it alone bounds where the nodes go). Sets
    ``nlp.trust_radius``: the trust region's radius in length units, or None.
    """
    N, options = nlp.N, nlp.options
    warm_times = np.linspace(0.0, nlp.warm.t_f, N + 1)
    times_of = [warm_times] + [np.linspace(0.0, q.duration, N + 1) for q in paths[1:]]
    nodes_of = [nlp.warm.points] + [
        q.position_at(times) for q, times in zip(paths[1:], times_of[1:], strict=True)
    ]
    shapes = [(spec, shape) for spec in nlp.scenario.obstacles
              for shape in shapes_of(spec, nlp.start, nlp.L)]

    def select(neighbourhood: float | None) -> list[tuple[ObstacleSpec, Shape, np.ndarray]]:
        out = []
        for spec, shape in shapes:
            ks = np.unique(np.concatenate([
                in_window(spec, times, select_segments(
                    shape, pts, warm_times, not spec.is_fixed, nlp.L, neighbourhood,
                    options.index_window), options.index_window)
                for pts, times in zip(nodes_of, times_of, strict=True)
            ])).astype(int)
            if ks.size:
                out.append((spec, shape, ks))
        return out

    if options.trust_radius is not None:
        # a trust region: the pairs that can bind inside it, exactly (:mod:`.corridor`)
        centres = trust_centres(nlp)
        radius, selected = _select_in_trust(nlp, shapes, centres, warm_times)
        total = sum(ks.size for _, _, ks in selected)
        add_trust_region(nlp, centres, radius)
        nlp.trust_radius = radius * nlp.L
    else:
        nlp.trust_radius = None
        # a crowded world (a city) narrows the neighbourhood until the pairs fit the
        # budget: the verifier then says whether the narrower planes were enough
        neighbourhood = options.neighbourhood
        selected = select(neighbourhood)
        total = sum(ks.size for _, _, ks in selected)
        for _ in range(NARROWINGS):
            if total <= options.max_pairs or neighbourhood is None:
                break
            neighbourhood /= 2
            selected = select(neighbourhood)
            total = sum(ks.size for _, _, ks in selected)
    if total > options.max_pairs:  # before CasADi is asked for it: memory grows with pairs
        raise PairBudgetError(total, options.max_pairs)
    pairs = 0
    for spec, shape, ks in selected:
        cross = crossings(spec, nlp.warm.points, ks)
        if cross.any():
            _flown_outside_window(nlp, spec, ks[cross], warm_times)
            ks = ks[~cross]
            if ks.size == 0:
                continue
        add_planes(nlp, shape, ks, _plane_margin(nlp, spec, shape), warm_times)
        pairs += ks.size
    return pairs


class KeptOut(Protocol):
    """What :func:`add_planes` separates a path from (a :class:`.shapes.Shape`, or another
    vehicle of :mod:`.traffic`), in the NLP's scaled coordinates and on its clock."""

    @property
    def is_fixed(self) -> bool:
        """Whether it stays where it is (then it is evaluated once, at ``t = 0``)."""
        ...

    @property
    def needs_radial(self) -> bool:
        """Whether :meth:`support_terms` takes a ``radial`` quantity (:meth:`radial_sq`)."""
        ...

    def support_terms(self, n: Any, t: Any, radial: Any = None) -> list[Any]:
        """Terms whose maximum bounds ``n . x`` over it at time(s) ``t``."""
        ...

    def radial_sq(self, n: Any, t: Any) -> Any:
        """The square of the radial variable of :meth:`support_terms` (when it needs one)."""
        ...

    def bounding_sphere(self, t: np.ndarray) -> tuple[np.ndarray, float]:
        """World centres ``(len(t), 3)`` and one radius around them."""
        ...


def add_planes(nlp: RefineNLP, body: KeptOut, ks: np.ndarray, margin: float,
               warm_times: np.ndarray) -> None:
    """One separating plane per segment of ``ks`` between it and ``body``: both segment
    ends ``margin`` (length units) on the free side, ``body``'s support at the segment's
    time interval ends (decision variables: ``t_k = k t_f / N``) on the other; the
    initial planes from the warm start (``warm_times``: its node times)."""
    opti, N, P = nlp.opti, nlp.N, nlp.P
    K = ks.size
    n = opti.variable(3, K)
    b = opti.variable(1, K)
    m_hat = margin / nlp.L
    p0, p1 = P[:, ks.tolist()], P[:, (ks + 1).tolist()]
    opti.subject_to(ca.sum1(n * p0) >= b + m_hat)
    opti.subject_to(ca.sum1(n * p1) >= b + m_hat)
    opti.subject_to(opti.bounded(0.25, ca.sum1(n * n), 1))
    if body.is_fixed:
        time_sets: list[Any] = [0.0]
    else:
        time_sets = [nlp.Tf * nlp.T * ca.DM(ks.reshape(1, -1)) / N,
                     nlp.Tf * nlp.T * ca.DM((ks + 1).reshape(1, -1)) / N]
    # initial planes from the warm start
    scaled = (nlp.warm.points - nlp.start) / nlp.L
    n0, b0 = _guess_planes(body, ks, warm_times, m_hat, scaled, nlp.start, nlp.L)
    opti.set_initial(n, n0)
    opti.set_initial(b, b0)
    warm_sets = _warm_time_sets(body.is_fixed, ks, warm_times)
    for tt, tw in zip(time_sets, warm_sets, strict=True):
        radial = None
        if body.needs_radial:
            radial = opti.variable(1, K)
            opti.subject_to(radial >= 0)
            opti.subject_to(radial**2 >= body.radial_sq(n, tt))
            rho0 = np.sqrt(np.asarray(ca.evalf(body.radial_sq(ca.DM(n0), tw))).ravel())
            opti.set_initial(radial, rho0.reshape(1, -1))
        terms = body.support_terms(n, tt, radial)
        opti.subject_to(ca.vec(ca.vertcat(*terms) - ca.repmat(b, len(terms), 1)) <= 0)


def _plane_margin(nlp: RefineNLP, spec: ObstacleSpec, shape: Shape) -> float:
    """The distance a plane keeps the path's nodes from the obstacle: its safety margin,
    plus the solver's own buffer (grown on retries) and a moving obstacle's allowance."""
    options = nlp.options
    speed = shape.top_speed(nlp.scenario.grid.horizon)
    return spec.margin + options.margin + speed * options.moving_margin_time


def _select_in_trust(nlp: RefineNLP, shapes: list[tuple[ObstacleSpec, Shape]],
                     centres: np.ndarray, warm_times: np.ndarray
                     ) -> tuple[float, list[tuple[ObstacleSpec, Shape, np.ndarray]]]:
    """The scaled trust radius and, for it, every (obstacle, segments) pair whose plane can
    bind (a fixed obstacle within the radius plus its margin of a warm segment; a moving
    one with every segment), each narrowed to its time window. The radius starts at
    ``NlpOptions.trust_radius`` and is halved (at most ``NARROWINGS`` times) until the
    pairs fit ``max_pairs``."""
    options = nlp.options
    N = nlp.N
    every = np.arange(N)
    margins = np.array([_plane_margin(nlp, sp, sh) for sp, sh in shapes]) / nlp.L
    fixed = np.array([sp.is_fixed for sp, _ in shapes], bool)
    # the bounding spheres hold the shapes: a cheap lower bound of every (shape, segment)
    # distance at once, which spares the boxes of the shapes it already rules out
    sphere_gap = np.full((len(shapes), N), -np.inf)
    idx = np.flatnonzero(fixed)
    if idx.size:
        spheres = [shapes[i][1].bounding_sphere(warm_times[:1]) for i in idx]
        cs = (np.stack([c[0] for c, _ in spheres]) - nlp.start) / nlp.L
        r = np.array([rad for _, rad in spheres]) / nlp.L
        sphere_gap[idx] = point_segment_distances(cs, centres) - r[:, None]
    box_gap: dict[int, np.ndarray] = {}

    def gaps(i: int) -> np.ndarray:  # lower bounds of shape i's distance to each segment
        if i not in box_gap:
            box = shape_box(shapes[i][1])
            box_gap[i] = np.maximum(segment_box_distances(centres[:-1], centres[1:], box),
                                    sphere_gap[i])
        return box_gap[i]

    def select(rad: float) -> list[tuple[ObstacleSpec, Shape, np.ndarray]]:
        out = []
        reach = rad + margins
        for i in np.flatnonzero(np.any(sphere_gap <= reach[:, None], axis=1)).tolist():
            spec, shape = shapes[i]
            ks = np.flatnonzero(gaps(i) <= reach[i]) if fixed[i] else every
            ks = in_window(spec, warm_times, ks, options.index_window)
            if ks.size:
                out.append((spec, shape, ks))
        return out

    assert options.trust_radius is not None
    radius = start = float(options.trust_radius)
    for _ in range(NARROWINGS):  # skip the radii whose spheres alone are far too many
        if np.sum(sphere_gap <= (radius + margins)[:, None]) <= SPHERE_SLACK * options.max_pairs:
            break
        radius /= 2
    selected = select(radius)
    while (sum(ks.size for _, _, ks in selected) > options.max_pairs
           and radius > start / 2**NARROWINGS):
        radius /= 2
        selected = select(radius)
    return radius, selected


def select_segments(shape: Shape, p: np.ndarray, warm_times: np.ndarray, moving: bool,
                    length: float, neighbourhood: float | None,
                    index_window: float) -> np.ndarray:
    """Segments to pair with an obstacle: those whose segment of ``p`` passes within
    ``neighbourhood * length`` of its bounding sphere, widened by ``index_window * N``
    segments either way (the solution's nodes slide along the path as its speed profile
    changes). ``p``: ``(N+1, 3)`` node positions of a path. Every segment for moving
    obstacles or without a neighbourhood."""
    N = len(p) - 1
    if moving or neighbourhood is None:
        return np.arange(N)
    centres, r = shape.bounding_sphere(warm_times[:1])
    c = centres[0]
    a, d = p[:-1], np.diff(p, axis=0)
    dd = np.einsum("ij,ij->i", d, d)
    s = np.clip(np.einsum("ij,ij->i", c - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    dist = np.linalg.norm(a + s[:, None] * d - c, axis=1) - r
    near = dist <= neighbourhood * length
    if not near.any():
        return np.flatnonzero(near)
    w = int(math.ceil(index_window * N))
    idx = np.flatnonzero(near)
    keep = np.zeros(N, bool)
    for k in idx:
        keep[max(0, k - w):min(N, k + w + 1)] = True
    return np.flatnonzero(keep)


def time_pad(times: np.ndarray, index_window: float) -> float:
    """Seconds by which a path's segment times (node times ``times (N+1,)``) are widened
    when pairing by time: ``index_window`` of its duration plus one node interval (the
    nodes slide in time as the solution's speed profile changes)."""
    duration = float(times[-1] - times[0])
    return index_window * duration + duration / max(len(times) - 1, 1)


def in_window(spec: ObstacleSpec, times: np.ndarray, ks: np.ndarray,
              index_window: float) -> np.ndarray:
    """Those of segments ``ks`` (node times ``times (N+1,)``) that may be flown while the
    obstacle exists: ``[t_k, t_k+1]`` padded by ``index_window`` of the path's duration
    plus one node interval meets its window (all of them without a window)."""
    if spec.active is None or ks.size == 0:
        return ks
    pad = time_pad(times, index_window)
    on, off = spec.active
    keep = (times[ks] - pad <= off) & (times[ks + 1] + pad >= on)
    return ks[keep]


#: seconds a segment kept out of a window in time keeps from its edge (closed windows)
WINDOW_BUFFER = 1e-3


def crossings(spec: ObstacleSpec, nodes: np.ndarray, ks: np.ndarray) -> np.ndarray:
    """Which of segments ``ks`` of ``nodes (N+1, 3)`` meet a fixed obstacle with a time
    window (or come within its margin): no plane separates them from it. All False for
    other obstacles."""
    if spec.active is None or not spec.is_fixed or ks.size == 0:
        return np.zeros(ks.size, bool)
    always = World((replace(spec, active=None),))
    return ~always.segments_free_static(nodes[ks], nodes[ks + 1])


def _flown_outside_window(nlp: RefineNLP, spec: ObstacleSpec, ks: np.ndarray,
                          warm_times: np.ndarray) -> None:
    """Segments ``ks`` flown wholly after ``spec``'s window (those the warm start flies
    past its end) or wholly before it (the others that start before it opens)."""
    assert spec.active is not None
    on, off = spec.active
    N = nlp.N
    after = ks[warm_times[ks + 1] > off]
    before = np.setdiff1d(ks[warm_times[ks] < on], after)
    if after.size:
        nlp.opti.subject_to(nlp.Tf * nlp.T * ca.DM(after.reshape(1, -1)) / N
                            >= off + WINDOW_BUFFER)
    if before.size:
        nlp.opti.subject_to(nlp.Tf * nlp.T * ca.DM((before + 1).reshape(1, -1)) / N
                            <= on - WINDOW_BUFFER)


def _warm_time_sets(fixed: bool, ks: np.ndarray, warm_times: np.ndarray) -> list[Any]:
    """The evaluation times of segments ``ks`` at the warm start's times (one, 0, for a
    fixed body)."""
    if fixed:
        return [0.0]
    return [ca.DM(warm_times[ks].reshape(1, -1)), ca.DM(warm_times[ks + 1].reshape(1, -1))]


def _guess_planes(shape: KeptOut, ks: np.ndarray, warm_times: np.ndarray, m_hat: float,
                  p: np.ndarray, origin: np.ndarray,
                  length: float) -> tuple[np.ndarray, np.ndarray]:
    """Initial planes ``(n (3, K), b (1, K))``: normal from the obstacle's centre to the
    nearest point of each warm-start segment (``p``: scaled nodes), offset between the
    obstacle's support and the segment when they are apart."""
    a, d = p[ks], p[ks + 1] - p[ks]
    tm = 0.5 * (warm_times[ks] + warm_times[ks + 1])
    centres, _ = shape.bounding_sphere(tm)
    c = (centres - origin) / length
    dd = np.einsum("ij,ij->i", d, d)
    s = np.clip(np.einsum("ij,ij->i", c - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    dirs = a + s[:, None] * d - c
    norm = np.linalg.norm(dirs, axis=1)
    dirs = np.where(norm[:, None] > 1e-12, dirs / np.where(norm > 0, norm, 1)[:, None],
                    np.array([0.0, 0.0, 1.0]))
    fixed = shape.is_fixed  # then numbers in, numbers out (no CasADi evaluation)
    n0 = dirs.T if fixed else ca.DM(dirs.T)
    sup = np.full(ks.size, -np.inf)
    for tt in _warm_time_sets(fixed, ks, warm_times):
        for term in shape.support_terms(n0, tt):
            sup = np.maximum(sup, np.asarray(term if fixed else ca.evalf(term), float).ravel())
    side = np.minimum(np.einsum("ij,ij->i", dirs, a), np.einsum("ij,ij->i", dirs, a + d))
    b0 = np.where(side - m_hat > sup, 0.5 * (side - m_hat + sup), sup)
    return dirs.T, b0.reshape(1, -1)
