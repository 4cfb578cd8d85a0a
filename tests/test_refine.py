"""The smoothing stage: refine() ends verified and no costlier, or says why not.

Scenarios are small YAML files written to tmp_path: fly east 5000 ft from
(0, 0, 250) at 60 ft/s (v_max 100 ft/s) past a couple of ellipsoids and a
cuboid. Coarse paths are hand-made polylines with eq. 57 times, checked with
the coarse verifier first so that every test starts from a valid coarse path.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest

from traj4d.expressions import parse_expression
from traj4d.geometry.frames import rotation
from traj4d.geometry.motion import Constant, ObstacleSpec
from traj4d.refine import RefineOptions, RefineOutcome, refine, samples_from_nodes
from traj4d.refine.field import FieldSmoother
from traj4d.refine.nlp import NlpOptions, solve_nlp
from traj4d.refine.pieces import Pieces, choose_pieces, node_count
from traj4d.refine.shapes import Shape
from traj4d.refine.shapes import rotation as casadi_rotation
from traj4d.refine.smoother import _accepted
from traj4d.scenario import Goal, load_scenario
from traj4d.trajectory import Trajectory
from traj4d.verification import verify

# --------------------------------------------------------------------------- helpers

VEHICLE = """\
vehicle:
  v_min: 0
  v_max: {v_max}
  a_min: -3.2174
  a_max: 3.2174
  yaw_rate_max: 40
  climb_rate_max: 20
  max_path_angle: 50
  max_heading_change: 30
"""

STATIC_OBSTACLES = """\
obstacles:
  - {name: E1, type: ellipsoid, center: [1500, 0, 250], semi_axes: [300, 300, 300]}
  - {name: E2, type: ellipsoid, center: [2500, -600, 0], semi_axes: [300, 300, 300]}
  - {name: C, type: cuboid, center: [3500, 200, 250], size: [400, 400, 600], psi: 20}
"""


def write_scenario(tmp_path, obstacles: str, *, v_max="100", horizon=200, goal_v=None,
                   name="refine-test"):
    goal = "{x: 5000, y: 0, h: 250" + (f", v: {goal_v}" if goal_v is not None else "") + "}"
    text = (
        f"format: 1\nname: {name}\nunits: ft\n"
        + VEHICLE.format(v_max=v_max)
        + "start: {x: 0, y: 0, h: 250, v: 60}\n"
        + f"goal: {goal}\n"
        + "space: {length: 5000, width: 2500, height: 1500}\n"
        + f"grid: {{nx: 15, ny: 30, nh: 18, nt: 200, horizon: {horizon}, depth: 3}}\n"
        + "cost: {kd: 0.5, kt: 0.5}\n"
        + obstacles
    )
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return load_scenario(path)


def polyline(points, speeds) -> Trajectory:
    """A path through ``points`` with eq. 57 times."""
    return Trajectory.from_path(points, speeds)


# around E1 on its north side, between E2 and the cuboid, back to the goal
DOG_LEG = [[0, 0, 250], [1000, 333.3, 250], [1666.7, 416.7, 250], [3500, -250, 250],
           [5000, 0, 250]]
DOG_LEG_V = [60, 75, 90, 100, 100]


def assert_refined(scenario, coarse, out: RefineOutcome):
    assert out.status == "ok", out.message
    traj = out.trajectory
    check = verify(scenario, traj, kind="refined")
    assert check.ok, str(check)
    # docs/result-format.md: samples at most 1 s apart, eq. 57 times, the goal itself
    dt = np.diff(traj.t)
    assert np.all(dt > 0) and dt.max() <= 1.0 + 1e-9
    expected = 2 * traj.segment_lengths / (traj.v[:-1] + traj.v[1:])
    np.testing.assert_allclose(dt, expected, rtol=1e-9)
    g = scenario.goal
    assert np.linalg.norm(traj.points[-1] - [g.x, g.y, g.h]) <= 1e-3
    kd, kt = scenario.cost.kd, scenario.cost.kt
    assert traj.cost(kd, kt) <= coarse.cost(kd, kt)
    assert out.stats["preferred"] == "refined"
    for key in ("ipopt_status", "iterations", "solve_seconds", "attempts", "nodes"):
        assert key in out.stats
    return traj


# --------------------------------------------------------------------------- end to end


def test_static_scenario_refines_verified_and_cheaper(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES)
    coarse = polyline(DOG_LEG, DOG_LEG_V)
    assert verify(s, coarse, kind="coarse").ok
    out = refine(s, coarse)
    traj = assert_refined(s, coarse, out)
    assert out.stats["ipopt_status"] == "Solve_Succeeded"
    # the refined path hugs the obstacles: close to the straight-line cost
    straight = 0.5 * 5000 + 0.5 * (12.43 + (5000 - 994.5) / 100)
    assert traj.cost(0.5, 0.5) < 1.02 * straight


def test_goal_speed_is_met(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES, goal_v=70)
    coarse = polyline(DOG_LEG, [60, 75, 90, 90, 70])
    out = refine(s, coarse)
    traj = assert_refined(s, coarse, out)
    assert traj.v[-1] == pytest.approx(70.0)


def test_moving_obstacle_scenario(tmp_path):
    # an ellipsoid crossing the start-goal line northward at 40 ft/s; it reaches
    # the line at x = 2500 about when a straight flight would get there
    moving = textwrap.dedent("""\
        obstacles:
          - {name: M, type: ellipsoid, center: [2500, "-1500 + 40 * t", 250],
             semi_axes: [300, 300, 300]}
          - {name: T, type: ellipsoid, semi_axes: [200, 200, 200],
             track: [[0, 4000, 1500, 250], [100, 4000, -1500, 250]]}
        """)
    s = write_scenario(tmp_path, moving)
    coarse = polyline([[0, 0, 250], [1333.3, 333.3, 250], [2666.7, 583.3, 250],
                       [4000, 333.3, 250], [5000, 0, 250]], [60, 80, 100, 100, 100])
    assert verify(s, coarse, kind="coarse").ok
    out = refine(s, coarse)
    assert_refined(s, coarse, out)


def test_speed_field_is_respected(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES, v_max='"100 + 200 * abs(2 * y / 2500)"')
    coarse = polyline(DOG_LEG, DOG_LEG_V)
    assert verify(s, coarse, kind="coarse").ok
    out = refine(s, coarse)
    traj = assert_refined(s, coarse, out)
    field = 100 + 200 * np.abs(2 * traj.y / 2500)
    assert np.all(traj.v <= field * (1 + 1e-4))
    # the field pays: somewhere the refined flight is faster than 100 ft/s
    assert traj.v.max() > 100.5


def test_path_on_a_speed_field_kink_refines_in_one_attempt(tmp_path):
    # the coarse path lies exactly on the kink y = 0 of 100 + 200 |2y/D| (the
    # situation of paper-fig14): the smoothed field must let IPOPT converge at once
    hill = "obstacles:\n  - {name: H, type: ellipsoid, center: [2500, 0, 0], " \
           "semi_axes: [600, 800, 320]}\n"
    s = write_scenario(tmp_path, hill, v_max='"100 + 200 * abs(2 * y / 2500)"')
    coarse = polyline([[0, 0, 250], [1600, 0, 400], [3400, 0, 400], [5000, 0, 250]],
                      [60, 90, 95, 95])
    assert verify(s, coarse, kind="coarse").ok
    out = refine(s, coarse)
    traj = assert_refined(s, coarse, out)
    assert out.stats["attempts"] == 1
    assert np.all(traj.v <= (100 + 200 * np.abs(2 * traj.y / 2500)) * (1 + 1e-4))


@pytest.mark.parametrize("text", [
    "100 + 200 * abs(2 * y / 2500)",
    "300 - 0.1 * abs(y - 40)",
    "min(150, 90 + abs(x / 50 - 20)) / 2 + max(10, abs(h - 300))",
    "sqrt(1 + abs(y)) * 3 + exp(-abs(x) / 1000)",
    "abs(sin(y / 100)) + 50 * abs(abs(y) - 10)",
    "-abs(y) * abs(x) / 1000 + 200",
])
def test_field_smoother_is_conservative(text):
    import casadi as ca

    expr = parse_expression(text, ("x", "y", "h"))
    box = (np.array([-100.0, -1250.0, 0.0]), np.array([5000.0, 1250.0, 1500.0]))
    rng = np.random.default_rng(1)
    pts = rng.uniform(box[0], box[1], size=(400, 3))
    pts[:100, 1] = rng.normal(0, 3, 100)  # near the kinks
    pts[100:150, 1] = 0.0
    pts[150:200, 0] = 1000.0
    X, Y, H = (ca.SX.sym(n) for n in "xyh")
    true = expr.evaluate(x=pts[:, 0], y=pts[:, 1], h=pts[:, 2])
    for shape in ("shift", "ratio"):
        sm = FieldSmoother(1e-3, box, pts, shape)
        for side in (+1, -1, 0):
            f = ca.Function("f", [X, Y, H], [sm.to_casadi(expr, [X, Y, H], side)])
            got = np.array([float(f(*p)) for p in pts])
            scale = 1e-12 * max(1.0, float(np.max(np.abs(true))))
            if side > 0:
                assert np.all(got <= true + scale), (text, shape)
            elif side < 0:
                assert np.all(got >= true - scale), (text, shape)
            else:
                np.testing.assert_allclose(got, true, rtol=1e-12, atol=1e-12)
            # the rounding is small (a percent or two of the field here)
            assert np.max(np.abs(got - true)) <= 3e-2 * max(1.0, float(np.max(np.abs(true))))


def test_horizon_too_short_fails_with_reason(tmp_path):
    # at best 60 -> 100 ft/s in 12.4 s, then 100 ft/s: over 52 s for 5000 ft
    s = write_scenario(tmp_path, STATIC_OBSTACLES, horizon=45)
    coarse = polyline(DOG_LEG, DOG_LEG_V)
    out = refine(s, coarse, options=RefineOptions(attempts=2, max_iter=60))
    assert out.status == "refine_failed"
    assert not out
    assert out.trajectory.is_empty
    assert "IPOPT did not converge" in out.message
    assert out.stats["attempts"] == 2


def test_iteration_cap_zero_fails_with_reason(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES)
    coarse = polyline(DOG_LEG, DOG_LEG_V)
    out = refine(s, coarse, options=RefineOptions(max_iter=0, attempts=1))
    assert out.status == "refine_failed"
    assert "Maximum_Iterations_Exceeded" in out.message
    assert out.stats["ipopt_status"] == "Maximum_Iterations_Exceeded"
    assert out.trajectory.is_empty


def test_time_limit_zero_fails_before_solving(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES)
    out = refine(s, polyline(DOG_LEG, DOG_LEG_V), time_limit=0.0)
    assert out.status == "refine_failed"
    assert "time limit" in out.message


def test_too_short_coarse_path_fails(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES)
    out = refine(s, Trajectory.empty())
    assert out.status == "refine_failed"


def test_costlier_refined_prefers_coarse(tmp_path):
    s = write_scenario(tmp_path, "")
    straight = polyline([[0, 0, 250], [5000, 0, 250]], [60, 100])
    detour = polyline(DOG_LEG, DOG_LEG_V)
    out = _accepted(s, straight, detour, 1, {})
    assert out.status == "ok"
    assert out.stats["preferred"] == "coarse"
    assert "coarse" in out.message


def test_outcome_status_is_checked():
    with pytest.raises(ValueError):
        RefineOutcome("maybe")


# --------------------------------------------------------------------------- pieces


@pytest.mark.parametrize("fixed", [True, False])
def test_samples_from_nodes_obey_eq57_and_spacing(fixed):
    pieces = Pieces(True, 1.0 - 1e-9, 4, fixed)
    p = np.array([[0, 0, 0], [250, 0, 0], [500, 40, 10], [700, 80, 10]], float)
    v = np.array([60.0, 90.0, 100.0, 70.0])
    traj = samples_from_nodes(p, v, pieces)
    dt = np.diff(traj.t)
    assert dt.max() <= 1.0
    np.testing.assert_allclose(dt, 2 * traj.segment_lengths / (traj.v[:-1] + traj.v[1:]),
                               rtol=1e-12)
    # every node is a sample, and speeds are linear in time in between
    for q in p:
        assert np.min(np.linalg.norm(traj.points - q, axis=1)) < 1e-9
    if fixed:
        assert len(traj) == 3 * 4 + 1


def test_pieces_first_interval_is_one_second():
    pc = choose_pieces(100.0, 40, 200.0, fixed=False)
    assert pc.long and pc.count * 40 * pc.first >= 200.0 * (1 - 2e-5)
    b = pc.boundaries(2.5)
    assert b[1] == pytest.approx(1.0) and b[-1] == pytest.approx(2.5)
    assert np.diff(b).max() <= 1.0
    short = choose_pieces(5.0, 8, 200.0, fixed=False)
    assert not short.long
    np.testing.assert_allclose(short.boundaries(0.6), [0.0, 0.6])


def test_node_count():
    assert node_count(100.0, 50) == 50
    assert node_count(30.0, 50) == 20
    assert node_count(4.0, 50) == 6


def test_short_flight_uses_short_pieces(tmp_path):
    s = write_scenario(tmp_path, "")
    coarse = polyline([[0, 0, 250], [150, 0, 250], [300, 0, 250]], [60, 62, 64])
    out = refine(dataclasses.replace(s, goal=Goal(300, 0, 250)), coarse)
    assert out.status == "ok", out.message
    assert np.diff(out.trajectory.t).max() <= 1.0


# --------------------------------------------------------------------------- geometry


def test_casadi_rotation_matches_frames():
    import casadi as ca

    phi, theta, psi = 0.3, -0.7, 1.9
    sym = ca.SX.sym("a", 3)
    r = casadi_rotation(sym[0], sym[1], sym[2])
    f = ca.Function("r", [sym], [ca.vertcat(*[ca.horzcat(*row) for row in r])])
    np.testing.assert_allclose(np.array(f([phi, theta, psi])), rotation(phi, theta, psi),
                               atol=1e-12)


def _spec(kind, anchor, dims, angles=(0.0, 0.0, 0.0)):
    return ObstacleSpec(kind, kind, tuple(Constant(a) for a in anchor),
                        tuple(Constant(d) for d in dims), tuple(Constant(a) for a in angles))


@pytest.mark.parametrize(
    "spec, primitive",
    [
        ("ellipsoid", ("Ellipsoid", dict(center=(1, 2, 3), semi_axes=(4, 2, 1)))),
        ("cuboid", ("Cuboid", dict(center=(1, 2, 3), size=(4, 2, 1)))),
        ("cylinder", ("Cylinder", dict(base=(1, 2, 3), radius_bottom=3, radius_top=1,
                                      height=2))),
        ("pyramid", ("Pyramid", dict(base=(1, 2, 3), base_size=(4, 2), height=3))),
    ],
)
def test_support_terms_bound_the_obstacle_tightly(spec, primitive):
    """max of the support terms >= n . x over the obstacle, with equality up to the
    surface sampling: the separating planes are sound and not wasteful."""
    import casadi as ca

    from traj4d.geometry import primitives

    angles = (0.4, -0.3, 0.0 if spec == "cylinder" else 0.8)
    cls_name, kw = primitive
    prim = getattr(primitives, cls_name)(**kw, phi=angles[0], theta=angles[1],
                                         **({} if spec == "cylinder" else {"psi": angles[2]}))
    if spec == "ellipsoid":
        anchor, dims = kw["center"], kw["semi_axes"]
    elif spec == "cuboid":
        anchor, dims = kw["center"], kw["size"]
    elif spec == "cylinder":
        anchor, dims = kw["base"], (kw["radius_bottom"], kw["radius_top"], kw["height"])
    else:
        anchor, dims = kw["base"], (*kw["base_size"], kw["height"])
    shape = Shape(_spec(spec, anchor, dims, angles), np.zeros(3), 1.0)
    verts = np.asarray(prim.to_trimesh().vertices)
    rng = np.random.default_rng(1)
    n = rng.normal(size=(3, 200))
    n /= np.linalg.norm(n, axis=0)
    terms = shape.support_terms(ca.DM(n), 0.0)
    sup = np.max(np.vstack([np.asarray(ca.evalf(t)).reshape(1, -1) for t in terms]), axis=0)
    reach = (verts @ n).max(axis=0)
    assert np.all(sup >= reach - 1e-9)
    assert np.all(sup <= reach + 0.01 * np.max(dims))


def test_nlp_solution_reports_solver_stats(tmp_path):
    s = write_scenario(tmp_path, STATIC_OBSTACLES)
    sol = solve_nlp(s, polyline(DOG_LEG, DOG_LEG_V), NlpOptions(nodes=24))
    assert sol.success and sol.status == "Solve_Succeeded"
    assert sol.iterations > 0 and sol.solve_seconds > 0 and sol.pairs > 0
    assert sol.points.shape == (25, 3) and sol.speeds.shape == (25,)
    assert math.isclose(sol.t_f, 2 * np.sum(np.linalg.norm(np.diff(sol.points, axis=0), axis=1)
                                             / (sol.speeds[:-1] + sol.speeds[1:])), rel_tol=1e-6)


def test_mesh_obstacles_searched_coarse_path():
    """The built-in downtown (closed building meshes, convex-hull outer bounds in the
    NLP), from the A* path."""
    from traj4d.options import StopCondition
    from traj4d.search.astar import Weighting, plan_search

    s = load_scenario("downtown")
    found = plan_search(s, Weighting(weight=s.search.weight), stop=StopCondition(time_limit=30))
    assert found.status == "ok", found.message
    coarse = Trajectory.from_points(found.t, found.points, found.v)
    out = refine(s, coarse)
    assert out.status == "ok", out.message
    assert verify(s, out.trajectory, kind="refined").ok
    assert out.trajectory.cost(s.cost.kd, s.cost.kt) <= coarse.cost(s.cost.kd, s.cost.kt)


# --------------------------------------------------------------------------- speeds at a limit


def _builtin_with(name: str, **fields) -> dict:
    """A built-in scenario as a mapping, with ``section__key=value`` replaced."""
    import yaml

    from traj4d.scenario import builtin_scenarios

    doc = yaml.safe_load(builtin_scenarios()[name].read_text())
    for path, value in fields.items():
        section, key = path.split("__")
        doc[section][key] = value
    return doc


@pytest.mark.parametrize("name, fields", [
    ("paper-fig10", {"start__v": 100}),  # cruise at v_max from the start
    ("paper-fig10", {"vehicle__v_min": 30, "start__v": 30}),  # start at v_min > 0
    ("paper-fig10", {"goal__v": 100}),  # arrive at v_max
    ("paper-fig13", {"start__v": 100}),  # v_max field 100 + 200 |2y/D| is 100 at y = 0
], ids=["start-v_max", "start-v_min", "goal-v_max", "field-start-v_max"])
def test_boundary_speed_at_a_limit_refines(name, fields):
    """Issue 10 item 2: the scenario fixes the start (and goal) speed; the NLP's
    tightened speed bound must not apply there, else a start at v_max is infeasible."""
    import traj4d

    s = load_scenario(_builtin_with(name, **fields))
    res = traj4d.plan(s)
    assert res.status == "ok", res.message
    traj = res.refined
    assert len(traj) >= 2
    check = verify(s, traj, kind="refined")
    assert check.ok, str(check)
    assert traj.v[0] == s.start.v
    if s.goal.v is not None:
        assert traj.v[-1] == pytest.approx(s.goal.v)


def test_ipopt_gets_what_the_build_left_of_the_time_limit(tmp_path, monkeypatch):
    # the NLP's build takes its own time before IPOPT's clock starts: the cap IPOPT
    # solves under is set once the problem is built, from what is left then
    import time

    import traj4d.refine.nlp as nlp

    s = write_scenario(tmp_path, STATIC_OBSTACLES)
    build, limit, caps = 0.4, 1.0, []
    made, set_cap = nlp.RefineNLP.__init__, nlp.RefineNLP.limit_seconds

    def slow_build(self, *args, **kwargs):
        made(self, *args, **kwargs)
        time.sleep(build)

    def record_cap(self, seconds):
        caps.append(seconds)
        set_cap(self, seconds)

    monkeypatch.setattr(nlp.RefineNLP, "__init__", slow_build)
    monkeypatch.setattr(nlp.RefineNLP, "limit_seconds", record_cap)
    refine(s, polyline(DOG_LEG, DOG_LEG_V), time_limit=limit)
    # the first cap is set as the problem is built, the second once it is, for the solve
    assert len(caps) >= 2, caps
    assert caps[0] > 0.5 * (limit - build)  # before the build: half of the whole limit
    assert caps[1] <= 0.5 * (limit - build), caps  # after it: half of what it left


def test_a_failed_solve_reports_ipopt_s_status_not_where_casadi_asserted() -> None:
    from traj4d.refine.nlp import _failure_status

    raised = ("Error in Opti::solve [OptiNode] at .../casadi/core/optistack.cpp:225:\n"
              ".../casadi/core/optistack_internal.cpp:1353: Assertion \"return_success("
              "accept_limit)\" failed:\nSolver failed. You may use opti.debug.value to"
              " investigate the latest values of variables. return_status is"
              " 'Infeasible_Problem_Detected'")
    assert _failure_status(raised) == "Infeasible_Problem_Detected"
    assert _failure_status("Error evaluating Jacobian\nmore") == "error: Error evaluating Jacobian"
    assert _failure_status("") == "error: "
