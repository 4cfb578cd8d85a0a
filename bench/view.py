"""Benchmark: how fast the interactive view's pages open in a real browser.

Run by hand from the repository root (``.venv/bin/python bench/view.py [NAME ...]``,
Debian's ``chromium`` installed). Each scenario is planned once (not timed; ``city``
at W = 100), its page written as ``traj4d view`` writes it, then opened ``--runs``
times in headless chromium at ``--frame``. The table gives the page's size and,
from the page's own clock, when the plot stood (``opened``) and when the frame was
drawn (``drawn``): best and median over the runs, with the machine's load average.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import traj4d  # noqa: E402
from tests.test_viewer import BROWSER, _open  # noqa: E402  (the tests' headless opener)
from traj4d.scenario import load_scenario  # noqa: E402
from traj4d.viewer import view, write_view  # noqa: E402

DEFAULT = ("paper-fig12", "city")
WEIGHTS = {"city": 100.0}  # planning is not measured: a quick plan of the city


def measure(name: str, runs: int, frame: int, folder: Path) -> dict:
    scenario = load_scenario(name)
    result = traj4d.plan(scenario, weight=WEIGHTS.get(name), refine=False)
    if not result:
        raise SystemExit(f"{name}: no plan ({result.status}: {result.message})")
    page = folder / f"{name}.html"
    write_view(view(result, scenario), page)
    opened, drawn = [], []
    for _ in range(runs):
        state, console = _open(page, frame, folder / f"{name}.png")
        if console or state["errors"]:
            raise SystemExit(f"{name}: the page reported errors: {console or state['errors']}")
        opened.append(state["opened_ms"] / 1000.0)
        drawn.append(state["drawn_ms"] / 1000.0)
    return {"name": name, "obstacles": len(scenario.obstacles),
            "mb": page.stat().st_size / 1e6, "opened": opened, "drawn": drawn}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", default=list(DEFAULT))
    ap.add_argument("--runs", type=int, default=3, help="page openings per scenario")
    ap.add_argument("--frame", type=int, default=60, help="the slider position opened")
    args = ap.parse_args(argv)
    if BROWSER is None:
        print("no chromium found (apt install chromium)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        rows = [measure(n, args.runs, args.frame, Path(tmp)) for n in args.names]
    load = os.getloadavg()[0]
    print(f"{args.runs} openings each at frame {args.frame}; load average {load:.1f}"
          f" on {os.cpu_count()} cores")
    print("| scenario | obstacles | page MB | opened s (best, median) | drawn s (best, median) |")
    print("|---|---:|---:|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['obstacles']:,} | {r['mb']:.2f} |"
              f" {min(r['opened']):.2f}, {statistics.median(r['opened']):.2f} |"
              f" {min(r['drawn']):.2f}, {statistics.median(r['drawn']):.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
