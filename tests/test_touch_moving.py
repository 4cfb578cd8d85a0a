"""Issue 10 item 4: the only free level lies on the top face of a slowly moving slab.

The search used to answer ``no_path`` after one expansion: its moving-obstacle
check could not settle a flight that touches the slab, and called it a hit.
"""

from __future__ import annotations

import numpy as np

import traj4d
from traj4d.scenario import load_scenario
from traj4d.trajectory import Trajectory
from traj4d.verification import verify

from .search.conftest import tiny


def _doc() -> dict:
    return tiny(obstacles=[
        # top face exactly at the level h = 250 of the start and goal, drifting east
        {"name": "slab", "type": "cuboid", "center": ["1500 + 0.1*t", 0, 125],
         "size": [6000, 4000, 250]},
        # everything above 300 ft blocked: h = 250 is the only free level
        {"name": "ceiling", "type": "cuboid", "center": [1500, 0, 800],
         "size": [6000, 4000, 1000]},
    ])


def test_level_on_a_moving_slab_is_planned() -> None:
    result = traj4d.plan(_doc(), refine=False, time_limit=60)
    assert result.status == "ok", result.message
    assert np.all(result.coarse.h == 250.0)


def test_verifier_accepts_a_flight_on_the_slab() -> None:
    s = load_scenario(_doc())
    n = 11
    x = np.linspace(0.0, 3000.0, n)
    traj = Trajectory.from_path(np.stack([x, np.zeros(n), np.full(n, 250.0)], 1),
                                np.full(n, 60.0))
    check = verify(s, traj, kind="coarse")
    assert check.ok, check.violations
    # the same flight a foot lower flies through the slab
    low = Trajectory.from_path(np.stack([x, np.zeros(n), np.full(n, 249.0)], 1),
                               np.full(n, 60.0))
    hits = [v for v in verify(s, low, kind="coarse").violations if v.rule == "collision"]
    assert len(hits) == n - 1 and all("'slab'" in v.message for v in hits)
