"""A concave prism across the paper's Fig. 10 space (issue 13): the plan is ``ok``,
refined and verified by ``traj4d verify``, and the path keeps out of the U's notch,
which the straight line from start to goal crosses."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

import traj4d
from traj4d.scenario import load_scenario

BUILTIN = Path(traj4d.__file__).parent / "scenarios" / "paper-fig10.yaml"
# a U opening toward -y: arms x 4000..4600 and 5400..6000, the bar at y 300..900; the notch
# x 4600..5400, y -600..300 holds the line y = 0 and is a dead end toward +x
U = [[4000, -600], [4600, -600], [4600, 300], [5400, 300], [5400, -600], [6000, -600],
     [6000, 900], [4000, 900]]
NOTCH = (4600.0, 5400.0, -600.0, 300.0)


def _scenario(obstacles: list[dict]) -> dict:
    doc = yaml.safe_load(BUILTIN.read_text())
    doc = copy.deepcopy(doc)
    doc["name"] = "prism-u"
    doc["obstacles"] = obstacles
    return doc


def _prism() -> dict:  # below the ground and up to the top: no way over or under
    return {"name": "U", "type": "prism", "polygon": U, "floor": -100, "ceiling": 2500}


def _run(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "traj4d", *args], cwd=cwd, text=True,
                          capture_output=True, timeout=300)


def test_a_u_shaped_prism_plans_ok_refines_verifies_and_keeps_out_of_its_notch(
        tmp_path: Path) -> None:
    (tmp_path / "u.yaml").write_text(yaml.safe_dump(_scenario([_prism()])))
    run = _run(tmp_path, "plan", "u.yaml", "--out", "u.json")
    assert run.returncode == 0, run.stderr
    result = json.loads((tmp_path / "u.json").read_text())
    assert result["status"] == "ok", result["message"]
    assert result["refined"] is not None and len(result["refined"]["t"]) > 2
    check = _run(tmp_path, "verify", "u.yaml", "u.json")
    assert check.returncode == 0 and "valid (ok)" in check.stdout, check.stdout + check.stderr
    x0, x1, y0, y1 = NOTCH
    for kind in ("coarse", "refined"):
        x, y = np.array(result[kind]["x"]), np.array(result[kind]["y"])
        # the path passes the U's x range, but never inside the notch (nor the arms)
        across = (x > x0) & (x < x1)
        assert across.any(), kind
        assert not np.any(across & (y > y0) & (y < y1)), kind
        assert result["metrics"][kind]["clearance_obstacle"] == "U"
        assert result["metrics"][kind]["clearance"] >= 0.0


def test_the_prism_and_the_same_shape_of_cuboids_give_the_same_coarse_path() -> None:
    def box(name, x0, x1, y0, y1):
        return {"name": name, "type": "cuboid", "center": [(x0 + x1) / 2, (y0 + y1) / 2, 1200],
                "size": [x1 - x0, y1 - y0, 2600]}

    cuboids = [box("left", 4000, 4600, -600, 900), box("right", 5400, 6000, -600, 900),
               box("bar", 4600, 5400, 300, 900)]
    a = traj4d.plan(load_scenario(_scenario([_prism()])), refine=False)
    b = traj4d.plan(load_scenario(_scenario(cuboids)), refine=False)
    assert a and b  # truthy: status ok
    assert np.array_equal(a.coarse.points, b.coarse.points)
    assert np.array_equal(a.coarse.t, b.coarse.t)
