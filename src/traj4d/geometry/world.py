"""The obstacle world: batch point and segment checks, static and moving (sec. V.A-B).

``World`` is the one place that knows every obstacle. All answers are ``(n,)
bool`` arrays with ``True`` = free (strictly outside every obstacle; touching is
free, PAPER-NOTES 13), except :meth:`World.segment_collisions`, which names the
obstacles hit for messages.

Static obstacles are tested exactly (eq. 6-25), grouped by kernel (the kind
groups below), after an AABB broadphase (:mod:`.broadphase`). Moving obstacles
are tested conservatively over each segment's whole flight (:mod:`.flight`,
constant acceleration) by the adaptive bisection of :mod:`.moving`.

An obstacle with a time window (``ObstacleSpec.active``) is met only by the part
of a flight flown inside its window, an exact sub-flight: a fixed one is tested
exactly as a static one on that sub-segment (:class:`_Windowed`, a static world of
its own per window), a moving one by the bisection over that time only. Neither
is static: they never enter the static structures, nor :meth:`World.static_view`.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .broadphase import Broadphase, box_hair, boxes_meeting, boxes_meeting_each
from .clearance import Clearance, measure
from .distance import mesh_point_distance, mesh_segment_distance
from .flight import Flight
from .group_kernels import CODES as GROUP_CODES
from .group_kernels import group_segments_hit
from .kernels import mesh_segments_hit
from .kinds import Family, ObstacleKind, kind_of, obstacle_at
from .motion import Constant, ObstacleParams, ObstacleSpec, params_at
from .moving import MovingObstacle
from .parts import ConvexParts
from .primitives import MeshObstacle


# -- static groups ------------------------------------------------------------------
class _Group:
    """Static obstacles sharing one kernel family.

    The world -> test-coordinate transforms of all members (each kind's
    ``group_rows``) are folded into one matrix, which a batch of segments (and of
    points, each the segment to itself) is tested against by the compiled
    kernel of :mod:`.group_kernels`, segment by segment on the members whose boxes
    meet it.
    """

    def __init__(self, family: Family, ids: list[int], kinds: list[ObstacleKind],
                 args: list[tuple], aabb: np.ndarray) -> None:
        self.family = family
        self.ids = np.array(ids)
        self.m = len(ids)
        rows = [kd.group_rows(a) for kd, a in zip(kinds, args, strict=True)]
        self.k = max(g.shape[0] for g, _, _ in rows)
        mats, offs = [], []
        for g, off, _ in rows:
            pad = self.k - g.shape[0]
            mats.append(np.concatenate([g, np.zeros((pad, 3))]).T)
            offs.append(np.concatenate([off, np.full(pad, family.pad_offset)]))
        extras = [e for _, _, e in rows if e is not None]
        self.extra = np.stack(extras) if extras else None  # (m, e)
        self.matT = np.ascontiguousarray(np.concatenate(mats, axis=1).T)  # (m * k, 3)
        self.off = np.concatenate(offs)  # (m * k,)
        # the compiled segment test's view of the group (group_kernels.py): the members'
        # boxes (m, 2, 3) grown by a hair, as boxes_meeting grows them
        self.code = GROUP_CODES[family.name]
        pad = box_hair(aabb)[:, None]
        self.box_lo = np.ascontiguousarray(aabb[:, 0] - pad)
        self.box_hi = np.ascontiguousarray(aabb[:, 1] + pad)
        self._extra = (np.ascontiguousarray(self.extra, dtype=float) if self.extra is not None
                       else np.zeros((1, 3)))

    def mark_segment_hits(self, p0: np.ndarray, p1: np.ndarray, members: np.ndarray,
                          hit: np.ndarray) -> None:
        """Set ``hit`` (n,) for the segments ``p0 -> p1`` (n, 3), C-ordered, that enter a
        member's open interior (``members``: indices into the group), the ones whose
        boxes meet the member's only (compiled, :mod:`.group_kernels`)."""
        group_segments_hit(self.code, self.matT, self.off, self._extra, self.k, self.box_lo,
                           self.box_hi, members.astype(np.int64, copy=False), p0, p1, hit)


def _one(args: tuple) -> tuple:
    """Kernel arguments of one parameter row in the one-obstacle-for-all-rows form."""
    return tuple(a[0] if isinstance(a, np.ndarray) and a.ndim >= 2 and a.shape[0] == 1 else a
                 for a in args)


#: rows (segments or points) per spatial chunk of a large batch in a world of more
#: than CROWDED static obstacles: each chunk asks the broadphase for its own box, so
#: its cost follows the obstacles near it (a few obstacles: the batch in one pass)
CHUNK_ROWS = 256
CROWDED = 64
#: (obstacle test rows x batch rows) evaluated densely at once: ~16 MB per temporary
PAIR_BUDGET = 1 << 21
#: segments near one kept-out obstacle above which its cheap bounds run before the
#: exact distances: each bound costs ~40 us a call, an ellipsoid's distance ~2 us a
#: row, and the bounds decide about three rows in four (bench/margins.py: fig10)
SCREEN_ROWS = 96


def _spatial_chunks(lo: np.ndarray, hi: np.ndarray, size: int | None) -> list[np.ndarray]:
    """Row indices in chunks of at most ``size`` (None: one chunk), rows near one another
    together (in the Z order of their boxes' centres), so each chunk's box stays small."""
    n = lo.shape[0]
    if size is None or n <= size:
        return [np.arange(n)]
    c = 0.5 * (lo + hi)
    cmin, span = c.min(axis=0), np.ptp(c, axis=0)
    q = (1023 * (c - cmin) / np.where(span > 0, span, 1.0)).astype(np.uint64)
    key = _spread(q[:, 0]) | (_spread(q[:, 1]) << np.uint64(1)) | (
        _spread(q[:, 2]) << np.uint64(2))
    order = np.argsort(key, kind="stable")
    return [order[a:a + size] for a in range(0, n, size)]


def _spread(v: np.ndarray) -> np.ndarray:
    """The 10 low bits of ``v`` spread to every third bit (a Morton code's share)."""
    v = v & np.uint64(0x3FF)
    for shift, mask in ((16, 0x030000FF), (8, 0x0300F00F), (4, 0x030C30C3), (2, 0x09249249)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def _per_row(args: list[tuple], member: np.ndarray) -> tuple:
    """Kernel arguments of several obstacles of one kind, one row per ``member`` entry
    (an argument every obstacle shares, such as a cuboid's normals, stays shared)."""
    out = []
    for parts in zip(*args, strict=True):
        first = parts[0]
        if all(p is first for p in parts):
            out.append(first)
        elif np.ndim(first) == 1 and np.shape(first)[0] == 1:  # a number per obstacle, (1,)
            out.append(np.concatenate([np.asarray(p, float) for p in parts])[member])
        else:
            out.append(np.stack([np.asarray(p, float) for p in parts])[member])
    return tuple(out)


def _grow(box: np.ndarray, m: float) -> np.ndarray:
    return box if m <= 0 else np.stack([box[0] - m, box[1] + m])


class _KeptApart:
    """A static obstacle with a margin ``m``: where the vehicle must not come within ``m``.

    The kind's cheap tests decide most segments (``margin_bounds``: missing an outer
    shape clears a segment, meeting the inner one breaches); the rest get the exact
    distance (``kind.segment_distance``; meshes: their triangles).
    """

    def __init__(self, index: int, kind: ObstacleKind | None, args: Any,
                 outer: list[tuple[Any, tuple]], inner: tuple[Any, tuple] | None,
                 margin: float, box: np.ndarray) -> None:
        self.index, self.kind, self.args = index, kind, args
        self.outer, self.inner = outer, inner
        self.margin, self.box = margin, box

    def screen(self, p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The cheap bounds: ``(r,) bool`` proven breaches, and the rows still undecided."""
        out = np.zeros(p0.shape[0], bool)
        rows = np.arange(p0.shape[0])
        with np.errstate(all="ignore"):
            for hit, args in self.outer:
                if rows.size:
                    rows = rows[hit(p0[rows], p1[rows], *args)]
            if self.inner is not None and rows.size:
                sure = self.inner[0](p0[rows], p1[rows], *self.inner[1])
                out[rows[sure]] = True
                rows = rows[~sure]
        return out, rows

    @property
    def screened(self) -> bool:
        """Whether :meth:`screen` should run before the exact tests on many rows (not
        when the kind's own margin test starts with its bounds)."""
        return self.kind is None or not self.kind.bounds_within

    def segments_within(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        if self.kind is None:
            return mesh_segment_distance(p0, p1, self.args)[0] < self.margin
        return self.kind.segments_within(p0, p1, np.array([self.margin]), *self.args)

    def points_within(self, pts: np.ndarray) -> np.ndarray:
        if self.kind is None:
            return mesh_point_distance(pts, self.args) < self.margin
        return self.kind.points_within(pts, np.array([self.margin]), *self.args)


class _Windowed:
    """Fixed obstacles sharing one time window ``[on, off]``: present only then.

    They form a static :class:`World` of their own (the window dropped), which tests
    the sub-segment each flight flies inside the window (:meth:`Flight.sub_segments`)
    exactly, margins included. ``ids``: their indices in the outer world, by their
    index in :attr:`world`.
    """

    def __init__(self, window: tuple[float, float], ids: list[int],
                 specs: Sequence[ObstacleSpec]) -> None:
        self.on, self.off = window
        self.ids = list(ids)
        self.world = World(tuple(replace(specs[i], active=None) for i in ids))

    def segments_hit(self, fl: Flight, only: int | None = None) -> np.ndarray:
        """``(n,) bool``: the part of each flight inside the window meets an obstacle
        (only the inner obstacle ``only`` when given)."""
        hit = np.zeros(fl.p0.shape[0], bool)
        rows, lo, hi = fl.within(self.on, self.off)
        if rows.size:
            q0, q1, _, _ = fl.sub_segments(rows, lo, hi)
            hit[rows] = self.world._static_segments_hit(q0, q1, only)
        return hit

    def points_hit(self, pts: np.ndarray, t: np.ndarray, only: int | None = None
                   ) -> np.ndarray:
        """``(n,) bool``: the point is in an obstacle (or its margin) at its time."""
        hit = np.zeros(pts.shape[0], bool)
        rows = np.flatnonzero((t >= self.on) & (t <= self.off))
        if rows.size:
            hit[rows] = self.world._static_points_hit(pts[rows], only)
        return hit


def _by_window(specs: Sequence[ObstacleSpec]) -> list[_Windowed]:
    """The fixed obstacles that have a window, one group per distinct window."""
    groups: dict[tuple[float, float], list[int]] = {}
    for i, s in enumerate(specs):
        if s.active is not None and s.is_fixed:
            groups.setdefault(s.active, []).append(i)
    return [_Windowed(w, ids, specs) for w, ids in groups.items()]


class World:
    """All obstacles of a scenario; ``True`` = free everywhere.

    ``obstacles``: the scenario's :class:`ObstacleSpec` list. Static ones (every
    parameter constant, no time window) are tested exactly; moving ones
    conservatively; windowed ones on the part of each flight inside their window.
    """

    def __init__(self, obstacles: Sequence[ObstacleSpec]) -> None:
        self.specs: tuple[ObstacleSpec, ...] = tuple(obstacles)
        self.names: tuple[str, ...] = tuple(
            s.name or f"{s.kind}[{i}]" for i, s in enumerate(self.specs))
        static = [s.is_static for s in self.specs]
        self._static_ids = [i for i, st in enumerate(static) if st]
        # every obstacle that depends on time: moving ones, and fixed ones with a window
        self._moving_ids = [i for i, st in enumerate(static) if not st]
        self._windowed = _by_window(self.specs)
        self._static: dict[int, Any] = {}  # primitives of the obstacles tested alone (meshes)
        self._row_args: dict[int, tuple] = {}  # kernel arguments (one row) of the others
        self._groups: list[_Group] = []
        self._static_meshes: list[tuple[int, MeshObstacle, np.ndarray]] = []
        self._kept_apart: list[_KeptApart] = []  # static obstacles with a margin
        self._moving = [MovingObstacle(i, self.specs[i]) for i in self._moving_ids
                        if not self.specs[i].is_fixed]
        self._boxes: dict[int, np.ndarray] = {}
        self._parts: dict[int, ConvexParts] = {}  # the obstacles of a parted kind (prisms)
        self._build_static()
        self._broadphase = Broadphase(  # boxes grown by the margins: who may be near
            {i: _grow(self._boxes[i], self.specs[i].margin) for i in self._static_ids}
        ) if self._static_ids else None
        # a few obstacles: one pass over the whole batch (member slices bound the memory)
        self._chunk_rows = CHUNK_ROWS if len(self._static_ids) > CROWDED else None
        # per group, its members with a margin (their segments are tested by distance)
        self._kept_members = {id(g): np.array([self.specs[i].margin > 0 for i in g.ids.tolist()],
                                              bool) for g in self._groups}
        self._distance_args: dict[int, tuple] = {}

    # -- construction ------------------------------------------------------------
    def _build_static(self) -> None:
        """Each kind's static obstacles at once (one rotation pass, exact boxes), then
        the dense groups by kernel family, then the margins."""
        by_kind: dict[str, list[int]] = {}
        for i in self._static_ids:
            by_kind.setdefault(self.specs[i].kind, []).append(i)
        for name, ids in by_kind.items():
            kind = kind_of(name)
            if kind.family is None:  # tested alone, through its primitive (meshes)
                for i in ids:
                    prim = self._static[i] = obstacle_at(self.specs[i], 0.0)
                    self._boxes[i] = prim.aabb()
                continue
            if kind.parted:  # convex parts, each a member of the group (prisms)
                for i in ids:
                    parts = self._parts[i] = kind.parts(self.specs[i])
                    self._boxes[i] = parts.box()
                    self._row_args[i] = (parts,)
                continue
            p = _constant_params([self.specs[i] for i in ids])
            args = kind.args(p)
            boxes = kind.boxes(p, args)
            first = ObstacleParams(p.anchor[:1], p.dims[:1], p.angles[:1])
            per_row = [isinstance(a, np.ndarray) and a.ndim >= 1 and a.shape[0] == len(ids)
                       and not (isinstance(x, np.ndarray) and x.ndim >= 1 and x.shape[0] != 1)
                       for a, x in zip(args, kind.args(first), strict=True)]
            for j, i in enumerate(ids):
                self._boxes[i] = boxes[j]
                self._row_args[i] = tuple(a[j:j + 1] if pr else a
                                          for a, pr in zip(args, per_row, strict=True))
        by_family: dict[str, list[int]] = {}
        families: dict[str, Family] = {}
        for i in self._static_ids:
            kind = kind_of(self.specs[i].kind)
            if kind.family is None:
                self._static_meshes.append((i, self._static[i], self._boxes[i]))
            else:
                by_family.setdefault(kind.family.name, []).append(i)
                families[kind.family.name] = kind.family
        for key, ids in by_family.items():
            members: list[int] = []
            kinds: list[ObstacleKind] = []
            args_of: list[tuple] = []
            member_boxes: list[np.ndarray] = []
            for i in ids:
                kd = kind_of(self.specs[i].kind)
                split = self._parts.get(i)
                for q in range(1 if split is None else split.count):
                    members.append(i)  # a part's member names its obstacle
                    kinds.append(kd)
                    args_of.append(self._row_args[i] if split is None else split.member(q))
                    member_boxes.append(self._boxes[i] if split is None else split.boxes()[q])
            self._groups.append(_Group(families[key], members, kinds, args_of,
                                       np.stack(member_boxes)))
            for i in ids:
                kd, a = kind_of(self.specs[i].kind), self._row_args[i]
                m = self.specs[i].margin
                if m > 0:
                    # the numpy screen, for the kinds whose margin test has no bounds
                    outer, inner = ([], None) if kd.bounds_within else kd.margin_bounds(a, m)
                    box = _grow(self._boxes[i], m)
                    self._kept_apart.append(_KeptApart(
                        i, kd, _one(a), [(f, _one(x)) for f, x in outer],
                        None if inner is None else (inner[0], _one(inner[1])), m, box))
        for i, prim, box in self._static_meshes:
            m = self.specs[i].margin
            if m > 0:
                self._kept_apart.append(_KeptApart(i, None, prim.triangles, [], None, m,
                                                   _grow(box, m)))

    # -- properties ----------------------------------------------------------------
    @property
    def has_moving(self) -> bool:
        return bool(self._moving_ids)

    @property
    def static_obstacles(self) -> tuple[ObstacleSpec, ...]:
        return tuple(self.specs[i] for i in self._static_ids)

    @property
    def moving_obstacles(self) -> tuple[ObstacleSpec, ...]:
        return tuple(self.specs[i] for i in self._moving_ids)

    @property
    def static_ids(self) -> list[int]:
        return list(self._static_ids)

    @property
    def moving(self) -> tuple[MovingObstacle, ...]:
        """The obstacles whose parameters change with time (with their windows, if any)."""
        return tuple(self._moving)

    @property
    def windowed(self) -> tuple[_Windowed, ...]:
        """The fixed obstacles with a time window, grouped by window."""
        return tuple(self._windowed)

    def obstacles_at(self, point: np.ndarray, t: float = 0.0, *, static_only: bool = False
                     ) -> list[int]:
        """Indices of the obstacles that hold ``point`` at time ``t`` or are closer to it
        than their margin (static ones only with ``static_only``)."""
        p = np.asarray(point, float).reshape(1, 3)
        out = []
        if self._broadphase is not None:
            close = self._broadphase.near(p[0], p[0])
            for i in np.flatnonzero(close).tolist():
                if self._static_points_hit(p, only=i)[0]:
                    out.append(i)
        if not static_only:
            tt = np.full(1, float(t))
            out += [mv.index for mv in self._moving if mv.within_margin(p, tt)[0]]
            for w in self._windowed:
                out += [i for j, i in enumerate(w.ids) if w.points_hit(p, tt, only=j)[0]]
        return sorted(out)

    def static_view(self) -> World:
        """This world without its time-dependent obstacles (moving or windowed), sharing
        every static structure (the search's cached static tests use it instead of
        building a second world)."""
        view = copy.copy(self)
        view._moving, view._moving_ids, view._windowed = [], [], []
        return view

    def kept_out_boxes(self) -> np.ndarray:
        """``(m, 2, 3)`` a box around each static obstacle grown by its margin: every
        point outside all of them is free (outside every obstacle and its margin)."""
        if not self._static_ids:
            return np.zeros((0, 2, 3))
        return np.stack([_grow(self._boxes[i], self.specs[i].margin) for i in self._static_ids])

    def static_box(self, i: int) -> np.ndarray:
        """``(2, 3)`` a box holding static obstacle ``i``."""
        return self._boxes[i]

    def static_segment_distances(self, i: int, p0: np.ndarray, p1: np.ndarray
                                 ) -> tuple[np.ndarray, np.ndarray]:
        """Exact distances ``(n,)`` from segments to static obstacle ``i`` (0 where they
        meet) and the parameter ``alpha`` of a closest point on each."""
        kind = kind_of(self.specs[i].kind)
        with np.errstate(all="ignore"):
            if kind.family is None:
                return mesh_segment_distance(p0, p1, self._static[i].triangles)
            args = self._distance_args.get(i)
            if args is None:
                args = self._distance_args[i] = _one(self._row_args[i])
            return kind.segment_distance(p0, p1, *args)

    def clearance(self, t: np.ndarray, p: np.ndarray, v: np.ndarray) -> Clearance:
        """The closest approach of a trajectory to every obstacle (:mod:`.clearance`)."""
        return measure(self, t, p, v)

    # -- points --------------------------------------------------------------------
    def points_free(self, points: np.ndarray, t: float | np.ndarray = 0.0) -> np.ndarray:
        """``(n, 3)`` points, time ``t`` scalar or ``(n,)`` -> ``(n,) bool``, True when
        strictly outside every obstacle (eq. 6, 7, 9, 11) at that time and at least
        its margin from its surface."""
        pts = np.atleast_2d(np.asarray(points, float))
        free = ~self._static_points_hit(pts)
        if self._moving or self._windowed:
            tt = np.broadcast_to(np.asarray(t, float), (pts.shape[0],))
            for mv in self._moving:
                free &= ~mv.within_margin(pts, tt)
            for w in self._windowed:
                free &= ~w.points_hit(pts, tt)
        return free

    def _static_points_hit(self, pts: np.ndarray, only: int | None = None) -> np.ndarray:
        hit = np.zeros(pts.shape[0], bool)
        if pts.shape[0] == 0 or self._broadphase is None:
            return hit
        for idx in _spatial_chunks(pts, pts, self._chunk_rows):
            q = pts[idx]
            close = self._broadphase.near(q.min(axis=0), q.max(axis=0))
            hit[idx] = self._chunk_points_hit(q, close, only)
        return hit

    def _chunk_points_hit(self, pts: np.ndarray, close: np.ndarray, only: int | None
                          ) -> np.ndarray:
        """Points of one spatial chunk against the obstacles whose boxes meet its box."""
        hit = np.zeros(pts.shape[0], bool)
        pc = np.ascontiguousarray(pts)
        for g in self._groups:
            # each point as the segment to itself: the compiled exact test the segments
            # get, so a point and a segment through it are judged by the same arithmetic
            near = close[g.ids]
            if only is not None:
                near &= g.ids == only
            if near.any():
                g.mark_segment_hits(pc, pc, np.flatnonzero(near), hit)
        for i, prim, box in self._static_meshes:
            if (only is not None and i != only) or not close[i]:
                continue
            inb = np.all((pts > box[0]) & (pts < box[1]), axis=1)
            if inb.any():
                hit[np.nonzero(inb)[0][prim.contains(pts[inb])]] = True
        for ka in self._kept_apart:
            if (only is not None and ka.index != only) or not close[ka.index]:
                continue
            rows = np.flatnonzero(~hit & np.all((pts >= ka.box[0]) & (pts <= ka.box[1]), axis=1))
            if rows.size > SCREEN_ROWS and ka.screened:  # a point: the segment to itself
                q = pts[rows]
                sure, undecided = ka.screen(q, q)
                hit[rows[sure]] = True
                rows = rows[undecided]
            if rows.size:
                with np.errstate(all="ignore"):
                    hit[rows[ka.points_within(pts[rows])]] = True
        return hit

    # -- static segments -------------------------------------------------------
    def segments_free_static(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """``(n, 3), (n, 3) -> (n,) bool``: the closed segment stays out of every static
        obstacle's open interior (eq. 13-25). Exact for primitives; for meshes a
        touching segment counts as a hit."""
        p0 = np.atleast_2d(np.asarray(p0, float))
        p1 = np.atleast_2d(np.asarray(p1, float))
        return ~self._static_segments_hit(p0, p1)

    def _static_segments_hit(self, p0, p1, only: int | None = None) -> np.ndarray:
        n = p0.shape[0]
        hit = np.zeros(n, bool)
        if n == 0 or self._broadphase is None:
            return hit
        if self._chunk_rows is None:  # a few obstacles: the whole batch at once
            return self._chunk_segments_hit(p0, p1, only)
        for idx in _spatial_chunks(np.minimum(p0, p1), np.maximum(p0, p1), self._chunk_rows):
            hit[idx] = self._chunk_segments_hit(p0[idx], p1[idx], only)
        return hit

    def _chunk_segments_hit(self, p0, p1, only: int | None) -> np.ndarray:
        """Segments of one spatial chunk: the group members that may be near (the
        broadphase for the chunk's box in a crowded world; in a world of a few
        obstacles, every member), each segment's box against each member's box and
        the exact test (compiled); then the meshes and the margins."""
        n = p0.shape[0]
        hit = np.zeros(n, bool)
        close: np.ndarray | None = None
        if self._chunk_rows is not None:
            close = self._close(p0, p1)
        p0c, p1c = np.ascontiguousarray(p0), np.ascontiguousarray(p1)
        for g in self._groups:
            # an obstacle with a margin is left to _margins_hit: its exact distance
            # is 0 on a segment that meets it, so the margin test refuses it anyway
            near = ~self._kept_members[id(g)]
            if close is not None:
                near = near & close[g.ids]
            if only is not None:
                near = near & (g.ids == only)
            if near.any():
                g.mark_segment_hits(p0c, p1c, np.flatnonzero(near), hit)
        if not (self._static_meshes or self._kept_apart):
            return hit
        lo = np.minimum(p0, p1)
        hi = np.maximum(p0, p1)
        if close is None:
            close = self._close(p0, p1)
        lo_t, hi_t = np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)
        for i, prim, box in self._static_meshes:
            if (only is not None and i != only) or not close[i] or self.specs[i].margin > 0:
                continue
            ov = np.all((lo <= box[1]) & (hi >= box[0]), axis=1)
            if ov.any():
                idx = np.nonzero(ov)[0]
                hit[idx[mesh_segments_hit(p0[idx], p1[idx], prim.triangles)]] = True
        self._margins_hit(p0, p1, lo_t, hi_t, close, hit, only)
        return hit

    def _close(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """The broadphase's answer for the box of a batch of segments."""
        assert self._broadphase is not None  # the callers return early without statics
        lo = np.minimum(p0.min(axis=0), p1.min(axis=0))
        hi = np.maximum(p0.max(axis=0), p1.max(axis=0))
        return self._broadphase.near(lo, hi)

    def _margins_hit(self, p0, p1, lo_t, hi_t, close, hit, only) -> None:
        """Mark the segments still free that come closer than a static obstacle's margin.

        The segments' boxes meet the kept-out boxes in one broadcast (pairs within
        ``PAIR_BUDGET``, else one obstacle at a time); then each kind's margin test
        (``segments_within``) once per kind with per-row parameters (one call, not one
        per obstacle: the iterative distances cost little per row but much per call).
        Ellipsoids, cones and polytopes decide most rows by cheap bounds inside that
        compiled test; for meshes and prisms, the bounds of ``margin_bounds`` run first
        in numpy when more than ``SCREEN_ROWS`` segments reach the obstacle (below that
        their fixed cost exceeds the exact distances they would save)."""
        cands = [ka for ka in self._kept_apart
                 if close[ka.index] and (only is None or ka.index == only)]
        if not cands:
            return
        free = np.flatnonzero(~hit)
        if free.size == 0:
            return
        lo, hi = lo_t[:, free], hi_t[:, free]
        if len(cands) * free.size <= PAIR_BUDGET:
            meet = boxes_meeting_each(lo, hi, np.stack([ka.box for ka in cands]))
            reach = [free[m] for m in meet]
        else:
            reach = [free[boxes_meeting(lo, hi, ka.box)] for ka in cands]
        pending: dict[int, list[tuple[_KeptApart, np.ndarray]]] = {}
        for ka, rows in zip(cands, reach, strict=True):
            if rows.size == 0:
                continue
            if rows.size > SCREEN_ROWS and ka.screened:
                sure, undecided = ka.screen(p0[rows], p1[rows])
                hit[rows[sure]] = True
                rows = rows[undecided]
                if rows.size == 0:
                    continue
            # one kind's obstacles at once; meshes' and parts' one by one
            alone = ka.kind is None or ka.kind.parted
            key = -1 - ka.index if alone else id(ka.kind)
            pending.setdefault(key, []).append((ka, rows))
        for group in pending.values():
            rows = np.concatenate([r for _, r in group])
            if len(group) == 1 or group[0][0].kind is None or group[0][0].kind.parted:
                for ka, r in group:
                    hit[r[ka.segments_within(p0[r], p1[r])]] = True
                continue
            member = np.concatenate([np.full(r.size, j) for j, (_, r) in enumerate(group)])
            args = _per_row([ka.args for ka, _ in group], member)
            margin = np.array([ka.margin for ka, _ in group])[member]
            with np.errstate(all="ignore"):
                hit[rows[group[0][0].kind.segments_within(p0[rows], p1[rows], margin,
                                                          *args)]] = True

    # -- moving segments --------------------------------------------------------
    def segments_free(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1) -> np.ndarray:
        """``(n, 3), (n, 3)``, times and speeds scalar or ``(n,)`` -> ``(n,) bool``.

        The vehicle flies each segment from ``t0`` to ``t1`` with speed linear in
        time from ``v0 >= 0`` to ``v1 >= 0`` (docs/result-format.md); the position is
        normalized so it reaches ``p1`` at ``t1`` exactly. Static obstacles
        exactly; moving obstacles conservatively (a collision between samples is
        never missed; a flight grazing one within the motion of a
        ``2**-MAX_DEPTH``-th of its duration may be reported as a hit). A flight
        that only touches a moving obstacle is free (PAPER-NOTES 13) where the touch
        is on a plane across the world axes, the obstacle's own axes or a pyramid's
        side that the motion does not push into it (a slab's top face as it slides
        or turns about the vertical, an ellipsoid's top point); a tangent touch of a
        curved surface in another direction may still count as a hit. Sizes of
        moving obstacles are assumed to stay positive.
        """
        p0 = np.atleast_2d(np.asarray(p0, float))
        p1 = np.atleast_2d(np.asarray(p1, float))
        free = ~self._static_segments_hit(p0, p1)
        if (self._moving or self._windowed) and free.any():
            flight = Flight.make(p0, p1, t0, t1, v0, v1)
            tests: list[_Windowed | MovingObstacle] = [*self._windowed, *self._moving]
            for test in tests:  # the exact ones first
                idx = np.nonzero(free)[0]
                if idx.size == 0:
                    break
                free[idx[test.segments_hit(flight.subset(idx))]] = False
        return free

    def segment_collisions(self, p0: np.ndarray, p1: np.ndarray, t0, t1, v0, v1
                           ) -> list[tuple[int, str]]:
        """``(segment index, obstacle name)`` for every segment and obstacle it hits
        (static exactly, moving conservatively as in :meth:`segments_free`)."""
        p0 = np.atleast_2d(np.asarray(p0, float))
        p1 = np.atleast_2d(np.asarray(p1, float))
        out: list[tuple[int, str]] = []
        for i in self._static_ids:
            for k in np.nonzero(self._static_segments_hit(p0, p1, only=i))[0]:
                out.append((int(k), self.names[i]))
        if self._moving or self._windowed:
            flight = Flight.make(p0, p1, t0, t1, v0, v1)
            for mv in self._moving:
                for k in np.nonzero(mv.segments_hit(flight))[0]:
                    out.append((int(k), self.names[mv.index]))
            for w in self._windowed:
                for j, i in enumerate(w.ids):
                    for k in np.nonzero(w.segments_hit(flight, only=j))[0]:
                        out.append((int(k), self.names[i]))
        out.sort()
        return out


def _constant_params(specs: list[ObstacleSpec]) -> ObstacleParams:
    """The parameter rows of static specs of one kind, stacked (one row each): read
    from their constants at once, not evaluated one spec at a time."""
    fs = [(*s.anchor, *s.dims, *s.angles) for s in specs]
    k = len(specs[0].dims)
    if any(len(f) != 6 + k or any(type(x) is not Constant for x in f) for f in fs):
        # sizes of differing counts, or static parameters that are not constants (a
        # one-point track): row by row
        rows = [params_at(s, 0.0) for s in specs]
        return ObstacleParams(*(np.concatenate([getattr(r, f) for r in rows])
                                for f in ("anchor", "dims", "angles")))
    table = np.array([[x.c for x in f] for f in fs], dtype=float).reshape(len(specs), 6 + k)
    return ObstacleParams(table[:, :3].copy(), table[:, 3:3 + k].copy(), table[:, 3 + k:].copy())
