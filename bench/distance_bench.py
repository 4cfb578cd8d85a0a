"""Timings of the exact segment distances (geometry/distance.py, issue 11).

Run by hand from the repository root::

    .venv/bin/python bench/distance_bench.py [--rows 10000] [--repeats 5]

For every kind, a batch of random segments around one obstacle (shared
parameters) and around a different obstacle per row (per-row parameters, as
for a moving obstacle at many times); prints the best of ``--repeats`` runs in
microseconds per (segment, obstacle) pair, and per segment for the meshes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import trimesh

from traj4d.geometry.distance import SEGMENT_DISTANCE, mesh_segment_distance
from traj4d.geometry.frames import rotation
from traj4d.geometry.kinds import KINDS
from traj4d.geometry.motion import ObstacleParams

ROOT = Path(__file__).resolve().parents[1]

DIMS = {
    "ellipsoid": lambda rng, n: rng.uniform(20, 200, (n, 3)),
    "cuboid": lambda rng, n: rng.uniform(20, 300, (n, 3)),
    "pyramid": lambda rng, n: rng.uniform(20, 300, (n, 3)),
    "cylinder": lambda rng, n: np.column_stack([rng.uniform(10, 150, (n, 2)),
                                                rng.uniform(20, 300, n)]),
}


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    n = args.rows
    rng = np.random.default_rng(0)
    p0 = rng.uniform(-300, 300, (n, 3))
    p1 = p0 + rng.normal(0, 150, (n, 3))
    print(f"{n} segments, best of {args.repeats}, microseconds per pair")
    for kind, dims in DIMS.items():
        one = ObstacleParams(np.zeros((1, 3)), dims(rng, 1), rng.uniform(-3, 3, (1, 3)))
        shared = KINDS[kind].args(one)
        shared = tuple(a[0] if np.ndim(a) > 0 and np.shape(a)[0] == 1 else a for a in shared)
        rows = ObstacleParams(rng.uniform(-50, 50, (n, 3)), dims(rng, n),
                              rng.uniform(-3, 3, (n, 3)))
        per_row = KINDS[kind].args(rows, rotation(*rows.angles.T))
        fn = SEGMENT_DISTANCE[kind]
        t1 = _best(lambda fn=fn, a=shared: fn(p0, p1, *a), args.repeats)
        t2 = _best(lambda fn=fn, a=per_row: fn(p0, p1, *a), args.repeats)
        print(f"  {kind:10s} shared {t1 / n * 1e6:6.2f}   per row {t2 / n * 1e6:6.2f}")
    for name in ("tower", "stepped"):
        tri = np.array(trimesh.load(ROOT / "meshes" / f"{name}.stl").triangles)
        q0 = p0 + [0, 0, 300]
        q1 = p1 + [0, 0, 300]
        t = _best(lambda tri=tri, q0=q0, q1=q1: mesh_segment_distance(q0, q1, tri),
                  max(1, args.repeats // 2))
        print(f"  mesh {name:8s} ({len(tri)} triangles) {t / n * 1e6:6.2f} per segment")


if __name__ == "__main__":
    main()
