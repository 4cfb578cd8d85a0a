"""Large YAML scenario files read fast, with exactly PyYAML's meaning, or not at all.

PyYAML is the reader of record (YAML 1.1, as the format says): its C parser
builds a Python object with marks for every event and node, which for a world
of thousands of obstacles takes many times longer than rapidyaml parsing the
same text and writing it out as JSON for the standard library to read. The two
readers differ where YAML 1.1 and 1.2 differ (``yes``, ``010``, ``1e3``, ``~``,
and which characters break a line), and rapidyaml's JSON keeps neither anchors,
tags nor merge keys, so the fast reader is used only where it provably gives
what PyYAML gives:

* the text holds no character PyYAML's reader refuses (its own
  ``Reader.NON_PRINTABLE``: C0 and C1 controls, DEL, surrogates, U+FFFE,
  U+FFFF), none of the line breaks YAML 1.1 has beyond LF (a CR not followed
  by LF, U+0085, U+2028, U+2029: PyYAML ends comments and folds scalars there,
  rapidyaml does not) and no U+FEFF (each of PyYAML's two parsers skips it in
  places of its own); CRLF is read as LF first, as PyYAML reads it everywhere;
* the text holds none of ``&``, ``!``, ``%``, ``?``, ``<<``, ``\\``, tabs,
  document markers, block scalars, no value starts with ``*``, no ``-.5``
  (which rapidyaml writes as the number -0.5, PyYAML reads as a string), and
  every ``:`` stands between two characters of a scalar or ends a key before a
  space or a line end (where the three parsers agree on it); no backslash means
  no escapes, so every character of the document is one of the text's own,
  which the first rule has already looked at;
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

#: characters the fast reader leaves to PyYAML wherever they are: anchors, tags,
#: tabs, directives, complex keys, escapes (a string holding one goes to PyYAML too)
_LEFT_CHARS = "&!\t%?\\"
#: what PyYAML's reader refuses anywhere in a stream (its own pattern), and the ASCII
#: characters it accepts, taken from that pattern
_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE
_PRINTABLE_ASCII = bytes(c for c in range(128) if not _NON_PRINTABLE.match(chr(c)))
#: what PyYAML accepts but reads unlike rapidyaml: YAML 1.1's line breaks other than
#: LF (PyYAML's scanner breaks lines at each of "\r\n\x85\u2028\u2029"; CRLF is
#: made LF before this is looked for) and the byte order mark
_BREAKS_AND_BOM = "\r\x85\u2028\u2029\ufeff"
_MARKERS = re.compile(r"^(?:---|\.\.\.)", re.MULTILINE)  # document markers
_INDICATED = re.compile(r"[:\[{,-][ ]*[*|>]")  # an alias or a block scalar as a value
#: a ``:`` that starts a scalar or follows a space (PyYAML reads a value indicator
#: there in flow context, rapidyaml a plain scalar or a key), that ends a quoted key
#: without a space after it, or that is followed by a flow indicator (PyYAML's C
#: parser refuses ``[x:, 1]``, its Python one and rapidyaml read ``[{x: null}, 1]``)
_COLONS = re.compile(r""":(?:(?<=[\s\[{,:]:)|(?<=["']:)(?![ \n])|(?=[,\[\]{}]))""")


def _left_to_pyyaml(text: str) -> bool:
    """Whether ``text`` may hold YAML the fast reader does not read as PyYAML does
    (the characters of the module's first two rules, merge keys ``<<``, and ``-.5``,
    which rapidyaml writes as the number -0.5 where PyYAML reads a string). Plain
    ``in`` tests first, as they are the cheapest (one for a character wider than any
    of the text's is answered without a scan), then the patterns."""
    if any(c in text for c in _LEFT_CHARS) or "<<" in text or "-." in text:
        return True
    if any(c in text for c in _BREAKS_AND_BOM) or _refused_by_pyyaml(text):
        return True
    if _MARKERS.search(text) or _COLONS.search(text):
        return True
    return any(c in text for c in "*|>") and _INDICATED.search(text) is not None


def _refused_by_pyyaml(text: str) -> bool:
    """Whether PyYAML's reader refuses a character of ``text``. An ASCII text (which
    ``isascii`` tells without a scan) is looked at as bytes, deleting the accepted
    ones: the same answer as PyYAML's pattern, in a fraction of the time."""
    if text.isascii():
        return bool(text.encode("ascii").translate(None, _PRINTABLE_ASCII))
    return _NON_PRINTABLE.search(text) is not None


_STR = "tag:yaml.org,2002:str"
_FLOAT = "tag:yaml.org,2002:float"
#: PyYAML's own table of implicit tags for plain scalars, by first character
_IMPLICIT = yaml.resolver.Resolver.yaml_implicit_resolvers
#: a JSON string literal as rapidyaml writes it (escapes left as they are)
_JSON_STRING = re.compile(r'"((?:[^"\\]|\\.)*)"')
#: the commonest float, which PyYAML's float pattern always takes
_PLAIN_DECIMAL = re.compile(r"-?[0-9]+\.[0-9]+\Z")


class _Unsure(Exception):
    """The fast reader cannot promise PyYAML's reading."""


def _plain_tag(text: str) -> str:
    """The tag PyYAML gives a plain scalar of this text (``Resolver.resolve``)."""
    for tag, pattern in _IMPLICIT.get(text[0] if text else "", []) + _IMPLICIT.get(None, []):
        if pattern.match(text):
            return tag
    return _STR


def _float(text: str) -> float:
    if _PLAIN_DECIMAL.match(text) is None and _plain_tag(text) != _FLOAT:
        raise _Unsure  # 1e3, 1.5e3: strings to PyYAML
    return float(text)


def _refuse(_text: str):
    raise _Unsure


def _mapping(pairs: list[tuple[str, Any]]) -> dict:
    out = dict(pairs)
    if len(out) != len(pairs):
        raise _Unsure  # a repeated key: PyYAML names it
    return out


def _strings_are_strings(emitted: str) -> bool:
    """Whether every string of the JSON text (keys too) reads as a string in PyYAML
    (one with an escape is not looked into: PyYAML decides)."""
    for text in set(_JSON_STRING.findall(emitted)):
        if "\\" in text or _plain_tag(text) != _STR:
            return False
    return True


def read_large_yaml(text: str) -> Any | None:
    """The document of ``text`` as PyYAML reads it, or None (then ask PyYAML)."""
    if len(text) < FAST_BYTES:
        return None
    if "\r\n" in text:
        text = text.replace("\r\n", "\n")  # one line break to PyYAML, wherever it is
    if _left_to_pyyaml(text):
        return None
    try:
        import ryml  # rapidyaml
    except ImportError:
        return None
    try:
        emitted = _quietly(lambda: ryml.emit_json(ryml.parse_in_arena(text.encode())))
        if not _strings_are_strings(emitted):
            return None
        # a JSON integer is always one of PyYAML's decimal ints, with the same value
        return json.loads(emitted, parse_int=int, parse_float=_float, parse_constant=_refuse,
                          object_pairs_hook=_mapping)
    except Exception:  # noqa: BLE001 - whatever fails here (rapidyaml's ExceptionParse,
        return None  # bad JSON, _Unsure, deep nesting), PyYAML reads the file and says why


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
