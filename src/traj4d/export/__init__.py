"""Exports: the trajectory to fly, written for other programs (docs/result-format.md, Exports).

``traj4d export RESULT --scenario S --format F --out FILE`` and its Python form
:func:`export_result` write the result's best trajectory (the refined one when
there is one and it is preferred, else the coarse one: ``Result.best``) as one of
:data:`FORMATS`, one module each (``to_<format>.py``, a ``render(Source) -> str``
and the scenario fields it ``NEEDS``):

* ``csv``: t, x, y, h, v (+ lat, lon, alt with an origin; + time with a start_time)
* ``geojson``: a LineString Feature (lon, lat, alt) with per-position times
* ``kml``: a gx:Track with one timestamp per sample (fastkml)
* ``wpl``: MAVLink's ``QGC WPL 110`` mission text
* ``qgc``: a QGroundControl ``.plan`` mission
* ``f3548``: an ASTM F3548-21 operational intent whose volumes contain the flight

The tracks (csv, geojson, kml) and the volumes use dense samples
(:mod:`.samples`: a reader's straight lines and linear time stay within
``tolerance`` metres of the flight); the missions use the trajectory's corners.
The trajectory is verified against the scenario first (:func:`traj4d.verify`):
nothing that breaks a promise of status ``ok`` is exported.

Two options reach the formats that declare them: ``simplify`` (metres; a module
with ``SIMPLIFIES``: wpl, qgc, kml, geojson) thins the points written so that a
reader's straight lines, linear in time, stay that close to the flight
(:mod:`.simplify`); ``with_obstacles`` (a module with ``DRAWS_OBSTACLES``: kml,
geojson) adds the scenario's obstacles' footprints (:mod:`.obstacles`).
"""

from __future__ import annotations

import importlib
import os
from typing import Any, Literal

from ..errors import ArgumentError, InputError, Traj4dError
from ..result import Result
from ..scenario import Scenario
from ..writing import replace_text
from .samples import DEFAULT_TOLERANCE, TrackSamples, dense_samples
from .source import Source

__all__ = [
    "DEFAULT_TOLERANCE",
    "FORMATS",
    "ExportError",
    "Source",
    "TrackSamples",
    "dense_samples",
    "export_result",
    "export_text",
    "format_needs",
]

#: format name -> what it is, for ``--help`` and messages
FORMATS: dict[str, str] = {
    "csv": "t, x, y, h, v (+ lat, lon, alt; + time) per sample",
    "geojson": "a GeoJSON LineString Feature with times",
    "kml": "a KML gx:Track with a timestamp per sample",
    "wpl": "a MAVLink QGC WPL 110 mission",
    "qgc": "a QGroundControl .plan mission",
    "f3548": "an ASTM F3548-21 operational intent (Volume4Ds)",
    "bluesky": "a BlueSky scenario (.scn) flying it with BlueSky's autopilot",
}

_WHY = {
    "origin": "latitudes and longitudes need the local frame's origin"
              " (origin: {lat, lon, alt})",
    "start_time": "absolute times need the instant t = 0 (start_time: RFC 3339)",
}


class ExportError(Traj4dError):
    """The result holds nothing that may be exported (no trajectory, or one that fails
    verification against the scenario)."""


def _module(fmt: str) -> Any:
    if fmt not in FORMATS:
        raise ArgumentError("format", f"must be one of {', '.join(FORMATS)} (got {fmt!r})")
    return importlib.import_module(f".to_{fmt}", __name__)


def format_needs(fmt: str) -> tuple[str, ...]:
    """The scenario fields format ``fmt`` needs (``origin``, ``start_time``)."""
    return tuple(_module(fmt).NEEDS)


def _check_needs(fmt: str, scenario: Scenario) -> None:
    for field in format_needs(fmt):
        if getattr(scenario, field) is None:
            raise InputError(scenario.source, field,
                             f"is required by --format {fmt}: {_WHY[field]}")


def _trajectory(result: Result, scenario: Scenario, check: bool) -> tuple[Any, str]:
    best = result.best
    if best.is_empty:
        raise ExportError(f"result for {result.scenario!r} holds no trajectory to export"
                          f" (status {result.status})")
    kind: Literal["coarse", "refined"] = "coarse" if best is result.coarse else "refined"
    if check:
        from ..verification import verify

        found = verify(scenario, best, kind=kind).violations
        if found:
            raise ExportError(f"the {kind} trajectory fails verification against scenario"
                              f" {scenario.name!r}, not exported: {found[0].message}")
    return best, kind


def _check_options(fmt: str, module: Any, simplify: float | None,
                   with_obstacles: bool, aircraft: str | None = None) -> None:
    if aircraft is not None and not getattr(module, "FLOWN_BY", False):
        raise ArgumentError("aircraft", f"applies to {', '.join(_formats('FLOWN_BY'))} only,"
                                        f" not --format {fmt}")
    if simplify is not None:
        if not getattr(module, "SIMPLIFIES", False):
            raise ArgumentError("simplify", f"applies to {', '.join(_formats('SIMPLIFIES'))}"
                                            f" only, not --format {fmt}")
        if isinstance(simplify, bool) or not simplify >= 0 or simplify == float("inf"):
            raise ArgumentError("simplify", f"must be a finite number >= 0 (metres; got"
                                            f" {simplify!r})")
    if with_obstacles and not getattr(module, "DRAWS_OBSTACLES", False):
        raise ArgumentError("with_obstacles", f"applies to"
                                              f" {', '.join(_formats('DRAWS_OBSTACLES'))} only,"
                                              f" not --format {fmt}")


def _formats(flag: str) -> list[str]:
    return [f for f in FORMATS if getattr(_module(f), flag, False)]


def export_text(result: Result, scenario: Scenario, fmt: str, *,
                tolerance: float = DEFAULT_TOLERANCE, check: bool = True,
                simplify: float | None = None, with_obstacles: bool = False,
                aircraft: str | None = None) -> str:
    """The text of ``result``'s best trajectory written as ``fmt`` (one of :data:`FORMATS`).

    ``tolerance`` (metres) bounds how far a reader's straight lines and linear time
    between the dense samples stray from the flight. ``check`` verifies the
    trajectory against ``scenario`` first. ``simplify`` (metres; wpl, qgc, kml,
    geojson) drops the points a reader can do without: its straight lines, linear
    in time, then stay within ``simplify`` plus ``tolerance`` of the flight at every
    instant (None: every point). ``with_obstacles`` (kml, geojson) adds the
    obstacles' footprints. ``aircraft`` (bluesky) is the aircraft type that flies it
    (None: the format's default). Raises :class:`~traj4d.errors.InputError` when the
    scenario lacks a field the format needs, :class:`ExportError` when there is
    nothing to export, ``ArgumentError`` for an unknown format or an option the
    format does not take."""
    source = export_source(result, scenario, fmt, tolerance=tolerance, check=check,
                           simplify=simplify, with_obstacles=with_obstacles,
                           aircraft=aircraft)
    return str(_module(fmt).render(source))


def export_source(result: Result, scenario: Scenario, fmt: str, *,
                  tolerance: float = DEFAULT_TOLERANCE, check: bool = True,
                  simplify: float | None = None, with_obstacles: bool = False,
                  aircraft: str | None = None) -> Source:
    """What :func:`export_text` renders as ``fmt``, every check of it done (the same
    arguments and errors): for a caller that renders it its own way (``simulate``)."""
    module = _module(fmt)
    if not tolerance > 0 or tolerance == float("inf"):
        raise ArgumentError("tolerance", f"must be a finite number > 0 (got {tolerance!r})")
    _check_options(fmt, module, simplify, with_obstacles, aircraft)
    _check_needs(fmt, scenario)
    trajectory, kind = _trajectory(result, scenario, check)
    return Source(scenario, trajectory, kind, tolerance, simplify=simplify,
                  with_obstacles=with_obstacles, aircraft=aircraft)


def export_result(result: Result, scenario: Scenario, fmt: str,
                  path: str | os.PathLike[str], *, tolerance: float = DEFAULT_TOLERANCE,
                  check: bool = True, simplify: float | None = None,
                  with_obstacles: bool = False, aircraft: str | None = None) -> None:
    """Write :func:`export_text` to ``path`` (replaced atomically)."""
    replace_text(path, export_text(result, scenario, fmt, tolerance=tolerance, check=check,
                                   simplify=simplify, with_obstacles=with_obstacles,
                                   aircraft=aircraft))
