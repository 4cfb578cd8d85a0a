"""The obstacle world: batch point and segment checks, static and moving (sec. V.A-B).

``World`` is the one place that knows every obstacle. All answers are ``(n,)
bool`` arrays with ``True`` = free (strictly outside every obstacle; touching is
free, PAPER-NOTES 13), except :meth:`World.segment_collisions`, which names the
obstacles hit for messages.

Static obstacles are tested exactly (eq. 6-25), grouped by kernel (the kind
groups below), after an AABB broadphase (:mod:`.broadphase`). Moving obstacles
are tested conservatively over each segment's whole flight (:mod:`.flight`,
constant acceleration) by the adaptive bisection of :mod:`.moving`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .broadphase import Broadphase, boxes_meeting
from .flight import Flight
from .kernels import mesh_segments_hit
from .kinds import Family, ObstacleKind, kind_of
from .motion import ObstacleParams, ObstacleSpec, obstacle_at, params_at
from .moving import MovingObstacle
from .primitives import MeshObstacle


# -- static groups ------------------------------------------------------------------
class _Group:
    """Static obstacles sharing one kernel family, evaluated densely (rows x obstacles).

    The world -> test-coordinate transforms of all members (each kind's
    ``group_rows``) are folded into one matrix, so a batch of segments costs two
    matrix products and the family's few array operations.
    """

    def __init__(self, family: Family, ids: list[int], kinds: list[ObstacleKind],
                 params: list[ObstacleParams], aabb: np.ndarray) -> None:
        self.family = family
        self.ids = np.array(ids)
        self.aabb = aabb  # (m, 2, 3)
        self.m = len(ids)
        rows = [kd.group_rows(p) for kd, p in zip(kinds, params, strict=True)]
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

    def _shape(self, a: np.ndarray) -> np.ndarray:
        return a.reshape(self.m, -1, a.shape[-1])  # (m, k, rows): reductions over axis 1

    def segments_hit(
        self, p0: np.ndarray, p1: np.ndarray, members: np.ndarray | None = None
    ) -> np.ndarray:
        """``(r, 3), (r, 3) -> (m, r) bool`` (only the rows of ``members`` when given)."""
        mat, off, m, extra = self.matT, self.off, self.m, self.extra
        if members is not None:
            k = mat.shape[0] // self.m
            rows = (members[:, None] * k + np.arange(k)).ravel()
            mat, off, m = mat[rows], off[rows], members.size
            extra = None if extra is None else extra[members]
        a = (mat @ p0.T - off[:, None]).reshape(m, -1, p0.shape[0])
        d = (mat @ (p1 - p0).T).reshape(m, -1, p0.shape[0])
        return self.family.hit(a, d, extra)

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """``(r, 3) -> (m, r) bool``."""
        return self.family.contains(self._shape(self.matT @ pts.T - self.off[:, None]),
                                    self.extra)


class World:
    """All obstacles of a scenario; ``True`` = free everywhere.

    ``obstacles``: the scenario's :class:`ObstacleSpec` list. Static ones (every
    parameter constant) are tested exactly; moving ones conservatively.
    """

    def __init__(self, obstacles: Sequence[ObstacleSpec]) -> None:
        self.specs: tuple[ObstacleSpec, ...] = tuple(obstacles)
        self.names: tuple[str, ...] = tuple(
            s.name or f"{s.kind}[{i}]" for i, s in enumerate(self.specs))
        self._static_ids = [i for i, s in enumerate(self.specs) if s.is_static]
        self._moving_ids = [i for i, s in enumerate(self.specs) if not s.is_static]
        self._static = {i: obstacle_at(self.specs[i], 0.0) for i in self._static_ids}
        self._groups: list[_Group] = []
        self._static_meshes: list[tuple[int, MeshObstacle, np.ndarray]] = []
        self._moving = [MovingObstacle(i, self.specs[i]) for i in self._moving_ids]
        self._build_static()
        self._broadphase = Broadphase(
            {i: self._static[i].aabb() for i in self._static_ids}
        ) if self._static_ids else None

    # -- construction ------------------------------------------------------------
    def _build_static(self) -> None:
        by_family: dict[str, list[int]] = {}
        families: dict[str, Family] = {}
        for i in self._static_ids:
            kind = kind_of(self.specs[i].kind)
            if kind.family is None:  # tested alone, through its primitive (meshes)
                prim = self._static[i]
                self._static_meshes.append((i, prim, prim.aabb()))
            else:
                by_family.setdefault(kind.family.name, []).append(i)
                families[kind.family.name] = kind.family
        for key, ids in by_family.items():
            params = [params_at(self.specs[i], 0.0) for i in ids]
            aabb = np.stack([self._static[i].aabb() for i in ids])
            kinds = [kind_of(self.specs[i].kind) for i in ids]
            self._groups.append(_Group(families[key], ids, kinds, params, aabb))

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

    # -- points --------------------------------------------------------------------
    def points_free(self, points: np.ndarray, t: float | np.ndarray = 0.0) -> np.ndarray:
        """``(n, 3)`` points, time ``t`` scalar or ``(n,)`` -> ``(n,) bool``, True when
        strictly outside every obstacle (eq. 6, 7, 9, 11) at that time."""
        pts = np.atleast_2d(np.asarray(points, float))
        free = ~self._static_points_hit(pts)
        if self._moving:
            tt = np.broadcast_to(np.asarray(t, float), (pts.shape[0],))
            for mv in self._moving:
                free &= ~mv.contains(pts, tt)
        return free

    def _static_points_hit(self, pts: np.ndarray, only: int | None = None) -> np.ndarray:
        hit = np.zeros(pts.shape[0], bool)
        if pts.shape[0] == 0:
            return hit
        with np.errstate(all="ignore"):
            self._group_points(pts, hit, only)
        for i, prim, box in self._static_meshes:
            if only is not None and i != only:
                continue
            inb = np.all((pts > box[0]) & (pts < box[1]), axis=1)
            if inb.any():
                hit[np.nonzero(inb)[0][prim.contains(pts[inb])]] = True
        return hit

    def _group_points(self, pts: np.ndarray, hit: np.ndarray, only: int | None) -> None:
        blo, bhi = pts.min(axis=0), pts.max(axis=0)
        for g in self._groups:
            if not np.any(np.all((g.aabb[:, 0] <= bhi) & (g.aabb[:, 1] >= blo), axis=1)):
                continue
            h = g.contains(pts)  # dense: cheaper than a per-point broadphase
            if only is not None:
                h = h[g.ids == only]
            hit |= h.any(axis=0)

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
        if n == 0:
            return hit
        lo = np.minimum(p0, p1)
        hi = np.maximum(p0, p1)
        blo, bhi = lo.min(axis=0), hi.max(axis=0)
        if self._broadphase is None:
            return hit
        close = self._broadphase.near(blo, bhi)  # FCL: obstacles whose box meets the batch's
        lo_t, hi_t = np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)
        with np.errstate(all="ignore"):
            for g in self._groups:
                near = close[g.ids]
                if only is not None:
                    near &= g.ids == only
                if not near.any():
                    continue
                members = np.flatnonzero(near)
                if members.size * 4 > n:  # few segments per obstacle: every pair at once
                    hit |= g.segments_hit(p0, p1, members).any(axis=0)
                    continue
                # then each segment's own box against each member's box: the exact
                # kernel runs only on the segments whose boxes meet it
                for j in members:
                    rows = boxes_meeting(lo_t, hi_t, g.aabb[j])
                    if rows.size:
                        h = g.segments_hit(p0[rows], p1[rows], np.array([j]))[0]
                        hit[rows[h]] = True
        for i, prim, box in self._static_meshes:
            if (only is not None and i != only) or not close[i]:
                continue
            ov = np.all((lo <= box[1]) & (hi >= box[0]), axis=1)
            if ov.any():
                idx = np.nonzero(ov)[0]
                hit[idx[mesh_segments_hit(p0[idx], p1[idx], prim.triangles)]] = True
        return hit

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
        if self._moving and free.any():
            flight = Flight.make(p0, p1, t0, t1, v0, v1)
            for mv in self._moving:
                idx = np.nonzero(free)[0]
                if idx.size == 0:
                    break
                free[idx[mv.segments_hit(flight.subset(idx))]] = False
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
        if self._moving:
            flight = Flight.make(p0, p1, t0, t1, v0, v1)
            for mv in self._moving:
                for k in np.nonzero(mv.segments_hit(flight))[0]:
                    out.append((int(k), self.names[mv.index]))
        out.sort()
        return out
