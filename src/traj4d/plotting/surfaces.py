"""Obstacle surfaces for drawing: an ObstacleSpec at a time ``t`` as world polygons.

Pure numpy, coarse enough to draw fast, with the paper's rotation
``R = T(phi) T(theta) T(psi)`` (eq. 2-5) mapping world offsets to the principal
frame, so ``world = anchor + R.T @ local``.
"""

from __future__ import annotations

import math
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


def _ellipsoid_local(a: float, b: float, c: float, n_lat: int = 10, n_lon: int = 20):
    u = np.linspace(0.0, math.pi, n_lat + 1)[1:-1]  # polar angle, poles excluded
    w = np.linspace(0.0, 2 * math.pi, n_lon, endpoint=False)
    su, cu = np.sin(u)[:, None], np.cos(u)[:, None]
    rings = np.stack(
        [a * su * np.cos(w), b * su * np.sin(w), c * cu * np.ones_like(w)], axis=-1
    )  # (n_lat-1, n_lon, 3)
    top, bottom = np.array([0.0, 0.0, c]), np.array([0.0, 0.0, -c])
    polys: list[np.ndarray] = []
    nxt = np.roll(np.arange(n_lon), -1)
    for j in range(n_lon):
        polys.append(np.stack([top, rings[0, j], rings[0, nxt[j]]]))
    for i in range(rings.shape[0] - 1):
        for j in range(n_lon):
            k = nxt[j]
            polys.append(np.stack([rings[i, j], rings[i + 1, j], rings[i + 1, k], rings[i, k]]))
    for j in range(n_lon):
        polys.append(np.stack([rings[-1, j], bottom, rings[-1, nxt[j]]]))
    return polys


def _cuboid_local(a: float, b: float, c: float):
    x, y, z = a / 2, b / 2, c / 2
    v = np.array(
        [[-x, -y, -z], [x, -y, -z], [x, y, -z], [-x, y, -z],
         [-x, -y, z], [x, -y, z], [x, y, z], [-x, y, z]]
    )  # fmt: skip
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return [v[list(f)] for f in faces]


def _frustum_local(r_bottom: float, r_top: float, height: float, n: int = 28):
    w = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    ring = np.stack([np.cos(w), np.sin(w), np.zeros_like(w)], axis=-1)
    bot = ring * [r_bottom, r_bottom, 0.0]
    top = ring * [r_top, r_top, 0.0] + [0.0, 0.0, height]
    polys = []
    for j in range(n):
        k = (j + 1) % n
        if r_top > 0:
            polys.append(np.stack([bot[j], bot[k], top[k], top[j]]))
        else:
            polys.append(np.stack([bot[j], bot[k], top[j]]))
    if r_top > 0:
        polys.append(top.copy())
    if r_bottom > 0:
        polys.append(bot[::-1].copy())
    return polys


def _pyramid_local(a: float, b: float, height: float):
    x, y = a / 2, b / 2
    base = np.array([[-x, -y, 0.0], [x, -y, 0.0], [x, y, 0.0], [-x, y, 0.0]])
    apex = np.array([0.0, 0.0, height])
    polys = [base[::-1].copy()]
    for k in range(4):
        polys.append(np.stack([base[k], base[(k + 1) % 4], apex]))
    return polys


def obstacle_surface(spec: ObstacleSpec, t: float = 0.0) -> Surface:
    """The surface of ``spec`` at time ``t`` as world-frame polygons."""
    anchor = np.array([_at(f, t) for f in spec.anchor])
    dims = [_at(f, t) for f in spec.dims]
    phi, theta, psi = (_at(f, t) for f in spec.angles)
    if spec.kind == "cylinder":
        psi = 0.0  # eq. 8: cylinders take phi and theta only
    rot = rotation_matrix(phi, theta, psi)
    convex = True
    if spec.kind == "ellipsoid":
        local = _ellipsoid_local(*dims[:3])
    elif spec.kind == "cuboid":
        local = _cuboid_local(*dims[:3])
    elif spec.kind == "cylinder":
        local = _frustum_local(*dims[:3])
    elif spec.kind == "pyramid":
        local = _pyramid_local(*dims[:3])
    elif spec.kind == "mesh":
        if spec.mesh is None:
            raise ValueError(f"mesh obstacle {spec.name!r} carries no mesh")
        scale = dims[0] if dims else 1.0
        verts = np.asarray(spec.mesh.vertices, float) * scale
        faces = np.asarray(spec.mesh.faces, int)
        world = anchor + verts @ rot  # row form of anchor + R.T @ v
        return Surface(spec.name, list(world[faces]), convex=False)
    else:
        raise ValueError(f"unknown obstacle kind {spec.kind!r}")
    return Surface(spec.name, [anchor + p @ rot for p in local], convex=convex)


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
