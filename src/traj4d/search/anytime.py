"""The anytime search: a path at once, better ones until the deadline, each with a proven bound.

The search runs a schedule of passes (:data:`SCHEDULE`) on one shared set-up
(``astar.Search``: the grid, the successor generator's cache of exact static
segment tests, the relaxed and speed-chain bounds), each a fresh
:class:`~traj4d.search.session.SearchSession`:

1. the paper's greedy search (W = 100, eq. 60-79 alone): the first path, as
   fast as the fixed greedy search, since it is that search; on a large grid
   (:data:`LARGE_GRID_POINTS`), where building the relaxed bound takes seconds,
   a weighted search at W = 3 on the same heuristic follows at once: a better
   path and bound within a fraction of a second;
2. weighted searches at W = 3, 1.5, 1.2 guided by the obstacle-aware bounds
   (the relaxed bound is built once, by the first of them): cheap, and each
   usually cheaper than the last;
3. the search at W = 1 keeping one arrival per (grid point, time index), eq. 59:
   the fixed W = 1 search's path;
4. the search at W = 1 keeping every arrival, told the best cost so far: its
   least f popped is a lower bound on every trajectory the grid holds, so it
   ends either with a cheaper path, proven optimal, or with the proof that none
   is cheaper (bound 1), unless the deadline comes first. It first runs as soon
   as a guided pass has found a better path (else before pass 3), for as long as
   the passes before took: where it ends fast it proves the optimum without the
   passes left; otherwise it waits, its tables kept, and goes on after pass 3
   with the best cost by then as its incumbent. After a path, a pass at weight 1
   runs in slices (a quarter of the time run so far, :data:`SLICE_SHARE`) and
   the bound it has proved is yielded after each.

Each pass is a restart, not a continuation: a pass keeps nothing of the last
one's open list but what the set-up caches (the expensive part of a state's
expansion, its exact segment tests, is cached per grid point and offset).
Restarting costs the few expansions the weighted passes take, and frees each
pass's tables before the next; the lower weights' re-ordering of the open list
that ARA* does in place would have to re-sort the whole list of the compiled
search (docs/architecture.md, "Anytime search", gives the measurements).

The bound ε of a path of cost C is C / LB, where LB is the highest proven lower
bound any pass has given (PAPER-NOTES 15: every trajectory the grid holds from
the start to the goal, every arrival kept, costs at least LB).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..options import Stopwatch
from ..problem import PlanningProblem
from ..result import Status
from .session import SearchOutcome, SearchSession, Weighting

if TYPE_CHECKING:
    from .astar import Search

#: a lower bound this close to the cost (relative) proves the path optimal: the
#: costs are sums of float steps, equal paths can differ in their last bits
OPTIMAL_TOLERANCE = 1e-9
#: a pass at weight 1, after a path, runs in slices, and the bound it has proved is
#: reported after each: a slice lasts SLICE_SHARE of the time the anytime search has
#: run so far, at least MIN_SLICE_SECONDS and at most SLICE_SECONDS, so that a bound
#: reached at 0.2 s is reported by about 0.25 s, and one at 20 s within a second
SLICE_SECONDS = 1.0
MIN_SLICE_SECONDS = 0.01
SLICE_SHARE = 0.25
#: a grid of this many spatial points or more gets the unguided W = 3 pass: building the
#: relaxed bound there takes seconds (the 120^3 worlds: about 2 s; the paper's 29,791
#: points: tens of milliseconds, less than the pass would cost)
LARGE_GRID_POINTS = 100_000


@dataclass(frozen=True)
class Pass:
    """One pass of the schedule: its weighting and whether it keeps every arrival."""

    weight: float
    guided: bool = False
    every_arrival: bool = False
    large_grids_only: bool = False  # skipped on a grid under LARGE_GRID_POINTS

    @property
    def name(self) -> str:
        if self.every_arrival:
            return f"W={self.weight:g}, every arrival"
        return f"W={self.weight:g}" + (" guided" if self.guided else "")


SCHEDULE = (Pass(100.0), Pass(3.0, large_grids_only=True), Pass(3.0, guided=True),
            Pass(1.5, guided=True), Pass(1.2, guided=True), Pass(1.0),
            Pass(1.0, every_arrival=True))


def bound_of(cost: float, lower_bound: float) -> float | None:
    """ε for a path of ``cost`` when every path costs at least ``lower_bound``: at
    least 1, exactly 1 within :data:`OPTIMAL_TOLERANCE`, and 1 for a path of cost 0 (no
    cost is negative); None without a positive bound."""
    if cost == 0.0:
        return 1.0
    if not (lower_bound > 0 and math.isfinite(cost)):
        return None
    if lower_bound >= cost * (1 - OPTIMAL_TOLERANCE):
        return 1.0
    return cost / lower_bound


@dataclass(frozen=True)
class Improvement:
    """A better path, or a better proof about the best one: what the anytime search
    yields. ``outcome`` is the best path's search outcome."""

    outcome: SearchOutcome
    cost: float
    lower_bound: float
    seconds: float  # since the anytime search began (wall clock, less loading compiled code)
    expansions: int  # over every pass so far
    pass_name: str  # the pass that found it
    new_path: bool  # False: only the bound improved

    @property
    def bound(self) -> float | None:
        return bound_of(self.cost, self.lower_bound)


@dataclass
class AnytimeEnd:
    """How the anytime search ended: ``status`` is ``ok`` with a best path (the last
    improvement yielded), else the first pass's ``no_path`` or ``timeout``."""

    status: Status = Status.TIMEOUT
    message: str = ""
    outcome: SearchOutcome | None = None
    expansions: int = 0
    search_seconds: float = 0.0
    compile_seconds: float = 0.0
    setup_seconds: float = 0.0
    pushed: int = 0


class AnytimeSearch:
    """The anytime search of one problem on ``setup``; :meth:`run` is its generator."""

    def __init__(self, setup: Search, problem: PlanningProblem,
                 progress: Callable[[dict], None] | None = None,
                 schedule: tuple[Pass, ...] = SCHEDULE) -> None:
        self.setup = setup
        self.problem = problem
        self.progress = progress
        self.schedule = schedule
        self.end = AnytimeEnd()

    def run(self, watch: Stopwatch) -> Iterator[Improvement]:
        """Yield each improvement until the bound is 1, the schedule ends or ``watch``
        stops it; :attr:`end` then says how it ended."""
        self.end = AnytimeEnd()
        self._t0 = time.perf_counter()
        self._best: SearchOutcome | None = None
        self._cost, self._lower = math.inf, 0.0
        proof: tuple[Pass, SearchSession, dict[str, float]] | None = None
        guided = False  # whether a guided pass has found a better path
        for index, step in enumerate(self.schedule):
            if self._optimal():
                return
            if self._out_of_expansions(watch):
                return
            if step.large_grids_only and not self._large_grid():
                continue
            if (self._best is not None and (guided or step.weight <= 1)
                    and not step.every_arrival and proof is None):
                # once a guided pass has found a better path (the bounds that guide the
                # proof are built then, and its incumbent is low enough to end on), or
                # before the first pass at W = 1, the search keeping every arrival gets
                # as long as the passes so far took: where it ends fast (the paper's
                # fig10-12) it proves the optimum at once and no later pass is needed;
                # else it waits, its tables kept, and goes on after the W = 1 pass
                later = [p for p in self.schedule[index + 1:] if p.every_arrival]
                if later:
                    proof = self._job(later[0])
                    probe = time.perf_counter() + self._clock(self._t0)
                    stopped = yield from self._drive(watch, proof, probe)
                    if stopped or self._optimal():
                        return
            if step.every_arrival and proof is not None and proof[0] is step:
                proof[1].lower_incumbent(self._cost)
                job = proof
            else:
                job = self._job(step)
            # before any path, a pass may take half of the time left, not all of it: a
            # greedy search that loses itself in a maze of streets gives way to the next,
            # and one that needs longer than an even split (a replan with a short
            # deadline on a loaded machine) still gets most of it
            left = len(self.schedule) - index
            share = math.inf
            if self._best is None and left > 1 and math.isfinite(watch.deadline):
                share = time.perf_counter() + (watch.deadline - time.perf_counter()) / 2
            cost = self._cost
            stopped = yield from self._drive(watch, job, share)
            if stopped:
                return
            guided = guided or (step.guided and self._cost < cost)

    def _job(self, step: Pass) -> tuple[Pass, SearchSession, dict[str, float]]:
        """``step``'s session, and the counts of it already added to :attr:`end`."""
        counted: dict[str, float] = {}
        session = SearchSession(
            self.setup, Weighting(step.weight, guided=step.guided), problem=self.problem,
            progress=self._ticker(step.name, counted), every_arrival=step.every_arrival,
            incumbent=self._cost if step.weight <= 1 else math.inf)
        return step, session, counted

    def _large_grid(self) -> bool:
        self.setup.ready()  # built by the first pass already
        return int(self.setup.space.n_cells) >= LARGE_GRID_POINTS

    def _optimal(self) -> bool:
        return self._best is not None and bound_of(self._cost, self._lower) == 1.0

    def _out_of_expansions(self, watch: Stopwatch) -> bool:
        limit = watch.condition.max_expansions
        if limit is None or self.end.expansions < limit:
            return False
        self.end.message = f"stopped by the expansion limit ({limit})"
        if self._best is None:
            self.end.status = Status.TIMEOUT
        return True

    def _drive(self, watch: Stopwatch, job: tuple[Pass, SearchSession, dict[str, float]],
               until: float):
        """Run ``job``'s session until it ends, ``until`` or ``watch`` stops it, yielding
        each improvement; a pass at weight 1 after a path runs in slices, so that the
        bound it proves as it goes reaches the caller, not only at its end. Returns
        True when the anytime search must end (the stop condition, or a proof)."""
        step, session, counted = job
        end = self.end
        self._report("phase", step.name)
        limit = watch.condition.max_expansions
        while True:
            sliced = self._best is not None and step.weight <= 1
            cut = min(time.perf_counter() + self._slice(), until) if sliced else until
            out = session.solve(_share(watch, end.expansions, cut))
            _add_stats(end, out, counted)
            before = self._lower
            if math.isfinite(out.lower_bound) and (
                    out.status is not Status.NO_PATH or self._best is not None):
                self._lower = max(self._lower, out.lower_bound)  # (none cheaper: >= cost)
            if out.status is Status.OK and out.cost < self._cost:
                self._best, self._cost = out, out.cost
                end.status, end.outcome, end.message = Status.OK, out, ""
                self._report("solution", step.name)
                yield Improvement(out, self._cost, self._lower, self._clock(self._t0),
                                  end.expansions, step.name, True)
            elif self._best is not None and self._lower > before:
                self._report("bound", step.name)
                yield Improvement(self._best, self._cost, self._lower,
                                  self._clock(self._t0), end.expansions, step.name, False)
            if self._optimal():
                return True
            running = (out.status is Status.TIMEOUT and not watch.reason()
                       and not _spent(watch, end.expansions))
            if running and time.perf_counter() < until:
                continue  # a slice ended
            if running:
                return False  # its time is up: the next pass
            if out.status is Status.TIMEOUT:
                if limit is not None and out.message.startswith("stopped by the expansion"):
                    out = dataclasses.replace(
                        out, message=f"stopped by the expansion limit ({limit})")
                if self._best is None:
                    end.status, end.message = Status.TIMEOUT, out.message
                else:
                    end.message = watch.reason() or out.message
                return True
            if out.status is Status.NO_PATH and self._best is None:
                end.status, end.message = Status.NO_PATH, out.message  # a proof: no pass helps
                return True
            return False

    def _slice(self) -> float:
        """Seconds of the next slice of a pass at weight 1 (:data:`SLICE_SHARE`)."""
        return min(SLICE_SECONDS, max(MIN_SLICE_SECONDS, SLICE_SHARE * self._clock(self._t0)))

    def _clock(self, t0: float) -> float:
        """Seconds since ``t0``, without the time spent loading compiled code."""
        return time.perf_counter() - t0 - self.end.compile_seconds

    def _ticker(self, name: str, counted: dict[str, float]
                ) -> Callable[[dict], None] | None:
        """A session's progress reports as the anytime search's (``counted``: what of
        the session :attr:`end` already holds, its reports counting from its start)."""
        if self.progress is None:
            return None

        def tick(p: dict) -> None:
            done = self.end.expansions + int(p["expansions"]) - int(counted.get("expansions", 0))
            self._report("tick", name, done, max(self._lower, float(p.get("lower_bound", 0.0))),
                         f=p.get("f"))

        return tick

    def _report(self, event: str, name: str, expansions: int | None = None,
                lower: float | None = None, **extra: object) -> None:
        if self.progress is None:
            return
        cost = self._cost
        lower = self._lower if lower is None else lower
        self.progress({"event": event, "elapsed": self._clock(self._t0),
                       "expansions": self.end.expansions if expansions is None else expansions,
                       "cost": cost if math.isfinite(cost) else None,
                       "bound": bound_of(cost, lower), "lower_bound": lower or None,
                       "pass": name, **extra})


def _spent(watch: Stopwatch, expansions: int) -> bool:
    limit = watch.condition.max_expansions
    return limit is not None and expansions >= limit


def _share(watch: Stopwatch, spent: int, until: float = math.inf) -> Stopwatch:
    """``watch`` for the next call of a pass: its expansion budget is what the calls
    before it left of the whole search's, and it ends at ``until`` (a slice) if that
    comes before the deadline; the rest of the condition, and the clock, are the same."""
    limit = watch.condition.max_expansions
    if limit is None and until == math.inf:
        return watch
    return _SharedWatch(watch, None if limit is None else limit - spent, until)


class _SharedWatch(Stopwatch):
    """A stopwatch that reads the clock (and its pauses) of ``parent`` but allows
    ``left`` expansions and ends at ``until`` at the latest."""

    def __init__(self, parent: Stopwatch, left: int | None, until: float) -> None:
        self._parent = parent
        self._until = until
        condition = dataclasses.replace(parent.condition, max_expansions=left)
        super().__init__(condition, started=parent.started, paused=parent.paused)

    @property
    def deadline(self) -> float:
        return min(self._parent.deadline, self._until)

    @property
    def final_deadline(self) -> float:
        return self._parent.final_deadline

    def reason(self, more_bytes: int = 0) -> str:
        # one reading of the clock decides: read twice, a share could end between the
        # two and be taken for the plan's time limit (which may be none)
        now = time.perf_counter()
        if now > self._parent.deadline:
            return self._parent.reason(more_bytes)  # the clock only moves on: past it still
        if now > self._until:
            return "stopped at the end of its share of the time"  # the caller goes on
        return self.untimed_reason(more_bytes)

    def pause(self, seconds: float) -> None:
        super().pause(seconds)
        self._parent.pause(seconds)
        self._until += seconds


def _add_stats(end: AnytimeEnd, out: SearchOutcome, counted: dict[str, float]) -> None:
    """Add what a pass's call did to ``end`` (``counted``: what its earlier calls added;
    a session's stats count from its start)."""
    st = out.stats
    for key, attr in (("expansions", "expansions"), ("pushed", "pushed"),
                      ("seconds", "search_seconds"), ("compile_seconds", "compile_seconds"),
                      ("setup_seconds", "setup_seconds")):
        now = float(st.get(key, 0.0))
        more = now - counted.get(key, 0.0)
        counted[key] = now
        value = getattr(end, attr) + more
        setattr(end, attr, int(value) if attr in ("expansions", "pushed") else value)
