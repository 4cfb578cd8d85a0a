"""Benchmark: drawing a planned result, from ``plot_result`` to a saved PNG.

Run by hand (``.venv/bin/python bench/plot.py [NAME ...]``); prints a table:
the scenario, its obstacles, the seconds from ``plot_result(result, scenario)``
to the PNG written as ``traj4d plot`` writes it (the best of ``--runs``), and
the PNG's size. Planning is not timed: each scenario is planned once first
(``city`` at W = 2, the others at the scenario's own weight).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import traj4d  # noqa: E402
from traj4d.plotting import plot_result  # noqa: E402

DEFAULT = ("paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14",
           "zurich", "downtown", "city")
#: weights for the scenarios whose own would take long to plan (planning is not measured)
WEIGHTS = {"city": 2.0}
#: what ``traj4d plot`` passes to ``savefig``
SAVE = dict(dpi=110, bbox_inches="tight")


def measure(name: str, runs: int, out_dir: Path) -> tuple[int, float, float]:
    """(obstacles, best seconds, PNG KB) of drawing ``name``'s planned result."""
    scenario = traj4d.load_scenario(name)
    weight = WEIGHTS.get(name)
    result = traj4d.plan(scenario, **({"weight": weight} if weight is not None else {}))
    path = out_dir / f"{name}.png"
    best = float("inf")
    for _ in range(runs):
        t0 = time.perf_counter()
        fig = plot_result(result, scenario)
        fig.savefig(path, **SAVE)
        best = min(best, time.perf_counter() - t0)
    return len(scenario.obstacles), best, path.stat().st_size / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("names", nargs="*", default=list(DEFAULT))
    parser.add_argument("--runs", type=int, default=3, help="draws per scenario (the best)")
    args = parser.parse_args()
    print(f"| scenario | obstacles | seconds (best of {args.runs}) | PNG KB |")
    print("| --- | ---: | ---: | ---: |")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.names:
            n, seconds, kb = measure(name, args.runs, Path(tmp))
            print(f"| {name} | {n:,} | {seconds:.2f} | {kb:.0f} |", flush=True)


if __name__ == "__main__":
    main()
