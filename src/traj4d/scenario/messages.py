"""pydantic's validation errors -> one :class:`ScenarioError`: field path and rule.

The first error pydantic reports is translated into the format's own words
(``obstacles[3].semi_axes[1]: must be > 0 (got -1)``, ``unknown key ...; did
you mean 'radius'?``), whatever pydantic's own message says.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from ..errors import ScenarioError
from .document import _OBSTACLE_MODELS, _Document
from .quoting import _show, _type_name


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
