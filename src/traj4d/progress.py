"""Progress of a long plan, shown to a person on a terminal or written to a log.

The search reports its progress by calling a ``progress`` callable with one dict
per report and with ``None`` once at the end. Every report has ``"elapsed"``
(seconds since the plan began), ``"expansions"`` (total over all passes) and
``"event"``: ``"tick"`` (about once a second), ``"solution"`` (a better verified
path), ``"bound"`` (a better proven bound without a new path) or ``"phase"`` (a
new search pass). Optional keys, absent or None when unknown: ``"cost"`` (the
best path's cost), ``"bound"`` (the proven ε ≥ 1 with cost ≤ ε × optimum; 1 is
proven optimal), ``"lower_bound"``, ``"weight"``, ``"pass"`` (a short name of the
pass), ``"f"`` (of the last state expanded) and ``"message"``. An optional value
that a report leaves out keeps its last known value.

Two readers of those reports live here: :class:`ProgressDisplay`, one live
status line on a terminal (``rich``), and :class:`ProgressLog`, plain one-line
records that a log keeps and ``grep`` reads. :func:`progress_reporter` is the
command line's choice between them. Neither ever raises into the search: a
broken stream or a display error turns the reporter off, and the plan goes on.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Mapping
from typing import IO, TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from rich.console import Console, RenderableType

Report = Mapping[str, Any]
"""One progress report of the search (see the module's docstring)."""

EVENTS = ("tick", "solution", "bound", "phase")

# The expansion rate is measured over spans of at least this many seconds (shorter
# spans, such as a solution reported just after a tick, say little) and smoothed
# exponentially with this time constant, so that a person can read it.
_RATE_MIN_SPAN = 0.25
_RATE_TIME_CONSTANT = 3.0


def memory_bytes() -> int | None:
    """The process's resident memory now, in bytes (None where it cannot be read).

    Read from ``/proc/self/statm`` (Linux); elsewhere the peak resident size that
    ``resource`` reports, the nearest a standard library gives without psutil.
    """
    try:
        with open("/proc/self/statm", "rb") as f:
            resident_pages = int(f.read().split()[1])
        return resident_pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        pass
    try:
        import resource

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    except (ImportError, OSError, ValueError):
        return None
    return int(peak) if sys.platform == "darwin" else int(peak) * 1024  # bytes vs KiB


def format_bound(bound: float, *, epsilon: str = "ε ≤") -> str:
    """A proven bound for reading: ``optimal`` at 1, else e.g. ``ε ≤ 1.0034``.

    The number is rounded up, so that what is shown is still a true bound (a bound
    of 1.00001 reads ``ε ≤ 1.0001``, never ``1.0000``). An empty ``epsilon`` gives
    the bare number, as the log writes it.
    """
    if bound <= 1.0:
        return "optimal"
    shown = math.ceil(bound * 1e4) / 1e4  # up, never below the bound
    if shown <= 1.0:
        shown = 1.0001
    return f"{epsilon} {shown:.4f}" if epsilon else f"{shown:.4f}"


def _number(value: Any) -> float | None:
    """``value`` as a finite float, or None (absent, None, not a number, inf or nan)."""
    if value is None or isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


class _Tracker:
    """What the reports so far say: the last elapsed time and expansion count, the
    best cost and bound known, the pass running, and a smoothed expansion rate."""

    def __init__(self) -> None:
        self.reports = 0
        self.event = ""
        self.elapsed = 0.0
        self.expansions = 0
        self.cost: float | None = None
        self.bound: float | None = None
        self.lower_bound: float | None = None
        self.weight: float | None = None
        self.pass_name: str | None = None
        self.message: str | None = None
        self.rate: float | None = None
        # the last point the rate was measured from: the plan began at (0 s, 0)
        self._mark = (0.0, 0)

    def update(self, report: Report) -> None:
        self.reports += 1
        self.event = str(report.get("event", "tick"))
        elapsed = _number(report.get("elapsed"))
        if elapsed is not None:
            self.elapsed = max(elapsed, 0.0)
        expansions = _number(report.get("expansions"))
        if expansions is not None:
            self.expansions = max(int(expansions), 0)
        for key, attribute in (("cost", "cost"), ("bound", "bound"),
                               ("lower_bound", "lower_bound"), ("weight", "weight")):
            value = _number(report.get(key))
            if value is not None:
                setattr(self, attribute, value)
        if report.get("pass") is not None:
            self.pass_name = str(report["pass"])
        elif self.event == "phase":
            self.pass_name = None  # a new pass without a name: shown by its weight
        self.message = str(report["message"]) if report.get("message") is not None else None
        self._measure_rate()

    def _measure_rate(self) -> None:
        then, count = self._mark
        span = self.elapsed - then
        if self.expansions < count or span < 0:  # a restarted count: measure afresh
            self._mark = (self.elapsed, self.expansions)
            return
        if span < _RATE_MIN_SPAN:
            return
        rate = (self.expansions - count) / span
        if self.rate is None:
            self.rate = rate
        else:
            keep = math.exp(-span / _RATE_TIME_CONSTANT)
            self.rate = keep * self.rate + (1.0 - keep) * rate
        self._mark = (self.elapsed, self.expansions)

    @property
    def pass_label(self) -> str | None:
        """The pass running: its name, else its weight (``W=3``), else None."""
        if self.pass_name:
            return self.pass_name
        return f"W={self.weight:g}" if self.weight is not None else None

    @property
    def average_rate(self) -> float | None:
        """Expansions per second over the whole plan so far."""
        return self.expansions / self.elapsed if self.elapsed > 0 else None


def _megabytes(size: int | None) -> str | None:
    return None if size is None else f"{size / 2**20:,.0f} MB"


def _rate(rate: float | None) -> str | None:
    return None if rate is None else f"{rate:,.0f}/s"


class ProgressLog:
    """Plain one-line progress records for a log, in a stable field order.

    One line per ``solution``, ``bound`` and ``phase`` report, and one per ``tick``
    at most every ``every`` seconds of the reports' own ``elapsed`` (so the same
    reports always give the same lines), and a ``done`` line at the end, e.g. (one
    line)::

        [   12.3 s] solution  cost 5066.19  bound 1.0003  expansions 18,721  (1,520/s)
        mem 312 MB  pass W=1

    Fields in this order, those unknown left out: the cost (``no path yet`` before
    the first path), ``bound`` (``optimal`` at 1), ``lower``, ``expansions``, the
    smoothed rate, ``mem`` (resident memory, MB of 2**20 bytes), ``pass``, and the
    report's message last. No ANSI codes. A stream that fails to write turns the
    log off rather than stopping the plan.
    """

    def __init__(self, stream: TextIO | None = None, *, every: float = 5.0,
                 memory: Callable[[], int | None] = memory_bytes) -> None:
        self._stream = stream
        self._every = float(every)
        self._memory = memory
        self._tracker = _Tracker()
        self._last_line_at: float | None = None
        self._enabled = True

    @property
    def enabled(self) -> bool:
        """False once writing failed: the log then ignores every further report."""
        return self._enabled

    def __call__(self, report: Report | None) -> None:
        if not self._enabled:
            return
        try:
            if report is None:
                self._finish()
            else:
                self._report(report)
        except Exception:
            self._enabled = False

    def _report(self, report: Report) -> None:
        t = self._tracker
        t.update(report)
        if t.event == "tick":
            since = t.elapsed - (self._last_line_at if self._last_line_at is not None else 0.0)
            if since < self._every:
                return
        self._write(t.event if t.event in EVENTS else "tick", t.rate)

    def _finish(self) -> None:
        self._enabled = False  # the end is reported once
        if self._tracker.reports:
            self._write("done", self._tracker.average_rate)

    def _write(self, event: str, rate: float | None) -> None:
        t = self._tracker
        fields = [f"[{t.elapsed:7.1f} s] {event:<8}"]
        fields.append(f"cost {t.cost:.2f}" if t.cost is not None else "no path yet")
        if t.bound is not None:
            fields.append(f"bound {format_bound(t.bound, epsilon='')}")
        if t.lower_bound is not None:
            fields.append(f"lower {t.lower_bound:.2f}")
        fields.append(f"expansions {t.expansions:,}")
        if rate is not None:
            fields.append(f"({_rate(rate)})")
        memory = _megabytes(self._memory())
        if memory is not None:
            fields.append(f"mem {memory}")
        if t.pass_label is not None:
            fields.append(f"pass {t.pass_label}")
        if t.message:
            fields.append(" ".join(t.message.split()))  # one line, whatever it holds
        stream = self._stream if self._stream is not None else sys.stderr
        stream.write("  ".join(fields) + "\n")
        stream.flush()
        self._last_line_at = t.elapsed


class _GuardedStream:
    """A stream whose writes never raise: the first failure marks it broken and
    every later write is dropped.

    ``rich`` writes from its refresh thread, where an error would print a
    traceback over the terminal, and answers a broken pipe by pointing the
    process's stdout at /dev/null and exiting; neither may happen to a plan that is
    only being watched.
    """

    def __init__(self, stream: IO[str]) -> None:
        self._stream = stream
        self.broken = False

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                self._stream.write(text)
            except Exception:
                self.broken = True
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self._stream.flush()
            except Exception:
                self.broken = True

    def isatty(self) -> bool:
        try:
            return bool(self._stream.isatty())
        except Exception:
            return False

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


class ProgressDisplay:
    """A live status line on a terminal, for a person watching a long plan.

    It shows the elapsed time, the expansions and their smoothed rate, the
    process's resident memory, the best cost (``no path yet`` before one), the
    proven bound (``ε ≤ 1.0034``, ``optimal`` at 1) and the pass running, redrawn a
    few times a second (the clock runs on between reports). ``None`` stops it and
    leaves one summary line in its place.

    It writes to ``console`` if given (whose file it guards), else to a console on
    ``stream``, else on sys.stderr. It never raises into the search: a display
    error or a broken stream turns it off, and the plan goes on unwatched.
    """

    def __init__(self, *, console: Console | None = None, stream: TextIO | None = None,
                 refresh_per_second: float = 4.0,
                 memory: Callable[[], int | None] = memory_bytes) -> None:
        from rich.console import Console

        if console is None:
            console = Console(file=stream if stream is not None else sys.stderr,
                              highlight=False)
        self._guard = _GuardedStream(console.file)
        console.file = self._guard  # type: ignore[assignment]
        self._console = console
        self._refresh_per_second = refresh_per_second
        self._memory = memory
        self._tracker = _Tracker()
        self._reported_at = time.monotonic()
        self._live: Any = None
        self._spinner: Any = None
        self._finished = False
        self._enabled = True
        utf = (console.encoding or "").lower().replace("-", "").startswith("utf")
        self._epsilon = "ε ≤" if utf else "eps <="
        self._spinner_name = "dots" if utf else "line"
        self._separator = " · " if utf else " | "

    @property
    def enabled(self) -> bool:
        """False once the display failed or finished: further reports are ignored."""
        return self._enabled

    def __call__(self, report: Report | None) -> None:
        if not self._enabled:
            return
        try:
            if report is None:
                self._finish()
            else:
                self._report(report)
        except Exception:
            self._disable()
        if self._guard.broken:
            self._disable()

    def _report(self, report: Report) -> None:
        self._tracker.update(report)
        self._reported_at = time.monotonic()
        if self._live is None:
            from rich.live import Live
            from rich.spinner import Spinner

            self._spinner = Spinner(self._spinner_name, style="cyan")
            self._live = Live(console=self._console, get_renderable=self._render,
                              refresh_per_second=self._refresh_per_second, transient=False,
                              redirect_stdout=False, redirect_stderr=False)
            self._live.start()
        self._live.refresh()  # at once, even if a busy search starves the refresh thread

    def _finish(self) -> None:
        self._finished = True
        live, self._live = self._live, None
        self._enabled = False
        if live is not None:
            live.stop()  # its last refresh draws the summary in the status line's place

    def _disable(self) -> None:
        self._enabled = False
        live, self._live = self._live, None
        if live is not None:
            try:
                live.stop()
            except Exception:
                pass
        self._guard.broken = True  # nothing more reaches a failed display

    def _render(self) -> RenderableType:
        """The status line now (the summary once finished); never raises."""
        from rich.table import Table
        from rich.text import Text

        try:
            text = self._summary() if self._finished else self._status()
        except Exception:
            return Text("")
        if self._finished:
            return text
        line = Table.grid(padding=(0, 1))
        line.add_row(self._spinner, text)
        return line

    def _parts(self, elapsed: float, rate: float | None) -> list[tuple[str, str]]:
        t = self._tracker
        parts = [(f"{elapsed:,.1f} s", "bold"), (f"{t.expansions:,} expansions", "")]
        if rate is not None:
            parts.append((_rate(rate) or "", "dim"))
        memory = _megabytes(self._memory())
        if memory is not None:
            parts.append((memory, "dim"))
        if t.cost is None:
            parts.append(("no path yet", "yellow"))
        else:
            parts.append((f"best {t.cost:,.2f}", "bold green"))
        if t.bound is not None:
            bound = format_bound(t.bound, epsilon=self._epsilon)
            parts.append((bound, "bold green" if bound == "optimal" else "green"))
        if t.pass_label is not None:
            parts.append((t.pass_label, "cyan"))
        return parts

    def _join(self, head: str, parts: list[tuple[str, str]]) -> Any:
        from rich.text import Text

        text = Text()
        if head:
            text.append(head, style="bold")
        text.no_wrap, text.overflow = True, "ellipsis"  # one line, however narrow
        for i, (part, style) in enumerate(parts):
            if i or head:
                text.append(self._separator, style="dim")
            text.append(part, style=style)
        return text

    def _status(self) -> Any:
        t = self._tracker
        elapsed = t.elapsed + max(time.monotonic() - self._reported_at, 0.0)
        return self._join("", self._parts(elapsed, t.rate))

    def _summary(self) -> Any:
        t = self._tracker
        parts = self._parts(t.elapsed, t.average_rate)
        if t.cost is None:
            parts = [(text, style) if text != "no path yet" else ("no path found", "yellow")
                     for text, style in parts]
        return self._join("plan done", parts)


def progress_reporter(*, log: bool, verbose: bool,
                      stream: TextIO | None = None) -> Callable[[Report | None], None] | None:
    """The command line's progress reporter for ``stream`` (default sys.stderr).

    A :class:`ProgressLog` when ``log`` is asked for, or when ``verbose`` is and the
    stream is not a terminal (a log file, CI); a :class:`ProgressDisplay` on a
    terminal; otherwise None: no progress, as a quiet pipe wants.
    """
    stream = stream if stream is not None else sys.stderr
    try:
        terminal = bool(stream.isatty())
    except Exception:
        terminal = False
    if log or (verbose and not terminal):
        return ProgressLog(stream)
    if terminal:
        return ProgressDisplay(stream=stream)
    return None
