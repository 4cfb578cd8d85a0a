"""Other vehicles as something to keep away from (geometry/traffic.py, validity.py).

Hand-computed approaches first (head-on, crossing, overtaking while accelerating,
parallel, holding still, spans that barely meet, zero-length and zero-duration
segments), then the exact minimum against dense sampling by a flight law written
out here, the validity interface, the combination with a World, and the verifier
refusing a crossing that the samples alone would not show.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from traj4d.errors import ArgumentError
from traj4d.geometry.motion import constant_spec
from traj4d.geometry.traffic import OtherVehicle, Traffic
from traj4d.geometry.world import World
from traj4d.trajectory import Trajectory
from traj4d.validity import Combined, MotionValidator, all_of
from traj4d.verification import verify

from ..test_verify import make_scenario, straight


def track(t, points, v) -> Trajectory:
    return Trajectory.from_points(np.asarray(t, float), np.asarray(points, float),
                                  np.broadcast_to(np.asarray(v, float), (len(t),)))


def one(p0, p1, t0, t1, v0, v1):
    """One of our segments, as (1, 3) arrays and scalars."""
    return (np.array([p0], float), np.array([p1], float), float(t0), float(t1), float(v0),
            float(v1))


def closest(traffic: Traffic, seg) -> tuple[float, float]:
    d, w = traffic.distances(*seg)
    return float(d[0, 0]), float(w[0, 0])


def free_with(other: Trajectory, seg, separation: float, **flags) -> bool:
    return bool(Traffic([OtherVehicle("b", other, separation, **flags)]).segments_free(*seg)[0])


# -- hand-computed approaches --------------------------------------------------------
def test_head_on_passes_3_below_at_mid_time() -> None:
    # ours east 0 -> 200 at 10 (t 0..20), the other west 200 -> 0 at 10, 3 higher
    other = track([0, 20], [[200, 0, 3], [0, 0, 3]], 10)
    seg = one((0, 0, 0), (200, 0, 0), 0, 20, 10, 10)
    d, when = closest(Traffic([OtherVehicle("b", other, 1.0)]), seg)
    assert d == pytest.approx(3.0, abs=1e-12)
    assert when == pytest.approx(10.0, abs=1e-9)
    assert free_with(other, seg, 3.0 - 1e-9)
    assert free_with(other, seg, 3.0)  # exactly the separation is free, as a margin
    assert not free_with(other, seg, 3.0 + 1e-9)


def test_crossing_between_samples() -> None:
    # ours east along y = 0, the other north along x = 50, both at 10: at t the gap is
    # (10 t - 50, 100 - 10 t), closest at t = 7.5, |(25, 25)|
    other = track([0, 20], [[50, -100, 0], [50, 100, 0]], 10)
    seg = one((0, 0, 0), (100, 0, 0), 0, 10, 10, 10)
    d, when = closest(Traffic([OtherVehicle("b", other, 1.0)]), seg)
    assert d == pytest.approx(math.hypot(25, 25), rel=1e-14)
    assert when == pytest.approx(7.5, abs=1e-9)
    # at both of our samples the other is far
    tr = Traffic([OtherVehicle("b", other, 40.0)])
    assert tr.points_free(np.array([[0, 0, 0], [100, 0, 0]]), np.array([0.0, 10.0])).all()
    assert not tr.segments_free(*seg)[0]


def test_overtaking_while_accelerating() -> None:
    # ours from x = 0 at 20 ft/s accelerating at 2 (x = 20 t + t^2, 30 to the side),
    # the other ahead at x = 100 + 10 t: level when t^2 + 10 t - 100 = 0
    other = track([0, 10], [[100, 0, 0], [200, 0, 0]], 10)
    seg = one((0, 30, 0), (300, 30, 0), 0, 10, 20, 40)
    d, when = closest(Traffic([OtherVehicle("b", other, 1.0)]), seg)
    assert when == pytest.approx((-10 + math.sqrt(500)) / 2, abs=1e-7)
    assert d == pytest.approx(30.0, abs=1e-9)
    assert free_with(other, seg, 30.0 - 1e-7)
    assert not free_with(other, seg, 30.0 + 1e-7)


def test_parallel_at_a_constant_offset_with_other_sample_times() -> None:
    # the same motion 20 apart, the other sampled at other times: 20 at every instant
    t = np.array([0.0, 3.0, 7.0, 10.0])
    other = track(t, np.column_stack([10 * t, np.full(4, 20.0), np.zeros(4)]), 10)
    seg = one((0, 0, 0), (100, 0, 0), 0, 10, 10, 10)
    d, _ = closest(Traffic([OtherVehicle("b", other, 1.0)]), seg)
    assert d == pytest.approx(20.0, abs=1e-12)
    assert free_with(other, seg, 20.0 - 1e-9)
    assert not free_with(other, seg, 20.0 + 1e-9)


def test_one_holding_still() -> None:
    seg = one((0, 0, 0), (100, 0, 0), 0, 10, 10, 10)
    # a single sample, held before and after: there all the time, closest at x = 50
    d, when = closest(Traffic([OtherVehicle("b", track([0], [[50, 10, 0]], 0), 1.0)]), seg)
    assert (d, when) == pytest.approx((10.0, 5.0), abs=1e-9)
    # hovering: two samples at one point, both speeds 0 (no length, any time)
    hover = track([0, 100], [[50, 10, 0], [50, 10, 0]], 0)
    assert closest(Traffic([OtherVehicle("b", hover, 1.0)]), seg) == pytest.approx(
        (10.0, 5.0), abs=1e-9)
    # the single sample without holds exists only at t = 0, when we are at x = 0
    lone = Traffic([OtherVehicle("b", track([0], [[50, 10, 0]], 0), 1.0,
                                 hold_start=False, hold_end=False)])
    d, when = closest(lone, seg)
    assert (d, when) == pytest.approx((math.hypot(50, 10), 0.0), abs=1e-9)


def test_both_speeds_zero_on_a_segment_with_length_moves_linearly_in_time() -> None:
    # the Flight law's rule where the speed profile covers nothing: linear in time, so
    # the other keeps pace with ours 10 to the side
    other = track([0, 10], [[0, 10, 0], [100, 10, 0]], 0)
    d, _ = closest(Traffic([OtherVehicle("b", other, 1.0)]), one((0, 0, 0), (100, 0, 0), 0, 10,
                                                                 10, 10))
    assert d == pytest.approx(10.0, abs=1e-12)


def test_spans_that_barely_meet() -> None:
    # ours ends at (100, 0, 0) at t = 10; the other appears at t = 10, 5 away, and flies off
    seg = one((0, 0, 0), (100, 0, 0), 0, 10, 10, 10)
    later = track([10, 20], [[100, 5, 0], [100, 105, 0]], 10)
    assert not free_with(later, seg, 6.0, hold_start=False)  # the closed instant t = 10
    assert free_with(later, seg, 5.0, hold_start=False)
    d, when = closest(Traffic([OtherVehicle("b", later, 1.0, hold_start=False)]), seg)
    assert (d, when) == pytest.approx((5.0, 10.0), abs=1e-12)
    # a hair later it is never there while we fly
    after = track([10 + 1e-9, 20], [[100, 5, 0], [100, 105, 0]], 10)
    assert free_with(after, seg, 1e6, hold_start=False)
    d, when = closest(Traffic([OtherVehicle("b", after, 1.0, hold_start=False)]), seg)
    assert d == math.inf and math.isnan(when)
    # held at its first position before it starts: there when we pass at t = 5
    waits = track([10, 20], [[50, 5, 0], [50, 105, 0]], 10)
    assert not free_with(waits, seg, 6.0)
    assert free_with(waits, seg, 6.0, hold_start=False)
    # one that ends as we start: held at its end, or gone
    gone = track([-10, 0], [[-100, 3, 0], [0, 3, 0]], 10)
    assert not free_with(gone, seg, 4.0, hold_end=False)  # at t = 0 only, 3 away
    ended = track([-10, -1e-9], [[-100, 3, 0], [0, 3, 0]], 10)
    assert free_with(ended, seg, 4.0, hold_end=False)
    assert not free_with(ended, seg, 4.0)  # held at (0, 3, 0) while we leave from it


def test_zero_length_and_zero_duration_segments() -> None:
    other = track([0, 20], [[50, -100, 0], [50, 100, 0]], 10)  # at (50, -100 + 10 t)
    tr = Traffic([OtherVehicle("b", other, 1.0)])
    hover = one((60, 20, 0), (60, 20, 0), 8, 14, 0, 0)  # ours holding at (60, 20) for 6 s
    d, when = closest(tr, hover)
    assert (d, when) == pytest.approx((10.0, 12.0), abs=1e-9)
    instant = one((60, 20, 0), (60, 20, 0), 9, 9, 0, 0)  # one instant: the other at y = -10
    assert closest(tr, instant) == pytest.approx((math.hypot(10, 30), 9.0), abs=1e-12)
    # a segment with no duration but a length sits at its start (the Flight law)
    jump = one((60, -10, 0), (600, -10, 0), 9, 9, 0, 0)
    assert closest(tr, jump) == pytest.approx((10.0, 9.0), abs=1e-12)


def test_points_free_at_their_times() -> None:
    other = track([0, 10], [[0, 0, 0], [100, 0, 0]], 10)
    tr = Traffic([OtherVehicle("b", other, 5.0, hold_start=False)])
    pts = np.array([[50, 4, 0], [50, 5, 0], [50, 4, 0], [0, 0, 0], [100, 0, 0]], float)
    t = np.array([5.0, 5.0, 0.0, -1.0, 30.0])
    assert tr.points_free(pts, t).tolist() == [False, True, True, True, False]


def test_several_vehicles_collisions_and_clearance() -> None:
    a = track([0, 10], [[50, -100, 0], [50, 100, 0]], 20)  # crosses x = 50 at t = 5
    b = track([0, 10], [[0, 8, 0], [100, 8, 0]], 10)  # 8 to the side all along
    tr = Traffic([OtherVehicle("a", a, 5.0), OtherVehicle("b", b, 10.0)])
    ours = track([0, 5, 10], [[0, 0, 0], [50, 0, 0], [100, 0, 0]], 10)
    p, t, v = ours.points, ours.t, ours.v
    assert tr.segments_free(p[:-1], p[1:], t[:-1], t[1:], v[:-1], v[1:]).tolist() == [
        False, False]
    assert tr.segment_collisions(p[:-1], p[1:], t[:-1], t[1:], v[:-1], v[1:]) == [
        (0, "a"), (0, "b"), (1, "a"), (1, "b")]
    c = tr.clearance(t, p, v)
    assert c.closest is not None and c.closest.obstacle == 0
    assert (c.closest.distance, c.closest.time) == pytest.approx((0.0, 5.0), abs=1e-9)
    assert [(x.obstacle, round(x.distance, 9)) for x in c.breaches] == [(0, 0.0), (1, 8.0)]
    # a wider berth: only b's separation is broken
    wide = Traffic([OtherVehicle("a", a, 5.0), OtherVehicle("b", b, 8.0 + 1e-9)])
    far = track([0, 10], [[0, -20, 0], [100, -20, 0]], 10)
    assert wide.clearance(far.t, far.points, far.v).breaches == ()
    assert tr.clearance(t[:1], p[:1], v[:1]).closest.distance == pytest.approx(8.0)


@pytest.mark.parametrize(("change", "field"), [
    ({"separation": 0.0}, "vehicles[0].separation"),
    ({"separation": math.inf}, "vehicles[0].separation"),
    ({"name": ""}, "vehicles[0].name"),
    ({"trajectory": track([0, 0], [[0, 0, 0], [1, 0, 0]], 1)}, "vehicles[0].trajectory.t"),
    ({"trajectory": track([0, 1], [[0, 0, 0], [1, 0, 0]], -1)}, "vehicles[0].trajectory.v"),
    ({"trajectory": Trajectory.empty()}, "vehicles[0].trajectory"),
    ({"hold_end": 1}, "vehicles[0].hold_end"),
])
def test_bad_vehicles_name_the_field(change, field) -> None:
    kw = {"name": "b", "trajectory": track([0], [[0, 0, 0]], 0), "separation": 1.0, **change}
    with pytest.raises(ArgumentError) as err:
        Traffic([OtherVehicle(**kw)])
    assert str(err.value).startswith(field + ":")


def test_names_must_differ() -> None:
    v = OtherVehicle("b", track([0], [[0, 0, 0]], 0), 1.0)
    with pytest.raises(ArgumentError, match=r"vehicles\[1\]\.name"):
        Traffic([v, v])


# -- the exact minimum against dense sampling ----------------------------------------
def law(p0, p1, t0, t1, v0, v1, t):
    """The flight law written out (docs/result-format.md, normalized to reach p1 at t1)."""
    dt = t1 - t0
    tau = np.clip(t - t0, 0.0, dt)
    total = 0.5 * (v0 + v1) * dt
    if total > 0:
        frac = (v0 * tau + 0.5 * (v1 - v0) / dt * tau**2) / total
    else:
        frac = tau / dt if dt > 0 else np.zeros_like(tau)
    return p0 + frac[:, None] * (p1 - p0)


def other_at(traj: Trajectory, t: np.ndarray) -> np.ndarray:
    p, ts, v = traj.points, traj.t, traj.v
    out = np.empty((t.size, 3))
    k = np.clip(np.searchsorted(ts, t, "right") - 1, 0, len(ts) - 1)
    for j in np.unique(k):
        m = k == j
        if j == len(ts) - 1 or t[m].max() < ts[0]:
            out[m] = p[min(j, len(ts) - 1)] if t[m].min() >= ts[0] else p[0]
        else:
            out[m] = law(p[j], p[j + 1], ts[j], ts[j + 1], v[j], v[j + 1], t[m])
    out[t < ts[0]] = p[0]
    return out


def random_pair(rng: np.random.Generator):
    """One of our segments (eq. 57 times) and another vehicle's few samples, close by."""
    p0 = rng.uniform(-100, 100, 3)
    p1 = p0 + rng.normal(size=3) * rng.uniform(0, 150)
    v0, v1 = rng.uniform(0, 30, 2)
    if rng.random() < 0.1:
        p1 = p0.copy()
        v0 = v1 = 0.0
    length = np.linalg.norm(p1 - p0)
    t0 = rng.uniform(0, 10)
    t1 = t0 + (2 * length / (v0 + v1) if length > 0 else rng.uniform(0, 10))
    n = int(rng.integers(1, 6))
    pts = rng.uniform(-100, 100, (n, 3))
    speeds = rng.uniform(0, 30, n)
    if n > 1 and rng.random() < 0.3:
        pts[1] = pts[0]  # a hover
        speeds[:2] = 0.0
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    dts = np.where(gaps > 0, 2 * gaps / np.maximum(speeds[:-1] + speeds[1:], 1e-9),
                   rng.uniform(0.5, 5, n - 1))
    ts = rng.uniform(-5, 12) + np.concatenate([[0.0], np.cumsum(dts)])
    return (p0, p1, t0, t1, v0, v1), Trajectory.from_points(ts, pts, speeds)


@pytest.mark.parametrize("seed", range(40))
def test_exact_minimum_against_dense_sampling(seed: int) -> None:
    rng = np.random.default_rng(seed)
    (p0, p1, t0, t1, v0, v1), other = random_pair(rng)
    tr = Traffic([OtherVehicle("b", other, 1.0)])
    d, when = closest(tr, one(p0, p1, t0, t1, v0, v1))
    t = np.linspace(t0, t1, 100_001)
    gap = np.linalg.norm(law(p0, p1, t0, t1, v0, v1, t) - other_at(other, t), axis=1)
    k = int(np.argmin(gap))
    assert d <= gap[k] + 1e-9  # sampling bounds the minimum from above
    # refined around the best sample (with the other's sample instants there, where the
    # distance may have a corner): the same minimum, to rounding
    h = (t1 - t0) * 2e-5
    fine = np.linspace(max(t0, t[k] - h), min(t1, t[k] + h), 20_001)
    fine = np.concatenate([fine, other.t[(other.t >= fine[0]) & (other.t <= fine[-1])]])
    near = np.linalg.norm(law(p0, p1, t0, t1, v0, v1, fine) - other_at(other, fine), axis=1)
    assert d <= near.min() + 1e-9
    assert d >= near.min() - 1e-7
    # the reported time is where the reported distance is reached (so it is no lower
    # than the true minimum), and nothing near it is closer
    at = np.linalg.norm(law(p0, p1, t0, t1, v0, v1, np.array([when])) -
                        other_at(other, np.array([when])), axis=1)[0]
    assert at == pytest.approx(d, abs=1e-9)
    fine = np.linspace(max(t0, when - h), min(t1, when + h), 20_001)
    near = np.linalg.norm(law(p0, p1, t0, t1, v0, v1, fine) - other_at(other, fine), axis=1)
    assert d <= near.min() + 1e-9
    # segments_free agrees on either side of it
    seg = one(p0, p1, t0, t1, v0, v1)
    if d > 1e-6:
        assert Traffic([OtherVehicle("b", other, d * (1 - 1e-9))]).segments_free(*seg)[0]
    assert not Traffic([OtherVehicle("b", other, d * (1 + 1e-9) + 1e-12)]).segments_free(*seg)[0]


def test_ten_thousand_segments_at_once_agree_with_one_at_a_time() -> None:
    rng = np.random.default_rng(7)
    n = 10_000
    ts = np.arange(0.0, 80.0, 1.0)
    route = np.column_stack([-400 + 10 * ts, 300 * np.sin(ts / 13), 50 * np.cos(ts / 7)])
    t0 = rng.uniform(0, 70, n)
    p0 = route[t0.astype(int)] + rng.uniform(-80, 80, (n, 3))  # near a's route, in time
    p1 = p0 + rng.normal(size=(n, 3)) * 40
    v0, v1 = rng.uniform(5, 30, n), rng.uniform(5, 30, n)
    t1 = t0 + 2 * np.linalg.norm(p1 - p0, axis=1) / (v0 + v1)
    fleet = [OtherVehicle("a", track(ts, route, 10.0), 30.0),
             OtherVehicle("b", track(ts, route[::-1].copy(), 10.0), 30.0)]
    tr = Traffic(fleet)
    start = time.perf_counter()
    free = tr.segments_free(p0, p1, t0, t1, v0, v1)
    took = time.perf_counter() - start
    start = time.perf_counter()
    dist, _ = tr.distances(p0, p1, t0, t1, v0, v1)
    exact = time.perf_counter() - start
    print(f"\n{n} segments x 2 vehicles of 80 samples: segments_free {took * 1e3:.0f} ms "
          f"({(~free).sum()} not free), every distance {exact * 1e3:.0f} ms")
    assert free.tolist() == (dist.min(axis=1) >= 30.0).tolist()
    assert n // 20 < (~free).sum() < n - n // 20
    pick = rng.choice(n, 100, replace=False)
    for k in pick:
        alone = tr.segments_free(p0[k:k + 1], p1[k:k + 1], t0[k], t1[k], v0[k], v1[k])[0]
        assert alone == free[k]


# -- the interface and the combination -------------------------------------------------
def ball_world() -> World:
    return World((constant_spec("ellipsoid", "ball", (50, 40, 0), (10, 10, 10)),))


def test_world_traffic_and_combined_are_motion_validators() -> None:
    tr = Traffic([OtherVehicle("b", track([0], [[0, 0, 0]], 0), 1.0)])
    assert isinstance(World(()), MotionValidator)
    assert isinstance(ball_world(), MotionValidator)
    assert isinstance(tr, MotionValidator)
    assert isinstance(all_of(ball_world(), tr), MotionValidator)
    assert not isinstance(object(), MotionValidator)
    with pytest.raises(TypeError, match=r"parts\[1\]"):
        Combined(tr, object())


def test_combined_is_free_where_each_part_is() -> None:
    world = ball_world()  # a ball of radius 10 at (50, 40, 0)
    other = track([0, 20], [[50, -100, 0], [50, 100, 0]], 10)  # at (50, 0) at t = 10
    tr = Traffic([OtherVehicle("b", other, 5.0)])
    both = Combined(world, tr)
    assert both.names == ("ball", "b")
    # three flights along y = 0, 40, 80, each crossing x = 50 at t = 10
    p0 = np.array([[0, 0, 0], [0, 40, 0], [0, 80, 0]], float)
    p1 = p0 + [100, 0, 0]
    args = (p0, p1, 5.0, 15.0, 10.0, 10.0)
    assert world.segments_free(*args).tolist() == [True, False, True]
    assert tr.segments_free(*args).tolist() == [False, True, True]
    assert both.segments_free(*args).tolist() == [False, False, True]
    assert both.segment_collisions(*args) == [(0, "b"), (1, "ball")]
    pts = np.array([[50, 0, 0], [50, 35, 0], [50, 60, 0]], float)
    assert both.points_free(pts, 10.0).tolist() == [False, False, True]
    # clearance: the smallest of the parts', indices into the combined names
    ours = track([5, 15], [[0, 20, 0], [100, 20, 0]], 10)  # 10 from the ball, 20 from b
    c = both.clearance(ours.t, ours.points, ours.v)
    assert c.closest is not None and both.names[c.closest.obstacle] == "ball"
    assert c.closest.distance == pytest.approx(10.0, abs=1e-6)
    assert c.breaches == ()
    ours = track([5, 15], [[0, 3, 0], [100, 3, 0]], 10)
    c = both.clearance(ours.t, ours.points, ours.v)
    assert [both.names[a.obstacle] for a in c.breaches] == ["b"]
    # the gap (10 t - 100, 103 - 10 t) sums to 3: closest 3 / sqrt(2) at t = 10.15
    assert c.closest.distance == pytest.approx(3 / math.sqrt(2), rel=1e-12)
    assert c.closest.time == pytest.approx(10.15, abs=1e-9)


def test_verifier_refuses_a_crossing_the_samples_do_not_show() -> None:
    # ours: east along y = 0 at 50 ft/s, samples 200 ft (4 s) apart, through x = 500 at
    # t = 10, between samples; the other north along x = 500 at 50 ft/s, its samples
    # 4 s apart too, through y = 0 at t = 10: at every sample time they are >= 141 apart
    scenario = make_scenario()
    ours = straight(n=6)
    ts = np.arange(0.0, 24.0, 4.0)
    crossing = track(ts, np.column_stack([np.full(6, 500.0), -500 + 50 * ts, np.full(6, 50.0)]),
                     50.0)
    assert verify(scenario, ours).ok
    tr = Traffic([OtherVehicle("uav2", crossing, 100.0)])
    world = Combined(scenario.world, tr)
    assert world.points_free(ours.points, ours.t).all()  # the samples alone look fine
    got = verify(scenario, ours, world=world)
    assert not got.ok and got.rules == ("collision",)
    assert [v.index for v in got.violations] == [2]  # segment 2, t 8-12 s
    assert "uav2" in got.violations[0].message
    # 60 above: clear of a 50 separation, not of a 70 one
    above = track(ts, np.column_stack([np.full(6, 500.0), -500 + 50 * ts, np.full(6, 110.0)]),
                  50.0)
    assert verify(scenario, ours, world=Combined(
        scenario.world, Traffic([OtherVehicle("uav2", above, 50.0)]))).ok
    assert not verify(scenario, ours, world=Combined(
        scenario.world, Traffic([OtherVehicle("uav2", above, 70.0)]))).ok
