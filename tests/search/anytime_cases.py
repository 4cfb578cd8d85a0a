"""Small random scenarios with moving obstacles and time windows, for the bound tests.

Each is a fuzz example (tests/fuzz/generate.py) made small enough for the
exhaustive reference search keeping every arrival (tests/search/reference.py,
``complete=True``) to settle in a fraction of a second, and made to hold at
least one moving obstacle and one obstacle with a time window (the generator
draws both only sometimes): an obstacle drifting across the corridor is added
when none moves, and a window is put on an obstacle when none has one.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

from ..fuzz.generate import generate

#: the run of the fuzz generator the cases are drawn from
SEED = 20261224
#: the grid's largest counts: the reference search is plain Python
MOST_POINTS, MOST_TIMES, MOST_DEPTH = 5, 16, 2


def _moves(ob: dict[str, Any]) -> bool:
    """Whether the obstacle's document makes it move (a track or an expression in t)."""
    if "track" in ob:
        return True
    return any(isinstance(c, str) and "t" in c
               for key in ("center", "base", "position") for c in ob.get(key) or [])


def small_case(index: int, workdir: Path) -> dict[str, Any]:
    """Example ``index`` of run :data:`SEED`, shrunk and given a mover and a window."""
    doc = copy.deepcopy(generate(SEED, index, workdir).doc)
    grid = doc["grid"]
    for key in ("nx", "ny", "nh"):
        grid[key] = min(grid[key], MOST_POINTS)
    grid["nt"] = min(grid["nt"], MOST_TIMES)
    grid["depth"] = min(grid["depth"], MOST_DEPTH)
    obstacles = doc["obstacles"]
    start, goal = doc["start"], doc["goal"]
    if not any(_moves(ob) for ob in obstacles):
        # a box that crosses the start-goal line at its middle, half-way through the flight
        mx, my = 0.5 * (start["x"] + goal["x"]), 0.5 * (start["y"] + goal["y"])
        dx, dy = goal["x"] - start["x"], goal["y"] - start["y"]
        n = math.hypot(dx, dy) or 1.0
        side = 0.25 * doc["space"]["length"]
        horizon = float(grid["horizon"])
        speed = 2 * doc["space"]["width"] / horizon
        ux, uy = -dy / n * speed, dx / n * speed  # across the corridor
        t_mid = 0.5 * horizon
        obstacles.append({
            "name": "crossing", "type": "cuboid",
            "center": [f"{mx!r} + {ux!r} * (t - {t_mid!r})", f"{my!r} + {uy!r} * (t - {t_mid!r})",
                       start["h"]],
            "size": [side, side, 0.5 * doc["space"]["height"]],
        })
    if not any("active" in ob for ob in obstacles):
        horizon = float(grid["horizon"])
        obstacles[0]["active"] = [round(0.2 * horizon, 2), round(0.7 * horizon, 2)]
    return doc
