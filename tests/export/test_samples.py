"""traj4d.export.samples: dense samples that a straight-line, linear-time reader can follow."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.export.samples import EARTH_RADIUS, dense_samples
from traj4d.trajectory import Trajectory
from traj4d.units import to_metres


def _reader_positions(s, times: np.ndarray) -> np.ndarray:
    """What a reader sees: straight lines between samples, linear in time."""
    return np.column_stack([np.interp(times, s.t, c) for c in (s.x, s.y, s.h)])


@pytest.mark.parametrize("tolerance", [0.1, 0.01])
def test_a_reader_stays_within_the_tolerance(flight, tolerance: float) -> None:
    scenario, result = flight
    traj = result.best
    s = dense_samples(traj, scenario.units, scenario.origin, tolerance)
    times = np.linspace(0.0, traj.duration, 20_001)
    miss = np.linalg.norm(_reader_positions(s, times) - traj.position_at(times), axis=1)
    assert to_metres(miss.max(), scenario.units) <= tolerance * (1 + 1e-6)
    assert len(s) > len(traj)  # it had to cut: the test measured something


def test_the_original_samples_are_kept_exactly(flight) -> None:
    scenario, result = flight
    traj = result.best
    s = dense_samples(traj, scenario.units, scenario.origin)
    where = np.searchsorted(s.t, traj.t)
    np.testing.assert_array_equal(s.t[where], traj.t)
    for name in ("x", "y", "h", "v"):
        np.testing.assert_array_equal(getattr(s, name)[where], getattr(traj, name))
    assert np.all(np.diff(s.t) > 0)


def test_constant_speed_needs_no_cut_but_the_earth_does() -> None:
    # 10 km at constant speed: linear in time already; with an origin the pieces stay
    # short enough for the earth's curvature (sqrt(8 R tol), 2.26 km at 0.1 m)
    traj = Trajectory.from_path([[0, 0, 100], [10_000, 0, 100]], [50.0, 50.0])
    assert len(dense_samples(traj, "m")) == 2
    from traj4d.geography import Origin

    s = dense_samples(traj, "m", Origin(10.0, 20.0, 0.0))
    assert len(s) == 1 + math.ceil(10_000 / math.sqrt(8 * EARTH_RADIUS * 0.1))
    assert s.lat is not None and np.all(np.diff(s.lon) > 0)


def test_speeds_follow_the_flight_law(flight) -> None:
    scenario, result = flight
    traj = result.best
    s = dense_samples(traj, scenario.units)
    k = np.clip(np.searchsorted(traj.t, s.t, side="right") - 1, 0, len(traj) - 2)
    share = (s.t - traj.t[k]) / (traj.t[k + 1] - traj.t[k])
    np.testing.assert_allclose(s.v, traj.v[k] + share * (traj.v[k + 1] - traj.v[k]),
                               rtol=1e-9, atol=1e-9)


def test_bad_arguments() -> None:
    traj = Trajectory.from_path([[0, 0, 0], [1, 0, 0]], [1.0, 1.0])
    with pytest.raises(ValueError, match="tolerance"):
        dense_samples(traj, "m", tolerance=0.0)
    with pytest.raises(ValueError, match="no samples"):
        dense_samples(Trajectory.empty(), "m")
