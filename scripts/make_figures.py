"""Draw the paper's five examples, coarse A* path against refined trajectory, for docs/.

    .venv/bin/python scripts/make_figures.py              # all five, into docs/figures/
    .venv/bin/python scripts/make_figures.py paper-fig12  # only some

Each example is planned with ``traj4d.plan(scenario, refine=True)`` and drawn
with :func:`traj4d.plotting.plot_result` (3-D view, top view, altitude and
speed against time). The PNGs are reduced to an adaptive palette so that each
stays well under 200 KB in the repository, and carry no timestamps, so running
the script again on the same code gives the same files. It prints a Markdown
table of the results (the one in docs/examples.md).

It also writes ``figures.json`` beside them, the manifest that tells when they are
stale: the SHA-256 of what determines each figure (:func:`inputs`: the scenario
document, the planned result's coarse and refined samples rounded to
:data:`DECIMALS`, and the drawing code, the plotting package and this script,
docstrings and comments left out) and of the PNG written from them.
tests/test_figures.py recomputes the inputs from the current code and fails when
they differ (run this script again then).
"""

from __future__ import annotations

import argparse
import ast
import functools
import hashlib
import io
import json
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
MANIFEST = "figures.json"
DPI = 80.0
#: decimals the result's samples are rounded to before hashing: far below what a figure
#: shows, far above the rounding noise of a solver run on another machine
DECIMALS = 2
PLOTTING = ROOT / "src" / "traj4d" / "plotting"


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def code_digest(path: Path) -> str:
    """The SHA-256 of a Python file's syntax tree without docstrings (comments are not
    in it): what it does, not how it is explained."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(body, list) and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return _digest(repr(_tree(tree)).encode())


def _tree(node: object) -> object:
    """A syntax tree as nested tuples of its node names and the fields it sets: the
    same for the same code on every Python (``ast.dump`` is not: 3.12 writes the new
    empty ``type_params``, 3.13 leaves empty lists out)."""
    if isinstance(node, ast.AST):
        return (type(node).__name__, *((f, _tree(v)) for f in node._fields
                                       if (v := getattr(node, f, None)) not in (None, [])))
    if isinstance(node, list):
        return tuple(_tree(n) for n in node)
    return node


@functools.cache
def drawing_digest() -> str:
    """The SHA-256 of the drawing code: the plotting package's modules that draw these
    figures (all but the batch report's) and this script (its resolution and palette)."""
    files = sorted(f for f in PLOTTING.glob("*.py") if f.name != "batch.py")
    files.append(Path(__file__).resolve())
    return _digest("\n".join(f"{f.name} {code_digest(f)}" for f in files).encode())


def result_digest(result: traj4d.Result) -> str:
    """The SHA-256 of the samples drawn (coarse and refined t, x, y, h, v, rounded to
    :data:`DECIMALS`) and the status."""
    parts = [str(result.status)]
    for traj in (result.coarse, result.refined):
        rows = [traj.t, traj.x, traj.y, traj.h, traj.v] if not traj.is_empty else []
        parts.append(";".join(",".join(f"{v:.{DECIMALS}f}" for v in row) for row in rows))
    return _digest("\n".join(parts).encode())


def inputs(name: str, result: traj4d.Result) -> dict[str, str]:
    """What determines the figure of ``name``'s planned ``result``, as SHA-256 digests."""
    from traj4d.scenario.files import builtin_scenarios

    source = builtin_scenarios().get(name) or Path(name)  # a built-in name, or a file
    return {"scenario": _digest(source.read_bytes()),
            "result": result_digest(result), "drawing": drawing_digest()}


def plan(name: str) -> tuple[traj4d.Scenario, traj4d.Result]:
    """The built-in scenario ``name`` and its result as the figures plan it."""
    scenario = traj4d.load_scenario(name)
    return scenario, traj4d.plan(scenario, refine=True)


def read_manifest(out_dir: Path) -> dict[str, dict[str, str]]:
    path = out_dir / MANIFEST
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}


def save_small_png(fig, path: Path, dpi: float, colors: int = 96) -> int:
    """Write ``fig`` as a palette PNG (no metadata); return its size in bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, facecolor="white", bbox_inches="tight")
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
    parser.add_argument("--dpi", type=float, default=DPI)
    args = parser.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)

    print("| scenario | status | W | expansions | coarse: time, distance, cost"
          " | refined: time, distance, cost | planning |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    too_big = []
    manifest = read_manifest(args.out_dir)
    for name in args.names:
        t0 = time.perf_counter()
        scenario, result = plan(name)
        seconds = time.perf_counter() - t0
        fig = plot_result(result, scenario)
        path = args.out_dir / f"{name}.png"
        size = save_small_png(fig, path, args.dpi)
        if size > MAX_BYTES:
            too_big.append(f"{path.name}: {size:,} bytes")
        manifest[name] = {**inputs(name, result), "dpi": f"{args.dpi:g}",
                          "png": _digest(path.read_bytes())}
        print(_row(name, result, seconds), flush=True)
    (args.out_dir / MANIFEST).write_text(
        json.dumps(dict(sorted(manifest.items())), indent=2) + "\n", encoding="utf-8")
    if too_big:
        print("larger than 200 KB (lower --dpi): " + "; ".join(too_big), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
