"""Problem factories for the search tests: small scenarios as plain documents."""

from __future__ import annotations

import copy

import numpy as np
import pytest

BASE = {
    "format": 1,
    "name": "tiny",
    "units": "ft",
    "vehicle": {
        "v_min": 0,
        "v_max": 100,
        "a_min": -3.2174,
        "a_max": 3.2174,
        "yaw_rate_max": 40,
        "climb_rate_max": 20,
        "max_path_angle": 50,
        "max_heading_change": 30,
    },
    "start": {"x": 0, "y": 0, "h": 250, "v": 60},
    "goal": {"x": 3000, "y": 0, "h": 250},
    "space": {"length": 3000, "width": 1500, "height": 1000},
    "grid": {"nx": 9, "ny": 6, "nh": 4, "nt": 80, "horizon": 80, "depth": 2},
    "cost": {"kd": 0.5, "kt": 0.5},
    "search": {"weight": 1},
    "obstacles": [],
}


def tiny(**changes) -> dict:
    """A deep copy of BASE with top-level sections updated (dicts merged)."""
    doc = copy.deepcopy(BASE)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(doc.get(key), dict):
            doc[key].update(value)
        else:
            doc[key] = value
    return doc


KINDS = ("ellipsoid", "cuboid", "cylinder", "pyramid")


def random_scenario(seed: int) -> dict:
    """A small random scenario: every primitive type at random poses, some moving."""
    rng = np.random.default_rng(seed)
    doc = tiny(
        grid={"nx": 8, "ny": 6, "nh": 4, "nt": 70, "horizon": 70, "depth": 2},
        name=f"random-{seed}",
    )
    length = doc["space"]["length"]
    obstacles = []
    for q in range(int(rng.integers(1, 5))):
        kind = KINDS[int(rng.integers(len(KINDS)))]
        c = [float(rng.uniform(800, length - 800)), float(rng.uniform(-600, 600)),
             float(rng.uniform(0, 500))]
        ang = {k: float(rng.uniform(-90, 90)) for k in ("phi", "theta", "psi")}
        if kind == "ellipsoid":
            ob = {"type": kind, "center": c, "semi_axes": rng.uniform(80, 400, 3).tolist(), **ang}
        elif kind == "cuboid":
            ob = {"type": kind, "center": c, "size": rng.uniform(100, 600, 3).tolist(), **ang}
        elif kind == "cylinder":
            ob = {"type": kind, "base": c, "radius_bottom": float(rng.uniform(80, 300)),
                  "radius_top": float(rng.uniform(0, 300)), "height": float(rng.uniform(100, 600)),
                  "phi": ang["phi"], "theta": ang["theta"]}
        else:
            ob = {"type": kind, "base": c, "base_size": rng.uniform(100, 500, 2).tolist(),
                  "height": float(rng.uniform(100, 600)), **ang}
        if rng.random() < 0.35:  # moving: the anchor drifts north or south
            key = "center" if "center" in ob else "base"
            speed = float(rng.uniform(-20, 20))
            ob[key] = [ob[key][0], f"{ob[key][1]:.1f} + {speed:.2f} * t", ob[key][2]]
        ob["name"] = f"{kind}{q}"
        obstacles.append(ob)
    doc["obstacles"] = obstacles
    return doc


@pytest.fixture
def tiny_doc():
    return tiny()


def fine_scenario(seed: int) -> dict:
    """A random scenario on a grid fine for its vehicle's speed and the time step, so
    that the time grid's speed chains bind (search/chains.py): random limits, start
    speed, sometimes a goal speed, up to two ellipsoids."""
    rng = np.random.default_rng(seed)
    doc = tiny(grid={"nx": int(rng.integers(16, 36)), "ny": int(rng.integers(6, 14)),
                     "nh": int(rng.integers(3, 7)), "nt": 150, "horizon": 150,
                     "depth": int(rng.integers(1, 3))},
               vehicle={"v_min": float(rng.choice([0, 10, 30])),
                        "v_max": float(rng.uniform(60, 140)),
                        "a_max": float(rng.uniform(2, 8)), "a_min": -float(rng.uniform(2, 8))},
               start={"v": float(rng.uniform(20, 60))}, name=f"fine-{seed}")
    doc["start"]["v"] = max(doc["start"]["v"], doc["vehicle"]["v_min"])
    if rng.random() < 0.3:
        doc["goal"]["v"] = float(rng.uniform(20, 60))
    doc["obstacles"] = [
        {"type": "ellipsoid", "name": f"e{q}",
         "center": [float(rng.uniform(800, 2200)), float(rng.uniform(-400, 400)),
                    float(rng.uniform(0, 500))],
         "semi_axes": rng.uniform(60, 250, 3).tolist()}
        for q in range(int(rng.integers(0, 3)))]
    return doc
