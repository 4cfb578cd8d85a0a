"""Draw bench/anytime.py's measurements: cost and bound against time, one panel per case.

    .venv/bin/python bench/anytime.py --json /tmp/anytime.json
    .venv/bin/python scripts/anytime_figure.py /tmp/anytime.json   # docs/figures/anytime.png

Several JSON files (e.g. runs with different ``--runs``) are drawn together,
their cases in order. Each panel shows, on a logarithmic time axis, the anytime
search's cost (a step line, left axis) and its proven bound ε (dashed, right
axis) for every run, the bound its progress reports show within a pass (dots),
a star where the path is proven optimal over the grid (ε = 1), and the fixed
weights' searches as markers at (search seconds, cost). A fixed search that
ended without a path, and an anytime search stopped by its time limit or memory
budget, are written under the panel's title; a dotted line marks the time
limit. The PNG is reduced to a palette and carries no metadata
(scripts/make_figures.py).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_figures import save_small_png  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from anytime import live_bounds  # noqa: E402  (the progress reports that bound)

ROOT = Path(__file__).resolve().parents[1]
COST, BOUND = "tab:blue", "tab:red"
MARKERS = {"100": "v", "10": "<", "3": "s", "1.5": "D", "1": "o"}


def _steps(trace: list[dict], key: str, end: float) -> tuple[list[float], list[float]]:
    """A value held from each improvement until the next (and until ``end``)."""
    ts = [s["t"] for s in trace if s[key] is not None]
    vs = [s[key] for s in trace if s[key] is not None]
    if ts and end > ts[-1]:
        ts, vs = [*ts, end], [*vs, vs[-1]]
    return ts, vs


def _median_t(runs: list[dict]) -> float | None:
    ts = sorted(r["search"] for r in runs if r.get("search") is not None)
    return ts[len(ts) // 2] if ts else None


def draw_case(ax, name: str, case: dict, limit: float) -> None:
    bound_ax = ax.twinx()
    for run in case["anytime"]:
        trace = run.get("trace", [])
        if not trace:
            continue
        end = max(run.get("wall") or trace[-1]["t"], trace[-1]["t"])
        ax.step(*_steps(trace, "cost", end), where="post", color=COST, lw=1.4, alpha=0.7)
        bound_ax.step(*_steps(trace, "bound", end), where="post", color=BOUND, lw=1.2,
                      ls="--", alpha=0.7)
        ticks = live_bounds(run)
        bound_ax.plot([s["t"] for s in ticks], [s["bound"] for s in ticks], ".", color=BOUND,
                      ms=2.5, alpha=0.6)
    failed = []
    for run in case["anytime"][:1]:
        trace = run.get("trace", [])
        if trace and trace[-1]["bound"] == 1.0:
            ax.plot([trace[-1]["t"]], [trace[-1]["cost"]], "*", color=COST, ms=11,
                    label="anytime: bound 1")
        if run["status"] != "ok" or "time limit" in (run.get("message") or ""):
            end = "time limit" if run["status"] == "ok" else run["status"]
            failed.append(f"anytime: {end} at {run.get('wall') or 0:.3g} s")
    for w, runs in case["fixed"].items():
        ok = [r for r in runs if r["status"] == "ok"]
        t = _median_t(runs)
        if not ok or t is None:
            failed.append(f"W={w}: {runs[0]['status']}")
            continue
        cost = sorted(r["cost"] for r in ok)[len(ok) // 2]
        ax.plot([t], [cost], MARKERS.get(w, "x"), color="black", mfc="none", ms=7,
                label=f"W={w}")
    ax.axvline(limit, color="grey", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_title(name + ("\n" + "; ".join(failed) if failed else ""), fontsize=9)
    ax.tick_params(labelsize=7)
    bound_ax.tick_params(labelsize=7, colors=BOUND)
    lo, hi = bound_ax.get_ylim()
    bound_ax.set_ylim(min(lo, 1.0) - 0.002, max(hi, 1.01))
    ax.set_xlabel("search seconds", fontsize=8)
    ax.set_ylabel("cost", fontsize=8, color=COST)
    bound_ax.set_ylabel("bound ε", fontsize=8, color=BOUND)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("json", type=Path, nargs="+", help="bench/anytime.py --json files")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "anytime.png")
    parser.add_argument("--dpi", type=float, default=80.0)
    args = parser.parse_args(argv)
    cases: list[tuple[str, dict, float]] = []
    for path in args.json:
        data = json.loads(path.read_text())
        limit = data["meta"]["time_limit"]
        cases += [(name, case, limit) for name, case in data["cases"].items()]
    cols = min(4, len(cases))
    rows = math.ceil(len(cases) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, (name, case, limit) in zip(axes.flat, cases, strict=False):
        draw_case(ax, name, case, limit)
    for ax in list(axes.flat)[len(cases):]:
        ax.axis("off")
    seen: dict[str, object] = {}
    for ax in axes.flat:  # every weight's marker once, whichever panel has it
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    fixed = [label for label in seen if label.startswith("W=")]
    labels = sorted(fixed, key=lambda label: -float(label[2:])) + [
        label for label in seen if label not in fixed]
    handles = [seen[label] for label in labels]
    handles += [plt.Line2D([], [], color=COST, lw=1.4), plt.Line2D([], [], color=BOUND, ls="--"),
                plt.Line2D([], [], color=BOUND, ls="", marker="."),
                plt.Line2D([], [], color="grey", ls=":")]
    labels += ["anytime: cost", "anytime: bound ε (right)", "ε in progress reports",
               "time limit"]
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    fig.suptitle("Anytime search: cost and proven bound against time; fixed weights as markers",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    size = save_small_png(fig, args.out, args.dpi)
    print(f"{args.out}: {size:,} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
