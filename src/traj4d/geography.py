"""Where and when a scenario is: its local east-north-up frame and its clock.

A scenario with an ``origin`` flies in the local east-north-up (ENU) frame
tangent to the WGS-84 ellipsoid at that point: x east, y north, h up, in the
scenario's units, with ``x = y = h = 0`` at the origin. :func:`to_local` and
:func:`to_geodetic` convert between that frame and latitude, longitude and
height above the ellipsoid (metres), exactly (pymap3d's geodetic2enu and
enu2geodetic, through Earth-centred coordinates), never with a flat-earth
approximation: 10 km from the origin the ground lies 7.8 m below the tangent
plane, which a flat-earth formula would put into every altitude.

A scenario with a ``start_time`` has a clock: t = 0 is that instant (UTC).
:func:`parse_instant` reads RFC 3339 (an offset is required: a time without
one names no instant), :func:`seconds_since` and :func:`instant_at` convert
between instants and t.

pymap3d is imported inside the functions: loading a scenario without an origin
never pays for it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from typing import Any

import numpy as np

from .units import from_metres, to_metres

__all__ = [
    "Origin",
    "format_instant",
    "instant_at",
    "parse_instant",
    "seconds_since",
    "to_geodetic",
    "to_local",
]


@dataclass(frozen=True, slots=True)
class Origin:
    """The point x = y = h = 0: latitude and longitude in degrees, ``alt`` in metres
    above the WGS-84 ellipsoid (not above sea level)."""

    lat: float
    lon: float
    alt: float

    def __post_init__(self) -> None:
        for name in ("lat", "lon", "alt"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"origin.{name} must be a number (got {value!r})")
            if not math.isfinite(value):
                raise ValueError(f"origin.{name} must be finite (got {value!r})")
            object.__setattr__(self, name, float(value))
        if not -90.0 <= self.lat <= 90.0:
            raise ValueError(f"origin.lat must be within [-90, 90] degrees (got {self.lat!r})")
        if not -180.0 <= self.lon <= 180.0:
            raise ValueError(f"origin.lon must be within [-180, 180] degrees (got {self.lon!r})")


def _out(values: tuple[Any, ...], scalar: bool) -> tuple[Any, ...]:
    if scalar:
        return tuple(float(v) for v in values)
    return tuple(np.asarray(v, dtype=float) for v in values)


def _is_scalar(*values: Any) -> bool:
    return all(np.ndim(v) == 0 for v in values)


def to_local(lat: Any, lon: Any, alt: Any, origin: Origin,
             units: str = "m") -> tuple[Any, Any, Any]:
    """Latitude, longitude (degrees) and height above the ellipsoid (metres) -> x, y, h
    of the ENU frame at ``origin``, in ``units``. Numbers or arrays (broadcast)."""
    import pymap3d

    scalar = _is_scalar(lat, lon, alt)
    e, n, u = pymap3d.geodetic2enu(
        np.asarray(lat, float), np.asarray(lon, float), np.asarray(alt, float),
        origin.lat, origin.lon, origin.alt,
    )
    return _out(tuple(from_metres(np.asarray(c, float), units) for c in (e, n, u)), scalar)


def to_geodetic(x: Any, y: Any, h: Any, origin: Origin,
                units: str = "m") -> tuple[Any, Any, Any]:
    """x, y, h of the ENU frame at ``origin`` (in ``units``) -> latitude, longitude
    (degrees) and height above the ellipsoid (metres). Numbers or arrays (broadcast)."""
    import pymap3d

    scalar = _is_scalar(x, y, h)
    e, n, u = (to_metres(np.asarray(c, float), units) for c in (x, y, h))
    lat, lon, alt = pymap3d.enu2geodetic(e, n, u, origin.lat, origin.lon, origin.alt)
    return _out((lat, lon, alt), scalar)


# --------------------------------------------------------------------------- time

#: RFC 3339 date-time (section 5.6): full date, "T" (or a blank), full time with
#: seconds, an optional fraction, and the offset, which RFC 3339 requires.
_RFC3339 = re.compile(
    r"(?P<date>\d{4}-\d{2}-\d{2})[Tt ](?P<time>\d{2}:\d{2}:\d{2})(?P<fraction>\.\d+)?"
    r"(?P<offset>[Zz]|[+-]\d{2}:\d{2})?"
)


def parse_instant(value: Any) -> datetime:
    """An RFC 3339 date-time (text, or a timezone-aware ``datetime`` as YAML reads an
    unquoted one) as an aware ``datetime`` in UTC. Raises ``ValueError`` whose text is
    the rule broken: a time without an offset names no instant and is refused."""
    if isinstance(value, datetime):
        if value.tzinfo is None or value.utcoffset() is None:
            raise ValueError("must give its UTC offset (e.g. 2026-12-15T09:00:00Z):"
                             " a time without one names no instant")
        return value.astimezone(UTC)
    if not isinstance(value, str):
        raise ValueError(f"must be an RFC 3339 date-time text (got {type(value).__name__})")
    m = _RFC3339.fullmatch(value.strip())
    if m is None:
        raise ValueError(f"must be an RFC 3339 date-time such as 2026-12-15T09:00:00Z"
                         f" (got {value!r})")
    if m["offset"] is None:
        raise ValueError(f"must give its UTC offset, e.g. {m['date']}T{m['time']}Z"
                         f" (got {value!r}): a time without one names no instant")
    offset = "+00:00" if m["offset"] in "Zz" else m["offset"]
    micro = round(float(m["fraction"]) * 1e6) if m["fraction"] else 0
    try:
        base = datetime.fromisoformat(f"{m['date']}T{m['time']}{offset}")
    except ValueError as exc:
        raise ValueError(f"is not a valid date-time ({exc}) (got {value!r})") from None
    return (base + timedelta(microseconds=micro)).astimezone(UTC)


def seconds_since(instant: datetime, start: datetime) -> float:
    """The scenario time t (seconds) of ``instant``, for a clock started at ``start``."""
    return (parse_instant(instant) - parse_instant(start)).total_seconds()


def instant_at(t: float, start: datetime, rounding: str = "nearest") -> datetime:
    """The instant (UTC, to the microsecond) of scenario time ``t`` (seconds).

    ``rounding`` is ``nearest``, ``floor`` or ``ceil`` to the microsecond: a time
    window written for others (an F3548 volume) is widened outward, never cut.
    """
    if not math.isfinite(t):
        raise ValueError(f"t must be finite (got {t!r})")
    scaled = t * 1e6
    if rounding == "floor":
        micro = math.floor(scaled)
    elif rounding == "ceil":
        micro = math.ceil(scaled)
    elif rounding == "nearest":
        micro = round(scaled)
    else:
        raise ValueError(f"rounding must be nearest, floor or ceil (got {rounding!r})")
    return parse_instant(start) + timedelta(microseconds=micro)


def format_instant(instant: datetime) -> str:
    """RFC 3339 in UTC with a ``Z``: seconds, and microseconds when there are any."""
    utc = parse_instant(instant)
    text = utc.strftime("%Y-%m-%dT%H:%M:%S")
    if utc.microsecond:
        text += f".{utc.microsecond:06d}"
    return text + "Z"
