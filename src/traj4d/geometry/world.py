"""The obstacle world: batch point and segment checks, static and moving (sec. V.A-B).

``World`` is the one place that knows every obstacle. All answers are ``(n,)
bool`` arrays with ``True`` = free (strictly outside every obstacle; touching is
free, PAPER-NOTES 13), except :meth:`World.segment_collisions`, which names the
obstacles hit for messages.

Static obstacles are tested exactly (eq. 6-25) after a numpy AABB broadphase.
Moving obstacles are tested conservatively over each segment's whole flight
(constant acceleration, RESULT-FORMAT.md) by adaptive bisection in time: on a
slice ``[ta, tb]`` the vehicle sweeps the straight sub-segment ``p(ta) -> p(tb)``
and the obstacle stays inside its pose at the slice midpoint grown by ``delta``,
a proven bound on how far any of its points moves (interval bounds of the time
functions); missing that grown shape proves the slice clear, and so does missing
the swept box (the open half-spaces bounding every pose of the slice along the
world axes, the obstacle's own axes and a pyramid's sides, each pushed only as far
as the motion goes that way), which is what settles a flight touching a face the
obstacle slides along. The vehicle inside the exact obstacle at the midpoint
proves a hit, anything else is bisected, and a slice still undecided at the depth
limit counts as a hit.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import fcl
import numpy as np

from .frames import rotation
from .kernels import (
    CUBOID_NORMALS,
    apply_rotation,
    box_support,
    clip_open,
    cone_contains,
    cone_inflate,
    cone_local_contains,
    cone_local_min,
    cone_segments_hit,
    cone_support,
    cuboid_support,
    ellipsoid_contains,
    ellipsoid_inflate,
    ellipsoid_segments_hit,
    ellipsoid_support,
    mesh_contains,
    mesh_segments_hit,
    polytope_contains,
    polytope_segments_hit,
    pyramid_planes,
    pyramid_support,
    unit_sphere_min,
)
from .motion import ObstacleParams, ObstacleSpec, obstacle_at, params_at
from .primitives import MeshObstacle, fcl_segment

MAX_DEPTH = 18  # bisection levels for a moving obstacle (slices of 2**-18 of a flight)
MAX_SLICES = 50_000  # undecided slices per obstacle per call beyond which segments count as hit
INITIAL_LEVELS = 3  # each flight starts as 2**3 equal slices
INITIAL_SLICES = 2**INITIAL_LEVELS


# -- per-kind parameter adapters ------------------------------------------------
@dataclass(frozen=True)
class _Kind:
    """How one obstacle kind maps parameter rows to kernel arguments."""

    args: Callable[..., tuple]  # (params, rot=None) -> kernel arguments
    hit: Callable[..., np.ndarray]
    contains: Callable[..., np.ndarray]
    inflate: Callable[[tuple, np.ndarray], tuple]
    radius: Callable[[np.ndarray], np.ndarray]  # bounding radius about the anchor, per dims row
    envelope: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (dims lo, dims hi) -> dims
    support: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (dims (n, k), u (n, K, 3)) -> (n, K)
    faces: Callable[[np.ndarray], np.ndarray] | None = None  # dims -> local face normals (n, m, 3)


def _rot_rows(p: ObstacleParams, rot: np.ndarray | None = None) -> np.ndarray:
    if rot is not None:
        return rot
    return rotation(p.angles[:, 0], p.angles[:, 1], p.angles[:, 2])


def _ell_args(p, rot=None):
    return (p.anchor, _rot_rows(p, rot), p.dims)


def _ell_inflate(a, delta):
    return (a[0], a[1], ellipsoid_inflate(a[2], delta))


def _cub_args(p, rot=None):
    return (p.anchor, _rot_rows(p, rot), CUBOID_NORMALS, np.repeat(0.5 * p.dims, 2, axis=-1))


def _pyr_args(p, rot=None):
    n, o = pyramid_planes(p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])
    return (p.anchor, _rot_rows(p, rot), n, o)


def _poly_inflate(a, delta):
    return (a[0], a[1], a[2], a[3] + np.asarray(delta)[:, None])


def _cone_args(p, rot=None):
    return (p.anchor, _rot_rows(p, rot), p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])


def _cone_inflate(a, delta):
    base, rb, rt, L = cone_inflate(a[0], a[1][..., 2, :], a[2], a[3], a[4], delta)
    return (base, a[1], rb, rt, L)


def _cone_envelope(lo, hi):
    """A truncated cone holding every member of the parameter box.

    For ``0 < H < L``, ``r(H) = rb (1 - u) + rt u`` with ``u = H / L`` in
    ``[H / L_hi, min(1, H / L_lo)]``: largest at ``rb_hi, rt_hi`` and, when the cone
    widens upward (``rt_hi > rb_hi``), at the largest ``u``, which the cone with
    top radius ``rb_hi + (rt_hi - rb_hi) L_hi / L_lo`` bounds. Converges to the
    member's own cone as the box shrinks.
    """
    rb, rt, L_hi, L_lo = hi[:, 0], hi[:, 1], hi[:, 2], lo[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        widen_top = rb + (rt - rb) * (L_hi / L_lo)
    top = np.where(rt <= rb, rt, np.where(L_lo > 0, widen_top, np.inf))
    return np.stack([rb, top, L_hi], -1)


def _pyr_faces(dims):
    return pyramid_planes(dims[:, 0], dims[:, 1], dims[:, 2])[0][:, 1:]  # the four sides


def _hi(lo, hi):
    return hi


def _abs_hi(lo, hi):
    # an ellipsoid depends on its semi-axes' magnitudes only
    return np.maximum(np.abs(lo), np.abs(hi))


KINDS: dict[str, _Kind] = {
    "ellipsoid": _Kind(_ell_args, ellipsoid_segments_hit, ellipsoid_contains, _ell_inflate,
                       lambda d: np.abs(d).max(-1), _abs_hi, ellipsoid_support),
    "cuboid": _Kind(_cub_args, polytope_segments_hit, polytope_contains, _poly_inflate,
                    lambda d: 0.5 * np.linalg.norm(d, axis=-1), _hi, cuboid_support),
    "pyramid": _Kind(_pyr_args, polytope_segments_hit, polytope_contains, _poly_inflate,
                     lambda d: np.maximum(0.5 * np.hypot(d[:, 0], d[:, 1]), d[:, 2]), _hi,
                     pyramid_support, _pyr_faces),
    "cylinder": _Kind(_cone_args, cone_segments_hit, cone_contains, _cone_inflate,
                      lambda d: np.maximum(d[:, 0], np.hypot(d[:, 1], d[:, 2])), _cone_envelope,
                      cone_support),
}

# directions of the swept-box test: the world axes and the obstacle's own axes, both ways
_AXES = np.concatenate([np.eye(3), -np.eye(3)])
_AXES.setflags(write=False)


# -- static groups ------------------------------------------------------------------
def _boxes_meeting(lo_t: np.ndarray, hi_t: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Rows whose box [lo, hi] (given per axis, (3, n)) meets ``box`` (2, 3), closed and
    grown by a hair: one axis at a time, each on the survivors of the last."""
    pad = 1e-9 * (1.0 + float(np.abs(box).max()))
    b0, b1 = box[0] - pad, box[1] + pad
    rows = np.flatnonzero((lo_t[0] <= b1[0]) & (hi_t[0] >= b0[0]))
    for a in (1, 2):
        if rows.size == 0:
            break
        rows = rows[(lo_t[a, rows] <= b1[a]) & (hi_t[a, rows] >= b0[a])]
    return rows


class _Group:
    """Static obstacles sharing one kernel, evaluated densely (rows x obstacles).

    The world -> principal transforms of all members are folded into one matrix,
    so a batch of segments costs two matrix products and a few array operations.
    """

    def __init__(self, kind: str, ids: list[int], kinds: list[str],
                 params: list[ObstacleParams], aabb: np.ndarray) -> None:
        self.kind = kind
        self.ids = np.array(ids)
        self.aabb = aabb  # (m, 2, 3)
        self.m = len(ids)
        mats, offs = [], []
        if kind == "polytope":
            planes = []
            for p, kd in zip(params, kinds, strict=True):
                args = KINDS[kd].args(p)
                nrm = args[2] if args[2].ndim == 2 else args[2][0]
                planes.append((args[1][0], nrm, args[3][0], p.anchor[0]))
            self.k = max(pl[1].shape[0] for pl in planes)
            for rot, nrm, off, c in planes:
                nrm = np.concatenate([nrm, np.zeros((self.k - nrm.shape[0], 3))])
                off = np.concatenate([off, np.ones(self.k - off.shape[0])])
                g = nrm @ rot  # (k, 3): n_i . R (p - c)
                mats.append(g.T)
                offs.append(off + g @ c)
        else:
            for p in params:
                rot = _rot_rows(p)[0]
                if kind == "ellipsoid":
                    rot = rot / p.dims[0][:, None]
                mats.append(rot.T)
                offs.append(rot @ p.anchor[0])
            if kind == "cylinder":
                d = np.stack([p.dims[0] for p in params])
                self.rb, self.rt, self.L = d[:, :1], d[:, 1:2], d[:, 2:]  # (m, 1)
        self.matT = np.ascontiguousarray(np.concatenate(mats, axis=1).T)  # (m * k, 3)
        self.off = np.concatenate(offs)  # (m * k,)

    def _shape(self, a: np.ndarray) -> np.ndarray:
        return a.reshape(self.m, -1, a.shape[-1])  # (m, k, rows): reductions over axis 1

    def segments_hit(
        self, p0: np.ndarray, p1: np.ndarray, members: np.ndarray | None = None
    ) -> np.ndarray:
        """``(r, 3), (r, 3) -> (m, r) bool`` (only the rows of ``members`` when given)."""
        mat, off, m = self.matT, self.off, self.m
        if members is not None:
            k = mat.shape[0] // self.m
            rows = (members[:, None] * k + np.arange(k)).ravel()
            mat, off, m = mat[rows], off[rows], members.size
        a = (mat @ p0.T - off[:, None]).reshape(m, -1, p0.shape[0])
        d = (mat @ (p1 - p0).T).reshape(m, -1, p0.shape[0])
        if self.kind == "polytope":
            return clip_open(-a, d, axis=1)
        if self.kind == "ellipsoid":
            return unit_sphere_min(a, d, axis=1) < 1.0
        rb, rt, L = self.rb, self.rt, self.L
        if members is not None:
            rb, rt, L = rb[members], rt[members], L[members]
        in_slab, dmin = cone_local_min(a, d, rb, rt, L, axis=1)
        return in_slab & (dmin < 0.0)

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """``(r, 3) -> (m, r) bool``."""
        a = self._shape(self.matT @ pts.T - self.off[:, None])
        if self.kind == "polytope":
            return np.all(a < 0.0, axis=1)
        if self.kind == "ellipsoid":
            return (a * a).sum(1) < 1.0
        return cone_local_contains(a, self.rb, self.rt, self.L, axis=1)


class _Broadphase:
    """FCL's dynamic AABB tree over the static obstacles' boxes: which obstacles can
    a batch of segments (or points) inside a box possibly meet?

    Box against box is exact in FCL, and both boxes are grown by a small margin,
    so an obstacle is only ever skipped when it is clear of the whole batch. Below
    ``TREE_FROM`` obstacles the same test runs on the stacked boxes in numpy: a
    tree query costs about 0.1 ms, which the search would pay once per batch of
    grid points for a handful of boxes.
    """

    TREE_FROM = 32  # obstacles; below this the boxes are tested in numpy

    def __init__(self, boxes: dict[int, np.ndarray]) -> None:
        self.size = max(boxes) + 1
        self._boxes = None
        if len(boxes) < self.TREE_FROM:
            self._ids = np.array(list(boxes))
            self._boxes = np.stack([boxes[i] for i in self._ids])
            self._pad = 1e-6 * float(np.max(np.abs(self._boxes))) + 1e-6
            return
        self._index: dict[int, int] = {}
        objects = []
        self._geoms = []  # keep the geometries alive: contacts name them by identity
        for i, box in boxes.items():
            lo, hi = box[0], box[1]
            pad = 1e-6 * float(np.max(np.abs(box))) + 1e-6
            geom = fcl.Box(*(hi - lo + 2 * pad))
            self._geoms.append(geom)
            self._index[id(geom)] = i
            objects.append(fcl.CollisionObject(geom, fcl.Transform(0.5 * (lo + hi))))
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(objects)
        self._manager.setup()
        self._objects = objects
        # box-box contacts come several to a pair: room for all of them
        self._request = fcl.CollisionRequest(num_max_contacts=16 * len(objects) + 16,
                                             enable_contact=True)

    def near(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``(size,) bool``: True for obstacles whose box meets the box [lo, hi]."""
        if self._boxes is not None:  # a handful of boxes: one numpy test beats a tree query
            b = self._boxes
            out = np.zeros(self.size, dtype=bool)
            out[self._ids] = np.all((b[:, 0] <= hi + self._pad) & (b[:, 1] >= lo - self._pad),
                                    axis=1)
            return out
        out = np.zeros(self.size, dtype=bool)
        pad = 1e-6 * float(np.max(np.abs(np.concatenate([lo, hi])))) + 1e-6
        query = fcl.CollisionObject(fcl.Box(*(hi - lo + 2 * pad)), fcl.Transform(0.5 * (lo + hi)))
        data = fcl.CollisionData(self._request, fcl.CollisionResult())
        self._manager.collide(query, data, fcl.defaultCollisionCallback)
        for contact in data.result.contacts:
            for geom in (contact.o1, contact.o2):
                i = self._index.get(id(geom))
                if i is not None:
                    out[i] = True
        return out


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
        self._moving = [_MovingObstacle(i, self.specs[i]) for i in self._moving_ids]
        self._build_static()
        self._broadphase = _Broadphase(
            {i: self._static[i].aabb() for i in self._static_ids}
        ) if self._static_ids else None

    # -- construction ------------------------------------------------------------
    def _build_static(self) -> None:
        by_kernel: dict[str, list[int]] = {"ellipsoid": [], "polytope": [], "cylinder": []}
        for i in self._static_ids:
            kind = self.specs[i].kind
            if kind == "mesh":
                prim = self._static[i]
                self._static_meshes.append((i, prim, prim.aabb()))
            else:
                by_kernel["polytope" if kind in ("cuboid", "pyramid") else kind].append(i)
        for key, ids in by_kernel.items():
            if not ids:
                continue
            params = [params_at(self.specs[i], 0.0) for i in ids]
            aabb = np.stack([self._static[i].aabb() for i in ids])
            kinds = [self.specs[i].kind for i in ids]
            self._groups.append(_Group(key, ids, kinds, params, aabb))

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
                    rows = _boxes_meeting(lo_t, hi_t, g.aabb[j])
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
        time from ``v0 >= 0`` to ``v1 >= 0`` (RESULT-FORMAT.md); the position is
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
            flight = _Flight.make(p0, p1, t0, t1, v0, v1)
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
            flight = _Flight.make(p0, p1, t0, t1, v0, v1)
            for mv in self._moving:
                for k in np.nonzero(mv.segments_hit(flight))[0]:
                    out.append((int(k), self.names[mv.index]))
        out.sort()
        return out


# -- the vehicle's flight along a batch of segments ------------------------------------
@dataclass(frozen=True)
class _Flight:
    """Straight segments flown from ``t0`` to ``t1`` with speed linear in time."""

    p0: np.ndarray
    p1: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    v0: np.ndarray
    acc: np.ndarray
    s_total: np.ndarray  # distance covered by the speed profile (normalizes the fraction)

    @staticmethod
    def make(p0, p1, t0, t1, v0, v1) -> _Flight:
        n = p0.shape[0]
        t0, t1, v0, v1 = (np.broadcast_to(np.asarray(a, float), (n,)).copy()
                          for a in (t0, t1, v0, v1))
        dt = t1 - t0
        acc = np.where(dt > 0, (v1 - v0) / np.where(dt > 0, dt, 1.0), 0.0)
        s_total = 0.5 * (v0 + v1) * np.maximum(dt, 0.0)
        return _Flight(p0, p1, t0, t1, v0, acc, s_total)

    def subset(self, idx: np.ndarray) -> _Flight:
        return _Flight(*(getattr(self, k)[idx] for k in
                         ("p0", "p1", "t0", "t1", "v0", "acc", "s_total")))

    def position(self, seg: np.ndarray, t: np.ndarray) -> np.ndarray:
        """``(k, 3)`` positions of segments ``seg`` at times ``t`` (clipped to the flight)."""
        t0, t1 = self.t0[seg], self.t1[seg]
        dt = t1 - t0
        tau = np.clip(t - t0, 0.0, np.maximum(dt, 0.0))
        s = self.v0[seg] * tau + 0.5 * self.acc[seg] * tau * tau
        st = self.s_total[seg]
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.where(st > 0, s / np.where(st > 0, st, 1.0),
                            np.where(dt > 0, tau / np.where(dt > 0, dt, 1.0), 0.0))
        frac = np.clip(frac, 0.0, 1.0)
        a = self.p0[seg]
        return a + frac[:, None] * (self.p1[seg] - a)


# -- one moving obstacle ---------------------------------------------------------------
class _MovingObstacle:
    """Conservative swept checks for one obstacle whose parameters depend on time."""

    def __init__(self, index: int, spec: ObstacleSpec) -> None:
        self.index = index
        self.spec = spec
        self.is_mesh = spec.kind == "mesh"
        if self.is_mesh:
            v = np.asarray(spec.mesh.vertices, float)
            self._tri = np.asarray(spec.mesh.triangles, float)
            self._vmax = float(np.linalg.norm(v, axis=1).max())
            self._bvh_cache: dict[float, fcl.BVHModel] = {}
        else:
            self.kind = KINDS[spec.kind]
        self._funcs = (*spec.anchor, *spec.dims, *spec.angles)
        self._nd = len(spec.dims)
        self._const = np.array([f.is_constant for f in self._funcs])
        self._const_vals = np.array([float(np.asarray(f.value(np.zeros(1)))[0]) if c else 0.0
                                     for f, c in zip(self._funcs, self._const, strict=True)])
        self._varying = [j for j, c in enumerate(self._const) if not c]
        # a constant orientation is computed once
        self._fixed_rot = (rotation(*self._const_vals[-3:]) if self._const[-3:].all() and
                           not self.is_mesh else None)

    def _split(self, a: np.ndarray) -> ObstacleParams:
        return ObstacleParams(a[:, :3], a[:, 3 : 3 + self._nd], a[:, 3 + self._nd :])

    def params_at(self, t: np.ndarray) -> ObstacleParams:
        """Parameters at times ``t`` ``(n,)`` (constants filled without evaluation)."""
        out = np.tile(self._const_vals, (t.shape[0], 1))
        for j in self._varying:
            out[:, j] = self._funcs[j].value(t)
        return self._split(out)

    def params_bounds(self, t0: np.ndarray, t1: np.ndarray
                      ) -> tuple[ObstacleParams, ObstacleParams]:
        """Guaranteed (lo, hi) of the parameters over each ``[t0, t1]``."""
        lo = np.tile(self._const_vals, (t0.shape[0], 1))
        hi = lo.copy()
        for j in self._varying:
            lo[:, j], hi[:, j] = self._funcs[j].bounds(t0, t1)
        return self._split(lo), self._split(hi)

    def _radius(self, dims: np.ndarray) -> np.ndarray:
        if self.is_mesh:
            return np.abs(dims[:, 0]) * self._vmax
        return self.kind.radius(dims)

    # exact tests at given times, one time per row
    def contains(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        return self._contains_at(pts, self.params_at(np.asarray(t, float)))

    def _contains_at(self, pts: np.ndarray, p: ObstacleParams) -> np.ndarray:
        if self.is_mesh:
            return mesh_contains(self._mesh_local(pts, p), self._tri)
        return self.kind.contains(pts, *self.kind.args(p, self._fixed_rot))

    def _mesh_local(self, pts: np.ndarray, p: ObstacleParams) -> np.ndarray:
        rot = _rot_rows(p)
        with np.errstate(divide="ignore", invalid="ignore"):
            return apply_rotation(rot, pts - p.anchor) / p.dims[:, :1]

    def _bvh(self, scale: float) -> fcl.BVHModel:
        m = self._bvh_cache.get(scale)
        if m is None:
            if len(self._bvh_cache) > 64:
                self._bvh_cache.clear()
            m = fcl.BVHModel()
            v = np.asarray(self.spec.mesh.vertices, float) * scale
            f = np.asarray(self.spec.mesh.faces, np.int32)
            m.beginModel(len(v), len(f))
            m.addSubModel(v, f)
            m.endModel()
            self._bvh_cache[scale] = m
        return m

    def _grown_misses(self, pa, pb, mid: ObstacleParams, lo: ObstacleParams,
                      hi: ObstacleParams) -> np.ndarray:
        """Whether each sub-segment misses the slice's whole swept obstacle."""
        dc = np.maximum(hi.anchor - mid.anchor, mid.anchor - lo.anchor)
        dang = np.maximum(hi.angles - mid.angles, mid.angles - lo.angles).sum(-1)
        if self.is_mesh:
            dscale = np.maximum(hi.dims[:, 0] - mid.dims[:, 0], mid.dims[:, 0] - lo.dims[:, 0])
            rho = np.maximum(np.abs(hi.dims[:, 0]), np.abs(lo.dims[:, 0])) * self._vmax
            delta = np.linalg.norm(dc, axis=-1) + rho * dang + dscale * self._vmax
            return self._mesh_clear(pa, pb, mid, delta)
        dims = self.kind.envelope(lo.dims, hi.dims)
        with np.errstate(invalid="ignore"):
            spin = self.kind.radius(dims) * dang  # how far the turning moves any point
        delta = np.linalg.norm(dc, axis=-1) + spin
        finite = np.isfinite(delta) & np.all(np.isfinite(dims), axis=-1)
        out = np.zeros(pa.shape[0], bool)
        if not finite.any():
            return out
        f = np.nonzero(finite)[0]
        env = ObstacleParams(mid.anchor[f], dims[f], mid.angles[f])
        args = self.kind.inflate(self.kind.args(env, self._fixed_rot), delta[f])
        out[f] = ~self.kind.hit(pa[f], pb[f], *args)
        # the rest near the surface (missing the envelope at the midpoint pose, which the
        # swept box holds) may be a touch: settle it with the per-direction bound
        near = np.flatnonzero(~out[f])
        if near.size:
            at_mid = ObstacleParams(env.anchor[near], env.dims[near], env.angles[near])
            args = self.kind.args(at_mid, self._fixed_rot)
            near = near[~self.kind.hit(pa[f[near]], pb[f[near]], *args)]
        rest = f[near]
        if rest.size:
            turn = np.maximum(hi.angles - mid.angles, mid.angles - lo.angles)[rest]
            sub = ObstacleParams(mid.anchor[rest], dims[rest], mid.angles[rest])
            out[rest] = self._swept_box_misses(pa[rest], pb[rest], sub, lo.anchor[rest],
                                               hi.anchor[rest], turn)
        return out

    def _swept_box_misses(self, pa: np.ndarray, pb: np.ndarray, mid: ObstacleParams,
                          anchor_lo: np.ndarray, anchor_hi: np.ndarray, turn: np.ndarray,
                          margin: float = 0.0) -> np.ndarray:
        """Whether each sub-segment misses a polytope holding the slice's swept obstacle.

        The grown shape of :meth:`_grown_misses` spreads the obstacle's motion in
        every direction, so a flight that touches the surface (PAPER-NOTES 13) meets
        it on every slice however thin: the bisection could never settle a touch.
        This test bounds the motion per direction instead. Along a unit direction
        ``w`` every pose of the slice reaches at most ``max over the anchor box of
        w . c`` plus the shape's support ``h(R_mid w)`` (``mid.dims``: the dims
        envelope) plus what the turning can add, ``radius * |R(t) w - R_mid w|``,
        bounded angle by angle (``turn``: the largest change of phi, theta, psi
        from ``mid.angles``): a turn about an axis does not move a direction along
        it, so a slab turning about the vertical keeps its top face. The open
        half-spaces ``w . x < reach(w)`` for the world axes, the obstacle's own axes
        and a pyramid's sides hold every pose exactly where nothing pushes that
        way; a flight on a face the obstacle slides along lies on a bounding plane
        and misses the open polytope. ``margin`` raises every reach: a flight at
        exactly ``margin`` from the surface is then accepted the same way.
        """
        w, reach = self.swept_reach(mid, anchor_lo, anchor_hi, turn, margin)
        with np.errstate(all="ignore"):
            num = reach - np.einsum("nki,ni->nk", w, pa)
            den = np.einsum("nki,ni->nk", w, pb - pa)
            return ~clip_open(num, den)

    def swept_reach(self, mid: ObstacleParams, anchor_lo: np.ndarray, anchor_hi: np.ndarray,
                    turn: np.ndarray, margin: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Unit directions ``w (n, K, 3)`` and how far along each every pose of the
        slice reaches, ``(n, K)`` (see :meth:`_swept_box_misses`; inf: unknown)."""
        n = mid.anchor.shape[0]
        rot = np.broadcast_to(_rot_rows(mid, self._fixed_rot), (n, 3, 3))
        local = [np.broadcast_to(_AXES, (n, 6, 3))]
        if self.kind.faces is not None:
            with np.errstate(all="ignore"):
                local.append(self.kind.faces(mid.dims))
        u_local = np.concatenate(local, axis=1)
        u = np.concatenate([np.einsum("nij,kj->nki", rot, _AXES), u_local], axis=1)  # R w
        w = np.concatenate([np.broadcast_to(_AXES, (n, 6, 3)),
                            np.einsum("nji,nkj->nki", rot, u_local)], axis=1)  # R^T u
        with np.errstate(all="ignore"):
            reach = (box_support(w, anchor_lo, anchor_hi) + self.kind.support(mid.dims, u)
                     + self._turn_reach(w, mid, turn) + margin)
        return w, np.where(np.isnan(reach), np.inf, reach)  # unknown: no bound that way

    def _turn_reach(self, w: np.ndarray, mid: ObstacleParams, turn: np.ndarray) -> np.ndarray:
        """``radius * |R(t) w - R_mid w|`` bounded for directions ``w (n, K, 3)``.

        With ``R = T(phi) T(theta) T(psi)`` (eq. 2) and the telescoped difference,
        ``|R(t) w - R_mid w| <= dpsi |w_xy| + dtheta |(T_psi w)_yz| + dphi
        |(T_theta T_psi w)_xz|`` (each ``T`` at the midpoint): a rotation by ``d``
        moves a vector by at most ``d`` times its part across the rotation axis.
        """
        if not turn.any():
            return np.zeros(w.shape[:2])
        ang = mid.angles
        v1 = np.einsum("nij,nkj->nki", rotation(0.0, 0.0, ang[:, 2]), w)
        v2 = np.einsum("nij,nkj->nki", rotation(0.0, ang[:, 1], 0.0), v1)
        moved = (turn[:, None, 2] * np.hypot(w[..., 0], w[..., 1])
                 + turn[:, None, 1] * np.hypot(v1[..., 1], v1[..., 2])
                 + turn[:, None, 0] * np.hypot(v2[..., 0], v2[..., 2]))
        return self.kind.radius(mid.dims)[:, None] * moved

    def _mesh_clear(self, pa, pb, mid: ObstacleParams, delta: np.ndarray) -> np.ndarray:
        out = np.zeros(pa.shape[0], bool)
        rot = _rot_rows(mid)
        for k in range(pa.shape[0]):
            if not np.isfinite(delta[k]) or mid.dims[k, 0] <= 0:
                continue
            tf = fcl.Transform(np.ascontiguousarray(rot[k].T), mid.anchor[k])
            obj = fcl.CollisionObject(self._bvh(float(mid.dims[k, 0])), tf)
            d = fcl.distance(obj, fcl_segment(pa[k], pb[k]), fcl.DistanceRequest(),
                             fcl.DistanceResult())
            out[k] = d > delta[k]
        if out.any():
            # far from the surface and one point outside: the whole sub-segment is outside
            o = np.nonzero(out)[0]
            sub = ObstacleParams(mid.anchor[o], mid.dims[o], mid.angles[o])
            out[o[mesh_contains(self._mesh_local(pa[o], sub), self._tri)]] = False
        return out

    def _broadphase(self, fl: _Flight) -> np.ndarray:
        """Segments whose box meets the box of everything the obstacle sweeps in flight."""
        lo, hi = self.params_bounds(fl.t0, np.maximum(fl.t0, fl.t1))
        if self.is_mesh:
            rho = np.maximum(np.abs(lo.dims[:, 0]), np.abs(hi.dims[:, 0])) * self._vmax
        else:
            rho = self.kind.radius(self.kind.envelope(lo.dims, hi.dims))
        blo = lo.anchor - rho[:, None]
        bhi = hi.anchor + rho[:, None]
        slo = np.minimum(fl.p0, fl.p1)
        shi = np.maximum(fl.p0, fl.p1)
        near = np.all((slo <= bhi) & (shi >= blo), axis=1)
        return near | ~np.isfinite(rho)

    def segments_hit(self, fl: _Flight) -> np.ndarray:
        """``(n,) bool``: conservatively, the obstacle may meet the vehicle in flight."""
        n = fl.p0.shape[0]
        hit = np.zeros(n, bool)
        seg = np.nonzero(self._broadphase(fl))[0]
        # start from INITIAL_SLICES equal slices per flight (fewer, larger array passes)
        t0 = fl.t0[seg]
        dur = np.maximum(fl.t1[seg], t0) - t0
        frac = np.arange(INITIAL_SLICES) / INITIAL_SLICES
        ta = (t0[:, None] + dur[:, None] * frac).ravel()
        tb = (t0[:, None] + dur[:, None] * (frac + 1.0 / INITIAL_SLICES)).ravel()
        tb[INITIAL_SLICES - 1 :: INITIAL_SLICES] = t0 + dur  # the last slice ends exactly at t1
        seg = np.repeat(seg, INITIAL_SLICES)
        for _depth in range(MAX_DEPTH - INITIAL_LEVELS + 1):
            if seg.size == 0:
                return hit
            if seg.size > MAX_SLICES:
                hit[seg] = True
                return hit
            tm = 0.5 * (ta + tb)
            k = seg.size
            pos = fl.position(np.concatenate([seg, seg, seg]), np.concatenate([tm, ta, tb]))
            pm, pa, pb = pos[:k], pos[k : 2 * k], pos[2 * k :]
            mid = self.params_at(tm)
            inside = self._contains_at(pm, mid)
            hit[seg[inside]] = True
            keep = ~hit[seg]
            if not keep.all():
                seg, ta, tb, tm, pa, pb = (a[keep] for a in (seg, ta, tb, tm, pa, pb))
                mid = ObstacleParams(mid.anchor[keep], mid.dims[keep], mid.angles[keep])
            if seg.size == 0:
                return hit
            lo, hi = self.params_bounds(ta, tb)
            keep = ~self._grown_misses(pa, pb, mid, lo, hi)
            seg, ta, tb, tm = seg[keep], ta[keep], tb[keep], tm[keep]
            # bisect the undecided slices
            seg = np.concatenate([seg, seg])
            ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        hit[np.unique(seg)] = True  # undecided at the depth limit: conservative
        return hit
