"""A planned fleet exported: every planned vehicle's trajectory, each exactly as its own export.

``traj4d export fleet.json --scenario FLEET.yaml --format F --out OUT`` hands each
vehicle's result and its own scenario (the fleet's world with that vehicle's
start, goal and limits) to :func:`~traj4d.export.export_text`, so a vehicle's
text is what ``traj4d export`` of that vehicle alone writes. The shape of ``OUT``
(docs/fleet-format.md, Exports):

* ``geojson``: one FeatureCollection, one Feature per vehicle (GeoJSON's own way
  of holding many: every GeoJSON reader opens it as one layer);
* every other format: a directory holding one file per vehicle, ``<name><suffix>``
  (an F3548 operational intent, a mission, a track are one per flight: that is
  what a USS submits, an autopilot loads, a viewer opens).

Only vehicles *planned* (``ok`` or ``refine_failed``) are exported: the others
were not planned around, so their trajectory, if any, may conflict. Everything
is rendered (and each trajectory verified against its scenario) before anything
is written, so a refusal writes nothing. Whether the flights keep their
separation from one another is the caller's to check first
(:func:`traj4d.fleet.verify_fleet`, which the command line runs): this package
sits below ``fleet`` and takes plain objects.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..result import Result, Status
from ..scenario import Scenario
from ..writing import replace_text
from . import DEFAULT_TOLERANCE, ExportError, export_text

#: the file name ending of each format's per-vehicle file
SUFFIXES: dict[str, str] = {
    "csv": ".csv",
    "geojson": ".geojson",
    "kml": ".kml",
    "wpl": ".waypoints",
    "qgc": ".plan",
    "f3548": ".json",
    "bluesky": ".scn",
}
#: formats written as one document holding every vehicle; the others as a directory
COLLECTED: tuple[str, ...] = ("geojson",)
_PLANNED = (Status.OK, Status.REFINE_FAILED)


@dataclass(frozen=True)
class FleetFlight:
    """One vehicle of a fleet: its name, its result, and the scenario it was planned for."""

    name: str
    result: Result
    scenario: Scenario


@dataclass(frozen=True)
class FleetExport:
    """A fleet export rendered and not yet written: ``files`` (path -> text), the
    directory they go in (``None`` for one collected document), and the vehicles
    ``skipped`` because they were not planned (name -> status)."""

    fmt: str
    files: dict[Path, str]
    directory: Path | None
    exported: tuple[str, ...]
    skipped: dict[str, str]

    def write(self) -> None:
        """Write every file (each replaced atomically), creating the directory."""
        if self.directory is not None:
            self.directory.mkdir(exist_ok=True)
        for target, text in self.files.items():
            replace_text(target, text)


def prepare_fleet_export(flights: Sequence[FleetFlight], fmt: str,
                         out: str | os.PathLike[str], *, name: str = "",
                         tolerance: float = DEFAULT_TOLERANCE, check: bool = True,
                         simplify: float | None = None, with_obstacles: bool = False,
                         aircraft: str | None = None) -> FleetExport:
    """Render the planned ``flights`` as ``fmt`` for ``out`` (a directory, or one file
    for :data:`COLLECTED` formats), writing nothing; ``name`` is the fleet's (the
    FeatureCollection's ``name``). Raises :class:`ExportError` when no vehicle was
    planned or one fails verification, :class:`~traj4d.errors.InputError` when
    ``out`` is of the wrong kind or a directory holds a file of that format that is
    not one of this fleet's vehicles (a reader of the directory would take it for
    one), or a vehicle's name cannot be a file name. ``simplify``,
    ``with_obstacles`` and ``aircraft`` reach every vehicle's
    :func:`~traj4d.export.export_text`."""
    planned = [f for f in flights if f.result.status in _PLANNED]
    skipped = {f.name: f.result.status.value for f in flights if f.result.status not in _PLANNED}
    if not planned:
        raise ExportError(f"no vehicle of the fleet was planned, nothing to export"
                          f" ({', '.join(f'{n}: {s}' for n, s in skipped.items())})")
    # the vehicles share one world: a collected document draws its obstacles once, with
    # the first vehicle's flight (collection() puts them after every flight)
    texts = {f.name: export_text(f.result, f.scenario, fmt, tolerance=tolerance, check=check,
                                 simplify=simplify, aircraft=aircraft,
                                 with_obstacles=with_obstacles and (k == 0
                                                                    or fmt not in COLLECTED))
             for k, f in enumerate(planned)}
    target = Path(out)
    if fmt in COLLECTED:
        if target.is_dir():
            raise InputError(str(out), "--out", f"is a directory: --format {fmt} writes the"
                                                " whole fleet as one file")
        return FleetExport(fmt, {target: collection(texts, name)}, None, tuple(texts), skipped)
    if target.exists() and not target.is_dir():
        raise InputError(str(out), "--out", f"must be a directory for --format {fmt} of a"
                                            " fleet (one file per vehicle), not a file")
    files = {target / file_name(n, fmt): text for n, text in texts.items()}
    _refuse_strangers(target, fmt, set(files))
    return FleetExport(fmt, files, target, tuple(texts), skipped)


def collection(texts: dict[str, str], name: str = "") -> str:
    """The single-vehicle GeoJSON Features (``texts``: vehicle -> text) as one
    FeatureCollection, in the given order (``name``, when given, a foreign member).
    A vehicle's text exported with its obstacles is a FeatureCollection itself: its
    flight joins the others, and each obstacle Feature is written once, after them
    (the vehicles share one world)."""
    doc: dict[str, object] = {"type": "FeatureCollection"}
    if name:
        doc["name"] = name
    flights: list[object] = []
    obstacles: dict[str, object] = {}
    for text in texts.values():
        one = json.loads(text)
        if one["type"] != "FeatureCollection":
            flights.append(one)
            continue
        flights.append(one["features"][0])
        for feature in one["features"][1:]:
            obstacles.setdefault(json.dumps(feature, sort_keys=True), feature)
    doc["features"] = [*flights, *obstacles.values()]
    return json.dumps(doc, allow_nan=False) + "\n"


def file_name(vehicle: str, fmt: str) -> str:
    """``<vehicle><suffix>``; a name that is not a plain file name is refused."""
    seps = {"/", "\\", "\0", os.sep, os.altsep or "/"}
    if vehicle in ("", ".", "..") or any(c in vehicle for c in seps):
        raise InputError(f"vehicle {vehicle!r}", "name",
                         "cannot name a file in the export directory (no slashes, not '.'"
                         " or '..'): rename the vehicle")
    return vehicle + SUFFIXES[fmt]


def _refuse_strangers(directory: Path, fmt: str, ours: set[Path]) -> None:
    """Refuse a directory holding a file of the format no vehicle of this export
    writes (an older export's vehicle, say), and two vehicles whose files would be
    one on a case-blind file system."""
    folded: dict[str, Path] = {}
    for path in ours:
        other = folded.setdefault(path.name.casefold(), path)
        if other != path:
            raise InputError(str(directory), "--out", f"{other.name} and {path.name} would be"
                                                      " one file on a case-blind file system")
    if not directory.is_dir():
        return
    suffix = SUFFIXES[fmt]
    for path in sorted(directory.iterdir()):
        if path.name.endswith(suffix) and path.name.casefold() not in folded:
            raise InputError(str(directory), "--out", f"holds {path.name}, which is not a"
                                                      " vehicle of this export: a reader of the"
                                                      " directory would take it for one; remove"
                                                      " it or choose another directory")
