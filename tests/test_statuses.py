"""Statuses, argument checks and the stop condition: the answers a planner owes
whatever it is given (issue "twelve wrong answers", items 1, 5, 6, 7, 10, 11).

Each case here got a wrong answer on afd3f93: a false ``no_path``, a traceback,
a lost file, a hang or a limit not honoured.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import pytest
import yaml

import traj4d
from traj4d.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, main
from traj4d.errors import ArgumentError, ScenarioError
from traj4d.io import read_result, write_result
from traj4d.result import Result, Status


def fig10(**changes) -> dict:
    doc = yaml.safe_load(
        (resources.files("traj4d") / "scenarios" / "paper-fig10.yaml").read_text()
    )
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(doc.get(key), dict):
            doc[key] = {**doc[key], **value}
        else:
            doc[key] = value
    return copy.deepcopy(doc)


def small(**changes) -> dict:
    """fig10's vehicle on a 6 x 6 x 6 grid with no obstacles: searches exhaust in a blink."""
    doc = fig10(grid={"nx": 6, "ny": 6, "nh": 6, "nt": 60, "horizon": 200, "depth": 2},
                space={"length": 1200, "width": 1200, "height": 1200},
                start={"x": 0, "y": 0, "h": 200, "v": 20},
                goal={"x": 1200, "y": 0, "h": 200},
                search={"weight": 1}, obstacles=[])
    return fig10(**{**doc, **changes})


# -- statuses ------------------------------------------------------------------------


def test_status_is_an_enum_of_words_and_error_is_falsy():
    r = Result("x", "error", "boom")
    assert r.status is Status.ERROR and r.status == "error" and not r
    assert Result("x", "ok").status is Status.OK
    with pytest.raises(ValueError, match="status must be one of"):
        Result("x", "done")
    assert [s.value for s in Status] == ["ok", "no_path", "timeout", "refine_failed", "error"]


def test_an_error_result_round_trips_through_json(tmp_path: Path):
    path = tmp_path / "r.json"
    write_result(Result("x", Status.ERROR, "internal error: boom"), path)
    assert json.loads(path.read_text())["status"] == "error"
    assert read_result(path).status is Status.ERROR


def test_an_exception_inside_the_search_is_error_not_no_path(monkeypatch):
    from traj4d.search import astar

    def broken(*args, **kwargs):
        raise RuntimeError("injected failure")

    monkeypatch.setattr(astar.Search, "run", broken)
    r = traj4d.plan("paper-fig10", refine=False)
    assert r.status is Status.ERROR
    assert "internal error" in r.message and "RuntimeError: injected failure" in r.message


def test_a_search_path_that_fails_verification_is_error(monkeypatch):
    from traj4d import verification

    real = verification.verify

    def strict(scenario, traj, kind="refined", world=None):
        import dataclasses

        check = real(scenario, traj, kind=kind, world=world)
        extra = verification.Violation("injected", 0, "injected violation")
        return dataclasses.replace(check, violations=(extra, *check.violations))

    monkeypatch.setattr(verification, "verify", strict)
    r = traj4d.plan("paper-fig10", refine=False)
    assert r.status is Status.ERROR
    assert "failed verification (injected violation)" in r.message


def test_an_internal_error_exits_3_with_one_line(monkeypatch, tmp_path: Path, capsys):
    from traj4d.search import astar

    monkeypatch.setattr(astar.Search, "run", lambda *a, **k: 1 / 0)
    out = tmp_path / "r.json"
    assert main(["plan", "paper-fig10", "--no-refine", "--quiet", "--out", str(out)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "internal error" in err[0] and "ZeroDivisionError" in err[0]
    assert EXIT_INTERNAL == 3


# -- arguments -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argument", "value"),
    [("weight", -1.0), ("weight", float("nan")), ("weight", float("inf")), ("weight", 0),
     ("weight", "2"), ("weight", True), ("time_limit", -1.0), ("time_limit", 0),
     ("time_limit", float("nan")), ("max_expansions", 1.5), ("max_expansions", 0),
     ("max_expansions", True), ("max_expansions", 2**63), ("refine", "no")],
)
def test_plan_refuses_bad_arguments_naming_them(argument: str, value):
    with pytest.raises(ArgumentError, match=f"^{argument}: ") as caught:
        traj4d.plan("paper-fig10", **{argument: value})
    assert isinstance(caught.value, ValueError)


def test_an_infinite_time_limit_means_no_limit():
    r = traj4d.plan("paper-fig10", refine=False, time_limit=float("inf"))
    assert r.status is Status.OK


@pytest.mark.parametrize(
    "args",
    [("--weight", "inf"), ("--weight", "nan"), ("--weight", "-1"),
     ("--max-expansions", "99999999999999999999"), ("--max-expansions", "0"),
     ("--time-limit", "-5"), ("--time-limit", "nan")],
)
def test_cli_refuses_bad_numbers_with_one_line(tmp_path: Path, args):
    proc = subprocess.run([sys.executable, "-m", "traj4d", "plan", "paper-fig10", *args,
                           "--out", str(tmp_path / "r.json")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == EXIT_BAD_INPUT, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and args[0] in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "r.json").exists()


# -- inputs are never overwritten ------------------------------------------------------


def test_out_equal_to_the_scenario_is_refused_and_the_file_kept(tmp_path: Path, monkeypatch):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(fig10()))
    before = scenario.read_bytes()
    monkeypatch.chdir(tmp_path)
    for out in (str(scenario), "s.yaml", "./s.yaml"):
        assert main(["plan", str(scenario), "--no-refine", "--out", out]) == EXIT_BAD_INPUT
        assert scenario.read_bytes() == before


def test_out_equal_to_a_mesh_input_is_refused(tmp_path: Path):
    import trimesh

    mesh = tmp_path / "box.stl"
    trimesh.creation.box(extents=(200, 200, 200)).export(mesh)
    before = mesh.read_bytes()
    doc = fig10(obstacles=[{"type": "mesh", "file": "box.stl", "position": [5000, 800, 300]}])
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    assert main(["plan", str(scenario), "--no-refine", "--out", str(mesh)]) == EXIT_BAD_INPUT
    assert mesh.read_bytes() == before


# -- the goal grid point is the start's ------------------------------------------------


def test_goal_at_the_start_point_without_goal_speed_is_the_start_alone():
    doc = small(goal={"x": 10, "y": 0, "h": 200})
    r = traj4d.plan(doc, refine=False)
    assert r.status is Status.OK and len(r.coarse) == 1
    assert traj4d.verify(traj4d.load_scenario(doc), r.coarse, kind="coarse").ok


def test_goal_at_the_start_point_with_another_speed_is_reached_by_coming_back():
    # on afd3f93: no_path "internal error ... speed 20 != goal speed 0"
    doc = small(goal={"x": 10, "y": 0, "h": 200, "v": 0})
    r = traj4d.plan(doc, refine=False, time_limit=10)
    assert r.status in (Status.OK, Status.NO_PATH, Status.TIMEOUT), r.message
    assert "internal error" not in r.message
    if r.status is Status.OK:
        assert len(r.coarse) > 1 and r.coarse.v[-1] == 0
        assert traj4d.verify(traj4d.load_scenario(doc), r.coarse, kind="coarse").ok
    if r.status is Status.NO_PATH:  # honest only when the space was exhausted
        from .search.reference import uniform_cost

        assert uniform_cost(traj4d.load_scenario(doc))[0] == float("inf")


def test_running_out_of_merged_states_is_no_proof(monkeypatch):
    # the same goal: the search keeping one arrival per (grid point, time index), eq. 59,
    # runs out of states in under a second (afd3f93 to 83f8bc0 answered no_path there);
    # where the bounded complete search cannot run (its tables over their size), the
    # search keeping every arrival cannot finish in 3 s, so the answer is a timeout
    # that says why, never a no_path
    from traj4d.search import bounded

    monkeypatch.setattr(bounded, "MAX_TABLE", 0)
    doc = small(goal={"x": 10, "y": 0, "h": 200, "v": 0})
    r = traj4d.plan(doc, refine=False, time_limit=3)
    assert r.status is Status.TIMEOUT, r.message
    assert "eq. 59" in r.message and "proves nothing" in r.message


def test_running_out_of_merged_states_is_settled_by_the_bounded_search():
    # the same goal, with the complete search bounded by the horizon (search/bounded.py,
    # docs/paper-notes.md note 14) after the merged pass: a proof, within the limit
    doc = small(goal={"x": 10, "y": 0, "h": 200, "v": 0})
    r = traj4d.plan(doc, refine=False, time_limit=10)
    assert r.status is Status.NO_PATH, r.message
    assert "every arrival kept" in r.message and "horizon of 200 s" in r.message


# -- limits and clocks -----------------------------------------------------------------


def test_no_path_proofs_honour_the_time_limit():
    # a wall across the whole space, thinner than a grid cell: the point tests cannot
    # see it, the segment proof has to walk every grid point; on afd3f93 the answer
    # came after 41 s against a 5 s limit
    doc = fig10(obstacles=[{"type": "cuboid", "center": [5100, 0, 1400],
                            "size": [20, 3000, 3000]}])
    scenario = traj4d.load_scenario(doc)
    traj4d.plan("paper-fig10", refine=False)  # the compiled code loaded
    for weight in (100, 1):
        t0 = time.perf_counter()
        r = traj4d.plan(scenario, refine=False, weight=weight, time_limit=3)
        seconds = time.perf_counter() - t0
        assert r.status in (Status.NO_PATH, Status.TIMEOUT)
        assert seconds <= 1.5 * 3 + 1 + r.metrics["compile_seconds"], (weight, seconds)


def test_a_cancel_stops_the_search_as_a_timeout():
    doc = fig10(obstacles=[{"type": "cuboid", "center": [5100, 0, 1400],
                            "size": [20, 3000, 3000]}])
    calls = []

    def cancel() -> bool:
        calls.append(1)
        return len(calls) > 3

    r = traj4d.plan(doc, refine=False, weight=100, time_limit=None, cancel=cancel)
    assert r.status is Status.TIMEOUT and "cancelled" in r.message


def test_a_vanishing_climb_rate_plans_level_flight_and_returns(tmp_path: Path):
    # on afd3f93 the relaxed bound looped for ever (tau + delta == tau): run in a
    # child process so that a hang fails the test instead of the suite
    doc = fig10(vehicle={"climb_rate_max": 1e-300}, search={"weight": 1})
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(doc))
    code = ("import sys, traj4d; r = traj4d.plan(sys.argv[1], refine=False, time_limit=None);"
            " print(r.status); print(max(abs(r.coarse.h - r.coarse.h[0])))")
    proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                          text=True, timeout=300)
    status, climb = proc.stdout.split()
    assert status == "ok" and float(climb) == 0.0


def test_cost_weights_that_overflow_are_bad_input():
    with pytest.raises(ScenarioError, match=r"^<dict>: cost: .*too large"):
        traj4d.load_scenario(fig10(cost={"kd": 1e308, "kt": 1e308}))
    with pytest.raises(ScenarioError, match="cost"):
        traj4d.load_scenario(fig10(cost={"kd": 0, "kt": 1e299}))
    r = traj4d.plan(fig10(cost={"kd": 1e200, "kt": 1e200}), refine=False)  # large, fine
    assert r.status is Status.OK and r.metrics["coarse"]["cost"] < float("inf")


def test_a_start_alone_coarse_path_is_refined_into_the_hop_to_the_exact_goal():
    # on afd3f93: refine_failed "the coarse path has fewer than 2 samples"
    doc = small(goal={"x": 10, "y": 0, "h": 200})
    s = traj4d.load_scenario(doc)
    r = traj4d.plan(s)
    assert r.status is Status.OK, r.message
    assert len(r.coarse) == 1 and len(r.refined) >= 2
    assert traj4d.verify(s, r.refined, kind="refined").ok
    assert r.best is r.refined
    end = r.refined.points[-1]
    assert abs(end - [10, 0, 200]).max() <= 1e-3


def test_a_cancel_after_the_search_stops_the_refinement(monkeypatch):
    state = {"searched": False}

    def cancel() -> bool:  # never during the search; always once it has returned
        return state["searched"]

    from traj4d.search import astar

    real = astar.Search.run

    def run(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        state["searched"] = True
        return out

    monkeypatch.setattr(astar.Search, "run", run)
    r = traj4d.plan("paper-fig10", cancel=cancel)
    assert r.status is Status.REFINE_FAILED and "cancelled" in r.message
    assert not r.coarse.is_empty
