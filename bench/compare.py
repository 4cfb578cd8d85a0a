"""Before and after in one run: the paper examples' search times of two source trees, interleaved.

Run by hand from the repository root, e.g. against the last landing::

    git worktree add /tmp/base <rev>
    .venv/bin/python bench/compare.py --base /tmp/base/src --rounds 3

Each round runs every (scenario, W) case once in a fresh process per tree, the
trees alternating, so a shared machine's slow phases fall on both alike. Every
process loads the compiled search code first (not timed) and then times
``plan_search`` ``--runs`` times; the table gives, per case, the median over all
rounds for each tree, their ratio, and whether the results (status, expansions,
cost, and the path's samples bit for bit) agree. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
CASES = [(f"paper-fig{n}", w) for n in (10, 11, 12, 13, 14) for w in (None, 1.0, 100.0)]

_CHILD = r"""
import json, sys, time
import hashlib
from traj4d.scenario import load_scenario
from traj4d.search.astar import plan_search
try:  # the search's own options, then the stop condition
    from traj4d.options import StopCondition
    from traj4d.search.astar import Weighting
    def search(s, w):
        return plan_search(s, Weighting(weight=w), stop=StopCondition(time_limit=120))
except ImportError:  # a tree from before the stop condition was one
    from traj4d.search.astar import SearchOptions
    def search(s, w):
        return plan_search(s, SearchOptions(weight=w, time_limit=120))
name, runs = sys.argv[1], int(sys.argv[3])
s = load_scenario(name)
w = s.search.weight if sys.argv[2] == "own" else float(sys.argv[2])
search(s, w)  # loads the compiled code
times = []
for _ in range(runs):
    t0 = time.perf_counter()
    out = search(s, w)
    times.append(time.perf_counter() - t0)
cost = None
if out.status == "ok":
    import numpy as np
    p = out.points
    d = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    cost = s.cost.kd * d + s.cost.kt * float(out.t[-1])
samples = hashlib.sha256(b"".join(a.tobytes() for a in (out.t, out.points, out.v))).hexdigest()
print(json.dumps({"W": w, "times": times, "status": str(out.status),
                  "expansions": out.stats["expansions"], "cost": cost, "samples": samples}))
"""


def _run(src: str, name: str, weight: float | None, runs: int) -> dict:
    env = dict(os.environ, PYTHONPATH=src, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    arg = "own" if weight is None else repr(weight)
    proc = subprocess.run([sys.executable, "-c", _CHILD, name, arg, str(runs)], env=env,
                          capture_output=True, text=True, timeout=900, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", required=True, help="the 'before' tree's src/ folder")
    ap.add_argument("--new", default=str(HERE.parent / "src"), help="the 'after' src/ folder")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--runs", type=int, default=3, help="timed searches per process")
    args = ap.parse_args()
    trees = {"before": args.base, "after": args.new}
    seen: dict[tuple, dict[str, list]] = {}
    for _ in range(args.rounds):
        for case in CASES:
            for label, src in trees.items():
                out = _run(src, *case, args.runs)
                slot = seen.setdefault(case, {"before": [], "after": []})
                slot[label].append(out)
    print("| scenario | W | before s | after s | after / before | expansions | cost | same |")
    print("|---|---|---|---|---|---|---|---|")
    done = set()
    for case in CASES:
        res = seen[case]
        w = res["after"][0]["W"]
        if (case[0], w) in done:
            continue
        done.add((case[0], w))
        tb = statistics.median(t for r in res["before"] for t in r["times"])
        ta = statistics.median(t for r in res["after"] for t in r["times"])
        b, a = res["before"][0], res["after"][0]
        keys = ("status", "expansions", "cost", "samples")  # samples: the path's bits
        same = all(b[k] == a[k] for k in keys)
        cost = f"{a['cost']:.1f}" if a["cost"] is not None else a["status"]
        print(f"| {case[0]} | {w:g} | {tb:.4g} | {ta:.4g} | {ta / tb:.2f} | "
              f"{a['expansions']:,} | {cost} | {'yes' if same else 'NO'} |", flush=True)


if __name__ == "__main__":
    main()
