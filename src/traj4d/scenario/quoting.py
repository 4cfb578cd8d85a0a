"""How the loader's messages quote values: YAML-like, short and deterministic."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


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


def _fmt_point(*values: float) -> str:
    return "(" + ", ".join(_show(float(v)) for v in values) + ")"


def _count(n: float) -> str:
    """A count for a message: with thousands separators, or in e-notation when huge."""
    return f"{int(n):,}" if n < 1e18 else f"{n:.3g}"


def unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object from its ``(key, value)`` pairs, refusing a repeated key (a
    ``ValueError`` quoting it): JSON readers keep the last silently."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {_show(key)}")
        out[key] = value
    return out
