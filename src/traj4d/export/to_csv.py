"""``csv``: one row per dense sample: t, x, y, h, v, and lat, lon, alt with an origin,
and the absolute time with a start_time.

Lengths are in the scenario's units; lat and lon in degrees, alt in metres above
the WGS-84 ellipsoid; ``time`` RFC 3339 UTC. Floats are written as Python
``repr`` (the shortest text that reads back to the same number).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from ..geography import format_instant, instant_at
from .source import Source

NEEDS: tuple[str, ...] = ()


def render(src: Source) -> str:
    s = src.samples
    columns = {"t": s.t, "x": s.x, "y": s.y, "h": s.h, "v": s.v}
    if s.lat is not None and s.lon is not None and s.alt is not None:
        columns.update(lat=s.lat, lon=s.lon, alt=s.alt)
    return csv_text(columns, src.scenario.start_time)


def csv_text(columns: dict[str, Any], start_time: datetime | None) -> str:
    """The ``columns`` (name -> values; ``t`` among them) as CSV, floats as Python
    ``repr``, and a ``time`` column (UTC, RFC 3339) when there is a ``start_time``."""
    n = len(columns["t"])
    rows = [[repr(float(c[i])) for c in columns.values()] for i in range(n)]
    header = list(columns)
    if start_time is not None:
        header.append("time")
        for row, t in zip(rows, columns["t"], strict=True):
            row.append(format_instant(instant_at(float(t), start_time)))
    lines = [",".join(header)] + [",".join(row) for row in rows]
    return "\n".join(lines) + "\n"
