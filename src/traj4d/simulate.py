"""Flying a plan in BlueSky: the ``bluesky`` export flown headless by BlueSky's autopilot,
its track recorded (``traj4d simulate``; docs/result-format.md, Flying a plan in BlueSky).

The scenario's commands (:mod:`traj4d.export.to_bluesky`) are stacked into a detached
BlueSky simulation (no network, no window), which is stepped at a fixed ``dt`` until
the aircraft has passed its last waypoint (BlueSky then switches its LNAV off) or
``time_limit`` seconds of simulated time. Every step's latitude, longitude and
altitude go back through the scenario's origin (:mod:`traj4d.geography`) to its
``x, y, h``, with the ground speed as ``v``, on the scenario's clock (simulation
time 0 is the plan's first instant). BlueSky's chatter on stdout is kept off the
caller's stdout. BlueSky is one simulation per process, so each flight gets a
process of its own (started afresh: the same plan always flies the same track).
"""

from __future__ import annotations

import contextlib
import io
import multiprocessing
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .errors import ArgumentError, Traj4dError
from .export import export_source
from .export.to_bluesky import CALLSIGN, WAYPOINT_TOLERANCE, scenario_lines, scenario_text
from .export.to_csv import csv_text
from .geography import to_local
from .result import Result
from .scenario import Scenario
from .units import from_metres
from .writing import replace_text

__all__ = ["DEFAULT_DT", "BlueSkyMissing", "FlownTrack", "SimulationError", "SimulationRefused",
           "fly_in_bluesky", "track_csv", "write_track"]

#: seconds of simulated time per recorded step (BlueSky's own step is 0.05 s)
DEFAULT_DT = 0.5
#: the flight may take this much longer than the plan before it is given up (seconds)
EXTRA_TIME = 120.0


class SimulationError(Traj4dError):
    """BlueSky refused the scenario, or cannot run it (:class:`SimulationRefused`)."""


class SimulationRefused(SimulationError):
    """What was asked cannot be simulated here: BlueSky is missing
    (:class:`BlueSkyMissing`), or has no model of the aircraft type named."""


class BlueSkyMissing(SimulationRefused):
    """bluesky-simulator is not installed (the ``sim`` extra)."""


@dataclass(frozen=True)
class FlownTrack:
    """What BlueSky flew: times (s, scenario clock), ``x, y, h`` (scenario units), ground
    speed ``v`` (units/s), latitude, longitude (degrees), altitude (metres above the
    ellipsoid); ``arrived``: it passed its last waypoint within the time limit."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    v: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    alt: np.ndarray
    arrived: bool
    aircraft: str

    def __len__(self) -> int:
        return int(self.t.shape[0])


def _bluesky_installed() -> None:
    import importlib.util

    try:
        found = importlib.util.find_spec("bluesky") is not None
    except (ImportError, ValueError):  # a module set to None, a broken package
        found = False
    if not found:
        raise BlueSkyMissing("BlueSky is not installed: pip install 'traj4d[sim]'"
                             " (bluesky-simulator)")


def _check_loaded(bs: Any, lines: list[str]) -> None:
    """The aircraft exists with every waypoint and time of the scenario (BlueSky only
    prints what it refuses)."""
    if CALLSIGN not in bs.traf.id:
        raise SimulationError(f"BlueSky did not create aircraft {CALLSIGN}")
    craft = lines[1].split()[2]
    coeff = bs.traf.perf.coeff
    if craft not in coeff.actypes_rotor and craft.lower() not in coeff.actypes_fixwing:
        raise SimulationRefused(f"aircraft: BlueSky's OpenAP models have no type {craft!r}"
                              " (BlueSky would fly a B744 instead)")
    route = bs.traf.ap.route[bs.traf.id.index(CALLSIGN)]
    wanted = [ln.split()[2] for ln in lines if ln.startswith("ADDWPT ")]
    if list(route.wpname) != wanted:
        raise SimulationError(f"BlueSky's route has {len(route.wpname)} waypoints, the"
                              f" scenario {len(wanted)}")
    timed = sum(1 for ln in lines if ln.startswith("RTA "))
    if sum(1 for rta in route.wprta if rta > -99.0) != timed:
        raise SimulationError("BlueSky did not take every RTA of the scenario")


def _sample(bs: Any, i: int) -> tuple[float, float, float, float, float]:
    traf = bs.traf
    return (float(bs.sim.simt), float(traf.lat[i]), float(traf.lon[i]), float(traf.alt[i]),
            float(traf.gs[i]))


def _fly(lines: list[str], dt: float, limit: float
         ) -> tuple[list[tuple[float, float, float, float, float]], bool]:
    """In a process of its own: BlueSky started (its files in a temporary directory),
    the commands stacked, the simulation stepped; the samples ``(simt, lat, lon, alt,
    gs)`` and whether the aircraft passed its last waypoint."""
    import bluesky as bs

    with tempfile.TemporaryDirectory(prefix="traj4d-bluesky-") as workdir, \
            contextlib.redirect_stdout(io.StringIO()):
        bs.init(mode="sim", detached=True, workdir=workdir)
        for line in lines:
            bs.stack.stack(line)
        bs.sim.step()
        _check_loaded(bs, lines)
        i = bs.traf.id.index(CALLSIGN)
        rows = [_sample(bs, i)]
        guided, arrived = False, False
        while not arrived and bs.sim.simt < limit - 1e-9:
            target = min(limit, rows[-1][0] + dt)
            while bs.sim.simt < target - 1e-9:
                bs.sim.step()
                guided = guided or bool(bs.traf.swlnav[i])
                if guided and not bs.traf.swlnav[i]:  # it passed its last waypoint
                    arrived = True
                    break
            rows.append(_sample(bs, i))
    return rows, arrived


def fly_in_bluesky(result: Result, scenario: Scenario, *, aircraft: str | None = None,
                   dt: float = DEFAULT_DT, time_limit: float | None = None,
                   scenario_out: str | os.PathLike[str] | None = None,
                   timing: Literal["rta", "leg-speed"] = "rta",
                   tolerance: float = WAYPOINT_TOLERANCE) -> FlownTrack:
    """Fly ``result``'s best trajectory (verified first, as every export) in BlueSky.

    Each flight runs in a fresh process: BlueSky's simulation is global to a
    process and its reset does not restore everything, so a second flight in the
    same process would not fly as the first. The last sample is the step at which
    the aircraft passed its last waypoint. ``scenario_out``: also write the scenario
    flown there; ``timing`` and the waypoints' ``tolerance`` (metres): see
    :func:`traj4d.export.to_bluesky.scenario_lines`. ``time_limit``: seconds of
    simulated flight (default: the plan's duration plus :data:`EXTRA_TIME`). Raises
    :class:`SimulationRefused` when BlueSky is missing or has no such aircraft,
    :class:`SimulationError` when it refuses the scenario, the export's errors
    otherwise."""
    if not dt > 0 or not np.isfinite(dt):
        raise ArgumentError("dt", f"must be a finite number of seconds > 0 (got {dt!r})")
    src = export_source(result, scenario, "bluesky", aircraft=aircraft)
    best = src.trajectory
    lines = scenario_lines(src, aircraft=aircraft, timing=timing, tolerance=tolerance)
    craft = lines[1].split()[2]
    t0 = float(best.t[0])
    limit = float(best.duration) + EXTRA_TIME if time_limit is None else float(time_limit)
    if not limit > 0 or not np.isfinite(limit):
        raise ArgumentError("time_limit", f"must be a finite number of seconds > 0"
                                          f" (got {time_limit!r})")
    _bluesky_installed()
    if scenario_out is not None:
        replace_text(scenario_out, scenario_text(src, lines, tolerance=tolerance))
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=spawn) as pool:
        rows, arrived = pool.submit(_fly, lines, float(dt), limit).result()
    t, lat, lon, alt, gs = (np.array(c, float) for c in zip(*rows, strict=True))
    units = scenario.units
    x, y, h = to_local(lat, lon, alt, src.origin, units)
    return FlownTrack(t + t0, x, y, h, from_metres(gs, units), lat, lon, alt, arrived, craft)


def track_csv(track: FlownTrack, scenario: Scenario) -> str:
    """The track in the ``csv`` export's columns: ``t,x,y,h,v,lat,lon,alt`` (and ``time``
    with a start_time); floats as Python ``repr``."""
    return csv_text({"t": track.t, "x": track.x, "y": track.y, "h": track.h, "v": track.v,
                     "lat": track.lat, "lon": track.lon, "alt": track.alt},
                    scenario.start_time)


def write_track(track: FlownTrack, scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """:func:`track_csv` to ``path`` (replaced atomically)."""
    replace_text(path, track_csv(track, scenario))
