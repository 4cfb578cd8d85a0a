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

Each case runs in a fresh process (the compiled search code loaded from the
tree's cache, warmed first): the vehicles' trajectories alone (each planned with
no other traffic), then ``plan_fleet`` timed (its wall ``seconds``), then
``fleet_to_json`` (the exact table of pairs) and ``verify_fleet`` on the result
read back, timed. The table gives the vehicles planned, the rounds, the pairs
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
import os
import subprocess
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


def run_case(n: int, seed: int, refine: bool) -> dict:
    """One case, in this process: what the table shows (see the module docstring)."""
    from traj4d.api import Planner
    from traj4d.fleet import fleet_to_json, load_fleet, plan_fleet, verify_fleet
    from traj4d.fleet.record import fleet_from_json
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

    t0 = time.perf_counter()
    fleet = load_fleet(fleet_document(kept, f"crossing-{n}"), source=f"<crossing-{n}>")
    out["setup_seconds"] = time.perf_counter() - t0
    timeline: list[tuple[str, str, float]] = []  # (vehicle, status, seconds) in both rounds
    last = [time.perf_counter()]

    def progress(name: str, r) -> None:
        now = time.perf_counter()
        timeline.append((name, r.status.value, now - last[0]))
        last[0] = now

    result = plan_fleet(fleet, refine=refine, progress=progress)
    first_round = timeline[:n]
    out["round1_failed"] = [f"{name}: {status} ({s:.1f} s)" for name, status, s in first_round
                            if status not in ("ok", "refine_failed")]
    out["slowest"] = [f"{name}: {status} ({s:.1f} s)" for name, status, s in
                      sorted(timeline, key=lambda e: -e[2])[:3]]
    out.update(seconds=result.seconds, planned=len(result.planned), rounds=result.rounds,
               status=result.status.value)
    out["failed"] = {name: f"{r.status.value}: {r.message}" for name, r in result.results.items()
                     if name not in result.planned}
    out["cost"] = sum(_cost(r) for r in result.results.values()
                      if r.status in (Status.OK, Status.REFINE_FAILED))
    out["refine_failed"] = sum(r.status is Status.REFINE_FAILED
                               for r in result.results.values())
    t0 = time.perf_counter()
    doc = json.loads(json.dumps(fleet_to_json(result)))
    out["pairs"] = len(doc["pairs"])
    out["losses"] = sum(p["loss_of_separation"] for p in doc["pairs"])
    out["min_ratio"] = min((p["ratio"] for p in doc["pairs"]), default=None)
    problems = verify_fleet(fleet, fleet_from_json(doc))
    out["verify_seconds"] = time.perf_counter() - t0
    out["verified"] = not problems
    out["problems"] = problems[:3]
    return out


def _cost(r) -> float:
    kind = "refined" if r.best is r.refined and not r.refined.is_empty else "coarse"
    return float(r.metrics[kind]["cost"])


def run_child(n: int, seed: int, refine: bool) -> dict:
    """The case in a fresh process; its JSON line, or a crash's status."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(n), "--seed", str(seed)]
    if refine:
        cmd.append("--refine")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    lines = proc.stdout.strip().splitlines()
    if proc.returncode == 0 and lines:
        out = json.loads(lines[-1])
    else:
        err = proc.stderr.strip().splitlines()
        out = {"n": n, "refine": refine, "status": f"crashed ({proc.returncode})",
               "error": err[-1] if err else ""}
    out["wall"] = time.perf_counter() - t0
    return out


def warm() -> None:
    """Fill the tree's on-disk cache of compiled search code (a first compile is not
    what is measured): one tiny plan of paper-fig10."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    code = "import traj4d\ntraj4d.plan('paper-fig10', refine=False, max_expansions=50)"
    subprocess.run([sys.executable, "-c", code], env=env, check=True)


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
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(run_case(args.child, args.seed, args.refine)))
        return
    warm()
    rows = []
    for n in args.sizes:
        row = run_child(n, args.seed, args.refine)
        print(f"  {json.dumps(row)}", file=sys.stderr, flush=True)
        rows.append(row)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    n_target, s_target = TARGET
    print(f"\nseed {args.seed}, separation 100 ft / 50 ft, departures within {SPREAD:g} s, "
          f"{'refined' if args.refine else 'unrefined'}; target: {n_target} vehicles planned "
          f"and verified within {s_target:g} s\n")
    print(table(rows))


if __name__ == "__main__":
    main()
