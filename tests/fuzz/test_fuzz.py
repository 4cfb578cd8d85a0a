"""The fuzzer: its short run (a fixed seed and budget), and tests of its own parts.

The short run is marked ``fuzz`` and is part of the default run. The other
tests check that the generator covers what issue 10 asks for, that the checks
catch each kind of wrong answer (by planting one: ``traj4d.plan`` replaced in
the parent is what the forked child runs), and that the shrinker keeps the
failure while it drops the rest.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

import traj4d
from traj4d.result import Result
from traj4d.trajectory import Trajectory

from . import shrink as shrink_mod
from .check import Budget, Outcome, run_example
from .generate import Example, RunOptions, generate
from .runner import fuzz, read_fixture, write_fixture

# The short run's seed and budget: its 10 examples pass on main at afd3f93. It plans with
# a 20 s time limit instead of the examples' own 2-10 s: on main the refinement does not
# watch the search's clock (issue 10, item 7), so a refined example overruns a tight
# limit depending on the machine's load; the long run (make fuzz) keeps the tight limits
# and reports those overruns. Seeds 2, 3 and 20261215 meet known bugs within 10-16
# examples (item 7, and item 1: the goal in the start's cell with a goal speed).
# About 25 s of CPU: under a minute on the idle 2-core machine, about 3 minutes while
# six agents share it (load 7). Since the prisms and windows streams (issue 13) its
# examples hold 7 prisms and 5 windowed obstacles; still about 12 s at load 2.
SHORT_SEED = 4
SHORT_EXAMPLES = 10
SHORT_TIME_LIMIT = 20.0
SHORT_BUDGET = Budget(reference_seconds=15.0, cost_check=False)

BASE = {
    "format": 1,
    "name": "fuzz-unit",
    "units": "ft",
    "vehicle": {"v_min": 0, "v_max": 100, "a_min": -3.2174, "a_max": 3.2174,
                "yaw_rate_max": 40, "climb_rate_max": 20, "max_path_angle": 50,
                "max_heading_change": 30},
    "start": {"x": 0, "y": 0, "h": 250, "v": 60},
    "goal": {"x": 3000, "y": 0, "h": 250},
    "space": {"length": 3000, "width": 1500, "height": 1000},
    "grid": {"nx": 6, "ny": 4, "nh": 4, "nt": 40, "horizon": 80, "depth": 2},
    "cost": {"kd": 0.5, "kt": 0.5},
    "search": {"weight": 1},
    "obstacles": [],
}


def _example(doc=None, **options) -> Example:
    import copy

    return Example(copy.deepcopy(doc or BASE), RunOptions(**options), 0, 0)


@pytest.mark.fuzz
def test_short_fuzz_run_finds_nothing_on_a_fixed_seed(tmp_path):
    report = fuzz(SHORT_SEED, SHORT_EXAMPLES, tmp_path, found_dir=tmp_path / "found",
                  shrink_failures=False, budget=SHORT_BUDGET, time_limit=SHORT_TIME_LIMIT)
    table = report.table()
    assert report.examples == SHORT_EXAMPLES
    assert not report.found, table
    assert report.invalid <= SHORT_EXAMPLES // 4, table  # the generator makes valid scenarios
    assert report.statuses["ok"] >= SHORT_EXAMPLES // 3, table


def test_generator_covers_what_issue_10_lists(tmp_path):
    seen: Counter = Counter()
    for i in range(300):
        ex = generate(5, i, tmp_path)
        d = ex.doc
        seen["units " + d["units"]] += 1
        for key in ("nx", "ny", "nh"):
            seen[f"{key} {'odd' if d['grid'][key] % 2 else 'even'}"] += 1
        assert 3 <= d["grid"]["nx"] <= 8 and 10 <= d["grid"]["nt"] <= 40
        veh = d["vehicle"]
        seen["speed field"] += isinstance(veh["v_max"], str)
        seen["v_min > 0"] += isinstance(veh["v_min"], str) or veh["v_min"] > 0
        seen["goal speed"] += d["goal"].get("v") is not None
        seen["refine"] += ex.options.refine
        seen["no refine"] += not ex.options.refine
        seen["cli"] += ex.options.cli
        for ob in d["obstacles"]:
            seen[ob["type"]] += 1
            seen["cone"] += ob["type"] == "cylinder" and ob["radius_top"] == 0
            seen["track"] += "track" in ob
            seen["rotated"] += any(ob.get(k) not in (None, 0) for k in ("phi", "theta", "psi"))
            anchor = next((ob[k] for k in ("center", "base", "position") if k in ob), [])
            seen["moving anchor"] += any(isinstance(c, str) for c in anchor)
            sizes = [ob.get(k) for k in ("semi_axes", "size", "base_size", "radius_bottom",
                                         "radius_top", "height")]
            flat = [c for s in sizes if s is not None for c in (s if isinstance(s, list) else [s])]
            seen["size in t"] += any(isinstance(c, str) for c in flat)
            if ob["type"] == "mesh":
                seen["generated mesh" if "gen-" in ob["file"] else "builtin mesh"] += 1
    wanted = ["units ft", "units m", "nx odd", "nx even", "ny odd", "ny even", "nh odd",
              "nh even", "speed field", "v_min > 0", "goal speed", "refine", "no refine", "cli",
              "ellipsoid", "cuboid", "cylinder", "pyramid", "mesh", "cone", "track", "rotated",
              "moving anchor", "size in t", "generated mesh", "builtin mesh"]
    missing = [w for w in wanted if seen[w] == 0]
    assert not missing, (missing, seen)


def test_generator_draws_prisms_and_windows_of_every_form(tmp_path):
    from traj4d.geometry.footprint import footprint

    seen: Counter = Counter()
    horizons = []
    for i in range(200):
        d = generate(5, i, tmp_path).doc
        horizon = d["grid"]["horizon"]
        horizons.append(horizon)
        for ob in d["obstacles"]:
            if ob["type"] == "prism":
                seen["prism"] += 1
                poly = [tuple(p) for p in ob["polygon"]]
                fp = footprint(tuple(poly[:-1] if poly[0] == poly[-1] else poly))
                seen["concave" if not fp.convex else "convex"] += 1
                seen["collinear"] += len(fp.vertices) < len(set(poly))
                seen["closed ring"] += poly[0] == poly[-1]
                seen["floor 0"] += ob["floor"] == 0
                seen["floor < 0"] += ob["floor"] < 0
                seen["sliver"] += ob["name"].startswith("prism-sliver")
                assert ob["floor"] < ob["ceiling"]
            seen[ob["name"]] += ob["name"].endswith("-trap")
            if "active" in ob:
                on, off = ob["active"]
                assert on < off
                seen["window on " + ob["type"]] += 1
                seen["before the start"] += off < 0
                seen["past the horizon"] += on > horizon
                seen["negative t_on"] += on < 0 < off
                seen["opens mid-flight"] += 0 < on < horizon
                seen["short"] += off - on <= 0.5
    wanted = ["prism", "concave", "convex", "collinear", "closed ring", "floor 0", "floor < 0",
              "sliver", "before the start", "past the horizon", "negative t_on",
              "opens mid-flight", "short", "start-trap", "goal-trap",
              *(f"window on {k}" for k in
                                            ("ellipsoid", "cuboid", "cylinder", "pyramid",
                                             "mesh", "prism"))]
    missing = [w for w in wanted if seen[w] == 0]
    assert not missing, (missing, seen)


def test_prisms_and_windows_leave_the_rest_of_an_example_as_it_was(tmp_path):
    """Their own streams: without the prisms, windows and contact pairs, an example is
    what the generator drew before they existed (so old seeds and fixtures keep their
    meaning)."""
    from . import generate as gen_mod

    for i in range(40):
        new = generate(7, i, tmp_path / "a")
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(gen_mod._Gen, "prisms", lambda self, *a: None)
            mp.setattr(gen_mod._Gen, "windows", lambda self, *a: None)
            mp.setattr(gen_mod._Gen, "at_the_ends", lambda self, *a: None)
            mp.setattr(gen_mod._Gen, "contact_pairs", lambda self, *a: None)
            old = generate(7, i, tmp_path / "a")
        kept = [{k: v for k, v in ob.items() if k != "active"} for ob in new.doc["obstacles"]
                if ob["type"] != "prism" and not ob["name"].endswith("-trap")
                and not ob["name"].startswith("pair-")]
        assert kept == old.doc["obstacles"]
        assert {k: v for k, v in new.doc.items() if k != "obstacles"} == {
            k: v for k, v in old.doc.items() if k != "obstacles"}
        assert new.options == old.options


def test_an_example_is_reproduced_from_seed_and_index_alone(tmp_path):
    a = generate(3, 17, tmp_path / "a")
    generate(3, 16, tmp_path / "b")  # another example in between changes nothing
    b = generate(3, 17, tmp_path / "b")
    assert a.doc == b.doc and a.options == b.options


def test_a_correct_answer_passes_every_check(tmp_path):
    out = run_example(_example(), tmp_path)
    assert out.status == "ok" and out.failures == [] and out.reference == "agrees"


def _planted(monkeypatch, fake) -> None:
    monkeypatch.setattr(traj4d, "plan", fake)


def test_a_false_no_path_is_caught_by_the_reference(tmp_path, monkeypatch):
    _planted(monkeypatch, lambda s, **kw: Result(s.name, "no_path", "search exhausted"))
    out = run_example(_example(), tmp_path)
    assert out.kinds == ("no_path",)


def test_a_path_through_an_obstacle_is_caught(tmp_path, monkeypatch):
    doc = dict(BASE, obstacles=[{"type": "cuboid", "center": [1500, 0, 250],
                                 "size": [200, 200, 200]}])

    _planted(monkeypatch, _straight_through)  # straight through the cube at 60 ft/s
    out = run_example(_example(doc), tmp_path, Budget(cost_check=False))
    assert "verify_coarse" in out.kinds and "sampled" in out.kinds


def test_a_path_along_the_face_two_cuboids_share_is_caught(tmp_path, monkeypatch):
    halves = [{"type": "cuboid", "center": [1500, y, 250], "size": [200, 200, 200]}
              for y in (-100, 100)]
    _planted(monkeypatch, _straight_through)  # along y = 0, the face both share
    out = run_example(_example(dict(BASE, obstacles=halves)), tmp_path, Budget(cost_check=False))
    assert "seam" in out.kinds, out.failures  # in neither open cuboid, yet inside the wall
    # one cuboid alone, its face grazed: no seam
    alone = [dict(halves[1])]
    out = run_example(_example(dict(BASE, obstacles=alone)), tmp_path / "alone",
                      Budget(cost_check=False))
    assert "seam" not in out.kinds, out.failures


def _straight_through(s, **kw):
    """An ``ok`` answer flying straight along x at 60 ft/s (inside x 1400-1600 from
    23.3 s to 26.7 s), whatever the obstacles."""
    x = np.linspace(0, 3000, 7)
    pts = np.column_stack([x, np.zeros(7), np.full(7, 250.0)])
    traj = Trajectory.from_points(x / 60.0, pts, np.full(7, 60.0))
    m = {"coarse": traj.metrics(0.5, 0.5), "compile_seconds": 0.0}
    return Result(s.name, "ok", "", coarse=traj, metrics=m)


@pytest.mark.parametrize(("kind", "shape"), [
    ("cuboid", {"center": [1500, 0, 250], "size": [200, 200, 200]}),
    ("prism", {"polygon": [[1400, -100], [1600, -100], [1600, 100], [1500, 0], [1400, 100]],
               "floor": 0, "ceiling": 400}),
])
def test_the_sampled_check_sees_an_obstacle_only_in_its_window(tmp_path, monkeypatch, kind,
                                                                shape):
    _planted(monkeypatch, _straight_through)
    budget = Budget(cost_check=False)
    outcomes = {}
    for label, active in (("after", [40, 100]), ("before", [-10, 20]), ("brief", [25, 25.05])):
        doc = dict(BASE, obstacles=[{"type": kind, **shape, "active": active}])
        outcomes[label] = run_example(_example(doc), tmp_path / label, budget)
    assert outcomes["after"].failures == [] and outcomes["before"].failures == []
    # a 0.05 s window, shorter than the even samples' spacing (0.125 s): still seen
    assert "sampled" in outcomes["brief"].kinds, outcomes["brief"].failures


def test_an_escaping_exception_and_an_overrun_are_caught(tmp_path, monkeypatch):
    def boom(s, **kw):
        raise ValueError("deep in the search")

    _planted(monkeypatch, boom)
    assert run_example(_example(), tmp_path / "a").kinds == ("exception",)

    def slow(s, **kw):
        time.sleep(1.5 * kw["time_limit"] + 1.2)
        return Result(s.name, "timeout", "time limit", metrics={"compile_seconds": 0.0})

    _planted(monkeypatch, slow)
    assert run_example(_example(time_limit=0.1), tmp_path / "b").kinds == ("overrun",)


def test_a_hang_is_killed_and_reported(tmp_path, monkeypatch):
    _planted(monkeypatch, lambda s, **kw: time.sleep(60))
    t0 = time.monotonic()
    out = run_example(_example(time_limit=0.1), tmp_path, Budget(hang_slack=1.0))
    assert out.kinds == ("hang",) and time.monotonic() - t0 < 10


def test_an_input_error_is_counted_not_failed(tmp_path):
    doc = dict(BASE, start={"x": 0, "y": 0, "h": 2000, "v": 60})
    out = run_example(_example(doc), tmp_path)
    assert out.invalid is not None and "start.h" in out.invalid and out.failures == []


def test_the_cli_run_is_checked(tmp_path):
    ex = _example(cli=True, cli_args=["--no-refine", "--quiet", "--time-limit", "5"])
    out = run_example(ex, tmp_path)
    assert out.cli_exit == 0 and out.failures == []
    bad = replace(ex, options=replace(ex.options, cli_args=["--no-such-flag"]))
    out = run_example(bad, tmp_path / "b")
    assert out.cli_exit == 2 and out.failures == []  # argparse's one line is fine


def test_shrinking_keeps_the_failure_and_drops_the_rest(tmp_path, monkeypatch):
    culprit = {"name": "culprit", "type": "ellipsoid", "center": [1500, "10 + 2*t", 250],
               "semi_axes": [100, 100, "100 + t"], "psi": 30}
    others = [{"name": f"o{i}", "type": "cuboid", "center": [1000 + 300 * i, 500, 100],
               "size": [50, 50, 50], "phi": 10} for i in range(3)]
    doc = dict(BASE, obstacles=[others[0], culprit, *others[1:]],
               goal={"x": 3000, "y": 0, "h": 250, "v": 50})
    doc["grid"] = dict(BASE["grid"], nx=8)

    def fake_run(ex, workdir, budget=None):  # fails while an obstacle named culprit exists
        out = Outcome(status="ok")
        if any(o.get("name") == "culprit" for o in ex.doc["obstacles"]):
            out.fail("verify_coarse", "planted")
        return out

    monkeypatch.setattr(shrink_mod, "run_example", fake_run)
    small, out, steps = shrink_mod.shrink(_example(doc, refine=True), "verify_coarse", tmp_path,
                                        max_runs=200)
    assert out is not None and "verify_coarse" in out.kinds
    assert [o["name"] for o in small.doc["obstacles"]] == ["culprit"]
    ob = small.doc["obstacles"][0]
    assert ob["center"] == [1500, 10.0, 250] and ob["semi_axes"] == [100, 100, 100.0]
    assert "psi" not in ob and "v" not in small.doc["goal"]
    assert small.doc["grid"]["nx"] == 1 and not small.options.refine
    assert steps


def test_shrinking_drops_a_window_and_simplifies_a_polygon(tmp_path, monkeypatch):
    culprit = {"name": "culprit", "type": "prism", "floor": 0, "ceiling": 500,
               "active": [3, 40], "polygon": [[1000, -500], [2000, -500], [2000, 0],
                                              [1500, 0], [1500, 500], [1000, 500]]}
    doc = dict(BASE, obstacles=[culprit])

    def fake_run(ex, workdir, budget=None):  # fails while the prism is there, when valid
        from traj4d.scenario import load_scenario

        out = Outcome(status="ok")
        try:
            load_scenario(ex.doc)
        except Exception:  # what the loader refuses fails no way (as in check.py)
            out.invalid = "refused"
            return out
        if any(o.get("name") == "culprit" for o in ex.doc["obstacles"]):
            out.fail("verify_coarse", "planted")
        return out

    monkeypatch.setattr(shrink_mod, "run_example", fake_run)
    small, out, steps = shrink_mod.shrink(_example(doc), "verify_coarse", tmp_path,
                                          max_runs=200)
    ob = small.doc["obstacles"][0]
    assert "active" not in ob and "obstacle 0: always there (no window)" in steps
    assert "obstacle 0: polygon -> its bounding rectangle" in steps
    assert 3 <= len(ob["polygon"]) <= 4  # the rectangle, maybe less a corner


def test_a_fixture_round_trips(tmp_path):
    ex = generate(11, 3, tmp_path / "w")
    ex.doc["obstacles"].append({"name": "m", "type": "mesh", "file": str(
        __import__("tests.fuzz.generate", fromlist=["MESH_DIR"]).MESH_DIR / "tower.stl"),
        "position": [500, 0, 0]})
    out = Outcome(status="ok")
    out.fail("cost", "a planted failure\nover two lines")
    path = write_fixture(ex, out, "cost", tmp_path / "found" / "x.yaml")
    first = path.read_text().splitlines()[0]
    assert first == "# cost: a planted failure over two lines"
    back, kind, reason = read_fixture(path)
    assert kind == "cost" and reason is None and back.options == ex.options
    assert back.doc["obstacles"][-1]["file"] == "../../../src/traj4d/scenarios/meshes/tower.stl"
    assert {k: v for k, v in back.doc.items() if k != "obstacles"} == {
        k: v for k, v in ex.doc.items() if k != "obstacles"}


def test_a_refinement_that_never_started_is_told_from_a_hard_one():
    from .check import _never_started

    zero = "attempt {k}: IPOPT did not converge (Infeasible_Problem_Detected, 0 iterations)"
    assert _never_started("refinement failed: " + "; ".join(zero.format(k=k) for k in (1, 2, 3)))
    assert not _never_started(zero.format(k=1) + "; attempt 2: IPOPT did not converge"
                              " (Maximum_CpuTime_Exceeded, 337 iterations)")
    assert not _never_started("the coarse path has fewer than 2 samples")
    # one attempt infeasible from its start, but the others converged (their paths
    # failed verification): the problem could be solved
    assert not _never_started(
        "refinement failed: attempt 1: verification failed (5 violations, rules collision;"
        " first: segment 22 enters obstacle 'p'); " + zero.format(k=2)
        + "; attempt 3: verification failed (3 violations, rules collision; first: x)")


@pytest.mark.parametrize(("bound", "best", "full", "failed"), [
    (1.3, 32.44, 32.44, False),  # above W = 1 times the optimum, within its bound (eq. 59)
    (1.1, 32.44, 32.44, True),  # its bound is false
    (1.0, 38.78, 35.0, True),  # "optimal", but every arrival kept finds a cheaper path
    (None, 32.44, 32.44, True),  # no bound: held to W times the optimum
    (None, 38.78, 30.0, False),
    # the complete reference too large: the one-per-state optimum judges what it can
    (1.3, 38.78, None, False),
    (1.3, 32.44, None, None),  # above W times it, as eq. 59 allows: not judged
    (1.3, 38.78, "oom", False),  # out of memory: as too large
])
def test_an_ok_cost_is_judged_by_the_bound_it_reports(monkeypatch, bound, best, full, failed):
    from types import SimpleNamespace

    import tests.search.reference as reference

    from .check import _check_against_reference

    def planted(scenario, *, max_states, complete=False):
        if complete and full is None:
            raise RuntimeError("too many states")
        if complete and full == "oom":
            raise MemoryError("the child's address space")
        return (full if complete else best), None

    monkeypatch.setattr(reference, "uniform_cost", planted)
    result = SimpleNamespace(status="ok", message="", metrics={
        "coarse": {"cost": 38.78}, "bound": bound})
    scenario = traj4d.load_scenario(BASE)
    out = Outcome(status="ok")
    _check_against_reference(scenario, result, RunOptions(weight=1.0), out, Budget())
    if failed is None:
        assert out.failures == [] and out.reference == "too large"
        return
    assert (out.kinds == ("cost",)) is failed, out.failures
    assert (out.reference == "agrees") is not failed
