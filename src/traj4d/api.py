"""The facade: ``plan(scenario) -> Result``, and the :class:`Planner` behind it.

A Planner sets a scenario up once and solves it as often as asked; ``plan`` is
the one-line form. Each solve runs the search, verifies the coarse path against
the exact geometry before calling it ``ok``, refines it (CasADi) when asked, and
fills the metrics of docs/result-format.md.

One ``time_limit`` bounds the whole solve (docs/architecture.md, "Stopping"):
the search may spend all of it, and the refinement gets what the search left;
time spent loading or first compiling the search code does not count. A
failure inside a stage (an exception, the search's own path failing
verification) is a bug: the Result says ``error`` with what failed, never
``no_path``.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from .errors import ArgumentError, InputError
from .options import (
    StopCondition,
    Stopwatch,
    check_flag,
    check_weight,
    default_max_memory,
)
from .problem import PlanningProblem
from .progress import format_bound
from .provenance import provenance
from .result import Result, Status
from .scenario import Scenario, load_scenario
from .state import State
from .trajectory import Trajectory
from .validity import MotionValidator

if TYPE_CHECKING:
    from .search.session import Weighting

DEFAULT_TIME_LIMIT = 60.0
#: of a time limit, the share an anytime search may spend when a refinement follows
#: (the refinement gets the rest, and what the search did not use)
ANYTIME_SEARCH_SHARE = 0.8


class _Unset:
    """The default of an argument not given (so that ``stop`` can replace it)."""

    def __repr__(self) -> str:
        return "default"


UNSET: Any = _Unset()


def stop_condition(stop: StopCondition | None = None, *, time_limit: Any = UNSET,
                   max_expansions: Any = UNSET, cancel: Any = UNSET,
                   max_memory: Any = UNSET) -> StopCondition:
    """The one :class:`StopCondition` of a plan: ``stop`` combined (``|``) with the
    limits given by name; without ``stop``, the defaults fill the limits not given
    (``time_limit`` 60 s, ``max_memory`` half of the machine's memory)."""
    if stop is not None and not isinstance(stop, StopCondition):
        raise ArgumentError("stop", f"must be a traj4d.StopCondition or None (got {stop!r})")
    given = {k: v for k, v in (("time_limit", time_limit), ("max_expansions", max_expansions),
                               ("cancel", cancel), ("max_memory", max_memory))
             if v is not UNSET}
    if "max_memory" in given and given["max_memory"] == "auto":
        given["max_memory"] = default_max_memory()
    if stop is None:
        defaults = {"time_limit": DEFAULT_TIME_LIMIT, "max_memory": default_max_memory()}
        return StopCondition(**{**defaults, **given})
    return stop | StopCondition(**given) if given else stop


class Planner:
    """Plans one scenario; set up on the first :meth:`solve`, reused by the next ones.

    ``Planner(scenario).solve(weight=100)`` then ``.solve(weight=1)`` pays for
    the grid, the successor generator and its static segment cache once.
    """

    def __init__(self, scenario: PlanningProblem | Scenario | str | os.PathLike | Mapping
                 ) -> None:
        from .search.astar import Search

        if isinstance(scenario, PlanningProblem):
            self.problem = scenario
        else:
            loaded = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
            self.problem = PlanningProblem.from_scenario(loaded)
        self.scenario = self.problem.scenario
        self._search = Search.for_problem(self.problem)

    def grid_points(self) -> int:
        """The spatial grid points of this planner's search (its set-up built once)."""
        self._search.ready()
        return int(self._search.space.n_cells)

    def solve(
        self,
        *,
        refine: bool = True,
        weight: float | None = None,
        start: State | None = None,
        problem: PlanningProblem | None = None,
        stop: StopCondition | None = None,
        time_limit: float | None = UNSET,
        max_expansions: int | None = UNSET,
        progress: Callable[[dict], None] | None = None,
        cancel: Callable[[], bool] | None = UNSET,
        max_memory: int | float | str | None = UNSET,
        anytime: bool = False,
        prove: bool = True,
        anytime_weights: Sequence[float] | None = None,
        search_share: float = ANYTIME_SEARCH_SHARE,
    ) -> Result:
        """Plan a verified trajectory (see :func:`plan` for the arguments).

        ``anytime``: the best path of :meth:`solve_anytime` (refined when asked),
        ``ok`` whenever a path was found before the stop; ``prove=False`` leaves out
        its last pass, the one keeping every arrival that proves the bound (the
        answer is then the W = 1 search's, with a path at once meanwhile);
        ``anytime_weights``: the passes instead of the default schedule, one search
        per weight in order (each keeping one arrival per grid point and time step,
        guided by eq. 60-79 alone), e.g. ``(100, 2)``: a path at once, then W = 2's;
        ``search_share``: of a time limit, what an anytime search followed by a
        refinement may spend (in ``(0, 1]``; the refinement gets the rest).
        ``problem``: a problem derived from this planner's (``planner.problem
        .with_obstacles(...)``, ``.with_start(...)``), solved on the same set-up;
        ``start``: this planner's problem (or ``problem``) from another start
        state, e.g. ``result.refined.state_at(40.0)`` to replan mid-flight."""
        refine = check_flag(refine, "refine")
        if check_flag(anytime, "anytime"):
            if weight is not None:
                raise ArgumentError("weight", "an anytime search chooses its own weights:"
                                              " give weight or anytime, not both")
            condition = stop_condition(stop, time_limit=time_limit,
                                       max_expansions=max_expansions, cancel=cancel,
                                       max_memory=max_memory)
            best = self._best_anytime(refine=refine, start=start, problem=problem,
                                      stop=condition, time_limit=UNSET, max_expansions=UNSET,
                                      progress=progress, cancel=UNSET, max_memory=UNSET,
                                      prove=check_flag(prove, "prove"),
                                      weights=_weights(anytime_weights),
                                      share=_share(search_share))
            return dataclasses.replace(best, provenance=provenance(
                self.scenario, condition, weight=None, dynamic_weight=False, refine=refine,
                anytime=True))
        problem = self._derived(problem, start)
        weight = None if weight is None else check_weight(weight)
        condition = stop_condition(stop, time_limit=time_limit, max_expansions=max_expansions,
                                   cancel=cancel, max_memory=max_memory)
        weighting = self._weighting(weight)
        result = self._fixed_weight(problem, weighting, condition, refine, progress)
        return dataclasses.replace(result, provenance=provenance(
            self.scenario, condition, weight=weighting.weight,
            dynamic_weight=weighting.dynamic_weight is not None, refine=refine, anytime=False))

    def _weighting(self, weight: float | None) -> Weighting:
        """The search's weighting: ``weight``, or the scenario's W and dynamic weighting
        (an explicit weight replaces the scenario's dynamic weighting too)."""
        from .search.session import Weighting

        search = self.scenario.search
        dw = search.dynamic_weight
        return Weighting(
            weight=weight if weight is not None else search.weight,
            dynamic_weight=(dw.far, dw.near, dw.radius) if dw is not None and weight is None
            else None,
        )

    def _fixed_weight(self, problem: PlanningProblem, weighting: Weighting,
                      condition: StopCondition, refine: bool,
                      progress: Callable[[dict], None] | None) -> Result:
        """One search weighted by ``weighting``, verified, refined when asked; a failure
        inside a stage as ``error``."""
        s = self.scenario
        watch = condition.start()
        if progress is not None:
            progress = _ticks(progress, weighting.weight if weighting.dynamic_weight is None
                              else None)
        metrics: dict[str, Any] = {"coarse": _zero_metrics(), "refined": _zero_metrics(),
                                   "expansions": 0, "search_seconds": 0.0,
                                   "compile_seconds": 0.0, "refine_seconds": 0.0,
                                   "successors_pushed": 0, "setup_seconds": 0.0,
                                   "weight": weighting.weight}
        try:
            return self._solve(problem, weighting, watch, metrics, refine, progress)
        except InputError:
            raise  # bad input found late (a file read on first use) stays bad input
        except MemoryError:
            return Result(s.name, Status.TIMEOUT,
                          "stopped by the memory limit: an allocation failed (the machine or"
                          " the process's address-space limit ran out of memory)",
                          metrics=metrics)
        except Exception as exc:  # a bug, reported as such (the search does not raise on input)
            return Result(s.name, Status.ERROR, _internal(f"{type(exc).__name__}: {exc}"),
                          metrics=metrics)

    def _derived(self, problem: PlanningProblem | None, start: State | None
                 ) -> PlanningProblem:
        """``problem`` (default: this planner's), checked to share this set-up, from
        ``start`` when given."""
        problem = self.problem if problem is None else problem
        if not isinstance(problem, PlanningProblem) or problem.shared is not self.problem.shared:
            raise ArgumentError("problem", "must be derived from this planner's problem"
                                           " (planner.problem.with_start(...) or"
                                           " .with_obstacles(...))")
        return problem if start is None else problem.with_start(start)

    def solve_anytime(
        self,
        *,
        refine: bool = False,
        start: State | None = None,
        problem: PlanningProblem | None = None,
        stop: StopCondition | None = None,
        time_limit: float | None = UNSET,
        max_expansions: int | None = UNSET,
        progress: Callable[[dict], None] | None = None,
        cancel: Callable[[], bool] | None = UNSET,
        max_memory: int | float | str | None = UNSET,
        on_solution: Callable[[Result], None] | None = None,
        prove: bool = True,
    ) -> Iterator[Result]:
        """Plan anytime (``search/anytime.py``): yield a verified Result for every
        better path, and for every better proof about the best one, until the path
        is proven optimal over the grid, the schedule ends or ``stop`` stops it.

        Each Result is ``ok`` with its coarse path (refined too with ``refine``),
        ``metrics.bound`` (ε: its cost is at most ε times that of every trajectory
        the grid holds; 1: optimal), ``metrics.lower_bound``, ``metrics.found_seconds``
        (since the solve began) and the expansions so far, and ``progress``: every
        improvement until then. ``on_solution`` is called with each one too. Nothing
        is yielded when no path was found; :attr:`last_anytime` then says why."""
        refine = check_flag(refine, "refine")
        problem = self._derived(problem, start)
        condition = stop_condition(stop, time_limit=time_limit, max_expansions=max_expansions,
                                   cancel=cancel, max_memory=max_memory)
        origin = provenance(self.scenario, condition, weight=None, dynamic_weight=False,
                            refine=refine, anytime=True)

        def stamped(result: Result) -> Result:
            return dataclasses.replace(result, provenance=origin)

        told = None if on_solution is None else (lambda r: on_solution(stamped(r)))
        return (stamped(r) for r in self._anytime(problem, condition.start(), refine, progress,
                                                  told, check_flag(prove, "prove")))

    def _anytime(self, problem: PlanningProblem, watch: Stopwatch, refine: bool,
                 progress: Callable[[dict], None] | None,
                 on_solution: Callable[[Result], None] | None,
                 prove: bool = True, weights: tuple[float, ...] | None = None
                 ) -> Iterator[Result]:
        from .search.anytime import SCHEDULE, AnytimeSearch, Pass
        from .verification import verify

        s = problem.as_scenario()
        others = problem.others
        if weights:
            schedule = tuple(Pass(w) for w in weights)
        else:
            schedule = SCHEDULE if prove else tuple(p for p in SCHEDULE if not p.every_arrival)
        search = AnytimeSearch(self._search, problem, progress, schedule)
        self.last_anytime = search
        trail: list[dict[str, Any]] = []
        coarse, refined = Trajectory.empty(), Trajectory.empty()
        refine_metrics: dict[str, Any] = {}
        coarse_metrics: dict[str, Any] = {}
        for imp in search.run(watch):
            metrics = _anytime_metrics(search.end)
            if imp.new_path:
                out = imp.outcome
                coarse = Trajectory.from_points(out.t, out.points, out.v)
                check = verify(s, coarse, kind="coarse",
                               world=problem.world if others is not None else None)
                if not check.ok:
                    yield Result(s.name, Status.ERROR, _internal(
                        "the search's path failed verification"
                        f" ({check.violations[0].message})"), metrics=metrics)
                    return
                refined, refine_metrics = Trajectory.empty(), {}
                coarse_metrics = trajectory_metrics(s, coarse, others)
            metrics["coarse"] = dict(coarse_metrics)  # a better bound: the same path
            bound = imp.bound
            metrics.update({"bound": bound, "lower_bound": imp.lower_bound or None,
                            "found_seconds": imp.seconds, "anytime_pass": imp.pass_name})
            trail.append({"t": imp.seconds, "cost": metrics["coarse"]["cost"], "bound": bound,
                          "expansions": imp.expansions})
            result = Result(s.name, Status.OK, "", coarse=coarse, metrics=metrics,
                            progress=tuple(trail))
            if refine:
                if imp.new_path:
                    done = _refine(s, coarse, dict(metrics), watch, others)
                    refined = done.refined
                    refine_metrics = {k: v for k, v in done.metrics.items()
                                      if k.startswith("refine") or k == "refined"}
                    message = done.message if done.status is Status.OK else (
                        f"refinement failed: {done.message}")
                else:
                    message = ""
                metrics.update(refine_metrics)
                result = Result(s.name, Status.OK, message, coarse=coarse, refined=refined,
                                metrics=metrics, progress=tuple(trail))
            if on_solution is not None:
                on_solution(result)
            yield result

    def _best_anytime(self, *, refine: bool, start, problem, stop, time_limit,
                      max_expansions, progress, cancel, max_memory, prove: bool,
                      weights: tuple[float, ...] | None = None,
                      share: float = ANYTIME_SEARCH_SHARE) -> Result:
        """The anytime search's best path, refined when asked: what ``solve(anytime=True)``
        returns."""
        problem = self._derived(problem, start)
        condition = stop_condition(stop, time_limit=time_limit, max_expansions=max_expansions,
                                   cancel=cancel, max_memory=max_memory)
        watch = condition.start()
        search_watch = watch
        limit = condition.time_limit
        if refine and limit is not None:
            # the refinement after the search needs time of its own
            search_watch = Stopwatch(StopCondition(
                time_limit=limit * share, max_expansions=condition.max_expansions,
                cancel=condition.cancel, max_memory=condition.max_memory),
                started=watch.started)
        s = problem.as_scenario()
        best: Result | None = None
        try:
            for best in self._anytime(problem, search_watch, False, progress, None, prove,
                                      weights):
                if best.status is not Status.OK:
                    return best
        finally:
            if search_watch is not watch:
                watch.pause(search_watch.paused)
        end = self.last_anytime.end
        metrics = _anytime_metrics(end)
        if best is None:
            return Result(s.name, end.status, end.message, metrics=metrics)
        if search_watch is not watch and end.message.startswith("stopped by the time limit"):
            end.message = (f"stopped by the search's share of the time limit"
                           f" ({search_watch.condition.time_limit:g} of {limit:g} s)")
        bound = best.metrics["bound"]
        said = "proven optimal over the grid" if bound == 1.0 else (
            f"proven bound {format_bound(bound, epsilon='')}" if bound is not None
            else "no bound known")
        message = f"{end.message}: the best path found, {said}" if end.message else (
            f"anytime search finished: {said}")
        stopped = bool(end.message) and watch.condition.cancel is not None and bool(
            watch.condition.cancel())
        metrics = dict(best.metrics)
        if not refine or stopped:
            if refine:
                message += "; not refined (the plan was stopped)"
            return Result(s.name, Status.OK, message, coarse=best.coarse, metrics=metrics,
                          progress=best.progress)
        done = _refine(s, best.coarse, metrics, watch, problem.others)
        return Result(s.name, done.status, message if done.status is Status.OK else done.message,
                      coarse=best.coarse, refined=done.refined, metrics=done.metrics,
                      progress=best.progress)

    def _solve(self, problem: PlanningProblem, weighting, watch: Stopwatch, metrics: dict,
               refine: bool, progress: Callable[[dict], None] | None) -> Result:
        from .verification import verify

        s = problem.as_scenario()
        others = problem.others
        outcome = self._search.run(weighting, stop=watch, problem=problem, progress=progress)
        st = outcome.stats
        metrics.update({
            "expansions": int(st.get("expansions", 0)),
            "search_seconds": float(st.get("seconds", 0.0)),
            # loading the compiled search code, or compiling it on a machine's first use
            "compile_seconds": float(st.get("compile_seconds", 0.0)),
            "successors_pushed": int(st.get("pushed", 0)),
            # of search_seconds, what came before the loop (docs/result-format.md)
            "setup_seconds": float(st.get("setup_seconds", 0.0)),
        })
        if outcome.status != Status.OK:
            return Result(s.name, outcome.status, outcome.message, metrics=metrics)
        from .search.anytime import bound_of

        bound = bound_of(outcome.cost, outcome.lower_bound)
        metrics.update({"bound": bound, "lower_bound": outcome.lower_bound or None})
        coarse = Trajectory.from_points(outcome.t, outcome.points, outcome.v)
        check = verify(s, coarse, kind="coarse",
                       world=problem.world if others is not None else None)
        if not check.ok:
            # never return an unverified path: this is a bug, reported as such
            return Result(s.name, Status.ERROR, _internal(
                f"the search's path failed verification ({check.violations[0].message})"),
                metrics=metrics)
        metrics["coarse"] = trajectory_metrics(s, coarse, others)
        trail = ({"t": metrics["search_seconds"], "cost": metrics["coarse"]["cost"],
                  "bound": bound, "expansions": metrics["expansions"]},)
        if not refine:
            return Result(s.name, Status.OK, "", coarse=coarse, metrics=metrics, progress=trail)
        return dataclasses.replace(_refine(s, coarse, metrics, watch, others), progress=trail)


def plan(
    scenario: Scenario | str | os.PathLike | Mapping,
    *,
    refine: bool = True,
    weight: float | None = None,
    stop: StopCondition | None = None,
    time_limit: float | None = UNSET,
    max_expansions: int | None = UNSET,
    progress: Callable[[dict], None] | None = None,
    cancel: Callable[[], bool] | None = UNSET,
    max_memory: int | float | str | None = UNSET,
    anytime: bool = False,
) -> Result:
    """Plan a verified 4-D trajectory for ``scenario`` (a Scenario, a file, a built-in name).

    ``weight`` overrides the scenario's W (and its dynamic weighting). When to
    stop: ``stop``, a :class:`~traj4d.options.StopCondition`, or its parts by
    name: ``time_limit`` (seconds, the whole plan: search, then refinement with
    what is left; default 60), ``max_expansions``, ``cancel`` (called now and
    then; True stops) and ``max_memory`` (bytes, or text such as ``"4G"``;
    ``"auto"``, the default: half of the machine's memory; None: no budget).
    Given both, the plan stops at the first of ``stop`` and the parts named.
    A stopped plan ends in status ``timeout``, the message saying which.
    ``anytime``: search with decreasing weights (``Planner.solve_anytime``) and
    return the best path found, ``ok`` with its bound whenever a path was found
    before the stop (the refinement gets a share of the time limit of its own). Bad
    arguments raise :class:`~traj4d.errors.ArgumentError` (a ``ValueError``).
    The returned Result is truthy only when its status is ``ok``.
    """
    # the arguments are checked before a scenario file is read
    check_flag(refine, "refine")
    if weight is not None:
        check_weight(weight)
    condition = stop_condition(stop, time_limit=time_limit, max_expansions=max_expansions,
                               cancel=cancel, max_memory=max_memory)
    check_flag(anytime, "anytime")
    return Planner(scenario).solve(refine=refine, weight=weight, stop=condition,
                                   progress=progress, anytime=anytime)


def _refine(s: Scenario, coarse: Trajectory, metrics: dict, watch: Stopwatch,
            others: MotionValidator | None = None) -> Result:
    """The refinement stage: ``ok`` only with a trajectory verified against the
    scenario's world (by the refinement) and against ``others`` (a problem's further
    validators, which the refinement does not see), here."""
    from .refine import refine as run_refine
    from .verification import verify

    left = watch.remaining()
    if left <= 0:
        return Result(s.name, Status.REFINE_FAILED,
                      "the search used the whole time limit: no time was left to refine",
                      coarse=coarse, metrics=metrics)
    t0 = time.perf_counter()
    out = run_refine(s, coarse, time_limit=None if left == float("inf") else left,
                     stopwatch=watch, others=others)
    metrics["refine_seconds"] = time.perf_counter() - t0
    for key, value in out.stats.items():
        metrics[f"refine_{key}"] = value
    if out.status is not Status.OK:
        return Result(s.name, Status.REFINE_FAILED, out.message, coarse=coarse, metrics=metrics)
    if others is not None:
        check = verify(s, out.trajectory, kind="refined", world=others)
        if not check.ok:
            return Result(s.name, Status.REFINE_FAILED, "the refined trajectory fails the"
                          f" problem's world: {check.violations[0].message}",
                          coarse=coarse, metrics=metrics)
    metrics["refined"] = trajectory_metrics(s, out.trajectory, others)
    return Result(s.name, Status.OK, out.message, coarse=coarse, refined=out.trajectory,
                  metrics=metrics)


def trajectory_metrics(s: Scenario, traj: Trajectory,
                       others: MotionValidator | None = None) -> dict[str, Any]:
    """Distance, time, cost (eq. 1), the closest approach to any obstacle and, with a
    problem's further validators ``others`` (other vehicles), the closest approach to
    them (``separation``, ``separation_obstacle``, ``separation_time``)."""
    from .geometry.clearance import clearance_metrics

    out = {**traj.metrics(s.cost.kd, s.cost.kt),
           **clearance_metrics(s.world, traj.t, traj.points, traj.v)}
    if others is not None:
        out.update(clearance_metrics(others, traj.t, traj.points, traj.v, key="separation"))
    return out


def _anytime_metrics(end) -> dict[str, Any]:
    """The metrics of an anytime search so far (``end``: its ``AnytimeEnd``)."""
    return {"coarse": _zero_metrics(), "refined": _zero_metrics(),
            "expansions": end.expansions, "search_seconds": end.search_seconds,
            "compile_seconds": end.compile_seconds, "refine_seconds": 0.0,
            "successors_pushed": end.pushed, "setup_seconds": end.setup_seconds,
            "weight": None}


def _weights(weights: Sequence[float] | None) -> tuple[float, ...] | None:
    """``anytime_weights`` checked: None, or a non-empty sequence of weights."""
    if weights is None:
        return None
    if isinstance(weights, str | bytes) or not isinstance(weights, Sequence) or not weights:
        raise ArgumentError("anytime_weights", f"must be a non-empty sequence of weights"
                                               f" (got {weights!r})")
    return tuple(check_weight(w, "anytime_weights") for w in weights)


def _share(share: float) -> float:
    """``search_share`` checked: a number in ``(0, 1]``."""
    if isinstance(share, bool) or not isinstance(share, int | float) or not 0 < share <= 1:
        raise ArgumentError("search_share", f"must be a number > 0 and <= 1 (got {share!r})")
    return float(share)


def _ticks(progress: Callable[[dict], None], weight: float | None) -> Callable[[dict], None]:
    """A fixed-weight search's reports in the anytime search's form (``event``, ``pass``)."""
    name = f"W={weight:g}" if weight is not None else "dynamic weight"

    def tick(p: dict) -> None:
        progress({"event": "tick", "pass": name, "weight": weight, **p})

    return tick


def _internal(what: str) -> str:
    return f"internal error (a bug in traj4d, please report it): {what}"


def _zero_metrics() -> dict[str, float]:
    return {"distance": 0.0, "time": 0.0, "cost": 0.0}
