"""Time windows (issue 13, part 3): ``active: [t_on, t_off]`` on any obstacle.

An obstacle with a window exists only for t_on <= t <= t_off. These tests hold
the world's segment tests to dense sampling and to the static test of the exact
sub-segment flown inside the window, the search to waiting (flying slow) for a
wall to go and to keeping clear of one that appears, the refinement and the
verifier to the window, and the loader to its rules.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

import traj4d
from traj4d.errors import ScenarioError
from traj4d.expressions import parse_expression
from traj4d.geometry.clearance import measure
from traj4d.geometry.flight import Flight
from traj4d.geometry.motion import TimeExpression, constant_spec
from traj4d.geometry.world import World
from traj4d.result import Status
from traj4d.scenario import load_scenario
from traj4d.verification import verify

from .search.conftest import tiny

WINDOW = (20.0, 35.0)


def _fixed(kind: str, margin: float = 0.0):
    """A fixed obstacle of ``kind`` near the origin (a mesh: a closed box)."""
    if kind == "mesh":
        spec = constant_spec("mesh", "mesh", (0, 0, 0), (1.0,),
                             mesh=trimesh.creation.box(extents=(300.0, 200.0, 150.0)))
    else:
        dims = {"ellipsoid": (150, 100, 80), "cuboid": (300, 200, 150),
                "cylinder": (120, 60, 200), "pyramid": (300, 200, 180)}[kind]
        spec = constant_spec(kind, kind, (0, 0, 0), dims, angles=(0.2, 0.1, 0.3)
                             if kind in ("cuboid", "pyramid", "ellipsoid") else (0, 0, 0))
    return dataclasses.replace(spec, margin=margin)


def _flights(rng, n: int, span: float = 500.0):
    p0 = rng.uniform(-span, span, (n, 3))
    p1 = rng.uniform(-span, span, (n, 3))
    short = rng.random(n) < 0.4  # short hops too, some wholly inside a window
    p1[short] = p0[short] + rng.normal(0, 150, (short.sum(), 3))
    v0, v1 = rng.uniform(5, 80, n), rng.uniform(5, 80, n)
    t0 = rng.uniform(0, 50, n)
    t1 = t0 + 2 * np.linalg.norm(p1 - p0, axis=1) / (v0 + v1)
    return p0, p1, t0, t1, v0, v1


def _dense(flights, samples: int = 1500):
    """Every flight at ``samples`` instants: (segment, time, position)."""
    p0, p1, t0, t1, v0, v1 = flights
    fl = Flight.make(p0, p1, t0, t1, v0, v1)
    s = np.linspace(0.0, 1.0, samples)
    seg = np.repeat(np.arange(p0.shape[0]), samples)
    tt = (t0[:, None] + (t1 - t0)[:, None] * s).ravel()
    return seg, tt, fl.position(seg, tt)


# -- the world: fixed obstacles with a window ---------------------------------------
@pytest.mark.parametrize("kind", ["ellipsoid", "cuboid", "cylinder", "pyramid", "mesh"])
@pytest.mark.parametrize("margin", [0.0, 40.0])
def test_a_windowed_fixed_obstacle_is_the_static_test_of_the_part_flown_in_its_window(
        kind, margin) -> None:
    always = _fixed(kind, margin)
    windowed = dataclasses.replace(always, active=WINDOW)
    world, static = World([windowed]), World([always])
    assert not windowed.is_static and windowed.is_fixed and world.has_moving
    assert world.static_ids == [] and world.static_view().windowed == ()
    rng = np.random.default_rng(7)
    flights = _flights(rng, 400)
    p0, p1, t0, t1, v0, v1 = flights
    free = world.segments_free(*flights)
    # the exact answer: the static test of the sub-segment flown inside the window
    fl = Flight.make(p0, p1, t0, t1, v0, v1)
    rows, lo, hi = fl.within(*WINDOW)
    q0, q1, _, _ = fl.sub_segments(rows, lo, hi)
    want = np.ones(len(p0), bool)
    want[rows] = static.segments_free_static(q0, q1)
    assert np.array_equal(free, want)
    # flown wholly inside the window: the static answer; wholly outside: free
    inside = (t0 >= WINDOW[0]) & (t1 <= WINDOW[1])
    outside = (t1 < WINDOW[0]) | (t0 > WINDOW[1])
    assert inside.sum() > 20 and outside.sum() > 100
    assert np.array_equal(free[inside], static.segments_free_static(p0, p1)[inside])
    assert free[outside].all()
    # never a miss against dense sampling of the exact obstacle at the flown instants
    seg, tt, pts = _dense(flights)
    there = (tt >= WINDOW[0]) & (tt <= WINDOW[1])
    hit = np.zeros(len(p0), bool)
    hit[np.unique(seg[there & ~static.points_free(pts)])] = True
    assert hit.any() and not np.any(free & hit)
    # and the points agree with the window
    assert np.array_equal(world.points_free(pts, tt), static.points_free(pts) | ~there)
    # names for messages
    blocked = np.flatnonzero(~free)
    got = world.segment_collisions(p0[blocked], p1[blocked], t0[blocked], t1[blocked],
                                   v0[blocked], v1[blocked])
    assert sorted({k for k, _ in got}) == list(range(blocked.size))
    assert {name for _, name in got} == {always.name}


def test_the_window_is_closed_and_meets_only_the_flown_part() -> None:
    box = dataclasses.replace(constant_spec("cuboid", "box", (500, 0, 100), (100, 100, 100)),
                              active=(10.0, 20.0))
    world = World([box])
    p0, p1 = np.array([[0.0, 0, 100]]), np.array([[1000.0, 0, 100]])
    # at 100 ft/s the vehicle is in the box from t0 + 4.5 s to t0 + 5.5 s; on its face
    # just as the window opens (t0 = 4.5) or closes (t0 = 15.5) it only touches: free
    free = {t0: bool(world.segments_free(p0, p1, t0, t0 + 10, 100, 100)[0])
            for t0 in (0.0, 4.4, 4.5, 4.6, 5.0, 14.0, 15.0, 15.4, 15.5, 16.0)}
    assert free == {0.0: True, 4.4: True, 4.5: True, 4.6: False, 5.0: False, 14.0: False,
                    15.0: False, 15.4: False, 15.5: True, 16.0: True}
    at = np.array([[500.0, 0, 100]] * 4)
    assert world.points_free(at, np.array([9.99, 10.0, 20.0, 20.01])).tolist() == [
        True, False, False, True]
    assert world.obstacles_at(at[0], 15.0) == [0]
    assert world.obstacles_at(at[0], 15.0, static_only=True) == []
    assert world.obstacles_at(at[0], 25.0) == []


def test_windows_apart_are_tested_apart() -> None:
    a = dataclasses.replace(constant_spec("cuboid", "a", (500, 0, 100), (100, 100, 100)),
                            active=(0.0, 3.0))
    b = dataclasses.replace(constant_spec("cuboid", "b", (500, 0, 100), (100, 100, 100)),
                            active=(7.0, 9.0))
    c = constant_spec("cuboid", "c", (500, 400, 100), (100, 100, 100))  # always there
    world = World([a, b, c])
    assert len(world.windowed) == 2 and world.static_ids == [2]
    p0, p1 = np.array([[0.0, 0, 100]] * 3), np.array([[1000.0, 0, 100]] * 3)
    t0 = np.array([0.0, 3.0, -2.0])  # in the box over [4.5, 5.5] s, [7.5, 8.5] s, [2.5, 3.5] s
    assert world.segments_free(p0, p1, t0, t0 + 10, 100, 100).tolist() == [True, False, False]
    assert world.segment_collisions(p0, p1, t0, t0 + 10, 100, 100) == [(1, "b"), (2, "a")]


# -- the world: a moving obstacle with a window -------------------------------------
def _mover(window, margin: float = 0.0):
    spec = constant_spec("ellipsoid", "mover", (0, 0, 0), (150, 100, 80))
    anchor = tuple(TimeExpression(parse_expression(a, ("t",)))
                   for a in ("-300 + 12*t", "200 - 8*t", "0"))
    return dataclasses.replace(spec, anchor=anchor, margin=margin, active=window)


@pytest.mark.parametrize("margin", [0.0, 30.0])
def test_a_windowed_mover_never_misses_a_breach_across_the_window_s_edges(margin) -> None:
    window = (22.0, 31.0)
    world, always = World([_mover(window, margin)]), World([_mover(None, margin)])
    rng = np.random.default_rng(11)
    flights = _flights(rng, 300, span=400.0)
    p0, p1, t0, t1, v0, v1 = flights
    free = world.segments_free(*flights)
    seg, tt, pts = _dense(flights)
    there = (tt >= window[0]) & (tt <= window[1])
    hit = np.zeros(len(p0), bool)
    hit[np.unique(seg[there & ~always.points_free(pts, tt)])] = True
    across = ((t0 < window[0]) & (t1 > window[0])) | ((t0 < window[1]) & (t1 > window[1]))
    assert hit[across].sum() >= 5, "the edges of the window are exercised"
    assert not np.any(free & hit), "a breach inside the window was missed"
    # outside the window the mover is absent, whatever the always-there one does
    outside = (t1 < window[0]) | (t0 > window[1])
    assert free[outside].all() and not always.segments_free(*flights)[outside].all()
    assert np.array_equal(world.points_free(pts, tt), always.points_free(pts, tt) | ~there)
    # conservative, but not much: refused flights come near the obstacle in the window
    mv = always.moving[0]
    d = np.full(len(p0), np.inf)
    np.minimum.at(d, seg[there], mv.distance_at(pts[there], mv.params_at(tt[there])))
    assert np.all(d[~free] < margin + 60.0)


# -- clearance: measured over the window only ---------------------------------------
def test_clearance_of_a_windowed_obstacle_is_measured_in_its_window() -> None:
    box = dataclasses.replace(constant_spec("cuboid", "box", (500, 0, 100), (100, 100, 100)),
                              margin=30.0)
    t = np.array([0.0, 10, 20])
    p = np.array([[0.0, 0, 250], [1000, 0, 150], [2000, 0, 250]])
    v = np.full(3, 100.0)
    always = measure(World([box]), t, p, v).closest
    assert always is not None and abs(always.time - 5.5) < 0.1 and always.distance < 50
    # from t = 10 s on the vehicle is at x >= 1000: at least 450 ft away, first at t = 10 s
    late = measure(World([dataclasses.replace(box, active=(10.0, 20.0))]), t, p, v).closest
    assert late is not None and late.distance == pytest.approx(450.0) and late.time == 10.0
    never = measure(World([dataclasses.replace(box, active=(31.0, 32.0))]), t, p, v)
    assert never.closest is None and never.breaches == ()
    mover = measure(World([_mover((31.0, 32.0))]), t, p, v)
    assert mover.closest is None
    # a breach inside the window is named, with its time and distance
    close = dataclasses.replace(box, active=(4.0, 6.0), margin=60.0)
    got = measure(World([close]), t, p, v)
    assert [b.obstacle for b in got.breaches] == [0] and 4.0 <= got.breaches[0].time <= 6.0


# -- the scenario format ------------------------------------------------------------
WALL = {"type": "cuboid", "center": [1500, 0, 500], "size": [100, 3000, 3000]}


def test_active_is_read_onto_the_spec() -> None:
    s = load_scenario(tiny(obstacles=[{**WALL, "active": [0, 30]},
                                      {**WALL, "center": [2500, 0, 500], "active": ["-5", 1e6]},
                                      {**WALL, "center": [700, 0, 500], "size": [10, 10, 10]}]))
    assert [o.active for o in s.obstacles] == [(0.0, 30.0), (-5.0, 1e6), None]
    assert [o.is_static for o in s.obstacles] == [False, False, True]


PRISM_WALL = {"type": "prism", "polygon": [[1450, -1500], [1550, -1500], [1550, 0],
                                            [1550, 1500], [1450, 1500]],
              "floor": -10, "ceiling": 1500}


def test_a_windowed_prism_lets_the_start_out_and_is_waited_for() -> None:
    # the prism's loader once dropped ``active``: a windowed prism was always there
    s = load_scenario(tiny(obstacles=[{**PRISM_WALL, "active": [0, 30]}]))
    assert s.obstacles[0].active == (0.0, 30.0) and not s.obstacles[0].is_static
    at_start = {"type": "prism", "polygon": [[-100, -100], [100, -100], [0, 100]],
                "floor": 0, "ceiling": 500}
    load_scenario(tiny(obstacles=[{**at_start, "active": [0.5, 5]}]))  # it appears later
    with pytest.raises(ScenarioError, match=r"start"):
        load_scenario(tiny(obstacles=[{**at_start, "active": [-1, 5]}]))
    r = traj4d.plan(s, refine=False, time_limit=120)
    assert r.status == Status.OK, r.message  # passed after it goes, flying slow
    assert verify(s, r.coarse, kind="coarse").ok and r.coarse.duration > 30
    _dense_clear(s, r.coarse, s.obstacles[0])


@pytest.mark.parametrize(("active", "rule"), [
    ([30, 30], "t_on must be < t_off (got [30, 30])"),
    ([40, 30], "t_on must be < t_off"),
    ([0, float("inf")], "finite"),
    ([float("nan"), 3], "finite"),
    ([1, 2, 3], "a list of 2 times [t_on, t_off] (got 3 items)"),
    ([1], "a list of 2 times"),
    (5, "a list of 2 times [t_on, t_off] (got a number)"),
    (["soon", 3], "must be a number"),
    ([True, 3], "not a boolean"),
])
def test_bad_windows_are_refused_with_field_and_rule(active, rule) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(tiny(obstacles=[{**WALL, "active": active}]))
    text = str(err.value)
    assert "obstacles[0].active" in text and rule in text, text


def test_a_bad_window_on_the_command_line_is_one_line_and_exit_2(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(tiny(obstacles=[{**WALL, "active": [9, 3]}])))
    p = subprocess.run([sys.executable, "-m", "traj4d", "info", str(f)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.count("\n") == 1 and "obstacles[0].active" in p.stderr, p.stderr


def test_start_and_goal_inside_windowed_obstacles() -> None:
    at_start = {"type": "cuboid", "center": [0, 0, 250], "size": [200, 200, 200]}
    with pytest.raises(ScenarioError, match=r"start .* inside obstacle .* at t = 0"):
        load_scenario(tiny(obstacles=[{**at_start, "active": [-3, 5]}]))
    with pytest.raises(ScenarioError, match=r"start"):
        load_scenario(tiny(obstacles=[{**at_start, "active": [0, 5]}]))  # closed: t = 0 is in
    load_scenario(tiny(obstacles=[{**at_start, "active": [0.5, 5]}]))  # it appears later
    at_goal = {"type": "ellipsoid", "center": [3000, 0, 250], "semi_axes": [150, 150, 150]}
    with pytest.raises(ScenarioError, match=r"goal .* static obstacle"):
        load_scenario(tiny(obstacles=[at_goal]))
    load_scenario(tiny(obstacles=[{**at_goal, "active": [0, 40]}]))  # arrive after 40 s


# -- the search: waiting, and keeping clear of what appears --------------------------
def _dense_clear(scenario, traj, spec) -> None:
    """The trajectory is outside ``spec`` (without its window) at every instant of it."""
    tt = np.linspace(0.0, traj.duration, 4000)
    tt = tt[spec.active_at(tt)]
    pts = traj.position_at(tt)
    always = World([dataclasses.replace(spec, active=None)])
    assert always.points_free(pts, tt).all()


@pytest.mark.parametrize("weight", [1.0, 100.0])
def test_a_wall_across_the_space_is_passed_after_it_goes_by_flying_slow(weight) -> None:
    T = 30.0
    doc = tiny(obstacles=[{**WALL, "name": "wall", "active": [0, T]}],
               search={"weight": weight})
    s = load_scenario(doc)
    r = traj4d.plan(s, refine=False, time_limit=120)
    assert r.status == Status.OK, r.message
    assert verify(s, r.coarse, kind="coarse").ok
    wall = s.obstacles[0]
    _dense_clear(s, r.coarse, wall)
    # at full speed the wall's face (x = 1450) is 14.5 s away: the vehicle waited
    x_at_T = r.coarse.position_at(np.array([T]))[0, 0]
    assert x_at_T <= 1450.0 and r.coarse.duration > T
    # the always-there wall has no way past it: a proven no_path, not a wait
    blocked = traj4d.plan(load_scenario(tiny(obstacles=[WALL], search={"weight": weight})),
                          refine=False, time_limit=120)
    assert blocked.status == Status.NO_PATH, blocked.message


def test_a_window_that_opens_beside_the_vehicle_is_kept_clear_of_from_t_on() -> None:
    # straight at 60 ft/s the vehicle would be inside this box from about 13 s; it appears
    # at 8 s, while the vehicle is next to it, and stays
    box = {"type": "cuboid", "name": "popup", "center": [1100, 0, 250], "size": [400, 500, 400],
           "active": [8, 1000]}
    s = load_scenario(tiny(obstacles=[box]))
    straight = load_scenario(tiny())
    for weight in (1.0, 100.0):
        r = traj4d.plan(s, refine=False, weight=weight, time_limit=120)
        assert r.status == Status.OK, r.message
        assert verify(s, r.coarse, kind="coarse").ok
        _dense_clear(s, r.coarse, s.obstacles[0])
        free_path = traj4d.plan(straight, refine=False, weight=weight).coarse
        assert not verify(s, free_path, kind="coarse").ok  # the box does get in the way


def test_refinement_passes_a_wall_after_its_window_and_keeps_out_of_a_post() -> None:
    # the coarse path crosses the wall's place after it goes: no plane can hold that
    # segment off the wall, a time constraint keeps it after the window instead
    doc = tiny(obstacles=[{**WALL, "name": "wall", "active": [0, 30]},
                          {"type": "cylinder", "name": "post", "base": [2200, 0, 0],
                           "radius_bottom": 150, "radius_top": 150, "height": 800,
                           "active": [0, 1000]}])
    s = load_scenario(doc)
    r = traj4d.plan(s, time_limit=180)
    assert r.status == Status.OK, r.message
    assert verify(s, r.coarse, kind="coarse").ok and verify(s, r.refined, kind="refined").ok
    for spec in s.obstacles:
        _dense_clear(s, r.refined, spec)
    assert r.refined.position_at(np.array([30.0]))[0, 0] <= 1450.0


def test_keepout_pairs_only_the_segments_that_can_meet_the_window() -> None:
    from traj4d.refine.keepout import in_window

    spec = dataclasses.replace(constant_spec("cuboid", "b", (0, 0, 0), (1, 1, 1)),
                               active=(50.0, 60.0))
    times = np.linspace(0.0, 100.0, 101)  # one node a second; padded by 10 s + 1 s
    ks = np.arange(100)
    got = in_window(spec, times, ks, 0.1)
    assert np.array_equal(got, np.arange(38, 72))  # [k - 11, k + 12] meets [50, 60]
    assert np.array_equal(in_window(dataclasses.replace(spec, active=None), times, ks, 0.1), ks)


# -- the verifier and the command line -----------------------------------------------
def test_verify_names_a_breach_inside_the_window_and_accepts_one_outside() -> None:
    box = {"type": "cuboid", "name": "gate", "center": [1500, 0, 250], "size": [200, 200, 200],
           "margin": 20}
    straight = traj4d.plan(load_scenario(tiny()), refine=False).coarse
    t_cross = float(np.interp(1500.0, straight.x, straight.t))
    early = load_scenario(tiny(obstacles=[{**box, "active": [0, t_cross - 5]}]))
    assert verify(early, straight, kind="coarse").ok
    during = load_scenario(tiny(obstacles=[{**box, "active": [t_cross - 1, t_cross + 1]}]))
    check = verify(during, straight, kind="coarse")
    assert not check.ok and check.rules == ("collision",)
    msg = check.violations[0].message
    assert "'gate'" in msg and "at t " in msg and "present for t in" in msg, msg


def test_traj4d_verify_on_a_planned_result(tmp_path: Path) -> None:
    doc = tiny(obstacles=[{**WALL, "name": "wall", "active": [0, 30]}])
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(doc))
    out = tmp_path / "r.json"
    env = {"MPLBACKEND": "Agg"}
    run = [sys.executable, "-m", "traj4d"]
    p = subprocess.run([*run, "plan", str(f), "--out", str(out), "--no-refine"],
                       capture_output=True, text=True, env={**_env(), **env})
    assert p.returncode == 0, p.stderr + p.stdout
    p = subprocess.run([*run, "verify", str(f), str(out)], capture_output=True, text=True,
                       env={**_env(), **env})
    assert p.returncode == 0 and "valid" in p.stdout, p.stderr + p.stdout
    # the same result against the wall always there: refused, the wall named
    doc["obstacles"][0].pop("active")
    g = tmp_path / "always.yaml"
    g.write_text(yaml.safe_dump(doc))
    p = subprocess.run([*run, "verify", str(g), str(out)], capture_output=True, text=True,
                       env={**_env(), **env})
    assert p.returncode == 1 and "wall" in p.stdout + p.stderr, p.stderr + p.stdout
    assert json.loads(out.read_text())["status"] == "ok"


def _env() -> dict[str, str]:
    import os

    return dict(os.environ, PYTHONIOENCODING="utf-8")


def test_a_prism_keeps_its_window() -> None:
    # prisms are built apart from the anchored kinds (their footprint): the window must
    # reach them too, or a prism that is gone would still block the flight
    doc = tiny(obstacles=[{"type": "prism", "name": "zone", "floor": -10, "ceiling": 2000,
                           "polygon": [[1000, -300], [2000, -300], [2000, 300], [1000, 300]],
                           "active": [0, 30]}])
    s = load_scenario(doc)
    assert s.obstacles[0].active == (0.0, 30.0)
    assert [s.world.names[i] for w in s.world.windowed for i in w.ids] == ["zone"]
    inside = np.array([[1500.0, 0.0, 250.0]])
    assert not s.world.points_free(inside, 10.0)[0]
    assert s.world.points_free(inside, 40.0)[0]


def test_a_wall_that_closes_the_space_later_is_passed_before_it_appears() -> None:
    # the same wall, there from 25 s on and for good: the only way is through its place
    # before then (its face at x = 1450 is 24 s away at the start speed of 60 ft/s, 14.5 s
    # at full speed), so the vehicle must not dawdle
    T = 25.0
    s = load_scenario(tiny(obstacles=[{**WALL, "name": "wall", "active": [T, 1000]}]))
    for weight in (1.0, 100.0):
        r = traj4d.plan(s, refine=False, weight=weight, time_limit=120)
        assert r.status == Status.OK, r.message
        assert verify(s, r.coarse, kind="coarse").ok
        _dense_clear(s, r.coarse, s.obstacles[0])
        # beyond the wall's far face (x = 1550) before it appears
        assert r.coarse.position_at(np.array([T]))[0, 0] >= 1550.0
