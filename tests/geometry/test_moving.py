"""Moving obstacles: the conservative swept check against dense sampling in time.

Ground truth is dense sampling of each flight (2,000 instants, constant
acceleration as in docs/result-format.md, positions from ``Trajectory.position_at``):
the vehicle strictly inside the exact obstacle at the same instant is a real
collision, which ``segments_free`` must never miss.
"""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.expressions import parse_expression
from traj4d.geometry.kinds import KINDS, obstacle_at
from traj4d.geometry.motion import (
    Constant,
    ObstacleSpec,
    TimeExpression,
    Track,
    params_at,
)
from traj4d.geometry.world import World
from traj4d.trajectory import Trajectory

SAMPLES = 2000


def te(text: str) -> TimeExpression:
    return TimeExpression(parse_expression(text, ("t",)))


def c(v: float) -> Constant:
    return Constant(float(v))


def spec(kind, anchor, dims, angles=(0, 0, 0), name="mover") -> ObstacleSpec:
    f = [te(a) if isinstance(a, str) else c(a) for a in anchor]
    d = [te(a) if isinstance(a, str) else c(a) for a in dims]
    g = [te(a) if isinstance(a, str) else c(a) for a in angles]
    return ObstacleSpec(kind, name, tuple(f), tuple(d), tuple(g))


def track_spec(kind, times, points, dims, angles=(0, 0, 0)) -> ObstacleSpec:
    tr = Track(np.asarray(times, float), np.asarray(points, float))
    g = [te(a) if isinstance(a, str) else c(a) for a in angles]
    return ObstacleSpec(kind, "track", tuple(tr.coordinate(i) for i in range(3)),
                        tuple(c(v) for v in dims), tuple(g))


def random_flights(rng, n, span=600.0):
    p0 = rng.uniform(-span, span, (n, 3))
    p1 = rng.uniform(-span, span, (n, 3))
    short = rng.random(n) < 0.3  # some short hops too
    p1[short] = p0[short] + rng.normal(0, 60, (short.sum(), 3))
    v0 = rng.uniform(5, 120, n)
    v1 = rng.uniform(5, 120, n)
    t0 = rng.uniform(0, 60, n)
    t1 = t0 + 2 * np.linalg.norm(p1 - p0, axis=1) / (v0 + v1)
    return p0, p1, t0, t1, v0, v1


def dense_hits(sp: ObstacleSpec, flights, margin: float = 0.0) -> np.ndarray:
    """Per flight: some sampled instant has the vehicle inside the obstacle (grown by
    ``margin`` when > 0, also testing the tiny sub-segments between samples)."""
    p0, p1, t0, t1, v0, v1 = flights
    kind = KINDS[sp.kind]
    out = np.zeros(len(p0), bool)
    for i in range(len(p0)):
        traj = Trajectory(np.array([t0[i], t1[i]]), np.array([p0[i, 0], p1[i, 0]]),
                          np.array([p0[i, 1], p1[i, 1]]), np.array([p0[i, 2], p1[i, 2]]),
                          np.array([v0[i], v1[i]]))
        ts = np.linspace(t0[i], t1[i], SAMPLES)
        pts = traj.position_at(ts)
        args = kind.args(params_at(sp, ts))
        if margin > 0:
            args = kind.inflate(args, np.full(SAMPLES, margin))
            a = tuple(x[:-1] if np.ndim(x) and len(x) == SAMPLES else x for x in args)
            out[i] = kind.hit(pts[:-1], pts[1:], *a).any()
        else:
            out[i] = kind.contains(pts, *args).any()
    return out


CASES = [
    spec("ellipsoid", ("-600 + 20*t", "300*sin(0.1*t)", 0), (250, 150, 200),
         (0, 0, "0.05*t")),
    spec("cuboid", (0, "-800 + 25*t", "100*cos(0.2*t)"), (300, 100, 200),
         ("0.03*t", "0.02*t", "0.05*t")),
    spec("cylinder", ("400 - 15*t", 0, -200), (120, 120, 400), ("0.02*t", 0, 0)),
    spec("cylinder", ("200*sin(0.05*t)", "200*cos(0.05*t)", -300), (200, 0, "300 + 5*t")),
    spec("cylinder", (0, 0, -300), ("50 + 2*t", "150 - t", "200 + 4*t"), ("0.01*t", 0, 0)),
    # widening upward while the height changes: larger sizes do not hold smaller ones
    spec("cylinder", ("100*sin(0.1*t)", 0, -300), (40, 260, "350 + 250*sin(0.15*t)")),
    spec("pyramid", ("-500 + 18*t", "-300 + 10*t", -200), (300, 200, "200 + 3*t"),
         ("0.02*t", "-0.01*t", "0.04*t")),
    spec("ellipsoid", (0, 0, 0), ("50 + 4*t", "40 + 3*t", "30 + 5*t")),
    track_spec("ellipsoid", [0, 30, 60, 90], [[-800, 0, 0], [0, 400, 0], [400, -400, 200],
                                              [800, 0, 0]], (220, 200, 150)),
    track_spec("cuboid", [10, 50, 120], [[600, 600, 0], [-200, 0, 100], [-600, -600, 0]],
               (250, 150, 300), (0, 0, "0.02*t")),
    spec("ellipsoid", ("-3000 + 100*t", 0, 0), (250, 250, 250)),  # fast
    # turning fast about all three axes: the swept box's per-angle turn bound
    spec("cuboid", ("10*t", 0, 0), (500, 300, 200), ("0.2*t", "-0.15*t", "0.3*t")),
    spec("pyramid", (0, "-5*t", -100), (400, 300, 350), ("0.1*t", "0.25*t", "-0.2*t")),
    spec("cylinder", (0, 0, "-300 + 3*t"), (200, 80, 500), ("0.3*t", "0.2*t", 0)),
]


@pytest.mark.parametrize("index", range(len(CASES)))
def test_conservative_against_dense_sampling(index: int) -> None:
    sp = CASES[index]
    rng = np.random.default_rng(100 + index)
    flights = random_flights(rng, 120)
    world = World([sp])
    free = world.segments_free(*flights)
    truth = dense_hits(sp, flights)
    assert not np.any(free & truth), np.nonzero(free & truth)
    # not absurdly conservative: flights that clear a grown obstacle are reported free
    margin = 0.05 * max(obstacle_at(sp, 0).bounding_radius, 1.0) + 5.0
    clearly_free = ~dense_hits(sp, flights, margin=margin)
    assert clearly_free.sum() >= 10
    assert free[clearly_free].mean() >= 0.9
    assert truth.sum() + clearly_free.sum() <= len(free)
    assert truth.sum() >= 2  # the case does exercise collisions


def test_fast_mover_between_samples() -> None:
    # a 40 ft ball crossing x = 0 at 1000 ft/s: at the flight's start and end it is
    # 5 km away, at t = 5 s it sits on the path
    sp = spec("ellipsoid", ("-5000 + 1000*t", 0, 100), (20, 20, 20))
    world = World([sp])
    p0, p1 = np.array([[0.0, -100, 100]]), np.array([[0.0, 100, 100]])
    assert world.points_free(np.vstack([p0, p1]), np.array([0.0, 10.0])).all()
    assert world.segments_free(p0, p1, 0.0, 10.0, 20.0, 20.0).tolist() == [False]
    # same flight an instant later (the ball crossed at t = 5 s): free
    assert world.segments_free(p0, p1, 6.0, 16.0, 20.0, 20.0).tolist() == [True]
    assert world.segment_collisions(p0, p1, 0.0, 10.0, 20.0, 20.0) == [(0, "mover")]


def test_paper_fig12_mover() -> None:
    sp = spec("ellipsoid", (9500, "-1000 + 10*t", 0), (300, 300, 300))
    world = World([sp])
    assert world.has_moving and len(world.moving_obstacles) == 1
    p0, p1 = np.array([[9000.0, 0, 100]] * 3), np.array([[10000.0, 0, 100]] * 3)
    t0 = np.array([90.0, 0.0, 200.0])
    assert world.segments_free(p0, p1, t0, t0 + 20, 50, 50).tolist() == [False, True, True]
    assert world.points_free(np.array([[9500.0, 0, 0]]), 100.0).tolist() == [False]
    assert world.points_free(np.array([[9500.0, 0, 0]]), 0.0).tolist() == [True]


def test_moving_batch_mixes_static_and_moving() -> None:
    from traj4d.geometry.motion import constant_spec

    specs = [constant_spec("cuboid", "block", (0, 0, 0), (100, 100, 100)),
             spec("ellipsoid", ("500 - 10*t", 500, 0), (50, 50, 50))]
    world = World(specs)
    p0 = np.array([[-200.0, 0, 0], [-200, 500, 0], [-200, 500, 0]])
    p1 = np.array([[200.0, 0, 0], [800, 500, 0], [800, 500, 0]])
    t0 = np.array([0.0, 0.0, 100.0])
    # flight 1: x_v = -200 + 100 t, ball x_b = 500 - 10 t (radius 50) meet for t in (5.9, 6.8)
    free = world.segments_free(p0, p1, t0, t0 + 10, 100, 100)
    assert free.tolist() == [False, False, True]
    got = world.segment_collisions(p0, p1, t0, t0 + 10, 100, 100)
    assert got == [(0, "block"), (1, "mover")]


# -- touching a moving obstacle is outside it (PAPER-NOTES 13; issue 10 item 4) -----------
# (spec, flight start, flight end, inward unit step): every flight lies exactly on the
# surface of an obstacle that slides along it, and the same flight moved `inward` by a
# hair enters the obstacle.
TOUCHES = [
    # the top face of a wide slab drifting east at 0.1 ft/s
    (spec("cuboid", ("1500 + 0.1*t", 0, 125), (6000, 4000, 250)),
     (0.0, 0.0, 250.0), (3000.0, 0.0, 250.0), (0, 0, -1)),
    # the same slab turned by psi: its top face stays horizontal
    (spec("cuboid", ("1500 + 0.1*t", "-0.2*t", 125), (6000, 4000, 250), (0, 0, 0.7)),
     (0.0, 300.0, 250.0), (2500.0, -400.0, 250.0), (0, 0, -1)),
    # the top face of a slab turning about the vertical while it drifts
    (spec("cuboid", ("1500 + 0.1*t", 0, 125), (6000, 4000, 250), (0, 0, "0.3 + 0.002*t")),
     (0.0, 0.0, 250.0), (2500.0, 100.0, 250.0), (0, 0, -1)),
    # a block turning in phi (about its second axis) keeps the faces across that axis
    (spec("cuboid", (0, 0, 0), (400, 400, 400), ("0.01*t", 0, 0)),
     (-500.0, 200.0, 0.0), (500.0, 200.0, 0.0), (0, -1, 0)),
    # a side face of a block moving up and down along it
    (spec("cuboid", (0, 0, "100*sin(0.05*t)"), (400, 400, 400)),
     (200.0, -500.0, 0.0), (200.0, 500.0, 50.0), (-1, 0, 0)),
    # over the top point of a moving ellipsoid
    (spec("ellipsoid", ("-300 + 5*t", 0, 0), (400, 300, 150)),
     (-1000.0, 0.0, 150.0), (1000.0, 0.0, 150.0), (0, 0, -1)),
    # on the top cap of a moving cylinder
    (spec("cylinder", ("-200 + 4*t", "3*t", 0), (300, 300, 200)),
     (-800.0, 100.0, 200.0), (800.0, -50.0, 200.0), (0, 0, -1)),
    # under the base of a moving pyramid
    (spec("pyramid", ("200 - 6*t", 0, 100), (500, 500, 300)),
     (-700.0, 20.0, 100.0), (700.0, 20.0, 100.0), (0, 0, 1)),
]


def _touch_flights(p0, p1, shift=0.0, step=(0, 0, 0)):
    a = np.array([p0] * 4, float) + shift * np.asarray(step, float)
    b = np.array([p1] * 4, float) + shift * np.asarray(step, float)
    length = float(np.linalg.norm(b[0] - a[0]))
    v0 = np.array([60.0, 30.0, 90.0, 60.0])  # constant speed, accelerating, slowing
    v1 = np.array([60.0, 90.0, 30.0, 60.0])
    t0 = np.array([0.0, 5.0, 20.0, 40.0])
    return a, b, t0, t0 + 2 * length / (v0 + v1), v0, v1


@pytest.mark.parametrize("index", range(len(TOUCHES)))
def test_touching_a_moving_obstacle_is_free(index: int) -> None:
    sp, p0, p1, inward = TOUCHES[index]
    world = World([sp])
    flights = _touch_flights(p0, p1)
    assert not dense_hits(sp, flights).any()  # the ground truth: never inside
    assert world.segments_free(*flights).all()
    assert world.segment_collisions(*flights) == []
    # a hair inside the surface is a collision, and the check sees it
    deeper = _touch_flights(p0, p1, 1e-3, inward)
    assert dense_hits(sp, deeper).all()
    assert not world.segments_free(*deeper).any()


def test_touching_flights_never_hide_a_collision() -> None:
    # flights in and near the face planes of a sliding slab turning about the vertical:
    # whatever the check accepts never has the vehicle inside at a sampled instant
    sp = spec("cuboid", ("-200 + 3*t", "100*sin(0.02*t)", 0), (1200, 800, 200),
              (0, 0, "0.4 + 0.01*t"))
    rng = np.random.default_rng(7)
    n = 150
    p0 = rng.uniform(-900, 900, (n, 3))
    p1 = p0 + rng.normal(0, 400, (n, 3))
    h = rng.choice([100.0, -100.0, 99.0, 101.0, 100.0 - 1e-6], n)  # on, inside, outside
    p0[:, 2], p1[:, 2] = h, h
    v0, v1 = rng.uniform(20, 100, n), rng.uniform(20, 100, n)
    t0 = rng.uniform(0, 50, n)
    flights = (p0, p1, t0, t0 + 2 * np.linalg.norm(p1 - p0, axis=1) / (v0 + v1), v0, v1)
    free = World([sp]).segments_free(*flights)
    truth = dense_hits(sp, flights)
    assert not np.any(free & truth)
    on_face = np.abs(h) == 100.0
    assert free[on_face].all()  # a level flight on the top or bottom face only touches
    assert truth[~on_face & (np.abs(h) < 100)].any()


@pytest.mark.parametrize("kind", sorted(k for k in KINDS if KINDS[k].convex))
def test_support_functions_bound_the_shape_tightly(kind: str) -> None:
    # the support along u is the largest u . x over the shape: no sampled inside point
    # goes further, and the densest ones come close
    rng = np.random.default_rng(11)
    dims = {"ellipsoid": [300, 200, 100], "cuboid": [300, 200, 100],
            "pyramid": [300, 200, 250], "cylinder": [150, 60, 250]}[kind]
    sp = spec(kind, (0, 0, 0), dims)
    k = KINDS[kind]
    p = params_at(sp, np.zeros(1))
    pts = rng.uniform(-320, 320, (200_000, 3))
    inside = pts[k.contains(pts, *k.args(p))]
    u = rng.normal(size=(1, 40, 3))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    h = k.support(p.dims, u)[0]
    reach = (inside @ u[0].T).max(axis=0)
    assert np.all(reach <= h + 1e-9)
    assert np.all(reach >= h - 25.0)


@pytest.mark.parametrize("index", range(len(CASES)))
def test_swept_reach_holds_every_pose_of_the_slice(index: int) -> None:
    # the swept-box bound directly: no point inside the obstacle at any instant of a
    # slice goes further along a direction than the reach computed for that slice
    from traj4d.geometry.motion import ObstacleParams
    from traj4d.geometry.moving import MovingObstacle

    sp = CASES[index]
    mv = MovingObstacle(0, sp)
    k = KINDS[sp.kind]
    rng = np.random.default_rng(300 + index)
    for width in (0.05, 1.0, 12.0):
        ta = rng.uniform(0, 80, 4)
        tb = ta + width
        tm = 0.5 * (ta + tb)
        mid = mv.params_at(tm)
        lo, hi = mv.params_bounds(ta, tb)
        turn = np.maximum(hi.angles - mid.angles, mid.angles - lo.angles)
        env = ObstacleParams(mid.anchor, k.envelope(lo.dims, hi.dims), mid.angles)
        w, reach = mv.swept_reach(env, lo.anchor, hi.anchor, turn)
        for s in range(4):
            ts = np.linspace(ta[s], tb[s], 25)
            p = params_at(sp, ts)
            r = float(k.radius(p.dims).max())
            for j in range(ts.size):
                pts = p.anchor[j] + rng.uniform(-r, r, (4000, 3))
                one = params_at(sp, ts[j : j + 1])
                inside = pts[k.contains(pts, *k.args(one))]
                if inside.size:
                    assert np.all(inside @ w[s].T <= reach[s] + 1e-9)


def test_swept_box_allows_exactly_the_margin() -> None:
    # the settle-a-touch rule with a threshold: a flight at exactly `margin` above the
    # sliding slab's top face is clear of the slab grown by the margin, a hair less is not
    from traj4d.geometry.moving import MovingObstacle

    sp = spec("cuboid", ("1500 + 0.1*t", 0, 125), (6000, 4000, 250))
    mv = MovingObstacle(0, sp)
    ta, tb = np.array([10.0, 10.0]), np.array([30.0, 30.0])
    mid = mv.params_at(0.5 * (ta + tb))
    lo, hi = mv.params_bounds(ta, tb)
    m = 40.0
    pa = np.array([[0.0, 0.0, 250.0 + m], [0.0, 0.0, 250.0 + m - 1e-3]])
    pb = pa + [2000.0, 300.0, 0.0]
    misses = mv._swept_box_misses(pa, pb, mid, lo.anchor, hi.anchor, np.zeros((2, 3)), m)
    assert misses.tolist() == [True, False]
    assert mv._swept_box_misses(pa, pb, mid, lo.anchor, hi.anchor, np.zeros((2, 3))).all()
