"""``traj4d plan --anytime``, as users run it: the best path kept when a limit or a
signal stops the plan, its bound in the result file, progress lines in a log."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.test_cli import one_error_line, traj4d
from traj4d.api import Planner
from traj4d.cli import ANYTIME_MIN_POINTS, _anytime_by_default


def test_anytime_writes_the_best_path_with_its_bound_and_progress(tmp_path: Path) -> None:
    run = traj4d(tmp_path, "plan", "paper-fig10", "--anytime", "--no-refine", "--out", "r.json",
                 "--log-progress")
    assert run.rc == 0, run
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["status"] == "ok"
    assert doc["metrics"]["bound"] == 1.0  # fig10's search keeping every arrival ends fast
    progress = doc["progress"]
    assert len(progress) >= 2
    costs = [p["cost"] for p in progress]
    assert costs == sorted(costs, reverse=True) and costs[-1] < costs[0]
    assert progress[-1]["cost"] == pytest.approx(doc["metrics"]["coarse"]["cost"], rel=1e-12)
    # one log line per better path, plain text on stderr
    solutions = [line for line in run.stderr.splitlines() if "] solution " in line]
    assert len(solutions) == len({p["cost"] for p in progress})
    assert "\x1b[" not in run.stderr


def test_anytime_and_weight_together_are_bad_input(tmp_path: Path) -> None:
    run = traj4d(tmp_path, "plan", "paper-fig10", "--anytime", "--weight", "2",
                 "--out", "r.json")
    assert run.rc == 2
    assert "--weight" in one_error_line(run)
    assert not (tmp_path / "r.json").exists()


def test_an_expansion_limit_after_the_first_path_keeps_it(tmp_path: Path) -> None:
    run = traj4d(tmp_path, "plan", "paper-fig13", "--anytime", "--no-refine",
                 "--max-expansions", "400", "--out", "r.json")
    assert run.rc == 0, run
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["status"] == "ok"
    assert "expansion limit" in doc["message"] and "bound" in doc["message"]
    assert doc["metrics"]["bound"] > 1


def test_sigint_during_a_long_run_writes_the_best_path(tmp_path: Path) -> None:
    """The tester's report: Ctrl-C after 32 s of search wrote nothing."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONIOENCODING="utf-8")
    proc = subprocess.Popen(
        [sys.executable, "-m", "traj4d", "plan", "paper-fig13", "--anytime",
         "--time-limit", "300", "--out", "r.json", "--log-progress"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        deadline = time.monotonic() + 120
        # wait until the pass that keeps every arrival runs: paths have been found
        for line in proc.stderr:
            if "every arrival" in line and "] phase " in line:
                break
            assert time.monotonic() < deadline, "no progress line in 120 s"
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "Traceback" not in err + out
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["status"] == "ok"
    assert "interrupted (SIGINT)" in doc["message"]
    assert doc["metrics"]["bound"] is not None and doc["metrics"]["bound"] > 1
    assert doc["refined"]["t"] == []  # stopped: the best coarse path, not refined
    check = traj4d(tmp_path, "verify", "paper-fig13", "r.json")
    assert check.rc == 0, check


def test_anytime_is_the_default_at_w1_on_large_grids_only() -> None:
    city = Planner("city")
    assert city.grid_points() >= ANYTIME_MIN_POINTS
    assert _anytime_by_default(city, 1.0)
    assert not _anytime_by_default(city, None)  # the city's own W = 2
    fig13 = Planner("paper-fig13")  # W = 1 on the paper's 29,791 points
    assert fig13.grid_points() < ANYTIME_MIN_POINTS
    assert not _anytime_by_default(fig13, None)
