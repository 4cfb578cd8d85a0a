"""The paper's examples end to end: each plans, verifies, and shows the paper's trade-off."""

from __future__ import annotations

import pytest

import traj4d
from traj4d.scenario import load_scenario


@pytest.mark.parametrize("name", ["paper-fig10", "paper-fig11", "paper-fig12"])
def test_greedy_examples_plan_and_verify(name):
    s = load_scenario(name)
    r = traj4d.plan(s, refine=False)
    assert r.status == "ok", r.message
    assert traj4d.verify(s, r.coarse, kind="coarse").ok
    assert r.coarse.t[-1] <= s.grid.horizon


def test_fig10_at_w100_matches_the_reference_reading():
    # PAPER-NOTES: a plain numpy version of this search with the same readings expands
    # 18 states and flies 123 s at cost 5239.6
    r = traj4d.plan("paper-fig10", refine=False)
    assert r.metrics["expansions"] == 18
    assert r.metrics["coarse"]["time"] == pytest.approx(123.0, abs=0.05)
    assert r.metrics["coarse"]["cost"] == pytest.approx(5239.6, abs=0.05)


def test_fig10_at_w1_is_cheaper_than_at_w100_and_above_the_straight_line():
    r1 = traj4d.plan("paper-fig10", refine=False, weight=1)
    r100 = traj4d.plan("paper-fig10", refine=False, weight=100)
    c1, c100 = r1.metrics["coarse"]["cost"], r100.metrics["coarse"]["cost"]
    assert 5051.2 < c1 < c100
    assert c1 == pytest.approx(5066.2, abs=0.1)


@pytest.fixture(scope="module")
def speed_field_pair():
    out = {}
    for name in ("paper-fig13", "paper-fig14"):
        s = load_scenario(name)
        r = traj4d.plan(s, refine=False, time_limit=300)
        assert r.status == "ok", r.message
        assert traj4d.verify(s, r.coarse, kind="coarse").ok
        out[name] = r.metrics["coarse"]
    return out


def test_time_weighted_flies_faster_and_farther_than_distance_weighted(speed_field_pair):
    fast, short = speed_field_pair["paper-fig13"], speed_field_pair["paper-fig14"]
    assert fast["time"] < short["time"]
    assert fast["distance"] > short["distance"]


def test_speed_field_examples_match_the_reference_reading(speed_field_pair):
    # PAPER-NOTES: fig13 at W = 1 flies 84 s over 10,062 ft; fig14 110 s over 10,023 ft
    assert speed_field_pair["paper-fig13"]["time"] == pytest.approx(84.0, abs=0.5)
    assert speed_field_pair["paper-fig13"]["distance"] == pytest.approx(10062, abs=5)
    assert speed_field_pair["paper-fig14"]["time"] == pytest.approx(110.0, abs=0.5)
    assert speed_field_pair["paper-fig14"]["distance"] == pytest.approx(10023, abs=5)
