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

import os
import time
from collections.abc import Callable, Mapping
from typing import Any

from .errors import ArgumentError, InputError
from .options import (
    StopCondition,
    Stopwatch,
    check_flag,
    check_weight,
    default_max_memory,
)
from .problem import PlanningProblem
from .result import Result, Status
from .scenario import Scenario, load_scenario
from .state import State
from .trajectory import Trajectory
from .validity import MotionValidator

DEFAULT_TIME_LIMIT = 60.0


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
    ) -> Result:
        """Plan a verified trajectory (see :func:`plan` for the arguments).

        ``problem``: a problem derived from this planner's (``planner.problem
        .with_obstacles(...)``, ``.with_start(...)``), solved on the same set-up;
        ``start``: this planner's problem (or ``problem``) from another start
        state, e.g. ``result.refined.state_at(40.0)`` to replan mid-flight."""
        from .search.session import Weighting

        refine = check_flag(refine, "refine")
        problem = self.problem if problem is None else problem
        if not isinstance(problem, PlanningProblem) or problem.shared is not self.problem.shared:
            raise ArgumentError("problem", "must be derived from this planner's problem"
                                           " (planner.problem.with_start(...) or"
                                           " .with_obstacles(...))")
        if start is not None:
            problem = problem.with_start(start)
        weight = None if weight is None else check_weight(weight)
        condition = stop_condition(stop, time_limit=time_limit, max_expansions=max_expansions,
                                   cancel=cancel, max_memory=max_memory)
        s = self.scenario
        dw = s.search.dynamic_weight
        weighting = Weighting(
            weight=weight if weight is not None else s.search.weight,
            # an explicit weight replaces the scenario's dynamic weighting too
            dynamic_weight=(dw.far, dw.near, dw.radius) if dw is not None and weight is None
            else None,
        )
        watch = condition.start()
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
        coarse = Trajectory.from_points(outcome.t, outcome.points, outcome.v)
        check = verify(s, coarse, kind="coarse",
                       world=problem.world if others is not None else None)
        if not check.ok:
            # never return an unverified path: this is a bug, reported as such
            return Result(s.name, Status.ERROR, _internal(
                f"the search's path failed verification ({check.violations[0].message})"),
                metrics=metrics)
        metrics["coarse"] = trajectory_metrics(s, coarse, others)
        if not refine:
            return Result(s.name, Status.OK, "", coarse=coarse, metrics=metrics)
        return _refine(s, coarse, metrics, watch, others)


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
) -> Result:
    """Plan a verified 4-D trajectory for ``scenario`` (a Scenario, a file, a built-in name).

    ``weight`` overrides the scenario's W (and its dynamic weighting). When to
    stop: ``stop``, a :class:`~traj4d.options.StopCondition`, or its parts by
    name: ``time_limit`` (seconds, the whole plan: search, then refinement with
    what is left; default 60), ``max_expansions``, ``cancel`` (called now and
    then; True stops) and ``max_memory`` (bytes, or text such as ``"4G"``;
    ``"auto"``, the default: half of the machine's memory; None: no budget).
    Given both, the plan stops at the first of ``stop`` and the parts named.
    A stopped plan ends in status ``timeout``, the message saying which. Bad
    arguments raise :class:`~traj4d.errors.ArgumentError` (a ``ValueError``).
    The returned Result is truthy only when its status is ``ok``.
    """
    # the arguments are checked before a scenario file is read
    check_flag(refine, "refine")
    if weight is not None:
        check_weight(weight)
    condition = stop_condition(stop, time_limit=time_limit, max_expansions=max_expansions,
                               cancel=cancel, max_memory=max_memory)
    return Planner(scenario).solve(refine=refine, weight=weight, stop=condition,
                                   progress=progress)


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
                     stopwatch=watch)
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


def _internal(what: str) -> str:
    return f"internal error (a bug in traj4d, please report it): {what}"


def _zero_metrics() -> dict[str, float]:
    return {"distance": 0.0, "time": 0.0, "cost": 0.0}
