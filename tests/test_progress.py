"""The progress reporters of a long plan (progress.py), fed synthetic report sequences:
the log's lines and their throttling, the rate, the display on a forced terminal, and
that neither raises into the search when its stream breaks."""

from __future__ import annotations

import io
import re
import threading

import pytest
from rich.console import Console

from traj4d.progress import (
    ProgressDisplay,
    ProgressLog,
    format_bound,
    memory_bytes,
    progress_reporter,
)

ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def _anytime_run() -> list[dict]:
    """A first weighted pass that finds a path at once, bounds that improve, and a
    second pass that proves the best path optimal."""
    return [
        {"event": "phase", "elapsed": 0.0, "expansions": 0, "pass": "W=3 guided",
         "weight": 3.0},
        {"event": "solution", "elapsed": 0.4, "expansions": 400, "cost": 5200.0,
         "bound": 3.0},
        *({"event": "tick", "elapsed": float(s), "expansions": 1000 * s, "f": 10.0 * s}
          for s in range(1, 13)),
        {"event": "bound", "elapsed": 12.5, "expansions": 12500, "bound": 1.0034},
        {"event": "phase", "elapsed": 13.0, "expansions": 13000, "pass": "W=1",
         "weight": 1.0, "message": "proving\nthe best path"},
        {"event": "solution", "elapsed": 14.0, "expansions": 14000, "cost": 5066.19,
         "bound": 1.0},
    ]


def _log_lines(reports, **kwargs) -> list[str]:
    out = io.StringIO()
    log = ProgressLog(out, memory=lambda: 312 * 2**20, **kwargs)
    for report in reports:
        log(report)
    log(None)
    return out.getvalue().splitlines()


# --- the log -----------------------------------------------------------------------------

def test_log_writes_a_line_per_solution_bound_and_phase_and_throttles_ticks() -> None:
    lines = _log_lines(_anytime_run())
    events = [line.split("]")[1].split()[0] for line in lines]
    # ticks at 1..12 s, every 5 s since the last line written (0.4 s): 5.4 -> 6, 11 s
    assert events == ["phase", "solution", "tick", "tick", "bound", "phase", "solution",
                      "done"]
    ticks = [line for line in lines if "] tick" in line]
    assert [line[:10] for line in ticks] == ["[    6.0 s", "[   11.0 s"]


def test_log_throttling_follows_the_reports_elapsed_time_and_every() -> None:
    ticks = [{"event": "tick", "elapsed": 0.5 * i, "expansions": 100 * i} for i in range(1, 21)]
    assert len(_log_lines(ticks, every=5.0)) == 2 + 1  # at 5 and 10 s, then done
    assert len(_log_lines(ticks, every=1.0)) == 10 + 1
    assert len(_log_lines(ticks, every=0.0)) == 20 + 1


def test_log_line_format_is_stable_and_plain() -> None:
    lines = _log_lines(_anytime_run())
    assert lines[0] == ("[    0.0 s] phase     no path yet  expansions 0  mem 312 MB  "
                        "pass W=3 guided")
    assert lines[1] == ("[    0.4 s] solution  cost 5200.00  bound 3.0000  expansions 400  "
                        "(1,000/s)  mem 312 MB  pass W=3 guided")
    bound = next(line for line in lines if "] bound" in line)
    assert "cost 5200.00  bound 1.0034  expansions 12,500" in bound
    phase = lines[5]
    assert phase.endswith("pass W=1  proving the best path"), phase  # one line always
    solution = lines[6]
    assert "cost 5066.19  bound optimal  expansions 14,000" in solution
    assert lines[-1].startswith("[   14.0 s] done      cost 5066.19  bound optimal")
    assert "(1,000/s)" in lines[-1]  # the whole plan's average
    for line in lines:
        assert not ANSI.search(line) and "\x1b" not in line
        assert re.match(r"^\[ *\d+\.\d s\] (phase|solution|bound|tick|done) +(cost [\d.]+|no "
                        r"path yet)", line), line


def test_log_says_no_path_yet_and_never_an_f_of_zero() -> None:
    lines = _log_lines([{"event": "tick", "elapsed": 6.0, "expansions": 50, "f": 0.0}])
    assert "no path yet" in lines[0]
    assert "f 0" not in lines[0] and "cost" not in lines[0]


def test_log_rate_is_measured_from_successive_reports_and_smoothed() -> None:
    steady = [{"event": "solution", "elapsed": float(s), "expansions": 2000 * s, "cost": 9.0}
              for s in range(1, 6)]
    assert all("(2,000/s)" in line for line in _log_lines(steady)[:-1])
    # the rate doubles: the smoothed rate rises towards it, but not at once
    faster = steady + [{"event": "solution", "elapsed": 6.0, "expansions": 14000, "cost": 8.0}]
    last = _log_lines(faster)[-2]
    rate = int(re.search(r"\(([\d,]+)/s\)", last).group(1).replace(",", ""))
    assert 2000 < rate < 4000, last


def test_log_without_a_report_writes_nothing_and_reports_once() -> None:
    out = io.StringIO()
    log = ProgressLog(out)
    log(None)
    assert out.getvalue() == ""
    log = ProgressLog(out, memory=lambda: None)
    log({"event": "phase", "elapsed": 0.0, "expansions": 0})
    log(None)
    log(None)
    log({"event": "solution", "elapsed": 1.0, "expansions": 5, "cost": 1.0})
    assert [line.split()[3] for line in out.getvalue().splitlines()] == ["phase", "done"]
    assert "mem" not in out.getvalue()  # memory unknown: the field is left out


class _BrokenStream(io.StringIO):
    def __init__(self, error: type[Exception] = BrokenPipeError) -> None:
        super().__init__()
        self.error = error
        self.writes = 0

    def write(self, text: str) -> int:
        self.writes += 1
        raise self.error("the reader went away")

    def isatty(self) -> bool:
        return True


def test_a_broken_log_stream_turns_the_log_off_without_raising() -> None:
    stream = _BrokenStream(OSError)
    log = ProgressLog(stream)
    for report in _anytime_run():
        log(report)  # no exception reaches the search
    log(None)
    assert not log.enabled
    assert stream.writes == 1


def test_log_tolerates_odd_reports() -> None:
    lines = _log_lines([{"event": "tick"}, {"event": "phase", "cost": None, "bound": "x"},
                        {"event": "surprise", "elapsed": 9.0, "expansions": 3}])
    assert lines[0].startswith("[    0.0 s] phase     no path yet  expansions 0")
    assert lines[1].startswith("[    9.0 s] tick")


# --- the bound and the memory ------------------------------------------------------------

@pytest.mark.parametrize(
    ("bound", "shown"),
    [(1.0, "optimal"), (0.9999999, "optimal"), (1.0034, "ε ≤ 1.0034"),
     (1.00341, "ε ≤ 1.0035"), (1.000001, "ε ≤ 1.0001"), (3.0, "ε ≤ 3.0000")],
)
def test_format_bound_rounds_up_so_that_it_stays_a_bound(bound: float, shown: str) -> None:
    assert format_bound(bound) == shown


def test_memory_is_the_resident_size_in_bytes() -> None:
    size = memory_bytes()
    assert size is not None and 2**20 < size < 2**40


# --- the display -------------------------------------------------------------------------

def _terminal(width: int = 160) -> tuple[Console, io.StringIO]:
    out = io.StringIO()
    return Console(file=out, force_terminal=True, width=width, color_system="standard"), out


def test_display_shows_expansions_cost_bound_and_pass_and_ends_with_a_summary() -> None:
    console, out = _terminal()
    display = ProgressDisplay(console=console, memory=lambda: 312 * 2**20)
    run = _anytime_run()
    for report in run[:3]:
        display(report)
    early = ANSI.sub("", out.getvalue())
    assert "no path yet" in early and "0 expansions" in early
    assert "best 5,200.00" in early and "ε ≤ 3.0000" in early and "W=3 guided" in early
    assert "312 MB" in early and "1,000/s" in early
    for report in run[3:]:
        display(report)
    display(None)
    text = ANSI.sub("", out.getvalue())
    assert "14,000 expansions" in text and "ε ≤ 1.0034" in text
    assert "best 5,066.19" in text and "optimal" in text
    assert "f 0.0" not in text and "Traceback" not in text
    last = text.rstrip("\n").split("\n")[-1].split("\r")[-1]
    assert last.startswith("plan done · 14.0 s · 14,000 expansions"), last
    assert "optimal" in last and "W=1" in last
    assert not display.enabled
    display({"event": "tick", "elapsed": 20.0, "expansions": 99999})  # after the end: ignored
    assert "99,999" not in ANSI.sub("", out.getvalue())


def test_display_summary_without_a_path_says_so() -> None:
    console, out = _terminal()
    display = ProgressDisplay(console=console)
    display({"event": "tick", "elapsed": 2.0, "expansions": 10})
    display(None)
    last = ANSI.sub("", out.getvalue()).rstrip("\n").split("\n")[-1].split("\r")[-1]
    assert "no path found" in last and "10 expansions" in last


def test_display_with_a_broken_stream_never_raises() -> None:
    for error in (BrokenPipeError, OSError, ValueError):
        stream = _BrokenStream(error)
        display = ProgressDisplay(console=Console(file=stream, force_terminal=True))
        for report in _anytime_run():
            display(report)
        display(None)
        assert not display.enabled
        assert stream.writes == 1  # after the first failure nothing more is tried


def _refresh_threads() -> set[threading.Thread]:
    """rich's live-refresh threads running now (other tests' threads may come and go)."""
    return {t for t in threading.enumerate() if type(t).__name__ == "_RefreshThread"}


def test_display_on_a_stream_leaves_no_thread_running() -> None:
    stream = _BrokenStream()
    stream.write = io.StringIO().write  # type: ignore[method-assign]
    before = _refresh_threads()
    display = ProgressDisplay(stream=stream)
    display(_anytime_run()[0])
    started = _refresh_threads() - before  # an earlier test's thread may end meanwhile
    assert len(started) == 1  # rich's refresh thread, this display's own
    display(None)
    (thread,) = started
    thread.join(timeout=5.0)  # stopped, it ends on its own at once
    assert not thread.is_alive()


def test_display_survives_a_second_live_display() -> None:
    console, _ = _terminal()
    first, second = ProgressDisplay(console=console), ProgressDisplay(console=console)
    first(_anytime_run()[0])
    second(_anytime_run()[0])  # rich allows one live display per console: no exception
    second(None)
    first(None)
    assert not first.enabled and not second.enabled


# --- the command line's choice -----------------------------------------------------------

class _Stream(io.StringIO):
    def __init__(self, terminal: bool) -> None:
        super().__init__()
        self.terminal = terminal

    def isatty(self) -> bool:
        return self.terminal


@pytest.mark.parametrize(
    ("log", "verbose", "terminal", "kind"),
    [
        (True, False, True, ProgressLog),
        (True, False, False, ProgressLog),
        (False, True, False, ProgressLog),
        (False, True, True, ProgressDisplay),
        (False, False, True, ProgressDisplay),
        (False, False, False, type(None)),
    ],
)
def test_progress_reporter_chooses_by_flags_and_terminal(log, verbose, terminal, kind) -> None:
    assert type(progress_reporter(log=log, verbose=verbose, stream=_Stream(terminal))) is kind


def test_progress_reporter_treats_a_stream_without_isatty_as_no_terminal() -> None:
    class Bare:
        def write(self, text: str) -> int:
            return len(text)

    assert progress_reporter(log=False, verbose=False, stream=Bare()) is None  # type: ignore[arg-type]
    assert isinstance(progress_reporter(log=False, verbose=True, stream=Bare()),  # type: ignore[arg-type]
                      ProgressLog)
