"""The aviation separation rule (geometry/separation.py) through Traffic, closest_approach
and pairwise_approaches, and the space-time broadphase (broadphase.TimeBoxes).

Hand-computed cases first (exactly at either minimum is kept; one climbing through the
other's level, where the minimum sits where the two ratios cross), then the exact
minimum against 10^5-point sampling on random pairs of trajectories of several kinds,
then the broadphase against brute force.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.errors import ArgumentError
from traj4d.geometry.broadphase import TimeBoxes
from traj4d.geometry.separation import Separation
from traj4d.geometry.traffic import (
    OtherVehicle,
    PairApproach,
    Traffic,
    closest_approach,
    pairwise_approaches,
)
from traj4d.trajectory import Trajectory

from .test_traffic import law, one, other_at, track


def ratio_of(sep: Separation, gap: np.ndarray) -> np.ndarray:
    return np.maximum(np.hypot(gap[:, 0], gap[:, 1]) / sep.lateral,
                      np.abs(gap[:, 2]) / sep.vertical)


# -- the rule, by hand ------------------------------------------------------------------
@pytest.mark.parametrize(("args", "field"), [((0.0, 1.0), "lateral"), ((1.0, math.inf), "vertical"),
                                             ((True, 1.0), "lateral"), ((1.0, -2.0), "vertical")])
def test_bad_separations_name_the_field(args, field) -> None:
    with pytest.raises(ArgumentError) as err:
        Separation(*args)
    assert str(err.value).startswith(field + ":")


def test_a_bad_vehicle_separation_names_the_vehicle() -> None:
    with pytest.raises(ArgumentError, match=r"^vehicles\[0\]\.separation:"):
        Traffic([OtherVehicle("b", track([0], [[0, 0, 0]], 0), "wide")])  # type: ignore[arg-type]
    with pytest.raises(ArgumentError, match=r"^separation:"):
        closest_approach(track([0], [[0, 0, 0]], 0), track([0], [[0, 0, 0]], 0), 5.0)  # type: ignore[arg-type]


def test_exactly_at_either_minimum_is_kept() -> None:
    sep = Separation(50.0, 10.0)
    ours = one((0, 0, 0), (200, 0, 0), 0, 20, 10, 10)
    for offset, free in [((0, 50, 0), True), ((0, 50 - 1e-9, 0), False), ((0, 0, 10), True),
                         ((0, 0, 10 - 1e-9), False), ((0, 49, 9.99), False),
                         ((0, 60, 0), True), ((0, 0, 11), True)]:
        # the reciprocal track, offset; level at t = 10
        other = track([0, 20], np.array([[200, 0, 0], [0, 0, 0]]) + offset, 10)
        tr = Traffic([OtherVehicle("b", other, sep)])
        assert bool(tr.segments_free(*ours)[0]) is free, offset
        assert (tr.segment_collisions(*ours) == []) is free
        mine = track([0, 20], [[0, 0, 0], [200, 0, 0]], 10)
        got = closest_approach(mine, other, sep)
        assert got.lost is not free
        if offset[2] == 0:  # else the ratio is flat (the vertical one) around t = 10
            assert got.time == pytest.approx(10.0, abs=1e-6)
        expected = max(math.hypot(*offset[:2]) / 50, abs(offset[2]) / 10)
        assert got.ratio == pytest.approx(expected, abs=1e-12)
        if offset[2] == 0:
            assert (got.horizontal, got.vertical) == pytest.approx(
                (math.hypot(*offset[:2]), 0.0), abs=1e-9)
        # the point at the other's place at t = 10, offset back
        assert bool(tr.points_free(np.array([[100, 0, 0]]), 10.0)[0]) is free


@pytest.mark.parametrize("c", [100.0, 100.0 - 1e-6, 60.0, -100.0, 0.0])
def test_one_climbing_through_the_others_level(c) -> None:
    # ours east at h = 0: (10 t, 0, 0); the other west and climbing: (200 - 10 t, 0,
    # -100 + c + 10 t): the horizontal ratio |t - 10| / 5, the vertical |t - 10 + c/10| / 5;
    # the max is least where they cross, at t = 10 - c / 20, equal to |c| / 100
    sep = Separation(100.0, 50.0)
    mine = track([0, 20], [[0, 0, 0], [200, 0, 0]], 10)
    other = track([0, 20], [[200, 0, -100 + c], [0, 0, 100 + c]], 10 * math.sqrt(2))
    got = closest_approach(mine, other, sep)
    assert got.ratio == pytest.approx(abs(c) / 100, abs=1e-12)
    assert got.time == pytest.approx(10 - c / 20, abs=1e-6)
    assert got.lost is (abs(c) < 100)
    tr = Traffic([OtherVehicle("b", other, sep)])
    seg = one((0, 0, 0), (200, 0, 0), 0, 20, 10, 10)
    assert bool(tr.segments_free(*seg)[0]) is (abs(c) >= 100)
    d, when = tr.distances(*seg)
    assert d[0, 0] == pytest.approx(abs(c), abs=1e-9)  # the ratio times the lateral 100
    c_ = tr.clearance(mine.t, mine.points, mine.v)
    assert c_.closest is not None and c_.closest.distance == pytest.approx(abs(c), abs=1e-9)
    assert len(c_.breaches) == (abs(c) < 100)


def test_a_sphere_and_a_separation_side_by_side() -> None:
    # 30 to the side and 30 below (42.4 apart): a sphere of 40 is kept; 50 lateral and
    # 40 vertical are both broken at once (lost); 50 and 30 keep the vertical (kept)
    other = track([0, 20], [[200, 30, -30], [0, 30, -30]], 10)
    seg = one((0, 0, 0), (200, 0, 0), 0, 20, 10, 10)
    tr = Traffic([OtherVehicle("ball", other, 40.0),
                  OtherVehicle("atc", other, Separation(50.0, 40.0)),
                  OtherVehicle("loose", other, Separation(50.0, 30.0))])
    assert tr.segment_collisions(*seg) == [(0, "atc")]
    assert not tr.segments_free(*seg)[0]
    assert tr.separations == (40.0, Separation(50.0, 40.0), Separation(50.0, 30.0))
    d, _ = tr.distances(*seg)
    assert d[0].tolist() == pytest.approx([math.hypot(30, 30), 50 * 30 / 40, 50.0], abs=1e-9)
    mine = track([0, 20], [[0, 0, 0], [200, 0, 0]], 10)
    c = tr.clearance(mine.t, mine.points, mine.v)
    assert [tr.names[a.obstacle] for a in c.breaches] == ["atc"]
    assert tr.names[c.closest.obstacle] == "atc"


def test_holds_and_spans_that_never_meet() -> None:
    sep = Separation(50.0, 10.0)
    early = track([0, 10], [[0, 0, 0], [100, 0, 0]], 10)
    late = track([20, 30], [[100, 0, 0], [200, 0, 0]], 10)  # starts where early ends
    # held: early waits at (100, 0, 0) from t = 10, late waits there until t = 20
    assert closest_approach(early, late, sep).ratio == 0.0
    got = closest_approach(early, late, sep, hold_start=False)  # late appears at 20
    assert got.ratio == 0.0 and got.time == pytest.approx(20.0)
    never = closest_approach(early, late, sep, hold_start=False, hold_end=False)
    assert never == PairApproach(math.nan, math.inf, math.inf, math.inf, False) or (
        math.isnan(never.time) and never.ratio == math.inf and not never.lost)
    assert pairwise_approaches([early, late], sep, False, False) == []


# -- the exact minimum against dense sampling --------------------------------------------
def random_track(rng: np.random.Generator, n: int, t0: float, lo=-150.0, hi=150.0,
                 points=None) -> Trajectory:
    pts = rng.uniform(lo, hi, (n, 3)) if points is None else np.asarray(points, float)
    speeds = rng.uniform(0, 30, n)
    if n > 1 and rng.random() < 0.3:
        k = int(rng.integers(0, n - 1))
        pts[k + 1] = pts[k]  # a hover (zero length)
        speeds[k:k + 2] = 0.0
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    dts = np.where(gaps > 0, 2 * gaps / np.maximum(speeds[:-1] + speeds[1:], 1e-9),
                   rng.uniform(0.5, 5, n - 1))
    return Trajectory.from_points(t0 + np.concatenate([[0.0], np.cumsum(dts)]), pts, speeds)


def case(rng: np.random.Generator, kind: str) -> tuple[Trajectory, Trajectory]:
    if kind == "reciprocal":
        y, z = rng.uniform(-60, 60), rng.uniform(-30, 30)
        a = track([0, 20], [[-200, 0, 0], [200, 0, 0]], 20)
        b = track([0, 20], [[200, y, z], [-200, y, z]], 20)
        return a, b
    if kind == "crossing":
        a = track([0, 10, 20], [[-200, 0, 0], [0, 0, 0], [200, 0, 0]], 20)
        b = random_track(rng, 3, rng.uniform(-5, 5), points=[[0, -200, 5], [0, 0, 5],
                                                               [rng.uniform(-30, 30), 200, 5]])
        return a, b
    if kind == "climbing":
        a = track([0, 20], [[-200, 0, 0], [200, 0, 0]], 20)
        b = random_track(rng, 2, rng.uniform(-3, 3), points=[
            [200, rng.uniform(-40, 40), -100 + rng.uniform(-40, 40)],
            [-200, rng.uniform(-40, 40), 100 + rng.uniform(-40, 40)]])
        return a, b
    if kind == "waiting":
        a = random_track(rng, int(rng.integers(2, 5)), rng.uniform(0, 5))
        p = a.points[int(rng.integers(0, len(a.t)))] + rng.uniform(-40, 40, 3)
        b = track([rng.uniform(0, 10)], [p], 0) if rng.random() < 0.5 else track(
            [0, 30], [p, p], 0)
        return a, b
    if kind == "instant":  # zero-duration / zero-length pieces: a single sample each
        a = track([rng.uniform(0, 1)], [rng.uniform(-60, 60, 3)], 0)
        b = random_track(rng, int(rng.integers(1, 4)), rng.uniform(-3, 1))
        return a, b
    if kind == "barely":  # b starts as a ends
        a = random_track(rng, 3, 0.0)
        b = random_track(rng, 3, float(a.t[-1]) - rng.uniform(0, 1e-3) * rng.integers(0, 2))
        return a, b
    return random_track(rng, int(rng.integers(1, 6)), rng.uniform(0, 10)), random_track(
        rng, int(rng.integers(1, 6)), rng.uniform(-5, 12))


def present(traj: Trajectory, t: np.ndarray, hold_start: bool, hold_end: bool) -> np.ndarray:
    ok = np.ones(t.size, bool)
    if not hold_start:
        ok &= t >= traj.t[0]
    if not hold_end:
        ok &= t <= traj.t[-1]
    return ok


KINDS = ["reciprocal", "crossing", "climbing", "waiting", "instant", "barely", "random"]


@pytest.mark.parametrize("seed", range(42))
def test_closest_approach_against_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    kind = KINDS[seed % len(KINDS)]
    a, b = case(rng, kind)
    sep = Separation(float(rng.uniform(10, 80)), float(rng.uniform(5, 40)))
    hold_start, hold_end = bool(rng.random() < 0.6), bool(rng.random() < 0.6)
    got = closest_approach(a, b, sep, hold_start, hold_end)
    lo, hi = min(a.t[0], b.t[0]), max(a.t[-1], b.t[-1])
    t = np.concatenate([np.linspace(lo, hi, 100_001), a.t, b.t])
    t = t[present(a, t, hold_start, hold_end) & present(b, t, hold_start, hold_end)]
    if t.size == 0:
        assert math.isnan(got.time) and got.ratio == math.inf and not got.lost
        return
    t.sort()
    sampled = ratio_of(sep, other_at(a, t) - other_at(b, t))
    # never above a sample; reached at its time (so never below the true minimum)
    assert got.ratio <= sampled.min() + 1e-9 * (1 + sampled.min())
    at = ratio_of(sep, other_at(a, np.array([got.time])) - other_at(b, np.array([got.time])))[0]
    assert at == pytest.approx(got.ratio, rel=1e-9, abs=1e-9)
    assert present(a, np.array([got.time]), hold_start, hold_end)[0]
    assert present(b, np.array([got.time]), hold_start, hold_end)[0]
    step = np.abs(np.diff(sampled)).max() if sampled.size > 1 else 0.0
    assert got.ratio >= sampled.min() - 2 * step - 1e-9  # within the sampling's reach
    assert got.lost is (got.ratio < 1)
    if got.lost:
        assert sampled.min() < 1 + 2 * step + 1e-9
    else:
        assert (sampled >= 1 - 1e-9).all()
    gap = other_at(a, np.array([got.time])) - other_at(b, np.array([got.time]))
    assert got.horizontal == pytest.approx(math.hypot(*gap[0, :2]), abs=1e-7)
    assert got.vertical == pytest.approx(abs(gap[0, 2]), abs=1e-7)


@pytest.mark.parametrize("seed", range(35))
def test_segments_free_against_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(2000 + seed)
    a, b = case(rng, KINDS[seed % len(KINDS)])
    if len(a.t) < 2:
        a = track([a.t[0], a.t[0] + 5], [a.points[0], a.points[0]], 0)
    sep = Separation(float(rng.uniform(10, 80)), float(rng.uniform(5, 40)))
    flags = {"hold_start": bool(rng.random() < 0.6), "hold_end": bool(rng.random() < 0.6)}
    tr = Traffic([OtherVehicle("b", b, sep, **flags)])
    p, ts, v = a.points, a.t, a.v
    args = (p[:-1], p[1:], ts[:-1], ts[1:], v[:-1], v[1:])
    free = tr.segments_free(*args)
    dist, _ = tr.distances(*args)
    for k in range(len(ts) - 1):
        t = np.concatenate([np.linspace(ts[k], ts[k + 1], 100_001), b.t[(b.t >= ts[k]) &
                                                                         (b.t <= ts[k + 1])]])
        t = np.sort(t[present(b, t, **flags)])
        if t.size == 0:
            assert free[k] and dist[k, 0] == math.inf
            continue
        ours = law(p[k], p[k + 1], ts[k], ts[k + 1], v[k], v[k + 1], t)
        sampled = ratio_of(sep, ours - other_at(b, t))
        ratio = dist[k, 0] / sep.lateral
        step = np.abs(np.diff(sampled)).max() if sampled.size > 1 else 0.0
        assert ratio <= sampled.min() + 1e-9 * (1 + sampled.min())
        assert ratio >= sampled.min() - 2 * step - 1e-9
        if free[k]:
            assert (sampled >= 1 - 1e-9).all()
        else:
            assert sampled.min() < 1 + 2 * step + 1e-9
        assert bool(free[k]) is bool(ratio >= 1 - 1e-12) or abs(ratio - 1) < 1e-9


def test_pairwise_approaches_are_the_pairs_closest_approaches() -> None:
    rng = np.random.default_rng(5)
    trajs = [random_track(rng, int(rng.integers(1, 6)), rng.uniform(0, 40)) for _ in range(9)]
    sep = Separation(60.0, 20.0)
    for flags in [(True, True), (False, False), (True, False)]:
        got = pairwise_approaches(trajs, sep, *flags)
        pairs = [(i, j) for i, j, _ in got]
        assert pairs == sorted(pairs) and len(set(pairs)) == len(pairs)
        expected = {}
        for i in range(len(trajs)):
            for j in range(i + 1, len(trajs)):
                one_pair = closest_approach(trajs[i], trajs[j], sep, *flags)
                if one_pair.ratio < math.inf:
                    expected[i, j] = one_pair
        assert set(pairs) == set(expected)
        for i, j, pa in got:
            assert pa.ratio == pytest.approx(expected[i, j].ratio, rel=1e-12, abs=1e-12)
            assert pa.lost is expected[i, j].lost
        if flags == (True, True):
            assert len(got) == 36  # all there all the time


# -- many vehicles: the broadphase changes nothing -------------------------------------
def test_many_vehicles_agree_with_each_vehicle_alone() -> None:
    rng = np.random.default_rng(11)
    fleet = []
    for i in range(30):
        traj = random_track(rng, int(rng.integers(1, 8)), rng.uniform(0, 60), -400, 400)
        rule = float(rng.uniform(20, 60)) if i % 2 else Separation(float(rng.uniform(30, 90)),
                                                                    float(rng.uniform(10, 40)))
        fleet.append(OtherVehicle(f"v{i}", traj, rule, hold_start=bool(i % 3),
                                  hold_end=bool(i % 5)))
    tr = Traffic(fleet)
    n = 3000
    p0 = rng.uniform(-400, 400, (n, 3))
    p1 = p0 + rng.normal(size=(n, 3)) * 60
    v0, v1 = rng.uniform(5, 30, n), rng.uniform(5, 30, n)
    t0 = rng.uniform(-10, 100, n)
    t1 = t0 + 2 * np.linalg.norm(p1 - p0, axis=1) / (v0 + v1)
    args = (p0, p1, t0, t1, v0, v1)
    dist, _ = tr.distances(*args)  # one vehicle at a time, no broadphase
    limit = np.array([f.separation if isinstance(f.separation, float) else f.separation.lateral
                      for f in fleet])
    broken = dist < limit[None]
    assert 50 < broken.any(axis=1).sum() < n - 50
    assert tr.segments_free(*args).tolist() == (~broken.any(axis=1)).tolist()
    assert tr.segment_collisions(*args) == sorted(
        (int(k), fleet[j].name) for k, j in zip(*np.nonzero(broken), strict=True))


def test_time_boxes_find_what_brute_force_finds() -> None:
    rng = np.random.default_rng(3)
    m, k = 400, 700
    lo = rng.uniform(-100, 100, (m, 3))
    hi = lo + rng.uniform(0, 30, (m, 3))
    ta = rng.uniform(0, 100, m)
    tb = ta + rng.exponential(3, m)
    ta[:20], tb[20:40] = -np.inf, np.inf
    boxes = TimeBoxes(lo, hi, ta, tb)
    qlo = rng.uniform(-100, 100, (k, 3))
    qhi = qlo + rng.uniform(0, 20, (k, 3))
    qa = rng.uniform(-20, 120, k)
    qb = qa + rng.exponential(2, k)
    rows, ids = boxes.candidates(qlo, qhi, qa, qb)
    brute = (np.all((qlo[:, None] <= hi[None]) & (qhi[:, None] >= lo[None]), axis=2)
             & (qa[:, None] <= tb[None]) & (qb[:, None] >= ta[None]))
    got_pairs = sorted(zip(rows.tolist(), ids.tolist(), strict=True))
    assert got_pairs == sorted(zip(*np.nonzero(brute), strict=True))
    p, q = boxes.pairs_in_time()
    got = {(min(x, y), max(x, y)) for x, y in zip(p.tolist(), q.tolist(), strict=True)}
    assert len(got) == p.size
    both = (ta[:, None] <= tb[None]) & (tb[:, None] >= ta[None])
    assert got == {(x, y) for x, y in zip(*np.nonzero(np.triu(both, 1)), strict=True)}
