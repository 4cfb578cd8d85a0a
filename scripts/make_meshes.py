"""Build the closed building meshes used by scenarios, tests and notebooks.

Writes STL files to ``meshes/``, the one copy: ``src/traj4d/scenarios/meshes`` is a
symbolic link to it, so the built-in ``downtown`` scenario finds them and a built
package carries them as package data. Every mesh has its
footprint centred on the origin and its base at h = 0, in feet, so a scenario
places it with ``position``. Run from the repository root:

    python scripts/make_meshes.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "meshes"


def prism(polygon: list[tuple[float, float]], cap: list[tuple[int, int, int]], z0: float,
          z1: float) -> trimesh.Trimesh:
    """A vertical prism over a counter-clockwise ``polygon`` from ``z0`` to ``z1``;
    ``cap`` triangulates the polygon (counter-clockwise triangles)."""
    n = len(polygon)
    xy = np.asarray(polygon, float)
    v = np.vstack([np.column_stack([xy, np.full(n, z0)]), np.column_stack([xy, np.full(n, z1)])])
    faces = [[c, b, a] for a, b, c in cap]  # bottom, facing down
    faces += [[a + n, b + n, c + n] for a, b, c in cap]  # top, facing up
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, j + n], [i, j + n, i + n]]  # outward for a CCW polygon
    return trimesh.Trimesh(v, np.array(faces), process=True)


def fan(n: int, apex: int = 0) -> list[tuple[int, int, int]]:
    """Fan triangulation of an n-gon from vertex ``apex`` (convex, or star from apex)."""
    order = [(apex + k) % n for k in range(n)]
    return [(order[0], order[k], order[k + 1]) for k in range(1, n - 1)]


def box_tower(width: float, depth: float, height: float) -> trimesh.Trimesh:
    w, d = width / 2, depth / 2
    return prism([(-w, -d), (w, -d), (w, d), (-w, d)], fan(4), 0.0, height)


def octagon_tower(radius: float, height: float) -> trimesh.Trimesh:
    ang = np.pi / 8 + np.arange(8) * np.pi / 4
    poly = [(radius * np.cos(a), radius * np.sin(a)) for a in ang]
    return prism(poly, fan(8), 0.0, height)


def l_block(long: float, short: float, arm: float, height: float) -> trimesh.Trimesh:
    """An L-shaped block: a ``long x arm`` bar along x and an ``arm x short`` bar
    along y sharing the corner; fanned from the reflex vertex."""
    poly = [(0, 0), (long, 0), (long, arm), (arm, arm), (arm, short), (0, short)]
    cx, cy = long / 2, short / 2
    poly = [(x - cx, y - cy) for x, y in poly]
    return prism(poly, fan(6, apex=3), 0.0, height)


def stepped(footprints: list[tuple[float, float]], heights: list[float]) -> trimesh.Trimesh:
    """A wedding-cake building: level k has half-extents ``footprints[k]`` from
    ``heights[k]`` to ``heights[k + 1]``; each footprint fits inside the one below."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []

    def ring(hx: float, hy: float, z: float) -> list[int]:
        start = len(verts)
        verts.extend([[-hx, -hy, z], [hx, -hy, z], [hx, hy, z], [-hx, hy, z]])
        return list(range(start, start + 4))

    rings = []
    for k, (hx, hy) in enumerate(footprints):
        rings.append((ring(hx, hy, heights[k]), ring(hx, hy, heights[k + 1])))
    b0 = rings[0][0]
    faces += [[b0[0], b0[2], b0[1]], [b0[0], b0[3], b0[2]]]  # bottom, facing down
    for k, (bot, top) in enumerate(rings):
        for i in range(4):
            j = (i + 1) % 4
            faces += [[bot[i], bot[j], top[j]], [bot[i], top[j], top[i]]]  # walls
        if k + 1 < len(rings):
            inner = rings[k + 1][0]
            for i in range(4):  # the terrace between this top and the next bottom, facing up
                j = (i + 1) % 4
                faces += [[top[i], top[j], inner[j]], [top[i], inner[j], inner[i]]]
    t = rings[-1][1]
    faces += [[t[0], t[1], t[2]], [t[0], t[2], t[3]]]  # roof, facing up
    return trimesh.Trimesh(np.array(verts, float), np.array(faces), process=True)


def buildings() -> dict[str, trimesh.Trimesh]:
    return {
        "tower": box_tower(200, 200, 800),
        "octagon_tower": octagon_tower(120, 650),
        "l_block": l_block(500, 400, 150, 300),
        "stepped": stepped([(250, 200), (180, 140), (100, 80)], [0, 200, 400, 600]),
    }


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for name, mesh in buildings().items():
        if not (mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0):
            raise SystemExit(f"{name}: mesh is not closed and outward")
        path = OUT / f"{name}.stl"
        mesh.export(path)
        print(f"{path.relative_to(ROOT)}: {len(mesh.faces)} triangles, volume {mesh.volume:.0f}")


if __name__ == "__main__":
    main()
