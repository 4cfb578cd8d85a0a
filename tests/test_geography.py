"""traj4d.geography and traj4d.units: the local ENU frame at an origin, and the clock.

Round trips hold to 1e-6 m; the frame is the curved earth's (a flat-earth formula
would fail the drop test); times need their UTC offset.
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta, timezone

import numpy as np
import pytest

from traj4d.geography import (
    Origin,
    format_instant,
    instant_at,
    parse_instant,
    seconds_since,
    to_geodetic,
    to_local,
)
from traj4d.units import METRES_PER_UNIT, from_metres, to_metres

ZURICH = Origin(lat=47.397742, lon=8.545594, alt=488.0)
ORIGINS = [
    ZURICH,
    Origin(lat=-33.86, lon=151.21, alt=-20.0),
    Origin(lat=89.9, lon=-179.99, alt=3000.0),  # near the pole and the antimeridian
    Origin(lat=0.0, lon=180.0, alt=0.0),
]


def test_units_convert_in_one_place() -> None:
    assert METRES_PER_UNIT == {"ft": 0.3048, "m": 1.0}
    assert to_metres(1000, "ft") == pytest.approx(304.8, abs=1e-12)
    assert from_metres(304.8, "ft") == pytest.approx(1000.0, abs=1e-9)
    assert isinstance(to_metres(2, "m"), float)
    np.testing.assert_allclose(to_metres([1.0, 2.0], "ft"), [0.3048, 0.6096])
    with pytest.raises(ValueError, match="units must be one of ft, m"):
        to_metres(1.0, "yd")


@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"{o.lat},{o.lon}")
@pytest.mark.parametrize("units", ["m", "ft"])
def test_round_trip_local_geodetic_local(origin: Origin, units: str) -> None:
    rng = np.random.default_rng(7)
    span = from_metres(50_000.0, units)
    x, y = rng.uniform(-span, span, (2, 500))
    h = rng.uniform(0.0, from_metres(5000.0, units), 500)
    lat, lon, alt = to_geodetic(x, y, h, origin, units)
    back = to_local(lat, lon, alt, origin, units)
    error_m = to_metres(np.abs(np.stack(back) - np.stack([x, y, h])), units)
    assert error_m.max() < 1e-6


@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"{o.lat},{o.lon}")
def test_round_trip_geodetic_local_geodetic(origin: Origin) -> None:
    rng = np.random.default_rng(8)
    lat = np.clip(origin.lat + rng.uniform(-0.3, 0.3, 200), -90, 90)
    lon = origin.lon + rng.uniform(-0.3, 0.3, 200)
    alt = origin.alt + rng.uniform(-100, 3000, 200)
    x, y, h = to_local(lat, lon, alt, origin)
    lat2, lon2, alt2 = to_geodetic(x, y, h, origin)
    x2, y2, h2 = to_local(lat2, lon2, alt2, origin)  # the same place: within 1e-6 m
    assert max(np.abs(x2 - x).max(), np.abs(y2 - y).max(), np.abs(h2 - h).max()) < 1e-6
    assert np.abs(alt2 - alt).max() < 1e-6


def test_the_origin_is_zero_and_axes_point_east_north_up() -> None:
    assert to_local(ZURICH.lat, ZURICH.lon, ZURICH.alt, ZURICH) == pytest.approx(
        (0.0, 0.0, 0.0), abs=1e-9)
    lat, lon, alt = to_geodetic(1000.0, 0.0, 0.0, ZURICH)
    assert isinstance(lat, float) and lon > ZURICH.lon and lat == pytest.approx(ZURICH.lat,
                                                                                abs=1e-4)
    lat, lon, _ = to_geodetic(0.0, 1000.0, 0.0, ZURICH)
    assert lat > ZURICH.lat and lon == pytest.approx(ZURICH.lon, abs=1e-9)
    # 1 km north is 1/111.2 of a degree of latitude there (WGS-84 meridian radius)
    assert (lat - ZURICH.lat) * 111_200 == pytest.approx(1000.0, rel=2e-3)


def test_the_earth_curves_away_from_the_tangent_plane() -> None:
    # 10 km east at the origin's height: the ellipsoid lies about d^2 / 2R = 7.8 m below
    _, _, h = to_local(*to_geodetic(10_000.0, 0.0, 0.0, ZURICH)[:2], ZURICH.alt, ZURICH)
    assert h == pytest.approx(-10_000.0**2 / (2 * 6.38e6), rel=0.01)
    # and the tangent-plane point 10 km east is 7.8 m above the ellipsoid height of the origin
    assert to_geodetic(10_000.0, 0.0, 0.0, ZURICH)[2] - ZURICH.alt == pytest.approx(7.84,
                                                                                    abs=0.05)


def test_feet_and_metres_name_the_same_place() -> None:
    in_m = to_geodetic(304.8, -609.6, 91.44, ZURICH, "m")
    in_ft = to_geodetic(1000.0, -2000.0, 300.0, ZURICH, "ft")
    assert in_m == pytest.approx(in_ft, abs=1e-12)
    x, y, h = to_local(*in_m, ZURICH, "ft")
    assert (x, y, h) == pytest.approx((1000.0, -2000.0, 300.0), abs=1e-6)


@pytest.mark.parametrize(("field", "value", "rule"), [
    ("lat", 90.5, "must be within \\[-90, 90\\]"),
    ("lon", -180.5, "must be within \\[-180, 180\\]"),
    ("alt", float("nan"), "must be finite"),
    ("lat", True, "must be a number"),
])
def test_origin_refuses_what_names_no_place(field: str, value: object, rule: str) -> None:
    args = {"lat": 1.0, "lon": 2.0, "alt": 3.0, field: value}
    with pytest.raises(ValueError, match=f"origin.{field} {rule}"):
        Origin(**args)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- time


@pytest.mark.parametrize(("text", "expected"), [
    ("2026-12-15T09:00:00Z", datetime(2026, 12, 15, 9, tzinfo=UTC)),
    ("2026-12-15t09:00:00z", datetime(2026, 12, 15, 9, tzinfo=UTC)),
    ("2026-12-15T10:30:00+01:30", datetime(2026, 12, 15, 9, tzinfo=UTC)),
    ("2026-12-15 04:00:00.25-05:00", datetime(2026, 12, 15, 9, 0, 0, 250000, tzinfo=UTC)),
    ("2026-12-15T09:00:00.1234567Z", datetime(2026, 12, 15, 9, 0, 0, 123457, tzinfo=UTC)),
])
def test_rfc3339_is_read_as_utc(text: str, expected: datetime) -> None:
    got = parse_instant(text)
    assert got == expected and got.utcoffset() == timedelta(0)


@pytest.mark.parametrize(("text", "rule"), [
    ("2026-12-15T09:00:00", "must give its UTC offset"),
    ("2026-12-15", "must be an RFC 3339 date-time"),
    ("2026-12-15T09:00Z", "must be an RFC 3339 date-time"),  # seconds are required
    ("2026-13-15T09:00:00Z", "is not a valid date-time"),
    ("noon", "must be an RFC 3339 date-time"),
])
def test_rfc3339_refuses_what_names_no_instant(text: str, rule: str) -> None:
    with pytest.raises(ValueError, match=rule):
        parse_instant(text)


def test_datetimes_as_yaml_reads_them() -> None:
    aware = datetime(2026, 12, 15, 10, tzinfo=timezone(timedelta(hours=1)))
    assert parse_instant(aware) == datetime(2026, 12, 15, 9, tzinfo=UTC)
    with pytest.raises(ValueError, match="UTC offset"):
        parse_instant(datetime(2026, 12, 15, 9))
    with pytest.raises(ValueError, match="RFC 3339 date-time text"):
        parse_instant(1765789200)


def test_absolute_times_and_t_convert_both_ways() -> None:
    start = parse_instant("2026-12-15T09:00:00Z")
    for t in (0.0, 0.5, 61.25, 3600.000001, 86_400.0 * 3):
        assert seconds_since(instant_at(t, start), start) == pytest.approx(t, abs=1e-6)
    assert format_instant(instant_at(90.5, start)) == "2026-12-15T09:01:30.500000Z"
    assert format_instant(instant_at(60.0, start)) == "2026-12-15T09:01:00Z"
    assert seconds_since(parse_instant("2026-12-15T10:00:00+01:00"), start) == 0.0
    # windows written for others are widened outward, never cut
    t = 1.0000004
    assert seconds_since(instant_at(t, start, "floor"), start) <= t
    assert seconds_since(instant_at(t, start, "ceil"), start) >= t
    assert instant_at(t, start, "ceil") - instant_at(t, start, "floor") == timedelta(
        microseconds=1)
