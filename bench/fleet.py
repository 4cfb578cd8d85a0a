"""Fleets over the city: 10 to 100 vehicles in crossing flows, planned with separation.

Run by hand from the repository root, e.g.::

    .venv/bin/python bench/fleet.py                       # 10, 25, 50, 100 vehicles, unrefined
    .venv/bin/python bench/fleet.py --sizes 10 25 --refine
    .venv/bin/python bench/fleet.py --sizes 50 --seed 3 --json /tmp/fleet.json

Each case draws a fleet over the built-in ``city`` from ``--seed``: every vehicle
takes off from a street intersection on one edge of the city (no two from the
same one) and flies to an intersection on another edge (no two to the same
one), at least ``MIN_TRIP`` ft away, at 50 ft, departing at a whole second within
``SPREAD`` s; the separation is 100 ft lateral and 50 ft vertical. As in
scripts/make_fleet.py, a drawn trip is kept only when the coarse search solves
it alone within ``REACH_EXPANSIONS`` expansions (a few trips to intersections
among the towers take it hundreds of thousands; the table counts the trips
redrawn), so that what is measured is the deconfliction.

Each case is drawn here (the vehicles' trajectories alone, each planned with no
other traffic, are the drawing's check) and written as a fleet file in a folder
beside the database (``--db``, else a temporary folder's, kept for ``traj4d
report``); the fleets are planned through the batch machinery
(bench/through_batch.py: a spec of task ``fleet``, ``plan_fleet`` with its default
time limit per vehicle, on ``--workers`` worker processes, by default none (in
this process), warmed first so that loading the compiled search code is not timed). The worker times
``plan_fleet`` (its wall ``seconds``), writes the fleet's file (the exact table of
pairs) and verifies it read back, timed (``verify_seconds``: the reading back and
``verify_fleet``, no longer the writing), and the table is read back from the
database: its ``runs`` table's columns and the fleet documents. "process wall s" is
the drawing's seconds here and the run's in the worker (load, plan, write, verify).
The per-vehicle timeline (which vehicles failed the first round, the slowest) is
the worker's and no longer in ``--json``.

The table gives the vehicles planned, the rounds, the pairs
in the air together, the pairwise losses of separation (0 by construction), the
verification's verdict, the fleet's total cost against the same vehicles'
costs alone (the price of deconfliction) and, for the trajectories alone, the
pairs that would lose separation: what the fleet planner prevents. With
``--refine`` both the fleet and the vehicles alone are refined (a refinement
takes seconds per vehicle in the city; by default everything is coarse).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "scripts"))
from make_fleet import (  # noqa: E402  (the built-in fleet's drawing and its search check)
    BLOCKS,
    REACH_EXPANSIONS,
    Draw,
    fleet_document,
    intersection,
    trip_vehicle,
)
from through_batch import (  # noqa: E402
    add_arguments,
    database_path,
    recorded,
    run,
    say_where,
    write_spec,
)

SIZES = [10, 25, 50, 100]
SPREAD = 120.0  # s: departures within
MIN_TRIP = 3000.0  # ft
SEED = 1
TARGET = (50, 60.0)  # vehicles planned and verified within seconds


def edges() -> list[list[tuple[float, float]]]:
    """The intersections along each edge of the city: south, east, north, west."""
    n = BLOCKS
    return [[intersection(i, 0) for i in range(n + 1)],
            [intersection(n, j) for j in range(n + 1)],
            [intersection(i, n) for i in range(n + 1)],
            [intersection(0, j) for j in range(n + 1)]]


def draw_trip(d: Draw, starts: set, goals: set) -> tuple[tuple[float, float], float,
                                                          tuple[float, float]]:
    """A start on one edge and a goal on another, neither used yet, and a departure."""
    sides = edges()
    while True:
        a = d.index(0, 3)
        b = (a + d.index(1, 3)) % 4
        start = sides[a][d.index(0, BLOCKS)]
        goal = sides[b][d.index(0, BLOCKS)]
        if start in starts or goal in goals or math.dist(start, goal) < MIN_TRIP:
            continue
        return start, float(round(d.u(0.0, SPREAD))), goal


def draw_case(n: int, seed: int, refine: bool) -> tuple[dict, dict]:
    """One case's fleet file mapping, drawn here, and what the table shows of the same
    vehicles alone (see the module docstring)."""
    from traj4d.api import Planner
    from traj4d.fleet import load_fleet
    from traj4d.geometry.traffic import Separation, pairwise_approaches
    from traj4d.result import Status

    out: dict = {"n": n, "refine": refine}
    d = Draw(seed * 1000 + n)
    kept: list[dict] = []
    alone = []
    redrawn = 0
    starts: set = set()
    goals: set = set()
    t0 = time.perf_counter()
    while len(kept) < n:  # draw a batch, keep the trips solved alone
        batch = []
        for _ in range(n - len(kept)):
            start, t, goal = draw_trip(d, starts, goals)
            starts.add(start)
            goals.add(goal)
            batch.append(trip_vehicle(f"v{len(kept) + len(batch) + 1:03d}", start, t, goal))
        cand = load_fleet(fleet_document(batch, "candidates"), source="<candidates>")
        for veh, entry in zip(cand.vehicles, batch, strict=True):
            r = Planner(veh.scenario).solve(refine=False, time_limit=None,
                                            max_expansions=REACH_EXPANSIONS)
            if r.status is Status.OK:
                entry["name"] = f"v{len(kept) + 1:03d}"
                kept.append(entry)
                alone.append((veh, r))
            else:
                redrawn += 1
                starts.discard((entry["start"]["x"], entry["start"]["y"]))
                goals.discard((entry["goal"]["x"], entry["goal"]["y"]))
    if refine:
        alone = [(veh, Planner(veh.scenario).solve(refine=True)) for veh, _ in alone]
    out.update(redrawn=redrawn, alone_seconds=time.perf_counter() - t0)
    separation = Separation(lateral=100.0, vertical=50.0)
    alone_trajs = [r.best for _, r in alone]
    out["alone_losses"] = sum(ap.lost for _, _, ap in pairwise_approaches(
        alone_trajs, separation, hold_start=False, hold_end=False))
    out["alone_cost"] = sum(_cost(r) for _, r in alone)
    return fleet_document(kept, f"crossing-{n}"), out


def _cost(r) -> float:
    kind = "refined" if r.best is r.refined and not r.refined.is_empty else "coarse"
    return float(r.metrics[kind]["cost"])


def fleet_row(out: dict, run: dict) -> dict:
    """A case's row: what :func:`draw_case` measured and its recorded run (the ``runs``
    table's columns and the fleet document)."""
    from traj4d.batch.database import best_cost

    out = dict(out, status=run["status"], wall=out["draw_seconds"] + run["wall_seconds"])
    doc = run["document"]
    if doc is None:  # the run failed before planning: its message says why
        return dict(out, error=run["message"] or "")
    results = {v["name"]: v["result"] for v in doc["vehicles"]}
    planned = {name for name, r in results.items() if r["status"] in ("ok", "refine_failed")}
    out.update(seconds=run["seconds"], planned=run["planned"], rounds=run["rounds"],
               pairs=run["pairs"], min_ratio=run["least_separation_ratio"],
               losses=sum(p["loss_of_separation"] for p in doc["pairs"]),
               verified=run["verdict"] == 1, verify_seconds=run["verify_seconds"],
               problems=(run["violations"] or "").split("; ")[:3] if run["verdict"] != 1 else [],
               cost=sum(best_cost("plan", results[name]) for name in planned),
               refine_failed=sum(r["status"] == "refine_failed" for r in results.values()),
               failed={name: f"{r['status']}: {r['message']}" for name, r in results.items()
                       if name not in planned})
    return out


def _f(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def table(rows: list[dict]) -> str:
    head = ("| vehicles | refined | plan s | planned | rounds | pairs together | losses | "
            "verified (s) | cost fleet / alone | alone: pairs losing separation | "
            "trips redrawn | process wall s |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        if "planned" not in r:
            lines.append(f"| {r['n']} | {'yes' if r['refine'] else 'no'} | {r['status']} "
                         f"{r.get('error', '')} |" + " |" * 9)
            continue
        ratio = r["cost"] / r["alone_cost"] if r["alone_cost"] else None
        lines.append(
            f"| {r['n']} | {'yes' if r['refine'] else 'no'} | {r['seconds']:.1f} | "
            f"{r['planned']}/{r['n']} | {r['rounds']} | {r['pairs']} | {r['losses']} | "
            f"{'yes' if r['verified'] else 'NO'} ({r['verify_seconds']:.1f}) | "
            f"{_f(ratio, '.3f')} | {r['alone_losses']} | {r['redrawn']} | {r['wall']:.0f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=SIZES, help="vehicles per case")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--refine", action="store_true", help="refine the fleet and the vehicles"
                                                          " alone (seconds per vehicle)")
    ap.add_argument("--json", help="write every measurement to this file")
    add_arguments(ap, unperturbed="planning times", beside="the fleet files")
    args = ap.parse_args()
    from traj4d.fleet.plan import VEHICLE_TIME_LIMIT

    db = database_path(args.db, "fleet")
    kind = "refined" if args.refine else "coarse"
    folder = db.parent / f"fleets-{args.seed}-{kind}"
    folder.mkdir(parents=True, exist_ok=True)
    drawn: dict[int, dict] = {}
    for n in args.sizes:
        t0 = time.perf_counter()
        doc, out = draw_case(n, args.seed, args.refine)
        out["draw_seconds"] = time.perf_counter() - t0
        (folder / f"crossing-{n}.json").write_text(json.dumps(doc))
        print(f"  drawn: {json.dumps(out)}", file=sys.stderr, flush=True)
        drawn[n] = out
    spec = write_spec(db.parent, f"fleet-{args.seed}-{kind}", {
        "scenarios": [f"{folder.name}/crossing-{n}.json" for n in args.sizes],
        "settings": {"refine": [args.refine], "time_limit": [VEHICLE_TIME_LIMIT]},
        "task": "fleet"})
    summary = run(spec, db, workers=args.workers, show_progress=args.progress,
                                warm=True)
    say_where(db, summary)
    runs = {r["scenario"]: r for r in recorded(db, spec)}
    rows = [fleet_row(drawn[n], runs[f"{folder.name}/crossing-{n}.json"]) for n in args.sizes]
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    n_target, s_target = TARGET
    print(f"\nseed {args.seed}, separation 100 ft / 50 ft, departures within {SPREAD:g} s, "
          f"{'refined' if args.refine else 'unrefined'}; target: {n_target} vehicles planned "
          f"and verified within {s_target:g} s\n")
    print(table(rows))
    print(f"\ndatabase: {db}")


if __name__ == "__main__":
    main()
