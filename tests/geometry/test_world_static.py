"""World's static API: the batched, broadphased checks equal the per-primitive tests."""

from __future__ import annotations

import time

import numpy as np
import pytest

from traj4d.geometry.kinds import obstacle_at
from traj4d.geometry.motion import constant_spec
from traj4d.geometry.world import World

D = np.pi / 180


def paper_world_specs():
    """Fig. 10-like obstacles of every kind, plus rotated and small ones."""
    return [
        constant_spec("ellipsoid", "ell", (2000, 0, 0), (200, 1000, 200)),
        constant_spec("cuboid", "box", (5000, -1000, 250), (500, 1200, 1000), (0, 0, 45 * D)),
        constant_spec("cylinder", "cyl", (3000, 100, 0), (500, 500, 250)),
        constant_spec("pyramid", "pyr", (6000, 500, 0), (400, 400, 300)),
        constant_spec("ellipsoid", "tilted", (7000, -300, 400), (300, 150, 80),
                      (20 * D, 30 * D, 40 * D)),
        constant_spec("cylinder", "cone", (8000, 600, 0), (300, 0, 600), (10 * D, -15 * D, 0)),
        constant_spec("cuboid", "wall", (4000, 800, 250), (2, 600, 500), (5 * D, 10 * D, 60 * D)),
        constant_spec("pyramid", "tilted-pyr", (9000, -500, 200), (300, 200, 250),
                      (-10 * D, 25 * D, 70 * D)),
    ]


def random_batch(rng, n):
    p0 = rng.uniform([-500, -1500, 0], [10500, 1500, 1200], (n, 3))
    p1 = p0 + rng.normal(0, 600, (n, 3))
    return p0, p1


def test_segments_free_static_equals_primitives() -> None:
    rng = np.random.default_rng(11)
    specs = paper_world_specs()
    world = World(specs)
    prims = [obstacle_at(s) for s in specs]
    p0, p1 = random_batch(rng, 20_000)
    expected = np.ones(len(p0), bool)
    for prim in prims:
        expected &= ~prim.segments_hit(p0, p1)
    got = world.segments_free_static(p0, p1)
    assert np.array_equal(got, expected)
    assert 0.05 < 1 - got.mean() < 0.95
    # moving-capable API agrees on a static world
    assert np.array_equal(world.segments_free(p0, p1, 0.0, 10.0, 50.0, 50.0), expected)


def test_points_free_equals_primitives() -> None:
    rng = np.random.default_rng(12)
    specs = paper_world_specs()
    world = World(specs)
    pts = rng.uniform([-500, -1500, 0], [10500, 1500, 1200], (20_000, 3))
    expected = np.ones(len(pts), bool)
    for s in specs:
        expected &= ~obstacle_at(s).contains(pts)
    assert np.array_equal(world.points_free(pts), expected)
    assert np.array_equal(world.points_free(pts, np.linspace(0, 100, len(pts))), expected)


def test_segment_collisions_names() -> None:
    world = World(paper_world_specs())
    p0 = np.array([[0.0, 0, 100], [0, 0, 100], [2500, 0, 100]])
    p1 = np.array([[10000.0, 0, 100], [0, 0, 2000], [3200, 0, 100]])
    got = world.segment_collisions(p0, p1, 0, 10, 50, 50)
    assert (0, "ell") in got and (0, "cyl") in got and (2, "cyl") in got
    assert all(k != 1 for k, _ in got)
    assert world.segments_free_static(p0, p1).tolist() == [False, True, False]


def test_properties_and_empty_world() -> None:
    world = World([])
    assert not world.has_moving
    assert world.segments_free_static(np.zeros((3, 3)), np.ones((3, 3))).all()
    assert world.points_free(np.zeros((2, 3))).all()
    assert world.segments_free_static(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0,)
    w = World(paper_world_specs())
    assert len(w.static_obstacles) == 8 and w.moving_obstacles == () and not w.has_moving


def test_search_sized_batches_are_fast() -> None:
    """About 300 segments from one grid point against 6 static obstacles: a per-call
    budget of well under a millisecond on a loaded machine (0.2 ms is the aim when idle)."""
    world = World(paper_world_specs()[:6])
    rng = np.random.default_rng(5)
    starts = [(0, 0, 250), (2500, 0, 250), (4800, -500, 250), (6000, 300, 100)]
    batches = []
    for c in starts:
        p0 = np.tile(np.array(c, float), (300, 1))
        batches.append((p0, p0 + rng.uniform(-1000, 1000, (300, 3))))
    for p0, p1 in batches:
        world.segments_free_static(p0, p1)
    best = np.inf
    for _ in range(5):
        t = time.process_time()
        for _ in range(50):
            for p0, p1 in batches:
                world.segments_free_static(p0, p1)
        best = min(best, (time.process_time() - t) / (50 * len(batches)))
    assert best < 2e-3, best


def test_broadphase_sweep_and_fcl_tree_agree():
    from traj4d.geometry.broadphase import Broadphase

    rng = np.random.default_rng(5)
    for n in (3, 40, 2000):
        lo = rng.uniform(-1000, 1000, (n, 3))
        boxes = {2 * i + 1: np.stack([lo[i], lo[i] + rng.uniform(1, 300, 3)]) for i in range(n)}
        tree, sweep = Broadphase(boxes, "tree"), Broadphase(boxes)
        assert sweep.method == "sweep"
        for _ in range(200):
            q0 = rng.uniform(-1200, 1200, 3)
            q1 = q0 + rng.uniform(0, 400, 3)
            got = sweep.near(q0, q1)
            assert np.array_equal(tree.near(q0, q1), got)
            # and the truth, box by box: nothing that meets the query is dropped
            for i, b in boxes.items():
                if np.all(b[0] <= q1) and np.all(b[1] >= q0):
                    assert got[i]


@pytest.mark.parametrize("seed", [0, 1])
def test_results_are_the_same_without_the_broadphase_and_chunks(seed, monkeypatch):
    # the broadphase and the spatial chunks only skip work: every answer is the one the
    # exact tests give when every obstacle is tested against every segment and point
    import dataclasses

    from traj4d.geometry import world as W
    from traj4d.geometry.broadphase import Broadphase

    rng = np.random.default_rng(seed)
    kinds = {"ellipsoid": 3, "cuboid": 3, "pyramid": 3, "cylinder": 3}
    specs = []
    for q in range(300):
        kind = list(kinds)[q % 4]
        dims = rng.uniform(20, 120, kinds[kind])
        if kind == "cylinder":
            dims[1] = dims[1] if q % 3 else 0.0
        spec = constant_spec(kind, f"o{q}", rng.uniform(-2000, 2000, 3), dims,
                             rng.uniform(-np.pi, np.pi, 3))
        specs.append(dataclasses.replace(spec, margin=float(rng.choice([0.0, 15.0]))))
    p0 = rng.uniform(-2200, 2200, (6000, 3))
    p1 = p0 + rng.normal(0, 250, (6000, 3))
    fast = World(specs)
    got_seg, got_pts = fast.segments_free_static(p0, p1), fast.points_free(p0)
    monkeypatch.setattr(Broadphase, "near", lambda self, lo, hi: np.ones(self.size, bool))
    monkeypatch.setattr(W, "CHUNK_ROWS", 10**9)
    slow = World(specs)
    assert np.array_equal(got_seg, slow.segments_free_static(p0, p1))
    assert np.array_equal(got_pts, slow.points_free(p0))
    assert 0 < got_seg.sum() < got_seg.size


def test_boxes_meeting_each_is_boxes_meeting_for_every_box():
    # the margins' one broadcast decides every pair as the per-box test does, hair included
    from traj4d.geometry.broadphase import boxes_meeting, boxes_meeting_each

    rng = np.random.default_rng(4)
    lo = rng.uniform(-100, 100, (500, 3))
    hi = lo + rng.uniform(0, 30, (500, 3))
    boxes = np.sort(rng.uniform(-100, 100, (40, 2, 3)), axis=1)
    boxes[0] = [hi[0] + [0, 0, 1e-12], hi[0] + 5]  # a corner touching within the hair
    lo_t, hi_t = np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)
    each = boxes_meeting_each(lo_t, hi_t, boxes)
    for c in range(boxes.shape[0]):
        assert np.array_equal(np.flatnonzero(each[c]), boxes_meeting(lo_t, hi_t, boxes[c]))
    assert each[0, 0] and 0 < each.sum() < each.size
