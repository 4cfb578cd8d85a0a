"""Large YAML files read by rapidyaml mean exactly what PyYAML reads, or go to PyYAML."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from traj4d.errors import ScenarioError
from traj4d.scenario import files, large_yaml, load_scenario

ROOT = Path(__file__).resolve().parents[1]
YAML_FILES = sorted([*ROOT.glob("tests/data/**/*.yaml"),
                     *ROOT.glob("src/traj4d/scenarios/*.yaml")])


def pyyaml(text: str):
    """PyYAML's reading (the project's loader), or the exception it raised."""
    try:
        return yaml.load(text, Loader=files._YamlLoader)  # noqa: S506 - a safe loader
    except Exception as exc:  # noqa: BLE001 - any refusal counts
        return exc


def same_or_refused(text: str) -> bool:
    """The fast reader gave PyYAML's document, or declined; True when it gave one."""
    fast = large_yaml.read_large_yaml(text)
    if fast is None:
        return False
    ref = pyyaml(text)
    assert not isinstance(ref, Exception), f"fast read what PyYAML refuses: {ref}"
    assert fast == ref and json.dumps(fast) == json.dumps(ref)  # types too (1 vs 1.0)
    return True


@pytest.fixture
def any_size(monkeypatch):
    monkeypatch.setattr(large_yaml, "FAST_BYTES", 0)


def test_every_yaml_file_of_the_repository_reads_the_same(any_size):
    taken = sum(same_or_refused(p.read_text(encoding="utf-8-sig")) for p in YAML_FILES)
    assert len(YAML_FILES) > 30 and taken > len(YAML_FILES) // 3


TOKENS = ["yes", "Yes", "no", "NO", "on", "Off", "y", "n", "true", "True", "TRUE", "false",
          "null", "Null", "~", "", "010", "0x1F", "0o7", "0b101", "1e3", "1.5e3", "1.5e+3",
          "1.", "5.", "-5.", ".5", "-.5", "+.5", "+1", "+1.5", "-0", "00", "1_000", "12:30",
          "190:20:30.15", "2001-01-01", "2001-12-14t21:59:43.10-05:00", ".inf", "-.inf",
          ".nan", "=", "<<", "1.0", "3", "-3", "-1.5e-3", "1.50", "b#c", "x y", "2 * t",
          "'q'", '"dq"', "'010'", "'yes'", "''", '"1.5"', '"caf\\u00e9"', "'it''s'",
          "a: b", "[1, 2]", "{a: 1}", "*x", "&x 1", "!!str 10", "|", ">-", "- 1"]


@pytest.mark.parametrize("token", TOKENS)
def test_a_scalar_reads_the_same_in_every_place(token, any_size):
    for text in (f"a: {token}\n", f"a:\n  - {token}\n", f"a: [{token}, 1]\n",
                 f"{{k: {token}}}\n", f"{token}: 1\n", f"m:\n  {token}: [1]\n"):
        same_or_refused(text)


def _random_scalar(rng) -> object:
    kind = rng.integers(6)
    if kind == 0:
        return float(rng.normal() * 10.0 ** int(rng.integers(-3, 6)))
    if kind == 1:
        return int(rng.integers(-10**6, 10**6))
    if kind == 2:
        return str(rng.choice(TOKENS))
    if kind == 3:
        return bool(rng.integers(2))
    if kind == 4:
        return None
    return "".join(rng.choice(list("abcxyz 0123456789.-_:#'\"*+/()"), rng.integers(0, 12)))


def _random_doc(rng, depth=0):
    kind = rng.integers(3) if depth < 3 else 2
    if kind == 0:
        return {str(_random_scalar(rng)): _random_doc(rng, depth + 1)
                for _ in range(rng.integers(0, 5))}
    if kind == 1:
        return [_random_doc(rng, depth + 1) for _ in range(rng.integers(0, 5))]
    return _random_scalar(rng)


def test_random_documents_in_every_style_read_the_same(any_size):
    rng = np.random.default_rng(11)
    taken = 0
    for i in range(400):
        doc = {"format": 1, "body": _random_doc(rng)}
        for flow in (False, True, None):
            text = yaml.safe_dump(doc, default_flow_style=flow, sort_keys=bool(i % 2),
                                  width=int(rng.choice([40, 80, 10**6])))
            taken += same_or_refused(text)
            taken += same_or_refused(json.dumps(doc))  # JSON is YAML too
    assert taken > 300  # the fast reader is not declining everything


def _world(count: int) -> str:
    rng = np.random.default_rng(5)
    head = (ROOT / "src/traj4d/scenarios/paper-fig10.yaml").read_text().partition(
        "obstacles:\n")[0]
    lines = [f"  - {{name: B{k}, type: cuboid, center: [{x:.6g}, {y:.6g}, {h:.6g}], "
             f"size: [40, 50, 60], psi: {p:.6g}}}"
             for k, (x, y, h, p) in enumerate(rng.uniform([500, -1000, 600, 0],
                                                          [9500, 1000, 2400, 180],
                                                          (count, 4)))]
    return head + "obstacles:\n" + "\n".join(lines) + "\n"


def test_a_large_world_takes_the_fast_road_and_loads_the_same(tmp_path, monkeypatch):
    text = _world(3000)
    assert len(text) >= large_yaml.FAST_BYTES
    assert same_or_refused(text)
    path = tmp_path / "world.yaml"
    path.write_text(text)
    fast = load_scenario(path)
    monkeypatch.setattr(large_yaml, "FAST_BYTES", 10**12)  # PyYAML alone
    slow = load_scenario(path)
    assert fast == slow or repr(fast) == repr(slow)
    assert len(fast.obstacles) == 3000


@pytest.mark.parametrize("broken, says", [
    ("  - {name: B1, type: cuboid, center: [1, 2, 3], size: [4, 5, 6]\n", "not valid YAML"),
    ("  - {name: B1, name: B2, type: cuboid, center: [1, 2, 3], size: [4, 5, 6]}\n",
     "duplicate key 'name'"),
])
def test_a_broken_large_file_gets_pyyamls_message_and_nothing_else(tmp_path, capfd,
                                                                     monkeypatch, broken, says):
    path = tmp_path / "world.yaml"
    path.write_text(_world(3000) + broken)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    out, errtext = capfd.readouterr()
    assert out == "" and errtext == ""  # rapidyaml's own error print stays off stderr
    monkeypatch.setattr(large_yaml, "FAST_BYTES", 10**12)  # PyYAML alone says the same
    with pytest.raises(ScenarioError) as alone:
        load_scenario(path)
    assert says in str(err.value) and "(line 30" in str(err.value)
    assert str(err.value) == str(alone.value)


def test_small_files_keep_the_one_reader():
    assert large_yaml.read_large_yaml("a: 1\n") is None
