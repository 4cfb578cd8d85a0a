"""Planning options checked once, and the one stop condition every stage obeys.

``plan()``, the :class:`~traj4d.api.Planner`, the search and the command line
all validate their arguments here, so a bad weight or budget gets the same
message in Python (an :class:`~traj4d.errors.ArgumentError`, a ``ValueError``)
as on the command line (exit 2).

:class:`StopCondition` is termination as a value (OMPL's
PlannerTerminationCondition): a time budget, an expansion budget, a memory
budget and a caller's cancel, combined with ``|``. :meth:`StopCondition.start`
turns it into a running :class:`Stopwatch` that the search and the refinement both consult, so one
``time_limit`` bounds the whole plan: the search may spend all of it, the
refinement gets what the search left.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .errors import ArgumentError

MAX_EXPANSIONS = 2**62  # the compiled loop counts expansions in int64


def check_weight(value: object, name: str = "weight") -> float:
    """A search weight W (eq. 54): a finite real number > 0."""
    w = _real(value, name)
    if not (math.isfinite(w) and w > 0):
        raise ArgumentError(name, f"must be a finite number > 0 (got {value!r})")
    return w


def check_time_limit(value: object, name: str = "time_limit") -> float | None:
    """Seconds > 0, or None (``inf`` means None: no limit)."""
    if value is None:
        return None
    s = _real(value, name)
    if not s > 0:  # NaN fails too
        raise ArgumentError(name, "must be a number of seconds > 0, or none for no limit"
                                  f" (got {value!r})")
    return None if math.isinf(s) else s


def check_max_expansions(value: object, name: str = "max_expansions") -> int | None:
    """A whole number of expansions from 1 to 2**62, or None."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ArgumentError(name, f"must be a whole number >= 1, or None (got {value!r})")
    n = int(value)
    if not 1 <= n <= MAX_EXPANSIONS:
        raise ArgumentError(name, f"must be from 1 to 2**62 (got {n})")
    return n


#: the default memory budget: this share of the machine's physical memory
DEFAULT_MEMORY_SHARE = 0.5
_UNITS = {"": 1, "B": 1, "K": 2**10, "KB": 2**10, "KIB": 2**10, "M": 2**20, "MB": 2**20,
          "MIB": 2**20, "G": 2**30, "GB": 2**30, "GIB": 2**30, "T": 2**40, "TB": 2**40,
          "TIB": 2**40}


def machine_memory() -> int:
    """Bytes of physical memory of this machine."""
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def default_max_memory() -> int:
    """The memory budget when none is given: :data:`DEFAULT_MEMORY_SHARE` of the machine."""
    return int(DEFAULT_MEMORY_SHARE * machine_memory())


def check_max_memory(value: object, name: str = "max_memory") -> int | None:
    """A memory budget in bytes: a number of bytes, or text with a unit (``"4G"``,
    ``"512 MB"``, ``"1.5GiB"``; units are powers of 1024); None or ``inf`` for none."""
    if value is None:
        return None
    if isinstance(value, str) and value.strip().lower() in ("inf", "none", "unlimited"):
        return None
    if isinstance(value, str):
        m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", value)
        unit = m.group(2).upper() if m else None
        if m is None or unit not in _UNITS:
            raise ArgumentError(name, "must be a size such as 4G, 512M or a number of bytes"
                                      f" (got {value!r})")
        size = float(m.group(1)) * _UNITS[unit]
    else:
        size = _real(value, name)
    if math.isinf(size) and size > 0:
        return None
    if not (math.isfinite(size) and size >= 2**20):
        raise ArgumentError(name, f"must be at least 1 MiB (got {value!r})")
    return int(size)


def memory_in_use() -> int:
    """Bytes of memory this process holds now (its resident set)."""
    try:
        with open("/proc/self/statm", "rb") as f:
            return int(f.read().split()[1]) * _PAGE
    except OSError:  # not Linux: the peak is the best portable answer
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096

#: the resident set is read at most this often (it costs ~16 us, and a weighted
#: search reads the clock once per expansion); a table about to grow is always
#: checked with a fresh reading
MEMORY_CHECK_SECONDS = 0.002


def _gib(n: float) -> str:
    return f"{n / 2**30:.2f} GiB"


def check_flag(value: object, name: str) -> bool:
    """A true/false switch: only a bool is taken (``refine="no"`` is not silently truthy)."""
    if not isinstance(value, bool):
        raise ArgumentError(name, f"must be True or False (got {value!r})")
    return value


def _real(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentError(name, f"must be a number (got {value!r})")
    return float(value)


@dataclass(frozen=True, slots=True)
class StopCondition:
    """When a plan stops short: ``time_limit`` seconds (the whole plan),
    ``max_expansions`` search expansions, ``cancel()`` returning True, or the
    process holding more than ``max_memory`` bytes (None: no memory budget)."""

    time_limit: float | None = None
    max_expansions: int | None = None
    cancel: Callable[[], bool] | None = None
    max_memory: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "time_limit", check_time_limit(self.time_limit))
        object.__setattr__(self, "max_expansions", check_max_expansions(self.max_expansions))
        object.__setattr__(self, "max_memory", check_max_memory(self.max_memory))
        if self.cancel is not None and not callable(self.cancel):
            raise ArgumentError("cancel", f"must be a function of no arguments ({self.cancel!r})")

    def start(self) -> Stopwatch:
        """A running clock for this condition, started now."""
        return Stopwatch(self)

    def __or__(self, other: StopCondition) -> StopCondition:
        """Stop when either condition would: the smaller of each budget, and either
        cancel (OMPL's ``plannerOrTerminationCondition``)."""
        if not isinstance(other, StopCondition):
            return NotImplemented
        cancels = [c for c in (self.cancel, other.cancel) if c is not None]
        cancel = None
        if len(cancels) == 1:
            cancel = cancels[0]
        elif cancels:
            first, second = cancels
            def cancel() -> bool:
                return bool(first()) or bool(second())
        return StopCondition(time_limit=_least(self.time_limit, other.time_limit),
                             max_expansions=_least(self.max_expansions, other.max_expansions),
                             cancel=cancel,
                             max_memory=_least(self.max_memory, other.max_memory))


def _least(a, b):
    """The smaller of two budgets, None standing for none."""
    if a is None:
        return b
    if b is None:
        return a
    return min(a, b)


@dataclass(slots=True)
class Stopwatch:
    """A :class:`StopCondition` running since its creation (``time.perf_counter``)."""

    condition: StopCondition
    started: float = field(default_factory=time.perf_counter)
    paused: float = 0.0  # seconds that do not count (loading compiled code)
    _memory_at: float = -math.inf  # when the resident set was last read
    _memory_used: int = 0  # and what it was

    @property
    def deadline(self) -> float:
        """The ``perf_counter`` instant the time budget runs out (inf without one)."""
        limit = self.condition.time_limit
        return math.inf if limit is None else self.started + self.paused + limit

    @property
    def final_deadline(self) -> float:
        """The instant the whole plan must end: :attr:`deadline` here. A watch for a share
        of the budget (a slice of a pass) ends sooner; work that cannot be split, such as
        copying a table to grow it, need only fit this one."""
        return self.deadline

    def pause(self, seconds: float) -> None:
        """Do not count ``seconds`` (spent on one-time work, such as compiling)."""
        self.paused += seconds

    def remaining(self) -> float:
        """Seconds left of the time budget (inf without one; never below 0)."""
        return max(self.deadline - time.perf_counter(), 0.0)

    def reason(self, more_bytes: int = 0) -> str:
        """Why the plan must stop now (a sentence), or '' to go on. ``more_bytes``: memory
        about to be taken (a table about to grow), counted against the budget."""
        if time.perf_counter() > self.deadline:
            return f"stopped by the time limit ({self.condition.time_limit:g} s)"
        return self.untimed_reason(more_bytes)

    def untimed_reason(self, more_bytes: int = 0) -> str:
        """:meth:`reason` but for the clock: the caller's cancel, then the memory budget."""
        if self.condition.cancel is not None and self.condition.cancel():
            return "stopped: cancelled by the caller"
        return self.memory_reason(more_bytes)

    def memory_reason(self, more_bytes: int = 0) -> str:
        """'' while the process and ``more_bytes`` fit the memory budget, else why not
        (the resident set read within the last ``MEMORY_CHECK_SECONDS``, or now when
        ``more_bytes`` are about to be taken)."""
        budget = self.condition.max_memory
        if budget is None:
            return ""
        now = time.perf_counter()
        if more_bytes or now - self._memory_at >= MEMORY_CHECK_SECONDS:
            self._memory_at, self._memory_used = now, memory_in_use()
        used = self._memory_used
        if used + more_bytes <= budget:
            return ""
        need = f" and needs {_gib(more_bytes)} more" if more_bytes else ""
        return (f"stopped by the memory limit: the process holds {_gib(used)}{need}, the budget"
                f" is {_gib(budget)} (max_memory, --max-memory)")
