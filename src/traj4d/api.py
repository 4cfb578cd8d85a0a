"""The facade: ``plan(scenario) -> Result``.

Loads the scenario when given a path or a built-in name, runs the search,
verifies the coarse path against the exact geometry before calling it ``ok``,
refines it (CasADi) when asked, and fills the metrics of RESULT-FORMAT.md.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from typing import Any

from .result import Result
from .scenario import Scenario, load_scenario
from .trajectory import Trajectory

DEFAULT_TIME_LIMIT = 60.0


def plan(
    scenario: Scenario | str | os.PathLike | Mapping,
    *,
    refine: bool = True,
    weight: float | None = None,
    time_limit: float | None = DEFAULT_TIME_LIMIT,
    max_expansions: int | None = None,
    progress: Callable[[dict], None] | None = None,
) -> Result:
    """Plan a verified 4-D trajectory for ``scenario``.

    ``weight`` overrides the scenario's W (and its dynamic weighting);
    ``time_limit`` (seconds) and ``max_expansions`` bound the search, ending in
    status ``timeout``. The returned Result is truthy only when ``status == "ok"``.
    """
    from .search.astar import SearchOptions, plan_search
    from .verification import verify

    s = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    dw = s.search.dynamic_weight
    opts = SearchOptions(
        weight=float(weight) if weight is not None else s.search.weight,
        # an explicit weight replaces the scenario's dynamic weighting too
        dynamic_weight=(dw.far, dw.near, dw.radius) if dw is not None and weight is None else None,
        time_limit=time_limit,
        max_expansions=max_expansions,
    )
    outcome = plan_search(s, opts, progress=progress)
    st = outcome.stats
    metrics: dict[str, Any] = {
        "coarse": _zero_metrics(),
        "refined": _zero_metrics(),
        "expansions": int(st.get("expansions", 0)),
        "search_seconds": float(st.get("seconds", 0.0)),
        # loading the compiled search code, or compiling it on a machine's first use
        "compile_seconds": float(st.get("compile_seconds", 0.0)),
        "refine_seconds": 0.0,
        "successors_pushed": int(st.get("pushed", 0)),
        "weight": opts.weight,
    }
    if outcome.status != "ok":
        return Result(s.name, outcome.status, outcome.message, metrics=metrics)
    coarse = Trajectory.from_points(outcome.t, outcome.points, outcome.v)
    check = verify(s, coarse, kind="coarse")
    if not check.ok:
        # never return an unverified path: this is a bug, reported as such
        first = check.violations[0].message
        return Result(
            s.name,
            "no_path",
            f"internal error: the search's path failed verification ({first})",
            metrics=metrics,
        )
    metrics["coarse"] = coarse.metrics(s.cost.kd, s.cost.kt)
    if not refine:
        return Result(s.name, "ok", "", coarse=coarse, metrics=metrics)
    return _refine(s, coarse, metrics, time_limit)


def _refine(s: Scenario, coarse: Trajectory, metrics: dict, time_limit: float | None) -> Result:
    from .refine import refine as run_refine

    t0 = time.perf_counter()
    out = run_refine(s, coarse, time_limit=time_limit)
    metrics["refine_seconds"] = time.perf_counter() - t0
    for key, value in out.stats.items():
        metrics[f"refine_{key}"] = value
    if out.status != "ok":
        return Result(s.name, "refine_failed", out.message, coarse=coarse, metrics=metrics)
    metrics["refined"] = out.trajectory.metrics(s.cost.kd, s.cost.kt)
    return Result(
        s.name, "ok", out.message, coarse=coarse, refined=out.trajectory, metrics=metrics
    )


def _zero_metrics() -> dict[str, float]:
    return {"distance": 0.0, "time": 0.0, "cost": 0.0}
