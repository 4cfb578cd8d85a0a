"""The scenario file format (SCENARIO-FORMAT.md): parse, validate, build frozen objects.

The dataclasses below are the agreed shape of a loaded scenario;
:func:`load_scenario` fills them and :func:`format_scenario_summary` describes
one. Every broken rule is one :class:`~traj4d.errors.ScenarioError` naming the
file, the field path (``obstacles[3].semi_axes[1]``) and the rule.
"""

from __future__ import annotations

import difflib
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    ValidationError,
    ValidationInfo,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ..errors import ExpressionError, ScenarioError
from ..expressions import Expression, parse_expression
from ..geometry.motion import Constant, ObstacleSpec, TimeExpression, Track, load_mesh
from ..grid import GridError, SearchFrame, SearchGrid, check_extents, point_counts, search_frame
from ..vehicle import SpeedField, VehicleLimits

__all__ = [
    "Cost",
    "DynamicWeight",
    "Goal",
    "Grid",
    "Point",
    "Scenario",
    "SearchOptions",
    "Space",
    "Start",
    "builtin_scenarios",
    "format_scenario_summary",
    "load_scenario",
]


@dataclass(frozen=True, slots=True)
class Point:
    x: float
    y: float
    h: float


@dataclass(frozen=True, slots=True)
class Start:
    x: float
    y: float
    h: float
    v: float


@dataclass(frozen=True, slots=True)
class Goal:
    x: float
    y: float
    h: float
    v: float | None = None  # required arrival speed; None = free


@dataclass(frozen=True, slots=True)
class Space:
    length: float
    width: float
    height: float


@dataclass(frozen=True, slots=True)
class Grid:
    nx: int
    ny: int
    nh: int
    nt: int
    horizon: float
    depth: int


@dataclass(frozen=True, slots=True)
class Cost:
    kd: float
    kt: float


@dataclass(frozen=True, slots=True)
class DynamicWeight:
    far: float
    near: float
    radius: float


@dataclass(frozen=True, slots=True)
class SearchOptions:
    weight: float = 1.0
    dynamic_weight: DynamicWeight | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str  # the file it came from (or "<builtin:NAME>", "<dict>")
    units: str  # "ft" | "m"
    g: float
    vehicle: VehicleLimits
    start: Start
    goal: Goal
    space: Space
    grid: Grid
    cost: Cost
    search: SearchOptions
    obstacles: tuple[ObstacleSpec, ...] = field(default=())
    #: the other files the scenario was read from (meshes), which no output may replace
    input_files: tuple[str, ...] = field(default=())

    @cached_property
    def world(self):
        """The obstacles as a :class:`traj4d.geometry.world.World` (built once)."""
        from ..geometry.world import World

        return World(self.obstacles)

    @cached_property
    def search_grid(self) -> SearchGrid:
        """The search grid (:mod:`traj4d.grid`): frame, spacings, grid points (built once)."""
        return SearchGrid.build(self.start, self.goal, self.space, self.grid)


# ---------------------------------------------------------------------------
# Loading (SCENARIO-FORMAT.md)
# ---------------------------------------------------------------------------
#
# A scenario is read in three passes, each raising one ScenarioError:
#   1. text -> mapping (YAML or JSON), plus the `format` and `units` checks
#      that decide how to read the rest;
#   2. the mapping -> pydantic models of the raw document: keys, types, numbers,
#      per-field ranges and expression syntax, reported by field path;
#   3. the models -> the frozen dataclasses, with the rules that need several
#      fields at once (eq. 28-29, speed fields over the space, moving sizes over
#      the horizon, tracks, meshes, the grid's memory, start/goal clearance).

FORMAT_VERSION = 1
GRAVITY = {"ft": 32.174, "m": 9.80665}
_DEG = math.pi / 180.0

#: The grid that fits this machine (refused before anything is allocated).
MAX_SPATIAL_POINTS = 20_000_000
MAX_TIME_INTERVALS = 100_000
MAX_DEPTH = 8
MAX_STATES = 2_000_000_000
#: Guards against documents that would take long to even look at.
MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_DOCUMENT_NODES = 1_000_000
#: Speed fields are checked at the grid points; above this many, at a regular
#: subset that keeps the corners. Moving sizes: at up to this many times.
_MAX_FIELD_SAMPLES = 1_000_000
_MAX_TIME_SAMPLES = 400_001

_TOL = 1e-9


class _Rule(Exception):
    """A rule broken inside the builder; carries the field path."""

    def __init__(self, field: str, rule: str) -> None:
        super().__init__(f"{field}: {rule}")
        self.field = field
        self.rule = rule


def _fail(rule: str) -> PydanticCustomError:
    return PydanticCustomError("traj4d", "{rule}", {"rule": rule})


def _show(value: Any) -> str:
    """A value as the messages quote it (YAML-like, deterministic)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isfinite(value) and value.is_integer() and abs(value) < 1e16:
            return str(int(value))
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        text = value if len(value) <= 60 else value[:57] + "..."
        return repr(text)
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return f"a list of {len(value)}"
    return type(value).__name__


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, str):
        return "text"
    if value is None:
        return "null"
    if isinstance(value, int | float):
        return "a number"
    return f"a {type(value).__name__}"  # e.g. a date: YAML reads 2024-01-01 as one


# -- scalar validators --------------------------------------------------------


def _to_number(value: Any) -> float:
    """A finite float from a number or a numeric string; booleans are not numbers."""
    if isinstance(value, bool):
        raise _fail(f"must be a number, not a boolean (got {_show(value)})")
    if isinstance(value, int):
        try:
            out = float(value)
        except OverflowError:
            raise _fail("must be a finite number (got a number too large)") from None
    elif isinstance(value, float):
        out = value
    elif isinstance(value, str):
        try:
            out = float(value.strip())
        except ValueError:
            raise _fail(f"must be a number (got {_show(value)})") from None
    else:
        raise _fail(f"must be a number (got {_type_name(value)})")
    if not math.isfinite(out):
        raise _fail(f"must be a finite number (got {_show(value)})")
    return out


def _to_count(value: Any) -> int:
    """A positive integer (an integral float or numeric string is accepted)."""
    if isinstance(value, int) and not isinstance(value, bool):
        out = value
    else:
        try:
            number = _to_number(value)
        except PydanticCustomError:
            raise _fail(f"must be a positive integer (got {_show(value)})") from None
        if not number.is_integer():
            raise _fail(f"must be a positive integer (got {_show(number)})")
        out = int(number)
    if out < 1:
        raise _fail(f"must be a positive integer (got {out})")
    return out


def _to_text(value: Any) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, int | float) and not isinstance(value, bool):
        return _show(value)
    raise _fail(f"must be text (got {_type_name(value)})")


def _constants(info: ValidationInfo) -> dict[str, float]:
    g = (info.context or {}).get("g", GRAVITY["ft"])
    return {"pi": math.pi, "g": g}


def _number_or_expression(value: Any, info: ValidationInfo, variables: tuple[str, ...]) -> Any:
    """A float, or an :class:`Expression` in ``variables`` for a non-numeric string."""
    if isinstance(value, str):
        try:
            return _to_number(value)
        except PydanticCustomError:
            pass
        try:
            expr = parse_expression(value, variables, _constants(info))
        except ExpressionError as exc:
            raise _fail(str(exc)) from None
        if expr.is_constant:
            out = float(expr.evaluate())
            if not math.isfinite(out):
                raise _fail(f"must be a finite number (got {_show(out)} from {_show(value)})")
            return out
        return expr
    if isinstance(value, int | float):  # booleans and non-finite numbers: _to_number says why
        return _to_number(value)
    names = ", ".join(variables)
    raise _fail(f"must be a number or an expression in {names} (got {_type_name(value)})")


def _time_value(value: Any, info: ValidationInfo) -> Any:
    return _number_or_expression(value, info, ("t",))


def _speed_value(value: Any, info: ValidationInfo) -> Any:
    return _number_or_expression(value, info, ("x", "y", "h"))


def _compare(op: str, bound: float) -> Callable[[Any], Any]:
    """A check ``value op bound`` for numbers (expressions are checked later)."""
    test = {
        ">": lambda v: v > bound,
        ">=": lambda v: v >= bound,
        "<": lambda v: v < bound,
        "<=": lambda v: v <= bound,
    }[op]

    def check(value: Any) -> Any:
        if isinstance(value, float) and not test(value):
            raise _fail(f"must be {op} {_show(float(bound))} (got {_show(value)})")
        return value

    return check


def _between(lo: float, hi: float, *, hi_closed: bool = False) -> Callable[[float], float]:
    def check(value: float) -> float:
        ok = lo < value and (value <= hi if hi_closed else value < hi)
        if not ok:
            right = "<=" if hi_closed else "<"
            raise _fail(f"must be > {_show(lo)} and {right} {_show(hi)} (got {_show(value)})")
        return value

    return check


Num = Annotated[float, PlainValidator(_to_number)]
PosNum = Annotated[float, PlainValidator(_to_number), AfterValidator(_compare(">", 0))]
NonNegNum = Annotated[float, PlainValidator(_to_number), AfterValidator(_compare(">=", 0))]
Count = Annotated[int, PlainValidator(_to_count)]
Text = Annotated[str, PlainValidator(_to_text)]
SpeedValue = Annotated[Any, PlainValidator(_speed_value)]
TimeValue = Annotated[Any, PlainValidator(_time_value)]
TimePos = Annotated[Any, PlainValidator(_time_value), AfterValidator(_compare(">", 0))]
TimeNonNeg = Annotated[Any, PlainValidator(_time_value), AfterValidator(_compare(">=", 0))]
Vec3 = Annotated[list[TimeValue], Field(min_length=3, max_length=3)]
Pos3 = Annotated[list[TimePos], Field(min_length=3, max_length=3)]
Pos2 = Annotated[list[TimePos], Field(min_length=2, max_length=2)]
TrackRow = Annotated[list[Num], Field(min_length=4, max_length=4)]
TrackRows = Annotated[list[TrackRow], Field(min_length=1)]


# -- the raw document -----------------------------------------------------------


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)


class _Vehicle(_Model):
    v_min: Annotated[Any, PlainValidator(_speed_value), AfterValidator(_compare(">=", 0))]
    v_max: Annotated[Any, PlainValidator(_speed_value), AfterValidator(_compare(">", 0))]
    a_min: Annotated[float, PlainValidator(_to_number), AfterValidator(_compare("<", 0))]
    a_max: PosNum
    yaw_rate_max: PosNum
    climb_rate_max: PosNum
    max_path_angle: Annotated[float, PlainValidator(_to_number), AfterValidator(_between(0, 90))]
    max_heading_change: Annotated[
        float, PlainValidator(_to_number), AfterValidator(_between(0, 180, hi_closed=True))
    ]


class _Start(_Model):
    x: Num
    y: Num
    h: Num
    v: NonNegNum


class _Goal(_Model):
    x: Num
    y: Num
    h: Num
    v: NonNegNum | None = None


class _Space(_Model):
    length: PosNum
    width: PosNum
    height: PosNum


class _Grid(_Model):
    nx: Count
    ny: Count
    nh: Count
    nt: Count
    horizon: PosNum
    depth: Count


class _Cost(_Model):
    kd: NonNegNum
    kt: NonNegNum

    @model_validator(mode="after")
    def _not_both_zero(self) -> _Cost:
        if self.kd == 0 and self.kt == 0:
            raise _fail("kd and kt must not both be 0 (eq. 1 would cost nothing)")
        return self


class _DynamicWeight(_Model):
    far: PosNum
    near: PosNum
    radius: PosNum


class _Search(_Model):
    weight: PosNum = 1.0
    dynamic_weight: _DynamicWeight | None = None


class _Obstacle(_Model):
    name: Text | None = None
    track: TrackRows | None = None
    phi: TimeValue = 0.0
    theta: TimeValue = 0.0


class _Ellipsoid(_Obstacle):
    type: Literal["ellipsoid"]
    center: Vec3 | None = None
    semi_axes: Pos3
    psi: TimeValue = 0.0


class _Cuboid(_Obstacle):
    type: Literal["cuboid"]
    center: Vec3 | None = None
    size: Pos3
    psi: TimeValue = 0.0


class _Cylinder(_Obstacle):
    type: Literal["cylinder"]
    base: Vec3 | None = None
    radius_bottom: TimePos
    radius_top: TimeNonNeg
    height: TimePos


class _Pyramid(_Obstacle):
    type: Literal["pyramid"]
    base: Vec3 | None = None
    base_size: Pos2
    height: TimePos
    psi: TimeValue = 0.0


class _Mesh(_Obstacle):
    type: Literal["mesh"]
    file: Text
    position: Vec3 | None = None
    psi: TimeValue = 0.0
    scale: PosNum = 1.0


_OBSTACLE_MODELS: dict[str, type[_Obstacle]] = {
    "ellipsoid": _Ellipsoid,
    "cuboid": _Cuboid,
    "cylinder": _Cylinder,
    "pyramid": _Pyramid,
    "mesh": _Mesh,
}
_ANCHOR_FIELD = {
    "ellipsoid": "center",
    "cuboid": "center",
    "cylinder": "base",
    "pyramid": "base",
    "mesh": "position",
}
_ObstacleModel = Annotated[
    _Ellipsoid | _Cuboid | _Cylinder | _Pyramid | _Mesh, Field(discriminator="type")
]


def _none_is_empty(value: Any) -> Any:
    return [] if value is None else value


def _none_is_default(value: Any) -> Any:
    return {} if value is None else value


class _Document(_Model):
    format: Any = None  # checked before validation (it decides how to read the rest)
    name: Text | None = None
    units: Literal["ft", "m"] = "ft"
    vehicle: _Vehicle
    start: _Start
    goal: _Goal
    space: _Space
    grid: _Grid
    cost: _Cost
    search: Annotated[_Search, BeforeValidator(_none_is_default)] = _Search()
    obstacles: Annotated[list[_ObstacleModel], BeforeValidator(_none_is_empty)] = []


# -- pydantic errors -> one ScenarioError ------------------------------------------


def _field_path(loc: tuple[Any, ...]) -> str:
    """``('obstacles', 3, 'ellipsoid', 'semi_axes', 1)`` -> ``obstacles[3].semi_axes[1]``."""
    out = ""
    prev: Any = None
    for i, part in enumerate(loc):
        if (
            isinstance(part, str)
            and isinstance(prev, int)
            and i >= 2
            and loc[i - 2] == "obstacles"
            and part in _OBSTACLE_MODELS
        ):
            prev = part
            continue  # the discriminator's tag, not a key of the document
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        elif isinstance(part, str):
            out += f".{part}" if out else part
        else:
            out += f"[{part!r}]"
        prev = part
    return out


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The model class a (raw pydantic) location points into, if any."""
    current: Any = _Document
    for part in loc:
        current = _unwrap(current)
        if isinstance(current, type) and issubclass(current, BaseModel):
            field_info = current.model_fields.get(part) if isinstance(part, str) else None
            if field_info is None:
                return None
            current = field_info.annotation
            continue
        origin = get_origin(current)
        if origin is list and isinstance(part, int):
            current = get_args(current)[0]
            continue
        if isinstance(part, str) and part in _OBSTACLE_MODELS:
            current = _OBSTACLE_MODELS[part]
            continue
        return None
    current = _unwrap(current)
    return current if isinstance(current, type) and issubclass(current, BaseModel) else None


def _unwrap(annotation: Any) -> Any:
    """Strip Annotated and Optional, and a discriminated union to a marker."""
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
        elif origin in (Union, UnionType):
            args = [a for a in get_args(annotation) if a is not type(None)]
            if len(args) == 1:
                annotation = args[0]
            else:
                return annotation  # the obstacle union: the next loc part is its tag
        else:
            return annotation


_LIST_LENGTHS = {
    "center": 3,
    "base": 3,
    "position": 3,
    "semi_axes": 3,
    "size": 3,
    "base_size": 2,
}


_KEY_ERRORS = ("extra_forbidden", "invalid_key")


def _rule_of(error: Mapping[str, Any], siblings: list[Mapping[str, Any]]) -> tuple[str, str]:
    """(field path, rule) for one pydantic error."""
    kind = error["type"]
    loc = tuple(error["loc"])
    value = error.get("input")
    ctx = error.get("ctx") or {}
    path = _field_path(loc)
    if kind == "traj4d":
        return path, str(ctx["rule"])
    if kind == "missing":
        parent = loc[:-1]
        # a misspelt key gives both "missing" and "unknown key": the second says more
        for other in siblings:
            if other["type"] in _KEY_ERRORS and tuple(other["loc"])[:-1] == parent:
                return _rule_of(other, [])
        return path, "is required"
    if kind == "extra_forbidden":
        model = _model_at(loc[:-1])
        key = loc[-1]
        allowed = sorted(model.model_fields) if model is not None else []
        hint = ""
        if isinstance(key, str) and allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            if close:
                hint = f"; did you mean {close[0]!r}?"
        where = ""
        if len(loc) >= 3 and loc[0] == "obstacles" and loc[2] in _OBSTACLE_MODELS:
            article = "an" if loc[2][0] in "aeiou" else "a"
            where = f" for {article} {loc[2]}"
        listing = f" (allowed: {', '.join(allowed)})" if allowed else ""
        return path, f"unknown key{where}{listing}{hint}"
    if kind == "invalid_key":
        key = value if value is not None else loc[-1]
        hint = " (YAML reads unquoted yes/no/on/off as booleans)" if isinstance(key, bool) else ""
        return _field_path(loc[:-1]), f"key {_show(key)} is not a name{hint}"
    if kind == "union_tag_invalid":
        kinds = ", ".join(_OBSTACLE_MODELS)
        tag = value.get("type") if isinstance(value, Mapping) else ctx.get("tag")
        return f"{path}.type", f"must be one of {kinds} (got {_show(tag)})"
    if kind == "union_tag_not_found":
        kinds = ", ".join(_OBSTACLE_MODELS)
        return f"{path}.type", f"is required (one of {kinds})"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return path, f"must be a mapping (got {_type_name(value)})"
    if kind in ("list_type", "tuple_type"):
        return path, f"must be a list (got {_type_name(value)})"
    if kind in ("too_short", "too_long"):
        n = len(value) if isinstance(value, list | tuple) else ctx.get("actual_length")
        exact = _LIST_LENGTHS.get(loc[-1]) if isinstance(loc[-1], str) else None
        if exact is None and len(loc) >= 2 and loc[-2] == "track":
            return path, f"a track row must be a list of 4 numbers [t, x, y, h] (got {n})"
        if exact is not None:
            return path, f"must be a list of {exact} items (got {n})"
        lo = ctx.get("min_length")
        if kind == "too_short" and lo is not None:
            return path, f"must have at least {lo} item{'s' if lo != 1 else ''} (got {n})"
        return path, f"must have at most {ctx.get('max_length')} items (got {n})"
    if kind == "literal_error":
        expected = ctx.get("expected", "")
        return path, f"must be one of {expected} (got {_show(value)})"
    if kind == "string_type":
        return path, f"must be text (got {_type_name(value)})"
    message = str(error.get("msg", "is not valid"))
    return path, f"{message[:1].lower()}{message[1:]} (got {_show(value)})"


def _validation_error(file: str, exc: ValidationError) -> ScenarioError:
    errors = exc.errors(include_url=False)
    path, rule = _rule_of(errors[0], errors)
    return ScenarioError(file, path, rule)


# -- from models to objects -------------------------------------------------------


def _fmt_point(*values: float) -> str:
    return "(" + ", ".join(_show(float(v)) for v in values) + ")"


def _check_grid_memory(grid: _Grid, start: _Start, space: _Space) -> None:
    """Refuse a grid this machine cannot hold, before anything is allocated.

    Counts the grid points the grid lays (:func:`traj4d.grid.point_counts`): the Y
    lines of an odd ``ny`` and the altitude levels of the altitude rule, which can be
    far more than ``nh + 1`` for a low start altitude.
    """
    if grid.nt > MAX_TIME_INTERVALS:
        raise _Rule(
            "grid.nt",
            f"too large for this machine: must be <= {MAX_TIME_INTERVALS:,} (got {grid.nt:,})",
        )
    if grid.depth > MAX_DEPTH:
        raise _Rule("grid.depth", f"must be <= {MAX_DEPTH} (got {grid.depth:,})")
    ni, nj, nk = point_counts(grid.nx, grid.ny, grid.nh, start.h, space.height)
    spatial = ni * nj * nk  # a float when the levels are astronomically many
    counted = f"{ni:,} x {nj:,} x {_count(nk)} = {_count(spatial)}"
    levels = ""
    if nk != grid.nh + 1:
        levels = (
            f"; the altitude rule dH' = h0 / R(h0 / dH) (PAPER-NOTES 2) lays {_count(nk)}"
            f" levels for start.h {_show(start.h)}, not nh + 1 = {grid.nh + 1:,}"
        )
    if spatial > MAX_SPATIAL_POINTS:
        raise _Rule(
            "grid",
            f"too large for this machine: (nx+1) x (Y lines) x (altitude levels) = {counted}"
            f" spatial points, above the limit {MAX_SPATIAL_POINTS:,}{levels}",
        )
    states = spatial * (grid.nt + 1)
    if states > MAX_STATES:
        raise _Rule(
            "grid",
            f"too large for this machine: (nx+1) x (Y lines) x (altitude levels) x (nt+1)"
            f" = {counted} x {grid.nt + 1:,} = {_count(states)} states,"
            f" above the limit {MAX_STATES:,}{levels}",
        )


def _count(n: float) -> str:
    """A count for a message: with thousands separators, or in e-notation when huge."""
    return f"{int(n):,}" if n < 1e18 else f"{n:.3g}"


def _sample_indices(count: int, limit: int) -> np.ndarray:
    """Indices 0..count-1, thinned to about ``limit`` evenly spread ones keeping both ends."""
    if count <= limit:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, limit)).astype(np.int64))


def _field_samples(grid: SearchGrid) -> np.ndarray:
    """(n, 3) world (x, y, h) of the grid points the search reads the speed fields at
    (every one, or a regular subset of them on huge grids): from the grid itself."""
    limit = 10**9 if grid.n_cells <= _MAX_FIELD_SAMPLES else round(_MAX_FIELD_SAMPLES ** (1 / 3))
    return grid.points_on(*(_sample_indices(n, limit) for n in grid.shape))


def _check_speed_fields(v: _Vehicle, grid: SearchGrid) -> None:
    """v_min >= 0, v_max > 0 and v_max >= v_min over the space (eq. 44-45).

    Checked where the search reads the fields, at the grid points (a regular
    subset of them on huge grids). Interval bounds (``Expression.bounds``) are
    not used to decide: they are conservative (they would refuse good fields
    such as ``y - y + 100``) and blind to domain errors (``sqrt`` of a negative).
    """
    vmin, vmax = SpeedField.of(v.v_min), SpeedField.of(v.v_max)
    if vmin.is_constant and vmax.is_constant:
        if not vmax.constant > vmin.constant:
            raise _Rule(
                "vehicle.v_max",
                f"must be > v_min {_show(vmin.constant)} (got {_show(vmax.constant)})",
            )
        return
    x, y, h = _field_samples(grid).T
    a, b = vmin.value(x, y, h), vmax.value(x, y, h)

    def where(mask: np.ndarray) -> str:
        k = int(np.argmax(mask))
        return f"at (x, y, h) = {_fmt_point(x[k], y[k], h[k])}"

    for name, values in (("v_min", a), ("v_max", b)):
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argmax(bad))
            raise _Rule(
                f"vehicle.{name}",
                f"must be finite everywhere in the space"
                f" (got {_show(float(values[k]))} {where(bad)})",
            )
    bad = a < 0
    if bad.any():
        raise _Rule(
            "vehicle.v_min",
            f"must be >= 0 everywhere in the space (got {_show(float(a[bad][0]))} {where(bad)})",
        )
    bad = b <= 0
    if bad.any():
        raise _Rule(
            "vehicle.v_max",
            f"must be > 0 everywhere in the space (got {_show(float(b[bad][0]))} {where(bad)})",
        )
    bad = b < a
    if bad.any():
        k = int(np.argmax(bad))
        raise _Rule(
            "vehicle.v_max",
            f"must be >= v_min everywhere in the space (got {_show(float(b[k]))}"
            f" < v_min {_show(float(a[k]))} {where(bad)})",
        )


def _check_speed_at(
    path: str, what: str, speed: float, v: _Vehicle, x: float, y: float, h: float
) -> None:
    lo = float(SpeedField.of(v.v_min).value(x, y, h))
    hi = float(SpeedField.of(v.v_max).value(x, y, h))
    if not (lo - _TOL * max(1.0, abs(lo)) <= speed <= hi + _TOL * max(1.0, abs(hi))):
        raise _Rule(
            path,
            f"must be within [v_min, v_max] = [{_show(lo)}, {_show(hi)}] at the {what}"
            f" (got {_show(speed)})",
        )


def _check_in_space(what: str, p: _Start | _Goal, frame: SearchFrame, space: _Space) -> None:
    """Start and goal inside the rectangle of eq. 26-31 (eq. 28-29)."""
    X, Y = (float(c) for c in frame.xy_to_frame(p.x, p.y))
    scale = max(space.length, space.width, space.height, 1.0)
    tol = _TOL * scale
    point = _fmt_point(p.x, p.y, p.h)
    if p.h < -tol:
        raise _Rule(f"{what}.h", f"is below the ground: must be >= 0 (got {_show(p.h)})")
    if p.h > space.height + tol:
        raise _Rule(
            f"{what}.h",
            f"is outside the space: must be <= space.height {_show(space.height)} (eq. 29)"
            f" (got {_show(p.h)})",
        )
    if X > space.length + tol or X < -tol:
        raise _Rule(
            what,
            f"{point} is outside the space: it lies {_show(X)} from the start along the"
            f" start-goal line, beyond space.length {_show(space.length)} (eq. 28)",
        )
    if abs(Y) > space.width / 2 + tol:
        raise _Rule(
            what,
            f"{point} is outside the space: |Y| = {_show(abs(Y))} > space.width / 2"
            f" = {_show(space.width / 2)}",
        )


def _time_samples(grid: _Grid) -> np.ndarray:
    count = min(4 * grid.nt, _MAX_TIME_SAMPLES - 1)
    return np.linspace(0.0, grid.horizon, count + 1)


def _time_function(
    value: float | Expression,
    path: str,
    grid: _Grid,
    *,
    op: str | None = None,
    factor: float = 1.0,
) -> Any:
    """A :class:`Constant` or :class:`TimeExpression`; checks ``value op 0`` over [0, T].

    An expression is sampled at four times the grid's time resolution over the
    horizon: it must be finite there (no ``1/(t - 5)``, no ``sqrt`` of a
    negative) and keep its sign rule (a size stays > 0). Finiteness is then
    proven for every t in [0, T], between the samples too, with the expression's
    interval bounds (a pole at t = 0.37 falls between samples); what the bounds
    cannot prove finite is refused.
    """
    if not isinstance(value, Expression):
        return Constant(float(value) * factor)
    T = grid.horizon
    t = _time_samples(grid)
    values = value.evaluate(t=t)

    def refuse(bad: np.ndarray, rule: str) -> None:
        if bad.any():
            k = int(np.argmax(bad))
            raise _Rule(
                path,
                f"must be {rule} for 0 <= t <= {_show(T)} (got {_show(float(values[k]))}"
                f" at t = {_show(float(t[k]))})",
            )

    refuse(~np.isfinite(values), "finite")
    if op is not None:
        refuse(values <= 0 if op == ">" else values < 0, f"{op} 0")
    unproven = value.unproven_finite("t", 0.0, float(T))
    if unproven is not None:
        where, why = unproven
        cause = "a pole or overflow" if why == "pole" else "a value outside a function's domain"
        raise _Rule(
            path,
            f"must be finite for every t in [0, {_show(T)}] s ({cause} near t = {where:.6g})",
        )
    expr = value.scaled(factor) if factor != 1.0 else value
    return TimeExpression(expr)


def _readonly(a: Any) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def _build_track(rows: list[list[float]], path: str) -> tuple[Any, Any, Any]:
    times = [r[0] for r in rows]
    for k in range(1, len(times)):
        if not times[k] > times[k - 1]:
            raise _Rule(
                f"{path}[{k}][0]",
                f"track times must strictly increase (row {k}: {_show(times[k])}"
                f" after {_show(times[k - 1])})",
            )
    track = Track(times=_readonly(times), points=_readonly([r[1:] for r in rows]))
    return (track.coordinate(0), track.coordinate(1), track.coordinate(2))


def _input_path(file: str, base_dir: Path) -> Path:
    """Where a file named in a scenario is: relative to the scenario's folder."""
    target = Path(file).expanduser()
    return target if target.is_absolute() else base_dir / target


def _load_mesh(file: str, base_dir: Path, path: str) -> Any:
    """A closed triangle mesh from ``file`` (relative to the scenario's folder)."""
    target = _input_path(file, base_dir)
    if not target.is_file():
        raise _Rule(path, f"mesh file not found: {target}")
    try:
        return load_mesh(str(target))  # trimesh stays under geometry/ (DESIGN.md)
    except ValueError as exc:  # no triangles, or not closed
        raise _Rule(path, f"{exc}: {target.name}") from None
    except Exception as exc:  # trimesh raises many kinds for files it cannot read
        raise _Rule(path, f"cannot read mesh {target.name}: {exc}") from None


def _build_obstacle(index: int, raw: _Obstacle, grid: _Grid, base_dir: Path) -> ObstacleSpec:
    kind = raw.type  # type: ignore[attr-defined]
    path = f"obstacles[{index}]"
    name = raw.name if raw.name is not None else f"{kind}-{index}"
    anchor_key = _ANCHOR_FIELD[kind]
    anchor_raw = getattr(raw, anchor_key)
    if raw.track is not None and anchor_raw is not None:
        raise _Rule(f"{path}.track", f"give either track or {anchor_key}, not both")
    if raw.track is not None:
        anchor = _build_track(raw.track, f"{path}.track")
    elif anchor_raw is not None:
        anchor = tuple(
            _time_function(v, f"{path}.{anchor_key}[{i}]", grid) for i, v in enumerate(anchor_raw)
        )
    else:
        raise _Rule(f"{path}.{anchor_key}", "is required (or give a track)")

    def tf(key: str, value: Any, op: str | None) -> Any:
        return _time_function(value, f"{path}.{key}", grid, op=op)

    mesh = None
    if kind == "ellipsoid":
        dims = tuple(tf(f"semi_axes[{i}]", v, ">") for i, v in enumerate(raw.semi_axes))
    elif kind == "cuboid":
        dims = tuple(tf(f"size[{i}]", v, ">") for i, v in enumerate(raw.size))
    elif kind == "cylinder":
        dims = (
            tf("radius_bottom", raw.radius_bottom, ">"),
            tf("radius_top", raw.radius_top, ">="),
            tf("height", raw.height, ">"),
        )
    elif kind == "pyramid":
        dims = (
            *(tf(f"base_size[{i}]", v, ">") for i, v in enumerate(raw.base_size)),
            tf("height", raw.height, ">"),
        )
    else:
        dims = (Constant(float(raw.scale)),)
        mesh = _load_mesh(raw.file, base_dir, f"{path}.file")
    angles = tuple(
        _time_function(getattr(raw, key, 0.0), f"{path}.{key}", grid, factor=_DEG)
        for key in ("phi", "theta", "psi")
    )
    return ObstacleSpec(kind=kind, name=name, anchor=anchor, dims=dims, angles=angles, mesh=mesh)


#: the largest cost a flight may reach: far below float64's ~1.8e308, so that sums
#: of edge costs, heuristics and bounds never overflow to inf (a false "no path")
MAX_COST = 1e300


def _check_cost_range(doc: _Document, v_max: SpeedField) -> None:
    """kd * distance + kt * time (eq. 1) must stay finite for every flight the horizon
    allows: distance <= v_top * T with v_top a proven bound of v_max over the space."""
    T, (kd, kt) = doc.grid.horizon, (doc.cost.kd, doc.cost.kt)
    r = math.hypot(doc.space.length, doc.space.width / 2)  # the rectangle lies within r
    lo = np.array([doc.start.x - r, doc.start.y - r, 0.0])
    hi = np.array([doc.start.x + r, doc.start.y + r, doc.space.height])
    v_top = max(v_max.bounds(lo, hi)[1], doc.start.v)
    with np.errstate(over="ignore"):
        worst = kd * v_top * T + kt * T if math.isfinite(v_top) else kt * T
    if not worst <= MAX_COST:
        raise _Rule("cost", f"kd = {_show(kd)} and kt = {_show(kt)} are too large: a flight of"
                            f" up to {_show(T)} s would cost more than {MAX_COST:g} (eq. 1"
                            " overflows); scale both down, only their ratio matters")


def _check_clearance(obstacles: tuple[ObstacleSpec, ...], start: Start, goal: Goal) -> None:
    """The start is free at t = 0 and the goal is free of every static obstacle."""
    if not obstacles:
        return
    from ..geometry.world import World  # builds FCL objects: imported only when needed

    def offender(candidates: tuple[tuple[int, ObstacleSpec], ...], p: np.ndarray) -> int | None:
        free = np.asarray(World(tuple(o for _, o in candidates)).points_free(p, 0.0)).reshape(-1)
        if bool(free[0]):
            return None
        for i, o in candidates:  # name the first obstacle that holds the point
            if not bool(np.asarray(World((o,)).points_free(p, 0.0)).reshape(-1)[0]):
                return i
        return candidates[0][0]

    indexed = tuple(enumerate(obstacles))
    p = np.array([[start.x, start.y, start.h]], dtype=float)
    i = offender(indexed, p)
    if i is not None:
        raise _Rule(
            "start",
            f"start {_fmt_point(start.x, start.y, start.h)} is inside obstacle"
            f" {obstacles[i].name!r} (obstacles[{i}]) at t = 0",
        )
    static = tuple((i, o) for i, o in indexed if o.is_static)
    if static:
        p = np.array([[goal.x, goal.y, goal.h]], dtype=float)
        i = offender(static, p)
        if i is not None:
            raise _Rule(
                "goal",
                f"goal {_fmt_point(goal.x, goal.y, goal.h)} is inside static obstacle"
                f" {obstacles[i].name!r} (obstacles[{i}])",
            )


def _build(doc: _Document, source: str, default_name: str, base_dir: Path) -> Scenario:
    """The frozen scenario from a validated document: the cross-field rules."""
    try:
        check_extents(doc.start, doc.goal, doc.space, doc.grid.horizon)
        _check_grid_memory(doc.grid, doc.start, doc.space)
        frame = search_frame((doc.start.x, doc.start.y), (doc.goal.x, doc.goal.y))
        _check_in_space("start", doc.start, frame, doc.space)
        _check_in_space("goal", doc.goal, frame, doc.space)
        grid = SearchGrid.build(doc.start, doc.goal, doc.space, doc.grid)
    except GridError as exc:
        raise _Rule(exc.field, exc.rule) from None
    _check_speed_fields(doc.vehicle, grid)
    _check_speed_at(
        "start.v", "start", doc.start.v, doc.vehicle, doc.start.x, doc.start.y, doc.start.h
    )
    if doc.goal.v is not None:
        _check_speed_at(
            "goal.v", "goal", doc.goal.v, doc.vehicle, doc.goal.x, doc.goal.y, doc.goal.h
        )
    obstacles: list[ObstacleSpec] = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(doc.obstacles):
        spec = _build_obstacle(i, raw, doc.grid, base_dir)
        if spec.name in seen:
            raise _Rule(
                f"obstacles[{i}].name",
                f"name {spec.name!r} is already used by obstacles[{seen[spec.name]}]",
            )
        seen[spec.name] = i
        obstacles.append(spec)
    v = doc.vehicle
    vehicle = VehicleLimits(
        v_min=SpeedField.of(v.v_min),
        v_max=SpeedField.of(v.v_max),
        a_min=v.a_min,
        a_max=v.a_max,
        yaw_rate_max=v.yaw_rate_max * _DEG,
        climb_rate_max=v.climb_rate_max,
        max_path_angle=v.max_path_angle * _DEG,
        max_heading_change=v.max_heading_change * _DEG,
    )
    start = Start(x=doc.start.x, y=doc.start.y, h=doc.start.h, v=doc.start.v)
    goal = Goal(x=doc.goal.x, y=doc.goal.y, h=doc.goal.h, v=doc.goal.v)
    _check_cost_range(doc, vehicle.v_max)
    _check_clearance(tuple(obstacles), start, goal)
    dw = doc.search.dynamic_weight
    return Scenario(
        name=doc.name if doc.name is not None else default_name,
        source=source,
        units=doc.units,
        g=GRAVITY[doc.units],
        vehicle=vehicle,
        start=start,
        goal=goal,
        space=Space(length=doc.space.length, width=doc.space.width, height=doc.space.height),
        grid=Grid(
            nx=doc.grid.nx,
            ny=doc.grid.ny,
            nh=doc.grid.nh,
            nt=doc.grid.nt,
            horizon=doc.grid.horizon,
            depth=doc.grid.depth,
        ),
        cost=Cost(kd=doc.cost.kd, kt=doc.cost.kt),
        search=SearchOptions(
            weight=doc.search.weight,
            dynamic_weight=None
            if dw is None
            else DynamicWeight(far=dw.far, near=dw.near, radius=dw.radius),
        ),
        obstacles=tuple(obstacles),
        input_files=tuple(str(_input_path(raw.file, base_dir)) for raw in doc.obstacles
                          if raw.type == "mesh"),
    )


# -- reading files ------------------------------------------------------------------


class _YamlLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """Safe YAML (no Python objects) that refuses duplicate keys."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    seen: set[Any] = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "a key must be a plain value", key_node.start_mark
            ) from None
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {_show(key)}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_YamlLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _json_pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {_show(key)}")
        out[key] = value
    return out


def _parse_text(text: str, file: str, is_json: bool) -> Any:
    """The document in ``text``; any syntax problem is one ScenarioError."""
    try:
        if is_json:
            return json.loads(text, object_pairs_hook=_json_pairs)
        return yaml.load(text, Loader=_YamlLoader)  # noqa: S506 - a safe loader
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            file, "", f"not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        ) from None
    except yaml.MarkedYAMLError as exc:
        problem = exc.problem or exc.context or "syntax error"
        mark = exc.problem_mark or exc.context_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise ScenarioError(file, "", f"not valid YAML: {problem}{where}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(file, "", f"not valid YAML: {exc}") from None
    except ValueError as exc:  # json duplicate keys
        raise ScenarioError(file, "", f"not valid JSON: {exc}") from None
    except RecursionError:
        raise ScenarioError(file, "", "document is nested too deeply") from None


def _check_size(doc: Any, file: str) -> None:
    """Refuse documents with too many values, in time linear in the distinct nodes.

    YAML aliases let a small file expand into billions of values (an "alias
    bomb"); sizes are memoized per shared node, so counting never expands them.
    """
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[Any, bool]] = [(doc, False)]
    while stack:
        item, children_done = stack.pop()
        if id(item) in sizes:
            continue
        if not children_done and id(item) in open_nodes:
            raise ScenarioError(file, "", "document refers to itself (recursive YAML alias)")
        if isinstance(item, Mapping):
            children = list(item.values())
        elif isinstance(item, list | tuple):
            children = list(item)
        else:
            continue
        if children_done:
            total = 1 + sum(sizes.get(id(c), 1) for c in children)
            if total > MAX_DOCUMENT_NODES:
                raise ScenarioError(
                    file, "", f"document holds more than {MAX_DOCUMENT_NODES:,} values"
                )
            sizes[id(item)] = total
            open_nodes.discard(id(item))
        else:
            open_nodes.add(id(item))
            stack.append((item, True))
            stack.extend((c, False) for c in children if isinstance(c, Mapping | list | tuple))


def _read_file(path: Path, file: str) -> Any:
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        names = ", ".join(builtin_scenarios())
        raise ScenarioError(file, "", f"file not found (built-in scenarios: {names})") from None
    except OSError as exc:
        raise ScenarioError(file, "", f"cannot read file: {exc.strerror or exc}") from None
    if path.is_dir():
        raise ScenarioError(file, "", "is a directory, not a scenario file")
    if size > MAX_FILE_BYTES:
        raise ScenarioError(file, "", f"file is larger than {MAX_FILE_BYTES // 2**20} MiB")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(file, "", f"cannot read file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError(file, "", "not a text file (not UTF-8)") from None
    if not text.strip():
        raise ScenarioError(file, "", "file is empty")
    return _parse_text(text, file, path.suffix.lower() == ".json")


def _check_header(doc: Any, file: str) -> str:
    """Top level, ``format`` and ``units``: what decides how to read the rest."""
    if doc is None:
        raise ScenarioError(file, "", "file is empty (no document)")
    if not isinstance(doc, Mapping):
        raise ScenarioError(file, "", f"top level must be a mapping (got {_type_name(doc)})")
    if "format" not in doc:
        raise ScenarioError(
            file, "format", f"is required (this version reads format {FORMAT_VERSION})"
        )
    fmt = doc["format"]
    try:
        number = _to_number(fmt)
    except PydanticCustomError:
        number = None
    if number != FORMAT_VERSION:
        shown = _show(number) if number is not None else _show(fmt)
        raise ScenarioError(
            file,
            "format",
            f"unsupported format {shown}, this version reads format {FORMAT_VERSION}",
        )
    units = doc.get("units", "ft")
    if not isinstance(units, str) or units not in GRAVITY:
        raise ScenarioError(file, "units", f"must be ft or m (got {_show(units)})")
    return units


def _from_mapping(doc: Any, file: str, default_name: str, base_dir: Path) -> Scenario:
    _check_size(doc, file)
    units = _check_header(doc, file)
    try:
        model = _Document.model_validate(doc, context={"g": GRAVITY[units]})
    except ValidationError as exc:
        raise _validation_error(file, exc) from None
    try:
        return _build(model, file, default_name, base_dir)
    except _Rule as exc:
        raise ScenarioError(file, exc.field, exc.rule) from None


def _builtin_dir() -> Any:
    return resources.files("traj4d") / "scenarios"


def builtin_scenarios() -> dict[str, Path]:
    """The built-in scenarios (the paper's examples), by name -> file, sorted by name."""
    folder = _builtin_dir()
    found = {
        entry.name[: -len(".yaml")]: Path(str(entry))
        for entry in folder.iterdir()
        if entry.is_file() and entry.name.endswith(".yaml")
    }
    return dict(sorted(found.items()))


def load_scenario(
    scenario: str | os.PathLike[str] | Mapping[str, Any],
    /,
    *,
    source: str | None = None,
    base_dir: str | os.PathLike[str] | None = None,
) -> Scenario:
    """Read and validate a scenario (SCENARIO-FORMAT.md) into a frozen :class:`Scenario`.

    ``scenario`` is a path to a ``.yaml``/``.yml``/``.json`` file, the name of a
    built-in scenario (``paper-fig10``, see :func:`builtin_scenarios`), or an
    already-parsed mapping. ``source`` labels a mapping in messages (default
    ``<dict>``); ``base_dir`` is where a mapping's mesh files are looked up
    (default: the current directory). Any broken rule raises one
    :class:`ScenarioError` whose text names the file, the field and the rule.
    """
    if isinstance(scenario, Mapping):
        label = source if source is not None else "<dict>"
        folder = Path(base_dir) if base_dir is not None else Path.cwd()
        return _from_mapping(scenario, label, "unnamed", folder)
    if not isinstance(scenario, str | os.PathLike):
        raise ScenarioError(
            source or "<input>",
            "",
            f"expected a path, a built-in name or a mapping (got {_type_name(scenario)})",
        )
    text = os.fspath(scenario)
    path = Path(text)
    builtins = builtin_scenarios()
    is_name = isinstance(scenario, str) and os.sep not in text and path.suffix == ""
    if is_name and text in builtins and not path.is_file():
        file = builtins[text]
        label = source if source is not None else f"<builtin:{text}>"
        doc = _read_file(file, label)
        return _from_mapping(doc, label, text, file.parent)
    label = source if source is not None else text
    doc = _read_file(path, label)
    folder = Path(base_dir) if base_dir is not None else path.parent
    return _from_mapping(doc, label, path.stem, folder)


# -- summary --------------------------------------------------------------------


def format_scenario_summary(s: Scenario) -> str:
    """A few lines describing a loaded scenario, for the command line."""
    u = s.units
    v = s.vehicle
    kinds: dict[str, int] = {}
    for o in s.obstacles:
        kinds[o.kind] = kinds.get(o.kind, 0) + 1
    moving = sum(1 for o in s.obstacles if not o.is_static)
    by_kind = ", ".join(f"{n} {k}" for k, n in kinds.items())
    goal_v = "free" if s.goal.v is None else f"{_show(s.goal.v)} {u}/s"
    if s.search.dynamic_weight is not None:
        dw = s.search.dynamic_weight
        weight = (
            f"W = {_show(dw.far)} beyond {_show(dw.radius)} {u} of the goal,"
            f" {_show(dw.near)} within"
        )
    else:
        weight = f"W = {_show(s.search.weight)}"
    g = s.grid
    lines = [
        f"scenario {s.name} ({s.source}), units {u}",
        f"start {_fmt_point(s.start.x, s.start.y, s.start.h)} at {_show(s.start.v)} {u}/s;"
        f" goal {_fmt_point(s.goal.x, s.goal.y, s.goal.h)}, arrival speed {goal_v}",
        f"vehicle: v {v.v_min.describe()} .. {v.v_max.describe()} {u}/s,"
        f" a {_show(v.a_min)} .. {_show(v.a_max)} {u}/s^2,"
        f" yaw rate {_show(round(math.degrees(v.yaw_rate_max), 9))} deg/s,"
        f" climb {_show(v.climb_rate_max)} {u}/s",
        f"space {_show(s.space.length)} x {_show(s.space.width)} x {_show(s.space.height)} {u};"
        f" grid {g.nx} x {g.ny} x {g.nh}, {g.nt} time steps over {_show(g.horizon)} s,"
        f" depth {g.depth}",
        f"cost kd {_show(s.cost.kd)}, kt {_show(s.cost.kt)}; search {weight}",
        f"obstacles: {len(s.obstacles)}"
        + (
            f" ({by_kind}); {len(s.obstacles) - moving} static, {moving} moving"
            if s.obstacles
            else ""
        ),
    ]
    return "\n".join(lines)
