"""What a view shows, before any drawing: the trajectories, the obstacles, and their
state at every frame of the time slider.

A view is built from a plan's result (its coarse and refined trajectories), a
flight (``traj4d fly``: the flown trajectory, and the plans made on the way) or a
fleet (every vehicle's best trajectory). They are told apart by their shape, not
their class, because this package sits below ``traj4d.flight`` and
``traj4d.fleet``. Every quantity at a frame's instant comes from the result
format's time law (:meth:`Trajectory.position_at`, the speed linear in time
between samples), never from a straight interpolation of the samples, and the
obstacles from their own time functions and windows.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..trajectory import Trajectory

if TYPE_CHECKING:
    from ..geometry.motion import ObstacleSpec
    from ..scenario import Scenario

#: frames of the time slider unless asked otherwise: smooth enough to follow a mover,
#: small enough that a view of a long flight stays a few megabytes
DEFAULT_FRAMES = 121


@dataclass(frozen=True)
class Track:
    """A trajectory in the view: ``name`` (its legend entry), ``role`` (``coarse``,
    ``refined``, ``flown``, ``plan`` or ``vehicle``: how it is drawn) and whether a
    vehicle marker ``follows`` it along the time slider."""

    name: str
    trajectory: Trajectory
    role: str
    follows: bool


@dataclass(frozen=True)
class Endpoint:
    """A start or goal marker: ``label`` and its ``position (3,)``."""

    label: str
    position: np.ndarray


@dataclass(frozen=True)
class Scene:
    """Everything a view draws: its ``title``, ``units``, ``tracks``, the ``obstacles``
    (the scenario's; empty without one), ``endpoints`` and the scenario itself."""

    title: str
    units: str
    tracks: tuple[Track, ...]
    obstacles: tuple[ObstacleSpec, ...]
    endpoints: tuple[Endpoint, ...]
    scenario: Scenario | None

    @property
    def followed(self) -> tuple[Track, ...]:
        """The tracks a vehicle marker follows."""
        return tuple(t for t in self.tracks if t.follows)


def _scenario_of(scenario: Any) -> tuple[Scenario | None, Any]:
    """The scenario (the world's, for a fleet) and the fleet, if ``scenario`` is one."""
    if scenario is None:
        return None, None
    if isinstance(scenario, str | os.PathLike):
        from ..scenario import load_scenario

        return load_scenario(scenario), None
    if hasattr(scenario, "vehicles") and hasattr(scenario, "world"):
        return scenario.world, scenario
    if hasattr(scenario, "obstacles"):
        return scenario, None
    raise InputError("view", "scenario", "must be a Scenario, a Fleet, a scenario file or"
                     f" built-in name, or None (got {type(scenario).__name__})")


def _tracks_of(shown: Any) -> tuple[str, str, tuple[Track, ...]]:
    """``(kind, name, tracks)`` of a result, a flight or a fleet."""
    if hasattr(shown, "flown"):
        tracks = [Track("flown", shown.flown, "flown", True)]
        for i, plan in enumerate(shown.plans):
            if not plan.trajectory.is_empty:
                tracks.append(Track(f"plan {i} ({plan.reason}, {plan.kind})",
                                    plan.trajectory, "plan", False))
        return "flight", shown.scenario, tuple(tracks)
    results = getattr(shown, "results", None)
    if isinstance(results, Mapping):
        tracks = [Track(name, r.best, "vehicle", True) for name, r in results.items()
                  if not r.best.is_empty]
        fleet = getattr(shown, "fleet", "fleet")
        return "fleet", str(getattr(fleet, "name", fleet)), tuple(tracks)
    if hasattr(shown, "coarse") and hasattr(shown, "refined"):
        tracks = [Track(stage, getattr(shown, stage), stage, True)
                  for stage in ("refined", "coarse") if not getattr(shown, stage).is_empty]
        return "result", shown.scenario, tuple(tracks)
    raise InputError("view", "result", "must be a plan's Result, a Flight or a fleet result"
                     f" (got {type(shown).__name__})")


def build_scene(shown: Any, scenario: Any = None) -> Scene:
    """The :class:`Scene` of a result, flight or fleet result over ``scenario`` (a
    Scenario, a Fleet, a file or built-in name, or None for no obstacles)."""
    world, fleet = _scenario_of(scenario)
    kind, name, tracks = _tracks_of(shown)
    if not any(t.follows for t in tracks):
        raise InputError("view", "result", f"{name} has no trajectory to view")
    endpoints: list[Endpoint] = []
    if fleet is not None:
        for v in fleet.vehicles:
            s = v.scenario
            endpoints.append(Endpoint(f"{v.name} start", np.array([s.start.x, s.start.y,
                                                                   s.start.h])))
            endpoints.append(Endpoint(f"{v.name} goal", np.array([s.goal.x, s.goal.y,
                                                                  s.goal.h])))
    elif world is not None and kind != "fleet":
        endpoints += [Endpoint("start", np.array([world.start.x, world.start.y, world.start.h])),
                      Endpoint("goal", np.array([world.goal.x, world.goal.y, world.goal.h]))]
    else:
        for t in tracks:
            if t.follows:
                endpoints += [Endpoint(f"{t.name} start", t.trajectory.points[0]),
                              Endpoint(f"{t.name} end", t.trajectory.points[-1])]
    return Scene(
        title=f"{name} ({kind})",
        units=world.units if world is not None else "",
        tracks=tracks,
        obstacles=tuple(world.obstacles) if world is not None else (),
        endpoints=tuple(endpoints),
        scenario=world,
    )


def frame_times(scene: Scene, frames: int = DEFAULT_FRAMES) -> np.ndarray:
    """``frames`` instants evenly spaced from the first followed trajectory's start to
    the last one's end (at least 2; one instant when nothing moves in time)."""
    if frames < 2:
        raise InputError("view", "frames", f"must be at least 2 (got {frames!r})")
    starts = [float(t.trajectory.t[0]) for t in scene.followed]
    ends = [float(t.trajectory.t[-1]) for t in scene.followed]
    t0, t1 = min(starts), max(ends)
    if t1 <= t0:
        return np.array([t0])
    return np.linspace(t0, t1, frames)


@dataclass(frozen=True)
class VehicleStates:
    """A followed trajectory at every frame: ``positions (n, 3)``, ``speeds (n,)`` and
    ``clearance (n,)``, the distance to the nearest obstacle existing at that instant
    (NaN without obstacles)."""

    positions: np.ndarray
    speeds: np.ndarray
    clearance: np.ndarray


def vehicle_states(trajectory: Trajectory, times: np.ndarray,
                   scenario: Scenario | None) -> VehicleStates:
    """The vehicle on ``trajectory`` at each of ``times`` (:class:`VehicleStates`).

    The clearance is measured by the world (``traj4d.geometry.clearance``) at the
    vehicle's point at each instant: exact for a static obstacle, a proven lower
    bound for a moving one, only obstacles existing then counted."""
    positions = trajectory.position_at(times)
    speeds = trajectory.speed_at(times)
    clearance = np.full(len(times), np.nan)
    if scenario is not None and scenario.obstacles:
        world = scenario.world
        for n, t in enumerate(times):
            closest = world.clearance(np.array([t]), positions[n:n + 1],
                                      speeds[n:n + 1]).closest
            if closest is not None:
                clearance[n] = closest.distance
    return VehicleStates(positions, speeds, clearance)


def time_dependent(scene: Scene) -> tuple[ObstacleSpec, ...]:
    """The obstacles that move, change or come and go (every one not static)."""
    return tuple(o for o in scene.obstacles if not o.is_static)
