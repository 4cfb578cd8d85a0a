"""Flying through worlds learned in flight: 100 random missions from a seed.

Each world is one of the paper's 30^3 examples (Fig. 10-12) with, added:

* a **mover whose forecast is wrong**: an ellipsoid whose true track crosses the
  example's own plan at a random time, while the planner believes the same track
  shifted by a random offset of up to the mover's size;
* one or two **pop-up obstacles** (``known: false``), each placed across the first
  plan, the one the vehicle makes before take-off with what it knows then (the
  forecast), at a random fraction of its flight time;
* ``sensing``: a range of at least the braking distance ``v_max^2 / (2 |a_min|)``
  plus one grid step (up to 1.5 times it), a period of 1 s and a latency of 1 s.

Every world is flown (``traj4d.fly``: refined plans, each replan the anytime search
with the latency as its deadline) and checked by ``verify_flight`` against the
truth; and flown again omniscient (the same world, everything known from the
start, so one plan) for the price of not knowing: the flown cost over the
omniscient one. The table: statuses, verification, replanning latency (event to
spliced plan: the replan's compute seconds), cost ratios. Run by hand:
``.venv/bin/python bench/fly.py --worlds 100 --seed 1``.

The worlds are drawn here (drawing one plans it, twice) and written as scenario
files, each beside its omniscient twin, in a folder beside the database (``--db``,
else a temporary folder's, kept for ``traj4d report``); the flights go through the
batch machinery (bench/through_batch.py: a spec of task ``fly``, refined, 10 s
before take-off, on ``--workers`` warmed worker processes, by default none: in
this process, so that no flight's replanning latency is perturbed), and the table is read back
from the database: the statuses, verdicts and costs from its ``runs`` table, the
latencies from the flight documents. A flight that fails verification is verified
again here, to count its violations by rule. Given the same ``--db``, ``--seed``
and ``--worlds`` again, the worlds drawn before are reused and nothing recorded
is flown again.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import through_batch  # bench/
import yaml

import traj4d
from traj4d.errors import InputError
from traj4d.flight import verify_flight

SCENARIOS = Path(traj4d.__file__).parent / "scenarios"
BASES = ("paper-fig10", "paper-fig11", "paper-fig12")
LATENCY = 1.0
PERIOD = 1.0
TIME_LIMIT = 10.0  # s: the plan before take-off


def base_document(name: str) -> dict:
    return yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())


def first_plan(doc: dict) -> traj4d.Trajectory | None:
    """The plan the vehicle makes before take-off with what it then believes (the
    forecasts as truths, the pop-ups absent), as ``fly`` makes it."""
    believed = copy.deepcopy(doc)
    believed.pop("sensing", None)
    obstacles = []
    for o in believed.get("obstacles", []):
        if o.pop("known", True) is False:
            continue
        forecast = o.pop("forecast", None)
        if forecast:
            if "track" in forecast:
                o.pop("center", None)
            o.update(forecast)
        obstacles.append(o)
    believed["obstacles"] = obstacles
    res = traj4d.Planner(believed).solve(anytime=True, prove=False, time_limit=10.0)
    if not res:
        return None
    return res.refined if not res.refined.is_empty else res.coarse


def random_world(rng: np.random.Generator, index: int) -> dict | None:
    """One world (module docstring), or None when the draw is not a valid scenario."""
    name = BASES[index % len(BASES)]
    doc = base_document(name)
    doc["name"] = f"{name}-fly-{index}"
    v = doc["vehicle"]
    v_top = float(v["v_max"]) if not isinstance(v["v_max"], str) else 300.0
    braking = v_top ** 2 / (2 * abs(float(v["a_min"])))
    step = doc["space"]["length"] / doc["grid"]["nx"]
    doc["sensing"] = {"range": float((braking + step) * rng.uniform(1.0, 1.5)),
                      "period": PERIOD, "latency": LATENCY}
    own = traj4d.plan(doc, weight=100, refine=False)
    if not own:
        return None
    path = own.coarse
    # the mover: its truth crosses the example's path, its forecast is off by <= its size
    t_m = float(rng.uniform(0.3, 0.8) * path.t[-1])
    cross = path.position_at(np.array([t_m]))[0]
    size = float(rng.uniform(150.0, 350.0))
    heading = rng.uniform(0, 2 * math.pi)
    speed = float(rng.uniform(10.0, 40.0))
    along = np.array([math.sin(heading), math.cos(heading), 0.0]) * speed
    horizon = float(doc["grid"]["horizon"])
    rows = [[0.0, *(cross - along * t_m)], [horizon, *(cross + along * (horizon - t_m))]]
    off = rng.normal(size=3)
    off[2] *= 0.3
    off *= rng.uniform(0.3, 1.0) * size / np.linalg.norm(off)
    forecast = [[r[0], r[1] + off[0], r[2] + off[1], r[3] + off[2]] for r in rows]
    doc["obstacles"].append({"name": "drifter", "type": "ellipsoid",
                             "semi_axes": [size, size, size * 0.6], "track": rows,
                             "forecast": {"track": forecast}})
    plan = first_plan(doc)
    if plan is None:
        return None
    for k in range(int(rng.integers(1, 3))):
        t_p = float(rng.uniform(0.25, 0.75) * plan.t[-1])
        centre = plan.position_at(np.array([t_p]))[0]
        radius = float(rng.uniform(150.0, 400.0))
        centre = centre + rng.uniform(-0.5, 0.5, 3) * radius
        doc["obstacles"].append({"name": f"popup-{k}", "type": "ellipsoid",
                                 "center": [float(c) for c in centre],
                                 "semi_axes": [radius, radius, radius], "known": False})
    try:
        traj4d.load_scenario(doc)
    except InputError:
        return None
    return doc


def omniscient(doc: dict) -> dict:
    out = copy.deepcopy(doc)
    out.pop("sensing", None)
    for o in out["obstacles"]:
        o.pop("known", None)
        o.pop("forecast", None)
    return out


def draw_worlds(count: int, seed: int, folder: Path) -> int:
    """Draw ``count`` worlds from ``seed`` and write each, and its omniscient twin, as a
    scenario file in ``folder`` (``world-NNN.json``, ``world-NNN-omniscient.json``);
    returns how many draws it took (a draw that is no valid world is redrawn). A folder
    that holds its worlds already is kept as it is."""
    done = folder / "drawn"
    if done.exists():  # drawn before (a draw plans, in time limits: drawn again, it may differ)
        return int(done.read_text())
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    kept = index = 0
    while kept < count:
        doc = random_world(rng, index)
        index += 1
        if doc is None:
            continue
        # JSON keeps every number exactly (the draws' numpy floats included)
        (folder / f"world-{kept:03d}.json").write_text(json.dumps(doc))
        (folder / f"world-{kept:03d}-omniscient.json").write_text(json.dumps(omniscient(doc)))
        kept += 1
    done.write_text(str(index))
    return index


def rule_counts(path: Path, document: dict) -> tuple[int, int]:
    """(limit breaks, collisions) among the verifier's violations of a flight that failed
    verification: the database keeps their messages, the table counts their rules."""
    from traj4d.flight.record import flight_from_json

    check = verify_flight(traj4d.load_scenario(path), flight_from_json(document, str(path)))
    return (sum(1 for v in check.violations if v.rule not in ("collision", "status")),
            sum(1 for v in check.violations if v.rule == "collision"))


def flight_rows(recorded: list[dict], folder: Path) -> list[dict]:
    """Each world's row (as the old loop made it) from its two recorded flights."""
    by_label = {r["scenario"]: r for r in recorded}
    rows = []
    for label in sorted(by_label):
        if label.endswith("-omniscient.json"):
            continue
        flight, known = by_label[label], by_label.get(label.replace(".json", "-omniscient.json"))
        doc = flight["document"] or {}
        breaks = collisions = 0
        if flight["verdict"] == 0 and doc:
            breaks, collisions = rule_counts(folder / label, doc)
        arrived = flight["status"] == "arrived" and known and known["status"] == "arrived"
        rows.append({"world": doc.get("scenario", label), "status": flight["status"],
                     "message": flight["message"] or "", "verified": flight["verdict"] == 1,
                     "limit_breaks": breaks, "collisions": collisions,
                     "replans": len(doc.get("plans", [])[1:]),
                     "latencies": [p["compute_seconds"] for p in doc.get("plans", [])[1:]],
                     "fallbacks": flight.get("fallbacks"),
                     "cost_ratio": flight["cost"] / known["cost"] if arrived else None,
                     "omniscient": known["status"] if known else None})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worlds", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="write every flight's row here")
    through_batch.add_arguments(ap, unperturbed="replanning latencies", beside="the worlds")
    args = ap.parse_args()
    db = through_batch.database_path(args.db, "fly")
    folder = db.parent / f"fly-worlds-{args.seed}-{args.worlds}"
    t_all = time.perf_counter()
    drawn = draw_worlds(args.worlds, args.seed, folder)
    spec = through_batch.write_spec(db.parent, f"fly-{args.seed}-{args.worlds}", {
        "scenarios": [f"{folder.name}/world-*.json"],
        "settings": {"time_limit": [TIME_LIMIT], "refine": [True]}, "task": "fly"})
    summary = through_batch.run(spec, db, workers=args.workers, show_progress=args.progress,
                                warm=True)
    through_batch.say_where(db, summary)
    seconds = time.perf_counter() - t_all
    rows = flight_rows(through_batch.recorded(db, spec), folder)
    for i, r in enumerate(rows, 1):
        ratio = r["cost_ratio"]
        print(f"{i:3d} {r['world']}: {r['status']}, {r['replans']} replans,"
              f" verified {r['verified']}, cost ratio"
              f" {'-' if ratio is None else f'{ratio:.4f}'} {r['message'][:90]}",
              file=sys.stderr, flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    n = len(rows)
    count = {k: sum(1 for r in rows if r["status"] == k)
             for k in ("arrived", "held", "collision", "stopped", "error")}
    lat = sorted(x for r in rows for x in r["latencies"])
    ratios = sorted(r["cost_ratio"] for r in rows if r["cost_ratio"] is not None)
    print(f"seed {args.seed}: {n} worlds ({drawn} drawn), {seconds:.0f} s, latency"
          f" {LATENCY:g} s, period {PERIOD:g} s")
    print("| worlds | arrived | held | collision | error | verified | limit breaks |"
          " replans | latency p50 s | latency p95 s | latency max s | late (> latency) |"
          " cost / omniscient median | worst |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    pct = (lambda q: f"{float(np.percentile(lat, q)):.3f}") if lat else (lambda q: "-")
    print(f"| {n} | {count['arrived']} ({100 * count['arrived'] / n:.0f} %) | {count['held']} |"
          f" {count['collision']} | {count['error']} |"
          f" {sum(r['verified'] for r in rows)} | {sum(r['limit_breaks'] for r in rows)} |"
          f" {len(lat)} | {pct(50)} | {pct(95)} | {f'{lat[-1]:.3f}' if lat else '-'} |"
          f" {sum(1 for x in lat if x > LATENCY)} |"
          f" {statistics.median(ratios):.4f} | {ratios[-1]:.4f} |" if ratios else "")
    for r in rows:
        if r["status"] != "arrived":
            print(f"  {r['world']}: {r['status']}: {r['message']}")


if __name__ == "__main__":
    main()
