"""Bit-for-bit record of everything the constant-acceleration flight law computes.

Run by hand from the repository root, before and after a change to the law or
its callers (``Trajectory``, ``geometry.flight.Flight``, ``refine.pieces``)::

    .venv/bin/python bench/law_identity.py record /tmp/before.npz
    # ... change the code ...
    .venv/bin/python bench/law_identity.py record /tmp/after.npz
    .venv/bin/python bench/law_identity.py compare /tmp/before.npz /tmp/after.npz

``record`` plans every built-in scenario with refinement (no time limit, so the
result does not depend on the machine's speed) and stores the coarse and
refined samples (t, x, y, h, v) and metrics, then evaluates
``Trajectory.position_at``, ``Trajectory.from_path``, ``Flight.position``,
``samples_from_nodes`` and the moving-obstacle segment test on many seeded random
inputs, degenerate ones included (zero length, zero or negative time, zero
speeds, times outside the flight). ``compare`` says, per array, whether the two
records are equal bit for bit (the bytes, so -0.0 and 0.0 and NaN payloads count).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import traj4d
from traj4d.geometry.flight import Flight
from traj4d.refine.pieces import Pieces, samples_from_nodes
from traj4d.scenario import load_scenario
from traj4d.trajectory import Trajectory

SCENARIOS = ["downtown", "paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13",
             "paper-fig14"]
FIELDS = ("t", "x", "y", "h", "v")


def _scenarios(out: dict[str, np.ndarray]) -> None:
    for name in SCENARIOS:
        t0 = time.perf_counter()
        r = traj4d.plan(name, refine=True, time_limit=None)
        print(f"{name}: {r.status} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        out[f"{name}/status"] = np.array(str(r.status))
        for which, traj in (("coarse", r.coarse), ("refined", r.refined)):
            for f in FIELDS:
                out[f"{name}/{which}/{f}"] = getattr(traj, f)
            m = r.metrics[which]
            out[f"{name}/{which}/metrics"] = np.array([m["distance"], m["time"], m["cost"]])


def _degenerate(rng: np.random.Generator, a: np.ndarray, share: float, value: float) -> None:
    """Set a random ``share`` of ``a``'s entries to ``value`` in place."""
    a[rng.random(a.shape) < share] = value


def _random_trajectory(rng: np.random.Generator, n: int) -> Trajectory:
    p = np.cumsum(rng.normal(0.0, 50.0, (n, 3)), axis=0)
    same = rng.random(n - 1) < 0.1  # zero-length segments
    p[1:][same] = p[:-1][same]
    v = rng.uniform(0.0, 100.0, n)
    _degenerate(rng, v, 0.1, 0.0)
    dt = rng.uniform(0.0, 10.0, n - 1)
    _degenerate(rng, dt, 0.1, 0.0)  # repeated times
    return Trajectory.from_points(np.concatenate([[0.0], np.cumsum(dt)]), p, v)


def _trajectories(out: dict[str, np.ndarray], rng: np.random.Generator) -> None:
    for i in range(200):
        n = int(rng.integers(1, 40))
        tr = _random_trajectory(rng, n) if n > 1 else Trajectory.from_points(
            [0.0], rng.normal(size=(1, 3)), [1.0])
        times = rng.uniform(-5.0, tr.duration + 5.0, 300)
        times = np.concatenate([times, tr.t, [tr.duration * 0.5]])
        out[f"position_at/{i}"] = tr.position_at(times)
        if n > 1:
            # timed by the law itself: positions exactly at the samples and in between
            v = np.maximum(tr.v, 1e-3)
            fp = Trajectory.from_path(tr.points, v)
            out[f"from_path/{i}/t"] = fp.t
            mid = np.concatenate([fp.t, 0.5 * (fp.t[1:] + fp.t[:-1])])
            out[f"from_path/{i}/position_at"] = fp.position_at(mid)


def _flights(out: dict[str, np.ndarray], rng: np.random.Generator) -> None:
    for i in range(200):
        n = int(rng.integers(1, 60))
        p0 = rng.normal(0.0, 100.0, (n, 3))
        p1 = p0 + rng.normal(0.0, 100.0, (n, 3))
        same = rng.random(n) < 0.1
        p1[same] = p0[same]
        t0 = rng.uniform(0.0, 100.0, n)
        dt = rng.uniform(-1.0, 20.0, n)  # some flown backwards in time
        _degenerate(rng, dt, 0.1, 0.0)
        v0 = rng.uniform(0.0, 100.0, n)
        v1 = rng.uniform(0.0, 100.0, n)
        _degenerate(rng, v0, 0.15, 0.0)
        _degenerate(rng, v1, 0.15, 0.0)
        if i % 2:  # consistent with the law: dt = 2 |dp| / (v0 + v1)
            vs = np.maximum(v0 + v1, 1e-3)
            dt = 2.0 * np.linalg.norm(p1 - p0, axis=1) / vs
        t1 = t0 + dt
        args = (t0, t1, v0, v1) if i % 3 else (float(t0[0]), t1, float(v0[0]), v1)
        fl = Flight.make(p0, p1, *args)
        for k in ("t0", "t1", "v0", "acc", "s_total"):
            out[f"flight/{i}/{k}"] = getattr(fl, k)
        seg = rng.integers(0, n, 400)
        t = fl.t0[seg] + rng.uniform(-0.2, 1.2, 400) * (fl.t1[seg] - fl.t0[seg])
        seg = np.concatenate([seg, np.arange(n), np.arange(n)])
        t = np.concatenate([t, fl.t0, fl.t1])
        out[f"flight/{i}/position"] = fl.position(seg, t)
        sub = rng.permutation(n)[: max(1, n // 2)]
        out[f"flight/{i}/subset"] = fl.subset(sub).position(np.arange(sub.size),
                                                            fl.t1[sub] - 0.25)


def _samples(out: dict[str, np.ndarray], rng: np.random.Generator) -> None:
    first = 1.0 * (1 - 1e-9)
    schemes = [Pieces(False, first, 1, False), Pieces(True, first, 2, False),
               Pieces(True, first, 5, True), Pieces(True, first, 12, False),
               Pieces(True, first, 12, True)]
    for i in range(300):
        n = int(rng.integers(2, 30))
        p = np.cumsum(rng.normal(0.0, rng.choice([1.0, 30.0, 300.0]), (n, 3)), axis=0)
        same = rng.random(n - 1) < 0.1
        p[1:][same] = p[:-1][same]
        v = rng.uniform(-5.0, 100.0, n)  # negative speeds are clipped to 0
        _degenerate(rng, v, 0.05, 0.0)
        v[1:][(v[1:] <= 0) & (v[:-1] <= 0)] = 7.0  # both ends 0 raises
        tr = samples_from_nodes(p, v, schemes[i % len(schemes)])
        for f in FIELDS:
            out[f"samples/{i}/{f}"] = getattr(tr, f)


def _moving(out: dict[str, np.ndarray], rng: np.random.Generator) -> None:
    """The moving-obstacle segment test of paper-fig12 (the one built-in moving obstacle)."""
    world = load_scenario("paper-fig12").world
    for i in range(20):
        n = 500
        p0 = rng.uniform([0, 0, 0], [2500, 2500, 600], (n, 3))
        p1 = p0 + rng.normal(0.0, 150.0, (n, 3))
        t0 = rng.uniform(0.0, 200.0, n)
        v0 = rng.uniform(0.0, 100.0, n)
        v1 = rng.uniform(0.0, 100.0, n)
        t1 = t0 + 2.0 * np.linalg.norm(p1 - p0, axis=1) / np.maximum(v0 + v1, 1e-3)
        out[f"moving/{i}"] = world.segments_free(p0, p1, t0, t1, v0, v1)


def record(path: str) -> None:
    out: dict[str, np.ndarray] = {}
    rng = np.random.default_rng(20240609)
    _trajectories(out, rng)
    _flights(out, rng)
    _samples(out, rng)
    _moving(out, rng)
    _scenarios(out)
    np.savez(path, **{k: np.asarray(v) for k, v in out.items()})
    print(f"{len(out)} arrays -> {path}", file=sys.stderr)


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    keys = sorted(set(a.files) | set(b.files))
    bad = []
    values = 0
    for k in keys:
        if k not in a.files or k not in b.files:
            bad.append(f"{k}: only in one record")
            continue
        x, y = a[k], b[k]
        values += x.size
        if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
            bad.append(f"{k}: differs (array_equal {np.array_equal(x, y)})")
    groups: dict[str, int] = {}
    for k in keys:
        groups[k.split("/")[0]] = groups.get(k.split("/")[0], 0) + 1
    print(f"{len(keys)} arrays, {values} values compared; by group: {groups}")
    for line in bad:
        print(line)
    print("bit-identical" if not bad else f"{len(bad)} arrays differ")
    return 1 if bad else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("out")
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    args = ap.parse_args()
    if args.cmd == "record":
        record(args.out)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
