"""The smoothing NLP: a CasADi Opti problem warm-started from the coarse A* path.

Model (paper section III, eq. 1, 37)
------------------------------------
A point mass with the paper's state ``(x, y, h, V, psi, gamma)``: speed ``V``,
heading ``psi`` clockwise from north and flight-path angle ``gamma``::

    dx/dt = V cos(gamma) sin(psi),  dy/dt = V cos(gamma) cos(psi),  dh/dt = V sin(gamma)
    dV/dt = a

Transcription: multiple shooting with *exact* integration over ``N`` uniform
intervals ``dt = t_f / N`` (``t_f`` free). The controls are held over each
interval: the acceleration ``a_k`` and the direction ``(psi_k, gamma_k)``; the
heading changes only at the nodes, at the yaw rate ``(psi_k - psi_{k-1}) / tau``
with ``tau`` the time of the first output sample interval after the node. Exact
integration of that zero-order hold gives, per interval ``k``::

    V_{k+1} = V_k + a_k dt
    p_{k+1} = p_k + dt (V_k + V_{k+1}) / 2 * u(psi_k, gamma_k)

which is precisely the straight, constant-acceleration segment of
RESULT-FORMAT.md (``t[k+1] - t[k] = 2 |dp| / (v_k + v_{k+1})``). So the solver's
model and the verifier's model are the same one; nothing is lost in translation
except IPOPT's residuals. Each interval is later cut into output samples at most
1 s apart (:class:`Pieces`: normally a first piece of exactly 1 s, then equal
pieces; intervals are kept >= 1.5 s long so this holds), and every limit is
imposed on exactly the discrete quantities the verifier measures on those
samples:

* speed ``v_min <= V <= v_max`` at the nodes (constant limits; the speed is linear
  in time) or at every output sample (speed fields, via :class:`FieldSmoother`:
  their kinks rounded off on the safe side), except at the start node and the goal
  node with a goal speed: the scenario fixes those speeds, within the limits;
* acceleration ``a_min <= a_k <= a_max``;
* yaw rate ``|psi_k - psi_{k-1}| <= yaw_rate_max * tau_1`` with ``tau_1`` the first
  output piece after node ``k`` (the verifier divides the heading change by the
  time of the leaving sample interval);
* climb rate ``|sin gamma_k| * vbar <= climb_rate_max`` for the fastest output
  piece of the segment (the first or the last: speed is monotone in time);
* ``|gamma_k| <= max_path_angle``; inside the search rectangle and above ground
  (convex, so nodes suffice); ``t_f <= horizon``.

Each limit is tightened by a relative :attr:`NlpOptions.limit_margin` (default
2e-5, well inside the verifier's 1e-4).

Objective (eq. 1): ``kd * sum_k dt (V_k + V_{k+1}) / 2 + kt * t_f``; the first
term is the integral of ``V dt`` (exact for a speed linear in time).

Obstacles: separating planes
----------------------------
For each pair (segment ``k``, obstacle ``j``) near the coarse path the NLP carries
a plane ``n . x = b`` (``n``, ``b`` decision variables) with::

    n . p_k >= b + margin,   n . p_{k+1} >= b + margin,   |n|^2 <= 1,
    support_j(n, t) <= b     for t = t_k and t = t_{k+1}

``support_j(n, t) = max over the obstacle at time t of n . x``. Both segment
ends lie at distance >= margin on the free side, the obstacle on the other, so
by convexity the *whole segment* is outside (not only the nodes), and the
condition is exact: a straight segment misses a convex body iff such a plane
exists. The support functions are smooth closed forms or finite families of
smooth terms:

* ellipsoid ``{X: |X / (a,b,c)| <= 1}``: ``n.c + |diag(a,b,c) R n|`` (exact);
* cuboid and pyramid: one term per vertex, ``n.c + q_v . (R n)`` (exact);
* cylinder / truncated cone: one term per end circle,
  ``n.c_end + r_end sqrt(|(R n)_XY|^2 + eps^2)`` (exact up to ``r eps``, outward);
* mesh: the vertices of its convex hull, or of a principal-axes box around the
  mesh when the hull is large — a conservative outer bound.

A moving obstacle is evaluated at both ends of the segment's time interval
(which depends on ``t_f``). For a rigid translation linear in time over the
interval the swept body is the convex hull of those two poses, so the segment
stays outside at every time; for other motions (track knots inside an interval,
rotation, growth) the plane holds at the interval ends only and the margin plus
the verifier close the gap (the smoother re-solves with larger margins).

Pairs far from the warm start (further than :attr:`NlpOptions.neighbourhood`
times the reference length) are left out; every moving obstacle is paired with
every segment. Scaling: lengths in units of the coarse path length ``L``,
speeds in ``V_ref``, times in ``L / V_ref``, positions relative to the start.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..expressions import Expression
from ..geometry.frames import rotation as np_rotation
from ..geometry.frames import search_frame
from ..geometry.motion import Constant, ObstacleSpec, TimeExpression, TrackCoordinate
from ..scenario import Scenario
from ..trajectory import Trajectory

SAMPLE_SPACING = 1.0
"""Seconds: the refined samples are at most this far apart (RESULT-FORMAT.md)."""

_SUPPORT_EPS = 1e-9  # keeps the ellipsoid's support norm differentiable (reference lengths)
_MAX_HULL_VERTICES = 48


@dataclass(frozen=True, slots=True)
class NlpOptions:
    """Size and tolerances of one NLP.

    ``margin``: clearance from every obstacle in length units (plus
    ``moving_margin_time`` seconds of a moving obstacle's top speed).
    ``neighbourhood``: pair selection radius as a fraction of the reference
    length, ``index_window`` the widening of each obstacle's segment range as a
    fraction of ``nodes``; ``neighbourhood=None`` pairs every segment with every
    obstacle.
    """

    nodes: int = 50
    margin: float = 0.5
    moving_margin_time: float = 0.25
    limit_margin: float = 2e-5
    neighbourhood: float | None = 0.08
    index_window: float = 0.1
    max_iter: int = 400
    max_cpu_time: float = 10.0
    tol: float = 1e-8
    field_smoothing: float = 1e-3
    field_shape: str = "shift"
    ipopt: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.nodes < 2:
            raise ValueError(f"nodes must be >= 2, got {self.nodes}")
        if self.margin < 0:
            raise ValueError(f"margin must be >= 0, got {self.margin}")
        if self.max_iter < 0:
            raise ValueError(f"max_iter must be >= 0, got {self.max_iter}")


@dataclass(frozen=True, slots=True)
class Pieces:
    """How each NLP interval (time ``dt``) is cut into output sample intervals.

    ``long`` mode (``dt >= first`` enforced): a first piece of exactly ``first``
    seconds, then the rest of the interval in equal pieces of at most ``first``
    seconds — exactly ``count - 1`` of them when ``fixed`` (speed fields, whose
    limits the NLP imposes at those very samples), else as few as possible.
    ``short`` mode (``dt <= first`` enforced): one piece, the whole interval.
    The yaw rate at a node is the heading change over the first piece.
    """

    long: bool
    first: float  # seconds
    count: int  # pieces per interval in long mode (>= 2); 1 in short mode
    fixed: bool

    def boundaries(self, dt: float) -> np.ndarray:
        """Piece boundary times ``0 = tau_0 < ... = dt`` of an interval of ``dt`` s."""
        if not self.long or dt <= self.first:
            return np.array([0.0, dt])
        n = self.count - 1 if self.fixed else max(1, math.ceil((dt - self.first) / self.first
                                                                - 1e-9))
        rest = self.first + (dt - self.first) * np.arange(1, n + 1) / n
        return np.concatenate([[0.0, self.first], rest])


def choose_pieces(t_f: float, nodes: int, horizon: float, fixed: bool,
                  max_count: int = 12) -> Pieces:
    """The sampling scheme for ``nodes`` intervals of a flight of about ``t_f`` s.

    Long mode when the intervals are at least 1.5 s; its piece count lets
    ``t_f`` grow to the horizon (capped at ``max_count``, which then caps ``t_f``).
    """
    first = SAMPLE_SPACING * (1 - 1e-9)
    if t_f / nodes >= 1.5 * first:
        count = int(np.clip(math.ceil(horizon / (nodes * first) - 1e-9), 2, max_count))
        return Pieces(True, first, count, fixed)
    return Pieces(False, first, 1, fixed)


def node_count(t_f: float, preferred: int) -> int:
    """Intervals for a flight of about ``t_f`` s: ``preferred``, but no more than keep
    them 1.5 s long (long mode) while that leaves at least 8; very short flights get
    intervals of about 0.7 s (short mode)."""
    long_max = math.floor(t_f / 1.5)
    if long_max >= 8:
        return max(2, min(preferred, long_max))
    return int(max(2, min(preferred, math.ceil(1.5 * t_f))))


@dataclass(frozen=True)
class NlpSolution:
    """The solver's answer in world units (also when it did not converge)."""

    success: bool
    status: str  # IPOPT's return status
    iterations: int
    solve_seconds: float  # IPOPT wall time
    build_seconds: float  # building the problem and the solver
    t_f: float
    points: np.ndarray  # (N+1, 3) node positions
    speeds: np.ndarray  # (N+1,)
    headings: np.ndarray  # (N,) psi_k, radians, unwrapped
    path_angles: np.ndarray  # (N,) gamma_k, radians
    accelerations: np.ndarray  # (N,)
    pieces: Pieces  # how to cut each interval into output samples
    pairs: int  # (segment, obstacle) separating planes
    objective: float  # eq. 1 of the node solution
    stats: dict[str, Any] = field(default_factory=dict)


# ============================================================================ time functions


def _time_function(f: Any, t: Any) -> Any:
    """A scenario time function (motion.py) at CasADi or numeric times ``t``."""
    if isinstance(f, Constant):
        return float(f.c)
    if f.is_constant:
        return float(np.asarray(f.value(np.zeros(1)), float).ravel()[0])
    if isinstance(f, TimeExpression):
        return f.expression.to_casadi(t=t)
    if isinstance(f, TrackCoordinate):
        times = np.asarray(f.track.times, float)
        vals = np.asarray(f.track.points, float)[:, f.axis]
        out: Any = float(vals[0])
        for i in range(len(times) - 1):
            slope = (vals[i + 1] - vals[i]) / (times[i + 1] - times[i])
            if slope != 0.0:
                clipped = ca.fmin(ca.fmax(t, times[i]), times[i + 1])
                out = out + slope * (clipped - times[i])
        return out
    raise TypeError(f"unsupported time function {type(f).__name__}")


def _is_numeric(*values: Any) -> bool:
    return all(isinstance(v, int | float) for v in values)


def _rotation(phi: Any, theta: Any, psi: Any) -> list[list[Any]]:
    """``T(phi) T(theta) T(psi)`` (eq. 2-5) as nested lists, CasADi or numbers."""
    if _is_numeric(phi, theta, psi):
        return np_rotation(phi, theta, psi).tolist()
    cf, sf = ca.cos(phi), ca.sin(phi)
    ct, st = ca.cos(theta), ca.sin(theta)
    cp, sp = ca.cos(psi), ca.sin(psi)
    t_phi = [[cf, 0.0, -sf], [0.0, 1.0, 0.0], [sf, 0.0, cf]]
    t_theta = [[1.0, 0.0, 0.0], [0.0, ct, st], [0.0, -st, ct]]
    t_psi = [[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]]

    def mul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    return mul(mul(t_phi, t_theta), t_psi)


# ============================================================================ speed fields


def _is_constant_node(node: tuple) -> bool:
    kind = node[0]
    if kind == "num":
        return True
    if kind == "var":
        return False
    if kind == "neg":
        return _is_constant_node(node[1])
    if kind == "call":
        return all(_is_constant_node(a) for a in node[2])
    return _is_constant_node(node[1]) and _is_constant_node(node[2])


def _constant_value(node: tuple) -> float:
    return float(Expression(source="", node=node).evaluate())


class FieldSmoother:
    """A speed field as a CasADi expression with its kinks rounded off *soundly*.

    ``abs``, ``min`` and ``max`` (``min(a, b) = (a + b) / 2 - |a - b| / 2``) have a
    kink where their argument vanishes; CasADi's ``fabs`` has derivative 0 there, and
    a path lying on the kink (e.g. on ``y = 0`` of ``100 + 200 |2 y / D|``) stalls
    IPOPT. Each kink whose effect on the field has a known sign (it sits below
    only ``+``, ``-``, multiplication or division by constants, ``sqrt``, ``exp``,
    ``min`` and ``max``, all monotone) is replaced by a smooth function on the
    *conservative* side: for an upper limit (``v <= v_max``) a surrogate below the
    field, ``|u| >= sqrt(u^2 + e^2) - e`` (``shape="shift"``, error at most ``e``)
    or ``|u| >= u^2 / sqrt(u^2 + e^2)`` (``shape="ratio"``, error at most ``0.3 e``,
    vanishing away from the kink), and for a lower limit one above it,
    ``|u| <= sqrt(u^2 + e^2)``. Every other kink keeps the exact ``fabs``/``fmin``/
    ``fmax``. ``e`` is ``rel`` times the largest ``|u|`` over ``box`` (interval
    bounds), or over the sample points ``points`` when that is unbounded.
    """

    def __init__(self, rel: float, box: tuple[np.ndarray, np.ndarray],
                 points: np.ndarray, shape: str = "shift") -> None:
        self.rel = float(rel)
        self.box = box
        self.points = np.asarray(points, float)
        self.shape = shape

    def to_casadi(self, expr: Expression, world: list[Any], side: int) -> Any:
        """``expr`` at CasADi ``world = [x, y, h]``; ``side`` +1: the result must stay
        <= the field, -1: >= the field, 0: exact."""
        return self._eval(expr.node, {"x": world[0], "y": world[1], "h": world[2]},
                          side if self.rel > 0 else 0)

    def _width(self, node: tuple) -> float | None:
        e = Expression(source="", node=node)
        lo, hi = self.box
        b_lo, b_hi = e.bounds(x=(lo[0], hi[0]), y=(lo[1], hi[1]), h=(lo[2], hi[2]))
        m = float(max(abs(float(b_lo)), abs(float(b_hi))))
        if not math.isfinite(m):
            p = self.points
            vals = e.evaluate(x=p[:, 0], y=p[:, 1], h=p[:, 2])
            m = float(np.max(np.abs(vals))) if vals.size else 0.0
        if not (math.isfinite(m) and m > 0):
            return None
        return self.rel * m

    def _eval(self, node: tuple, v: dict, side: int) -> Any:
        if side == 0:  # no side to keep: the expression's own exact CasADi form
            return Expression(source="", node=node).to_casadi(**v)
        kind = node[0]
        if kind == "num":
            return node[1]
        if kind == "var":
            return v[node[1]]
        if kind == "neg":
            return -self._eval(node[1], v, -side)
        if kind == "call":
            name, args = node[1], node[2]
            if name in ("min", "max"):
                if len(args) < 2:
                    return self._eval(args[0], v, side)
                # (a + b) / 2 -+ |(a - b) / 2|, pairwise; monotone in both arguments
                acc = args[0]
                for b in args[1:]:
                    half = ("/", ("-", acc, b), ("num", 2.0))
                    mean = ("/", ("+", acc, b), ("num", 2.0))
                    dev = ("call", "abs", (half,))
                    acc = ("-", mean, dev) if name == "min" else ("+", mean, dev)
                return self._eval(acc, v, side)
            if name == "abs":
                return self._smooth_abs(args[0], v, side)
            inner_side = side if name in ("sqrt", "exp") else 0
            a = self._eval(args[0], v, inner_side)
            return {"sqrt": ca.sqrt, "sin": ca.sin, "cos": ca.cos, "tan": ca.tan,
                    "exp": ca.exp}[name](a)
        left, right = node[1], node[2]
        if kind in ("+", "-"):
            a = self._eval(left, v, side)
            b = self._eval(right, v, side if kind == "+" else -side)
            return a + b if kind == "+" else a - b
        if kind in ("*", "/"):
            sa = sb = 0
            if _is_constant_node(right):
                c = _constant_value(right)
                sa = side * (1 if c > 0 else -1 if c < 0 else 0)
            elif kind == "*" and _is_constant_node(left):
                c = _constant_value(left)
                sb = side * (1 if c > 0 else -1 if c < 0 else 0)
            a = self._eval(left, v, sa)
            b = self._eval(right, v, sb)
            return a * b if kind == "*" else a / b
        return self._eval(left, v, 0) ** self._eval(right, v, 0)

    def _smooth_abs(self, arg: tuple, v: dict, side: int) -> Any:
        e = self._width(arg)
        # |u| is increasing in u for u > 0 and decreasing for u < 0: the argument's
        # own kinks cannot be given a side, so they stay exact
        u = self._eval(arg, v, 0)
        if e is None:
            return ca.fabs(u)
        r = ca.sqrt(u * u + e * e)
        if side < 0:
            return r
        return r - e if self.shape == "shift" else u * u / r


# ============================================================================ obstacles


@dataclass(frozen=True)
class _Shape:
    """One obstacle in the NLP's scaled coordinates ``(x - start) / L``."""

    spec: ObstacleSpec
    origin: np.ndarray  # (3,) world start point
    scale: float  # reference length L
    hull: np.ndarray | None = None  # (V, 3) mesh hull vertices in file coordinates

    def pose(self, t: Any) -> tuple[list[Any], list[list[Any]], list[Any]]:
        """Scaled anchor, rotation and scaled dims at time(s) ``t``."""
        s = self.spec
        c = [(_time_function(f, t) - self.origin[i]) / self.scale for i, f in enumerate(s.anchor)]
        ang = [_time_function(f, t) for f in s.angles]
        if s.kind == "cylinder":
            ang[2] = 0.0
        rot = _rotation(*ang)
        dims = [_time_function(f, t) for f in s.dims]
        if s.kind != "mesh":
            dims = [d / self.scale for d in dims]
        return c, rot, dims

    def _frame(self, n: Any, t: Any) -> tuple[Any, list[Any], list[Any]]:
        c, rot, dims = self.pose(t)
        n0, n1, n2 = n[0, :], n[1, :], n[2, :]
        nc = c[0] * n0 + c[1] * n1 + c[2] * n2
        w = [rot[i][0] * n0 + rot[i][1] * n1 + rot[i][2] * n2 for i in range(3)]
        return nc, w, dims

    def radial_sq(self, n: Any, t: Any) -> Any:
        """Cylinder: ``|(R n)_XY|^2``, the square of the end circles' support factor."""
        _, w, _ = self._frame(n, t)
        return w[0] ** 2 + w[1] ** 2

    def support_terms(self, n: Any, t: Any, radial: Any = None) -> list[Any]:
        """Terms whose maximum bounds ``n . x`` over the obstacle at time ``t``.

        ``n`` is ``(3, K)`` (CasADi or numeric), ``t`` a number or ``(1, K)``.
        ``radial`` (cylinder only): a quantity ``>= |(R n)_XY|``, e.g. an auxiliary
        variable ``rho`` with ``rho >= 0, rho^2 >= radial_sq``, which keeps the
        constraint smooth where the plane is perpendicular to the axis (the norm's
        kink); without it the norm itself is used (numeric evaluation).
        """
        nc, w, dims = self._frame(n, t)
        kind = self.spec.kind
        if kind == "ellipsoid":
            a, b, cc = dims
            return [nc + ca.sqrt((a * w[0]) ** 2 + (b * w[1]) ** 2 + (cc * w[2]) ** 2
                                 + _SUPPORT_EPS**2)]
        if kind == "cuboid":
            hx, hy, hz = (d / 2 for d in dims)
            return [
                nc + sx * hx * w[0] + sy * hy * w[1] + sz * hz * w[2]
                for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)
            ]
        if kind == "pyramid":
            hx, hy, height = dims[0] / 2, dims[1] / 2, dims[2]
            terms = [nc + sx * hx * w[0] + sy * hy * w[1] for sx in (-1, 1) for sy in (-1, 1)]
            return [*terms, nc + height * w[2]]
        if kind == "cylinder":
            rb, rt, height = dims
            rho = ca.sqrt(w[0] ** 2 + w[1] ** 2) if radial is None else radial
            return [nc + rb * rho, nc + height * w[2] + rt * rho]
        if kind == "mesh":
            k = dims[0] / self.scale
            q = self.hull
            return [nc + k * (q[v, 0] * w[0] + q[v, 1] * w[1] + q[v, 2] * w[2])
                    for v in range(q.shape[0])]
        raise ValueError(f"unknown obstacle kind {kind!r}")

    def bounding_sphere(self, t: np.ndarray) -> tuple[np.ndarray, float]:
        """World centres ``(len(t), 3)`` (the anchor) and one radius around them."""
        s = self.spec
        t = np.asarray(t, float)
        centres = np.stack([np.broadcast_to(f.value(t), t.shape) for f in s.anchor], axis=1)
        dims = [float(np.max(np.abs(f.value(t)))) for f in s.dims]
        if s.kind == "ellipsoid":
            r = max(dims)
        elif s.kind == "cuboid":
            r = 0.5 * math.sqrt(sum(d * d for d in dims))
        elif s.kind == "cylinder":
            r = math.hypot(max(dims[0], dims[1]), dims[2])
        elif s.kind == "pyramid":
            r = max(0.5 * math.hypot(dims[0], dims[1]), dims[2])
        else:
            r = dims[0] * float(np.max(np.linalg.norm(self.hull, axis=1)))
        return centres, r

    def top_speed(self, horizon: float) -> float:
        """Largest anchor speed seen over [0, horizon] (sampled), length units / s."""
        if all(f.is_constant for f in self.spec.anchor):
            return 0.0
        t = np.linspace(0.0, max(horizon, 1e-9), 2001)
        p = np.stack([np.broadcast_to(f.value(t), t.shape) for f in self.spec.anchor], axis=1)
        return float(np.max(np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)))


def mesh_hull_vertices(spec: ObstacleSpec) -> np.ndarray:
    """Vertices ``(V, 3)`` (file coordinates) of a convex outer bound of a mesh obstacle.

    The convex hull when it has at most ``_MAX_HULL_VERTICES`` vertices, else the
    8 corners of a box on the principal axes of the vertices (it holds them all,
    hence the hull).
    """
    mesh = spec.mesh
    verts = np.asarray(mesh.vertices, float)
    try:
        hull = np.asarray(mesh.convex_hull.vertices, float)
    except Exception:  # noqa: BLE001 - any failure of the hull: fall back to the box
        hull = verts
    if hull.shape[0] <= _MAX_HULL_VERTICES:
        return hull
    mean = verts.mean(axis=0)
    _, _, axes = np.linalg.svd(verts - mean, full_matrices=False)
    local = (verts - mean) @ axes.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    return corners @ axes + mean


# ============================================================================ warm start


@dataclass(frozen=True)
class WarmStart:
    """The coarse path resampled at ``N + 1`` uniform node times."""

    t_f: float
    points: np.ndarray  # (N+1, 3)
    speeds: np.ndarray  # (N+1,)
    headings: np.ndarray  # (N,)
    path_angles: np.ndarray  # (N,)
    accelerations: np.ndarray  # (N,)


def warm_start(scenario: Scenario, coarse: Trajectory, nodes: int) -> WarmStart:
    """Resample ``coarse`` at ``k t_f / N`` (``Trajectory.position_at``), speeds linear in
    time; the end is moved onto the scenario goal (the coarse one ends at a grid point)
    by a shift growing linearly along the path."""
    t_f = max(coarse.duration, 1e-6)
    times = np.linspace(0.0, t_f, nodes + 1)
    p = coarse.position_at(times)
    v = np.interp(times, coarse.t, coarse.v)
    g = scenario.goal
    shift = np.array([g.x, g.y, g.h]) - p[-1]
    p = p + np.linspace(0.0, 1.0, nodes + 1)[:, None] * shift[None, :]
    d = np.diff(p, axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    psi = np.arctan2(d[:, 0], d[:, 1])
    # a segment with no horizontal motion: keep the neighbour's heading
    for k in range(len(psi)):
        if horiz[k] <= 1e-9 * max(1.0, coarse.distance):
            psi[k] = psi[k - 1] if k > 0 else 0.0
    psi = np.unwrap(psi)
    gam = np.arctan2(d[:, 2], horiz)
    acc = np.diff(v) / (t_f / nodes)
    return WarmStart(t_f, p, v, psi, gam, acc)


# ============================================================================ the problem


class RefineNLP:
    """The Opti problem of one refinement attempt; build once, :meth:`solve` once."""

    def __init__(
        self,
        scenario: Scenario,
        coarse: Trajectory,
        options: NlpOptions,
        select_from: tuple[Trajectory, ...] = (),
    ) -> None:
        """``coarse``: the warm start (the coarse path, or an earlier solution).
        ``select_from``: more trajectories whose neighbourhoods also get
        separating planes (e.g. the coarse path when warm-starting from a solution
        that collided)."""
        t_build = time.perf_counter()
        self.scenario = scenario
        self.options = options
        self.N = N = options.nodes
        veh = scenario.vehicle
        st, gl = scenario.start, scenario.goal
        self.start = np.array([st.x, st.y, st.h], float)
        self.goal = np.array([gl.x, gl.y, gl.h], float)
        self.warm = warm_start(scenario, coarse, N)

        # -- scaling --------------------------------------------------------------
        straight = float(np.linalg.norm(self.goal - self.start))
        self.L = max(coarse.distance, straight, 1.0)
        v_ref = max(float(np.max(coarse.v)) if len(coarse) else 0.0, abs(st.v), 1.0)
        self.V = v_ref
        self.T = self.L / self.V  # time unit
        self.A = self.V / self.T  # acceleration unit
        fields = not (veh.v_min.is_constant and veh.v_max.is_constant)
        pc = self.pieces = choose_pieces(self.warm.t_f, N, scenario.grid.horizon, fields)
        shrink = 1.0 - options.limit_margin

        opti = self.opti = ca.Opti()

        # -- variables ------------------------------------------------------------
        P = self.P = opti.variable(3, N + 1)  # positions (x - start) / L
        Vn = self.Vn = opti.variable(1, N + 1)  # speeds / V_ref
        psi = self.psi = opti.variable(1, N)  # heading of segment k, rad
        gam = self.gam = opti.variable(1, N)  # flight-path angle of segment k, rad
        acc = self.acc = opti.variable(1, N)  # acceleration / A_ref
        Tf = self.Tf = opti.variable()  # final time / T_ref
        dt = Tf / N

        # -- objective (eq. 1) ----------------------------------------------------
        kd, kt = scenario.cost.kd, scenario.cost.kt
        vbar = (Vn[:-1] + Vn[1:]) / 2
        distance = ca.sum2(dt * vbar)  # integral of V dt, in L
        cost_ref = max(kd * self.L + kt * self.T * (self.warm.t_f / self.T), 1e-9)
        self.cost_expr = kd * self.L * distance + kt * self.T * Tf
        opti.minimize(self.cost_expr / cost_ref)

        # -- dynamics: exact integration of the zero-order hold -------------------
        u = ca.vertcat(ca.cos(gam) * ca.sin(psi), ca.cos(gam) * ca.cos(psi), ca.sin(gam))
        opti.subject_to(P[:, 1:] - P[:, :-1] == ca.repmat(dt * vbar, 3, 1) * u)
        opti.subject_to(Vn[1:] - Vn[:-1] == acc * dt)

        # -- limits (eq. 37), on the verifier's discrete quantities ---------------
        horizon = scenario.grid.horizon
        first = pc.first / self.T  # the first output piece, in time units
        if pc.long:  # first <= dt <= count * first
            t_lo = N * pc.first * (1 + 1e-6)
            t_max = min(horizon * shrink, N * pc.count * pc.first * (1 - 1e-6))
        else:  # dt <= first
            t_lo = 1e-6 * self.warm.t_f
            t_max = min(horizon * shrink, N * pc.first * (1 - 1e-6))
        opti.subject_to(opti.bounded(t_lo / self.T, Tf, t_max / self.T))
        opti.subject_to(opti.bounded(veh.a_min * shrink / self.A, acc, veh.a_max * shrink / self.A))
        # yaw rate: heading change at node k over the leaving sample interval
        yaw = veh.yaw_rate_max * shrink * ((first if pc.long else dt) * self.T)
        dpsi = psi[1:] - psi[:-1]
        if N > 1:
            opti.subject_to(opti.bounded(-yaw, dpsi, yaw))
        gmax = min(veh.max_path_angle, math.radians(89.0)) * shrink
        opti.subject_to(opti.bounded(-gmax, gam, gmax))
        # climb rate on the fastest sample interval of each segment: speed is monotone
        # in time, so the first or the last piece (the shortest last piece if not fixed)
        climb = veh.climb_rate_max * shrink / self.V
        if pc.long:
            last = (dt - first) / (pc.count - 1)
            fastest = (Vn[:-1] + acc * first / 2, Vn[1:] - acc * last / 2)
        else:
            fastest = (vbar,)
        for vb in fastest:
            opti.subject_to(opti.bounded(-climb, ca.sin(gam) * vb, climb))
        # speed: nonnegative and not stalled on a segment
        opti.subject_to(Vn >= 0)
        opti.subject_to(Vn[:-1] + Vn[1:] >= 1e-3)
        self._speed_limits(veh, shrink)
        # the search rectangle (eq. 26-31) and the ground, at the inner nodes (convex)
        self._space(P)

        # -- obstacles: separating planes per (segment, obstacle) -----------------
        self.pairs = 0
        self._plane_guess: list[tuple[Any, Any, np.ndarray, np.ndarray]] = []
        self._obstacles((coarse, *select_from))

        # -- boundary conditions ---------------------------------------------------
        opti.subject_to(P[:, 0] == 0)
        opti.subject_to(Vn[0] == st.v / self.V)
        opti.subject_to(P[:, N] == (self.goal - self.start) / self.L)
        if gl.v is not None:
            opti.subject_to(Vn[N] == gl.v / self.V)

        # -- initial guess ---------------------------------------------------------
        self._initial_guess()

        # -- solver ----------------------------------------------------------------
        opti.solver(
            "ipopt",
            {"expand": True, "print_time": False, "error_on_fail": False},
            {
                "print_level": 0,
                "sb": "yes",
                "max_iter": int(options.max_iter),
                "max_cpu_time": float(max(options.max_cpu_time, 1e-3)),
                "tol": options.tol,
                "mu_strategy": "adaptive",
                # speed fields: keep the warm start's slacks (IPOPT's default push of
                # 1e-2 off the bounds costs 2-3x the iterations on the paper's fields)
                **({"bound_push": 1e-8, "bound_frac": 1e-8} if fields else {}),
                **dict(options.ipopt),
            },
        )
        self.build_seconds = time.perf_counter() - t_build

    # ------------------------------------------------------------------ limits
    def _speed_limits(self, veh, shrink: float) -> None:
        """``v_min <= V <= v_max``, tightened by ``shrink``, wherever the NLP chooses the
        speed: not at the start node, nor at the goal node with a goal speed. The scenario
        fixes those speeds (and its validation holds them within the limits); a tightened
        bound there would make a start at ``v_max`` (or ``v_min``) infeasible."""
        opti, P, Vn, N = self.opti, self.P, self.Vn, self.N
        vmin, vmax = veh.v_min, veh.v_max
        end = N if self.scenario.goal.v is not None else N + 1  # past the last free node
        if vmin.is_constant and vmax.is_constant:
            free = Vn[1:end]
            if vmin.constant > 0:
                opti.subject_to(free >= vmin.constant / shrink / self.V)
            opti.subject_to(free <= vmax.constant * shrink / self.V)
            return
        # a field: at every output sample of every segment, where the verifier reads it;
        # its kinks rounded off on the safe side (FieldSmoother)
        smooth = FieldSmoother(self.options.field_smoothing, self._space_box(), self.warm.points,
                               self.options.field_shape)
        pc, dt, acc = self.pieces, self.Tf / self.N, self.acc
        dp = P[:, 1:] - P[:, :-1]
        v0, v1 = Vn[:-1], Vn[1:]
        first = pc.first / self.T
        if pc.long:
            taus = [first + (dt - first) * j / (pc.count - 1) for j in range(pc.count - 1)]
        else:
            taus = []
        # the nodes as segment starts and as segment ends, the fixed ones left out
        points = [(P[:, 1:N], Vn[1:N]), (P[:, 1:end], Vn[1:end])]
        for tau in taus:
            frac = (v0 * tau + acc * tau * tau / 2) / (dt * (v0 + v1) / 2)
            points.append((P[:, :-1] + ca.repmat(frac, 3, 1) * dp, v0 + acc * tau))
        for pos, v in points:
            world = [self.start[j] + self.L * pos[j, :] for j in range(3)]
            if vmax.is_constant:
                opti.subject_to(v <= vmax.constant * shrink / self.V)
            else:
                opti.subject_to(v * self.V <= shrink * smooth.to_casadi(vmax.expression, world, +1))
            if vmin.is_constant:
                if vmin.constant > 0:
                    opti.subject_to(v >= vmin.constant / shrink / self.V)
            else:
                opti.subject_to(v * self.V * shrink >= smooth.to_casadi(vmin.expression, world, -1))

    def _space_box(self) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned box around the search rectangle (and the start and goal)."""
        sc, sp = self.scenario, self.scenario.space
        frame = search_frame(np.array([sc.start.x, sc.start.y]), np.array([sc.goal.x, sc.goal.y]))
        local = np.array([[x, y, h] for x in (0.0, sp.length)
                          for y in (-sp.width / 2, sp.width / 2) for h in (0.0, sp.height)])
        corners = local @ frame.rotation + frame.origin  # rotation is orthonormal
        corners = np.vstack([corners, self.start, self.goal])
        return corners.min(axis=0), corners.max(axis=0)

    def _space(self, P) -> None:
        if self.N < 2:
            return
        sc, sp = self.scenario, self.scenario.space
        frame = search_frame(np.array([sc.start.x, sc.start.y]), np.array([sc.goal.x, sc.goal.y]))
        rot = frame.rotation
        inner = P[:, 1:-1]
        off = (self.start - frame.origin)  # world offset of the scaled origin
        e = 1e-9 * self.L
        local = [
            (float(rot[i] @ off) + self.L * (rot[i, 0] * inner[0, :] + rot[i, 1] * inner[1, :]
                                             + rot[i, 2] * inner[2, :])) / self.L
            for i in range(3)
        ]
        L = self.L
        self.opti.subject_to(self.opti.bounded(e / L, local[0], (sp.length - e) / L))
        self.opti.subject_to(self.opti.bounded(-(sp.width / 2 - e) / L, local[1],
                                               (sp.width / 2 - e) / L))
        self.opti.subject_to(self.opti.bounded(e / L, local[2], (sp.height - e) / L))

    # ------------------------------------------------------------------ obstacles
    def _obstacles(self, paths: tuple[Trajectory, ...]) -> None:
        opti, N, P = self.opti, self.N, self.P
        w = self.warm
        warm_times = np.linspace(0.0, w.t_f, N + 1)
        nodes_of = [self.warm.points] + [
            q.position_at(np.linspace(0.0, q.duration, N + 1)) for q in paths[1:]
        ]
        horizon = self.scenario.grid.horizon
        for spec in self.scenario.obstacles:
            hull = mesh_hull_vertices(spec) if spec.kind == "mesh" else None
            shape = _Shape(spec, self.start, self.L, hull)
            speed = shape.top_speed(horizon)
            margin = self.options.margin + speed * self.options.moving_margin_time
            ks = np.unique(np.concatenate([
                self._select_segments(shape, pts, warm_times, moving=not spec.is_static)
                for pts in nodes_of
            ])).astype(int)
            if ks.size == 0:
                continue
            K = ks.size
            n = opti.variable(3, K)
            b = opti.variable(1, K)
            m_hat = margin / self.L
            p0, p1 = P[:, ks.tolist()], P[:, (ks + 1).tolist()]
            opti.subject_to(ca.sum1(n * p0) >= b + m_hat)
            opti.subject_to(ca.sum1(n * p1) >= b + m_hat)
            opti.subject_to(opti.bounded(0.25, ca.sum1(n * n), 1))
            if spec.is_static:
                time_sets: list[Any] = [0.0]
            else:
                time_sets = [self.Tf * self.T * ca.DM(ks.reshape(1, -1)) / N,
                             self.Tf * self.T * ca.DM((ks + 1).reshape(1, -1)) / N]
            # initial planes from the warm start
            n0, b0 = self._guess_planes(shape, ks, warm_times, m_hat)
            opti.set_initial(n, n0)
            opti.set_initial(b, b0)
            warm_sets = self._warm_time_sets(spec, ks, warm_times)
            for tt, tw in zip(time_sets, warm_sets, strict=True):
                radial = None
                if spec.kind == "cylinder":
                    radial = opti.variable(1, K)
                    opti.subject_to(radial >= 0)
                    opti.subject_to(radial**2 >= shape.radial_sq(n, tt))
                    rho0 = np.sqrt(np.asarray(ca.evalf(shape.radial_sq(ca.DM(n0), tw))).ravel())
                    opti.set_initial(radial, rho0.reshape(1, -1))
                for term in shape.support_terms(n, tt, radial):
                    opti.subject_to(term <= b)
            self.pairs += K

    def _select_segments(self, shape: _Shape, p: np.ndarray, warm_times: np.ndarray,
                         moving: bool) -> np.ndarray:
        """Segments to pair with an obstacle: those whose warm-start segment passes within
        the neighbourhood of its bounding sphere, widened by ``index_window * N`` segments
        either way (the solution's nodes slide along the path as its speed profile
        changes). ``p``: ``(N+1, 3)`` node positions of a path. Every segment for
        moving obstacles or without a neighbourhood."""
        N = self.N
        if moving or self.options.neighbourhood is None:
            return np.arange(N)
        centres, r = shape.bounding_sphere(warm_times[:1])
        c = centres[0]
        a, d = p[:-1], np.diff(p, axis=0)
        dd = np.einsum("ij,ij->i", d, d)
        s = np.clip(np.einsum("ij,ij->i", c - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        dist = np.linalg.norm(a + s[:, None] * d - c, axis=1) - r
        near = dist <= self.options.neighbourhood * self.L
        if not near.any():
            return np.flatnonzero(near)
        w = int(math.ceil(self.options.index_window * N))
        idx = np.flatnonzero(near)
        keep = np.zeros(N, bool)
        for k in idx:
            keep[max(0, k - w):min(N, k + w + 1)] = True
        return np.flatnonzero(keep)

    @staticmethod
    def _warm_time_sets(spec, ks, warm_times) -> list[Any]:
        if spec.is_static:
            return [0.0]
        return [ca.DM(warm_times[ks].reshape(1, -1)), ca.DM(warm_times[ks + 1].reshape(1, -1))]

    def _guess_planes(self, shape, ks, warm_times, m_hat) -> tuple[np.ndarray, np.ndarray]:
        p = (self.warm.points - self.start) / self.L
        a, d = p[ks], p[ks + 1] - p[ks]
        tm = 0.5 * (warm_times[ks] + warm_times[ks + 1])
        centres, _ = shape.bounding_sphere(tm)
        c = (centres - self.start) / self.L
        dd = np.einsum("ij,ij->i", d, d)
        s = np.clip(np.einsum("ij,ij->i", c - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        dirs = a + s[:, None] * d - c
        norm = np.linalg.norm(dirs, axis=1)
        dirs = np.where(norm[:, None] > 1e-12, dirs / np.where(norm > 0, norm, 1)[:, None],
                        np.array([0.0, 0.0, 1.0]))
        n0 = ca.DM(dirs.T)
        sup = np.full(ks.size, -np.inf)
        for tt in self._warm_time_sets(shape.spec, ks, warm_times):
            for term in shape.support_terms(n0, tt):
                sup = np.maximum(sup, np.asarray(ca.evalf(term)).ravel())
        side = np.minimum(np.einsum("ij,ij->i", dirs, a), np.einsum("ij,ij->i", dirs, a + d))
        b0 = np.where(side - m_hat > sup, 0.5 * (side - m_hat + sup), sup)
        return dirs.T, b0.reshape(1, -1)

    # ------------------------------------------------------------------ initial guess
    def _initial_guess(self) -> None:
        w, opti = self.warm, self.opti
        opti.set_initial(self.P, ((w.points - self.start) / self.L).T)
        opti.set_initial(self.Vn, (w.speeds / self.V).reshape(1, -1))
        opti.set_initial(self.psi, w.headings.reshape(1, -1))
        gmax = min(self.scenario.vehicle.max_path_angle, math.radians(89.0))
        opti.set_initial(self.gam, np.clip(w.path_angles, -gmax, gmax).reshape(1, -1))
        veh = self.scenario.vehicle
        opti.set_initial(self.acc, np.clip(w.accelerations, veh.a_min, veh.a_max).reshape(1, -1)
                         / self.A)
        opti.set_initial(self.Tf, w.t_f / self.T)

    # ------------------------------------------------------------------ solve
    def solve(self) -> NlpSolution:
        opti = self.opti
        t0 = time.perf_counter()
        try:
            opti.solve_limited()
            stats = dict(opti.stats())
            value = opti.value
        except RuntimeError as exc:  # evaluation errors and the like
            stats = {"return_status": f"error: {exc}".splitlines()[0], "success": False}
            value = opti.debug.value
        seconds = time.perf_counter() - t0
        P = np.asarray(value(self.P), float).reshape(3, -1).T * self.L + self.start
        V = np.asarray(value(self.Vn), float).ravel() * self.V
        tf = float(value(self.Tf)) * self.T
        sol = NlpSolution(
            success=bool(stats.get("success", False)),
            status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", 0)),
            solve_seconds=seconds,
            build_seconds=self.build_seconds,
            t_f=tf,
            points=P,
            speeds=V,
            headings=np.asarray(value(self.psi), float).ravel(),
            path_angles=np.asarray(value(self.gam), float).ravel(),
            accelerations=np.asarray(value(self.acc), float).ravel() * self.A,
            pieces=self.pieces,
            pairs=self.pairs,
            objective=float(value(self.cost_expr)),
            stats={k: v for k, v in stats.items() if isinstance(v, int | float | str | bool)},
        )
        return sol


def solve_nlp(
    scenario: Scenario,
    coarse: Trajectory,
    options: NlpOptions | None = None,
    select_from: tuple[Trajectory, ...] = (),
) -> NlpSolution:
    """Build and solve one refinement NLP (see the module docstring)."""
    return RefineNLP(scenario, coarse, options or NlpOptions(), select_from).solve()
