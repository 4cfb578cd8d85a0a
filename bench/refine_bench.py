"""Refinement timing and cost, run by hand: ``python bench/refine_bench.py [names...]``.

For each built-in scenario (default: the five paper examples) the coarse path
comes from the search (``--weight`` overrides the file's W), then
:func:`traj4d.refine.refine` runs ``--repeat`` times. Prints one row per case:
coarse and refined cost, the ratio to the straight-line lower bound
(``--bound``, default the paper examples' 5051.2), IPOPT status, iterations,
attempts, nodes, pairs and the wall time of each refinement (median, max).
``--hand`` adds the hand-made dog-leg over the obstacles of Fig. 10.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from traj4d.refine import RefineOptions, refine
from traj4d.scenario import load_scenario
from traj4d.trajectory import Trajectory

PAPER = ("paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14")


def polyline(points, speeds) -> Trajectory:
    """A path through ``points`` with eq. 57 times."""
    return Trajectory.from_path(points, speeds)


def searched(scenario, weight: float | None, time_limit: float) -> Trajectory | None:
    from traj4d.options import StopCondition
    from traj4d.search.astar import Weighting, plan_search

    dw = scenario.search.dynamic_weight
    if weight is not None:
        weighting = Weighting(weight=weight)
    else:
        weighting = Weighting(weight=scenario.search.weight,
                              dynamic_weight=(dw.far, dw.near, dw.radius) if dw else None)
    out = plan_search(scenario, weighting, stop=StopCondition(time_limit=time_limit))
    if out.status != "ok":
        print(f"  search: {out.status} ({out.message})", file=sys.stderr)
        return None
    return Trajectory.from_points(out.t, out.points, out.v)


def run(label, scenario, coarse, repeat, bound, options) -> None:
    kd, kt = scenario.cost.kd, scenario.cost.kt
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = refine(scenario, coarse, options=options)
        times.append(time.perf_counter() - t0)
    st = out.stats
    c_ref = out.trajectory.cost(kd, kt) if out else float("nan")
    print(
        f"{label:<22} {len(coarse):>4} {coarse.cost(kd, kt):>9.1f} {c_ref:>9.1f} "
        f"{c_ref / bound:>7.4f} {out.status:<13} {st['ipopt_status'][:18]:<18} "
        f"{st['iterations']:>5} {st['attempts']:>3} {st['nodes']:>4} {st['pairs']:>5} "
        f"{statistics.median(times):>7.3f} {max(times):>7.3f}"
    )
    if not out:
        print(f"  {out.message}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=list(PAPER))
    ap.add_argument("--weight", type=float, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bound", type=float, default=5051.2)
    ap.add_argument("--search-time", type=float, default=120.0)
    ap.add_argument("--nodes", type=int, default=None)
    ap.add_argument("--hand", action="store_true")
    a = ap.parse_args(argv)
    options = RefineOptions(nodes=a.nodes)
    print(f"{'case':<22} {'n':>4} {'coarse':>9} {'refined':>9} {'ratio':>7} {'status':<13} "
          f"{'ipopt':<18} {'iter':>5} {'att':>3} {'N':>4} {'pairs':>5} {'median':>7} {'max':>7}")
    if a.hand:
        s = load_scenario("paper-fig10")
        coarse = polyline([[0, 0, 250], [3000, 100, 460], [7000, 0, 510], [10000, 0, 250]],
                          [60, 100, 100, 100])
        run("fig10 hand dog-leg", s, coarse, a.repeat, a.bound, options)
    for name in a.names:
        s = load_scenario(name)
        coarse = searched(s, a.weight, a.search_time)
        if coarse is not None:
            run(name, s, coarse, a.repeat, a.bound, options)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
