"""Which obstacles touch or overlap one another, and which stand on the ground.

Obstacles are open sets (touching is not colliding, PAPER-NOTES 13), so the face
that two abutting obstacles share belongs to neither of them, and a flight along it
would pass through what is, to anyone looking, one solid. The ground is a solid
too (no flight goes below h = 0), and the floor face of an obstacle standing on it
is such a seam. The rule that closes every seam:

* two obstacles whose closures come within ``tolerance`` of each other (touching,
  overlapping, or apart by no more than that) form a *contact pair*, but only while
  both exist: two time windows that never share an instant make no pair;
* an obstacle whose lowest point lies within ``tolerance`` of h = 0 *stands on the
  ground*, and so does a mesh reaching deeper with a vertex within ``tolerance``
  of h = 0;
* every obstacle in a pair keeps the vehicle at least a *hair* (``>= tolerance``)
  away: its margin becomes ``max(margin, hair)`` (:func:`sealed`), so every point
  of a shared face and of a gap up to ``tolerance`` wide is refused, by every test
  that already enforces margins. Two convex obstacles whose interiors are proven
  to overlap (a point strictly inside both) need no hair, unless a third body
  (an obstacle, or the ground) meets both;
* an obstacle on the ground has its floor lowered a little below h = 0
  (:mod:`.floors`: the same shape above its old floor), so h = 0 under it is
  inside it; a kind or pose that cannot be lowered exactly keeps a hair instead.

Why this closes every seam: a seam point (inside the union's closure, in no open
obstacle) lies on the closures of at least two bodies, the ground counting as one,
for one obstacle alone has no such point (a convex one, a prism, or a mesh whose
surface does not touch itself). Two convex bodies whose interiors overlap have
none either: at a common boundary point their outward normals are not opposite,
so points outside both lie arbitrarily close. So the bodies through a seam point
include a pair that merely touches (kept a hair away, or an obstacle and the
ground, sealed), or three that meet two by two (each kept a hair away). An
obstacle with the ground makes a seam only where their interiors do not overlap:
a convex obstacle (or a prism, an upright extrusion) reaching more than
``tolerance`` below the ground has none, which is why only floors near h = 0
count; nor has a mesh whose surface crosses h = 0 with no vertex near it (each
face crossing h = 0 leaves free points just above it).

Static and windowed (fixed) pairs are decided by FCL's exact distance between the
two shapes after a broadphase of their boxes (a truncated cone's FCL shape holds
the cone, which only adds pairs). A pair with a moving obstacle is decided by
boxes alone: their swept boxes over the time both exist, grown by ``tolerance``,
meet (a pair that cannot be proven apart this cheaply counts as touching). A
moving obstacle stands on the ground unless its swept box stays above
``tolerance``, or, for a convex kind of constant orientation, its lowest point is
proven below ``-tolerance`` throughout.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .frames import rotation
from .kinds import kind_of, obstacle_at
from .motion import (
    Constant,
    ObstacleParams,
    ObstacleSpec,
    params_at,
    params_bounds,
)

#: the contact tolerance relative to the space's size (its largest extent): far
#: above the rounding of coordinates and of FCL's distances, far below any gap a
#: vehicle could fly through
CONTACT_TOLERANCE = 1e-6

_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class Contacts:
    """Which obstacles (indices into the specs) touch or overlap, and which stand on
    the ground, found with ``tolerance``."""

    pairs: tuple[tuple[int, int], ...]  # i < j, sorted
    overlapping: tuple[bool, ...]  # per pair: two convex interiors proven to overlap
    grounded: tuple[int, ...]  # a floor on the ground (a seam with it), sorted
    reaching: tuple[int, ...]  # at or below ``tolerance`` somewhere (meeting the ground)
    tolerance: float

    def kept_apart(self) -> tuple[int, ...]:
        """The obstacles of the pairs that need a hair, sorted: every pair not proven to
        overlap, and an overlapping one that a third body (obstacle or ground) meets."""
        near: dict[int, set[int]] = {}
        for i, j in self.pairs:
            near.setdefault(i, set()).add(j)
            near.setdefault(j, set()).add(i)
        ground = set(self.reaching)
        out: set[int] = set()
        for (i, j), overlap in zip(self.pairs, self.overlapping, strict=True):
            if not overlap or (i in ground and j in ground) or near[i] & near[j]:
                out |= {i, j}
        return tuple(sorted(out))


def contact_tolerance(length: float, width: float, height: float) -> float:
    """The tolerance for a space of these extents: :data:`CONTACT_TOLERANCE` times its
    largest extent (at least 1)."""
    return CONTACT_TOLERANCE * max(length, width, height, 1.0)


def _period(spec: ObstacleSpec, horizon: float) -> tuple[float, float] | None:
    """The closed interval of flight times in [0, horizon] the obstacle exists (None:
    never)."""
    on, off = (0.0, horizon) if spec.active is None else spec.active
    on, off = max(on, 0.0), min(off, horizon)
    return (on, off) if on <= off else None


_AXES = np.concatenate([np.eye(3), -np.eye(3)])


def _swept_box(spec: ObstacleSpec, t0: float, t1: float) -> np.ndarray:
    """``(2, 3)`` a box holding every pose of a moving obstacle over [t0, t1]: the
    anchor's box plus the support of the dims envelope along the world axes (a
    convex kind of constant orientation), else plus a bounding radius."""
    lo, hi = params_bounds(spec, np.array([t0]), np.array([t1]))
    kind = kind_of(spec.kind)
    if kind.convex and all(a.is_constant for a in spec.angles):
        env = kind.envelope(lo.dims, hi.dims)
        u = (rotation(*params_at(spec, t0).angles[0]) @ _AXES.T).T.reshape(1, 6, 3)
        with np.errstate(all="ignore"):
            reach = np.asarray(kind.support(env, u), float).reshape(6)
        if np.all(np.isfinite(reach)):
            return np.stack([lo.anchor[0] - reach[3:], hi.anchor[0] + reach[:3]])
    if kind.convex:
        rho = float(kind.radius(kind.envelope(lo.dims, hi.dims))[0])
    else:  # a mesh: its scale times its farthest vertex from the file origin
        v = np.asarray(spec.mesh.vertices, float)
        rho = float(max(abs(lo.dims[0, 0]), abs(hi.dims[0, 0])) * np.linalg.norm(v, axis=1).max())
    if not np.isfinite(rho):
        return np.array([[-np.inf] * 3, [np.inf] * 3])
    return np.stack([lo.anchor[0] - rho, hi.anchor[0] + rho])


def _lowest_at_most(spec: ObstacleSpec, t0: float, t1: float) -> float:
    """An upper bound of a moving obstacle's lowest point over [t0, t1] (inf: none
    proven): for a convex kind of constant orientation, the highest anchor minus
    the downward reach of the smallest dims (a kind's shape grows with its dims)."""
    kind = kind_of(spec.kind)
    if not (kind.convex and kind.dims_are_lengths) or not all(a.is_constant for a in spec.angles):
        return np.inf
    lo, hi = params_bounds(spec, np.array([t0]), np.array([t1]))
    angles = params_at(spec, t0).angles[0]
    u = (rotation(*angles) @ _DOWN).reshape(1, 1, 3)
    with np.errstate(all="ignore"):
        reach = float(np.asarray(kind.support(lo.dims, u)).reshape(-1)[0])
    out = float(hi.anchor[0, 2]) - reach
    return out if np.isfinite(out) else np.inf


def _fixed_boxes(specs: Sequence[ObstacleSpec], ids: list[int], times: list[float]
                 ) -> np.ndarray:
    """``(len(ids), 2, 3)`` the exact boxes of fixed obstacles of one grouped kind (not
    a mesh, not a prism), all at once: their parameter rows stacked, as the world
    builds them."""
    kind = kind_of(specs[ids[0]].kind)
    rows = []
    for i, t in zip(ids, times, strict=True):
        fs = (*specs[i].anchor, *specs[i].dims, *specs[i].angles)
        if all(type(f) is Constant for f in fs):
            rows.append([f.c for f in fs])
        else:
            p = params_at(specs[i], t)
            rows.append([*p.anchor[0], *p.dims[0], *p.angles[0]])
    table = np.array(rows, dtype=float)
    k = table.shape[1] - 6
    p = ObstacleParams(table[:, :3], table[:, 3:3 + k], table[:, 3 + k:])
    return np.asarray(kind.boxes(p, kind.args(p)), float)


def _stands(spec: ObstacleSpec, box: np.ndarray, when: tuple[float, float],
            tolerance: float, primitive: Any = None) -> bool:
    """Whether the obstacle (its box over its time ``when``; a mesh's ``primitive``)
    stands on the ground."""
    low = float(box[0, 2])
    if low > tolerance:
        return False
    kind = kind_of(spec.kind)
    if not spec.is_fixed:
        return _lowest_at_most(spec, *when) >= -tolerance
    if low >= -tolerance:
        return True
    if kind.convex or kind.parted:  # reaching deeper, it overlaps the ground: no seam
        return False
    # a mesh reaching deeper: its surface crosses h = 0 across (no seam there) unless a
    # vertex lies near it, where a face could rest on the ground
    triangles = (primitive or obstacle_at(spec, when[0])).triangles
    return bool(np.any(np.abs(triangles[..., 2]) <= tolerance))


def _box_pairs(boxes: np.ndarray, pad: float) -> np.ndarray:
    """``(k, 2)`` index pairs ``i < j`` whose boxes ``(n, 2, 3)``, grown by ``pad``,
    meet: a sweep along x (sorted lower ends), then the other axes."""
    n = boxes.shape[0]
    if n < 2:
        return np.zeros((0, 2), np.int64)
    order = np.argsort(boxes[:, 0, 0], kind="stable")
    b = boxes[order]
    lo_x = b[:, 0, 0]
    ends = np.searchsorted(lo_x, b[:, 1, 0] + 2 * pad, side="right")  # boxes after i in reach
    counts = np.maximum(ends - np.arange(n) - 1, 0)
    first = np.repeat(np.arange(n), counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    second = first + 1 + offsets
    meet = np.all((b[first, 0, 1:] <= b[second, 1, 1:] + 2 * pad)
                  & (b[second, 0, 1:] <= b[first, 1, 1:] + 2 * pad), axis=1)
    i, j = order[first[meet]], order[second[meet]]
    return np.sort(np.stack([i, j], axis=1), axis=1)


def find_contacts(specs: Sequence[ObstacleSpec], tolerance: float,
                  horizon: float) -> Contacts:
    """The contact pairs and the obstacles on the ground (see the module docstring),
    over the flight times [0, ``horizon``]."""
    import fcl  # the exact distances (geometry/ owns FCL)

    n = len(specs)
    periods = [_period(s, horizon) for s in specs]
    boxes = np.zeros((n, 2, 3))
    present = np.array([when is not None for when in periods])  # there while anyone flies
    fixed = [s.is_fixed for s in specs]
    prims: dict[int, Any] = {}  # the primitives built so far (meshes, prisms, pair members)
    by_kind: dict[str, list[int]] = {}
    for i in np.flatnonzero(present).tolist():
        s = specs[i]
        kind = kind_of(s.kind)
        if not fixed[i]:
            boxes[i] = _swept_box(s, *periods[i])  # type: ignore[misc]
        elif kind.family is None or kind.parted:  # meshes, prisms: through their primitives
            prims[i] = obstacle_at(s, periods[i][0])  # type: ignore[index]
            boxes[i] = prims[i].aabb()
        else:
            by_kind.setdefault(s.kind, []).append(i)
    for ids_of_kind in by_kind.values():
        times = [periods[i][0] for i in ids_of_kind]  # type: ignore[index]
        boxes[ids_of_kind] = _fixed_boxes(specs, ids_of_kind, times)
    grounded = [i for i in np.flatnonzero(present).tolist()
                if _stands(specs[i], boxes[i], periods[i], tolerance,  # type: ignore[arg-type]
                           prims.get(i))]
    reaching = [i for i in np.flatnonzero(present).tolist() if boxes[i, 0, 2] <= tolerance]
    ids = np.flatnonzero(present)
    pairs: list[tuple[int, int]] = []
    overlapping: list[bool] = []
    fcl_of: dict[int, object] = {}
    request = fcl.DistanceRequest()
    for a, b in _box_pairs(boxes[ids], tolerance)[:, :].tolist():
        i, j = int(ids[a]), int(ids[b])
        (on_i, off_i), (on_j, off_j) = periods[i], periods[j]  # type: ignore[misc]
        on, off = max(on_i, on_j), min(off_i, off_j)
        if on > off:  # never both there
            continue
        if not (fixed[i] and fixed[j]):  # apart unless their boxes over that time meet
            box_i = boxes[i] if fixed[i] else _swept_box(specs[i], on, off)
            box_j = boxes[j] if fixed[j] else _swept_box(specs[j], on, off)
            if np.any(box_i[0] > box_j[1] + tolerance) or np.any(box_j[0] > box_i[1] + tolerance):
                continue
        if fixed[i] and fixed[j]:
            for k in (i, j):
                if k not in prims:
                    prims[k] = obstacle_at(specs[k], periods[k][0])  # type: ignore[index]
            if _inside_both(specs[i], specs[j], prims[i], prims[j], boxes[i], boxes[j]):
                # a point strictly inside both: they overlap, and so meet (no FCL needed)
                pairs.append((min(i, j), max(i, j)))
                overlapping.append(True)
                continue
            for k in (i, j):
                if k not in fcl_of:
                    fcl_of[k] = prims[k].to_fcl()
            d = fcl.distance(fcl_of[i], fcl_of[j], request, fcl.DistanceResult())
            if d > tolerance:
                continue
        pairs.append((min(i, j), max(i, j)))
        overlapping.append(fixed[i] and fixed[j] and _overlap_proven(
            specs[i], specs[j], fcl_of.get(i), fcl_of.get(j), prims.get(i), prims.get(j)))
    order = sorted(range(len(pairs)), key=pairs.__getitem__)
    return Contacts(pairs=tuple(pairs[k] for k in order),
                    overlapping=tuple(overlapping[k] for k in order),
                    grounded=tuple(grounded), reaching=tuple(reaching), tolerance=tolerance)


def _overlap_proven(a: ObstacleSpec, b: ObstacleSpec, fa: Any, fb: Any, pa: Any,
                    pb: Any) -> bool:
    """Whether two fixed convex obstacles' interiors are proven to overlap: a point
    strictly inside both among FCL's contact points (exact containment of each shape;
    the centre of their boxes' common part was tried first, by :func:`_inside_both`)."""
    import fcl

    if not (_convex(a) and _convex(b)) or fa is None or fb is None:
        return False
    request = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
    result = fcl.CollisionResult()
    fcl.collide(fa, fb, request, result)
    if not result.contacts:
        return False
    points = np.array([np.asarray(c.pos, float) for c in result.contacts])
    return bool(np.any(pa.contains(points) & pb.contains(points)))


def _inside_both(a: ObstacleSpec, b: ObstacleSpec, pa: Any, pb: Any, box_a: np.ndarray,
                 box_b: np.ndarray) -> bool:
    """Whether the centre of two convex obstacles' common box part lies strictly inside
    both (exact containment): a cheap proof that they overlap, tried before FCL."""
    if not (_convex(a) and _convex(b)):
        return False
    lo, hi = np.maximum(box_a[0], box_b[0]), np.minimum(box_a[1], box_b[1])
    if np.any(lo > hi):
        return False
    centre = (0.5 * (lo + hi)).reshape(1, 3)
    return bool(pa.contains(centre)[0] and pb.contains(centre)[0])


def _convex(spec: ObstacleSpec) -> bool:
    kind = kind_of(spec.kind)
    return kind.convex and kind.family is not None and not kind.parted


def sealed(specs: Sequence[ObstacleSpec], contacts: Contacts, hair: float
           ) -> tuple[tuple[ObstacleSpec, ...], tuple[int, ...], tuple[int, ...]]:
    """The specs with every seam closed: the obstacles of :meth:`Contacts.kept_apart`
    kept at least ``hair`` away (their margin raised to it where smaller), and each
    other obstacle on the ground with a margin below ``hair`` lowered below it
    (:func:`.floors.lowered`), or kept a hair away where it cannot be. Returns the
    specs and the indices kept apart and lowered (an obstacle whose own margin is at
    least ``hair`` is unchanged, and in neither)."""
    from .floors import lowered

    out = list(specs)
    apart = set(contacts.kept_apart())
    down: list[int] = []
    for i in contacts.grounded:
        if i in apart or out[i].margin >= hair:  # a margin keeps it off its floor too
            continue
        low = lowered(out[i], hair)
        if low is None:
            apart.add(i)
        else:
            out[i] = low
            down.append(i)
    apart = {i for i in apart if out[i].margin < hair}
    for i in apart:
        out[i] = replace(out[i], margin=float(hair))
    return tuple(out), tuple(sorted(apart)), tuple(down)
