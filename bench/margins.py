"""Safety margins on the paper examples: clearance and seconds with margin 0 and 100, side by side.

Run by hand from the repository root::

    .venv/bin/python bench/margins.py --rounds 3

Each (scenario, margin) case runs in a fresh process per round, the cases
interleaved, so a shared machine's slow phases fall on all alike. Every process
loads the compiled search code first (not timed), times ``--repeat`` searches of
fresh copies of the scenario (the search seconds are their median: a search of
15 ms timed once is mostly the machine's noise), then plans once with refinement
and reports the refine seconds, the coarse and refined clearance (with
the obstacle) and how long measuring both clearances took (``clearance s``, a
share of the whole plan in ``clearance %``). The table gives medians over the
rounds and, per scenario, the search-time ratio of margin 100 to margin 0, in
total and per expansion (a margin makes some searches expand more states: the
detours are longer).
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
CASES = [(f"paper-fig{n}", m) for n in (10, 11, 12, 13, 14) for m in (0.0, 100.0)]

_CHILD = r"""
import json, sys, time
from pathlib import Path
import yaml
import traj4d
from traj4d.api import trajectory_metrics
name, margin, repeat = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
src = Path(traj4d.__file__).parent / "scenarios" / f"{name}.yaml"
doc = yaml.safe_load(src.read_text())
doc["safety"] = {"margin": margin}
traj4d.plan(traj4d.load_scenario(doc), refine=False)  # loads the compiled search code
searches = []
for _ in range(repeat):
    r = traj4d.plan(traj4d.load_scenario(doc), refine=False, time_limit=300)
    searches.append(r.metrics["search_seconds"])
s = traj4d.load_scenario(doc)
t0 = time.perf_counter()
r = traj4d.plan(s, time_limit=300)
total = time.perf_counter() - t0
t1 = time.perf_counter()
for traj in (r.coarse, r.refined):
    if not traj.is_empty:
        trajectory_metrics(s, traj)
clearance_s = time.perf_counter() - t1
m = r.metrics
searches.sort()
print(json.dumps({"status": str(r.status), "search": searches[len(searches) // 2],
                  "expansions": m["expansions"],
                  "refine": m.get("refine_seconds", 0.0), "total": total,
                  "clearance_s": clearance_s,
                  "coarse": m["coarse"].get("clearance"), "refined": m["refined"].get("clearance"),
                  "obstacle": m["refined"].get("clearance_obstacle")
                  or m["coarse"].get("clearance_obstacle")}))
"""


def _run(name: str, margin: float, repeat: int) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _CHILD, name, str(margin), str(repeat)],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5, help="timed searches per process")
    args = ap.parse_args()
    runs: dict[tuple[str, float], list[dict]] = {c: [] for c in CASES}
    for _ in range(args.rounds):
        for case in CASES:
            runs[case].append(_run(*case, args.repeat))
    med = {c: {k: statistics.median(r[k] for r in rs) for k in
               ("search", "refine", "total", "clearance_s", "expansions")}
           for c, rs in runs.items()}
    print("| scenario | margin | status | search s | expansions | refine s | coarse clearance |"
          " refined clearance | closest obstacle | clearance s | clearance % | search x |"
          " per expansion x |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, margin), rs in runs.items():
        m, last = med[(name, margin)], rs[-1]
        zero = med[(name, 0.0)]
        ratio = m["search"] / zero["search"]
        per = ratio / (m["expansions"] / max(zero["expansions"], 1))
        share = 100 * m["clearance_s"] / m["total"]
        print(f"| {name} | {margin:g} | {last['status']} | {m['search']:.3f} |"
              f" {int(m['expansions']):,} | {m['refine']:.2f}"
              f" | {last['coarse']:.2f} | {last['refined']:.2f} | {last['obstacle']} |"
              f" {m['clearance_s']:.3f} | {share:.1f} | {ratio:.2f} | {per:.2f} |")


if __name__ == "__main__":
    main()
