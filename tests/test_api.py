"""The public API: lazy exports stay the functions they name, and Result's truthiness."""

from __future__ import annotations

import traj4d


def test_verify_stays_the_function_after_planning():
    # the checker's module is not called ``verify``, so importing it cannot rebind
    # ``traj4d.verify`` to a module (it did once, in the notebooks)
    s = traj4d.load_scenario("paper-fig10")
    r = traj4d.plan(s, refine=False)
    assert callable(traj4d.verify)
    assert traj4d.verify(s, r.coarse).ok


def test_result_is_truthy_only_when_ok():
    assert not traj4d.Result("x", "no_path")
    assert not traj4d.Result("x", "timeout")
    assert not traj4d.Result("x", "refine_failed")
    assert traj4d.Result("x", "ok")


def test_plan_accepts_a_builtin_name_and_a_weight():
    r = traj4d.plan("paper-fig11", refine=False, weight=100)
    assert r.status == "ok"
    assert r.metrics["weight"] == 100


def test_best_prefers_the_coarse_path_when_refinement_costs_more():
    s = traj4d.load_scenario("paper-fig11")
    r = traj4d.plan(s, refine=False)
    costlier = traj4d.Result(
        "x", "ok", coarse=r.coarse, refined=r.coarse, metrics={"refine_preferred": "coarse"}
    )
    assert costlier.best is r.coarse
    assert traj4d.Result("x", "ok", coarse=r.coarse).best is r.coarse


def test_from_path_times_follow_the_constant_acceleration_rule():
    import numpy as np

    traj = traj4d.Trajectory.from_path([[0, 0, 0], [300, 0, 0], [300, 400, 0]], [60, 90, 70])
    np.testing.assert_allclose(traj.t, [0.0, 600 / 150, 600 / 150 + 800 / 160])


def test_a_planner_reuses_its_set_up_and_answers_as_a_fresh_plan():
    import numpy as np

    planner = traj4d.Planner("paper-fig13")
    first = planner.solve(weight=100, refine=False)
    again = planner.solve(weight=1, refine=False)
    fresh = traj4d.plan("paper-fig13", weight=1, refine=False)
    assert first.status == again.status == fresh.status == "ok"
    assert again.metrics["expansions"] == fresh.metrics["expansions"]
    for key in ("t", "x", "y", "h", "v"):
        np.testing.assert_array_equal(getattr(again.coarse, key), getattr(fresh.coarse, key))
    # the exact static segment tests are kept: the same solve again computes none
    cached = planner._search.gen.cells_cached
    assert cached > 0
    planner.solve(weight=1, refine=False)
    assert planner._search.gen.cells_cached == cached
