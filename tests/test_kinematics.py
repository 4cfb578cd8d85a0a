"""The constant-acceleration flight law (traj4d.kinematics): closed forms, ends, monotony."""

from __future__ import annotations

import numpy as np

from traj4d import kinematics as k


def _segments(n: int = 2000, seed: int = 3):
    rng = np.random.default_rng(seed)
    length = rng.uniform(0.0, 500.0, n)
    v0 = rng.uniform(0.0, 100.0, n)
    v1 = rng.uniform(0.0, 100.0, n)
    v0[::7] = 0.0  # from rest
    v1[1::7] = 0.0  # to rest
    return length, v0, v1


def test_the_segment_time_is_eq_57_and_the_profile_covers_the_length() -> None:
    length, v0, v1 = _segments()
    dt = k.duration(length, v0, v1)
    np.testing.assert_array_equal(dt, 2.0 * length / (v0 + v1))
    # flown for its time, the speed profile covers the straight length
    np.testing.assert_allclose(k.profile_distance(v0, v1, dt), length, rtol=1e-14, atol=1e-12)
    acc = k.acceleration(v0, v1, dt)
    np.testing.assert_allclose(k.speed(v0, acc, dt), v1, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(k.distance(v0, acc, dt), length, rtol=1e-12, atol=1e-9)


def test_the_fraction_runs_from_0_to_1_and_never_back() -> None:
    length, v0, v1 = _segments()
    dt = k.duration(length, v0, v1)
    acc = k.acceleration(v0, v1, dt)
    tau = dt[:, None] * np.linspace(0.0, 1.0, 101)[None, :]
    s = k.distance(v0[:, None], acc[:, None], tau)
    frac = k.fraction(s, length[:, None])
    assert np.all(frac[:, 0] == 0.0)
    np.testing.assert_allclose(frac[length > 0, -1], 1.0, rtol=0, atol=1e-12)
    assert np.all((frac >= 0.0) & (frac <= 1.0))
    assert np.all(np.diff(frac, axis=1) >= -1e-15), "the vehicle never flies backwards"


def test_the_fraction_matches_the_closed_form_of_a_stop() -> None:
    # slowing to rest: s / S = 1 - (1 - tau / dt)^2
    v0, length = 40.0, 300.0
    dt = k.duration(length, v0, 0.0)
    assert dt == 15.0
    tau = np.linspace(0.0, dt, 31)
    acc = k.acceleration(v0, 0.0, dt)
    assert acc == -v0 / dt
    frac = k.fraction(k.distance(v0, acc, tau), k.profile_distance(v0, 0.0, dt))
    np.testing.assert_allclose(frac, 1.0 - (1.0 - tau / dt) ** 2, rtol=0, atol=1e-15)


def test_degenerate_segments_use_the_fallbacks() -> None:
    dt = np.array([-1.0, 0.0, 2.0])
    np.testing.assert_array_equal(k.acceleration(1.0, 5.0, dt), [0.0, 0.0, 2.0])
    np.testing.assert_array_equal(k.profile_distance(1.0, 5.0, dt), [0.0, 0.0, 6.0])
    total = np.array([0.0, -1.0, 4.0])
    np.testing.assert_array_equal(k.fraction(np.array([3.0, 3.0, 3.0]), total, 0.25),
                                  [0.25, 0.25, 0.75])
    # clipped to the segment, unless asked not to
    np.testing.assert_array_equal(k.fraction(np.array([-1.0, 5.0]), 4.0), [0.0, 1.0])
    np.testing.assert_array_equal(k.fraction(np.array([-1.0, 5.0]), 4.0, clip=False),
                                  [-0.25, 1.25])


def test_both_roundings_of_the_distance_are_the_same_law() -> None:
    rng = np.random.default_rng(11)
    v0, acc, tau = rng.uniform(0, 100, 10**4), rng.normal(0, 5, 10**4), rng.uniform(0, 20, 10**4)
    a = k.distance(v0, acc, tau)
    b = k.distance(v0, acc, tau, square_first=True)
    np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-12)
    assert np.any(a != b), "the two groupings do round differently somewhere"


def test_along_reaches_both_ends() -> None:
    p0 = np.array([[0.0, -0.0, 5.0], [1.0, 2.0, 3.0]])
    p1 = np.array([[10.0, 4.0, -5.0], [1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(k.along(p0, p1, np.array([0.0, 0.0])), p0)
    np.testing.assert_array_equal(k.along(p0, p1, np.array([1.0, 1.0])), p1)
    np.testing.assert_array_equal(k.along(p0, p1, np.array([0.5, 0.3]))[0], [5.0, 2.0, 0.0])
