"""How an obstacle's pose and size change with time.

Every numeric obstacle parameter is a *time function*: a :class:`Constant`, a
:class:`TimeExpression` (an expression string in ``t``), or, for the anchor
point only, a piecewise-linear :class:`Track`. Each gives its value at many
times at once and a guaranteed enclosure of its values over time intervals,
which the conservative moving-obstacle checks in ``moving.py`` are built on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..expressions import Expression


class TimeFunction(Protocol):
    """A scalar function of time (seconds from the start of the flight)."""

    @property
    def is_constant(self) -> bool: ...

    def value(self, t: np.ndarray) -> np.ndarray:
        """Values at the times ``t`` (any shape), same shape."""
        ...

    def bounds(self, t0: np.ndarray, t1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Guaranteed (lo, hi) of the value over each [t0, t1] (elementwise)."""
        ...


@dataclass(frozen=True, slots=True)
class Constant:
    """A parameter that does not change."""

    c: float

    @property
    def is_constant(self) -> bool:
        return True

    def value(self, t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), self.c, dtype=float)

    def bounds(self, t0: np.ndarray, t1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = np.broadcast_shapes(np.shape(t0), np.shape(t1))
        v = np.full(shape, self.c, dtype=float)
        return v, v.copy()


@dataclass(frozen=True, slots=True)
class TimeExpression:
    """A parameter given as an expression in ``t`` (docs/scenario-format.md)."""

    expression: Expression
    affine: bool = field(init=False, repr=False, compare=False)  # a + b t: its ends bound it

    def __post_init__(self) -> None:
        object.__setattr__(self, "affine", self.expression.affine_in("t") is not None)

    @property
    def is_constant(self) -> bool:
        return self.expression.is_constant

    def value(self, t: np.ndarray) -> np.ndarray:
        return self.expression.evaluate(t=np.asarray(t, float))

    def bounds(self, t0: np.ndarray, t1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t0, t1 = np.broadcast_arrays(np.asarray(t0, float), np.asarray(t1, float))
        if self.affine:  # monotone: the values at the two ends, as evaluated everywhere
            shape = t0.shape
            both = self.value(np.concatenate([t0.ravel(), t1.ravel()]))
            a, b = both[: t0.size].reshape(shape), both[t0.size :].reshape(shape)
            return np.minimum(a, b), np.maximum(a, b)
        return self.expression.bounds(t=(np.minimum(t0, t1), np.maximum(t0, t1)))


@dataclass(frozen=True, slots=True)
class Track:
    """A piecewise-linear track of timed points ``[t, x, y, h]``.

    Held at its first and last point outside their times. ``times`` strictly
    increase (the scenario loader checks that).
    """

    times: np.ndarray  # (k,)
    points: np.ndarray  # (k, 3)

    def coordinate(self, axis: int) -> TrackCoordinate:
        return TrackCoordinate(self, axis)


@dataclass(frozen=True, slots=True)
class TrackCoordinate:
    """One coordinate (x, y or h) of a :class:`Track` as a time function."""

    track: Track
    axis: int

    @property
    def is_constant(self) -> bool:
        col = self.track.points[:, self.axis]
        return bool(np.all(col == col[0]))

    def value(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        return np.interp(t, self.track.times, self.track.points[:, self.axis])

    def bounds(self, t0: np.ndarray, t1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t0, t1 = np.broadcast_arrays(np.asarray(t0, float), np.asarray(t1, float))
        a, b = np.minimum(t0, t1), np.maximum(t0, t1)
        va, vb = self.value(a), self.value(b)
        lo, hi = np.minimum(va, vb), np.maximum(va, vb)
        # knots strictly inside an interval are the only other extremes
        times = self.track.times
        col = self.track.points[:, self.axis]
        inside = (times[None, :] > a.reshape(-1, 1)) & (times[None, :] < b.reshape(-1, 1))
        if inside.any():
            k_lo = np.where(inside, col[None, :], np.inf).min(axis=1).reshape(a.shape)
            k_hi = np.where(inside, col[None, :], -np.inf).max(axis=1).reshape(a.shape)
            lo, hi = np.minimum(lo, k_lo), np.maximum(hi, k_hi)
        return lo, hi



@dataclass(frozen=True, slots=True)
class ObstacleSpec:
    """One obstacle as the scenario gives it, every parameter a time function.

    ``anchor``: the centre (ellipsoid, cuboid), the centre of the bottom face
    (cylinder), the centre of the base (pyramid) or the translation (mesh).
    ``dims`` by kind: ellipsoid ``(a, b, c)`` semi-axes; cuboid ``(a, b, c)``
    full edges; cylinder ``(radius_bottom, radius_top, height)``; pyramid
    ``(a, b, height)`` with full base edges; mesh ``(scale,)``; prism
    ``(floor, ceiling)`` (its anchor is the world origin).
    ``angles``: ``(phi, theta, psi)`` in **radians** (eq. 2-5; a cylinder's psi
    is always 0). ``mesh`` holds a mesh obstacle's triangles in file
    coordinates (before scale, rotation, translation); ``polygon`` a prism's
    footprint, ``((x, y), ...)`` in world coordinates. ``margin``: at every
    instant the vehicle stays at least this far from the surface (exactly
    ``margin`` is allowed; docs/scenario-format.md, Safety margins).
    ``active``: ``(t_on, t_off)``, the closed interval of times the obstacle
    exists (and its margin applies); ``None``: always.
    """

    kind: str
    name: str
    anchor: tuple[Any, Any, Any]  # three TimeFunctions
    dims: tuple[Any, ...]  # TimeFunctions
    angles: tuple[Any, Any, Any]  # TimeFunctions, radians
    mesh: Any = field(default=None, compare=False, repr=False)  # trimesh.Trimesh | None
    margin: float = 0.0  # the separation the vehicle keeps from the surface (length)
    polygon: tuple[tuple[float, float], ...] | None = None  # a prism's footprint
    active: tuple[float, float] | None = None  # (t_on, t_off) s; None: always there

    @property
    def is_fixed(self) -> bool:
        """Every parameter constant: one pose and size (it may still have a window)."""
        return all(f.is_constant for f in (*self.anchor, *self.dims, *self.angles))

    @property
    def is_static(self) -> bool:
        """Independent of time: fixed and always there (no window). Only these may be
        cached once per grid point or taken as permanent walls by proofs and bounds."""
        return self.active is None and self.is_fixed

    def active_at(self, t: np.ndarray | float) -> np.ndarray:
        """Whether the obstacle exists at each of the times ``t`` (closed window)."""
        t = np.asarray(t, float)
        if self.active is None:
            return np.ones(t.shape, bool)
        return (t >= self.active[0]) & (t <= self.active[1])

    @property
    def shape_data(self) -> Any:
        """What the kind builds the shape from beside its parameters: a mesh's triangles,
        a prism's polygon, or None."""
        return self.polygon if self.polygon is not None else self.mesh


# -- evaluating specs at times (added by the geometry layer) --------------------
@dataclass(frozen=True, slots=True)
class ObstacleParams:
    """An obstacle's parameters at ``n`` times (or their bounds over ``n`` intervals).

    ``anchor (n, 3)``, ``dims (n, k)``, ``angles (n, 3)`` radians (phi, theta, psi).
    """

    anchor: np.ndarray
    dims: np.ndarray
    angles: np.ndarray


def params_at(spec: ObstacleSpec, times: np.ndarray | float) -> ObstacleParams:
    """The spec's parameters at each of ``times`` ``(n,)``."""
    t = np.atleast_1d(np.asarray(times, float)).reshape(-1)
    fs = (*spec.anchor, *spec.dims, *spec.angles)
    if all(type(f) is Constant for f in fs):  # a static obstacle: no evaluation at all
        row = np.array([f.c for f in fs], dtype=float)
        k = len(spec.dims)
        cols = np.broadcast_to(row, (t.size, row.size))
        return ObstacleParams(cols[:, :3].copy(), cols[:, 3:3 + k].copy(), cols[:, 3 + k:].copy())

    def col(fs):
        return np.stack([np.broadcast_to(f.value(t), t.shape) for f in fs], axis=-1)

    return ObstacleParams(col(spec.anchor), col(spec.dims), col(spec.angles))


def params_bounds(spec: ObstacleSpec, t0: np.ndarray, t1: np.ndarray
                  ) -> tuple[ObstacleParams, ObstacleParams]:
    """Guaranteed (lo, hi) of every parameter over each ``[t0, t1]`` ``(n,)``."""
    t0 = np.atleast_1d(np.asarray(t0, float)).reshape(-1)
    t1 = np.atleast_1d(np.asarray(t1, float)).reshape(-1)

    def col(fs):
        lo, hi = [], []
        for f in fs:
            a, b = f.bounds(t0, t1)
            lo.append(np.broadcast_to(a, t0.shape))
            hi.append(np.broadcast_to(b, t0.shape))
        return np.stack(lo, -1), np.stack(hi, -1)

    (al, ah), (dl, dh), (gl, gh) = col(spec.anchor), col(spec.dims), col(spec.angles)
    return ObstacleParams(al, dl, gl), ObstacleParams(ah, dh, gh)


def _three(items) -> tuple[Any, Any, Any]:
    a, b, c = items
    return a, b, c


def constant_spec(kind: str, name: str, anchor, dims, angles=(0.0, 0.0, 0.0),
                  mesh: Any = None) -> ObstacleSpec:
    """An :class:`ObstacleSpec` with constant parameters (angles in radians)."""
    return ObstacleSpec(
        kind=kind,
        name=name,
        anchor=_three(Constant(float(v)) for v in anchor),
        dims=tuple(Constant(float(v)) for v in dims),
        angles=_three(Constant(float(v)) for v in angles),
        mesh=mesh,
    )


def load_mesh(path: str) -> Any:
    """Load a closed triangle mesh (``trimesh.Trimesh``) from a file.

    Raises ``ValueError`` when the file holds no triangles or the mesh is not
    closed (watertight); the scenario loader turns that into a ScenarioError.
    """
    import trimesh

    mesh = trimesh.load(path, force="mesh")
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("holds no triangle mesh")
    if not mesh.is_watertight:
        raise ValueError("mesh is not closed (watertight)")
    return mesh
