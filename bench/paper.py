"""Benchmark: the paper's five examples at the scenario's W, W = 1 and W = 100.

Run by hand (``make bench`` or ``.venv/bin/python bench/paper.py``); prints a
table. The runs go through the batch machinery (bench/through_batch.py): a spec
of task ``plan`` (the examples, the weights, ``refine`` as ``--refine`` says, a
time limit of 120 s, ``--runs`` repetitions) written beside the database
(``--db``, else a temporary folder's, kept for ``traj4d report``), run on
``--workers`` worker processes (default 0: in this process, so that no run's time
is perturbed by another's or by Dask's), the table read back from the database.
Search seconds are the median of the repetitions' ``search_seconds``, measured in
the run; ``load_s`` is the part of the first run that loaded the compiled search
code (once per process; the first run on a machine compiles it, about 10 s). The
paper's times are from a 2000-era workstation (section VII). Pass ``--refine`` to
add the smoothing stage's columns (every repetition then refines; ``refine_s`` is
their median), ``--runs N`` to change the repeat count.
"""

from __future__ import annotations

import argparse
import os
import statistics

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import through_batch  # noqa: E402  (bench/)

from traj4d.batch import BatchSpec  # noqa: E402
from traj4d.scenario import load_scenario  # noqa: E402

PAPER_SECONDS = {"paper-fig10": 21.824, "paper-fig11": 22.0, "paper-fig12": 167.0}
LOWER_BOUND_COST = 5051.2  # straight line at the fastest profile, fig10-12
TIME_LIMIT = 120.0
NAMES = [f"paper-fig{n}" for n in (10, 11, 12, 13, 14)]


def weights_of(name: str) -> list[float]:
    """The weights a scenario is run at, in the table's order: its own, 1, 100."""
    return list(dict.fromkeys([float(load_scenario(name).search.weight), 1.0, 100.0]))


def specs(names: list[str], runs: int, refine: bool, folder) -> list[BatchSpec]:
    """The batch specs of the runs, one per set of weights (a settings grid is shared
    by every scenario of a spec: the examples whose own weight is 1 or 100 share one)."""
    groups: dict[tuple[float, ...], list[str]] = {}
    for name in names:
        groups.setdefault(tuple(sorted(weights_of(name))), []).append(name)
    return [through_batch.write_spec(folder, f"paper-{i}" if i else "paper", {
        "scenarios": group,
        "settings": {"weight": list(weights), "time_limit": [TIME_LIMIT], "refine": [refine]},
        "repetitions": runs, "task": "plan"}) for i, (weights, group) in enumerate(groups.items())]


def row_of(name: str, weight: float, runs: list[dict], refine: bool) -> dict:
    """The table's row of one scenario at one weight, from its recorded repetitions."""
    last = runs[-1]
    final = last["status"]
    times = [r["search_seconds"] for r in runs if r.get("search_seconds") is not None]
    row = {
        "name": name,
        "W": weight,
        # the search's (a run of status error, which planned nothing, has no seconds)
        "status": "ok" if final in ("ok", "refine_failed") else final,
        "seconds": statistics.median(times) if times else None,
        "expansions": last.get("expansions"),
        "pushed": last.get("successors_pushed"),
        # loading the compiled code, once per worker process (in its first run)
        "load_s": sum(r.get("compile_seconds") or 0.0 for r in runs),
        "verified": all(r["verdict"] == 1 for r in runs),
        "message": last["message"],
    }
    if row["status"] == "ok":
        row.update(flight=last["coarse_time"], distance=last["coarse_distance"],
                   cost=last["coarse_cost"])
        refined = (last["document"] or {}).get("refined", {}).get("t")
        if refine and refined:
            refine_s = statistics.median(r["refine_seconds"] for r in runs)
            row.update(refine_s=refine_s, r_flight=last["refined_time"],
                       r_distance=last["refined_distance"], r_cost=last["refined_cost"],
                       saving=last["coarse_cost"] - last["refined_cost"],
                       total_s=row["seconds"] + refine_s,
                       ipopt=last.get("refine_ipopt_status"))
            if name in PAPER_SECONDS:
                row["vs_bound"] = last["refined_cost"] / LOWER_BOUND_COST
        row["final"] = final
    paper = PAPER_SECONDS.get(name)
    row["paper_s"] = paper
    row["speedup"] = paper / row["seconds"] if paper and row["seconds"] else None
    return row


def table_rows(names: list[str], recorded: list[dict], refine: bool) -> list[dict]:
    """The rows, scenario by scenario in ``names``' order, each at its weights in order."""
    rows = []
    for name in names:
        for w in weights_of(name):
            runs = [r for r in recorded if r["scenario"] == name and r["weight"] == w]
            if runs:
                rows.append(row_of(name, w, runs, refine))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--refine", action="store_true")
    ap.add_argument("--only", nargs="*")
    through_batch.add_arguments(ap, unperturbed="times")
    args = ap.parse_args()
    names = args.only or NAMES
    db = through_batch.database_path(args.db, "paper")
    recorded: list[dict] = []
    for spec in specs(names, args.runs, args.refine, db.parent):
        summary = through_batch.run(spec, db, workers=args.workers,
                                    show_progress=args.progress)
        through_batch.say_where(db, summary)
        recorded += through_batch.recorded(db, spec, documents=args.refine)
    cols = ["name", "W", "status", "seconds", "load_s", "expansions", "pushed", "flight",
            "distance", "cost", "paper_s", "speedup"]
    if args.refine:
        cols += ["final", "refine_s", "total_s", "r_flight", "r_distance", "r_cost", "saving",
                 "vs_bound", "ipopt"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    rows = table_rows(names, recorded, args.refine)
    for row in rows:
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
    for r in rows:
        if r["status"] == "error":
            print(f"\n{r['name']} W={r['W']:g}: error: {r['message']}")
    unverified = [f"{r['name']} W={r['W']:g}" for r in rows if not r["verified"]]
    if unverified:
        print(f"\nNOT VERIFIED (a run's verdict false): {', '.join(unverified)}")
    print(f"\ndatabase: {db}")


if __name__ == "__main__":
    main()
