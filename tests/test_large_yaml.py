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
          "a: b", "[1, 2]", "{a: 1}", "*x", "&x 1", "!!str 10", "|", ">-", "- 1",
          # characters PyYAML's reader refuses, or its scanner reads as a line break,
          # or skips (U+FEFF), bare, quoted and in comments; escapes; wide characters
          "x\x7fy", "\x80", "'x\x90'", '"\x9f"', "\ufffe", "'\uffff'", "x\x00", "\x1b",
          "\x0b", "\x0c", "\ud800", "'\udfff'", "x\x85y", "x\x85 y", "'x\x85 y'", "x\u2028y",
          "survey\u2028 north", '"x\u2028 y"', "x\u2029 y", "'x\u2029y'", "x\ry", "'x\r y'",
          "\ufeffx", "x\ufeffy", "'\ufeff'", "1 # c\x7f", "1 # c\x85d", "1 # c\u2028b: 2",
          "1 # c\u2029- 2", "1 # c\rb: 2", "1 # c\ufeff", "1 # c\x9f", '"\\N"', '"\\L"',
          '"\\P"', '"\\_"', '"\\x85"', '"\\u2028"', '"\\x7f"', '"\\0"', '"\\uD800"',
          '"\\U0001F600"', '"x\\\n  y"', "C:\\x", "x\xa0y", "\xa0", "x\u3000 y", "\u200b",
          "caf\u00e9", "\U0001F600", "'\U0010FFFF'", "x\U000E0001", "\ud7ff", "\ue000",
          "\ufffd", "\u2027", "\u202a",
          # a colon where the three parsers may disagree on it
          ":x", "x:", "x::y", "x:#y", '"q":1', "'q':1", '"q": 1', '{"q":1}', "x :y", ":",
          "x:[1]", "x:{a}", "x:]"]

#: line breaks between the lines of a text: LF, and each one PyYAML also reads as one
LINE_BREAKS = ["\n", "\r\n", "\r", "\x85", "\u2028", "\u2029", "\r\r\n"]


@pytest.mark.parametrize("token", TOKENS)
def test_a_scalar_reads_the_same_in_every_place(token, any_size):
    for text in (f"a: {token}\n", f"a:\n  - {token}\n", f"a: [{token}, 1]\n",
                 f"{{k: {token}}}\n", f"{token}: 1\n", f"m:\n  {token}: [1]\n",
                 f"a: 1\nb: {token}\nc: [1,\n  {token}]\n"):
        for lines in LINE_BREAKS:
            for bom in ("", "\ufeff"):
                same_or_refused(bom + text.replace("\n", lines))


def _code_point_classes() -> list[int]:
    """Every code point up to U+02FF, and each edge of the classes PyYAML's reader
    and scanner tell apart (printable, C1, surrogates, LS/PS, BOM, U+FFFE/F, astral)."""
    edges = [0xD7FF, 0xD800, 0xDBFF, 0xDC00, 0xDFFF, 0xE000, 0x2027, 0x2028, 0x2029,
             0x202A, 0xFEFE, 0xFEFF, 0xFF00, 0xFFFD, 0xFFFE, 0xFFFF, 0x10000, 0x1F600,
             0x10FFFF]
    return [*range(0x300), *edges]


def test_every_class_of_code_point_reads_the_same_or_goes_to_pyyaml(any_size):
    taken = set()
    for code in _code_point_classes():
        c = chr(code)
        for text in (f"a: x{c}y\nb: 1\n", f"a: 'x{c} y'\nb: 1\n", f'a: "{c}"\nb: 1\n',
                     f"a: 1 # note{c}b: 2\nc: 3\n", f"a: [x{c}, 1]\n", f"k{c}: 1\n"):
            if same_or_refused(text):
                taken.add(code)
    special = {*range(0x0A), *range(0x0B, 0x20), 0x7F, *range(0x80, 0xA0), 0x2028, 0x2029,
               0xD800, 0xDBFF, 0xDC00, 0xDFFF, 0xFEFF, 0xFFFE, 0xFFFF, ord("\\")}
    assert not taken & special  # refused by PyYAML, or read another way: never fast
    assert {ord("a"), 0xA0, 0xE9, 0xD7FF, 0xE000, 0xFFFD, 0x10000, 0x10FFFF} <= taken


def test_the_guard_refuses_what_pyyamls_reader_refuses():
    for code in _code_point_classes() + [*range(0x300, 0x3000, 7), 0xE0001, 0x10FFFE]:
        text = f"a: x{chr(code)}\n"
        try:
            yaml.reader.Reader(text)
            refused = False
        except yaml.reader.ReaderError:
            refused = True
        assert large_yaml._refused_by_pyyaml(text) == refused, hex(code)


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
    return _random_text(rng, int(rng.integers(0, 12)))


#: one character of each class PyYAML's reader refuses, its scanner breaks lines at
#: or skips, and the backslash: a text holding one (CRLF aside) is never read fast
SPECIAL = ["\\", "\r", "\x7f", "\x85", "\x90", "\u2028", "\u2029", "\ufeff", "\ufffe", "\x0b"]
#: wide characters that PyYAML takes as they are
WIDE = ["\xa0", "\xe9", "\u3000", "\U0001F600"]


def _random_text(rng, length: int) -> str:
    """``length`` characters, mostly letters, digits and YAML's indicators, and in
    a third of the texts one special or wide character."""
    chars = list(rng.choice(list("abcxyz 0123456789.-_:#'\"*+/()"), length))
    if chars and rng.random() < 1 / 3:
        chars[rng.integers(length)] = str(rng.choice(SPECIAL + WIDE))
    return "".join(chars)


def _random_doc(rng, depth=0):
    kind = rng.integers(3) if depth < 3 else 2
    if kind == 0:
        return {str(_random_scalar(rng)): _random_doc(rng, depth + 1)
                for _ in range(rng.integers(0, 5))}
    if kind == 1:
        return [_random_doc(rng, depth + 1) for _ in range(rng.integers(0, 5))]
    return _random_scalar(rng)


def _noted(text: str, rng) -> str:
    """``text`` with a comment after one of its lines, of random characters."""
    lines = text.split("\n")
    k = int(rng.integers(len(lines)))
    lines[k] += " # " + _random_text(rng, 6)
    return "\n".join(lines)


def test_random_documents_in_every_style_read_the_same(any_size):
    rng = np.random.default_rng(11)
    taken = special = json_taken = 0
    for i in range(400):
        doc = {"format": 1, "body": _random_doc(rng)}
        for flow in (False, True, None):
            text = yaml.safe_dump(doc, default_flow_style=flow, sort_keys=bool(i % 2),
                                  width=int(rng.choice([40, 80, 10**6])),
                                  allow_unicode=bool(i % 3))
            lines = str(rng.choice(LINE_BREAKS))
            variants = (text, _noted(text, rng), text.replace("\n", lines),
                        json.dumps(doc), json.dumps(doc, ensure_ascii=False))
            for k, variant in enumerate(variants):
                # JSON is YAML too, and with ensure_ascii=False it holds the raw characters
                fast = same_or_refused(variant)
                if any(c in variant.replace("\r\n", "\n") for c in SPECIAL):
                    assert not fast, repr(variant)
                    special += 1
                taken += fast
                json_taken += fast and k >= 3
    assert taken > 1500  # the fast reader is not declining everything
    assert json_taken > 700  # JSON's '"key": value' among what it reads
    assert special > 2000  # and the special characters were there to be declined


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


def _large_file(tmp_path, text: str) -> Path:
    assert len(text) >= large_yaml.FAST_BYTES
    path = tmp_path / "world.yaml"
    path.write_bytes(text.encode())
    return path


def _pyyaml_alone(path: Path, monkeypatch):
    """``load_scenario(path)`` with the fast reader off: the scenario, or the message."""
    with monkeypatch.context() as m:
        m.setattr(large_yaml, "FAST_BYTES", 10**12)
        try:
            return load_scenario(path)
        except ScenarioError as exc:
            return str(exc)


@pytest.mark.parametrize("before, after, code", [
    ("# the obstacles, checked\n", "# the obstacles, checked\x7f\n", 0x7F),  # DEL, a comment
    ("name: paper-fig10", 'name: "paper\x90fig10"', 0x90),  # C1, a quoted string
    ("name: paper-fig10", "name: 'paper\x80fig10'", 0x80),
    ("name: paper-fig10", "name: paper\ufffefig10", 0xFFFE),  # a non-character, plain
])
def test_a_character_pyyaml_refuses_is_refused_in_a_large_file(tmp_path, monkeypatch,
                                                                 before, after, code):
    text = _world(3000).replace("obstacles:\n", "# the obstacles, checked\nobstacles:\n")
    text = text.replace(before, after, 1)
    assert after in text
    path = _large_file(tmp_path, text)
    assert large_yaml.read_large_yaml(text) is None
    with pytest.raises(ScenarioError, match=f"unacceptable character #x{code:04x}"):
        load_scenario(path)


@pytest.mark.parametrize("brk", ["\u2028", "\u2029", "\x85", "\r"])
def test_a_line_break_of_yaml_1_1_ends_a_comment_in_a_large_file(tmp_path, brk):
    """PyYAML reads the line after the break: a safety margin, which must not be lost."""
    text = _world(3000).replace("obstacles:\n",
                                f"# separation{brk}safety: {{margin: 300}}\nobstacles:\n", 1)
    assert load_scenario(_large_file(tmp_path, text)).margin == 300


@pytest.mark.parametrize("name, read", [
    ("survey\u2028 north", "survey\u2028north"), ("survey\u2029 north", "survey\u2029north"),
    ("survey\x85 north", "survey north"), ("survey\r north", "survey north"),
])
def test_a_line_break_of_yaml_1_1_folds_a_plain_name_in_a_large_file(tmp_path, monkeypatch,
                                                                      name, read):
    text = _world(3000).replace("name: paper-fig10", f"name: {name}", 1)
    path = _large_file(tmp_path, text)
    assert load_scenario(path).name == read == _pyyaml_alone(path, monkeypatch).name


@pytest.mark.parametrize("before, after", [
    ("name: paper-fig10", 'name: "paper\\uD800"'),  # an escaped surrogate: PyYAML refuses it
    ("name: paper-fig10", 'name: "paper\\Nfig10"'),  # an escaped NEL: PyYAML's own reading
    ("center: [", "center: [c:, "),  # PyYAML's C parser refuses a ':' before ',' in flow
    ("{name: B7,", "{name: :B7,"),  # PyYAML reads a value indicator, rapidyaml a scalar
])
def test_escapes_and_flow_colons_in_a_large_file_are_read_by_pyyaml(tmp_path, monkeypatch,
                                                                     before, after):
    text = _world(3000).replace(before, after, 1)
    assert after in text
    path = _large_file(tmp_path, text)
    try:
        got = load_scenario(path)
    except ScenarioError as exc:
        got = str(exc)
    alone = _pyyaml_alone(path, monkeypatch)
    assert got == alone or repr(got) == repr(alone)
    assert large_yaml.read_large_yaml(text) is None


def test_a_large_file_with_crlf_line_ends_takes_the_fast_road(tmp_path, monkeypatch):
    text = _world(3000).replace("\n", "\r\n")
    assert same_or_refused(text)
    path = _large_file(tmp_path, text)
    fast = load_scenario(path)
    slow = _pyyaml_alone(path, monkeypatch)
    assert fast == slow or repr(fast) == repr(slow)
