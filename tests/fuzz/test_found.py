"""The failures the fuzzer found (tests/data/fuzz-found/*.yaml), replayed as regression tests.

Each file's first line says what went wrong, its ``# fuzz:`` line holds the run
(options, and the kind of failure). A file with an ``# xfail:`` line still fails
on main: it is expected to fail (strictly, so the fix that mends it shows up
as XPASS and the line must go). An ``# xfail-load:`` line marks a failure that
shows only when the machine is loaded (a time limit kept in CPU time, not wall
time): expected to fail, not strictly.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from .check import Budget, run_example
from .runner import read_fixture

FOUND = Path(__file__).resolve().parents[1] / "data" / "fuzz-found"
FILES = sorted(FOUND.glob("*.yaml"))


def _params():
    for path in FILES:
        _, _, reason = read_fixture(path)
        strict = not (reason or "").startswith("load: ")
        marks = [pytest.mark.xfail(strict=strict, reason=reason)] if reason else []
        yield pytest.param(path, id=path.stem, marks=marks)


@pytest.mark.parametrize("path", list(_params()))
def test_found_failure_stays_fixed(path, tmp_path):
    ex, kind, _ = read_fixture(path)
    out = run_example(ex, tmp_path, Budget(reference_seconds=30.0))
    assert out.invalid is None, out.invalid
    assert kind not in out.kinds, out.failures
