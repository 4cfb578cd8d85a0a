"""The anytime search, and the bound every search reports: is it proven?

The claim (docs/paper-notes.md, note 15): a path's ``metrics.bound`` ε is such
that its grid cost is at most ε times the optimum over the complete state space
(every arrival kept), i.e. ``metrics.lower_bound`` is at most that optimum. It
is checked here against the exhaustive reference search keeping every arrival
(tests/search/reference.py, ``complete=True``, the fuzzer's own judge) on small
random scenarios with moving obstacles and time windows, for every result the
anytime search yields and for the fixed-weight searches. Then the anytime
behaviour on the paper's examples, a stop and a cancel, and the result file.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest

import traj4d
from traj4d.api import Planner
from traj4d.errors import InputError, ResultFormatError
from traj4d.io import dumps_result, result_from_json
from traj4d.scenario import load_scenario

from .anytime_cases import small_case
from .reference import uniform_cost

#: float sums of the same steps in another order differ in their last bits
REL = 1e-9
#: the reference search's budget of closed states: each case below settles within it
REFERENCE_STATES = 400
#: generous: the searches of these cases take milliseconds
TIME_LIMIT = 30.0
DATA = Path(__file__).resolve().parents[1] / "data" / "anytime"
PAPER = ("paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14")
#: the expansion limit of the paper's examples' anytime searches: fig13 and fig14
#: would keep every arrival for minutes before proving their bound 1
PAPER_EXPANSIONS = 3_000

#: fuzz examples (anytime_cases.SEED) whose reference settles within
#: REFERENCE_STATES, in well under a second; both with a path and without
CASES = (0, 5, 9, 25, 26, 41, 42, 68, 71, 75, 83, 86, 88, 91, 99, 105, 114, 132, 135, 137,
         143, 148, 170, 172, 180, 183, 188, 206, 216, 218, 225, 233, 243, 254, 268, 269,
         4, 11, 22, 100, 109, 125)


def _cost(result) -> float:
    return float(result.metrics["coarse"]["cost"])


def _assert_bound_holds(result, optimum: float, what: str) -> None:
    """The bound of ``result``, an ``ok`` path, is proven: against ``optimum``, the least
    cost over every trajectory the grid holds."""
    assert result.status == "ok", f"{what}: {result.status} {result.message}"
    m = result.metrics
    cost, bound, lower = _cost(result), m["bound"], m["lower_bound"]
    assert bound is not None and bound >= 1, f"{what}: bound {bound!r}"
    assert lower is not None, f"{what}: no lower bound"
    assert lower <= optimum * (1 + REL), (
        f"{what}: lower bound {lower!r} above the optimum {optimum!r}")
    assert cost <= bound * optimum * (1 + REL), (
        f"{what}: cost {cost!r} above bound {bound!r} x the optimum {optimum!r}")
    assert cost >= optimum * (1 - REL), f"{what}: cost {cost!r} below the optimum {optimum!r}"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("anytime-cases")  # the generated meshes go here


@pytest.mark.parametrize("index", CASES)
def test_every_bound_holds_against_the_exhaustive_optimum(index, workdir):
    doc = small_case(index, workdir)
    if index % 2 == 0:  # the fixed search under dynamic weighting too
        doc["search"] = {"dynamic_weight": {"far": 10 if index % 4 else 100, "near": 1,
                                            "radius": round(0.4 * doc["space"]["length"], 1)}}
    try:
        s = load_scenario(doc, source=f"anytime-case-{index}", base_dir=workdir)
    except InputError as exc:
        pytest.skip(f"the generated scenario is refused: {exc}")
    assert s.world.moving, "no moving obstacle"
    assert any(o.active is not None for o in s.obstacles), "no time window"
    try:
        optimum, _ = uniform_cost(s, max_states=REFERENCE_STATES, complete=True)
    except RuntimeError:
        pytest.skip("the reference search cannot settle it")
    planner = Planner(s)
    results = list(planner.solve_anytime(time_limit=TIME_LIMIT))
    fixed = {w: planner.solve(weight=w, refine=False, time_limit=TIME_LIMIT)
             for w in (100.0, 3.0, 1.5, 1.0, None)}
    if math.isinf(optimum):
        assert results == [], "a path where the reference proves there is none"
        assert all(r.status == "no_path" for r in fixed.values()), {
            w: r.message for w, r in fixed.items()}
        return
    assert results, f"no path: {planner.last_anytime.end.message}"
    for r in results:
        _assert_bound_holds(r, optimum, f"anytime, pass {r.metrics['anytime_pass']}")
    final = results[-1]
    assert final.metrics["bound"] == 1.0, planner.last_anytime.end.message
    assert _cost(final) == pytest.approx(optimum, rel=REL)
    for w, r in fixed.items():
        _assert_bound_holds(r, optimum, f"W = {w}" if w else f"the scenario's {s.search}")


# --------------------------------------------------------------- the paper's examples


@pytest.fixture(scope="module")
def paper_runs() -> dict[str, tuple[Planner, list]]:
    """Each paper example's planner and its anytime results (to PAPER_EXPANSIONS)."""
    runs = {}
    for name in PAPER:
        planner = Planner(name)
        runs[name] = planner, list(planner.solve_anytime(max_expansions=PAPER_EXPANSIONS,
                                                         time_limit=60))
    return runs


@pytest.mark.parametrize("name", PAPER)
def test_the_anytime_search_starts_with_the_greedy_path_and_only_improves(name, paper_runs):
    planner, results = paper_runs[name]
    assert results, planner.last_anytime.end.message
    greedy = planner.solve(weight=100, refine=False)
    assert greedy.status == "ok"
    assert _cost(results[0]) == _cost(greedy)
    assert results[0].metrics["bound"] == greedy.metrics["bound"]
    assert len(results) >= 2  # at least one better path or proof within the budget
    for i, r in enumerate(results):
        assert r.status == "ok" and not r.coarse.is_empty
        assert len(r.progress) == i + 1
        if i:
            assert r.progress[:-1] == results[i - 1].progress
        last = r.progress[-1]
        assert last == {"t": r.metrics["found_seconds"], "cost": _cost(r),
                        "bound": r.metrics["bound"], "expansions": r.metrics["expansions"]}
        if i == 0:
            continue
        before = results[i - 1]
        assert r.metrics["bound"] <= before.metrics["bound"]
        assert r.metrics["expansions"] >= before.metrics["expansions"]
        if _cost(r) == _cost(before):  # a better proof about the same path
            assert r.metrics["bound"] < before.metrics["bound"]
            assert (r.coarse.t == before.coarse.t).all()
        else:  # a new path
            assert _cost(r) < _cost(before)


def test_fig10_ends_proven_optimal_and_no_costlier_than_the_fixed_w1_search(paper_runs):
    planner, results = paper_runs["paper-fig10"]
    best = results[-1]
    assert best.metrics["bound"] == 1.0
    assert best.metrics["lower_bound"] == pytest.approx(_cost(best), rel=REL)
    w1 = planner.solve(weight=1, refine=False)
    assert w1.status == "ok"
    assert _cost(best) <= _cost(w1)
    # any path found is a real trajectory of the grid: none beats a proven optimum
    for r in (w1, *results):
        assert _cost(r) >= _cost(best) * (1 - REL)


def test_an_expansion_limit_after_the_first_path_keeps_it():
    planner = Planner("paper-fig10")
    greedy = planner.solve(weight=100, refine=False)
    limit = greedy.metrics["expansions"]  # the first pass ends just within it
    results = list(planner.solve_anytime(max_expansions=limit))
    assert results, planner.last_anytime.end.message
    assert _cost(results[0]) == _cost(greedy)
    assert f"expansion limit ({limit})" in planner.last_anytime.end.message
    r = traj4d.plan("paper-fig10", anytime=True, max_expansions=limit, refine=False)
    assert r.status == "ok" and not r.coarse.is_empty
    assert f"expansion limit ({limit})" in r.message and "bound" in r.message, r.message
    assert _cost(r) <= _cost(greedy)
    assert r.metrics["bound"] is not None and r.metrics["bound"] >= 1


def test_an_expansion_limit_bounds_the_whole_anytime_search():
    r = traj4d.plan("paper-fig10", anytime=True, max_expansions=18, refine=False)
    assert r.status == "ok"
    assert r.metrics["expansions"] <= 18, r.message


# --------------------------------------------------------------------------- a cancel


def _cancelled_after_first(planner: Planner, polls_after: int = 0, **stop
                           ) -> tuple[list, float]:
    """The anytime results when the caller cancels on receiving the first (at its
    ``polls_after`` + 1-th poll after it), and the seconds from the first to the end.
    The polls of a fresh planner come at the same points of the search on every run."""
    received: list[float] = []
    polls = 0

    def cancel() -> bool:
        nonlocal polls
        if not received:
            return False
        polls += 1
        return polls > polls_after

    results = []
    for r in planner.solve_anytime(cancel=cancel, **stop):
        results.append(r)
        if not received:
            received.append(time.perf_counter())
    return results, time.perf_counter() - received[0] if received else math.nan


def test_a_cancel_ends_the_anytime_search_promptly_with_the_best_so_far():
    planner = Planner("paper-fig13")  # its last pass would run for minutes
    list(planner.solve_anytime(max_expansions=1))  # the compiled code loaded
    results, after = _cancelled_after_first(planner, time_limit=120)
    assert results
    assert after < 5.0, f"{after:.1f} s from the cancel to the end"
    assert planner.last_anytime.end.message == "stopped: cancelled by the caller"
    assert all(_cost(r) <= _cost(results[0]) for r in results)
    assert planner.last_anytime.end.outcome is not None
    assert planner.last_anytime.end.outcome.cost == pytest.approx(_cost(results[-1]), rel=REL)

    first: list[float] = []

    def on_report(event: dict) -> None:
        if event.get("event") == "solution" and not first:
            first.append(time.perf_counter())

    r = traj4d.plan("paper-fig13", anytime=True, refine=False, time_limit=120,
                    cancel=lambda: bool(first), progress=on_report)
    assert time.perf_counter() - first[0] < 5.0
    assert r.status == "ok" and not r.coarse.is_empty
    assert "cancelled by the caller" in r.message, r.message


@pytest.mark.parametrize(("case", "polls_after"), [("cancelled-greedy-called-optimal", 0),
                                                   ("cancelled-pass-finite-false-bound", 1),
                                                   ("paper-fig10", 0)])
def test_a_cancelled_pass_proves_nothing_it_has_not_seen(case, polls_after):
    if case.startswith("paper"):
        s = load_scenario(case)
        # a verified path's cost (the anytime search run to its end): at least the
        # optimum, so no lower bound may exceed it
        *_, done = Planner(s).solve_anytime(time_limit=60)
        least = _cost(done)
    else:
        s = load_scenario(DATA / f"{case}.yaml")
        least, _ = uniform_cost(s, complete=True)
    results, _ = _cancelled_after_first(Planner(s), polls_after, time_limit=60)
    assert results
    for r in results:
        m = r.metrics
        assert m["lower_bound"] <= least * (1 + REL), (
            f"pass {m['anytime_pass']}: lower bound {m['lower_bound']!r}, least cost {least!r}")
        assert _cost(r) <= m["bound"] * least * (1 + REL)


# --------------------------------------------------------------------- the result file


@pytest.fixture(scope="module")
def anytime_result(paper_runs):
    return paper_runs["paper-fig10"][1][-1]


def test_the_result_file_keeps_the_progress_and_the_bound(anytime_result):
    r = anytime_result
    assert len(r.progress) >= 2
    back = result_from_json(json.loads(dumps_result(r)))
    assert back.progress == r.progress
    assert back.metrics["bound"] == r.metrics["bound"]
    assert back.metrics["lower_bound"] == r.metrics["lower_bound"]
    assert back.metrics["coarse"]["cost"] == _cost(r)


@pytest.mark.parametrize(("key", "value"), [("bound", 0.5), ("expansions", -1),
                                            ("bound", "1"), ("expansions", 1.5)])
def test_a_result_file_with_a_bad_progress_entry_is_refused(anytime_result, key, value):
    doc = json.loads(dumps_result(anytime_result))
    doc["progress"][0][key] = value
    with pytest.raises(ResultFormatError) as err:
        result_from_json(doc)
    assert err.value.field == f"progress[0].{key}"
    assert f"progress[0].{key}" in str(err.value)


@pytest.mark.parametrize("bound", [0.5, "1", -1.0])
def test_a_result_file_with_a_bound_below_1_is_refused(bound):
    from traj4d.errors import ResultFormatError
    from traj4d.io import result_from_json, result_to_json

    doc = result_to_json(traj4d.plan("paper-fig10", weight=100, refine=False))
    assert doc["metrics"]["bound"] >= 1
    doc["metrics"]["bound"] = bound
    with pytest.raises(ResultFormatError) as err:
        result_from_json(doc)
    assert "metrics.bound" in str(err.value)


# ------------------------------------------------- the proof keeping every arrival


def _every_arrival(name: str, incumbent: float):
    from traj4d.search.session import SearchSession, Weighting

    planner = Planner(name)
    return SearchSession(planner._search, Weighting(1.0), problem=planner.problem,
                         every_arrival=True, incumbent=incumbent)


def test_the_proof_records_no_arrival_that_cannot_beat_the_incumbent():
    from traj4d.options import StopCondition, Stopwatch

    free = _every_arrival("paper-fig10", math.inf).solve(Stopwatch(StopCondition(time_limit=30)))
    assert free.status == "ok" and free.stats["pruned"] == 0
    optimum = free.cost
    # told a path a little dearer than the optimum, it finds the optimum, having
    # recorded fewer arrivals (those whose g + h reach the incumbent are not)
    found = _every_arrival("paper-fig10", optimum * 1.001).solve(
        Stopwatch(StopCondition(time_limit=30)))
    assert found.status == "ok" and found.cost == pytest.approx(optimum, rel=REL)
    assert found.stats["pruned"] > 0 and found.stats["pushed"] < free.stats["pushed"]
    assert found.lower_bound == pytest.approx(optimum, rel=REL)
    # told the optimum itself, it runs out of states that could beat it: that proves it
    proof = _every_arrival("paper-fig10", optimum).solve(Stopwatch(StopCondition(time_limit=30)))
    assert proof.status == "no_path" and "costs less than" in proof.message, proof.message
    assert proof.stats["pruned"] > 0
    assert proof.lower_bound == pytest.approx(optimum, rel=REL)
    assert proof.lower_bound <= optimum


def test_without_a_time_limit_the_passes_still_take_turns():
    # the proof's first share ends after as long as the passes before it took: a share's
    # end is not the plan's time limit (there is none) and says so, the passes go on
    began = time.monotonic()
    planner = Planner("paper-fig13")
    phases: list[str] = []
    results = list(planner.solve_anytime(
        refine=False, time_limit=None, cancel=lambda: time.monotonic() - began > 2.0,
        progress=lambda p: phases.append(p["pass"]) if p["event"] == "phase" else None))
    # the merged pass ran after the proof's first share (whether it then found a better
    # path than the proof by the cancel is a matter of the machine's speed)
    assert "W=1" in phases[phases.index("W=1, every arrival"):], phases
    end = planner.last_anytime.end
    assert end.status == "ok" and end.message == "stopped: cancelled by the caller"
    assert results[-1].metrics["bound"] < results[0].metrics["bound"]


def test_a_sliced_proof_grows_its_tables_though_a_copy_outlasts_a_slice(monkeypatch):
    # a table's copy is refused only when it would end past the plan's deadline: here
    # every copy is taken to outlast a slice (but there is no deadline), and the proof
    # must still grow its tables and end; refused at each slice, it would stall there
    import traj4d.search.anytime as anytime
    import traj4d.search.session as session

    monkeypatch.setattr(session, "INITIAL_CAPACITY", 64)
    monkeypatch.setattr(session, "COPY_BYTES_PER_SECOND", 1.0)
    monkeypatch.setattr(anytime, "SLICE_SECONDS", 0.01)
    began = time.monotonic()
    planner = Planner("paper-fig10")
    results = list(planner.solve_anytime(
        refine=False, time_limit=None, cancel=lambda: time.monotonic() - began > 60))
    assert results and results[-1].metrics["bound"] == 1.0, planner.last_anytime.end.message


def test_a_large_grid_gets_the_unguided_pass_before_the_relaxed_bound(monkeypatch):
    import traj4d.search.anytime as anytime

    def passes() -> list[str]:
        phases: list[str] = []
        planner = Planner("paper-fig10")
        list(planner.solve_anytime(refine=False, time_limit=30, progress=lambda p: phases.append(
            p["pass"]) if p["event"] == "phase" else None))
        return phases

    small = passes()  # the paper's 29,791 points: the relaxed bound is cheap, built first
    assert small[:2] == ["W=100", "W=3 guided"], small
    monkeypatch.setattr(anytime, "LARGE_GRID_POINTS", 10_000)
    large = passes()
    assert large[:3] == ["W=100", "W=3", "W=3 guided"], large


def test_the_proof_starts_once_a_guided_pass_has_found_a_better_path():
    # fig10's first guided pass improves the greedy path; the proof, told that cost,
    # then ends with the optimum, and the passes after it never run
    phases: list[str] = []
    planner = Planner("paper-fig10")
    results = list(planner.solve_anytime(refine=False, time_limit=30, progress=lambda p: (
        phases.append(p["pass"]) if p["event"] == "phase" else None)))
    assert phases == ["W=100", "W=3 guided", "W=1, every arrival"], phases
    assert results[-1].metrics["bound"] == 1.0


def test_a_better_bound_alone_keeps_its_paths_metrics(monkeypatch):
    # a result that only proves more about the same path measures nothing again
    import traj4d.api as api

    calls = []
    measure = api.trajectory_metrics
    monkeypatch.setattr(api, "trajectory_metrics",
                        lambda *a, **k: calls.append(1) or measure(*a, **k))
    results = list(Planner("paper-fig13").solve_anytime(refine=False, time_limit=3.0))
    paths = [r for i, r in enumerate(results)
             if i == 0 or _cost(r) != _cost(results[i - 1])]
    assert len(results) > len(paths), "no result proved more about the same path"
    assert len(calls) == len(paths)
    for before, after in zip(results, results[1:], strict=False):
        if _cost(after) == _cost(before):
            assert after.metrics["coarse"] == before.metrics["coarse"]
            assert after.metrics["bound"] < before.metrics["bound"]


def test_a_slice_is_a_share_of_the_time_run_within_its_limits(monkeypatch):
    import traj4d.search.anytime as anytime

    search = anytime.AnytimeSearch(None, None)  # type: ignore[arg-type]
    now = 1000.0
    monkeypatch.setattr(anytime.time, "perf_counter", lambda: now)
    for elapsed, want in ((0.0, anytime.MIN_SLICE_SECONDS), (0.2, 0.05), (0.8, 0.2),
                          (60.0, anytime.SLICE_SECONDS)):
        search._t0 = now - elapsed
        assert search._slice() == pytest.approx(want)


def test_a_start_on_the_goals_grid_point_is_an_optimal_path_at_once():
    # the coarse path is the start alone, of cost 0: no trajectory costs less, so the
    # anytime search yields it with bound 1 (it yielded nothing and ended "timeout"
    # with no message, since the path carried no cost)
    import yaml

    from traj4d.scenario import builtin_scenarios

    doc = yaml.safe_load(builtin_scenarios()["paper-fig10"].read_text())
    doc["goal"] = {"x": 100, "y": 0, "h": 250}  # the start's grid point is the nearest
    planner = Planner(load_scenario(doc))
    results = list(planner.solve_anytime(refine=False, time_limit=TIME_LIMIT))
    assert [(r.status, r.metrics["bound"], _cost(r)) for r in results] == [("ok", 1.0, 0.0)]
    assert planner.last_anytime.end.status == "ok"
    fixed = planner.solve(weight=100, refine=False)
    assert fixed.status == "ok" and fixed.metrics["bound"] == 1.0


def test_a_share_ending_while_its_reason_is_read_is_a_share_end(monkeypatch):
    # the clock read once decides: a share that ends between two readings was taken for
    # the plan's time limit, and with no time limit that message failed to format
    import traj4d.search.anytime as anytime
    from traj4d.options import StopCondition

    readings = iter([99.9999, 100.0001, 100.0002, 100.0003])
    parent = StopCondition(time_limit=None).start()
    share = anytime._SharedWatch(parent, None, until=100.0)
    monkeypatch.setattr(anytime.time, "perf_counter", lambda: next(readings))
    assert share.reason() == ""  # before the share's end, at the one reading taken
    assert share.reason() == "stopped at the end of its share of the time"
