"""The batch spec (docs/batch-format.md): what to run, read and checked, expanded to runs.

A spec names ``scenarios`` (files, globs relative to the spec, built-in names,
generators), a grid of ``settings`` (each a list; their product is taken),
``repetitions`` and a ``task`` (``plan``, ``fly`` or ``fleet``). :func:`load_spec`
reads one; any broken rule raises one :class:`BatchSpecError` naming the spec file,
the field and the rule, as the scenario loader does. :meth:`BatchSpec.runs` lists
every run with the key that makes a batch resumable.
"""

from __future__ import annotations

import glob
import hashlib
import itertools
import json
import math
import os
from collections import Counter
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..scenario.quoting import _type_name
from .generate import GENERATORS, generate

TASKS = ("plan", "fly", "fleet")
TOP_KEYS = ("scenarios", "settings", "repetitions", "task")
#: each setting, the value used when the spec does not name it
SETTING_DEFAULTS: dict[str, Any] = {"weight": None, "time_limit": 60.0, "anytime": False,
                                    "margin": None, "refine": True}
#: the most runs one spec may expand to
MAX_RUNS = 1_000_000
MAX_GENERATED = 100_000


class BatchSpecError(InputError):
    """A batch spec breaks a rule of docs/batch-format.md."""


@dataclass(frozen=True)
class Settings:
    """One point of the settings grid: how each run of it is planned (None: the
    scenario's own weight or margin)."""

    weight: float | None
    time_limit: float
    anytime: bool
    margin: float | None
    refine: bool

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class ScenarioSource:
    """One scenario of a batch: what it is called in the database, how a worker gets
    it (a file's absolute path, a built-in's name, or the generated document itself)
    and the SHA-256 of its text."""

    label: str
    path: str | None
    document: dict[str, Any] | None
    sha256: str
    generator: str | None = None
    seed: int | None = None
    index: int | None = None


@dataclass(frozen=True)
class Run:
    """One run: a scenario, a point of the settings grid, a repetition; ``key`` is
    unique to the three and the experiment (a rerun of the spec finds it recorded)."""

    key: str
    scenario: ScenarioSource
    settings: Settings
    repetition: int


@dataclass(frozen=True)
class BatchSpec:
    file: str
    text: str
    task: str
    scenarios: tuple[ScenarioSource, ...]
    settings: tuple[Settings, ...]
    repetitions: int

    @cached_property
    def experiment_hash(self) -> str:
        """The SHA-256 of what the runs are (the task, the scenarios' names and contents,
        the settings grid), not of how many repetitions: a spec given one more repetition
        is the same experiment, and only its new runs are run. Computed once: every
        recorded run carries it, and it reads every scenario."""
        identity = {"task": self.task,
                    "scenarios": [[s.label, s.sha256] for s in self.scenarios],
                    "settings": [s.as_dict() for s in self.settings]}
        return _sha256(json.dumps(identity, sort_keys=True))

    def runs(self) -> Iterator[Run]:
        """Every run, scenario by scenario, then settings, then repetition."""
        experiment = self.experiment_hash
        grid = [(settings, settings.as_dict()) for settings in self.settings]
        for scenario in self.scenarios:
            for settings, values in grid:
                for repetition in range(self.repetitions):
                    identity = {"experiment": experiment, "scenario": scenario.label,
                                "sha256": scenario.sha256, "settings": values,
                                "repetition": repetition}
                    yield Run(_sha256(json.dumps(identity, sort_keys=True)), scenario,
                              settings, repetition)

    @property
    def run_count(self) -> int:
        return len(self.scenarios) * len(self.settings) * self.repetitions


def _sha256(text: str | bytes) -> str:
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def load_spec(path: str | os.PathLike[str]) -> BatchSpec:
    """Read and check the batch spec at ``path``; one :class:`BatchSpecError` on any
    broken rule (the scenarios it names are loaded too, so a bad one is found now)."""
    import yaml

    file = os.fspath(path)
    try:
        text = Path(file).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BatchSpecError(file, "", f"cannot read: {exc}") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise BatchSpecError(file, "", f"not valid YAML{where}: "
                                       f"{getattr(exc, 'problem', None) or exc}") from None
    return _Reader(file, Path(file).resolve().parent).spec(doc, text)


class _Reader:
    def __init__(self, file: str, folder: Path) -> None:
        self.file = file
        self.folder = folder

    def fail(self, field: str, rule: str) -> BatchSpecError:
        return BatchSpecError(self.file, field, rule)

    def spec(self, doc: Any, text: str) -> BatchSpec:
        if not isinstance(doc, dict):
            raise self.fail("", f"must be a mapping of {', '.join(TOP_KEYS)}"
                                f" (got {_type_name(doc)})")
        for key in doc:
            if key not in TOP_KEYS:
                raise self.fail(str(key), f"unknown key (the keys are {', '.join(TOP_KEYS)})")
        task = doc.get("task", "plan")
        if task not in TASKS:
            raise self.fail("task", f"must be one of {', '.join(TASKS)} (got {task!r})")
        repetitions = doc.get("repetitions", 1)
        if isinstance(repetitions, bool) or not isinstance(repetitions, int) or repetitions < 1:
            raise self.fail("repetitions", f"must be an integer >= 1 (got {repetitions!r})")
        settings = self.settings(doc.get("settings", {}), task)
        if "scenarios" not in doc:
            raise self.fail("scenarios", "is required: a list of files, globs, built-in names"
                                         " or generators")
        scenarios = self.scenarios(doc["scenarios"], task)
        total = len(scenarios) * len(settings) * repetitions
        if total > MAX_RUNS:
            raise self.fail("", f"expands to {total:,} runs, more than {MAX_RUNS:,}")
        return BatchSpec(self.file, text, task, scenarios, settings, repetitions)

    # -- settings --------------------------------------------------------------------

    def settings(self, doc: Any, task: str) -> tuple[Settings, ...]:
        if not isinstance(doc, dict):
            raise self.fail("settings", f"must be a mapping of lists (got {_type_name(doc)})")
        lists: dict[str, list[Any]] = {}
        for key, values in doc.items():
            if key not in SETTING_DEFAULTS:
                raise self.fail(f"settings.{key}", "unknown setting (the settings are"
                                                   f" {', '.join(SETTING_DEFAULTS)})")
            if not isinstance(values, list) or not values:
                raise self.fail(f"settings.{key}", f"must be a non-empty list (got"
                                                   f" {_type_name(values)}); the product is taken")
            lists[key] = [self.setting(key, v, f"settings.{key}[{i}]")
                          for i, v in enumerate(values)]
            if len(set(map(repr, lists[key]))) != len(lists[key]):
                raise self.fail(f"settings.{key}", "lists a value twice")
        if task != "plan" and any(lists.get("anytime", [False])):
            raise self.fail("settings.anytime", f"applies to task plan only (task {task})")
        if task == "fleet" and any(m is not None for m in lists.get("margin", [None])):
            raise self.fail("settings.margin", "applies to tasks plan and fly only (a fleet's"
                                               " margins are its world's)")
        names = list(SETTING_DEFAULTS)
        grid = itertools.product(*(lists.get(k, [SETTING_DEFAULTS[k]]) for k in names))
        # an anytime search chooses its own weights: its points of the grid take none
        points = [Settings(**dict(zip(names, values, strict=True))) for values in grid]
        points = [p for p in points if not (p.anytime and p.weight is not None)]
        if not points:
            raise self.fail("settings.anytime", "true with only weights given leaves no"
                                                " run: an anytime search chooses its own"
                                                " weights (add null to settings.weight)")
        return tuple(points)

    def setting(self, key: str, value: Any, field: str) -> Any:
        if key in ("anytime", "refine"):
            if not isinstance(value, bool):
                raise self.fail(field, f"must be true or false (got {value!r})")
            return value
        if value is None and key in ("weight", "margin"):
            return None
        if isinstance(value, bool) or not isinstance(value, int | float):
            extra = " or null (the scenario's own)" if key in ("weight", "margin") else ""
            raise self.fail(field, f"must be a number{extra} (got {_type_name(value)})")
        number = float(value)
        if key == "weight" and not (math.isfinite(number) and number > 0):
            raise self.fail(field, f"must be a finite number > 0 (got {value!r})")
        if key == "time_limit" and not (math.isfinite(number) and number > 0):
            raise self.fail(field, f"must be a finite number of seconds > 0 (got {value!r})")
        if key == "margin" and not (math.isfinite(number) and number >= 0):
            raise self.fail(field, f"must be a finite length >= 0 (got {value!r})")
        return number

    # -- scenarios -------------------------------------------------------------------

    def scenarios(self, doc: Any, task: str) -> tuple[ScenarioSource, ...]:
        if not isinstance(doc, list) or not doc:
            raise self.fail("scenarios", f"must be a non-empty list (got {_type_name(doc)})")
        found: list[ScenarioSource] = []
        for i, entry in enumerate(doc):
            field = f"scenarios[{i}]"
            if isinstance(entry, dict):
                found += self.generated(entry, field, task)
            elif isinstance(entry, str) and entry:
                found += self.named(entry, field, task)
            else:
                raise self.fail(field, "must be a path, a glob, a built-in name or"
                                       f" {{generator, seed, count}} (got {_type_name(entry)})")
        labels = [s.label for s in found]
        twice = sorted(x for x, n in Counter(labels).items() if n > 1)
        if twice:
            raise self.fail("scenarios", f"names {twice[0]!r} twice")
        return tuple(found)

    def generated(self, entry: dict, field: str, task: str) -> list[ScenarioSource]:
        keys = ("generator", "seed", "count")
        for key in entry:
            if key not in keys:
                raise self.fail(f"{field}.{key}", f"unknown key (a generator has"
                                                  f" {', '.join(keys)})")
        if task == "fleet":
            raise self.fail(field, "a generator makes scenarios, not fleets (task fleet)")
        name = entry.get("generator")
        if name not in GENERATORS:
            raise self.fail(f"{field}.generator", f"must be one of {', '.join(GENERATORS)}"
                                                  f" (got {name!r})")
        seed, count = entry.get("seed", 0), entry.get("count")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise self.fail(f"{field}.seed", f"must be an integer >= 0 (got {seed!r})")
        if isinstance(count, bool) or not isinstance(count, int) or not (
                1 <= count <= MAX_GENERATED):
            raise self.fail(f"{field}.count", f"must be an integer from 1 to {MAX_GENERATED:,}"
                                              f" (got {count!r})")
        out = []
        for index in range(count):
            document = generate(name, seed, index)
            text = json.dumps(document, sort_keys=True)
            out.append(ScenarioSource(document["name"], None, document, _sha256(text),
                                      generator=name, seed=seed, index=index))
        return out

    def named(self, entry: str, field: str, task: str) -> list[ScenarioSource]:
        from ..scenario.files import builtin_fleets, builtin_scenarios

        builtins = builtin_fleets() if task == "fleet" else builtin_scenarios()
        target = self.folder / entry
        if entry in builtins and not target.exists():
            files = [builtins[entry]]
            labels = [entry]
        elif glob.has_magic(entry):
            files = sorted(Path(p) for p in glob.glob(str(target), recursive=True))
            if not files:
                raise self.fail(field, f"the glob {entry!r} matches no file (relative to"
                                       f" {self.folder})")
            labels = [os.path.relpath(f, self.folder) for f in files]
        elif target.is_file():
            files, labels = [target], [entry]
        else:
            kind = "fleet" if task == "fleet" else "scenario"
            raise self.fail(field, f"{entry!r} is neither a file (relative to {self.folder})"
                                   f" nor a built-in {kind}")
        out = []
        for file, label in zip(files, labels, strict=True):
            self.check_loads(file, field, task)
            # a built-in goes by its name: every worker's traj4d holds it
            where = entry if files == [builtins.get(entry)] else str(file.resolve())
            out.append(ScenarioSource(label, where, None, _sha256(file.read_bytes())))
        return out

    def check_loads(self, file: Path, field: str, task: str) -> None:
        """A scenario (or fleet) that does not load is bad input of the spec, said now."""
        from ..fleet import load_fleet
        from ..scenario import load_scenario

        try:
            (load_fleet if task == "fleet" else load_scenario)(str(file))
        except InputError as exc:
            raise self.fail(field, f"{exc}") from None
