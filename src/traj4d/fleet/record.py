"""The fleet result file (docs/fleet-format.md): every vehicle's result, the order they
were planned in, and the closest approach of every pair."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import FleetError, ResultFormatError
from ..geometry.traffic import PairApproach, Separation, pairwise_approaches
from ..io import result_from_json, result_to_json
from ..result import Result, Status
from ..writing import replace_text
from .plan import FleetResult, flown

FORMAT = 1
PAIR_KEYS = ("a", "b", "time", "horizontal", "vertical", "ratio", "loss_of_separation")


@dataclass(frozen=True)
class FleetRecord:
    """A fleet result as read from its file: what ``traj4d verify`` checks."""

    fleet: str
    world: str
    status: Status
    message: str
    lateral: float
    vertical: float
    order: tuple[str, ...]
    results: dict[str, Result]
    pairs: tuple[dict[str, Any], ...]


def pair_table(names: list[str], trajectories: list[Any], separation: Separation
               ) -> list[dict[str, Any]]:
    """The closest approach of every pair of flights whose times overlap (exact)."""
    rows = []
    for i, j, ap in pairwise_approaches(trajectories, separation, hold_start=False,
                                        hold_end=False):
        rows.append(_pair_row(names[i], names[j], ap))
    return rows


def _pair_row(a: str, b: str, ap: PairApproach) -> dict[str, Any]:
    return {"a": a, "b": b, "time": ap.time, "horizontal": ap.horizontal,
            "vertical": ap.vertical, "ratio": ap.ratio, "loss_of_separation": bool(ap.lost)}


def fleet_to_json(result: FleetResult) -> dict[str, Any]:
    """The fleet result as the JSON document of docs/fleet-format.md."""
    fleet = result.fleet
    planned = [n for n in result.order if n in result.planned]
    trajectories = [flown(result.results[n]) for n in planned]
    separation = Separation(lateral=fleet.lateral, vertical=fleet.vertical)
    pairs = pair_table(planned, trajectories, separation)
    failed = [n for n in result.results if n not in result.planned]
    lost = [p for p in pairs if p["loss_of_separation"]]
    if lost:  # never written as good: the planner's own check failed, a bug
        status, message = Status.ERROR, (f"internal error (a bug in traj4d, please report it):"
                                         f" {lost[0]['a']} and {lost[0]['b']} lose separation")
    elif failed:
        status = result.status
        message = (f"{len(failed)} of {len(result.results)} vehicles not planned: "
                   + "; ".join(f"{n}: {result.results[n].status.value}"
                               f" ({result.results[n].message})" for n in failed))
    else:
        status, message = Status.OK, ""
    return {
        "format": FORMAT,
        "fleet": fleet.name,
        "world": fleet.world.name,
        "status": status.value,
        "message": message,
        "separation": {"lateral": fleet.lateral, "vertical": fleet.vertical},
        "order": list(result.order),
        "rounds": result.rounds,
        "seconds": result.seconds,
        "vehicles": [{"name": n, "result": result_to_json(r)}
                     for n, r in result.results.items()],
        "pairs": pairs,
    }


def write_fleet(result: FleetResult, path: str | os.PathLike[str]) -> dict[str, Any]:
    """Write the fleet result to ``path`` (atomically); the document written."""
    doc = fleet_to_json(result)
    replace_text(path, json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return doc


def read_fleet_result(path: str | os.PathLike[str]) -> FleetRecord:
    """Read and validate a fleet result file; one :class:`FleetError` on any problem."""
    file = str(path)
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise FleetError(file, "", f"cannot read: {exc}") from None
    except (json.JSONDecodeError, ValueError, RecursionError) as exc:
        raise FleetError(file, "", f"not valid JSON ({exc})") from None
    return fleet_from_json(doc, file)


def is_fleet_document(doc: Any) -> bool:
    """Whether a parsed JSON document is a fleet result (not a single result)."""
    return isinstance(doc, dict) and "vehicles" in doc and "fleet" in doc


def fleet_from_json(doc: Any, file: str = "<fleet result>") -> FleetRecord:
    def fail(field: str, rule: str) -> FleetError:
        return FleetError(file, field, rule)

    if not isinstance(doc, dict):
        raise fail("", "top level must be an object")
    if doc.get("format") != FORMAT:
        raise fail("format", f"must be {FORMAT} (got {doc.get('format')!r})")
    for key in ("fleet", "world", "status", "message"):
        if not isinstance(doc.get(key), str):
            raise fail(key, "must be a string")
    try:
        status = Status(doc["status"])
    except ValueError:
        raise fail("status", f"must be a status (got {doc['status']!r})") from None
    sep = doc.get("separation")
    if not isinstance(sep, dict):
        raise fail("separation", "must be an object")
    values = []
    for key in ("lateral", "vertical"):
        v = sep.get(key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not (
                math.isfinite(v) and v > 0):
            raise fail(f"separation.{key}", f"must be a number > 0 (got {v!r})")
        values.append(float(v))
    vehicles = doc.get("vehicles")
    if not isinstance(vehicles, list):
        raise fail("vehicles", "must be an array")
    results: dict[str, Result] = {}
    for i, entry in enumerate(vehicles):
        if not isinstance(entry, dict) or not isinstance(entry.get("name"), str):
            raise fail(f"vehicles[{i}].name", "must be a string")
        try:
            results[entry["name"]] = result_from_json(entry.get("result"), file)
        except ResultFormatError as exc:
            raise fail(f"vehicles[{i}].result.{exc.field}".rstrip("."), exc.rule) from None
    order = doc.get("order")
    if not isinstance(order, list) or any(n not in results for n in order):
        raise fail("order", "must list the vehicles' names")
    pairs = doc.get("pairs")
    if not isinstance(pairs, list):
        raise fail("pairs", "must be an array")
    return FleetRecord(fleet=doc["fleet"], world=doc["world"], status=status,
                       message=doc["message"], lateral=values[0], vertical=values[1],
                       order=tuple(order), results=results, pairs=tuple(pairs))
