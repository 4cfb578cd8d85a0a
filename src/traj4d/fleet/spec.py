"""A fleet file: many vehicles over one world, and the separation they keep (docs/fleet-format.md).

A fleet is a ``world`` (a scenario, built-in name or path: its units, obstacles,
margins, origin, clock, cost, search settings, default vehicle and grid spacing
serve every vehicle), a ``separation`` (two vehicles lose it at an instant when
their horizontal distance is below ``lateral`` and their vertical distance below
``vertical``, the aviation rule) and ``vehicles``, each with a ``name``, a
``start`` state (its ``t`` the departure time on the world's clock), a ``goal``,
an optional ``priority`` (higher is planned earlier; ties in file order), and
optional ``vehicle`` limits (each key replaces the world's), ``space`` and
``grid``. Without them a vehicle flies the paper's rectangle along its own
start-goal line: as long as that line, as wide and high as the world's, with the
world's cell sizes, time step and horizon.

Each vehicle's part is validated as a scenario of its own (every rule of the
scenario format, the message naming the vehicle and the field), then flown in
the world's obstacles, which are built once for the whole fleet.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import FleetError, ScenarioError
from ..scenario import Scenario, load_scenario
from ..scenario.files import read_document, read_fleet_document

FORMAT = 1
#: the world's top-level keys a vehicle's own scenario takes (all but the obstacles)
_FLIGHT_KEYS = ("format", "units", "origin", "start_time", "vehicle", "start", "goal", "space",
                "grid", "cost", "search", "safety")
_VEHICLE_KEYS = ("name", "start", "goal", "priority", "vehicle", "space", "grid")
_TOP_KEYS = ("format", "name", "world", "separation", "vehicles")


@dataclass(frozen=True)
class FleetVehicle:
    """One vehicle of a fleet: its name, its priority, and its flight in the world."""

    name: str
    priority: float
    index: int  # its place in the file
    scenario: Scenario


@dataclass(frozen=True)
class Fleet:
    """A validated fleet: its world, the separation, its vehicles in file order."""

    name: str
    source: str
    world: Scenario
    lateral: float
    vertical: float
    vehicles: tuple[FleetVehicle, ...]

    @property
    def order(self) -> tuple[FleetVehicle, ...]:
        """The vehicles in planning order: higher priority first, ties in file order."""
        return tuple(sorted(self.vehicles, key=lambda v: (-v.priority, v.index)))

    @property
    def input_files(self) -> tuple[str, ...]:
        """Every file the fleet was read from (which no output may replace)."""
        files = [self.source, self.world.source, *self.world.input_files]
        return tuple(f for f in files if not f.startswith("<"))


def load_fleet(fleet: str | os.PathLike[str] | Mapping[str, Any], /, *,
               source: str | None = None) -> Fleet:
    """Read and validate a fleet (a file, a built-in fleet's name such as
    ``city-deliveries``, or a parsed mapping); any broken rule raises one
    :class:`~traj4d.errors.FleetError` naming the file, the vehicle and the field."""
    if isinstance(fleet, Mapping):
        doc, file, default_name, folder = fleet, source or "<dict>", "fleet", Path.cwd()
    else:
        try:
            doc, file, default_name, folder = read_fleet_document(fleet, source=source)
        except ScenarioError as exc:
            raise FleetError(exc.file, exc.field, exc.rule) from None
    return _Reader(file, folder).fleet(doc, default_name)


class _Reader:
    def __init__(self, file: str, folder: Path) -> None:
        self.file = file
        self.folder = folder

    def fail(self, field: str, rule: str) -> FleetError:
        return FleetError(self.file, field, rule)

    def mapping(self, value: Any, field: str) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(field, f"must be a mapping (got {_kind(value)})")
        return value

    def known(self, d: Mapping[str, Any], keys: tuple[str, ...], prefix: str) -> None:
        for key in d:
            if key not in keys:
                raise self.fail(f"{prefix}{key}", f"unknown key (known: {', '.join(keys)})")

    def positive(self, d: Mapping[str, Any], key: str, prefix: str) -> float:
        if key not in d:
            raise self.fail(prefix + key, "is required")
        value = d[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and value > 0):
            raise self.fail(prefix + key, f"must be a finite number > 0 (got {value!r})")
        return float(value)

    def fleet(self, doc: Any, default_name: str) -> Fleet:
        doc = self.mapping(doc, "")
        self.known(doc, _TOP_KEYS, "")
        if doc.get("format") != FORMAT or isinstance(doc.get("format"), bool):
            raise self.fail("format", f"must be {FORMAT} (got {doc.get('format')!r})")
        name = doc.get("name", default_name)
        if not isinstance(name, str) or not name.strip():
            raise self.fail("name", f"must be a non-empty string (got {name!r})")
        world_ref = doc.get("world")
        if not isinstance(world_ref, str) or not world_ref.strip():
            raise self.fail("world", "is required: a built-in scenario's name or a scenario"
                                     " file (relative to the fleet file)")
        world_path = world_ref
        if not _is_name(world_ref):
            world_path = str(Path(world_ref) if Path(world_ref).is_absolute()
                             else self.folder / world_ref)
        try:
            world_doc, world_label, _, world_folder = read_document(world_path)
            world = load_scenario(world_path)
        except ScenarioError as exc:
            raise self.fail("world", str(exc)) from None
        sep = self.mapping(doc.get("separation"), "separation")
        self.known(sep, ("lateral", "vertical"), "separation.")
        lateral = self.positive(sep, "lateral", "separation.")
        vertical = self.positive(sep, "vertical", "separation.")
        entries = doc.get("vehicles")
        if not isinstance(entries, list) or not entries:
            raise self.fail("vehicles", "must be a non-empty list of vehicles")
        _ = world.world  # built once, shared by every vehicle's scenario
        vehicles = []
        names: set[str] = set()
        for i, entry in enumerate(entries):
            vehicles.append(self.vehicle(i, entry, world, world_doc, world_folder, names))
        return Fleet(name=name, source=self.file, world=world, lateral=lateral,
                     vertical=vertical, vehicles=tuple(vehicles))

    def vehicle(self, i: int, entry: Any, world: Scenario, world_doc: Mapping[str, Any],
                folder: Path, names: set[str]) -> FleetVehicle:
        where = f"vehicles[{i}]"
        entry = self.mapping(entry, where)
        name = entry.get("name")
        if not isinstance(name, str) or not name.strip():
            raise self.fail(f"{where}.name", f"is required: a non-empty string (got {name!r})")
        if name in names:
            raise self.fail(f"{where}.name", f"must be unique ({name!r} repeats)")
        names.add(name)
        where = f"{where} ({name})"
        self.known(entry, _VEHICLE_KEYS, f"{where}.")
        for key in ("start", "goal"):
            if key not in entry:
                raise self.fail(f"{where}.{key}", "is required")
        priority = entry.get("priority", 0)
        if isinstance(priority, bool) or not isinstance(priority, int | float) or not (
                math.isfinite(priority)):
            raise self.fail(f"{where}.priority", f"must be a finite number (got {priority!r})")
        flight = {k: world_doc[k] for k in _FLIGHT_KEYS if k in world_doc}
        flight["name"] = name
        flight["start"], flight["goal"] = entry["start"], entry["goal"]
        if "vehicle" in entry:
            own = self.mapping(entry["vehicle"], f"{where}.vehicle")
            base = world_doc.get("vehicle")
            flight["vehicle"] = {**(base if isinstance(base, Mapping) else {}), **own}
        flight["space"], flight["grid"] = self.frame(entry, world, where)
        try:
            own_scenario = load_scenario(flight, source=self.file, base_dir=folder)
        except ScenarioError as exc:
            raise self.fail(f"{where}.{exc.field}" if exc.field else where, exc.rule) from None
        if own_scenario.grid.horizon > world.grid.horizon:
            raise self.fail(f"{where}.grid.horizon", f"must be at most the world's horizon"
                                                     f" ({world.grid.horizon:g} s): the world's"
                                                     " obstacles are defined until then")
        return FleetVehicle(name=name, priority=float(priority), index=i,
                            scenario=world.with_flight(own_scenario, name))

    def frame(self, entry: Mapping[str, Any], world: Scenario, where: str
              ) -> tuple[Any, Any]:
        """The vehicle's own ``space`` and ``grid``, or the paper's rectangle along its
        start-goal line at the world's width, height and cell sizes."""
        space, grid = entry.get("space"), entry.get("grid")
        if space is not None and grid is not None:
            return space, grid
        start, goal = entry["start"], entry["goal"]
        try:
            dx = float(goal["x"]) - float(start["x"])
            dy = float(goal["y"]) - float(start["y"])
        except (TypeError, KeyError, ValueError):
            return space if space is not None else {}, grid if grid is not None else {}
        length = math.hypot(dx, dy)
        ws, wg = world.space, world.grid
        if space is None:
            if not length > 0:
                raise self.fail(f"{where}.goal", "must be apart from the start horizontally"
                                                 " (or give the vehicle's space and grid)")
            space = {"length": length, "width": ws.width, "height": ws.height}
        if grid is None:
            cell = ws.length / wg.nx
            own_length = float(space.get("length", length)) if isinstance(space, Mapping) \
                else length
            grid = {"nx": max(1, round(own_length / cell)), "ny": wg.ny, "nh": wg.nh,
                    "nt": wg.nt, "horizon": wg.horizon, "depth": wg.depth}
        return space, grid


def _is_name(text: str) -> bool:
    return os.sep not in text and Path(text).suffix == ""


def _kind(value: Any) -> str:
    return "null" if value is None else type(value).__name__
