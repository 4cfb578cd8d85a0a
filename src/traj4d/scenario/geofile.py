"""What the expanding obstacle entries share (``zones``, ``operational_intent``).

Such an entry names a file of geographic shapes and becomes, at load, one
:class:`~traj4d.geometry.motion.ObstacleSpec` per shape. This module holds what
both readers need: the entry (:class:`Entry`: where it sits in the scenario, its
file, the prefix of its obstacles' names, its margin), the scenario's frame and
clock (:class:`Place`), reading a JSON file with the loader's guards, and the
one-line refusal naming the entry's ``file`` field, the file and the place in it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any, NoReturn

from ..geography import Origin, parse_instant, seconds_since
from .broken import _Rule
from .limits import MAX_FILE_BYTES
from .quoting import _show, _type_name, unique_keys


@dataclass(frozen=True, slots=True)
class Place:
    """The scenario's frame and clock, and the sizes the readers bound shapes by."""

    origin: Origin
    start_time: datetime | None
    units: str
    top: float  # space.height: the highest the vehicle flies
    horizon: float  # grid.horizon: the longest a flight lasts


@dataclass(frozen=True, slots=True)
class Entry:
    """One expanding entry of ``obstacles``: ``path`` is ``obstacles[i]``, ``file`` as
    written, ``target`` where it is, ``prefix`` of its obstacles' names (the entry's
    ``name``, else ``file``), ``margin`` (its own, else ``safety.margin``)."""

    path: str
    file: str
    target: Path
    prefix: str
    margin: float

    def refuse(self, where: str, rule: str) -> NoReturn:
        """Bad input at ``where`` inside the file (``features[2].geometry``)."""
        inside = f"{where}: " if where else ""
        raise _Rule(f"{self.path}.file", f"{self.file}: {inside}{rule}")

    def name(self, label: str) -> str:
        """An obstacle's name: where it came from, ``no-fly.geojson#features[2]``."""
        return f"{self.prefix}#{label}"


def _refuse_constant(name: str) -> NoReturn:
    raise ValueError(f"{name} is not a JSON number")


def read_json(entry: Entry) -> Any:
    """The document in the entry's file (UTF-8 JSON, at most the scenario size limit)."""
    target = entry.target
    if not target.is_file():
        raise _Rule(f"{entry.path}.file", f"file not found: {target}")
    if target.stat().st_size > MAX_FILE_BYTES:
        entry.refuse("", f"file is larger than {MAX_FILE_BYTES // 2**20} MiB")
    try:
        text = target.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        entry.refuse("", "not a text file (not UTF-8)")
    except OSError as exc:
        entry.refuse("", f"cannot read file: {exc.strerror or exc}")
    try:
        return json.loads(text, object_pairs_hook=unique_keys, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        entry.refuse("", f"not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})")
    except ValueError as exc:  # a duplicate key, NaN or Infinity
        entry.refuse("", f"not valid JSON: {exc}")
    except RecursionError:
        entry.refuse("", "document is nested too deeply")


def number(entry: Entry, where: str, value: Any) -> float:
    """A finite JSON number (booleans and text are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        entry.refuse(where, f"must be a number (got {_type_name(value)})")
    try:
        out = float(value)
    except OverflowError:
        entry.refuse(where, "must be a finite number (got a number too large)")
    if not math.isfinite(out):
        entry.refuse(where, f"must be a finite number (got {_show(out)})")
    return out


def mapping(entry: Entry, where: str, value: Any, what: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        entry.refuse(where, f"must be {what} (got {_type_name(value)})")
    return value


def scenario_time(entry: Entry, where: str, value: Any, place: Place) -> float:
    """An RFC 3339 instant in the file as scenario time t (s since ``start_time``)."""
    if place.start_time is None:
        entry.refuse(where, "a time needs the scenario's start_time (the instant t = 0),"
                            " which is not given")
    try:
        return seconds_since(parse_instant(value), place.start_time)
    except ValueError as exc:
        entry.refuse(where, str(exc))


def lat_lon(entry: Entry, where: str, lat: Any, lon: Any) -> tuple[float, float]:
    """A latitude and longitude (degrees), finite and within their ranges."""
    a, b = number(entry, where, lat), number(entry, where, lon)
    if not -90.0 <= a <= 90.0:
        entry.refuse(where, f"latitude must be within [-90, 90] (got {_show(a)})")
    if not -180.0 <= b <= 180.0:
        entry.refuse(where, f"longitude must be within [-180, 180] (got {_show(b)})")
    return a, b
