"""Pass 3 of loading: the validated document -> the frozen :class:`Scenario`.

The rules that need several fields at once: the grid's extents and memory, start
and goal inside the space (eq. 28-29), the speed fields over the grid points
(eq. 44-45), moving sizes and angles over the horizon, tracks, meshes, unique
names, the cost's range and start/goal clearance. Each broken rule is a
:class:`_Rule` with the field path; the loader turns it into a ScenarioError.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ..expressions import Expression
from ..geography import Origin
from ..geometry.contact import contact_tolerance, find_contacts, sealed
from ..geometry.kinds import kind_of
from ..geometry.motion import Constant, ObstacleSpec, TimeExpression, Track, load_mesh
from ..geometry.tracking import Tracking, TrackingError, with_tracking
from ..grid import GridError, SearchFrame, SearchGrid, check_extents, point_counts, search_frame
from ..state import StateError
from ..vehicle import SpeedField, VehicleLimits
from .broken import _Rule
from .document import (
    _ANCHOR_FIELD,
    EXPANDING_MODELS,
    _Document,
    _Expanding,
    _Goal,
    _Grid,
    _Obstacle,
    _Space,
    _Start,
    _Vehicle,
)
from .geofile import Entry, Place
from .knowledge import beliefs_of, sensing_of
from .limits import (
    _DEG,
    _MAX_FIELD_SAMPLES,
    _MAX_TIME_SAMPLES,
    _TOL,
    GRAVITY,
    MAX_DEPTH,
    MAX_SPATIAL_POINTS,
    MAX_STATES,
    MAX_TIME_INTERVALS,
)
from .model import (
    Belief,
    Cost,
    DynamicWeight,
    Goal,
    Grid,
    ObstacleContacts,
    Scenario,
    SearchSettings,
    Space,
    Start,
)
from .quoting import _count, _fmt_point, _show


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


def _start_state(doc: _Document) -> Start:
    """The start as a :class:`traj4d.state.State`: its rules, then the ones it shares with
    the rest of the scenario. Its time lies on the scenario's clock before the horizon
    (which every flight ends by: obstacles are proven defined on ``[0, horizon]``), and
    its path angle within the vehicle's ``max_path_angle`` (every step's limit, eq. 38),
    to the coarse verifier's relative 1e-6."""
    st = doc.start
    try:
        start = Start(x=st.x, y=st.y, h=st.h, v=st.v, heading=st.heading,
                      path_angle=st.path_angle, t=st.t)
    except StateError as exc:
        raise _Rule(f"start.{exc.field}", exc.rule) from None
    if not start.t < doc.grid.horizon:
        raise _Rule("start.t", f"must be < grid.horizon {_show(doc.grid.horizon)}: the flight"
                               f" ends by the horizon (got {_show(start.t)})")
    limit = doc.vehicle.max_path_angle
    if start.path_angle is not None and abs(start.path_angle) > limit * (1 + 1e-6):
        raise _Rule("start.path_angle", f"must be within [-max_path_angle, max_path_angle] ="
                                        f" [{_show(-limit)}, {_show(limit)}] (got"
                                        f" {_show(start.path_angle)})")
    return start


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
        return load_mesh(str(target))  # trimesh stays under geometry/ (docs/architecture.md)
    except ValueError as exc:  # no triangles, or not closed
        raise _Rule(path, f"{exc}: {target.name}") from None
    except Exception as exc:  # trimesh raises many kinds for files it cannot read
        raise _Rule(path, f"cannot read mesh {target.name}: {exc}") from None


def _build_obstacle(index: int, raw: _Obstacle, grid: _Grid, base_dir: Path,
                    margin: float = 0.0, *, path: str | None = None,
                    mesh: Any = None) -> ObstacleSpec:
    """The spec of obstacle entry ``index``; its errors name ``path`` (default: the
    entry's), and a mesh kind takes ``mesh`` when given instead of loading its file."""
    kind = raw.type  # type: ignore[attr-defined]
    path = f"obstacles[{index}]" if path is None else path
    name = raw.name if raw.name is not None else f"{kind}-{index}"
    own = raw.margin if raw.margin is not None else margin  # replaces safety.margin
    if kind_of(kind).polygon is not None:
        return _build_footprinted(raw, path, name, float(own))
    anchor_key = _ANCHOR_FIELD[kind]
    anchor_raw = getattr(raw, anchor_key)
    if raw.track is not None and anchor_raw is not None:
        raise _Rule(f"{path}.track", f"give either track or {anchor_key}, not both")
    if raw.track is not None:
        anchor = _build_track(raw.track, f"{path}.track")
    elif anchor_raw is not None:
        anchor = tuple(
            Constant(float(v)) if type(v) is float  # numbers need no path: nothing to check
            else _time_function(v, f"{path}.{anchor_key}[{i}]", grid)
            for i, v in enumerate(anchor_raw)
        )
    else:
        raise _Rule(f"{path}.{anchor_key}", "is required (or give a track)")

    definition = kind_of(kind)
    dims: list[Any] = []
    for param in definition.sizes:
        value = getattr(raw, param.name)
        values = [value] if param.count == 0 else list(value)
        for key, v in zip(param.keys(), values, strict=True):
            if param.varies and type(v) is not float:  # an expression: checked over [0, T]
                dims.append(_time_function(v, f"{path}.{key}", grid, op=param.rule))
            else:  # a number: its rule was checked by the document model
                dims.append(Constant(float(v)))
    if definition.file is not None and mesh is None:
        mesh = _load_mesh(getattr(raw, definition.file), base_dir, f"{path}.{definition.file}")
    angles = tuple(
        Constant(float(a) * _DEG)
        if type(a := getattr(raw, key) if key in definition.angles else 0.0) is float
        else _time_function(a, f"{path}.{key}", grid, factor=_DEG)
        for key in ("phi", "theta", "psi")
    )
    return ObstacleSpec(kind=kind, name=name, anchor=anchor, dims=tuple(dims), angles=angles,
                        mesh=mesh, margin=float(own), active=raw.active)


def _build_forecast(index: int, doc: _Document, base_dir: Path, mesh: Any, entry: _Obstacle,
                    path: str) -> ObstacleSpec:
    """The forecast of obstacle entry ``index`` (``entry``: its keys with the forecast's in
    place), built as the obstacle is, its errors at ``path``; a mesh believes the truth's
    ``mesh``, already loaded."""
    return _build_obstacle(index, entry, doc.grid, base_dir, doc.safety.margin, path=path,
                           mesh=mesh)


def _build_footprinted(raw: _Obstacle, path: str, name: str, margin: float) -> ObstacleSpec:
    """A static kind given by a polygon and sizes (the prism): its anchor is the origin."""
    definition = kind_of(raw.type)  # type: ignore[attr-defined]
    key = definition.polygon
    assert key is not None
    polygon = tuple((float(x), float(y)) for x, y in getattr(raw, key))
    try:
        definition.check(polygon)
    except ValueError as exc:
        raise _Rule(f"{path}.{key}", str(exc)) from None
    dims = [float(getattr(raw, param.name)) for param in definition.sizes]
    lower, upper = definition.sizes[0].name, definition.sizes[-1].name
    if not dims[0] < dims[-1]:
        raise _Rule(f"{path}.{upper}", f"must be > {lower} {_show(dims[0])}"
                                       f" (got {_show(dims[-1])})")
    zero = Constant(0.0)
    return ObstacleSpec(kind=definition.name, name=name, anchor=(zero, zero, zero),
                        dims=tuple(Constant(v) for v in dims), angles=(zero, zero, zero),
                        margin=margin, polygon=polygon, active=raw.active)


def _input_files(doc: _Document, base_dir: Path) -> tuple[str, ...]:
    """Every file the scenario reads beside itself (meshes, zones, intents), in order."""
    out = []
    for raw in doc.obstacles:
        if isinstance(raw, _Expanding):
            out.append(raw.file)
        elif (key := kind_of(raw.type).file) is not None:  # type: ignore[attr-defined]
            out.append(getattr(raw, key))
    return tuple(str(_input_path(file, base_dir)) for file in out)


#: what each expanding entry needs of the scenario beside its file
_NEEDS: dict[str, tuple[str, ...]] = {"zones": ("origin",),
                                      "operational_intent": ("origin", "start_time")}


def _expand(index: int, raw: _Expanding, doc: _Document, base_dir: Path) -> list[ObstacleSpec]:
    """The obstacles of one ``zones`` or ``operational_intent`` entry (their modules)."""
    from .intents import intent_specs
    from .zones import zone_specs

    kind = raw.type  # type: ignore[attr-defined]
    path = f"obstacles[{index}]"
    for needed in _NEEDS[kind]:
        if getattr(doc, needed) is None:
            why = ("its latitudes and longitudes are placed in the local frame at the origin"
                   if needed == "origin" else "its times are counted from start_time")
            raise _Rule(needed, f"is required by {path} (type {kind}): {why}")
    assert doc.origin is not None and set(_NEEDS) == set(EXPANDING_MODELS)
    entry = Entry(path=path, file=raw.file, target=_input_path(raw.file, base_dir),
                  prefix=raw.name if raw.name is not None else raw.file,
                  margin=float(raw.margin if raw.margin is not None else doc.safety.margin))
    place = Place(origin=Origin(lat=doc.origin.lat, lon=doc.origin.lon, alt=doc.origin.alt),
                  start_time=doc.start_time, units=doc.units, top=doc.space.height,
                  horizon=doc.grid.horizon)
    reader = zone_specs if kind == "zones" else intent_specs
    return reader(entry, place)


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


def _relation(o: ObstacleSpec, p: np.ndarray, t: float = 0.0) -> str:
    """How the point ``p`` (``(1, 3)``), held by obstacle ``o`` at ``t``, is held."""
    from ..geometry.world import World

    touching = not bool(np.asarray(World((replace(o, margin=0.0),)).points_free(p, t))[0])
    if touching or o.margin <= 0:
        return "is inside"
    return f"is closer than its margin {o.margin:g} to"


def _check_clearance(obstacles: tuple[ObstacleSpec, ...], where: list[str], start: Start,
                     goal: Goal) -> Any:
    """The start is free at its time (of the obstacles there then) and the goal is free of
    every static obstacle (each at least its margin away; one with a time window is not
    static: the vehicle may arrive outside it). ``where[i]``: the entry of obstacle
    ``i`` (``obstacles[3]``). Returns the scenario's :class:`World` (built once, here)."""
    if not obstacles:
        return None
    from ..geometry.world import World  # builds FCL objects: imported only when needed

    world = World(obstacles)
    p = np.array([[start.x, start.y, start.h]], dtype=float)
    held = world.obstacles_at(p[0], start.t)
    if held:
        i = held[0]
        raise _Rule(
            "start",
            f"start {_fmt_point(start.x, start.y, start.h)} {_relation(obstacles[i], p, start.t)}"
            f" obstacle"
            f" {obstacles[i].name!r} ({where[i]}) at t = {_show(start.t)}",
        )
    p = np.array([[goal.x, goal.y, goal.h]], dtype=float)
    held = [i for i in world.obstacles_at(p[0], 0.0, static_only=True)]
    if held:
        i = held[0]
        raise _Rule(
            "goal",
            f"goal {_fmt_point(goal.x, goal.y, goal.h)} {_relation(obstacles[i], p)} static"
            f" obstacle"
            f" {obstacles[i].name!r} ({where[i]})",
        )
    return world


def _check_start_believed(beliefs: list[Belief], where: list[str], start: Start) -> None:
    """The start is free of every forecast the planner believes at its time (one revealed
    by then is known as it is), as it is of the truth: a planner that believes it starts
    inside an obstacle has no plan to fly."""
    believed = [(b.forecast, w) for b, w in zip(beliefs, where, strict=True)
                if b.forecast is not None and not (b.reveal_at is not None
                                                   and b.reveal_at <= start.t)]
    if not believed:
        return
    from ..geometry.world import World

    p = np.array([[start.x, start.y, start.h]], dtype=float)
    held = World(tuple(f for f, _ in believed)).obstacles_at(p[0], start.t)
    if held:
        forecast, entry = believed[held[0]]
        raise _Rule(
            "start",
            f"start {_fmt_point(start.x, start.y, start.h)} {_relation(forecast, p, start.t)}"
            f" the forecast of obstacle {forecast.name!r} ({entry}.forecast) at"
            f" t = {_show(start.t)}: the planner would believe it starts inside an obstacle",
        )


#: how the contacts name a forecast (it has its obstacle's name)
FORECAST_LABEL = "{} (forecast)"


def _tracking(raw: Any) -> Tracking:
    """A document's ``tracking`` mapping as a :class:`Tracking` (none: no allowance)."""
    return Tracking() if raw is None else Tracking(raw.lateral, raw.vertical, raw.time)


def _allowances(doc: _Document, entries: list[int], names: list[str]) -> dict[str, Tracking]:
    """Each obstacle's tracking allowance (``entries``: the index of the obstacles entry
    each came from): its entry's ``tracking``, else ``safety.tracking``, else none."""
    return {name: _tracking(getattr(doc.obstacles[i], "tracking", None)
                            or doc.safety.tracking)
            for name, i in zip(names, entries, strict=True)}


def _tracked(spec: ObstacleSpec, allowance: Tracking, doc: _Document, i: int
             ) -> ObstacleSpec:
    """``spec``, of obstacles entry ``i``, as the plan keeps clear of it
    (:mod:`..geometry.tracking`)."""
    try:
        return with_tracking(spec, allowance, doc.grid.horizon)
    except TrackingError as exc:
        entry = f"obstacles[{i}]"
        field = f"{entry}.tracking.time" if getattr(doc.obstacles[i], "tracking", None) \
            is not None else "safety.tracking.time"
        raise _Rule(field, f"{exc} (obstacle {spec.name!r} of {entry})") from None


def _close_seams(obstacles: tuple[ObstacleSpec, ...], forecasts: tuple[ObstacleSpec, ...],
                 doc: _Document) -> tuple[tuple[ObstacleSpec, ...], tuple[ObstacleSpec, ...],
                                          ObstacleContacts]:
    """The obstacles and the forecasts with every seam closed, between two that touch or
    between one and the ground (:mod:`..geometry.contact`, PAPER-NOTES 13), so no
    flight passes along one; and those contacts by name (a forecast's as
    :data:`FORECAST_LABEL`). The truth and the forecasts are sealed together, so that
    every world made of some of them (the truth, or what the planner believes at any
    time) has its seams closed too: a hair or a lowered floor closes a seam whatever
    else is there."""
    every = obstacles + forecasts
    if not every:
        return obstacles, forecasts, ObstacleContacts()
    tolerance = contact_tolerance(doc.space.length, doc.space.width, doc.space.height)
    found = find_contacts(every, tolerance, doc.grid.horizon)
    specs, apart, down = sealed(every, found, tolerance)
    names = [o.name for o in obstacles] + [FORECAST_LABEL.format(f.name) for f in forecasts]
    contacts = ObstacleContacts(pairs=tuple((names[i], names[j]) for i, j in found.pairs),
                                grounded=tuple(names[i] for i in found.grounded),
                                kept_apart=tuple(names[i] for i in apart),
                                lowered=tuple(names[i] for i in down),
                                tolerance=tolerance, hair=tolerance)
    n = len(obstacles)
    return specs[:n], specs[n:], contacts


def _sealed_beliefs(beliefs: list[Belief], forecasts: tuple[ObstacleSpec, ...]
                    ) -> tuple[Belief, ...]:
    """The beliefs with their forecasts replaced, in order, by the sealed ones (an
    expanding entry has no forecast, so each forecast is one belief's)."""
    sealed_forecasts = iter(forecasts)
    return tuple(b if b.forecast is None else replace(b, forecast=next(sealed_forecasts))
                 for b in beliefs)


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
    where: list[str] = []  # the entry each obstacle came from
    at: list[int] = []  # ... and its index
    beliefs: list[Belief] = []
    believed_where: list[str] = []  # the entry each belief came from
    believed_at: list[int] = []  # ... and its index
    seen: dict[str, int] = {}
    for i, raw in enumerate(doc.obstacles):
        if isinstance(raw, _Expanding):
            specs = _expand(i, raw, doc, base_dir)
        else:
            specs = [_build_obstacle(i, raw, doc.grid, base_dir, doc.safety.margin)]

        forecast = partial(_build_forecast, i, doc, base_dir, specs[0].mesh if specs else None)
        for belief in beliefs_of(f"obstacles[{i}]", raw, specs, forecast):
            beliefs.append(belief)
            believed_where.append(f"obstacles[{i}]")
            believed_at.append(i)
        for spec in specs:
            if spec.name in seen:
                raise _Rule(
                    f"obstacles[{i}].name",
                    f"name {spec.name!r} is already used by obstacles[{seen[spec.name]}]",
                )
            seen[spec.name] = i
            obstacles.append(spec)
            where.append(f"obstacles[{i}]")
            at.append(i)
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
    start = _start_state(doc)
    goal = Goal(x=doc.goal.x, y=doc.goal.y, h=doc.goal.h, v=doc.goal.v)
    _check_cost_range(doc, vehicle.v_max)
    sensing = sensing_of(doc)
    forecasts = tuple(b.forecast for b in beliefs if b.forecast is not None)
    allowances = _allowances(doc, at, [o.name for o in obstacles])
    flown = None
    if any(not a.is_zero for a in allowances.values()):
        # the world a flown track is checked in: the margins alone, sealed on its own
        flown = _close_seams(tuple(obstacles), (), doc)[0]
        obstacles = [_tracked(o, allowances[o.name], doc, at[k])
                     for k, o in enumerate(obstacles)]
        forecast_at = [i for b, i in zip(beliefs, believed_at, strict=True)
                       if b.forecast is not None]
        forecasts = tuple(_tracked(f, allowances[f.name], doc, i)
                          for f, i in zip(forecasts, forecast_at, strict=True))
    sealed, sealed_forecasts, contacts = _close_seams(tuple(obstacles), forecasts, doc)
    world = _check_clearance(sealed, where, start, goal)
    believed = _sealed_beliefs(beliefs, sealed_forecasts)
    _check_start_believed(list(believed), believed_where, start)
    dw = doc.search.dynamic_weight
    scenario = Scenario(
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
        search=SearchSettings(
            weight=doc.search.weight,
            dynamic_weight=None
            if dw is None
            else DynamicWeight(far=dw.far, near=dw.near, radius=dw.radius),
        ),
        obstacles=sealed,
        margin=doc.safety.margin,
        tracking=_tracking(doc.safety.tracking),
        flown_obstacles=flown,
        origin=None if doc.origin is None
        else Origin(lat=doc.origin.lat, lon=doc.origin.lon, alt=doc.origin.alt),
        start_time=doc.start_time,
        input_files=_input_files(doc, base_dir),
        contacts=contacts,
        beliefs=believed,
        sensing=sensing,
    )
    if world is not None:  # the world the checks built is the scenario's (a cached property)
        scenario.__dict__["world"] = world
    return scenario
