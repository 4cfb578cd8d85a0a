"""The vehicle's state at one instant: where it is, how fast and which way it flies, and when.

A :class:`State` is what a flight starts from: a scenario's ``start`` (which
defaults to a start from no previous motion at t = 0) or, to replan in the
middle of a flight, the state of a trajectory at an instant
(:meth:`traj4d.trajectory.Trajectory.state_at`).

**Its rules** (a broken one raises :class:`StateError` naming the field):

* ``x, y, h`` (length units), ``v`` (length/s) and ``t`` (seconds on the
  scenario's clock, the same clock as the obstacles' motion and time windows)
  are finite numbers, and ``v >= 0``.
* ``heading`` is in **degrees clockwise from north** (the y axis), the
  convention of the scenario and result formats and of the verifier
  (``atan2(dx, dy)``): 0 north, 90 east. It lies in ``[0, 360)``; other values
  are refused, not wrapped, so that each direction has one spelling and a value
  written in another convention (counter-clockwise from east, say, or -180 .. 180)
  is caught rather than silently turned into some other direction.
  :func:`heading_of` gives the heading of a displacement in that range.
* ``path_angle`` is in degrees, positive climbing, within ``[-90, 90]``.
* Either may be ``None``: no direction known (a start with no previous motion).
  They are independent: a heading without a path angle constrains the turn and
  leaves the climb free.
* ``heading`` must be ``None`` when ``path_angle`` is +-90: vertical motion has
  no heading (docs/result-format.md, "Motion between samples").
* A heading (and a path angle) is allowed at ``v = 0``. The project's rules limit
  a turn at every sample whatever the speed there (the heading change per search
  step, eq. 38, and the refined yaw rate over the sample interval that leaves
  it), so a vehicle that has slowed to a standstill mid-flight still has the
  heading its next step is measured from; a start at rest from no previous
  motion simply gives ``None``.

Angles are degrees here, unlike the radians used inside the rest of the package:
a State is the value a caller writes and reads back when replanning, as in a
scenario file, and the range rules are exact in degrees (``[0, 360)``) where
they would not be in radians.

The rule a start heading adds to the search's first step is the successor
rule's own (``search/start.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import FieldRuleError

__all__ = ["State", "StateError", "heading_of", "path_angle_of"]


class StateError(FieldRuleError):
    """A state that breaks one of the module's rules: ``field`` and ``rule`` as in
    :class:`traj4d.errors.InputError` (the scenario loader adds the file)."""


def _number(field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise StateError(field, f"must be a number (got {type(value).__name__})")
    out = float(value)
    if not math.isfinite(out):
        raise StateError(field, f"must be a finite number (got {out!r})")
    return out


@dataclass(frozen=True, slots=True)
class State:
    """Position ``x, y, h``, speed ``v``, ``heading`` and ``path_angle`` (degrees, or
    None), time ``t`` (s); the rules are the module docstring's."""

    x: float
    y: float
    h: float
    v: float
    heading: float | None = None
    path_angle: float | None = None
    t: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "h", "v", "t"):
            object.__setattr__(self, name, _number(name, getattr(self, name)))
        if self.v < 0:
            raise StateError("v", f"must be >= 0 (got {self.v!r})")
        if self.heading is not None:
            heading = _number("heading", self.heading)
            if not 0.0 <= heading < 360.0:
                raise StateError("heading", "must be >= 0 and < 360 degrees, clockwise from"
                                            f" north (got {heading!r})")
            object.__setattr__(self, "heading", heading + 0.0)  # -0.0 is 0
        if self.path_angle is not None:
            angle = _number("path_angle", self.path_angle)
            if not -90.0 <= angle <= 90.0:
                raise StateError("path_angle", f"must be >= -90 and <= 90 degrees (got {angle!r})")
            object.__setattr__(self, "path_angle", angle)
            if abs(angle) == 90.0 and self.heading is not None:
                raise StateError("heading", f"must be None when path_angle is {angle!r}:"
                                            " vertical motion has no heading")

    @property
    def position(self) -> np.ndarray:
        """``(3,)`` the position ``x, y, h``."""
        return np.array([self.x, self.y, self.h])


def heading_of(dx: float, dy: float) -> float | None:
    """The heading (degrees clockwise from north, in ``[0, 360)``) of a horizontal
    displacement ``(dx, dy)``, or None for none (both 0)."""
    if dx == 0 and dy == 0:
        return None
    deg = math.degrees(math.atan2(dx, dy)) % 360.0
    return 0.0 if deg >= 360.0 else deg  # -1e-20 % 360 rounds to 360


def path_angle_of(dx: float, dy: float, dh: float) -> float | None:
    """The path angle (degrees, positive climbing) of a displacement, None for none."""
    horizontal = math.hypot(dx, dy)
    if horizontal == 0 and dh == 0:
        return None
    return math.degrees(math.atan2(dh, horizontal))
