"""Refining in a crowded world: the trust region, its exact pairing and the time budget.

The city (2,506 buildings) refines only because the NLP pairs exactly the buildings
that can bind within a trust region around the warm start (refine/corridor.py);
each attempt's IPOPT gets a share of the time left, so a longer time limit gives
it more. The city's slice here is a corner of the built-in city with its density,
its margin and its grid spacing, small enough for the suite.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import traj4d
from traj4d.api import trajectory_metrics
from traj4d.geometry.world import World
from traj4d.options import StopCondition
from traj4d.refine import RefineOptions, refine, smoother
from traj4d.refine.corridor import point_segment_distances, segment_box_distances
from traj4d.refine.nlp import NlpOptions, RefineNLP
from traj4d.scenario import builtin_scenarios, load_scenario
from traj4d.trajectory import Trajectory
from traj4d.verification import verify

ROOT = Path(__file__).resolve().parents[1]

SCENARIO = """\
format: 1
name: corridor
units: ft
vehicle: {{v_min: 0, v_max: 100, a_min: -3.2174, a_max: 3.2174, yaw_rate_max: 40,
          climb_rate_max: 20, max_path_angle: 50, max_heading_change: 30}}
start: {{x: 0, y: 0, h: 250, v: 60}}
goal: {{x: 5000, y: 0, h: 250}}
space: {{length: 5000, width: 2500, height: 1500}}
grid: {{nx: 15, ny: 30, nh: 18, nt: 200, horizon: 200, depth: 3}}
cost: {{kd: 0.5, kt: 0.5}}
safety: {{margin: 30}}
obstacles:
{obstacles}
"""


def corridor_scenario(tmp_path, *blocks: tuple[str, float]):
    """Fly east along y = 0; each block ``(name, y of its south face)`` a 400 ft cube."""
    lines = [f"  - {{name: {n}, type: cuboid, center: [2500, {y + 200}, 250],"
             " size: [400, 400, 400]}" for n, y in blocks]
    path = tmp_path / "corridor.yaml"
    path.write_text(SCENARIO.format(obstacles="\n".join(lines) or "  []"))
    return load_scenario(path)


def straight(s) -> Trajectory:
    return Trajectory.from_path(np.array([[0.0, 0, 250], [2500, 0, 250], [5000, 0, 250]]),
                                [60.0, 60.0, 60.0])


# ---------------------------------------------------------------- the exact pairing


def test_segment_box_distance_is_a_lower_bound() -> None:
    rng = np.random.default_rng(7)
    box = np.array([[-1.0, -2.0, -0.5], [1.0, 2.0, 0.5]])
    a, b = rng.uniform(-6, 6, (200, 3)), rng.uniform(-6, 6, (200, 3))
    bound = segment_box_distances(a, b, box)
    steps = 4000
    s = np.linspace(0, 1, steps + 1)
    p = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    gap = np.maximum(np.maximum(box[0] - p, p - box[1]), 0)
    sampled = np.sqrt((gap**2).sum(axis=2)).min(axis=1)
    seg = np.linalg.norm(b - a, axis=1)
    true_at_least = np.maximum(sampled - seg / (2 * steps), 0)  # the samples' own slack
    assert np.all(bound <= true_at_least + 1e-12)
    assert np.all(sampled - bound <= seg / 100)  # and a close one
    assert (bound == 0).any() and (bound > 0).any()


def test_point_segment_distances() -> None:
    nodes = np.array([[0.0, 0, 0], [10, 0, 0], [10, 10, 0]])
    pts = np.array([[5.0, 3, 0], [-4, 0, 3], [13, 5, 0]])
    np.testing.assert_allclose(point_segment_distances(pts, nodes),
                               [[3, 5], [5, math.sqrt(205)], [math.sqrt(34), 3]])


@pytest.mark.parametrize(("south", "paired"),
                         [(60.0, True), (129.0, True), (140.0, False), (400.0, False)])
def test_the_trust_region_pairs_exactly_the_obstacles_that_can_bind(tmp_path, south, paired):
    # trust radius 100 ft, margin 30 ft (+ the solver's 0.5): a block within 130.5 ft of
    # the warm path can bind and is kept; one farther cannot and is left out (the
    # distance bound loses at most 1/126 of a 167 ft segment)
    s = corridor_scenario(tmp_path, ("block", south))
    coarse = straight(s)
    nlp = RefineNLP(s, coarse, NlpOptions(nodes=30, margin=0.5,
                                          trust_radius=100 / coarse.distance))
    assert nlp.trust_radius == pytest.approx(100)
    assert (nlp.pairs > 0) == paired


def test_a_dropped_obstacle_is_kept_out_by_the_trust_region(tmp_path):
    # the far block is left out of the NLP, the near one at 60 ft is paired; the refined
    # path moves at most the radius and keeps the margin from both, verified on the world
    s = corridor_scenario(tmp_path, ("near", 60.0), ("far", -140.0 - 400.0))
    coarse = straight(s)
    assert verify(s, coarse, kind="coarse").ok
    opts = RefineOptions(nodes=30, trust_radius=100 / coarse.distance, attempts=1)
    out = refine(s, coarse, options=opts)
    assert out.status == "ok", out.message
    assert out.stats["trust_radius"] == pytest.approx(100)
    assert verify(s, out.trajectory, kind="refined").ok
    m = trajectory_metrics(s, out.trajectory)
    assert m["clearance"] >= 30 - 1e-6
    assert np.abs(out.trajectory.points[:, 1]).max() <= 100 + 1e-6  # within the region


def test_the_pairs_shrink_the_radius_to_their_budget(tmp_path):
    s = corridor_scenario(tmp_path, ("a", 60.0), ("b", -460.0))
    coarse = straight(s)
    wide = RefineNLP(s, coarse, NlpOptions(nodes=30, trust_radius=0.25))
    narrow = RefineNLP(s, coarse, NlpOptions(nodes=30, trust_radius=0.25, max_pairs=20))
    assert wide.trust_radius == pytest.approx(0.25 * coarse.distance)
    assert narrow.trust_radius < wide.trust_radius and narrow.pairs <= 20 < wide.pairs


# ---------------------------------------------------------------- the time budget


class _Captured(Exception):
    pass


def _ipopt_budget(monkeypatch, s, coarse, **kwargs) -> float:
    """The IPOPT time cap the first attempt is built with."""
    seen: list[float] = []

    def capture(scenario, guess, options, select_from=(), vehicles=()):
        seen.append(options.max_cpu_time)
        raise _Captured

    monkeypatch.setattr(smoother, "RefineNLP", capture)
    with pytest.raises(_Captured):
        refine(s, coarse, **kwargs)
    return seen[0]


def test_a_longer_time_limit_gives_ipopt_more(tmp_path, monkeypatch):
    s = corridor_scenario(tmp_path)
    coarse = straight(s)
    short = _ipopt_budget(monkeypatch, s, coarse, time_limit=4.0)
    long = _ipopt_budget(monkeypatch, s, coarse, time_limit=300.0)
    assert 1.0 < short <= 2.0  # half of what is left
    assert 140.0 < long <= 150.0  # no fixed 10 s cap
    watch = StopCondition(time_limit=120.0).start()
    assert 50.0 < _ipopt_budget(monkeypatch, s, coarse, stopwatch=watch) <= 60.0
    capped = _ipopt_budget(monkeypatch, s, coarse, time_limit=300.0,
                           options=RefineOptions(max_cpu_time=7.0))
    assert capped == 7.0


def test_no_time_limit_leaves_ipopt_uncapped(tmp_path, monkeypatch):
    s = corridor_scenario(tmp_path)
    assert _ipopt_budget(monkeypatch, s, straight(s)) == smoother.UNBOUNDED_SECONDS


# ---------------------------------------------------------------- the city


def city_slice(tmp_path: Path, blocks: int) -> Path:
    """The built-in city's SW corner: start as in the city, the goal ``blocks``
    intersections NE of it, the same grid spacing, margin and buildings (those near)."""
    text = builtin_scenarios()["city"].read_text()
    start = 960.0
    goal = start + 240.0 * blocks
    length = (goal - start) * math.sqrt(2)
    head, body = text.split("obstacles:\n", 1)
    head = re.sub(r"goal: \{x: \d+, y: \d+,", f"goal: {{x: {goal:g}, y: {goal:g},", head)
    head = re.sub(r"length: [\d.]+,", f"length: {length:.6f},", head)
    head = re.sub(r"nx: \d+,", f"nx: {8 * blocks},", head)
    keep = []
    for line in body.splitlines():
        x, y = (float(v) for v in re.search(r"(?:center|position): \[([-\d.]+), ([-\d.]+)",
                                            line).groups())
        if -300 <= x <= goal + 600 and -300 <= y <= goal + 600:
            keep.append(line)
    if not (tmp_path / "meshes").exists():
        (tmp_path / "meshes").symlink_to(ROOT / "meshes")
    path = tmp_path / f"city-slice-{blocks}.yaml"
    path.write_text(head + "obstacles:\n" + "\n".join(keep) + "\n")
    return path


def test_the_city_keeps_its_margin() -> None:
    s = load_scenario("city")
    assert {o.margin for o in s.obstacles} == {30.0}
    assert load_scenario("downtown").obstacles[0].margin == 30.0


def test_a_small_slice_of_the_city_plans_ok_with_its_margin(tmp_path):
    s = load_scenario(city_slice(tmp_path, 5))
    assert len(s.obstacles) > 100 and {o.margin for o in s.obstacles} == {30.0}
    r = traj4d.plan(s, time_limit=60)
    assert r.status == "ok", r.message
    assert r.refined is not None and len(r.refined) > 0
    assert verify(s, r.refined, kind="refined").ok
    assert r.metrics["refined"]["clearance"] >= 30.0
    assert r.metrics["refined"]["cost"] < r.metrics["coarse"]["cost"]
    assert r.metrics["refine_trust_radius"] < 0.25 * r.coarse.distance  # crowded: narrowed


def test_a_dense_slice_of_the_city_refines_in_one_attempt(tmp_path):
    # 716 buildings along 14 blocks: pairing every building near the path (2,602 pairs)
    # stalled IPOPT at its fixed 10 s cap after 15 iterations; the trust region pairs
    # about 280 and converges
    s = load_scenario(city_slice(tmp_path, 14))
    assert len(s.obstacles) > 700
    r = traj4d.plan(s, refine=False, time_limit=60)
    assert r.status == "ok", r.message
    out = refine(s, r.coarse, time_limit=60, options=RefineOptions(attempts=1))
    assert out.status == "ok", out.message
    assert out.stats["pairs"] < 600
    assert verify(s, out.trajectory, kind="refined").ok
    clearance = trajectory_metrics(s, out.trajectory)["clearance"]
    assert clearance >= 30.0
    # the whole world, not only the paired buildings, is kept out of
    assert World(s.obstacles).segments_free_static(out.trajectory.points[:-1],
                                                   out.trajectory.points[1:]).all()
