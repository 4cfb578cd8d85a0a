"""Timings of the exact segment and point distances (geometry/distance.py, issue 11).

Run by hand from the repository root::

    .venv/bin/python bench/distance_bench.py [--rows 50 10000] [--repeats 5]

For every kind and every row count, a batch of random segments around one
obstacle (shared parameters) and around a different obstacle per row (per-row
parameters, as for a moving obstacle at many times, or the margins' one call
per kind); prints the best of ``--repeats`` runs of the public (compiled)
function and of its numpy twin (``tests/geometry/reference_distance.py``), in
microseconds per call and per row, and the ratio. The search calls these on
batches of 30-200 rows, where the per-call cost is what counts. Then the meshes
(numpy only), per segment.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import trimesh

from traj4d.geometry import distance as D
from traj4d.geometry.distance import mesh_segment_distance
from traj4d.geometry.frames import rotation
from traj4d.geometry.kinds import KINDS
from traj4d.geometry.motion import ObstacleParams

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the numpy references live with the tests
from tests.geometry import reference_distance  # noqa: E402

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


def _numpy(fn):
    """The numpy reference of a public distance function."""
    return getattr(reference_distance, fn.__name__)


def _kind_args(kind: str, rng: np.random.Generator, n: int) -> tuple[tuple, tuple]:
    """One obstacle's kernel arguments (shared) and ``n`` obstacles' (per row)."""
    dims = DIMS[kind]
    one = ObstacleParams(np.zeros((1, 3)), dims(rng, 1), rng.uniform(-3, 3, (1, 3)))
    shared = KINDS[kind].args(one)
    shared = tuple(a[0] if np.ndim(a) > 0 and np.shape(a)[0] == 1 else a for a in shared)
    rows = ObstacleParams(rng.uniform(-50, 50, (n, 3)), dims(rng, n),
                          rng.uniform(-3, 3, (n, 3)))
    return shared, KINDS[kind].args(rows, rotation(*rows.angles.T))


def _table(n: int, repeats: int) -> None:
    rng = np.random.default_rng(0)
    p0 = rng.uniform(-300, 300, (n, 3))
    p1 = p0 + rng.normal(0, 150, (n, 3))
    print(f"{n} rows, best of {repeats}: microseconds per call (per row)")
    print(f"  {'kind':10s} {'function':8s} {'params':7s} {'compiled':>20s} {'numpy':>20s}"
          f" {'ratio':>7s}")
    for kind in DIMS:
        shared, per_row = _kind_args(kind, rng, n)
        family = {"cuboid": "polytope", "pyramid": "polytope", "cylinder": "cone"}.get(kind, kind)
        for what, rows in (("segment", (p0, p1)), ("point", (p0,))):
            fn = getattr(D, f"{family}_{what}_distance")
            for label, a in (("shared", shared), ("per row", per_row)):
                fn(*rows, *a)  # loads (or compiles) the kernel first
                tc = _best(lambda fn=fn, a=a, rows=rows: fn(*rows, *a), repeats)
                ref = _numpy(fn)
                tn = _best(lambda fn=ref, a=a, rows=rows: fn(*rows, *a), repeats)
                print(f"  {kind:10s} {what:8s} {label:7s} {tc * 1e6:10.1f} ({tc / n * 1e6:6.2f})"
                      f" {tn * 1e6:10.1f} ({tn / n * 1e6:6.2f}) {tn / tc:6.1f}x")
    for name in ("tower", "stepped"):
        tri = np.array(trimesh.load(ROOT / "meshes" / f"{name}.stl").triangles)
        q0 = p0 + [0, 0, 300]
        q1 = p1 + [0, 0, 300]
        t = _best(lambda tri=tri, q0=q0, q1=q1: mesh_segment_distance(q0, q1, tri),
                  max(1, repeats // 2))
        print(f"  mesh {name:8s} ({len(tri)} triangles) {t * 1e6:10.1f} per call"
              f" ({t / n * 1e6:6.2f} per segment)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[50, 10_000])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    for n in args.rows:
        _table(n, args.repeats)


if __name__ == "__main__":
    main()
