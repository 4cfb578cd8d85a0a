"""The conservative test of a flight against one moving obstacle (sec. V.B).

Adaptive bisection in time: on a slice ``[ta, tb]`` the vehicle sweeps the
straight sub-segment ``p(ta) -> p(tb)`` and the obstacle stays inside its pose at
the slice midpoint grown by ``delta``, a proven bound on how far any of its
points moves (interval bounds of the time functions); missing that grown shape
proves the slice clear, and so does missing the swept box (the open half-spaces
bounding every pose of the slice along the world axes, the obstacle's own axes
and a pyramid's sides, each pushed only as far as the motion goes that way),
which is what settles a flight touching a face the obstacle slides along. The
vehicle inside the exact obstacle at the midpoint proves a hit, anything else is
bisected, and a slice still undecided at the depth limit counts as a hit.
"""

from __future__ import annotations

import fcl
import numpy as np

from .distance import mesh_point_distance, mesh_segment_distance
from .flight import Flight
from .frames import rotation
from .kernels import apply_rotation, box_support, clip_open, mesh_contains
from .kinds import kind_of, rot_rows
from .motion import Constant, ObstacleParams, ObstacleSpec, TimeExpression
from .primitives import fcl_segment
from .translation_kernels import HIT, OPEN, translating_ellipsoid

MAX_DEPTH = 18  # bisection levels for a moving obstacle (slices of 2**-18 of a flight)
MAX_SLICES = 50_000  # undecided slices per obstacle per call beyond which segments count as hit
INITIAL_LEVELS = 3  # each flight starts as 2**3 equal slices
INITIAL_SLICES = 2**INITIAL_LEVELS

# directions of the swept-box test: the world axes and the obstacle's own axes, both ways
_AXES = np.concatenate([np.eye(3), -np.eye(3)])
_AXES.setflags(write=False)


class MovingObstacle:
    """Conservative swept checks for one obstacle whose parameters depend on time."""

    def __init__(self, index: int, spec: ObstacleSpec) -> None:
        self.index = index
        self.spec = spec
        self.kind = kind_of(spec.kind)
        self.margin = float(spec.margin)  # the vehicle keeps at least this far from the surface
        self.window = spec.active  # (t_on, t_off): present only then; None: always
        self.is_mesh = not self.kind.convex  # tested through its triangles
        if self.is_mesh:
            v = np.asarray(spec.mesh.vertices, float)
            self._tri = np.asarray(spec.mesh.triangles, float)
            self._vmax = float(np.linalg.norm(v, axis=1).max())
            self._bvh_cache: dict[float, fcl.BVHModel] = {}
        self._funcs = (*spec.anchor, *spec.dims, *spec.angles)
        self._nd = len(spec.dims)
        self._const = np.array([f.is_constant for f in self._funcs])
        self._const_vals = np.array([float(np.asarray(f.value(np.zeros(1)))[0]) if c else 0.0
                                     for f, c in zip(self._funcs, self._const, strict=True)])
        self._varying = [j for j, c in enumerate(self._const) if not c]
        # a constant orientation is computed once
        self._fixed_rot = (rotation(*self._const_vals[-3:]) if self._const[-3:].all() and
                           not self.is_mesh else None)
        self._translation = self._translating()

    def _translating(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(m, a, b)`` when the obstacle is an ellipsoid of constant shape whose centre
        moves as ``a + b t`` (world-to-unit-ball matrix ``m``), always present and
        without a margin: the flights its test decides at once
        (:mod:`.translation_kernels`); else None."""
        if (self.kind.name != "ellipsoid" or self.window is not None or self.margin > 0
                or self._fixed_rot is None or not self._const[3:].all()):
            return None
        a, b = np.zeros(3), np.zeros(3)
        for j, f in enumerate(self.spec.anchor):
            if isinstance(f, Constant):
                a[j] = f.c
                continue
            line = f.expression.affine_in("t") if isinstance(f, TimeExpression) else None
            if line is None:
                return None
            a[j], b[j] = line
        axes = self._const_vals[3:6]
        if not (np.all(axes > 0) and np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            return None
        return np.ascontiguousarray(self._fixed_rot / axes[:, None]), a, b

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
        t = np.asarray(t, float)
        return self._contains_at(pts, self.params_at(t)) & self.spec.active_at(t)

    def within_margin(self, pts: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Inside, or closer than the margin to the surface, at the times ``t`` (never
        outside the obstacle's time window)."""
        t = np.asarray(t, float)
        p = self.params_at(t)
        out = self._contains_at(pts, p)
        if self.margin > 0:
            out |= self._closer_than_margin(pts, p)
        return out & self.spec.active_at(t)

    def _closer_than_margin(self, pts: np.ndarray, p: ObstacleParams) -> np.ndarray:
        """Closer than the margin to the obstacle at each row's parameters: the exact
        distance (a kind with compiled bounds decides most rows without it)."""
        with np.errstate(all="ignore"):
            if self.is_mesh:
                return self.distance_at(pts, p) < self.margin
            return self.kind.points_within(pts, np.array([self.margin]),
                                           *self.kind.args(p, self._fixed_rot))

    def span(self, fl: Flight) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The flights that can meet the obstacle and the times they may: ``rows``,
        ``lo``, ``hi`` (the whole flight; with a window, the part flown inside it)."""
        if self.window is None:
            return np.arange(fl.t0.shape[0]), fl.t0, np.maximum(fl.t1, fl.t0)
        return fl.within(*self.window)

    def _contains_at(self, pts: np.ndarray, p: ObstacleParams) -> np.ndarray:
        if self.is_mesh:
            return mesh_contains(self._mesh_local(pts, p), self._tri)
        return self.kind.contains(pts, *self.kind.args(p, self._fixed_rot))

    def distance_at(self, pts: np.ndarray, p: ObstacleParams) -> np.ndarray:
        """Exact distance from each point to the obstacle at its row's parameters."""
        if self.is_mesh:
            with np.errstate(all="ignore"):
                return mesh_point_distance(self._mesh_local(pts, p), self._tri) * np.abs(
                    p.dims[:, 0])
        return self.kind.point_distance(pts, *self.kind.args(p, self._fixed_rot))

    def _mesh_local(self, pts: np.ndarray, p: ObstacleParams) -> np.ndarray:
        rot = rot_rows(p)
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

    def motion_bound(self, mid: ObstacleParams, lo: ObstacleParams, hi: ObstacleParams
                     ) -> tuple[np.ndarray, ObstacleParams]:
        """``delta (n,)`` and the envelope at the midpoint pose: every pose of the
        slice lies within ``delta`` of the envelope (the bound :meth:`_grown_misses`
        grows the shape by). Convex kinds only."""
        dc = np.maximum(hi.anchor - mid.anchor, mid.anchor - lo.anchor)
        dang = np.maximum(hi.angles - mid.angles, mid.angles - lo.angles).sum(-1)
        dims = self.kind.envelope(lo.dims, hi.dims)
        with np.errstate(invalid="ignore"):
            delta = np.linalg.norm(dc, axis=-1) + self.kind.radius(dims) * dang
        return delta, ObstacleParams(mid.anchor, dims, mid.angles)

    def clearance_bound(self, fl: Flight, tolerance: float, rounds: int) -> tuple[float, float]:
        """A lower bound of the smallest distance between the flight and the obstacle
        (never above the true one), and an instant where a distance within
        ``tolerance`` of it is reached (:mod:`.clearance`)."""
        rows, lo, hi = self.span(fl)
        if rows.size == 0:  # never flown while the obstacle is there
            return np.inf, float(fl.t0[0])
        n = rows.size
        seg = np.repeat(rows, INITIAL_SLICES)
        frac = np.tile(np.arange(INITIAL_SLICES) / INITIAL_SLICES, n)
        dur = np.repeat(hi - lo, INITIAL_SLICES)
        ta = np.repeat(lo, INITIAL_SLICES) + dur * frac
        tb = ta + dur / INITIAL_SLICES
        best_reached, best_time = np.inf, float(lo[0])
        lower_done = np.inf  # the smallest bound of the slices no longer split
        for _ in range(rounds + 1):
            tm, pm, pa, pb, mid = self._slices(fl, seg, ta, tb)
            reached = self.distance_at(pm, mid)
            j = int(np.argmin(reached))
            if reached[j] < best_reached:
                best_reached, best_time = float(reached[j]), float(tm[j])
            if self._translation is not None:
                lower = self._translated_lower(fl, seg, ta, tb, tm, pa, pb, mid,
                                               self._translation[2])
            else:
                lower = self._slice_lower(pa, pb, mid, *self.params_bounds(ta, tb))
            split = lower < best_reached - tolerance
            if (~split).any():
                lower_done = min(lower_done, float(lower[~split].min()))
            if not split.any():
                break
            if _ == rounds or split.sum() > MAX_SLICES:
                lower_done = min(lower_done, float(lower[split].min()))
                break
            seg, ta, tb, tm = seg[split], ta[split], tb[split], tm[split]
            seg = np.concatenate([seg, seg])
            ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
        return max(0.0, min(lower_done, best_reached)), best_time

    def _slice_lower(self, pa, pb, mid: ObstacleParams, lo: ObstacleParams,
                     hi: ObstacleParams) -> np.ndarray:
        """Per slice: at most the distance between the sub-segment ``pa -> pb`` and any
        pose of the slice (0 where unknown)."""
        with np.errstate(all="ignore"):
            if self.is_mesh:
                # every pose of the slice lies within delta of the midpoint pose
                delta, scale = self._mesh_delta(mid, lo, hi)
                local0, local1 = self._mesh_local(pa, mid), self._mesh_local(pb, mid)
                d = mesh_segment_distance(local0, local1, self._tri)[0] * np.abs(scale)
            else:
                delta, env = self.motion_bound(mid, lo, hi)
                d = self.kind.segment_distance(pa, pb, *self.kind.args(env, self._fixed_rot))[0]
            out = d - delta
        return np.where(np.isfinite(out), np.maximum(out, 0.0), 0.0)

    def _translated_lower(self, fl: Flight, seg, ta, tb, tm, pa, pb, mid: ObstacleParams,
                          b: np.ndarray) -> np.ndarray:
        """Per slice, for an ellipsoid translating at constant velocity ``b``: at most the
        distance between the vehicle and the obstacle over the slice.

        Relative to the obstacle the vehicle flies ``q(t) = p(t) - b t``, whose second
        derivative is the vehicle's own acceleration along its segment: over a slice of
        length ``dt`` it stays within ``|p''| dt^2 / 8`` of the chord between its ends.
        So the chord's distance to the obstacle at the midpoint pose (its ends moved to
        that pose), less that deviation, bounds the slice, and halving a slice quarters
        the deviation (the general bound of :meth:`_slice_lower` only halves it)."""
        qa = pa - b * (ta - tm)[:, None]
        qb = pb - b * (tb - tm)[:, None]
        with np.errstate(all="ignore"):
            d = self.kind.segment_distance(qa, qb, *self.kind.args(mid, self._fixed_rot))[0]
            length = np.linalg.norm(fl.p1[seg] - fl.p0[seg], axis=-1)
            s_total = fl.s_total[seg]
            bend = np.where(s_total > 0, np.abs(fl.acc[seg]) * length / s_total, 0.0)
            out = d - bend * (tb - ta) ** 2 / 8
        return np.where(np.isfinite(out), np.maximum(out, 0.0), 0.0)

    def _mesh_delta(self, mid: ObstacleParams, lo: ObstacleParams, hi: ObstacleParams
                    ) -> tuple[np.ndarray, np.ndarray]:
        """A mesh's motion bound over a slice about its midpoint pose (mid scale)."""
        dc = np.maximum(hi.anchor - mid.anchor, mid.anchor - lo.anchor)
        dang = np.maximum(hi.angles - mid.angles, mid.angles - lo.angles).sum(-1)
        dscale = np.maximum(hi.dims[:, 0] - mid.dims[:, 0], mid.dims[:, 0] - lo.dims[:, 0])
        rho = np.maximum(np.abs(hi.dims[:, 0]), np.abs(lo.dims[:, 0])) * self._vmax
        return np.linalg.norm(dc, axis=-1) + rho * dang + dscale * self._vmax, mid.dims[:, 0]

    def _grown_misses(self, pa, pb, mid: ObstacleParams, lo: ObstacleParams,
                      hi: ObstacleParams) -> np.ndarray:
        """Whether each sub-segment misses the slice's whole swept obstacle."""
        if self.is_mesh:
            delta = self._mesh_delta(mid, lo, hi)[0]
            return self._mesh_clear(pa, pb, mid, delta + self.margin)
        delta, grown = self.motion_bound(mid, lo, hi)  # turning moves a point radius * dang
        dims = grown.dims
        finite = np.isfinite(delta) & np.all(np.isfinite(dims), axis=-1)
        out = np.zeros(pa.shape[0], bool)
        if not finite.any():
            return out
        f = np.nonzero(finite)[0]
        env = ObstacleParams(mid.anchor[f], dims[f], mid.angles[f])
        args = self.kind.inflate(self.kind.args(env, self._fixed_rot), delta[f] + self.margin)
        out[f] = ~self.kind.hit(pa[f], pb[f], *args)
        # the rest near the surface (missing the envelope at the midpoint pose, which the
        # swept box holds) may be a touch: settle it with the per-direction bound
        near = np.flatnonzero(~out[f])
        if near.size:
            at_mid = ObstacleParams(env.anchor[near], env.dims[near], env.angles[near])
            args = self.kind.args(at_mid, self._fixed_rot)
            if self.margin > 0:
                # exact: at least delta + margin from the envelope at the midpoint pose
                # keeps the margin from every pose of the slice (each within delta of it)
                dist = self.kind.segment_distance(pa[f[near]], pb[f[near]], *args)[0]
                out[f[near[dist >= delta[f[near]] + self.margin]]] = True
                near = near[(dist >= self.margin) & (dist < delta[f[near]] + self.margin)]
            else:
                near = near[~self.kind.hit(pa[f[near]], pb[f[near]], *args)]
        rest = f[near]
        if rest.size:
            turn = np.maximum(hi.angles - mid.angles, mid.angles - lo.angles)[rest]
            sub = ObstacleParams(mid.anchor[rest], dims[rest], mid.angles[rest])
            out[rest] = self._swept_box_misses(pa[rest], pb[rest], sub, lo.anchor[rest],
                                               hi.anchor[rest], turn, self.margin)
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
        rot = np.broadcast_to(rot_rows(mid, self._fixed_rot), (n, 3, 3))
        local = [np.broadcast_to(_AXES, (n, 6, 3))]
        with np.errstate(all="ignore"):
            sides = self.kind.faces(mid.dims)
        if sides is not None:
            local.append(sides)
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
        rot = rot_rows(mid)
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

    def _broadphase(self, fl: Flight, rows: np.ndarray, t0: np.ndarray, t1: np.ndarray
                    ) -> np.ndarray:
        """Which of the segments ``rows`` have a box meeting the box of everything the
        obstacle sweeps while each is flown from ``t0`` to ``t1`` (one per row)."""
        lo, hi = self.params_bounds(t0, t1)
        if self.is_mesh:
            rho = np.maximum(np.abs(lo.dims[:, 0]), np.abs(hi.dims[:, 0])) * self._vmax
        else:
            rho = self.kind.radius(self.kind.envelope(lo.dims, hi.dims))
        blo = lo.anchor - (rho + self.margin)[:, None]
        bhi = hi.anchor + (rho + self.margin)[:, None]
        p0, p1 = fl.p0[rows], fl.p1[rows]
        slo = np.minimum(p0, p1)
        shi = np.maximum(p0, p1)
        near = np.all((slo <= bhi) & (shi >= blo), axis=1)
        return near | ~np.isfinite(rho)

    def _slices(self, fl: Flight, seg: np.ndarray, ta: np.ndarray, tb: np.ndarray):
        """Per slice ``[ta, tb]`` of flight ``seg``: its midpoint time, the vehicle at the
        midpoint, start and end, and the obstacle's parameters at the midpoint."""
        tm = 0.5 * (ta + tb)
        k = seg.size
        pos = fl.position(np.concatenate([seg, seg, seg]), np.concatenate([tm, ta, tb]))
        return tm, pos[:k], pos[k:2 * k], pos[2 * k:], self.params_at(tm)

    def segments_hit(self, fl: Flight) -> np.ndarray:
        """``(n,) bool``: conservatively, the obstacle may meet the vehicle in flight.

        An ellipsoid translating at constant velocity decides every flight clear of
        its surface by a band at once (:mod:`.translation_kernels`); the rest, and
        every other obstacle, by the bisection."""
        if self._translation is None:
            return self._bisected(fl)
        verdict = np.empty(fl.p0.shape[0], np.int8)
        m, a, b = self._translation
        translating_ellipsoid(np.ascontiguousarray(fl.p0), np.ascontiguousarray(fl.p1),
                              fl.t0, fl.t1, fl.v0, fl.acc, fl.s_total, m, a, b, verdict)
        hit = verdict == HIT
        near = np.flatnonzero(verdict == OPEN)
        if near.size:
            hit[near] = self._bisected(fl.subset(near))
        return hit

    def _bisected(self, fl: Flight) -> np.ndarray:
        """:meth:`segments_hit` by the adaptive bisection in time (module docstring)."""
        n = fl.p0.shape[0]
        hit = np.zeros(n, bool)
        # each flight from when the obstacle may be met (its window) to when it may no more
        rows, t_lo, t_hi = self.span(fl)
        near = np.nonzero(self._broadphase(fl, rows, t_lo, t_hi))[0]
        seg = rows[near]
        # start from INITIAL_SLICES equal slices per flight (fewer, larger array passes)
        t0 = t_lo[near]
        dur = t_hi[near] - t0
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
            tm, pm, pa, pb, mid = self._slices(fl, seg, ta, tb)
            inside = self._contains_at(pm, mid)
            if self.margin > 0 and not inside.all():  # closer than the margin at the
                out = np.flatnonzero(~inside)  # midpoint: a proven breach
                inside[out] = self._closer_than_margin(
                    pm[out], ObstacleParams(mid.anchor[out], mid.dims[out], mid.angles[out]))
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
