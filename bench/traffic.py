"""What 49 other vehicles cost the search, per expansion: one Traffic against none.

In one process: the built-in ``city`` scenario is planned (W = 2, unrefined); two
fleets of 49 other vehicles are made (transits, absent outside their samples, half
kept by a sphere of 120 ft and half by the aviation rule, 200 ft lateral and 50 ft
vertical): straight flights between random points of the city at random heights
and times, and a fleet in our own corridor (our route flown backwards at other
times and offsets, our route flown later, flights crossing it at other heights),
which makes the search wait and so test long steps against many vehicles. Then the
scenario is planned again with each as one :class:`~traj4d.geometry.traffic.
Traffic`, and with the corridor fleet as 49 Traffics of one vehicle each (what a
vehicle at a time costs). The table gives, medians over
``--runs`` solves each (interleaved), ``search_seconds``, expansions and the cost per expansion,
and that cost against the search without traffic. Run by hand:
``PYTHONPATH=src .venv/bin/python bench/traffic.py``.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import traj4d
from traj4d.api import Planner
from traj4d.geometry.separation import Separation
from traj4d.geometry.traffic import OtherVehicle, Traffic
from traj4d.trajectory import Trajectory
from traj4d.validity import Combined


def fleet(route: Trajectory, n: int, corridor: bool = True, seed: int = 1
          ) -> list[OtherVehicle]:
    """``n`` other vehicles (see the module docstring): around ``route`` (its
    corridor: backwards, later, across it), or not (straight flights between random
    points of the city, at random heights and times while we fly)."""
    rng = np.random.default_rng(seed)
    span = float(route.t[-1])
    lo, hi = route.points.min(axis=0), route.points.max(axis=0)
    out = []
    for i in range(n):
        kind = i % 3 if corridor else 3
        if kind == 0:  # our route backwards, arriving at our start well after we left
            shift = rng.uniform(-0.6, 0.6) * span
            offset = np.array([*rng.uniform(-300, 300, 2), rng.uniform(-40, 40)])
            traj = Trajectory(route.t[::-1].max() - route.t[::-1] + max(shift, 0.0) + 20.0,
                              route.x[::-1] + offset[0], route.y[::-1] + offset[1],
                              np.maximum(route.h[::-1] + offset[2], 10.0), route.v[::-1])
        elif kind == 1:  # our route, flown later
            shift = rng.uniform(20.0, 0.8 * span)
            traj = Trajectory(route.t + shift, route.x + rng.uniform(-100, 100), route.y,
                              route.h, route.v)
        elif kind == 3:  # a straight flight between two random points of the city
            a, b = rng.uniform(lo[:2], hi[:2], (2, 2))
            length = float(np.linalg.norm(b - a))
            k = 12
            w = np.linspace(0, 1, k)
            speed = rng.uniform(20, 50)
            traj = Trajectory(rng.uniform(-0.2, 1.0) * span + w * length / speed,
                              a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]),
                              np.full(k, rng.uniform(40, 200)), np.full(k, speed))
        else:  # a straight flight across our route at some height and time
            mid = route.position_at(np.array([rng.uniform(0.1, 0.9) * span]))[0]
            heading = np.array([1.0, -1.0]) / np.sqrt(2) * rng.choice([-1, 1])
            length = rng.uniform(1500, 4000)
            a = mid[:2] - heading * length / 2
            b = mid[:2] + heading * length / 2
            h = rng.uniform(40, 200)
            speed = rng.uniform(20, 50)
            k = 12
            w = np.linspace(0, 1, k)
            pts = np.column_stack([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]),
                                   np.full(k, h)])
            t0 = rng.uniform(0.0, span)
            traj = Trajectory(t0 + w * length / speed, pts[:, 0], pts[:, 1], pts[:, 2],
                              np.full(k, speed))
        rule = 120.0 if i % 2 else Separation(200.0, 50.0)
        out.append(OtherVehicle(f"uav{i}", traj, rule, hold_start=False, hold_end=False))
    return out


def solve(planner: Planner, problem) -> tuple[float, int, str]:
    r = planner.solve(problem=problem, refine=False, weight=2)
    return r.metrics["search_seconds"], r.metrics["expansions"], str(r.status)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--vehicles", type=int, default=49)
    args = ap.parse_args()
    s = traj4d.load_scenario("city")
    planner = Planner(s)
    route = planner.solve(refine=False, weight=2).coarse  # also loads the compiled code
    n = args.vehicles
    crossing, corridor = fleet(route, n, corridor=False), fleet(route, n)
    cases = [("no traffic", planner.problem),
             (f"{n} crossing the city, one Traffic",
              planner.problem.with_obstacles(Traffic(crossing))),
             (f"{n} in our corridor, one Traffic",
              planner.problem.with_obstacles(Traffic(corridor))),
             (f"{n} in our corridor, one Traffic each",
              planner.problem.with_obstacles(Combined(*(Traffic([v]) for v in corridor))))]
    # interleaved, so that a change in the machine's load touches every case alike
    runs: list[list[tuple[float, int, str]]] = [[] for _ in cases]
    for _ in range(args.runs):
        for k, (_, problem) in enumerate(cases):
            runs[k].append(solve(planner, problem))
    print("| case | search s | expansions | us / expansion | x no traffic | status |")
    print("|---|---|---|---|---|---|")
    base = None
    for (name, _), got in zip(cases, runs, strict=True):
        per = statistics.median(sec / max(exp, 1) for sec, exp, _ in got)
        base = base or per
        print(f"| {name} | {statistics.median(g[0] for g in got):.3f} |"
              f" {int(statistics.median(g[1] for g in got))} | {per * 1e6:.0f} |"
              f" {per / base:.2f} | {got[-1][2]} |", flush=True)


if __name__ == "__main__":
    main()
