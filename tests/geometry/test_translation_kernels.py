"""An ellipsoid translating at constant velocity: the test that decides a flight at
once (geometry/translation_kernels.py) against the bisection it spares, and against
the flight sampled densely in time."""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.expressions import parse_expression
from traj4d.geometry.flight import Flight
from traj4d.geometry.motion import Constant, ObstacleSpec, TimeExpression
from traj4d.geometry.moving import MovingObstacle
from traj4d.geometry.translation_kernels import FREE, HIT, OPEN, translating_ellipsoid

D = np.pi / 180


def _spec(center, axes=(300.0, 200.0, 150.0), angles=(10 * D, -20 * D, 35 * D),
          margin: float = 0.0, active=None) -> ObstacleSpec:
    def param(v):
        return TimeExpression(parse_expression(v, ("t",))) if isinstance(v, str) else Constant(
            float(v))

    return ObstacleSpec(kind="ellipsoid", name="mover", anchor=tuple(param(v) for v in center),
                        dims=tuple(param(v) for v in axes),
                        angles=tuple(Constant(float(v)) for v in angles), margin=margin,
                        active=active)


MOVER = _spec(("1000 + 12 * t", "-500 + 8 * t", "200 - 0.5 * t"))


def _flights(rng, n: int) -> Flight:
    """Flights near the mover's path over [0, 100] s, of every speed law."""
    t0 = rng.uniform(0, 100, n)
    at = np.stack([1000 + 12 * t0, -500 + 8 * t0, 200 - 0.5 * t0], 1)
    p0 = at + rng.uniform(-450, 450, (n, 3))
    p1 = p0 + rng.normal(0, 300, (n, 3))
    return Flight.make(p0, p1, t0, t0 + rng.uniform(0.5, 15, n), rng.uniform(0, 200, n),
                       rng.uniform(0, 200, n))


def _verdicts(mover: MovingObstacle, fl: Flight) -> np.ndarray:
    out = np.empty(fl.p0.shape[0], np.int8)
    m, a, b = mover._translation
    translating_ellipsoid(fl.p0, fl.p1, fl.t0, fl.t1, fl.v0, fl.acc, fl.s_total, m, a, b, out)
    return out


def test_it_decides_as_the_bisection_does() -> None:
    mover = MovingObstacle(0, MOVER)
    assert mover._translation is not None
    fl = _flights(np.random.default_rng(7), 20_000)
    fast, slow = np.zeros(20_000, bool), np.zeros(20_000, bool)
    for k in range(0, 20_000, 500):  # the bisection's own batch limits kept clear of
        sub = fl.subset(np.arange(k, k + 500))
        fast[k:k + 500] = mover.segments_hit(sub)
        slow[k:k + 500] = mover._bisected(sub)
    assert 0.03 < fast.mean() < 0.97
    np.testing.assert_array_equal(fast, slow)


def test_a_hit_is_inside_at_some_instant_and_a_free_flight_never_is() -> None:
    mover = MovingObstacle(0, MOVER)
    fl = _flights(np.random.default_rng(8), 3_000)
    verdict = _verdicts(mover, fl)
    assert (verdict == HIT).any() and (verdict == FREE).any()
    samples = np.linspace(0.0, 1.0, 2001)
    inside_somewhen = np.zeros(3_000, bool)
    for s in samples:
        t = fl.t0 + s * (fl.t1 - fl.t0)
        pos = fl.position(np.arange(3_000), t)
        inside_somewhen |= mover.contains(pos, t)
    assert not inside_somewhen[verdict == FREE].any()
    # a sampled instant inside proves a hit; the kernel's own instants are finer than
    # the samples, so it may find hits they miss, never the other way round
    assert inside_somewhen[verdict != HIT].sum() == 0
    assert inside_somewhen[verdict == HIT].mean() > 0.99


def test_a_touch_is_left_to_the_bisection() -> None:
    # flown level across the top of an ellipsoid that slides along beneath: the top
    # point touches, which the bisection's swept box accepts (PAPER-NOTES 13)
    flat = _spec(("1000 + 10 * t", 0, 0), axes=(300, 300, 100), angles=(0, 0, 0))
    mover = MovingObstacle(0, flat)
    fl = Flight.make(np.array([[800.0, 0, 100]]), np.array([[1400.0, 0, 100]]), 10.0, 20.0,
                     60.0, 60.0)
    assert _verdicts(mover, fl)[0] == OPEN
    assert not mover.segments_hit(fl)[0]
    low = Flight.make(np.array([[800.0, 0, 99]]), np.array([[1400.0, 0, 99]]), 10.0, 20.0,
                      60.0, 60.0)
    assert _verdicts(mover, low)[0] == HIT and mover.segments_hit(low)[0]


def test_standing_still_or_no_time_is_left_to_the_bisection() -> None:
    mover = MovingObstacle(0, MOVER)
    p = np.array([[5000.0, 5000, 5000]])
    fl = Flight.make(p, p, 0.0, 10.0, 0.0, 0.0)  # hovering: no distance covered
    assert _verdicts(mover, fl)[0] == OPEN and not mover.segments_hit(fl)[0]
    fl = Flight.make(p, p + 10, 5.0, 5.0, 10.0, 10.0)
    assert _verdicts(mover, fl)[0] == OPEN


@pytest.mark.parametrize("spec", [
    _spec(("1000 + 12 * t", 0, 0), margin=20.0),  # a margin: distances, not the ball
    _spec(("1000 + 12 * t", 0, 0), active=(5.0, 50.0)),  # a time window
    _spec(("1000 + 100 * sin(t / 10)", 0, 0)),  # not affine in t
    _spec((1000, 0, 0), axes=(300, "200 + t", 150)),  # its size changes
])
def test_only_a_constant_shape_on_a_straight_line_is_decided_at_once(spec) -> None:
    assert MovingObstacle(0, spec)._translation is None


def test_its_clearance_bound_holds_and_is_as_tight_as_the_general_one() -> None:
    # the chord bound of a translating ellipsoid (MovingObstacle._translated_lower):
    # never above the distance the flight reaches, within the tolerance of it, and
    # the same closest approach as the general motion bound, which it spares rounds
    mover = MovingObstacle(0, MOVER)
    general = MovingObstacle(0, MOVER)
    general._translation = None
    rng = np.random.default_rng(9)
    fl = _flights(rng, 400)
    samples = np.linspace(0.0, 1.0, 4001)
    tolerance = 1e-3
    checked = 0
    for k in range(fl.p0.shape[0]):
        one = fl.subset(np.array([k]))
        if mover.segments_hit(one)[0]:
            continue  # inside at some instant: no clearance to bound
        bound, when = mover.clearance_bound(one, tolerance, 24)
        other, _ = general.clearance_bound(one, tolerance, 24)
        t = one.t0[0] + samples * (one.t1[0] - one.t0[0])
        pos = one.position(np.zeros(samples.size, np.int64), t)
        reached = mover.distance_at(pos, mover.params_at(t)).min()
        assert bound <= reached + 1e-9
        assert bound >= reached - tolerance - 1e-6 * max(reached, 1.0) - _sampling_slack(one)
        assert abs(bound - other) <= 2 * tolerance + 1e-9
        at = one.position(np.array([0]), np.array([when]))
        assert mover.distance_at(at, mover.params_at(np.array([when])))[0] <= bound + tolerance
        checked += 1
    assert checked > 300


def _sampling_slack(fl: Flight) -> float:
    """How far the flight's closest approach may fall between two of 4001 samples: the
    relative speed times half a sample's duration."""
    dt = (fl.t1[0] - fl.t0[0]) / 4000
    top = max(abs(fl.v0[0]), abs(fl.v0[0] + fl.acc[0] * (fl.t1[0] - fl.t0[0])))
    length = np.linalg.norm(fl.p1[0] - fl.p0[0])
    ground = top * length / fl.s_total[0] if fl.s_total[0] > 0 else length / (4000 * dt)
    return (ground + np.linalg.norm([12.0, 8.0, 0.5])) * dt / 2
