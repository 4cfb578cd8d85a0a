"""The memory budget (issue 12): a plan that would pass it stops cleanly with status
timeout and a message naming memory, in Python and on the command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import traj4d
from traj4d.errors import ArgumentError
from traj4d.options import (
    StopCondition,
    check_max_memory,
    default_max_memory,
    machine_memory,
    memory_in_use,
)
from traj4d.result import Status


def test_sizes_are_read_with_units_and_checked() -> None:
    assert check_max_memory("4G") == 4 * 2**30
    assert check_max_memory("512 MB") == 512 * 2**20
    assert check_max_memory("1.5GiB") == int(1.5 * 2**30)
    assert check_max_memory(3e9) == 3_000_000_000
    assert check_max_memory("inf") is None and check_max_memory(None) is None
    for bad in ("4X", "abc", -1, 0, 1000, True, float("nan"), "G"):
        with pytest.raises(ArgumentError, match="max_memory"):
            check_max_memory(bad)
    assert 0 < default_max_memory() < machine_memory()


def test_a_budget_below_what_the_process_holds_stops_the_plan() -> None:
    r = traj4d.plan("paper-fig13", refine=False, max_memory="16M")
    assert r.status == Status.TIMEOUT
    assert "memory limit" in r.message and "budget is 0.02 GiB" in r.message
    assert r.coarse.is_empty
    ok = traj4d.plan("paper-fig10", refine=False, max_memory=memory_in_use() + 2**31)
    assert ok.status == Status.OK


def test_memory_about_to_be_taken_counts() -> None:
    watch = StopCondition(max_memory=memory_in_use() + 2**30).start()
    assert watch.reason() == ""
    assert "needs 2.00 GiB more" in watch.memory_reason(2 * 2**30)
    assert StopCondition().start().memory_reason(2**50) == ""  # no budget


def test_the_resident_set_is_read_at_most_so_often_but_always_before_a_table_grows(
        monkeypatch) -> None:
    from traj4d import options

    reads = []

    def fake() -> int:
        reads.append(1)
        return 2**30 if len(reads) < 3 else 2**33  # the process grows past the budget

    monkeypatch.setattr(options, "memory_in_use", fake)
    watch = StopCondition(max_memory=2**32).start()
    monkeypatch.setattr(options, "MEMORY_CHECK_SECONDS", 3600.0)
    assert watch.reason() == "" and watch.reason() == "" and len(reads) == 1
    assert watch.memory_reason(2**20) == "" and len(reads) == 2  # about to grow: read now
    monkeypatch.setattr(options, "MEMORY_CHECK_SECONDS", 0.0)
    assert "memory limit" in watch.reason() and len(reads) == 3


def test_bad_budgets_are_bad_input() -> None:
    with pytest.raises(ArgumentError, match="max_memory"):
        traj4d.plan("paper-fig10", max_memory="lots")


def test_command_line_budget(tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    run = [sys.executable, "-m", "traj4d", "plan", "paper-fig10", "--no-refine", "--out", str(out)]
    p = subprocess.run([*run, "--max-memory", "3X"], capture_output=True, text=True)
    assert p.returncode == 2 and "--max-memory" in p.stderr and not out.exists()
    p = subprocess.run([*run, "--max-memory", "16M"], capture_output=True, text=True)
    assert p.returncode == 1 and "memory limit" in p.stdout, p.stdout + p.stderr
    p = subprocess.run([*run, "--max-memory", "inf"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_the_record_columns_range_ends_a_search_as_a_timeout(monkeypatch) -> None:
    # the 32-bit record columns index at most core.MAX_RECORDS arrivals: a search that
    # would need more stops like one over its memory budget, never wraps around
    from traj4d.search import core

    monkeypatch.setattr(core, "MAX_RECORDS", 5000)
    r = traj4d.plan("paper-fig14", refine=False, max_memory=None)
    assert r.status == Status.TIMEOUT
    assert "at most 5,000 arrivals" in r.message
