"""Computation time against optimality: the anytime search beside the fixed weights.

Run by hand from the repository root, e.g.::

    .venv/bin/python bench/anytime.py --cases paper-fig10 --runs 1
    .venv/bin/python bench/anytime.py --runs 3 --json /tmp/anytime.json
    .venv/bin/python scripts/anytime_figure.py /tmp/anytime.json   # docs/figures/anytime.png

The cases are the paper's five examples, the 120^3 worlds of bench/scale.py
(``120/6``: fig10's obstacles, ``120/1000``: 1,000 random ones, made by its
generator) and the built-in ``city`` (2,506 buildings). For every case and run
the searches alternate, each in a fresh process: ``traj4d.plan(refine=False)``
at the fixed weights W = 100, 10, 3, 1.5 and 1 (its ``search_seconds``, cost,
proven bound ε and status), then ``Planner.solve_anytime(refine=False)`` (its
whole trace: the seconds, cost and bound of every improvement, and the bound
its progress reports show within a pass, about once a second). Each process
first plans a small world (fig10 on a 16^3 grid) every way, so that loading the
compiled code is not what is timed, and is held under an address-space limit
(``--max-memory-gb``, RLIMIT_AS) with a memory budget of 3/4 of it given to the
plan, so that a search that would blow up ends as "over memory".

The first table answers the question the paper leaves open (how much time
buys how much optimality), against these targets:

- the anytime search's first path within 1.5x the time of the search at W = 100;
- its bound at most 1.05 within 50 % of the time of the search at W = 1;
- its bound 1 (no trajectory of the grid is cheaper) within 1.3x that time;
- its final cost equal to the cost at W = 1 (or cheaper: its last pass keeps
  every arrival, where W = 1 keeps one per grid point and time, eq. 59).

Times are medians over ``--runs``; the second table gives the fixed weights'
(seconds, cost, bound). ``--json`` writes every measurement.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from scale import CITY, world_file  # noqa: E402  (the 120^3 worlds' generator)

PAPER = [f"paper-fig{n}" for n in (10, 11, 12, 13, 14)]
CASES = [*PAPER, "120/6", "120/1000", "city"]
WEIGHTS = (100.0, 10.0, 3.0, 1.5, 1.0)
#: the targets of the first table
FIRST_PATH_RATIO = 1.5  # x the W = 100 time
NEAR_BOUND, NEAR_RATIO = 1.05, 0.5  # bound <= 1.05 within 50 % of the W = 1 time
OPTIMAL_RATIO = 1.3  # bound 1 within 1.3x the W = 1 time
#: of the address-space limit, the share given to the plan as its memory budget
#: (the resident set stays well below the address space numba and NumPy reserve)
BUDGET_SHARE = 0.75
#: relative difference under which two costs are the same (sums of float steps)
SAME_COST = 1e-9

_CHILD = r"""
import json, math, sys, time
def vmhwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
def over(message):
    return "memory limit" in (message or "")
out = {"status": "?"}
trace = []
try:
    import traj4d
    from traj4d.api import Planner
    from traj4d.scenario import load_scenario
    path, mode, limit, budget, warm = sys.argv[1:6]
    limit, budget = float(limit), int(budget)
    for w in (100.0, 1.0):  # load the compiled code: every pass, on a small world
        traj4d.plan(warm, refine=False, weight=w)
    list(Planner(warm).solve_anytime(time_limit=60))
    s = load_scenario(path)
    if mode == "anytime":
        out["trace"] = trace
        ticks = out["ticks"] = []
        def tick(p):  # the live lower bound, reported about once a second within a pass
            if p.get("event") == "tick":
                ticks.append({"t": p["elapsed"], "bound": p["bound"],
                              "lower_bound": p["lower_bound"], "pass": p["pass"]})
        planner = Planner(s)
        t0 = time.perf_counter()
        for r in planner.solve_anytime(time_limit=limit, max_memory=budget, progress=tick):
            m = r.metrics
            trace.append({"t": m["found_seconds"], "cost": m["coarse"]["cost"],
                          "bound": m["bound"], "lower_bound": m["lower_bound"],
                          "expansions": m["expansions"], "pass": m["anytime_pass"]})
        end = planner.last_anytime.end
        out.update(wall=time.perf_counter() - t0 - end.compile_seconds,
                   search=end.search_seconds, expansions=end.expansions,
                   status=str(end.status.value), message=end.message)
        if over(end.message):
            out["status"] = "over memory"
    else:
        r = traj4d.plan(s, refine=False, weight=float(mode), time_limit=limit,
                        max_memory=budget)
        m = r.metrics
        out.update(status=str(r.status.value), message=r.message, search=m["search_seconds"],
                   expansions=m["expansions"])
        if bool(r):
            out.update(cost=m["coarse"]["cost"], bound=m["bound"],
                       lower_bound=m["lower_bound"])
        if over(r.message):
            out["status"] = "over memory"
except MemoryError:
    out["status"] = "over memory"
out["rss"] = vmhwm()
print(json.dumps(out))
"""


def _address_space(gb: float):
    cap = int(gb * 2**30)

    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    return apply


def run_child(path: str, mode: str, limit: float, gb: float, warm: Path) -> dict:
    """One fresh process under the address-space limit: its JSON line, or how it died."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    budget = int(BUDGET_SHARE * gb * 2**30)
    proc = subprocess.run([sys.executable, "-c", _CHILD, path, mode, repr(limit), str(budget),
                           str(warm)], env=env, capture_output=True, text=True,
                          timeout=limit + 900, preexec_fn=_address_space(gb))
    lines = proc.stdout.strip().splitlines()
    if proc.returncode == 0 and lines:
        return json.loads(lines[-1])
    err = proc.stderr.strip().splitlines()
    over = any("MemoryError" in e or "bad_alloc" in e or "Cannot allocate" in e for e in err)
    return {"status": "over memory" if over else f"crashed ({proc.returncode})",
            "error": err[-1] if err else ""}


def warm_cache(warm: Path) -> None:
    """Fill the on-disk cache of compiled code once (a first compile takes ~20 s)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    code = ("import sys, traj4d\nfrom traj4d.api import Planner\n"
            "traj4d.plan(sys.argv[1], refine=False, weight=1.0)\n"
            "list(Planner(sys.argv[1]).solve_anytime(time_limit=60))")
    subprocess.run([sys.executable, "-c", code, str(warm)], env=env, check=True, timeout=900)


# -- what the runs say ---------------------------------------------------------------

def first_time(trace: list[dict], bound: float | None = None) -> float | None:
    """Seconds to the first improvement (with a bound at most ``bound`` when given)."""
    for step in trace:
        if bound is None or (step["bound"] is not None and step["bound"] <= bound):
            return step["t"]
    return None


def _ended(run: dict) -> str:
    """How an anytime run ended: at the time limit, over memory, or by itself."""
    if run["status"] == "ok":
        return "time limit" if "time limit" in (run.get("message") or "") else "finished"
    return run["status"]


def live_bounds(run: dict) -> list[dict]:
    """A run's progress reports that carry a bound: a finite lower bound (a weighted
    pass can report an infinite one, the least g + h of an open list read while empty,
    which is no proof of anything)."""
    return [t for t in run.get("ticks", []) if t["bound"] is not None
            and t["lower_bound"] is not None and math.isfinite(t["lower_bound"])]


def _merged(run: dict) -> list[dict]:
    """A run's improvements and progress reports, in time order."""
    return sorted(run.get("trace", []) + live_bounds(run), key=lambda step: step["t"])


def _median(values: list) -> float | None:
    vals = [v for v in values if v is not None]
    return statistics.median(vals) if vals else None


def summary(fixed: dict[str, list[dict]], anytime: list[dict]) -> dict:
    """The medians the tables show for one case (None: not reached)."""
    out: dict = {}
    for key, runs in fixed.items():
        ok = [r for r in runs if r["status"] == "ok"]
        out[key] = {"seconds": _median([r.get("search") for r in runs]),
                    "status": ", ".join(sorted({r["status"] for r in runs})),
                    "cost": _median([r["cost"] for r in ok]),
                    "bound": _median([r["bound"] for r in ok])}
    traces = [r.get("trace", []) for r in anytime]
    # a target not reached in some run has no median: it is reported as not reached
    def reached(values: list) -> float | None:
        return _median(values) if values and all(v is not None for v in values) else None
    out["anytime"] = {
        "first": reached([first_time(t) for t in traces]),
        "near": reached([first_time(t, NEAR_BOUND) for t in traces]),
        # the same, as the progress reports show it before the pass ends and yields
        "near_seen": reached([first_time(_merged(r), NEAR_BOUND) for r in anytime]),
        "optimal": reached([first_time(t, 1.0) for t in traces]),
        "final_bound": _median([t[-1]["bound"] for t in traces if t]),
        "final_cost": _median([t[-1]["cost"] for t in traces if t]),
        "status": ", ".join(sorted({r["status"] for r in anytime})),
        "ended": ", ".join(sorted({_ended(r) for r in anytime})),
        "messages": sorted({r.get("message", "") or r.get("error", "") for r in anytime} - {""}),
    }
    return out


def _s(x: float | None) -> str:
    return "-" if x is None else f"{x:.3g} s"


def _eps(bound: float) -> str:
    """A bound with the digits that tell it from 1 (1 itself only when proven)."""
    return "1" if bound == 1.0 else f"{bound:.4f}" if bound >= 1.001 else f"{bound:.6f}"


def _ratio(t: float | None, ref: float | None, target: float, ref_done: bool) -> str:
    """``t`` against ``ref`` with the target's mark; a reference that did not end within
    the limit only bounds the ratio from above."""
    if t is None or ref is None or ref <= 0:
        return ""
    r = t / ref
    text = f"{r:.2f}x" if r < 10 else f"{r:.3g}x"
    if not ref_done:
        return f" (< {text} ✓)" if r <= target else f" (< {text})"
    return f" ({text} {'✓' if r <= target else '✗'})"


def first_table(results: dict[str, dict]) -> list[str]:
    rows = [
        f"| case | W=100 | anytime first path (x W=100; ≤ {FIRST_PATH_RATIO:g}x) | W=1: time, cost"
        f" | anytime bound ≤ {NEAR_BOUND:g} (x W=1; ≤ {NEAR_RATIO:g}x) | anytime bound 1"
        f" (x W=1; ≤ {OPTIMAL_RATIO:g}x), else final bound | anytime final cost (vs W=1: ="
        " or less) |",
        "|---|---|---|---|---|---|---|"]
    for name, res in results.items():
        s = res["summary"]
        hi, lo, a = s["100"], s["1"], s["anytime"]
        lo_done = lo["status"] == "ok"
        w1 = f"{_s(lo['seconds'])}, {lo['cost']:.2f}" if lo_done else (
            f"{lo['status']} ({_s(lo['seconds'])})")
        first = _s(a["first"]) + _ratio(a["first"], hi["seconds"], FIRST_PATH_RATIO,
                                         hi["status"] == "ok")
        near = (_s(a["near"]) + _ratio(a["near"], lo["seconds"], NEAR_RATIO, lo_done)
                if a["near"] is not None else "not reached")
        seen = a.get("near_seen")
        if seen is not None and (a["near"] is None or seen < a["near"]):
            near += f"; in progress reports {_s(seen)}"
        if a["optimal"] is not None:
            opt = _s(a["optimal"]) + _ratio(a["optimal"], lo["seconds"], OPTIMAL_RATIO, lo_done)
        elif a["final_bound"] is not None:
            opt = f"ε = {_eps(a['final_bound'])} at the end ({a['ended']})"
        else:
            opt = f"no bound ({a['ended']})"
        if a["final_cost"] is None:
            final = a["status"]
        elif not lo_done or lo["cost"] is None:
            final = f"{a['final_cost']:.2f} (W=1: {lo['status']})"
        else:
            diff = (a["final_cost"] - lo["cost"]) / lo["cost"]
            mark = "= ✓" if abs(diff) <= SAME_COST else (f"{100 * diff:+.3g} % ✓" if diff < 0
                                                       else f"{100 * diff:+.3g} % ✗")
            final = f"{a['final_cost']:.2f} ({mark})"
        rows.append(f"| {name} | {_s(hi['seconds'])} | {first} | {w1} | {near} | {opt}"
                    f" | {final} |")
    return rows


def fixed_table(results: dict[str, dict]) -> list[str]:
    head = " | ".join(f"W={w:g}" for w in WEIGHTS)
    rows = [f"| case | {head} |", "|---|" + "---|" * len(WEIGHTS)]
    for name, res in results.items():
        cells = []
        for w in WEIGHTS:
            f = res["summary"][f"{w:g}"]
            if f["status"] == "ok":
                bound = "-" if f["bound"] is None else _eps(f["bound"])
                cells.append(f"{_s(f['seconds'])}, {f['cost']:.2f}, ε {bound}")
            else:
                cells.append(f"{f['status']} ({_s(f['seconds'])})")
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=CASES,
                    help="paper-figNN, N/COUNT (bench/scale.py's worlds) or city"
                         " (default: all eight)")
    ap.add_argument("--runs", type=int, default=3, help="fresh processes per search and case")
    ap.add_argument("--time-limit", type=float, default=60.0, help="each search's limit, s")
    ap.add_argument("--max-memory-gb", type=float, default=8.0,
                    help="address-space limit of each process (RLIMIT_AS)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random worlds")
    ap.add_argument("--json", type=Path, help="write every measurement to this file")
    ap.add_argument("--tables", type=Path, nargs="+", metavar="JSON",
                    help="run nothing: print the tables of these files' cases (--json's)")
    args = ap.parse_args()
    if args.tables:
        files = [json.loads(p.read_text()) for p in args.tables]
        cases = {k: v for f in files for k, v in f["cases"].items()}
        for case in cases.values():  # from the raw runs, as this version reads them
            case["summary"] = summary(case["fixed"], case["anytime"])
        print_tables(cases,
                     [f["meta"] for f in files])
        return
    modes = [f"{w:g}" for w in WEIGHTS] + ["anytime"]
    meta = {"time_limit": args.time_limit, "runs": args.runs, "seed": args.seed,
            "max_memory_gb": args.max_memory_gb, "weights": list(WEIGHTS)}
    results: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        warm = world_file(folder, 16, 6, args.seed)  # fig10 on a small grid
        warm_cache(warm)
        for name in args.cases:
            if name == "city":
                path = str(CITY)
            elif "/" in name:
                n, count = (int(p) for p in name.split("/"))
                path = str(world_file(folder, n, count, args.seed))
            else:
                path = name  # a built-in scenario
            seen: dict[str, list[dict]] = {m: [] for m in modes}
            for _ in range(args.runs):
                for mode in modes:  # alternating, so a slow phase falls on all alike
                    out = run_child(path, mode, args.time_limit, args.max_memory_gb, warm)
                    seen[mode].append(out)
                    brief = {k: v for k, v in out.items() if k != "trace"}
                    brief.pop("ticks", None)
                    if "trace" in out:
                        brief["trace"] = [(round(s["t"], 4), round(s["cost"], 3), s["bound"])
                                          for s in out["trace"]]
                    print(f"  {name} {mode}: {json.dumps(brief)}", file=sys.stderr, flush=True)
            fixed = {m: seen[m] for m in modes[:-1]}
            results[name] = {"fixed": fixed, "anytime": seen["anytime"],
                             "summary": summary(fixed, seen["anytime"])}
            if args.json:  # after every case: a long run keeps what it measured
                args.json.write_text(json.dumps({"meta": meta, "cases": results}, indent=1))
    print_tables(results, [meta])


def print_tables(results: dict[str, dict], metas: list[dict]) -> None:
    for meta in metas:
        print(f"time limit {meta['time_limit']:g} s per search, memory cap"
              f" {meta['max_memory_gb']:g} GB (RLIMIT_AS), {meta['runs']} run(s), seed"
              f" {meta['seed']}")
    print("medians of search seconds\n")
    print("\n".join(first_table(results)))
    print("\nFixed weights: search seconds, cost, bound ε\n")
    print("\n".join(fixed_table(results)))


if __name__ == "__main__":
    main()
