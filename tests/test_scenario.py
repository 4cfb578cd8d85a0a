"""Scenario loading and validation (docs/scenario-format.md).

Every rule of the format gets a test that a breaking file is refused with one
``ScenarioError`` whose text names the file, the field path and the rule. The
files in ``tests/data/bad/`` are the format's "Bad input" list, each with its
expected message in ``# expect-...`` comments; the other cases mutate a copy of
the paper's Fig. 10 scenario and write it to a temporary file.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from traj4d.errors import ScenarioError
from traj4d.geometry.motion import Constant, TimeExpression, TrackCoordinate
from traj4d.scenario import (
    Scenario,
    builtin_scenarios,
    format_scenario_summary,
    load_scenario,
)

DATA = Path(__file__).parent / "data" / "bad"
PAPER = ("paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14")


# -- helpers ---------------------------------------------------------------------


def base() -> dict[str, Any]:
    """A fresh, valid document: the paper's Fig. 10 file."""
    return yaml.safe_load(builtin_scenarios()["paper-fig10"].read_text())


def write(tmp_path: Path, doc: Any, name: str = "scen.yaml") -> Path:
    path = tmp_path / name
    if name.endswith(".json"):
        path.write_text(json.dumps(doc))
    else:
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def refused(scenario: Path | str | dict, /, **kwargs: Any) -> ScenarioError:
    """The single ScenarioError loading ``scenario`` raises (fails if it loads)."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario, **kwargs)
    return info.value


def best_time(fn, tries: int = 3) -> float:
    """The fastest of a few runs of ``fn`` (robust to a busy machine)."""
    best = math.inf
    for _ in range(tries):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def assert_message(err: ScenarioError, file: str, field: str, *rule_parts: str) -> None:
    text = str(err)
    assert err.file == file, text
    assert err.field == field, text
    prefix = f"{file}: {field}: " if field else f"{file}: "
    assert text.startswith(prefix), text
    for part in rule_parts:
        assert part in err.rule, f"{part!r} not in {text!r}"
    assert "\n" not in text and "Traceback" not in text


def mutated(tmp_path: Path, edit, name: str = "scen.yaml") -> tuple[Path, ScenarioError]:
    doc = base()
    edit(doc)
    path = write(tmp_path, doc, name)
    return path, refused(path)


def check(tmp_path: Path, edit, field: str, *rule_parts: str) -> ScenarioError:
    path, err = mutated(tmp_path, edit)
    assert_message(err, str(path), field, *rule_parts)
    return err


def loads(tmp_path: Path, edit) -> Scenario:
    doc = base()
    edit(doc)
    return load_scenario(write(tmp_path, doc))


def setter(*path_and_value: Any):
    *path, value = path_and_value

    def edit(doc: dict) -> None:
        cur = doc
        for key in path[:-1]:
            cur = cur[key]
        cur[path[-1]] = value

    return edit


def deleter(*path: Any):
    def edit(doc: dict) -> None:
        cur = doc
        for key in path[:-1]:
            cur = cur[key]
        del cur[path[-1]]

    return edit


def obstacle(spec: dict):
    """An edit appending one obstacle (index 6 in the Fig. 10 file)."""

    def edit(doc: dict) -> None:
        doc["obstacles"].append(spec)

    return edit


# -- the format's "Bad input" list, as files -------------------------------------------


def _bad_files() -> list[Path]:
    return sorted(DATA.glob("*.yaml"))


def _expectations(path: Path) -> tuple[str, list[str]]:
    field, rules = None, []
    for line in path.read_text().splitlines():
        if line.startswith("# expect-field:"):
            field = line.split(":", 1)[1].strip()
        elif line.startswith("# expect-rule:"):
            rules.append(line.split(":", 1)[1].strip())
    assert field is not None, f"{path.name} has no '# expect-field:' line"
    return field, rules


@pytest.mark.parametrize("path", _bad_files(), ids=lambda p: p.stem)
def test_bad_input_files(path: Path) -> None:
    field, rules = _expectations(path)
    err = refused(path)
    assert_message(err, str(path), field, *rules)


def test_bad_input_files_cover_the_format_list() -> None:
    names = {p.stem for p in _bad_files()}
    for needed in (
        "unknown-key",
        "missing-field",
        "wrong-type",
        "negative-size",
        "a-min-not-negative",
        "start-outside",
        "goal-outside",
        "start-in-obstacle",
        "goal-in-static-obstacle",
        "mesh-missing",
        "mesh-not-closed",
        "expression-unknown-name",
        "zones-linestring",
        "zones-unclosed-ring",
        "zones-self-intersecting",
        "zones-no-origin",
        "intent-time-reversed",
        "intent-no-start-time",
    ):
        assert needed in names


# -- the built-in paper scenarios ---------------------------------------------------------


def test_builtin_scenarios_lists_the_paper_files() -> None:
    found = builtin_scenarios()
    assert set(PAPER) <= set(found)
    assert list(found) == sorted(found)
    for name, path in found.items():
        assert path.is_file() and path.stem == name and path.suffix == ".yaml"


def test_every_builtin_loads() -> None:
    # other built-ins (e.g. with meshes under scenarios/meshes/) load as shipped
    for name in builtin_scenarios():
        assert load_scenario(name).source == f"<builtin:{name}>"


@pytest.mark.parametrize("name", PAPER)
def test_paper_scenarios_load_unchanged(name: str) -> None:
    s = load_scenario(name)
    assert s.name == name
    assert s.source == f"<builtin:{name}>"
    assert s.units == "ft" and s.g == 32.174
    assert (s.start.x, s.start.y, s.start.h, s.start.v) == (0, 0, 250, 60)
    assert (s.goal.x, s.goal.y, s.goal.h, s.goal.v) == (10000, 0, 250, None)
    assert (s.space.length, s.space.width, s.space.height) == (10000, 2500, 2500)
    g = s.grid
    assert (g.nx, g.ny, g.nh, g.nt, g.horizon, g.depth) == (30, 30, 30, 200, 200, 3)
    assert all(isinstance(v, int) for v in (g.nx, g.ny, g.nh, g.nt, g.depth))
    v = s.vehicle
    assert (v.a_min, v.a_max, v.climb_rate_max) == (-3.2174, 3.2174, 20)
    assert v.yaw_rate_max == pytest.approx(math.radians(40))
    assert v.max_path_angle == pytest.approx(math.radians(50))
    assert v.max_heading_change == pytest.approx(math.radians(30))
    assert v.tan_path_angle == pytest.approx(math.tan(math.radians(50)))
    assert v.v_min.is_constant and v.v_min.constant == 0
    assert [o.name for o in s.obstacles][:6] == ["E1", "E2-dome", "E3" if name != "paper-fig11"
                                                 else "E3-small", "E4", "Cu", "Cy-stadium"]
    # the same file by path gives the same scenario, labelled by its path
    path = builtin_scenarios()[name]
    by_path = load_scenario(path)
    assert by_path.source == str(path)
    assert dataclasses.replace(by_path, source=s.source) == s


def test_paper_scenarios_the_file_itself_loads_from_a_copy(tmp_path: Path) -> None:
    for name in PAPER:
        path = builtin_scenarios()[name]
        copy_path = tmp_path / f"{name}.yaml"
        copy_path.write_bytes(path.read_bytes())
        assert load_scenario(copy_path).name == name


def test_fig10_obstacles() -> None:
    s = load_scenario("paper-fig10")
    kinds = [o.kind for o in s.obstacles]
    assert kinds == ["ellipsoid"] * 4 + ["cuboid", "cylinder"]
    assert all(o.is_static for o in s.obstacles)
    e1 = s.obstacles[0]
    assert [f.c for f in e1.anchor] == [2000, 0, 0]
    assert [f.c for f in e1.dims] == [200, 1000, 200]
    assert [f.c for f in e1.angles] == [0, 0, 0]
    cy = s.obstacles[5]
    # its floor on the ground is lowered below it, its top kept (PAPER-NOTES 13)
    assert [f.c for f in cy.anchor] == [3000, 100, -2**-6]
    assert [f.c for f in cy.dims] == [500, 500, 250 + 2**-6]  # radius_bottom, radius_top, height
    assert s.cost.kd == 0.5 and s.cost.kt == 0.5
    assert s.search.weight == 100 and s.search.dynamic_weight is None


def test_fig11_cuboid_psi_in_radians() -> None:
    s = load_scenario("paper-fig11")
    cu = next(o for o in s.obstacles if o.name == "Cu")
    phi, theta, psi = (f.value(np.array(0.0)) for f in cu.angles)
    assert psi == pytest.approx(math.pi / 4)
    assert phi == 0 and theta == 0
    small = next(o for o in s.obstacles if o.name == "E3-small")
    assert [f.c for f in small.dims] == [50, 50, 50]


def test_fig12_mover() -> None:
    s = load_scenario("paper-fig12")
    mover = s.obstacles[-1]
    assert mover.name == "mover" and not mover.is_static
    x, y, h = mover.anchor
    assert isinstance(x, Constant) and isinstance(y, TimeExpression)
    assert float(y.value(np.array(10.0))) == pytest.approx(-900)
    assert np.allclose(y.value(np.array([0.0, 100.0])), [-1000, 0])
    lo, hi = y.bounds(np.array(0.0), np.array(20.0))
    assert float(lo) <= -1000 and float(hi) >= -800
    assert sum(not o.is_static for o in s.obstacles) == 1


def test_fig13_speed_field() -> None:
    s = load_scenario("paper-fig13")
    vmax = s.vehicle.v_max
    assert not vmax.is_constant
    assert float(vmax.value(0.0, 0.0, 250.0)) == pytest.approx(100)
    assert float(vmax.value(0.0, 1250.0, 250.0)) == pytest.approx(300)
    assert float(vmax.value(5000.0, -1250.0, 0.0)) == pytest.approx(300)
    assert (s.cost.kd, s.cost.kt, s.search.weight) == (0.01, 0.9, 1)


def test_scenario_objects_are_frozen() -> None:
    s = load_scenario("paper-fig10")
    for obj, attr in (
        (s, "name"),
        (s.start, "v"),
        (s.goal, "x"),
        (s.space, "length"),
        (s.grid, "nx"),
        (s.cost, "kd"),
        (s.search, "weight"),
        (s.vehicle, "a_max"),
        (s.obstacles[0], "name"),
    ):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, attr, 1)
    assert isinstance(s.obstacles, tuple)


def test_track_arrays_are_read_only(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "ellipsoid", "semi_axes": [1, 1, 1],
                                  "track": [[0, 9000, 1200, 300], [60, 6000, 0, 300]]}))
    track = s.obstacles[-1].anchor[0].track
    with pytest.raises(ValueError):
        track.times[0] = 5


def test_json_and_yaml_load_the_same(tmp_path: Path) -> None:
    for name in ("paper-fig12", "paper-fig13"):
        doc = yaml.safe_load(builtin_scenarios()[name].read_text())
        from_yaml = load_scenario(write(tmp_path, doc, f"{name}.yml"))
        json_path = write(tmp_path, doc, f"{name}.json")
        from_json = load_scenario(json_path)
        assert from_json.source == str(json_path)
        assert dataclasses.replace(from_json, source=from_yaml.source) == from_yaml


def test_mapping_input_and_source_label() -> None:
    s = load_scenario(base())
    assert s.source == "<dict>" and s.name == "paper-fig10"
    s = load_scenario(base(), source="mine.yaml")
    assert s.source == "mine.yaml"
    doc = base()
    doc["vehicle"]["a_min"] = 1
    err = refused(doc, source="mine.yaml")
    assert str(err).startswith("mine.yaml: vehicle.a_min: must be < 0")
    err = refused(doc)
    assert str(err).startswith("<dict>: vehicle.a_min:")


def test_name_is_optional(tmp_path: Path) -> None:
    doc = base()
    del doc["name"]
    assert load_scenario(write(tmp_path, doc, "my-case.yaml")).name == "my-case"


def test_optional_sections_default(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        del doc["search"], doc["obstacles"], doc["units"]

    s = loads(tmp_path, edit)
    assert s.search.weight == 1 and s.search.dynamic_weight is None
    assert s.obstacles == () and s.units == "ft"


def test_summary() -> None:
    text = format_scenario_summary(load_scenario("paper-fig12"))
    lines = text.splitlines()
    assert 4 <= len(lines) <= 8
    for part in ("paper-fig12", "ft", "(0, 0, 250)", "(10000, 0, 250)", "10000 x 2500 x 2500",
                 "30 x 30 x 30", "7 (5 ellipsoid, 1 cuboid, 1 cylinder)", "6 fixed, 1 moving",
                 "W = 100"):
        assert part in text, part
    assert "100 + 200" in format_scenario_summary(load_scenario("paper-fig13"))


# -- files and documents -------------------------------------------------------------------


def test_file_not_found(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    assert_message(refused(path), str(path), "", "file not found")
    assert_message(refused("paper-fig99"), "paper-fig99", "", "file not found", "paper-fig10")


def test_directory_refused(tmp_path: Path) -> None:
    assert_message(refused(tmp_path), str(tmp_path), "", "is a directory")


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("", "file is empty"),
        ("\n  \n", "file is empty"),
        ("# only a comment\n", "empty"),
        ("format: 1\nvehicle: [1, 2\n", "not valid YAML"),
        ("format: 1\n\tvehicle: {}\n", "not valid YAML"),
        ("- format: 1\n- name: x\n", "top level must be a mapping (got a list)"),
        ("just a sentence\n", "top level must be a mapping (got text)"),
        ("42\n", "top level must be a mapping (got a number)"),
        ("format: 1\nformat: 1\n", "duplicate key 'format'"),
        ("format: 1\na: &a [1, *a]\n", "refers to itself"),
    ],
)
def test_unreadable_documents(tmp_path: Path, text: str, rule: str) -> None:
    path = tmp_path / "doc.yaml"
    path.write_text(text)
    assert_message(refused(path), str(path), "", rule)


def test_not_yaml_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "doc.yaml"
    path.write_text("format: 1\nvehicle: [1, 2\n")
    assert "line" in refused(path).rule


def test_binary_file(tmp_path: Path) -> None:
    path = tmp_path / "doc.yaml"
    path.write_bytes(b"\x00\x01\xff\xfe\x00")
    assert_message(refused(path), str(path), "", "not a text file")


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ('{"format": 1, ', "not valid JSON"),
        ('{"format": 1, "format": 1}', "duplicate key 'format'"),
        ("[1, 2]", "top level must be a mapping"),
    ],
)
def test_bad_json(tmp_path: Path, text: str, rule: str) -> None:
    path = tmp_path / "doc.json"
    path.write_text(text)
    assert_message(refused(path), str(path), "", rule)


def test_yaml_alias_bomb_is_refused_fast(tmp_path: Path) -> None:
    lines = ["format: 1", "a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    assert_message(refused(path), str(path), "", "more than 1,000,000 values")
    assert best_time(lambda: refused(path)) < 0.5


def test_deep_nesting_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "deep.json"
    path.write_text('{"format": 1, "x": ' + "[" * 50000 + "]" * 50000 + "}")
    assert_message(refused(path), str(path), "")


def test_not_a_source() -> None:
    assert "expected a path" in refused(42).rule  # type: ignore[arg-type]


# -- format and units ---------------------------------------------------------------------


def test_format_required(tmp_path: Path) -> None:
    check(tmp_path, deleter("format"), "format", "is required")


@pytest.mark.parametrize("value", [2, 0, "2", 1.5, "one", True])
def test_format_other_numbers_refused(tmp_path: Path, value: Any) -> None:
    err = check(tmp_path, setter("format", value), "format", "unsupported format")
    assert err.rule.endswith("this version reads format 1")


def test_format_2_message(tmp_path: Path) -> None:
    check(tmp_path, setter("format", 2), "format",
          "unsupported format 2, this version reads format 1")


def test_format_checked_before_anything_else(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["format"] = 2
        doc["new_key_of_format_2"] = 1
        del doc["vehicle"]

    check(tmp_path, edit, "format", "unsupported format 2")


@pytest.mark.parametrize("value", ["km", "feet", 1, None])
def test_units_refused(tmp_path: Path, value: Any) -> None:
    check(tmp_path, setter("units", value), "units", "must be ft or m")


def test_units_metres_and_g(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["units"] = "m"
        doc["vehicle"]["a_max"] = 0.98
        doc["vehicle"]["v_max"] = "10 * g"

    s = loads(tmp_path, edit)
    assert s.units == "m" and s.g == 9.80665
    assert s.vehicle.v_max.constant == pytest.approx(98.0665)
    s = loads(tmp_path, setter("vehicle", "v_max", "3 * g + 0*x"))
    assert float(s.vehicle.v_max.value(0.0, 0.0, 0.0)) == pytest.approx(3 * 32.174)


# -- keys, types, numbers -------------------------------------------------------------------


def test_unknown_top_level_key(tmp_path: Path) -> None:
    check(tmp_path, setter("colour", "red"), "colour", "unknown key", "allowed:", "vehicle")


def test_unknown_key_suggests(tmp_path: Path) -> None:
    check(tmp_path, setter("vehicle", "v_maxx", 5), "vehicle.v_maxx", "unknown key",
          "did you mean 'v_max'")


def test_misspelt_key_reported_as_unknown_not_missing(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        ob = doc["obstacles"][0]
        ob["semi_axis"] = ob.pop("semi_axes")

    check(tmp_path, edit, "obstacles[0].semi_axis", "unknown key for an ellipsoid",
          "did you mean 'semi_axes'")


@pytest.mark.parametrize(
    ("path", "field"),
    [
        (("vehicle", "a_max"), "vehicle.a_max"),
        (("vehicle",), "vehicle"),
        (("start", "v"), "start.v"),
        (("goal", "h"), "goal.h"),
        (("space", "width"), "space.width"),
        (("grid", "depth"), "grid.depth"),
        (("cost", "kt"), "cost.kt"),
        (("obstacles", 0, "semi_axes"), "obstacles[0].semi_axes"),
        (("obstacles", 5, "radius_top"), "obstacles[5].radius_top"),
    ],
)
def test_missing_fields(tmp_path: Path, path: tuple, field: str) -> None:
    check(tmp_path, deleter(*path), field, "is required")


@pytest.mark.parametrize(
    ("path", "value", "field", "rule"),
    [
        (("vehicle", "a_max"), "fast", "vehicle.a_max", "must be a number (got 'fast')"),
        (("vehicle", "a_max"), True, "vehicle.a_max", "not a boolean"),
        (("vehicle", "a_max"), [1], "vehicle.a_max", "must be a number (got a list)"),
        (("vehicle", "a_max"), None, "vehicle.a_max", "must be a number (got null)"),
        (("vehicle", "a_max"), "0.1*g", "vehicle.a_max", "must be a number"),
        (("start", "x"), {"a": 1}, "start.x", "must be a number (got a mapping)"),
        (("vehicle",), [1, 2], "vehicle", "must be a mapping (got a list)"),
        (("space",), 5, "space", "must be a mapping (got a number)"),
        (("obstacles",), {"a": 1}, "obstacles", "must be a list (got a mapping)"),
        (("obstacles", 0), 5, "obstacles[0]", "must be a mapping"),
        (("obstacles", 0, "center"), "here", "obstacles[0].center", "must be a list (got text)"),
        (("obstacles", 0, "center"), [1, 2], "obstacles[0].center", "list of 3 items (got 2)"),
        (("obstacles", 0, "semi_axes"), [1, 2, 3, 4], "obstacles[0].semi_axes",
         "list of 3 items (got 4)"),
        (("obstacles", 0, "center", 1), True, "obstacles[0].center[1]", "number"),
        (("obstacles", 0, "name"), ["E1"], "obstacles[0].name", "must be text"),
        (("name",), {"x": 1}, "name", "must be text"),
        (("search", "weight"), "heavy", "search.weight", "must be a number"),
    ],
)
def test_wrong_types(tmp_path: Path, path: tuple, value: Any, field: str, rule: str) -> None:
    check(tmp_path, setter(*path, value), field, rule)


def test_numeric_strings_are_numbers(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["space"]["length"] = "1e4"  # PyYAML reads 1e4 as a string
        doc["vehicle"]["a_max"] = " 3.2174 "
        doc["grid"]["nt"] = "2e2"
        doc["obstacles"][0]["semi_axes"][0] = "2e2"

    s = loads(tmp_path, edit)
    assert s.space.length == 10000.0 and s.vehicle.a_max == 3.2174
    assert s.grid.nt == 200 and isinstance(s.grid.nt, int)
    assert s.obstacles[0].dims[0] == Constant(200.0)


def test_yaml_1e3_is_read_as_number(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    text = builtin_scenarios()["paper-fig10"].read_text().replace("length: 10000", "length: 1e4")
    path.write_text(text)
    assert load_scenario(path).space.length == 10000


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf"), "nan", "inf",
                                   "1e400", 10**400])
def test_non_finite_refused(tmp_path: Path, value: Any) -> None:
    check(tmp_path, setter("vehicle", "a_max", value), "vehicle.a_max", "finite")


def test_yaml_nan_and_inf_literals(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    text = builtin_scenarios()["paper-fig10"].read_text()
    path.write_text(text.replace("height: 2500", "height: .nan"))
    assert_message(refused(path), str(path), "space.height", "finite number")
    path.write_text(text.replace("semi_axes: [200, 1000, 200]", "semi_axes: [200, .inf, 200]"))
    assert_message(refused(path), str(path), "obstacles[0].semi_axes[1]", "finite number")


def test_first_error_only_and_deterministic(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["vehicle"]["a_min"] = 1
        doc["grid"]["nx"] = 0
        doc["obstacles"][2]["semi_axes"][0] = -1

    messages = {str(mutated(tmp_path, edit)[1]) for _ in range(3)}
    assert len(messages) == 1
    assert "vehicle.a_min" in messages.pop()


# -- vehicle ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "value", "rule"),
    [
        ("a_min", 0, "must be < 0 (got 0)"),
        ("a_min", 3, "must be < 0 (got 3)"),
        ("a_max", 0, "must be > 0 (got 0)"),
        ("a_max", -1, "must be > 0 (got -1)"),
        ("v_min", -1, "must be >= 0 (got -1)"),
        ("v_max", 0, "must be > 0 (got 0)"),
        ("yaw_rate_max", 0, "must be > 0 (got 0)"),
        ("climb_rate_max", -20, "must be > 0 (got -20)"),
        ("max_path_angle", 0, "must be > 0 and < 90 (got 0)"),
        ("max_path_angle", 90, "must be > 0 and < 90 (got 90)"),
        ("max_heading_change", 0, "must be > 0 and <= 180 (got 0)"),
        ("max_heading_change", 181, "must be > 0 and <= 180 (got 181)"),
    ],
)
def test_vehicle_ranges(tmp_path: Path, key: str, value: float, rule: str) -> None:
    check(tmp_path, setter("vehicle", key, value), f"vehicle.{key}", rule)


def test_heading_change_180_allowed(tmp_path: Path) -> None:
    s = loads(tmp_path, setter("vehicle", "max_heading_change", 180))
    assert s.vehicle.max_heading_change == pytest.approx(math.pi)


def test_v_max_must_exceed_v_min(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["vehicle"]["v_min"] = 100
        doc["start"]["v"] = 100

    check(tmp_path, edit, "vehicle.v_max", "must be > v_min 100 (got 100)")


def test_v_max_field_negative_somewhere(tmp_path: Path) -> None:
    check(tmp_path, setter("vehicle", "v_max", "100 - 200 * abs(2 * y / 2500)"),
          "vehicle.v_max", "must be > 0 everywhere in the space", "at (x, y, h)")


def test_v_max_field_below_v_min_field(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["vehicle"]["v_min"] = "20 + y / 100"  # 7.5 .. 32.5
        doc["vehicle"]["v_max"] = "40 - y / 100"  # 27.5 .. 52.5: below v_min at y > 1000

    check(tmp_path, edit, "vehicle.v_max", "must be >= v_min everywhere")


def test_v_min_field_negative_somewhere(tmp_path: Path) -> None:
    check(tmp_path, setter("vehicle", "v_min", "y / 100"), "vehicle.v_min",
          "must be >= 0 everywhere in the space")


def test_speed_field_not_finite(tmp_path: Path) -> None:
    check(tmp_path, setter("vehicle", "v_max", "100 + sqrt(y)"), "vehicle.v_max",
          "must be finite everywhere")


def test_speed_field_that_bounds_cannot_prove_but_grid_allows(tmp_path: Path) -> None:
    # interval bounds of y - y + 100 are wide; the grid samples are all 100
    s = loads(tmp_path, setter("vehicle", "v_max", "y - y + 100"))
    assert float(s.vehicle.v_max.value(1.0, 2.0, 3.0)) == pytest.approx(100)


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("100 + t", "unknown name 't'"),
        ("100 + speed", "unknown name 'speed'"),
        ("__import__('os')", "unknown function '__import__'"),
        ("__import__('os').system('true')", "only plain function names"),
        ("(1).__class__", "not allowed"),
        ("100 +", "cannot parse"),
        ("lambda: 1", "not allowed"),
    ],
)
def test_speed_expression_whitelist(tmp_path: Path, text: str, rule: str) -> None:
    check(tmp_path, setter("vehicle", "v_max", text), "vehicle.v_max", rule)


def test_start_speed_within_limits(tmp_path: Path) -> None:
    check(tmp_path, setter("start", "v", 120), "start.v",
          "must be within [v_min, v_max] = [0, 100] at the start (got 120)")
    check(tmp_path, setter("start", "v", -1), "start.v", "must be >= 0")


def test_start_speed_within_field_at_start(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["vehicle"]["v_max"] = "100 + 200 * abs(2 * y / 2500)"
        doc["start"]["v"] = 150  # v_max at the start (y = 0) is 100

    check(tmp_path, edit, "start.v", "[0, 100] at the start (got 150)")


def test_start_speed_above_v_min(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["vehicle"]["v_min"] = 70

    check(tmp_path, edit, "start.v", "[70, 100]", "(got 60)")


def test_goal_speed(tmp_path: Path) -> None:
    check(tmp_path, setter("goal", "v", 150), "goal.v", "at the goal (got 150)")
    s = loads(tmp_path, setter("goal", "v", 50))
    assert s.goal.v == 50
    assert loads(tmp_path, setter("goal", "v", None)).goal.v is None


# -- space, start and goal ------------------------------------------------------------------


@pytest.mark.parametrize("key", ["length", "width", "height"])
def test_space_sizes_positive(tmp_path: Path, key: str) -> None:
    check(tmp_path, setter("space", key, 0), f"space.{key}", "must be > 0 (got 0)")


def test_eq28_length_covers_start_goal_distance(tmp_path: Path) -> None:
    check(tmp_path, setter("space", "length", 9000), "goal", "outside the space",
          "space.length 9000", "eq. 28")


def test_eq29_height_covers_start_and_goal(tmp_path: Path) -> None:
    check(tmp_path, setter("start", "h", 2600), "start.h", "outside the space",
          "space.height 2500", "eq. 29")
    check(tmp_path, setter("goal", "h", 2501), "goal.h", "outside the space", "eq. 29")


def test_below_ground_refused(tmp_path: Path) -> None:
    check(tmp_path, setter("start", "h", -1), "start.h", "below the ground")
    check(tmp_path, setter("goal", "h", -0.5), "goal.h", "below the ground")


def test_start_on_the_ground_is_fine(tmp_path: Path) -> None:
    assert loads(tmp_path, setter("start", "h", 0)).start.h == 0


def test_search_frame_follows_start_goal_direction(tmp_path: Path) -> None:
    # a goal due north-east at distance 10000 fits a 10000-long space: the frame turns
    def edit(doc: dict) -> None:
        d = 10000 / math.sqrt(2)
        doc["start"].update(x=1000, y=1000)
        doc["goal"].update(x=1000 + d, y=1000 + d)
        doc["obstacles"] = []

    s = loads(tmp_path, edit)
    assert s.goal.x == pytest.approx(1000 + 10000 / math.sqrt(2))

    def too_far(doc: dict) -> None:
        edit(doc)
        doc["goal"].update(x=9000, y=9000)

    check(tmp_path, too_far, "goal", "outside the space", "eq. 28")


def test_coincident_start_and_goal_take_x_east(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["goal"].update(x=0, y=0, h=500)
        doc["obstacles"] = []

    s = loads(tmp_path, edit)
    assert (s.goal.x, s.goal.y, s.goal.h) == (0, 0, 500)


# -- grid -------------------------------------------------------------------------------


@pytest.mark.parametrize("key", ["nx", "ny", "nh", "nt", "depth"])
@pytest.mark.parametrize("value", [0, -3, 2.5, "many", True])
def test_grid_counts_positive_integers(tmp_path: Path, key: str, value: Any) -> None:
    check(tmp_path, setter("grid", key, value), f"grid.{key}", "must be a positive integer")


def test_grid_count_as_integral_float(tmp_path: Path) -> None:
    s = loads(tmp_path, setter("grid", "nx", 30.0))
    assert s.grid.nx == 30 and isinstance(s.grid.nx, int)


def test_horizon_positive(tmp_path: Path) -> None:
    check(tmp_path, setter("grid", "horizon", 0), "grid.horizon", "must be > 0 (got 0)")


@pytest.mark.parametrize("value", ["1e12", 10**12, 10**30])
def test_grid_too_large_refused_before_allocating(tmp_path: Path, value: Any) -> None:
    err = check(tmp_path, setter("grid", "nx", value), "grid", "too large for this machine",
                "(nx+1) x (Y lines) x (altitude levels)", "20,000,000")
    assert "spatial points" in err.rule
    doc = base()
    doc["grid"]["nx"] = value
    assert best_time(lambda: refused(doc)) < 0.5


def test_grid_nt_too_large(tmp_path: Path) -> None:
    check(tmp_path, setter("grid", "nt", 100_001), "grid.nt", "100,000", "(got 100,001)")


def test_grid_depth_too_large(tmp_path: Path) -> None:
    check(tmp_path, setter("grid", "depth", 9), "grid.depth", "must be <= 8 (got 9)")


def test_grid_states_too_many(tmp_path: Path) -> None:
    # 31^3 spatial points are fine, 31^3 * 100,001 states are not
    check(tmp_path, setter("grid", "nt", 100_000), "grid",
          "(nx+1) x (Y lines) x (altitude levels) x (nt+1)",
          "2,979,129,791", "2,000,000,000")


def test_largest_allowed_grid_loads_fast(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["grid"].update(nx=299, ny=299, nh=199, nt=20)  # 18M points
        doc["vehicle"]["v_max"] = "100 + 200 * abs(2 * y / 2500)"

    assert loads(tmp_path, edit).grid.nx == 299
    assert best_time(lambda: loads(tmp_path, edit)) < 1.0


# -- cost and search ----------------------------------------------------------------------


def test_cost_weights(tmp_path: Path) -> None:
    check(tmp_path, setter("cost", "kd", -0.1), "cost.kd", "must be >= 0 (got -0.1)")
    check(tmp_path, setter("cost", {"kd": 0, "kt": 0}), "cost", "must not both be 0")
    assert loads(tmp_path, setter("cost", {"kd": 0, "kt": 1})).cost.kd == 0


def test_search_weight(tmp_path: Path) -> None:
    check(tmp_path, setter("search", "weight", 0), "search.weight", "must be > 0 (got 0)")
    check(tmp_path, setter("search", "weight", -2), "search.weight", "must be > 0 (got -2)")


def test_dynamic_weight(tmp_path: Path) -> None:
    dw = {"far": 100, "near": 1, "radius": 1500}
    s = loads(tmp_path, setter("search", {"dynamic_weight": dw}))
    assert s.search.dynamic_weight is not None
    assert (s.search.dynamic_weight.far, s.search.dynamic_weight.near) == (100, 1)
    for key in ("far", "near", "radius"):
        bad = dict(dw, **{key: 0})
        check(tmp_path, setter("search", {"dynamic_weight": bad}),
              f"search.dynamic_weight.{key}", "must be > 0 (got 0)")
    check(tmp_path, setter("search", {"dynamic_weight": {"far": 1, "near": 1}}),
          "search.dynamic_weight.radius", "is required")


# -- obstacles ----------------------------------------------------------------------------


def test_obstacle_type(tmp_path: Path) -> None:
    check(tmp_path, setter("obstacles", 0, "type", "sphere"), "obstacles[0].type",
          "must be one of ellipsoid, cuboid, cylinder, pyramid, mesh, prism, zones,"
          " operational_intent (got 'sphere')")
    check(tmp_path, deleter("obstacles", 0, "type"), "obstacles[0].type", "is required")


@pytest.mark.parametrize(
    ("index", "key", "value", "kind"),
    [
        (5, "psi", 10, "cylinder"),  # cylinders take phi and theta only
        (0, "size", [1, 2, 3], "ellipsoid"),
        (4, "semi_axes", [1, 2, 3], "cuboid"),
        (5, "center", [1, 2, 3], "cylinder"),
        (0, "base", [1, 2, 3], "ellipsoid"),
    ],
)
def test_obstacle_fields_per_kind(tmp_path: Path, index: int, key: str, value: Any,
                                  kind: str) -> None:
    check(tmp_path, setter("obstacles", index, key, value), f"obstacles[{index}].{key}",
          f"unknown key for a{'n' if kind[0] in 'aeiou' else ''} {kind}")


def test_mesh_takes_position_not_center(tmp_path: Path) -> None:
    check(tmp_path, obstacle({"type": "mesh", "file": "x.stl", "center": [0, 0, 0]}),
          "obstacles[6].center", "unknown key for a mesh", "position")


@pytest.mark.parametrize(
    ("spec", "field", "rule"),
    [
        ({"type": "ellipsoid", "center": [0, 0, 0], "semi_axes": [1, -5, 1]},
         "semi_axes[1]", "must be > 0 (got -5)"),
        ({"type": "cuboid", "center": [0, 0, 0], "size": [1, 1, 0]}, "size[2]", "> 0 (got 0)"),
        ({"type": "cylinder", "base": [0, 0, 0], "radius_bottom": 0, "radius_top": 1,
          "height": 1}, "radius_bottom", "must be > 0 (got 0)"),
        ({"type": "cylinder", "base": [0, 0, 0], "radius_bottom": 1, "radius_top": -1,
          "height": 1}, "radius_top", "must be >= 0 (got -1)"),
        ({"type": "cylinder", "base": [0, 0, 0], "radius_bottom": 1, "radius_top": 1,
          "height": -2}, "height", "must be > 0 (got -2)"),
        ({"type": "pyramid", "base": [0, 0, 0], "base_size": [400, 0], "height": 300},
         "base_size[1]", "must be > 0 (got 0)"),
        ({"type": "pyramid", "base": [0, 0, 0], "base_size": [400, 400], "height": 0},
         "height", "must be > 0 (got 0)"),
        ({"type": "pyramid", "base": [0, 0, 0], "base_size": [400], "height": 1},
         "base_size", "must be a list of 2 items (got 1)"),
        ({"type": "mesh", "file": "m.stl", "position": [0, 0, 0], "scale": 0}, "scale",
         "must be > 0 (got 0)"),
    ],
)
def test_obstacle_sizes(tmp_path: Path, spec: dict, field: str, rule: str) -> None:
    check(tmp_path, obstacle(spec), f"obstacles[6].{field}", rule)


def test_cone_with_radius_top_zero(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "cylinder", "base": [6000, 800, 0],
                                  "radius_bottom": 100, "radius_top": 0, "height": 50}))
    # on the ground: its floor is lowered below it along its side (PAPER-NOTES 13)
    rb, rt, height = (f.c for f in s.obstacles[-1].dims)
    assert rt == 0 and rb / height == 100 / 50 and 50 < height < 50.1


def test_pyramid_loads(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "pyramid", "name": "P", "base": [6000, 500, 0],
                                  "base_size": [400, 300], "height": 300, "psi": 90}))
    p = s.obstacles[-1]
    # on the ground: its floor is lowered below it along its sides (PAPER-NOTES 13)
    a, b, height = (f.c for f in p.dims)
    assert p.kind == "pyramid" and 300 < height < 300.1
    assert a / height == pytest.approx(400 / 300) and b / height == pytest.approx(1.0)
    assert p.angles[2].c == pytest.approx(math.pi / 2)


def test_default_names_and_duplicates(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "ellipsoid", "center": [0, 2000, 0],
                                  "semi_axes": [1, 1, 1]}))
    assert s.obstacles[-1].name == "ellipsoid-6"
    check(tmp_path, setter("obstacles", 1, "name", "E1"), "obstacles[1].name",
          "'E1' is already used by obstacles[0]")


def test_anchor_required(tmp_path: Path) -> None:
    check(tmp_path, deleter("obstacles", 0, "center"), "obstacles[0].center",
          "is required (or give a track)")
    check(tmp_path, deleter("obstacles", 5, "base"), "obstacles[5].base", "is required")


def test_angles_are_converted_to_radians(tmp_path: Path) -> None:
    def edit(doc: dict) -> None:
        doc["obstacles"][4].update(phi=10, theta="20", psi="45 + t")

    s = loads(tmp_path, edit)
    phi, theta, psi = s.obstacles[4].angles
    assert phi == Constant(math.radians(10)) and theta == Constant(math.radians(20))
    assert isinstance(psi, TimeExpression)
    assert float(psi.value(np.array(0.0))) == pytest.approx(math.pi / 4)
    assert float(psi.value(np.array(45.0))) == pytest.approx(math.pi / 2)
    lo, hi = psi.bounds(np.array(0.0), np.array(45.0))
    assert float(lo) <= math.pi / 4 + 1e-12 and float(hi) >= math.pi / 2 - 1e-12
    assert not s.obstacles[4].is_static


def test_constant_expression_is_a_constant(tmp_path: Path) -> None:
    s = loads(tmp_path, setter("obstacles", 0, "semi_axes", ["100 * 2", "2 * pi", 200]))
    a, b, _ = s.obstacles[0].dims
    assert a == Constant(200.0) and b.c == pytest.approx(2 * math.pi)
    assert s.obstacles[0].is_static


def test_sizes_may_be_expressions_in_t(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "cylinder", "base": [6000, 800, 0],
                                  "radius_bottom": "100 + t", "radius_top": "50 * (1 + sin(t))",
                                  "height": "max(10, 300 - t)", "theta": "sin(t / 10)"}))
    rb, rt, height = s.obstacles[-1].dims
    assert float(rb.value(np.array(5.0))) == pytest.approx(105)
    assert float(height.value(np.array(295.0))) == pytest.approx(10)
    assert not s.obstacles[-1].is_static


def test_moving_size_must_stay_positive_over_horizon(tmp_path: Path) -> None:
    check(tmp_path, setter("obstacles", 0, "semi_axes", [200, "1000 - 10 * t", 200]),
          "obstacles[0].semi_axes[1]", "must be > 0 for 0 <= t <= 200", "at t = 100")
    check(tmp_path, obstacle({"type": "cylinder", "base": [6000, 800, 0], "radius_bottom": 1,
                              "radius_top": "10 - t", "height": 1}),
          "obstacles[6].radius_top", "must be >= 0 for 0 <= t <= 200")


def test_moving_value_must_stay_finite(tmp_path: Path) -> None:
    check(tmp_path, setter("obstacles", 0, "center", [2000, "1000 / (t - 5)", 0]),
          "obstacles[0].center[1]", "must be finite", "at t = 5")
    check(tmp_path, setter("obstacles", 0, "psi", "sqrt(10 - t)"), "obstacles[0].psi",
          "must be finite")


@pytest.mark.parametrize(
    ("text", "rule"),
    [
        ("-1000 + 10*time", "unknown name 'time'"),
        ("-1000 + y", "unknown name 'y'"),
        ("open('x')", "unknown function 'open'"),
        ("t.real", "not allowed"),
        ("[t]", "not allowed"),
        ("t if t else 1", "not allowed"),
        ("10*t +", "cannot parse"),
    ],
)
def test_obstacle_expression_whitelist(tmp_path: Path, text: str, rule: str) -> None:
    check(tmp_path, setter("obstacles", 0, "center", [2000, text, 0]),
          "obstacles[0].center[1]", rule)


def test_obstacle_expression_knows_g(tmp_path: Path) -> None:
    s = loads(tmp_path, setter("obstacles", 0, "center", [2000, "0.5 * g * t**2 / 100", 0]))
    y = s.obstacles[0].anchor[1]
    assert float(y.value(np.array(10.0))) == pytest.approx(0.5 * 32.174)


# -- tracks -------------------------------------------------------------------------------

TRACK = [[0, 9000, 1200, 300], [60, 6000, 0, 300], [120, 3000, -1200, 300]]


def test_track_builds_track_coordinates(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "ellipsoid", "name": "traffic",
                                  "semi_axes": [150, 150, 100], "track": TRACK}))
    ob = s.obstacles[-1]
    assert all(isinstance(f, TrackCoordinate) for f in ob.anchor)
    x, y, h = ob.anchor
    assert float(x.value(np.array(30.0))) == pytest.approx(7500)
    assert float(y.value(np.array(150.0))) == pytest.approx(-1200)  # held after the last
    assert float(y.value(np.array(-5.0))) == pytest.approx(1200)
    assert h.is_constant and not x.is_constant and not ob.is_static


def test_single_point_track_is_static(tmp_path: Path) -> None:
    s = loads(tmp_path, obstacle({"type": "cuboid", "size": [1, 1, 1],
                                  "track": [[0, 9000, 1200, 300]]}))
    assert s.obstacles[-1].is_static


@pytest.mark.parametrize(
    ("track", "field", "rule"),
    [
        ([[0, 1, 2, 3], [10, 1, 1, 1], [5, 1, 1, 1]], "track[2][0]",
         "track times must strictly increase (row 2: 5 after 10)"),
        ([[0, 1, 2, 3], [0, 1, 1, 1]], "track[1][0]", "(row 1: 0 after 0)"),
        ([], "track", "at least 1 item"),
        ([[0, 1, 2]], "track[0]", "4 numbers [t, x, y, h] (got 3)"),
        ([[0, 1, 2, 3, 4]], "track[0]", "4 numbers"),
        ([[0, 1, "10*t", 3]], "track[0][2]", "must be a number"),
        ([[0, 1, True, 3]], "track[0][2]", "boolean"),
        ("here", "track", "must be a list"),
    ],
)
def test_track_rules(tmp_path: Path, track: Any, field: str, rule: str) -> None:
    check(tmp_path, obstacle({"type": "ellipsoid", "semi_axes": [1, 1, 1], "track": track}),
          f"obstacles[6].{field}", rule)


def test_track_and_center_refused(tmp_path: Path) -> None:
    check(tmp_path, setter("obstacles", 0, "track", TRACK), "obstacles[0].track",
          "either track or center, not both")
    check(tmp_path, setter("obstacles", 5, "track", TRACK), "obstacles[5].track",
          "either track or base, not both")


# -- meshes -------------------------------------------------------------------------------


def _box_stl(path: Path, closed: bool = True) -> Path:
    import trimesh

    box = trimesh.creation.box(extents=(100, 100, 300))
    if not closed:
        box = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(trimesh.exchange.stl.export_stl(box))
    return path


def test_mesh_loads_relative_to_the_scenario_file(tmp_path: Path) -> None:
    _box_stl(tmp_path / "meshes" / "tower.stl")
    doc = base()
    doc["obstacles"].append({"type": "mesh", "name": "tower", "file": "meshes/tower.stl",
                             "position": [4000, 800, 0], "psi": 30, "scale": 2})
    sub = tmp_path / "scen"
    sub.mkdir()
    doc["obstacles"][-1]["file"] = "../meshes/tower.stl"
    s = load_scenario(write(sub, doc))
    ob = s.obstacles[-1]
    assert ob.kind == "mesh" and ob.dims == (Constant(2.0),)
    assert ob.mesh is not None and ob.mesh.is_watertight and len(ob.mesh.faces) == 12
    assert ob.angles[2].c == pytest.approx(math.radians(30))
    assert [f.c for f in ob.anchor] == [4000, 800, 0]
    summary = format_scenario_summary(s)
    assert "1 mesh" in summary


def test_mesh_for_a_mapping_uses_base_dir(tmp_path: Path) -> None:
    _box_stl(tmp_path / "tower.stl")
    doc = base()
    doc["obstacles"].append({"type": "mesh", "file": "tower.stl", "position": [4000, 800, 0]})
    assert load_scenario(doc, base_dir=tmp_path).obstacles[-1].mesh is not None
    err = refused(doc, source="m.yaml", base_dir=tmp_path / "elsewhere")
    assert_message(err, "m.yaml", "obstacles[6].file", "mesh file not found")


def test_mesh_missing_file(tmp_path: Path) -> None:
    check(tmp_path, obstacle({"type": "mesh", "file": "tower.stl", "position": [0, 0, 0]}),
          "obstacles[6].file", "mesh file not found", "tower.stl")


def test_mesh_not_closed(tmp_path: Path) -> None:
    _box_stl(tmp_path / "open.stl", closed=False)
    check(tmp_path, obstacle({"type": "mesh", "file": "open.stl", "position": [4000, 800, 0]}),
          "obstacles[6].file", "mesh is not closed (watertight)")


def test_mesh_unreadable(tmp_path: Path) -> None:
    (tmp_path / "junk.stl").write_bytes(b"this is not a mesh at all")
    path, err = mutated(tmp_path, obstacle({"type": "mesh", "file": "junk.stl",
                                            "position": [0, 0, 0]}))
    assert err.field == "obstacles[6].file" and str(err).startswith(str(path))


def test_mesh_requires_file_and_position(tmp_path: Path) -> None:
    check(tmp_path, obstacle({"type": "mesh", "position": [0, 0, 0]}), "obstacles[6].file",
          "is required")
    _box_stl(tmp_path / "tower.stl")
    check(tmp_path, obstacle({"type": "mesh", "file": "tower.stl"}), "obstacles[6].position",
          "is required (or give a track)")


# -- start and goal against the obstacles -------------------------------------------------------


def test_start_inside_obstacle_at_t0(tmp_path: Path) -> None:
    check(tmp_path, setter("obstacles", 1, "center", [0, 0, 250]), "start",
          "start (0, 0, 250) is inside obstacle 'E2-dome'", "at t = 0")


def test_start_inside_a_mover_at_t0_only(tmp_path: Path) -> None:
    mover = {"type": "ellipsoid", "name": "M", "center": ["10 * t", 0, 250],
             "semi_axes": [100, 100, 100]}
    check(tmp_path, obstacle(mover), "start", "inside obstacle 'M'", "at t = 0")
    away = dict(mover, center=["300 + 10 * t", 0, 250])
    assert loads(tmp_path, obstacle(away)).obstacles[-1].name == "M"


def test_goal_inside_static_obstacle(tmp_path: Path) -> None:
    check(tmp_path, setter("obstacles", 2, "center", [10000, 0, 0]), "goal",
          "goal (10000, 0, 250) is inside static obstacle 'E3'")


def test_goal_inside_moving_obstacle_is_allowed(tmp_path: Path) -> None:
    mover = {"type": "ellipsoid", "center": [10000, "10 * t", 250], "semi_axes": [100, 100, 100]}
    assert not loads(tmp_path, obstacle(mover)).obstacles[-1].is_static


def test_start_touching_an_obstacle_is_outside(tmp_path: Path) -> None:
    # the paper's strict inequalities: a point on the surface is free (PAPER-NOTES 13)
    loads(tmp_path, obstacle({"type": "cuboid", "center": [0, 0, 200], "size": [100, 100, 100]}))


# -- speed -------------------------------------------------------------------------------


def test_all_builtins_load_fast() -> None:
    for name in PAPER:
        assert best_time(lambda name=name: load_scenario(name)) < 0.5


def test_scenario_world_property_is_cached() -> None:
    s = load_scenario("paper-fig10")
    assert s.world is s.world


def test_deepcopy_of_documents_is_not_mutated() -> None:
    doc = base()
    before = copy.deepcopy(doc)
    load_scenario(doc)
    assert doc == before


def test_keys_must_be_names(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    text = builtin_scenarios()["paper-fig10"].read_text()
    path.write_text(text.replace("  v_max: 100", "  on: 100"))  # YAML 1.1: `on` is true
    assert_message(refused(path), str(path), "vehicle", "key true is not a name", "booleans")
    doc = base()
    doc[3] = 1
    assert_message(refused(doc), "<dict>", "", "key 3 is not a name")


def test_yaml_dates_are_not_text(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    text = builtin_scenarios()["paper-fig10"].read_text()
    path.write_text(text.replace("name: paper-fig10", "name: 2024-01-01"))
    assert_message(refused(path), str(path), "name", "must be text (got a date)")


def test_empty_optional_sections(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    text = builtin_scenarios()["paper-fig10"].read_text()
    text = text.replace("search: {weight: 100}", "search:")
    text = text[: text.index("obstacles:")] + "obstacles:\n"
    path.write_text(text)
    s = load_scenario(path)
    assert s.obstacles == () and s.search.weight == 1


def test_error_is_an_input_error() -> None:
    from traj4d.errors import InputError

    doc = base()
    doc["space"]["width"] = -5
    err = refused(doc, source="w.yaml")
    assert isinstance(err, InputError)
    assert str(err) == "w.yaml: space.width: must be > 0 (got -5)"
