"""Other vehicles in the NLP: a point flown by the flight law, kept its separation away.

Another vehicle (:class:`~traj4d.geometry.traffic.OtherVehicle`) is, to the
separating planes of :mod:`.keepout`, a :class:`VehicleBody`: a point whose position
at time ``t`` is its own flight law (:mod:`traj4d.kinematics`, the one
:class:`~traj4d.geometry.traffic.Traffic` checks) written as a CasADi expression of
``t``: its first position plus, for each of its sample segments, the segment's
vector times the fraction of it flown by ``t`` clipped to the segment (speed linear
in time, the fraction normalized by the distance the speed profile covers). Each
plane's expression holds only the sample segments of its padded interval (below),
exact there (outside it the vehicle is held where they begin or end, and a
solution whose times slide that far is caught by the verifier). The segment ends'
times ``t_k = k t_f / N`` (decision variables) are where the planes evaluate it, as
they do a moving obstacle. Its support function is ``n . c(t)``.

A plane per (segment ``k``, vehicle) keeps both ends of our segment ``separation +
margin + top speed * moving_margin_time`` away on one side (under the aviation rule,
:class:`~traj4d.geometry.traffic.Separation`, the vehicle is a cylinder of radius
``lateral`` and half-height ``vertical`` around that point, its support in the
plane's condition, and the plane keeps ``margin + allowance`` from the cylinder) and the vehicle's
positions at ``t_k`` and ``t_{k+1}`` on the other. Where the vehicle flies straight
over the interval every position it passes lies between those two, so the whole
interval keeps the distance; where it turns inside the interval its positions may
leave the chord, and the allowance, the verifier (exact: ``Traffic.segments_free``)
and the smoother's retries with larger margins close that gap.

Pairing: segment ``k`` gets a plane when its warm-start time interval, padded as a
time window's pairing is (:func:`.keepout.time_pad`), meets the times the vehicle
is there (``hold_start`` / ``hold_end``: before its first sample it holds its first
position, or is absent), and the vehicle's positions over that padded interval come
within reach of the warm segment: the trust radius (or, without a trust region, the
neighbourhood; every segment without either) plus the plane's margin. The planes
hold an absent vehicle at its end position (they ask more, never less). Planes
count toward the pair total the NLP reports, not toward the obstacles'
``max_pairs`` budget (a vehicle has at most one plane per segment).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ..geometry.flight import Flight
from ..geometry.traffic import OtherVehicle, Separation, Traffic
from ..trajectory import Trajectory
from ..validity import Combined
from .corridor import segment_box_distances
from .keepout import add_planes, time_pad

if TYPE_CHECKING:
    from .nlp import RefineNLP


def vehicles_of(others: Any) -> tuple[OtherVehicle, ...]:
    """The other vehicles in ``others``: a :class:`Traffic`, a sequence of
    :class:`OtherVehicle`, or a :class:`~traj4d.validity.Combined` of validators (its
    Traffic parts'); none in None or in any other validator (which the verifier alone
    then keeps the refinement clear of)."""
    if others is None:
        return ()
    if isinstance(others, Traffic):
        return tuple(others.vehicles)
    if isinstance(others, Combined):
        return tuple(v for part in others.parts for v in vehicles_of(part))
    if isinstance(others, Sequence) and all(isinstance(v, OtherVehicle) for v in others):
        return tuple(others)
    return ()


class VehicleBody:
    """One other vehicle in the NLP's scaled coordinates ``(x - origin) / scale`` and on
    its clock (``t0``: the NLP's zero on the scenario's clock), exact on ``[0, horizon]``
    of that clock (the NLP's flight ends by the horizon).

    ``windows``: ``(lo, hi)`` arrays ``(K,)``, the times the planes' column ``i`` is
    evaluated at (its padded segment interval): column ``i``'s position is written
    with the sample segments that meet ``[lo[i], hi[i]]`` only (outside it the
    vehicle holds at those segments' first start and last end), which keeps the
    expressions short. None: every sample segment."""

    is_fixed = False

    def __init__(self, vehicle: OtherVehicle, t0: float, origin: np.ndarray, scale: float,
                 horizon: float, windows: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        traj = vehicle.trajectory
        self.vehicle, self.t0 = vehicle, float(t0)
        # the aviation rule keeps our path out of a cylinder around the vehicle (radius
        # lateral, half-height vertical): its support takes the normal's horizontal norm
        self.cylinder = isinstance(vehicle.separation, Separation)
        self.needs_radial = self.cylinder
        self.t = np.asarray(traj.t, float) - t0
        self.p = np.stack([np.asarray(traj.x, float), np.asarray(traj.y, float),
                           np.asarray(traj.h, float)], axis=1)
        self.v = np.asarray(traj.v, float)
        self.origin, self.scale, self.horizon = np.asarray(origin, float), float(scale), horizon
        self.windows = windows
        t, p, v = self.t, self.p, self.v
        self.flight = fl = Flight.make(p[:-1], p[1:], t[:-1], t[1:], v[:-1], v[1:])
        # the fraction of sample segment j flown tau after its start, alpha tau + beta
        # tau^2: the speed profile's distance over its total, or tau / dt where it
        # covers none (both speeds 0: linear in time)
        dt = fl.t1 - fl.t0
        by_profile = fl.s_total > 0
        total = np.where(by_profile, fl.s_total, 1.0)
        self._alpha = np.where(by_profile, fl.v0 / total, 1.0 / np.where(dt > 0, dt, 1.0))
        self._beta = np.where(by_profile, 0.5 * fl.acc / total, 0.0)
        self._d = (fl.p1 - fl.p0) / self.scale  # (m, 3) scaled segment vectors

    def with_windows(self, lo: np.ndarray, hi: np.ndarray) -> VehicleBody:
        """The same vehicle whose planes' columns are evaluated within ``[lo, hi]``."""
        return VehicleBody(self.vehicle, self.t0, self.origin, self.scale, self.horizon,
                           (np.asarray(lo, float), np.asarray(hi, float)))

    # -- when and where ---------------------------------------------------------
    def presence(self) -> tuple[float, float]:
        """The times the vehicle is there, on the NLP's clock (infinite ends: it holds)."""
        on = -np.inf if self.vehicle.hold_start else float(self.t[0])
        off = np.inf if self.vehicle.hold_end else float(self.t[-1])
        return on, off

    def positions(self, t: np.ndarray) -> np.ndarray:
        """``(n, 3)`` world positions at NLP times ``t (n,)`` (held before and after)."""
        t = np.atleast_1d(np.asarray(t, float))
        if self.t.size < 2:
            return np.broadcast_to(self.p[0], (t.size, 3)).copy()
        seg = np.clip(np.searchsorted(self.t, t, "right") - 1, 0, self.t.size - 2)
        return self.flight.position(seg, t)

    def box(self, lo: float, hi: float) -> np.ndarray:
        """``(2, 3)`` the scaled box of every position over ``[lo, hi]``: the positions at
        both times and the samples between (it flies straight between samples)."""
        inside = (self.t > lo) & (self.t < hi)
        pts = np.concatenate([self.positions(np.array([lo, hi])), self.p[inside]])
        pts = (pts - self.origin) / self.scale
        return np.stack([pts.min(axis=0), pts.max(axis=0)])

    def top_speed(self) -> float:
        """Its largest speed (length units / s): speed is linear between samples."""
        return float(self.v.max())

    # -- the flight law as an expression of time -------------------------------------
    def position(self, t: Any, lo: np.ndarray, hi: np.ndarray) -> Any:
        """``(3, K)`` scaled positions at times ``t (1, K)`` (CasADi or numeric) by the
        flight law, column ``i`` exact on ``[lo[i], hi[i]]`` within ``[0, horizon]``: the
        position at the start of the first sample segment that meets it, plus each such
        segment's vector times its fraction flown by ``t`` (``t`` clipped to it)."""
        m = self._d.shape[0]
        lo, hi = np.maximum(lo, 0.0), np.minimum(hi, self.horizon)
        first = np.searchsorted(self.t, lo, "right") - 1  # the segment holding lo
        last = np.searchsorted(self.t, hi, "left")  # one past the segment holding hi
        first, last = np.clip(first, 0, m), np.clip(last, 0, m)
        last = np.maximum(last, first)
        base = np.where((first < last)[:, None], self.p[np.minimum(first, self.p.shape[0] - 1)],
                        self.positions(lo))
        c = ca.DM(((base - self.origin) / self.scale).T)
        width = int((last - first).max()) if m else 0
        if width == 0:
            return c
        j = first[None, :] + np.arange(width)[:, None]  # (width, K) segment of each slot
        used = j < last[None, :]
        j = np.minimum(j, m - 1)
        t0 = np.where(used, self.flight.t0[j], 0.0)
        t1 = np.where(used, self.flight.t1[j], 0.0)
        alpha = np.where(used, self._alpha[j], 0.0)
        beta = np.where(used, self._beta[j], 0.0)
        tau = ca.fmin(ca.fmax(ca.repmat(t, width, 1), ca.DM(t0)), ca.DM(t1)) - ca.DM(t0)
        frac = ca.DM(alpha) * tau + ca.DM(beta) * tau * tau
        rows = [ca.sum1(ca.DM(np.where(used, self._d[j, i], 0.0)) * frac) for i in range(3)]
        return c + ca.vertcat(*rows)

    # -- the keep-out interface (:class:`.keepout.KeptOut`) --------------------------
    def support_terms(self, n: Any, t: Any, radial: Any = None) -> list[Any]:
        """``[n . c(t)]``: a point's support is its position along ``n``; ``n (3, K)``,
        ``t (1, K)`` (each column within its window, every sample segment without)."""
        K = n.shape[1]
        if self.windows is None:
            lo, hi = np.full(K, -np.inf), np.full(K, np.inf)
        else:
            lo, hi = self.windows
        if not hasattr(t, "shape"):  # one time for every column
            t = ca.DM(np.full((1, K), float(t)))
        centre = ca.sum1(n * self.position(t, lo, hi))
        if not self.cylinder:
            return [centre]
        sep = self.vehicle.separation
        assert isinstance(sep, Separation)
        lateral, vertical = sep.lateral / self.scale, sep.vertical / self.scale
        rho = radial if radial is not None else ca.sqrt(self.radial_sq(n, t))
        # the cylinder's support along n: its centre's, its rim's and its top's or bottom's
        return [centre + lateral * rho + vertical * n[2, :],
                centre + lateral * rho - vertical * n[2, :]]

    def radial_sq(self, n: Any, t: Any) -> Any:
        """The squared horizontal part of the normals ``n (3, K)`` (a cylinder's rim)."""
        if not self.cylinder:
            raise NotImplementedError("a point's support takes no radial quantity")
        return n[0, :] ** 2 + n[1, :] ** 2

    def bounding_sphere(self, t: np.ndarray) -> tuple[np.ndarray, float]:
        """World positions ``(len(t), 3)`` at NLP times ``t`` and radius 0."""
        return self.positions(np.asarray(t, float).ravel()), 0.0


def plane_margin(nlp: RefineNLP, body: VehicleBody) -> float:
    """The distance a plane keeps the path's nodes from the vehicle: its separation, the
    solver's buffer (grown on retries) and its top speed's allowance for the motion
    between the interval ends."""
    options = nlp.options
    sep = body.vehicle.separation
    kept = 0.0 if isinstance(sep, Separation) else float(sep)  # a cylinder: in its support
    return kept + options.margin + body.top_speed() * options.moving_margin_time


def near_segments(body: VehicleBody, nodes: np.ndarray, times: np.ndarray, pad: float,
                  reach: float | None, origin: np.ndarray, scale: float) -> np.ndarray:
    """The segments of the path ``nodes (N+1, 3)`` (node times ``times``) whose padded
    time interval meets the vehicle's presence and, with ``reach`` (scaled), whose
    segment comes within ``reach`` of the box of the vehicle's positions over it."""
    on, off = body.presence()
    lo = np.maximum(times[:-1] - pad, on)
    hi = np.minimum(times[1:] + pad, off)
    ks = np.flatnonzero(lo <= hi)
    if reach is None or ks.size == 0:
        return ks
    p = (np.asarray(nodes, float) - origin) / scale
    keep = [k for k in ks.tolist()
            if segment_box_distances(p[k:k + 1], p[k + 1:k + 2], body.box(lo[k], hi[k]))[0]
            <= reach]
    return np.asarray(keep, int)


def add_vehicle_planes(nlp: RefineNLP, vehicles: Sequence[OtherVehicle],
                       paths: tuple[Trajectory, ...]) -> int:
    """Add a plane per (segment, vehicle) pair near in space and time (module docstring)
    to ``nlp``, after :func:`.keepout.add_separating_planes` (whose trust radius it
    reads); return the pair count. ``paths``: the warm start's path first, then more
    paths whose neighbourhoods also get planes without a trust region."""
    if not vehicles:
        return 0
    N, options = nlp.N, nlp.options
    warm_times = np.linspace(0.0, nlp.warm.t_f, N + 1)
    pad = time_pad(warm_times, options.index_window)
    if nlp.trust_radius is not None:
        reach: float | None = nlp.trust_radius / nlp.L
        walks = [(nlp.warm.points, warm_times)]
    else:
        reach = options.neighbourhood
        walks = [(nlp.warm.points, warm_times)] + [
            (q.position_at(times), times)
            for q in paths[1:] for times in [np.linspace(0.0, q.duration, N + 1)]]
    horizon = nlp.scenario.grid.horizon
    pairs = 0
    for vehicle in vehicles:
        body = VehicleBody(vehicle, nlp.t0, nlp.start, nlp.L, horizon)
        margin = plane_margin(nlp, body)
        sep = vehicle.separation
        extent = margin + (math.hypot(sep.lateral, sep.vertical)
                           if isinstance(sep, Separation) else 0.0)  # how far it keeps out
        ks = np.unique(np.concatenate([
            near_segments(body, nodes, times, pad,
                          None if reach is None else reach + extent / nlp.L, nlp.start, nlp.L)
            for nodes, times in walks])).astype(int)
        if ks.size:
            windowed = body.with_windows(warm_times[ks] - pad, warm_times[ks + 1] + pad)
            add_planes(nlp, windowed, ks, margin, warm_times)
            pairs += ks.size
    return pairs
