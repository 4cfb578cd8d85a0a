"""Issue 10 item 8: an obstacle's time functions are proven finite over the whole horizon.

Sampling at multiples of T / (4 nt) let a pole between samples through (a centre
of ``1/(t - 0.37)`` with T = 200, nt = 200). The loader now proves finiteness with
interval bounds and refuses what it cannot prove, naming the field and the rule.
"""

from __future__ import annotations

import copy
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from traj4d.errors import ScenarioError
from traj4d.scenario import builtin_scenarios, load_scenario

FIG12 = builtin_scenarios()["paper-fig12"]


def _doc(**obstacle) -> dict:
    doc = yaml.safe_load(FIG12.read_text())
    doc = copy.deepcopy(doc)
    doc["obstacles"] = [{"name": "mover", "type": "ellipsoid", "center": [9500, 0, 0],
                         "semi_axes": [300, 300, 300], **obstacle}]
    return doc


@pytest.mark.parametrize(
    "obstacle, field, near",
    [
        ({"center": ["9500 + 1/(t - 0.37)", 0, 0]}, "obstacles[0].center[0]", "0.37"),
        ({"center": [9500, "tan(t/10) * 100", 0]}, "obstacles[0].center[1]", "15.708"),
        ({"semi_axes": [300, "300 + 1/(t - 100.001)**2", 300]}, "obstacles[0].semi_axes[1]",
         "100.001"),
        ({"psi": "1/(t - 0.37)"}, "obstacles[0].psi", "0.37"),
    ],
)
def test_pole_between_samples_is_refused(obstacle, field, near) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(_doc(**obstacle))
    err = info.value
    assert err.field == field, str(err)
    assert err.rule.startswith("must be finite for every t in [0, 200] s"), str(err)
    assert f"near t = {near}" in err.rule, str(err)
    assert "\n" not in str(err)


def test_value_outside_a_domain_between_samples_is_refused() -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(_doc(center=[9500, 0, "sqrt(abs(t - 0.37) - 1e-6)"]))
    assert info.value.field == "obstacles[0].center[2]"
    rule = info.value.rule
    assert "outside a function's domain near t = " in rule, rule
    assert float(rule.rsplit("t = ", 1)[1].rstrip(")")) == pytest.approx(0.37, abs=1e-5)


@pytest.mark.parametrize("center", [
    ["9500 + 1/(t + 1)", "-1000 + 10*t", "sqrt(t)"],
    ["9500 + 100*sin(t/10)", "1000*tan(t/1000)", "t**0.5"],
])
def test_finite_time_functions_load(center) -> None:
    s = load_scenario(_doc(center=center))
    assert not s.obstacles[0].is_static


def test_cli_refuses_a_pole_in_one_line(tmp_path: Path) -> None:
    path = tmp_path / "pole.yaml"
    path.write_text(yaml.safe_dump(_doc(center=["9500 + 1/(t - 0.37)", 0, 0])))
    run = subprocess.run([sys.executable, "-m", "traj4d", "info", str(path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "obstacles[0].center[0]" in lines[0], run.stderr
    assert "Traceback" not in run.stderr


def test_loading_stays_fast() -> None:
    load_scenario(FIG12)
    best = min(_timed(lambda: load_scenario(FIG12)) for _ in range(3))
    assert best < 0.5
    # the proof of a finite expression is one interval pass: well under the load time
    doc = _doc(center=["9500 + 100*sin(t/10)", "-1000 + 10*t", "1/(t + 1)"])
    assert min(_timed(lambda: load_scenario(doc)) for _ in range(3)) < 0.5


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0
