"""Large YAML scenario files read fast, with exactly PyYAML's meaning, or not at all.

PyYAML is the reader of record (YAML 1.1, as the format says): its C parser
builds a Python object with marks for every event and node, which for a world
of 10,000 obstacles is 1.5 s before validation starts. rapidyaml parses the
same text in 0.04 s and writes it out as JSON, which the standard library reads
in 0.03 s. The two readers differ where YAML 1.1 and 1.2 differ (``yes``,
``010``, ``1e3``, ``~``), and rapidyaml's JSON keeps neither anchors, tags nor
merge keys, so the fast reader is used only where it provably gives what
PyYAML gives:

* the text holds none of ``&``, ``!``, ``<<``, tabs, directives or document
  markers, complex keys, block scalars, no value starts with ``*``, and no
  ``-.5`` (which rapidyaml writes as the number -0.5, PyYAML reads as a string);
* every string (key or value) is one that PyYAML, seeing it as a plain scalar,
  would also read as a string, so that a quoted ``'010'`` and a plain ``010``
  cannot be told apart and both go to PyYAML;
* every number is written in a form PyYAML reads as that same int or float;
* no mapping repeats a key (PyYAML's loader refuses it, with a line number).

Anything else, and any error, returns None, and PyYAML reads the file (so every
message about a broken file is PyYAML's). rapidyaml prints its parse errors on
the process's stderr, so that descriptor is pointed at /dev/null while it runs.
Only files of at least ``FAST_BYTES`` take this road: hand-written scenarios
keep the one reader.
"""

from __future__ import annotations

import json
import os
import re
from typing import Any

import yaml

FAST_BYTES = 256 * 1024  # files at least this large try the fast reader first

#: what the fast reader leaves to PyYAML: anchors, tags, merge keys, tabs,
#: directives and document markers, complex keys, aliases and block scalars
_LEFT_TO_PYYAML = re.compile(
    r"[&!\t]|<<|^[ ]*(?:%|---|\.\.\.|\?[ ]|\?$)|[:\[{,-][ ]*[*|>]"
    # rapidyaml writes -.5 as -0.5, a number, where PyYAML reads the string "-.5"
    r"|-\.[0-9]", re.MULTILINE)

_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_RESOLVER = yaml.resolver.Resolver()


class _Unsure(Exception):
    """The fast reader cannot promise PyYAML's reading."""


def _plain_tag(text: str) -> str:
    """The tag PyYAML gives a plain scalar of this text."""
    return _RESOLVER.resolve(yaml.ScalarNode, text, (True, False))


def _number(kind: str, convert):
    def parse(text: str):
        if _plain_tag(text) != kind:
            raise _Unsure
        return convert(text)
    return parse


def _refuse(_text: str):
    raise _Unsure


def _mapping(pairs: list[tuple[str, Any]]) -> dict:
    out = dict(pairs)
    if len(out) != len(pairs):
        raise _Unsure  # a repeated key: PyYAML names it
    return out


def _strings_are_strings(doc: Any) -> bool:
    """Whether every string of ``doc`` (keys too) reads as a string in PyYAML."""
    stack = [doc]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            for key, value in item.items():
                if _plain_tag(key) != _STR:
                    return False
                stack.append(value)
        elif isinstance(item, list):
            stack.extend(item)
        elif isinstance(item, str) and _plain_tag(item) != _STR:
            return False
    return True


def read_large_yaml(text: str) -> Any | None:
    """The document of ``text`` as PyYAML reads it, or None (then ask PyYAML)."""
    if len(text) < FAST_BYTES or _LEFT_TO_PYYAML.search(text):
        return None
    try:
        import ryml  # rapidyaml
    except ImportError:
        return None
    try:
        emitted = _quietly(lambda: ryml.emit_json(ryml.parse_in_arena(text.encode())))
        doc = json.loads(emitted, parse_int=_number(_INT, int),
                         parse_float=_number(_FLOAT, float), parse_constant=_refuse,
                         object_pairs_hook=_mapping)
    except Exception:  # noqa: BLE001 - whatever fails here (rapidyaml's ExceptionParse,
        return None  # bad JSON, _Unsure, deep nesting), PyYAML reads the file and says why
    return doc if _strings_are_strings(doc) else None


def _quietly(call):
    """``call()`` with file descriptor 2 on /dev/null (rapidyaml's error messages)."""
    try:
        saved = os.dup(2)
    except OSError:
        return call()
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
            return call()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
