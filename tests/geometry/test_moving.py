"""Moving obstacles: the conservative swept check against dense sampling in time.

Ground truth is dense sampling of each flight (2,000 instants, constant
acceleration as in RESULT-FORMAT.md, positions from ``Trajectory.position_at``):
the vehicle strictly inside the exact obstacle at the same instant is a real
collision, which ``segments_free`` must never miss.
"""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.expressions import parse_expression
from traj4d.geometry.motion import (
    Constant,
    ObstacleSpec,
    TimeExpression,
    Track,
    obstacle_at,
    params_at,
)
from traj4d.geometry.world import KINDS, World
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
