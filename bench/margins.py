"""Safety margins on the paper examples: clearance and seconds with margin 0 and 100, side by side.

Run by hand from the repository root::

    .venv/bin/python bench/margins.py --rounds 3

Each scenario runs in a fresh process per round, the scenarios interleaved. A
process loads the compiled search code first (not timed), then times
``--repeat`` searches at margin 0 and at margin 100, alternating, each on a fresh
copy of the scenario: the two margins share the process, so its own speed (on
a shared virtual machine one process can run a third slower than the next, all
its life) falls on both alike, and the ratio is taken within the process (its
two medians), then its median over the rounds. Last, one plan with refinement
per margin gives the refine seconds, the coarse and refined clearance (with the
obstacle) and how long measuring both clearances took (``clearance s``, a share
of that whole plan in ``clearance %``). The table gives medians over the rounds
and, per scenario, the search-time ratio of margin 100 to margin 0, in total and
per expansion (a margin makes some searches expand more states: the detours are
longer).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

SCENARIOS = [f"paper-fig{n}" for n in (10, 11, 12, 13, 14)]
MARGINS = (0.0, 100.0)

_CHILD = r"""
import json, statistics, sys, time
from pathlib import Path
import yaml
import traj4d
from traj4d.api import trajectory_metrics
name, repeat = sys.argv[1], int(sys.argv[2])
margins = [float(m) for m in sys.argv[3:]]
src = Path(traj4d.__file__).parent / "scenarios" / f"{name}.yaml"
docs = {}
for margin in margins:
    doc = yaml.safe_load(src.read_text())
    doc["safety"] = {"margin": margin}
    docs[margin] = doc
    traj4d.plan(traj4d.load_scenario(doc), refine=False)  # loads the compiled code
searches = {m: [] for m in margins}
for _ in range(repeat):
    for margin in margins:
        r = traj4d.plan(traj4d.load_scenario(docs[margin]), refine=False, time_limit=300)
        searches[margin].append(r.metrics["search_seconds"])
out = {}
for margin in margins:
    s = traj4d.load_scenario(docs[margin])
    t0 = time.perf_counter()
    r = traj4d.plan(s, time_limit=300)
    total = time.perf_counter() - t0
    t1 = time.perf_counter()
    for traj in (r.coarse, r.refined):
        if not traj.is_empty:
            trajectory_metrics(s, traj)
    clearance_s = time.perf_counter() - t1
    m = r.metrics
    out[str(margin)] = {
        "status": str(r.status), "search": statistics.median(searches[margin]),
        "expansions": m["expansions"], "refine": m.get("refine_seconds", 0.0),
        "total": total, "clearance_s": clearance_s,
        "coarse": m["coarse"].get("clearance"), "refined": m["refined"].get("clearance"),
        "obstacle": m["refined"].get("clearance_obstacle")
        or m["coarse"].get("clearance_obstacle")}
print(json.dumps(out))
"""


def _run(name: str, repeat: int) -> dict[float, dict]:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _CHILD, name, str(repeat),
                          *(str(m) for m in MARGINS)],
                         env=env, capture_output=True, text=True, check=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    return {float(k): v for k, v in got.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="fresh processes per scenario")
    ap.add_argument("--repeat", type=int, default=5,
                    help="timed searches per margin and process")
    args = ap.parse_args()
    runs: dict[str, list[dict[float, dict]]] = {name: [] for name in SCENARIOS}
    for _ in range(args.rounds):
        for name in SCENARIOS:
            runs[name].append(_run(name, args.repeat))
    print("| scenario | margin | status | search s | expansions | refine s | coarse clearance |"
          " refined clearance | closest obstacle | clearance s | clearance % | search x |"
          " per expansion x |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, rounds in runs.items():
        for margin in MARGINS:
            rs = [r[margin] for r in rounds]
            med = {k: statistics.median(r[k] for r in rs) for k in
                   ("search", "refine", "total", "clearance_s", "expansions")}
            ratio = statistics.median(r[margin]["search"] / r[MARGINS[0]]["search"]
                                      for r in rounds)
            zero_exp = statistics.median(r[MARGINS[0]]["expansions"] for r in rounds)
            per = ratio / (med["expansions"] / max(zero_exp, 1))
            share = 100 * med["clearance_s"] / med["total"]
            last = rs[-1]
            print(f"| {name} | {margin:g} | {last['status']} | {med['search']:.4f} |"
                  f" {int(med['expansions']):,} | {med['refine']:.2f}"
                  f" | {last['coarse']:.2f} | {last['refined']:.2f} | {last['obstacle']} |"
                  f" {med['clearance_s']:.3f} | {share:.1f} | {ratio:.2f} | {per:.2f} |")


if __name__ == "__main__":
    main()
