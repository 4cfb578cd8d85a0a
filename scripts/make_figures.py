"""Draw the paper's five examples, coarse A* path against refined trajectory, for docs/.

    .venv/bin/python scripts/make_figures.py              # all five, into docs/figures/
    .venv/bin/python scripts/make_figures.py paper-fig12  # only some

Each example is planned with ``traj4d.plan(scenario, refine=True)`` and drawn
with :func:`traj4d.plotting.plot_result` (3-D view, top view, altitude and
speed against time). The PNGs are reduced to an adaptive palette so that each
stays well under 200 KB in the repository, and carry no timestamps, so running
the script again on the same code gives the same files. It prints a Markdown
table of the results (the one in docs/examples.md).
"""

from __future__ import annotations

import argparse
import io
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from PIL import Image  # noqa: E402  (Pillow comes with matplotlib)

import traj4d  # noqa: E402
from traj4d.plotting import plot_result  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ("paper-fig10", "paper-fig11", "paper-fig12", "paper-fig13", "paper-fig14")
MAX_BYTES = 200_000


def save_small_png(fig, path: Path, dpi: float, colors: int = 96) -> int:
    """Write ``fig`` as a palette PNG (no metadata); return its size in bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, facecolor="white")
    buffer.seek(0)
    with Image.open(buffer) as image:
        small = image.convert("RGB").quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
        small.save(path, format="PNG", optimize=True)
    return path.stat().st_size


def _row(name: str, result: traj4d.Result, seconds: float) -> str:
    m = result.metrics
    c, r = m["coarse"], m["refined"]
    refined = (
        f"{r['time']:.1f} s, {r['distance']:.0f}, {r['cost']:.1f}"
        if not result.refined.is_empty
        else "none"
    )
    return (
        f"| `{name}` | {result.status} | {m['weight']:g} | {m['expansions']:,} |"
        f" {c['time']:.1f} s, {c['distance']:.0f}, {c['cost']:.1f} | {refined} |"
        f" {seconds:.1f} s |"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("names", nargs="*", default=list(PAPER), help="scenarios to draw")
    parser.add_argument("--out-dir", type=Path, default=ROOT / "docs" / "figures")
    parser.add_argument("--dpi", type=float, default=80.0)
    args = parser.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)

    print("| scenario | status | W | expansions | coarse: time, distance, cost"
          " | refined: time, distance, cost | planning |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    too_big = []
    for name in args.names:
        scenario = traj4d.load_scenario(name)
        t0 = time.perf_counter()
        result = traj4d.plan(scenario, refine=True)
        seconds = time.perf_counter() - t0
        fig = plot_result(result, scenario)
        path = args.out_dir / f"{name}.png"
        size = save_small_png(fig, path, args.dpi)
        if size > MAX_BYTES:
            too_big.append(f"{path.name}: {size:,} bytes")
        print(_row(name, result, seconds), flush=True)
    if too_big:
        print("larger than 200 KB (lower --dpi): " + "; ".join(too_big), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
