"""What replanning costs: a first solve's set-up against a second solve's from a new start.

For each case, one process plans the scenario (its set-up: the grid, the
successor generator and its static cache, the heuristic and, at W = 1, the
relaxed bound), then plans again from the state of its own trajectory at
``--at`` seconds on the same Planner, whose problem shares that set-up. The
table gives each search's ``setup_seconds`` (everything before the loop: the
shared set-up where it is built, the start's placement and first steps, the
proofs, the bounds) and ``search_seconds``, medians over ``--runs`` processes.
Run by hand: ``.venv/bin/python bench/replan.py``.

This benchmark keeps its own loop rather than the batch machinery's
(bench/through_batch.py): what it measures is a second solve on the Planner of a
first, from a state of the first's trajectory, and how much of the first's set-up it
shares; a batch run is one plan (or flight) of a scenario, whose metrics are its own
solve's. A flight's replans, which do share a Planner, are measured through the
batch by bench/fly.py (their latencies, from the flight documents).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

CASES = [("paper-fig12", 100.0), ("paper-fig12", 1.0), ("paper-fig10", 100.0),
         ("paper-fig10", 1.0), ("paper-fig14", 1.0)]

_CHILD = r"""
import json, sys
import traj4d
name, w, at = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
traj4d.plan("paper-fig10", weight=100, refine=False)  # the compiled code, loaded
planner = traj4d.Planner(name)
first = planner.solve(weight=w, refine=False)
state = first.coarse.state_at(min(at, float(first.coarse.t[-1]) / 2))
second = planner.solve(weight=w, start=state, refine=False)
print(json.dumps({"first": [first.metrics["search_seconds"], first.metrics["setup_seconds"]],
                  "second": [second.metrics["search_seconds"],
                             second.metrics["setup_seconds"]],
                  "status": [str(first.status), str(second.status)]}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--at", type=float, default=40.0)
    args = ap.parse_args()
    env = dict(os.environ, PYTHONPATH=str(SRC), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    print("| scenario | W | first: set-up s | first: search s | second: set-up s |"
          " second: search s | second set-up / first | statuses |")
    print("|---|---|---|---|---|---|---|---|")
    for name, w in CASES:
        rows = []
        for _ in range(args.runs):
            proc = subprocess.run([sys.executable, "-c", _CHILD, name, repr(w), repr(args.at)],
                                  env=env, capture_output=True, text=True, check=True,
                                  timeout=900)
            rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        med = {k: [statistics.median(r[k][i] for r in rows) for i in range(2)]
               for k in ("first", "second")}
        ratio = med["second"][1] / med["first"][1]
        print(f"| {name} | {w:g} | {med['first'][1]:.4f} | {med['first'][0]:.4f} |"
              f" {med['second'][1]:.4f} | {med['second'][0]:.4f} | {ratio:.3f} |"
              f" {'/'.join(rows[0]['status'])} |", flush=True)


if __name__ == "__main__":
    main()
