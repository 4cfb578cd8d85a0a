"""Length units of scenario files and the one place they convert to and from metres.

A scenario's ``units`` (``ft`` or ``m``) hold for every length, speed and
acceleration in it; geography (WGS-84 heights, F3548 volumes, MAVLink missions)
is in metres. Every conversion goes through :data:`METRES_PER_UNIT`, so the
international foot (0.3048 m exactly) is written once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["METRES_PER_UNIT", "from_metres", "to_metres"]

#: metres in one length unit of a scenario (the international foot is exact)
METRES_PER_UNIT: dict[str, float] = {"ft": 0.3048, "m": 1.0}


def _factor(units: str) -> float:
    try:
        return METRES_PER_UNIT[units]
    except KeyError:
        names = ", ".join(METRES_PER_UNIT)
        raise ValueError(f"units must be one of {names} (got {units!r})") from None


def _as_float(value: Any) -> Any:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return np.asarray(value, dtype=float)


def to_metres(value: Any, units: str) -> Any:
    """``value`` (a number, or an array as a new float array) in ``units``, as metres."""
    return _as_float(value) * _factor(units)


def from_metres(value: Any, units: str) -> Any:
    """``value`` in metres (a number, or an array as a new float array), as ``units``."""
    return _as_float(value) / _factor(units)
