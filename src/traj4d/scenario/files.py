"""Reading scenario files: YAML/JSON text, size guards, the header, built-in scenarios.

Pass 1 of loading (see :mod:`traj4d.scenario`), and :func:`load_scenario`,
which runs the three passes. The built-in scenarios are package data in
``traj4d/scenarios/`` (a folder beside this package).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError
from pydantic_core import PydanticCustomError

from ..errors import ScenarioError
from .broken import _Rule
from .document import _Document, _to_number
from .large_yaml import read_large_yaml
from .limits import FORMAT_VERSION, GRAVITY, MAX_DOCUMENT_NODES, MAX_FILE_BYTES
from .messages import _validation_error
from .model import Scenario
from .quoting import _show, _type_name, unique_keys
from .rules import _build


class _YamlLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """Safe YAML (no Python objects) that refuses duplicate keys."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    """PyYAML's mapping, refused when a key repeats (PyYAML keeps the last) or is not
    hashable. A mapping with as many entries as key nodes has no repeat, so the keys
    are looked at one by one only when there is one to name."""
    try:
        mapping = loader.construct_mapping(node, deep=deep)  # flattens merge keys first
    except yaml.constructor.ConstructorError as exc:
        if exc.problem != "found unhashable key":
            raise
        raise yaml.constructor.ConstructorError(
            None, None, "a key must be a plain value", exc.problem_mark) from None
    if len(mapping) != len(node.value):
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {_show(key)}", key_node.start_mark)
            seen.add(key)
    return mapping


_YamlLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _parse_text(text: str, file: str, is_json: bool) -> Any:
    """The document in ``text``; any syntax problem is one ScenarioError."""
    try:
        if is_json:
            return json.loads(text, object_pairs_hook=unique_keys)
        fast = read_large_yaml(text)  # a large file, when it means the same (large_yaml.py)
        if fast is not None:
            return fast
        return yaml.load(text, Loader=_YamlLoader)  # noqa: S506 - a safe loader
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            file, "", f"not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        ) from None
    except yaml.MarkedYAMLError as exc:
        problem = exc.problem or exc.context or "syntax error"
        mark = exc.problem_mark or exc.context_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise ScenarioError(file, "", f"not valid YAML: {problem}{where}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(file, "", f"not valid YAML: {exc}") from None
    except ValueError as exc:  # json duplicate keys
        raise ScenarioError(file, "", f"not valid JSON: {exc}") from None
    except RecursionError:
        raise ScenarioError(file, "", "document is nested too deeply") from None


_SCALARS = frozenset({float, int, str, bool, type(None)})


def _check_size(doc: Any, file: str) -> None:
    """Refuse documents with too many values, in time linear in the distinct nodes.

    YAML aliases let a small file expand into billions of values (an "alias
    bomb"); sizes are memoized per shared container, so counting never expands
    them. Scalars are counted where they stand (no memo, no stack entry): a
    10,000-obstacle file is counted in tens of milliseconds.
    """
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()

    def size(item: Any) -> int:
        key = id(item)
        known = sizes.get(key)
        if known is not None:
            return known
        if key in open_nodes:
            raise ScenarioError(file, "", "document refers to itself (recursive YAML alias)")
        open_nodes.add(key)
        total = 1
        for child in (item.values() if isinstance(item, Mapping) else item):
            kind = type(child)
            if kind is dict or kind is list or kind is tuple:
                total += size(child)
            elif kind in _SCALARS or not isinstance(child, Mapping):
                total += 1
            else:
                total += size(child)
        if total > MAX_DOCUMENT_NODES:
            raise ScenarioError(file, "", f"document holds more than {MAX_DOCUMENT_NODES:,} values")
        open_nodes.discard(key)
        sizes[key] = total
        return total

    if isinstance(doc, Mapping | list | tuple):
        try:
            size(doc)
        except RecursionError:
            raise ScenarioError(file, "", "document is nested too deeply") from None


def _read_file(path: Path, file: str) -> Any:
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        names = ", ".join(builtin_scenarios())
        raise ScenarioError(file, "", f"file not found (built-in scenarios: {names})") from None
    except OSError as exc:
        raise ScenarioError(file, "", f"cannot read file: {exc.strerror or exc}") from None
    if path.is_dir():
        raise ScenarioError(file, "", "is a directory, not a scenario file")
    if size > MAX_FILE_BYTES:
        raise ScenarioError(file, "", f"file is larger than {MAX_FILE_BYTES // 2**20} MiB")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(file, "", f"cannot read file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise ScenarioError(file, "", "not a text file (not UTF-8)") from None
    if not text.strip():
        raise ScenarioError(file, "", "file is empty")
    return _parse_text(text, file, path.suffix.lower() == ".json")


def _check_header(doc: Any, file: str) -> str:
    """Top level, ``format`` and ``units``: what decides how to read the rest."""
    if doc is None:
        raise ScenarioError(file, "", "file is empty (no document)")
    if not isinstance(doc, Mapping):
        raise ScenarioError(file, "", f"top level must be a mapping (got {_type_name(doc)})")
    if "format" not in doc:
        raise ScenarioError(
            file, "format", f"is required (this version reads format {FORMAT_VERSION})"
        )
    fmt = doc["format"]
    try:
        number = _to_number(fmt)
    except PydanticCustomError:
        number = None
    if number != FORMAT_VERSION:
        shown = _show(number) if number is not None else _show(fmt)
        raise ScenarioError(
            file,
            "format",
            f"unsupported format {shown}, this version reads format {FORMAT_VERSION}",
        )
    units = doc.get("units", "ft")
    if not isinstance(units, str) or units not in GRAVITY:
        raise ScenarioError(file, "units", f"must be ft or m (got {_show(units)})")
    return units


def _from_mapping(doc: Any, file: str, default_name: str, base_dir: Path) -> Scenario:
    _check_size(doc, file)
    units = _check_header(doc, file)
    try:
        model = _Document.model_validate(doc, context={"g": GRAVITY[units]})
    except ValidationError as exc:
        raise _validation_error(file, exc) from None
    try:
        return _build(model, file, default_name, base_dir)
    except _Rule as exc:
        raise ScenarioError(file, exc.field, exc.rule) from None


def _builtin_dir() -> Any:
    return resources.files("traj4d") / "scenarios"


#: how a built-in fleet file's name ends (docs/fleet-format.md); it is not a scenario
FLEET_SUFFIX = ".fleet.yaml"


def builtin_scenarios() -> dict[str, Path]:
    """The built-in scenarios (the paper's examples), by name -> file, sorted by name."""
    found = {
        entry.name[: -len(".yaml")]: Path(str(entry))
        for entry in _builtin_dir().iterdir()
        if entry.is_file() and entry.name.endswith(".yaml")
        and not entry.name.endswith(FLEET_SUFFIX)
    }
    return dict(sorted(found.items()))


def builtin_fleets() -> dict[str, Path]:
    """The built-in fleet files (``NAME.fleet.yaml`` beside the built-in scenarios), by
    name -> file, sorted by name."""
    found = {
        entry.name[: -len(FLEET_SUFFIX)]: Path(str(entry))
        for entry in _builtin_dir().iterdir()
        if entry.is_file() and entry.name.endswith(FLEET_SUFFIX)
    }
    return dict(sorted(found.items()))


def read_document(scenario: str | os.PathLike[str], /, *, source: str | None = None
                  ) -> tuple[Any, str, str, Path]:
    """The parsed, unvalidated document of a scenario file or built-in name, with the
    label its messages use, its default name and the folder its mesh files are in
    (what :func:`load_scenario` reads; for files that derive scenarios from one)."""
    return _read_named(scenario, builtin_scenarios(), source)


def read_fleet_document(fleet: str | os.PathLike[str], /, *, source: str | None = None
                        ) -> tuple[Any, str, str, Path]:
    """As :func:`read_document`, for a fleet file or a built-in fleet's name."""
    return _read_named(fleet, builtin_fleets(), source)


def _read_named(scenario: str | os.PathLike[str], builtins: dict[str, Path],
                source: str | None) -> tuple[Any, str, str, Path]:
    """The document of a file, or of the built-in file ``builtins`` names (a name is
    read as a built-in only when no file of that name exists)."""
    text = os.fspath(scenario)
    path = Path(text)
    is_name = isinstance(scenario, str) and os.sep not in text and path.suffix == ""
    if is_name and text in builtins and not path.is_file():
        file = builtins[text]
        label = source if source is not None else f"<builtin:{text}>"
        return _read_file(file, label), label, text, file.parent
    label = source if source is not None else text
    return _read_file(path, label), label, path.stem, path.parent


def load_scenario(
    scenario: str | os.PathLike[str] | Mapping[str, Any],
    /,
    *,
    source: str | None = None,
    base_dir: str | os.PathLike[str] | None = None,
) -> Scenario:
    """Read and validate a scenario (docs/scenario-format.md) into a frozen :class:`Scenario`.

    ``scenario`` is a path to a ``.yaml``/``.yml``/``.json`` file, the name of a
    built-in scenario (``paper-fig10``, see :func:`builtin_scenarios`), or an
    already-parsed mapping. ``source`` labels a mapping in messages (default
    ``<dict>``); ``base_dir`` is where a mapping's mesh files are looked up
    (default: the current directory). Any broken rule raises one
    :class:`ScenarioError` whose text names the file, the field and the rule.
    """
    if isinstance(scenario, Mapping):
        label = source if source is not None else "<dict>"
        folder = Path(base_dir) if base_dir is not None else Path.cwd()
        return _from_mapping(scenario, label, "unnamed", folder)
    if not isinstance(scenario, str | os.PathLike):
        raise ScenarioError(
            source or "<input>",
            "",
            f"expected a path, a built-in name or a mapping (got {_type_name(scenario)})",
        )
    doc, label, name, folder = read_document(scenario, source=source)
    return _from_mapping(doc, label, name, Path(base_dir) if base_dir is not None else folder)
