"""The vehicle's limits (paper eq. 37-38), speed limits possibly as fields over x, y, h."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .expressions import Expression


@dataclass(frozen=True, slots=True)
class SpeedField:
    """A speed limit: a constant, or an expression in world ``x, y, h``."""

    constant: float | None = None
    expression: Expression | None = None

    def __post_init__(self) -> None:
        if (self.constant is None) == (self.expression is None):
            raise ValueError("a SpeedField is either a constant or an expression")

    @classmethod
    def of(cls, value: float | Expression) -> SpeedField:
        if isinstance(value, Expression):
            if value.is_constant:
                return cls(constant=float(value.evaluate()))
            return cls(expression=value)
        return cls(constant=float(value))

    @property
    def is_constant(self) -> bool:
        return self.constant is not None

    @property
    def field(self) -> Expression:
        """The expression of a field that is not constant."""
        if self.expression is None:
            raise ValueError("a constant speed limit has no expression")
        return self.expression

    def value(self, x, y, h) -> np.ndarray:
        """Values at world points (arrays broadcast together)."""
        if self.constant is not None:
            shape = np.broadcast_shapes(np.shape(x), np.shape(y), np.shape(h))
            return np.full(shape, self.constant, dtype=float)
        return self.field.evaluate(x=x, y=y, h=h)

    def bounds(self, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
        """Guaranteed (min, max) over the world box ``lo <= (x, y, h) <= hi``."""
        if self.constant is not None:
            return self.constant, self.constant
        b_lo, b_hi = self.field.bounds(
            x=(lo[0], hi[0]), y=(lo[1], hi[1]), h=(lo[2], hi[2])
        )
        return float(b_lo), float(b_hi)

    def to_casadi(self, x, y, h):
        if self.constant is not None:
            return self.constant
        return self.expression.to_casadi(x=x, y=y, h=h)

    def describe(self) -> str:
        return f"{self.constant:g}" if self.constant is not None else self.field.source


@dataclass(frozen=True, slots=True)
class VehicleLimits:
    """Eq. 37-38. Angles and angular rates are stored in **radians** (the file uses degrees)."""

    v_min: SpeedField
    v_max: SpeedField
    a_min: float  # < 0
    a_max: float  # > 0
    yaw_rate_max: float  # rad/s
    climb_rate_max: float  # length/s
    max_path_angle: float  # rad: |dh| <= tan(max_path_angle) * horizontal step
    max_heading_change: float  # rad per step (eq. 38)

    @property
    def tan_path_angle(self) -> float:
        return math.tan(self.max_path_angle)
