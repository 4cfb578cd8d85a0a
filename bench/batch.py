"""Batch throughput on Dask: N plans of small generated scenarios, 1 worker against several.

Run by hand from the repository root, e.g.::

    PYTHONPATH=src .venv/bin/python bench/batch.py              # 1,000 plans, 1 and 2 workers
    PYTHONPATH=src .venv/bin/python bench/batch.py --runs 200 --workers 1 2 4

For each worker count: a ``LocalCluster`` as ``traj4d batch`` makes it (one
single-threaded worker process each), its workers warmed first (the compiled
search code loaded, one plan each), then the batch runner on it
(``run_batch(client=...)``: chunked submission, as_completed, every run recorded
in a fresh SQLite database) timed from the first submission to the last commit.
The runs are ``--runs`` plans, coarse (refine off, time limit 10 s), of the
``fuzz`` generator's scenarios (seed 1), one each.

The table gives, per worker count: the wall seconds, the throughput (plans/s) and
its ratio to the one-worker row measured last before it (``--rounds`` alternates
the counts and gives the medians: the machine's share of the cores drifts); the
mean of the runs' own seconds (``wall_seconds``, measured in the worker around
load, plan and verification) and their CPU seconds (wall above CPU: the worker
waited for a core); the overhead per run (wall x
workers / runs minus that mean: what the scheduling, the transfer and the
recording cost each run); the CPU the client process spent per run (the local
scheduler runs in it, beside the database); and the same loop over no-op tasks
(submitted, completed and counted as the runs are, one a task, no database),
whose wall x workers / count is the overhead of Dask's round trip alone. Last,
the same runs on a plain process pool of as many processes (no Dask, no
database), right after: what the machine gave the planner alone, and its
scaling. The machine's load average before and after is printed: on a shared
machine, the throughput measures the cores it was given.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from itertools import islice
from pathlib import Path

import yaml


def _noop(i: int) -> int:
    return i


def _warm(_: int = 0) -> float:
    """A plan in the worker, so the compiled code is loaded before the clock starts."""
    import traj4d
    from traj4d.batch.generate import generate

    t0 = time.perf_counter()
    traj4d.plan(generate("fuzz", 999, 0), refine=False, time_limit=30)
    return time.perf_counter() - t0


def _noop_loop(client, count: int, chunk: int) -> float:
    from distributed import as_completed

    todo = iter(range(count))
    stream = as_completed()
    in_flight = 0

    def submit(n: int) -> None:
        nonlocal in_flight
        for i in islice(todo, n):
            stream.add(client.submit(_noop, i, pure=False))
            in_flight += 1

    t0 = time.perf_counter()
    submit(2 * chunk)
    for future in stream:
        future.result()
        future.release()
        in_flight -= 1
        if in_flight <= chunk:
            submit(chunk)
    return time.perf_counter() - t0


def _run_one(request: dict) -> float:
    from traj4d.batch.task import run_task

    return run_task(request)["wall_seconds"]


def pool_rate(workers: int, spec) -> float:
    """Plans per second of the same runs on a plain process pool (no Dask, no database,
    32 runs a chunk): what this machine gives the planner alone at that moment."""
    import multiprocessing

    from traj4d.batch.task import request_for

    requests = [request_for(run, spec.task) for run in spec.runs()]
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        pool.map(_warm, range(4 * workers), chunksize=1)
        t0 = time.perf_counter()
        pool.map(_run_one, requests, chunksize=32)
        return len(requests) / (time.perf_counter() - t0)


def measure(workers: int, runs: int, folder: Path, index: int = 0) -> dict[str, float]:
    from traj4d.batch.runner import local_client, run_batch
    from traj4d.batch.spec import load_spec

    spec_file = folder / "bench.yaml"
    spec_file.write_text(yaml.safe_dump({
        "scenarios": [{"generator": "fuzz", "seed": 1, "count": runs}],
        "settings": {"refine": [False], "time_limit": [10]}, "task": "plan"}))
    spec = load_spec(spec_file)
    db = folder / f"bench-{index}-{workers}.sqlite"
    client, cluster = local_client(workers)
    own: list[float] = []
    cpu: list[float] = []

    def measured(run, outcome) -> None:
        own.append(outcome["wall_seconds"])
        cpu.append(outcome["cpu_seconds"])

    try:
        client.run(_warm)
        chunk = 2 * workers
        t0, c0 = time.perf_counter(), time.process_time()
        summary = run_batch(spec, str(db), client=client, show_progress=False,
                            on_record=measured)
        wall, client_cpu = time.perf_counter() - t0, time.process_time() - c0
        noop = _noop_loop(client, runs, chunk)
    finally:
        client.close()
        cluster.close()
    assert summary.recorded == runs, summary
    pool = pool_rate(workers, spec)
    mean_own = sum(own) / len(own)
    return {"workers": workers, "wall": wall, "rate": runs / wall, "own": mean_own,
            "cpu": sum(cpu) / len(cpu), "client": client_cpu / runs,
            "overhead": wall * workers / runs - mean_own, "noop": noop * workers / runs,
            "failed": summary.failed, "pool": pool}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=1,
                        help="measure the worker counts this many times, alternating")
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
          f" ({os.cpu_count()} cores)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, n in enumerate(args.workers * args.rounds):
            rows.append(measure(n, args.runs, Path(tmp), i))
            print(f"  {n} workers done; load average"
                  f" {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    # each row against the one-worker row measured nearest before it (the machine's
    # share of the cores drifts over minutes), and the medians' ratio over the rounds
    one = rows[0]
    print(f"\n{args.runs} coarse plans of fuzz scenarios (seed 1)\n")
    print("| workers | wall s | plans/s | vs 1 | own s/run | own CPU s/run | overhead ms/run |"
          " client CPU ms/run | no-op ms/task | failed | pool plans/s | pool vs 1 |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        if r["workers"] == 1:
            one = r
        base, pool_base = one["rate"], one["pool"]
        print(f"| {r['workers']} | {r['wall']:.1f} | {r['rate']:.1f} | {r['rate'] / base:.2f}x"
              f" | {r['own']:.4f} | {r['cpu']:.4f} | {1000 * r['overhead']:.1f}"
              f" | {1000 * r['client']:.1f} | {1000 * r['noop']:.1f}"
              f" | {r['failed']} | {r['pool']:.1f} | {r['pool'] / pool_base:.2f}x |")
    if args.rounds > 1:
        rates = {n: statistics.median(r["rate"] for r in rows if r["workers"] == n)
                 for n in args.workers}
        first = rates[args.workers[0]]
        print("\nmedians over the rounds: " + ", ".join(
            f"{n} workers {rate:.1f} plans/s ({rate / first:.2f}x)" for n, rate in rates.items()))
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
