"""Benchmark: the paper's five examples at the scenario's W, W = 1 and W = 100.

Run by hand (``make bench`` or ``.venv/bin/python bench/paper.py``); prints a
table. Search seconds are the median of 5 runs on one core, wall time around
``plan_search``; ``load_s`` is the part of the first run that loaded the
compiled search code (once per process; the first run on a machine compiles
it, about 10 s). The paper's times are from a 2000-era workstation (section
VII). Pass ``--refine`` to add the smoothing stage's columns, ``--runs N`` to
change the repeat count.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import traj4d  # noqa: E402
from traj4d.options import StopCondition
from traj4d.scenario import load_scenario  # noqa: E402
from traj4d.search.astar import Weighting, plan_search  # noqa: E402

PAPER_SECONDS = {"paper-fig10": 21.824, "paper-fig11": 22.0, "paper-fig12": 167.0}
LOWER_BOUND_COST = 5051.2  # straight line at the fastest profile, fig10-12


def run(name: str, weight: float, runs: int, refine: bool) -> dict:
    s = load_scenario(name)
    times = []
    out = None
    load = 0.0
    for _ in range(runs):
        t0 = time.perf_counter()
        out = plan_search(s, Weighting(weight=weight), stop=StopCondition(time_limit=120))
        times.append(time.perf_counter() - t0)
        load += out.stats.get("compile_seconds", 0.0)
    row = {
        "name": name,
        "W": weight,
        "status": out.status,
        "seconds": statistics.median(times),
        "expansions": out.stats["expansions"],
        "pushed": out.stats["pushed"],
        "load_s": load,  # loading the compiled code, once per process (in the first run)
    }
    if out.status == "ok":
        r = traj4d.plan(s, weight=weight, refine=refine, time_limit=120)
        m = r.metrics
        row.update(flight=m["coarse"]["time"], distance=m["coarse"]["distance"],
                   cost=m["coarse"]["cost"])
        if refine and not r.refined.is_empty:
            row.update(refine_s=m["refine_seconds"], r_flight=m["refined"]["time"],
                       r_distance=m["refined"]["distance"], r_cost=m["refined"]["cost"],
                       saving=m["coarse"]["cost"] - m["refined"]["cost"],
                       total_s=row["seconds"] + m["refine_seconds"],
                       ipopt=m.get("refine_ipopt_status"))
            if name in PAPER_SECONDS:
                row["vs_bound"] = m["refined"]["cost"] / LOWER_BOUND_COST
        row["final"] = r.status
    paper = PAPER_SECONDS.get(name)
    row["paper_s"] = paper
    row["speedup"] = paper / row["seconds"] if paper else None
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--refine", action="store_true")
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args()
    names = args.only or [f"paper-fig{n}" for n in (10, 11, 12, 13, 14)]
    cols = ["name", "W", "status", "seconds", "load_s", "expansions", "pushed", "flight",
            "distance", "cost", "paper_s", "speedup"]
    if args.refine:
        cols += ["final", "refine_s", "total_s", "r_flight", "r_distance", "r_cost", "saving",
                 "vs_bound", "ipopt"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for name in names:
        own = load_scenario(name).search.weight
        for w in dict.fromkeys([own, 1.0, 100.0]):
            row = run(name, w, args.runs, args.refine)
            cells = []
            for c in cols:
                v = row.get(c)
                if v is None:
                    cells.append("")
                elif isinstance(v, float):
                    exact = c in ("seconds", "load_s", "refine_s", "total_s", "vs_bound")
                    cells.append(f"{v:.4g}" if exact else f"{v:.1f}")
                else:
                    cells.append(str(v))
            print("| " + " | ".join(cells) + " |", flush=True)
    if args.refine:
        print(f"\nstraight-line lower bound on fig10-12: cost {LOWER_BOUND_COST}")


if __name__ == "__main__":
    main()
