"""``bluesky``: a BlueSky scenario (``.scn``) that flies the trajectory with BlueSky's
autopilot (docs/result-format.md, Flying a plan in BlueSky).

Every line is ``HH:MM:SS.hh>COMMAND args``, all at time zero: ``DATE`` sets the
simulation clock to the plan's first instant (``start_time`` plus its first ``t``);
``CRE`` creates the aircraft at the start with its heading, altitude and speed; one
``DEFWPT`` and ``ADDWPT`` per waypoint (with its altitude); an ``RTA`` per waypoint
(its planned time, in seconds of simulation time); ``BANK`` from the plan's
sharpest turn; ``SWTOC`` and ``SWTOD OFF`` (climb and descend along each leg, not
as early or late as possible) and ``LNAV``/``VNAV ON``.

* Waypoints: the plan's own samples, thinned by a Ramer-Douglas-Peucker pass on
  the synchronized distance (how far a sample is from where straight, constant
  speed flight between the kept neighbours puts the vehicle at the sample's time),
  so every turn, climb and change of pace larger than ``WAYPOINT_TOLERANCE`` keeps
  a waypoint. The start is where the aircraft is created, not a waypoint.
* Timing is carried by ``RTA``: BlueSky's autopilot then chooses the speed that
  reaches each waypoint at its time and corrects it as it flies (closed loop).
  Each leg's mean speed written on its waypoint (``timing="leg-speed"``, open loop)
  cannot correct what acceleration, turns and climbs cost, and arrives seconds off;
  the plan's own speed at each waypoint is worse (docs/result-format.md, Flying a
  plan in BlueSky, has the measurements). An ``RTA`` is obeyed only on legs without
  a speed constraint, so waypoints carry no speed. A wait (a slow or stopped part of
  the plan) is thus a time constraint, never a tiny speed: BlueSky reads a speed
  below 2 m/s as a Mach number.
* Speeds (``CRE``) are calibrated airspeeds in knots, at least 2 m/s: at these
  altitudes and speeds the calibrated airspeed is the equivalent airspeed, the
  true airspeed scaled by the square root of the ISA density ratio (at 500 m
  about 2.5 % below it); without wind the true airspeed is the ground speed.
* Altitudes are feet: the height above the WGS-84 ellipsoid (BlueSky's altitude
  has no geoid), so reading the flown altitude back through the same origin
  gives the plan's ``h`` again.
* ``BANK``: the bank of a coordinated turn at the plan's largest turn rate at its
  speed, ``atan(v * rate / g)``, rounded up to a whole degree, at least
  BlueSky's default 25 degrees and at most ``MAX_BANK``.
* The aircraft type: the lightest OpenAP rotorcraft of BlueSky whose envelope
  (:data:`ROTORCRAFT`: maximum speed, climb and descent rates) covers the plan's
  speeds and climb rates; :func:`scenario_text` takes another.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import UTC
from typing import Literal

import numpy as np

from ..errors import ArgumentError
from ..units import from_metres, to_metres
from .simplify import thinned
from .source import Source

NEEDS: tuple[str, ...] = ("origin", "start_time")
SIMPLIFIES = True  # takes ``simplify`` (``--tolerance``) as its waypoints' tolerance
FLOWN_BY = True  # takes ``aircraft`` (``--aircraft``), the type that flies it

#: the aircraft's BlueSky identifier
CALLSIGN = "TRAJ4D"
#: metres: the farthest a sample may be from the waypoints' straight, steady flight
WAYPOINT_TOLERANCE = 1.0
#: BlueSky reads a speed below this (m/s) as a Mach number
MIN_SPEED = 2.0
#: BlueSky's default bank limit and the largest this export writes (degrees)
DEFAULT_BANK, MAX_BANK = 25.0, 75.0
GRAVITY = 9.80665
KNOT = 1852.0 / 3600.0  # m/s


@dataclass(frozen=True, slots=True)
class Rotorcraft:
    """An OpenAP rotorcraft of BlueSky (resources/performance/OpenAP/rotor/aircraft.json):
    maximum take-off mass (kg), maximum speed, climb and descent rates (m/s)."""

    name: str
    mtow: float
    v_max: float
    climb_max: float
    descent_max: float


#: BlueSky 1.1's OpenAP rotorcraft, lightest first (tests/test_bluesky.py holds this
#: table to the installed BlueSky's file)
ROTORCRAFT: tuple[Rotorcraft, ...] = (
    Rotorcraft("MAVIC", 0.734, 18.0, 5.0, 3.0),
    Rotorcraft("PHAN4", 1.4, 20.0, 6.0, 4.0),
    Rotorcraft("M100", 3.6, 22.0, 5.0, 4.0),
    Rotorcraft("M200", 6.14, 23.0, 5.0, 3.0),
    Rotorcraft("HORSEFLY", 8.8, 22.3, 8.0, 8.0),
    Rotorcraft("MNET", 15.1, 11.0, 5.0, 5.0),
    Rotorcraft("M600", 15.1, 18.0, 5.0, 5.0),
    Rotorcraft("AMZN", 20.0, 44.0, 8.0, 8.0),
    Rotorcraft("EC35", 2835.0, 71.95, 7.62, 7.62),
)


@dataclass(frozen=True)
class Plan:
    """The plan in metres and seconds: times, points (n, 3), speeds."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray

    @classmethod
    def of(cls, src: Source) -> Plan:
        traj, units = src.trajectory, src.scenario.units
        return cls(np.asarray(traj.t, float), to_metres(np.asarray(traj.points, float), units),
                   to_metres(np.asarray(traj.v, float), units))

    @property
    def climb_rates(self) -> np.ndarray:
        dt = np.diff(self.t)
        dh = np.diff(self.p[:, 2])
        return np.where(dt > 0, dh / np.where(dt > 0, dt, 1.0), 0.0)


def waypoint_indices(plan: Plan, tolerance: float = WAYPOINT_TOLERANCE) -> list[int]:
    """The samples kept as waypoints (the first and the last always): those
    :func:`~traj4d.export.simplify.thinned` keeps, so that steady flight between
    kept neighbours stays within ``tolerance`` metres of every sample dropped."""
    return thinned(plan.t, plan.p, tolerance).tolist()


def _headings(p: np.ndarray) -> np.ndarray:
    """Each segment's heading (degrees clockwise from north), NaN without horizontal motion."""
    d = np.diff(p[:, :2], axis=0)
    out = np.degrees(np.arctan2(d[:, 0], d[:, 1])) % 360.0
    out[np.hypot(d[:, 0], d[:, 1]) <= 1e-9] = np.nan
    return out


def bank_angle(plan: Plan) -> float:
    """The bank (degrees) of a coordinated turn at the plan's largest turn rate at its
    speed, rounded up, within [DEFAULT_BANK, MAX_BANK]."""
    heading = _headings(plan.p)
    if len(heading) < 2:
        return DEFAULT_BANK
    turn = np.abs((np.diff(heading) + 180.0) % 360.0 - 180.0)
    dt = np.diff(plan.t)[1:]  # the time of the segment leaving each inner sample
    ok = np.isfinite(turn) & (dt > 0)
    if not ok.any():
        return DEFAULT_BANK
    rate = np.radians(turn[ok]) / dt[ok]
    bank = np.degrees(np.arctan(plan.v[1:-1][ok] * rate / GRAVITY))
    return float(min(MAX_BANK, max(DEFAULT_BANK, math.ceil(float(np.max(bank))))))


def default_aircraft(plan: Plan) -> Rotorcraft:
    """The lightest rotorcraft of :data:`ROTORCRAFT` whose envelope covers the plan."""
    fastest = float(np.max(plan.v))
    rates = plan.climb_rates
    climb = float(max(np.max(rates, initial=0.0), 0.0))
    descent = float(max(-np.min(rates, initial=0.0), 0.0))
    for craft in ROTORCRAFT:
        if craft.v_max >= fastest and craft.climb_max >= climb and craft.descent_max >= descent:
            return craft
    raise ArgumentError("aircraft", f"no OpenAP rotorcraft covers the plan (speed up to"
                                    f" {fastest:.1f} m/s, climb {climb:.1f}, descent"
                                    f" {descent:.1f} m/s): name a type")


def equivalent_airspeed(tas: float, altitude: float) -> float:
    """The calibrated (here: equivalent) airspeed of true airspeed ``tas`` at ``altitude``
    metres in the ISA troposphere."""
    temperature_ratio = 1.0 - 2.25577e-5 * altitude
    density_ratio = temperature_ratio ** 4.25588
    return tas * math.sqrt(density_ratio)


def _knots(tas: float, altitude: float) -> str:
    return f"{max(MIN_SPEED, equivalent_airspeed(tas, altitude)) / KNOT:.3f}"


def _feet(alt: float) -> str:
    return f"{from_metres(alt, 'ft'):.2f}"


def _clock(seconds: float) -> str:
    return f"{seconds:.2f}"


def _aircraft_name(aircraft: str | None, plan: Plan) -> str:
    if aircraft is None:
        return default_aircraft(plan).name
    name = aircraft.strip().upper()
    if not name or not name.isalnum():
        raise ArgumentError("aircraft", f"must be a BlueSky aircraft type, letters and digits"
                                        f" (got {aircraft!r})")
    return name


def _leg_speeds(plan: Plan, kept: list[int]) -> np.ndarray:
    """Each leg's mean horizontal speed (m/s): its horizontal length over its duration."""
    k = np.asarray(kept)
    d = np.diff(plan.p[k, :2], axis=0)
    dt = np.diff(plan.t[k])
    return np.hypot(d[:, 0], d[:, 1]) / np.where(dt > 0, dt, np.inf)


def scenario_lines(src: Source, *, aircraft: str | None = None,
                   tolerance: float = WAYPOINT_TOLERANCE,
                   timing: Literal["rta", "leg-speed"] = "rta") -> list[str]:
    """The scenario's commands (without their ``00:00:00.00>`` time stamps).

    ``timing="leg-speed"`` writes each leg's mean speed instead of the RTAs (on the
    waypoint the leg starts from: BlueSky's waypoint speeds are for the leg after
    it; the first leg's with ``SPD``): the alternative the module's text measures."""
    from ..geography import instant_at, to_geodetic

    if not tolerance >= 0 or not math.isfinite(tolerance):
        raise ArgumentError("tolerance", f"must be a finite number >= 0 (got {tolerance!r})")
    if timing not in ("rta", "leg-speed"):
        raise ArgumentError("timing", f"must be 'rta' or 'leg-speed' (got {timing!r})")
    plan = Plan.of(src)
    if len(plan.t) < 2:
        raise ArgumentError("trajectory", "needs at least two samples to fly")
    craft = _aircraft_name(aircraft, plan)
    lat, lon, alt = to_geodetic(plan.p[:, 0], plan.p[:, 1], plan.p[:, 2], src.origin, "m")
    start = src.start_time
    t0 = float(plan.t[0])
    heading = src.scenario.start.heading
    if heading is None:
        first = _headings(plan.p)
        moving = first[np.isfinite(first)]
        heading = float(moving[0]) if moving.size else 0.0
    when = instant_at(t0, start).astimezone(UTC)
    lines = [
        f"DATE {when.day},{when.month},{when.year},{when:%H:%M:%S}"
        f".{when.microsecond // 10_000:02d}",
        f"CRE {CALLSIGN} {craft} {lat[0]:.8f} {lon[0]:.8f} {heading % 360.0:.2f}"
        f" {_feet(alt[0])} {_knots(float(plan.v[0]), float(alt[0]))}",
        f"BANK {CALLSIGN} {bank_angle(plan):.0f}",
        f"SWTOC {CALLSIGN} OFF",
        f"SWTOD {CALLSIGN} OFF",
    ]
    kept = waypoint_indices(plan, tolerance)
    legs = _leg_speeds(plan, kept)
    if timing == "leg-speed":
        lines.append(f"SPD {CALLSIGN} {_knots(float(legs[0]), float(alt[0]))}")
    for number, k in enumerate(kept[1:], start=1):
        name = f"WP{number:03d}"
        lines.append(f"DEFWPT {name} {lat[k]:.8f} {lon[k]:.8f} FIX")
        if timing == "rta":
            lines += [f"ADDWPT {CALLSIGN} {name} {_feet(alt[k])}",
                      f"RTA {CALLSIGN} {name} {_clock(float(plan.t[k]) - t0)}"]
        else:
            after = float(legs[number]) if number < len(legs) else float(legs[-1])
            lines.append(f"ADDWPT {CALLSIGN} {name} {_feet(alt[k])}"
                         f" {_knots(after, float(alt[k]))}")
    lines += [f"LNAV {CALLSIGN} ON", f"VNAV {CALLSIGN} ON"]
    return lines


def scenario_text(src: Source, lines: list[str], *,
                  tolerance: float = WAYPOINT_TOLERANCE) -> str:
    """The ``.scn`` text of ``src``'s :func:`scenario_lines` (made with ``tolerance``),
    each at time zero."""
    head = [f"# traj4d: {src.name} ({src.kind} trajectory), waypoints within"
            f" {tolerance:g} m; simulation time 0 is t = {float(src.trajectory.t[0]):g} s"]
    return "\n".join(head + [f"00:00:00.00>{line}" for line in lines]) + "\n"


def render(src: Source) -> str:
    """The export's text: :func:`scenario_text` flown by ``src.aircraft`` (None: the
    default), the waypoints within ``src.simplify`` metres (``--tolerance``) or
    :data:`WAYPOINT_TOLERANCE`."""
    tolerance = WAYPOINT_TOLERANCE if src.simplify is None else src.simplify
    return scenario_text(src, scenario_lines(src, aircraft=src.aircraft, tolerance=tolerance),
                         tolerance=tolerance)
