"""The NLP's clock: the scenario seen from its start's instant.

The NLP counts time from its first node (``t = 0`` there, ``t_f`` at the goal),
and so do the parts that build it (the warm start's node times, the separating
planes' evaluation times of moving obstacles, the windows' pairing). A start at
``t0`` on the scenario's clock (a replanned flight) is brought to that clock
here, once, rather than in each part: :func:`on_start_clock` gives the scenario
whose every obstacle moves and exists at ``t - t0`` as the real one does at
``t``, whose horizon is the time left (``horizon - t0``) and whose start is at
``t = 0``; :func:`from_zero` moves a path's times to start at 0. The refined
samples are moved back by ``t0`` when they are made (:class:`.pieces.Pieces`'s
``start``), so the verifier checks them on the scenario's own clock.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..expressions import Expression
from ..geometry.motion import Constant, ObstacleSpec, TimeExpression, Track, TrackCoordinate
from ..scenario import Scenario
from ..trajectory import Trajectory


def on_start_clock(scenario: Scenario) -> Scenario:
    """``scenario`` with time counted from its start's ``t`` (itself when that is 0)."""
    t0 = scenario.start.t
    if t0 == 0:
        return scenario
    view = replace(
        scenario,
        start=replace(scenario.start, t=0.0),
        grid=replace(scenario.grid, horizon=scenario.grid.horizon - t0),
        obstacles=tuple(shifted_spec(o, t0) for o in scenario.obstacles),
    )
    view.__dict__["search_grid"] = scenario.search_grid  # the same grid (it has no clock)
    return view


def shifted_spec(spec: ObstacleSpec, t0: float) -> ObstacleSpec:
    """The obstacle whose state at ``t`` is ``spec``'s at ``t + t0``."""
    if spec.is_fixed and spec.active is None:
        return spec
    return replace(
        spec,
        anchor=tuple(shifted(f, t0) for f in spec.anchor),
        dims=tuple(shifted(f, t0) for f in spec.dims),
        angles=tuple(shifted(f, t0) for f in spec.angles),
        active=None if spec.active is None else (spec.active[0] - t0, spec.active[1] - t0),
    )


def shifted(f: Any, t0: float) -> Any:
    """The time function ``t -> f(t + t0)`` (of the kinds :mod:`traj4d.geometry.motion` has)."""
    if isinstance(f, Constant) or f.is_constant:
        return f
    if isinstance(f, TimeExpression):
        e = f.expression
        return TimeExpression(Expression(source=f"({e.source}) at t + {t0!r}",
                                         node=_substitute_t(e.node, t0), variables=e.variables))
    if isinstance(f, TrackCoordinate):
        track = f.track
        times = np.array(track.times, dtype=float) - t0
        times.setflags(write=False)
        return TrackCoordinate(Track(times=times, points=track.points), f.axis)
    raise TypeError(f"cannot move a {type(f).__name__} in time")


def _substitute_t(node: tuple, t0: float) -> tuple:
    """An expression tree (:mod:`traj4d.expressions`) with ``t`` replaced by ``t + t0``."""
    kind = node[0]
    if kind == "var":
        return ("+", node, ("num", float(t0))) if node[1] == "t" else node
    if kind == "num":
        return node
    if kind == "neg":
        return ("neg", _substitute_t(node[1], t0))
    if kind == "call":
        return ("call", node[1], tuple(_substitute_t(a, t0) for a in node[2]))
    return (kind, _substitute_t(node[1], t0), _substitute_t(node[2], t0))


def from_zero(path: Trajectory) -> Trajectory:
    """``path`` with its times moved to start at 0 (itself when they do)."""
    if path.is_empty or path.t[0] == 0:
        return path
    return Trajectory(path.t - path.t[0], path.x, path.y, path.h, path.v)
