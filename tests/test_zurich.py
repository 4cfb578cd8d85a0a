"""The built-in geographic scenario ``zurich``: it plans ``ok`` (search and refinement)
in seconds, verifies, and both paths keep every zone, the timed closure and the other
operator's volumes (each with its margin) at every instant they exist.

The containment check here reads the two files itself (json, pymap3d, shapely) and
samples the flights densely by their time law: it shares nothing with the loader's
readers or the planner's geometry.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pymap3d
import pytest
from shapely import Point, Polygon

import traj4d
from traj4d.geography import parse_instant
from traj4d.scenario import builtin_scenarios, load_scenario
from traj4d.verification import verify

FOLDER = builtin_scenarios()["zurich"].parent
MARGIN = 20.0  # safety.margin of zurich.yaml, metres


@dataclass(frozen=True)
class Keepout:
    """A vertical solid over an outline (or a disc), between two heights, during a window."""

    name: str
    outline: Polygon | None
    centre: tuple[float, float] | None
    radius: float
    low: float
    high: float
    t_on: float
    t_off: float

    def distance(self, x: float, y: float, h: float) -> float:
        if self.outline is not None:
            flat = self.outline.distance(Point(x, y))  # 0 inside
        else:
            assert self.centre is not None
            flat = max(0.0, math.hypot(x - self.centre[0], y - self.centre[1]) - self.radius)
        up = max(self.low - h, 0.0, h - self.high)
        return math.hypot(flat, up)


def _enu(lat, lon, origin) -> tuple[np.ndarray, np.ndarray]:
    e, n, _ = pymap3d.geodetic2enu(np.asarray(lat, float), np.asarray(lon, float),
                                   np.full(np.shape(lat), origin.alt), origin.lat, origin.lon,
                                   origin.alt)
    return np.asarray(e), np.asarray(n)


def _keepouts(scenario) -> list[Keepout]:
    o, t0 = scenario.origin, scenario.start_time
    out = []
    zones = json.loads((FOLDER / "zurich-zones.geojson").read_text())
    for f in zones["features"]:
        lon, lat = np.array(f["geometry"]["coordinates"][0]).T
        p = f["properties"]
        t = [(parse_instant(p[k]) - t0).total_seconds() if k in p else s
             for k, s in (("active_from", -math.inf), ("active_to", math.inf))]
        out.append(Keepout(p["name"], Polygon(np.column_stack(_enu(lat, lon, o))), None, 0.0,
                           p.get("floor", -math.inf), p.get("ceiling", math.inf), *t))
    intent = json.loads((FOLDER / "zurich-intent.json").read_text())
    for i, v4 in enumerate(intent["volumes"]):
        v3 = v4["volume"]
        window = [(parse_instant(v4[k]["value"]) - t0).total_seconds()
                  for k in ("time_start", "time_end")]
        band = [v3[k]["value"] - o.alt for k in ("altitude_lower", "altitude_upper")]
        if "outline_polygon" in v3:
            vs = v3["outline_polygon"]["vertices"]
            e, n = _enu([q["lat"] for q in vs], [q["lng"] for q in vs], o)
            out.append(Keepout(f"volumes[{i}]", Polygon(np.column_stack([e, n])), None, 0.0,
                               *band, *window))
        else:
            c = v3["outline_circle"]
            e, n = _enu([c["center"]["lat"]], [c["center"]["lng"]], o)
            out.append(Keepout(f"volumes[{i}]", None, (float(e[0]), float(n[0])),
                               c["radius"]["value"], *band, *window))
    return out


@pytest.fixture(scope="module")
def planned():
    s = load_scenario("zurich")
    return s, traj4d.plan(s)


def test_zurich_is_listed_and_geographic() -> None:
    s = load_scenario("zurich")
    assert s.units == "m" and s.origin is not None and s.start_time is not None
    kinds = sorted(o.kind for o in s.obstacles)
    assert kinds == ["cylinder", "prism", "prism", "prism"]
    assert {o.name for o in s.obstacles} == {
        "zurich-zones.geojson#hospital", "zurich-zones.geojson#crane-lift",
        "zurich-intent.json#volumes[0]", "zurich-intent.json#volumes[1]"}
    assert all(Path(f).is_file() and Path(f).parent == FOLDER for f in s.input_files)


def test_zurich_plans_ok_refined_and_verified_in_seconds(planned) -> None:
    s, r = planned
    assert r.status == "ok", r.message
    assert r.refined is not None and len(r.refined) > 2
    assert r.metrics["search_seconds"] + r.metrics["refine_seconds"] < 30
    for kind, traj in (("coarse", r.coarse), ("refined", r.refined)):
        assert verify(s, traj, kind=kind).ok, kind


@pytest.mark.parametrize("kind", ["coarse", "refined"])
def test_both_paths_keep_every_keepout_while_it_exists(planned, kind: str) -> None:
    s, r = planned
    traj = getattr(r, kind)
    times = np.union1d(np.arange(0.0, traj.duration, 0.05), traj.t)
    p = traj.position_at(times)
    keepouts = _keepouts(s)
    assert len(keepouts) == 4
    for k in keepouts:
        now = (times >= k.t_on) & (times <= k.t_off)
        gaps = [k.distance(*p[i]) for i in np.flatnonzero(now)]
        assert not gaps or min(gaps) >= MARGIN - 1e-6, (kind, k.name, min(gaps))
    # the U's notch (x 800..1150, y -200..200) is never entered, and the closure is met
    # only after it opens: the path reaches x = 2000 - margin after t = 150 s
    x, y = p[:, 0], p[:, 1]
    assert not np.any((x > 800) & (x < 1150) & (np.abs(y) < 200))
    assert times[np.argmax(x >= 2000 - MARGIN)] >= 150.0


def test_the_closure_matters_without_it_the_path_would_cross_it_while_closed() -> None:
    import yaml

    doc = yaml.safe_load(builtin_scenarios()["zurich"].read_text())
    zones = json.loads((FOLDER / "zurich-zones.geojson").read_text())
    zones["features"] = [f for f in zones["features"] if f["properties"]["name"] != "crane-lift"]
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "zones.geojson").write_text(json.dumps(zones))
        Path(tmp, "zurich-intent.json").write_text((FOLDER / "zurich-intent.json").read_text())
        doc["obstacles"][0]["file"] = "zones.geojson"
        r = traj4d.plan(load_scenario(doc, base_dir=tmp), refine=False)
    assert r.status == "ok", r.message
    times = np.arange(0.0, r.coarse.duration, 0.05)
    x = r.coarse.position_at(times)[:, 0]
    assert np.any((x > 2000) & (x < 2200) & (times < 150.0))
