"""Obstacle surfaces for drawing: an ObstacleSpec at a time ``t`` as world polygons.

Pure numpy, coarse enough to draw fast, with the paper's rotation
``R = T(phi) T(theta) T(psi)`` (eq. 2-5) mapping world offsets to the principal
frame, so ``world = anchor + R.T @ local``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..geometry.motion import ObstacleSpec


def rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """``R = T(phi) T(theta) T(psi)`` (eq. 2-5): world offsets -> principal frame, the
    geometry's own rotation, so drawings and collision checks agree by construction.

    ``[X, Y, H] = R @ [x - xc, y - yc, h - hc]``; hence ``world = anchor + R.T @ local``.
    """
    from ..geometry.frames import rotation

    return np.asarray(rotation(phi, theta, psi), dtype=float)


@dataclass(frozen=True)
class Surface:
    """An obstacle's surface at one time, for drawing.

    ``polygons``: list of (k, 3) world vertex arrays, outward (counter-clockwise
    seen from outside). ``convex``: the solid is convex, so its top-view
    footprint is the convex hull of the projected vertices.
    """

    name: str
    polygons: list[np.ndarray]
    convex: bool

    @property
    def vertices(self) -> np.ndarray:
        """(n, 3) all polygon vertices."""
        return np.concatenate(self.polygons, axis=0)

    def footprint(self) -> list[np.ndarray]:
        """Top-view polygons ((k, 2) arrays): one hull if convex, else every face."""
        if self.convex:
            return [_convex_hull_2d(self.vertices[:, :2])]
        return [p[:, :2] for p in self.polygons]


def _at(f: Any, t: float) -> float:
    return float(np.broadcast_to(np.asarray(f.value(np.array([float(t)])), float), (1,))[0])


def obstacle_surface(spec: ObstacleSpec, t: float = 0.0) -> Surface:
    """The surface of ``spec`` at time ``t`` as world-frame polygons (its kind draws
    them in the local frame: :meth:`~traj4d.geometry.kinds.ObstacleKind.local_polygons`)."""
    from ..geometry.kinds import kind_of

    kind = kind_of(spec.kind)
    anchor = np.array([_at(f, t) for f in spec.anchor])
    dims = [_at(f, t) for f in spec.dims]
    angles = [_at(f, t) if name in kind.angles else 0.0
              for name, f in zip(("phi", "theta", "psi"), spec.angles, strict=True)]
    rot = rotation_matrix(*angles)
    local = kind.local_polygons(dims, spec.shape_data)
    return Surface(spec.name, [anchor + p @ rot for p in local], convex=kind.convex)


def _convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """(k, 2) hull vertices, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(np.round(np.asarray(points, float), 9), axis=0)
    if len(pts) <= 2:
        return pts

    def half(seq):
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])
