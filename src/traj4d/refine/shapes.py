"""Obstacles in the NLP's scaled coordinates: poses and support functions.

A scenario obstacle (``ObstacleSpec``, possibly moving) becomes a :class:`Shape`
whose pose is a CasADi expression of time and whose support function
``max over the obstacle of n . x`` is a smooth closed form or a finite family of
smooth terms, which each kind's module in :mod:`traj4d.geometry.kinds` writes
(see :mod:`.keepout` for how the separating planes use them):

* ellipsoid ``{X: |X / (a,b,c)| <= 1}``: ``n.c + |diag(a,b,c) R n|`` (exact);
* cuboid and pyramid: one term per vertex, ``n.c + q_v . (R n)`` (exact);
* cylinder / truncated cone: one term per end circle,
  ``n.c_end + r_end sqrt(|(R n)_XY|^2 + eps^2)`` (exact up to ``r eps``, outward);
* mesh: the vertices of its convex hull, or of a principal-axes box around the
  mesh when the hull is large — a conservative outer bound;
* a kind split into convex parts at load (the prism): one :class:`Shape` per solid
  part, its corners' terms ``n . q_v`` (exact: a segment keeps a distance from
  the union iff it keeps it from every part).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..geometry.frames import rotation as np_rotation
from ..geometry.kinds import ObstacleKind, kind_of
from ..geometry.motion import Constant, ObstacleSpec, TimeExpression, TrackCoordinate


def time_function(f: Any, t: Any) -> Any:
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


def rotation(phi: Any, theta: Any, psi: Any) -> list[list[Any]]:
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



def kind_angles(spec: ObstacleSpec, values: list[Any]) -> list[Any]:
    """The angles ``(phi, theta, psi)`` with those the kind does not take set to 0."""
    taken = kind_of(spec.kind).angles
    return [v if name in taken else 0.0 for name, v in zip(("phi", "theta", "psi"), values,
                                                              strict=True)]


@dataclass(frozen=True)
class Shape:
    """One obstacle in the NLP's scaled coordinates ``(x - start) / L``."""

    spec: ObstacleSpec
    origin: np.ndarray  # (3,) world start point
    scale: float  # reference length L
    hull: np.ndarray | None = None  # (V, 3) a non-convex kind's outer hull, file coordinates
    part: np.ndarray | None = None  # (V, 3) world corners of one convex part (parted kinds)

    @property
    def kind(self) -> ObstacleKind:
        return kind_of(self.spec.kind)

    @property
    def is_fixed(self) -> bool:
        """Whether the obstacle neither moves, turns nor grows."""
        return self.spec.is_fixed

    @property
    def needs_radial(self) -> bool:
        """Whether its support terms take a radial quantity (:meth:`support_terms`)."""
        return self.kind.needs_radial

    def pose(self, t: Any) -> tuple[list[Any], list[list[Any]], list[Any]]:
        """Scaled anchor, rotation and scaled dims at time(s) ``t`` (a factor such as a
        mesh's scale is divided by ``L`` too: it multiplies file lengths)."""
        s = self.spec
        c = [(time_function(f, t) - self.origin[i]) / self.scale for i, f in enumerate(s.anchor)]
        rot = rotation(*kind_angles(s, [time_function(f, t) for f in s.angles]))
        dims = [time_function(f, t) / self.scale for f in s.dims]
        return c, rot, dims

    def _frame(self, n: Any, t: Any) -> tuple[Any, list[Any], list[Any]]:
        c, rot, dims = self.pose(t)
        n0, n1, n2 = n[0, :], n[1, :], n[2, :]
        nc = c[0] * n0 + c[1] * n1 + c[2] * n2
        w = [rot[i][0] * n0 + rot[i][1] * n1 + rot[i][2] * n2 for i in range(3)]
        return nc, w, dims

    def radial_sq(self, n: Any, t: Any) -> Any:
        """``|(R n)_XY|^2``, the square of the radial variable of a kind that needs one."""
        _, w, _ = self._frame(n, t)
        return w[0] ** 2 + w[1] ** 2

    def support_terms(self, n: Any, t: Any, radial: Any = None) -> list[Any]:
        """Terms whose maximum bounds ``n . x`` over the obstacle at time ``t``.

        ``n`` is ``(3, K)`` (CasADi or numeric), ``t`` a number or ``(1, K)``.
        ``radial`` (kinds with ``needs_radial``): a quantity ``>= |(R n)_XY|``, e.g. an
        auxiliary variable ``rho`` with ``rho >= 0, rho^2 >= radial_sq``, which keeps
        the constraint smooth where the norm has its kink; without it the norm itself
        is used (numeric evaluation).
        """
        if self.part is not None:  # a static convex part: its corners
            q = (self.part - self.origin) / self.scale
            return [q[v, 0] * n[0, :] + q[v, 1] * n[1, :] + q[v, 2] * n[2, :]
                    for v in range(q.shape[0])]
        nc, w, dims = self._frame(n, t)
        return self.kind.support_terms(nc, w, dims, ca.sqrt, radial, self.hull)

    def bounding_sphere(self, t: np.ndarray) -> tuple[np.ndarray, float]:
        """World centres ``(len(t), 3)`` (the anchor) and one radius around them."""
        s = self.spec
        t = np.asarray(t, float)
        if self.part is not None:
            c = 0.5 * (self.part.min(axis=0) + self.part.max(axis=0))
            r = float(np.linalg.norm(self.part - c, axis=1).max())
            return np.broadcast_to(c, (t.size, 3)).copy(), r
        centres = np.stack([np.broadcast_to(f.value(t), t.shape) for f in s.anchor], axis=1)
        dims = [float(np.max(np.abs(f.value(t)))) for f in s.dims]
        return centres, self.kind.keepout_radius(dims, self.hull)

    def top_speed(self, horizon: float) -> float:
        """Largest anchor speed seen over [0, horizon] (sampled), length units / s."""
        if all(f.is_constant for f in self.spec.anchor):
            return 0.0
        t = np.linspace(0.0, max(horizon, 1e-9), 2001)
        p = np.stack([np.broadcast_to(f.value(t), t.shape) for f in self.spec.anchor], axis=1)
        return float(np.max(np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)))


def shape_of(spec: ObstacleSpec, origin: np.ndarray, scale: float) -> Shape:
    """The :class:`Shape` of ``spec``, with its kind's outer hull when it has one."""
    hull = None if spec.mesh is None else kind_of(spec.kind).outer_hull(spec.mesh)
    return Shape(spec, origin, scale, hull)


def shapes_of(spec: ObstacleSpec, origin: np.ndarray, scale: float) -> list[Shape]:
    """The convex shapes the keep-out separates the path from: one per solid part of a
    kind split at load (prisms), else :func:`shape_of`."""
    kind = kind_of(spec.kind)
    if not kind.parted:
        return [shape_of(spec, origin, scale)]
    parts = kind.parts(spec)
    return [Shape(spec, origin, scale, part=v)
            for v, solid in zip(parts.vertices, parts.solid, strict=True) if solid]
