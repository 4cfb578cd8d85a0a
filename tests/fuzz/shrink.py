"""Shrink a failing example to a small one that fails the same way.

A greedy pass over simplifications that know the scenario format: drop an
obstacle, drop its time window, simplify a prism's polygon, stop a mover (its
t = 0 pose), zero an angle, freeze a size that changes with time, drop the goal
speed, the speed fields and ``v_min``, make the grid coarser, plain weights and
cost, plain run options, rounder numbers. A candidate is kept when it still
fails with the same kind; a candidate the loader refuses does not fail that
way, so it is never kept. Each pass restarts from the first simplification
after a success, until a whole pass keeps none or the budget of runs or seconds
is spent. Shrinking is greedy, not optimal: every kept step is one
property-preserving simplification, which is what a fixture needs.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

from .check import DEFAULT_BUDGET, Budget, Outcome, run_example
from .generate import Example, RunOptions, cli_args

Candidate = tuple[str, dict[str, Any], RunOptions]

ANCHORS = ("center", "base", "position")
SIZE_KEYS = ("semi_axes", "size", "base_size", "radius_bottom", "radius_top", "height")
ANGLES = ("phi", "theta", "psi")


def _at_zero(value: Any, variables: tuple[str, ...] = ("t",), **at: float) -> Any:
    """The number an expression string takes at ``t = 0`` (or ``at``); numbers unchanged."""
    if not isinstance(value, str):
        return value
    from traj4d.expressions import parse_expression

    expr = parse_expression(value, variables, {"g": 32.174})
    point = {k: at.get(k, 0.0) for k in variables}
    return round(float(expr.evaluate(**point)), 4)


def _round(value: Any) -> Any:
    """Numbers at 2 significant digits fewer, expressions and the rest unchanged."""
    if isinstance(value, bool) or not isinstance(value, float):
        return value
    if value == 0 or not math.isfinite(value):
        return value
    digits = max(0, 2 - int(math.floor(math.log10(abs(value)))))
    out = round(value, digits)
    return float(int(out)) if out == int(out) else out


def _map_numbers(doc: Any, f: Callable[[Any], Any], skip: tuple[str, ...] = ()) -> Any:
    if isinstance(doc, dict):
        return {k: (v if k in skip else _map_numbers(v, f, skip)) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_map_numbers(v, f, skip) for v in doc]
    return f(doc)


def candidates(doc: dict[str, Any], opts: RunOptions, kind: str) -> Iterator[Candidate]:
    """Simplifications of (doc, opts), the likeliest to keep a failure first."""
    obstacles = doc.get("obstacles") or []
    for i in range(len(obstacles)):
        d = copy.deepcopy(doc)
        del d["obstacles"][i]
        yield f"drop obstacle {i}", d, opts
    if opts.refine and kind != "verify_refined":
        o = replace(opts, refine=False)
        yield "no refinement", doc, _cli(o)
    if opts.cli and kind != "cli":
        yield "no CLI run", doc, replace(opts, cli=False, cli_args=[])
    if opts.max_expansions is not None:
        yield "no expansion limit", doc, _cli(replace(opts, max_expansions=None))
    if opts.weight is not None:
        yield "the scenario's weight", doc, _cli(replace(opts, weight=None))
    if doc.get("search") != {"weight": 1}:
        d = copy.deepcopy(doc)
        d["search"] = {"weight": 1}
        yield "weight 1", d, opts
    for i, ob in enumerate(obstacles):
        if "active" in ob:
            d = copy.deepcopy(doc)
            del d["obstacles"][i]["active"]
            yield f"obstacle {i}: always there (no window)", d, opts
        if "polygon" in ob:
            for label, poly in _simpler_polygons(ob["polygon"]):
                d = copy.deepcopy(doc)
                d["obstacles"][i]["polygon"] = poly
                yield f"obstacle {i}: {label}", d, opts
        if "track" in ob and _anchor_keys(ob["type"]):
            d = copy.deepcopy(doc)
            o = d["obstacles"][i]
            anchor = next(a for a in ANCHORS if a in _anchor_keys(o["type"]))
            o[anchor] = list(o.pop("track")[0][1:])
            yield f"obstacle {i}: track -> its first point", d, opts
        for key in ANCHORS:
            if key in ob and any(isinstance(c, str) for c in ob[key]):
                d = copy.deepcopy(doc)
                d["obstacles"][i][key] = [_at_zero(c) for c in ob[key]]
                yield f"obstacle {i}: static {key}", d, opts
        for key in SIZE_KEYS:
            value = ob.get(key)
            if isinstance(value, list) and any(isinstance(c, str) for c in value):
                d = copy.deepcopy(doc)
                d["obstacles"][i][key] = [_at_zero(c) for c in value]
                yield f"obstacle {i}: constant {key}", d, opts
            elif isinstance(value, str):
                d = copy.deepcopy(doc)
                d["obstacles"][i][key] = _at_zero(value)
                yield f"obstacle {i}: constant {key}", d, opts
        for key in ANGLES:
            if key in ob and ob[key] != 0:
                d = copy.deepcopy(doc)
                del d["obstacles"][i][key]
                yield f"obstacle {i}: no {key}", d, opts
    if doc["goal"].get("v") is not None:
        d = copy.deepcopy(doc)
        del d["goal"]["v"]
        yield "no goal speed", d, opts
    veh = doc["vehicle"]
    s = doc["start"]
    for key in ("v_max", "v_min"):
        if isinstance(veh[key], str):
            d = copy.deepcopy(doc)
            d["vehicle"][key] = _at_zero(veh[key], ("x", "y", "h"), x=s["x"], y=s["y"], h=s["h"])
            yield f"constant {key}", d, opts
    if veh["v_min"] != 0:
        d = copy.deepcopy(doc)
        d["vehicle"]["v_min"] = 0
        yield "v_min 0", d, opts
    grid = doc["grid"]
    for key in ("nx", "ny", "nh", "nt", "depth"):
        n = int(grid[key])
        for m in sorted({1, n // 2, (3 * n) // 4, n - 1}):  # big steps first
            if 1 <= m < n:
                d = copy.deepcopy(doc)
                d["grid"][key] = m
                yield f"grid.{key} {m}", d, opts
    if doc["cost"] != {"kd": 0.5, "kt": 0.5}:
        d = copy.deepcopy(doc)
        d["cost"] = {"kd": 0.5, "kt": 0.5}
        yield "cost 0.5, 0.5", d, opts
    rounded = _map_numbers(doc, _round, skip=("format", "name", "units"))
    if rounded != doc:
        yield "rounder numbers", rounded, opts


def _simpler_polygons(poly: list[list[float]]) -> Iterator[tuple[str, list[list[float]]]]:
    """A prism's outline made simpler: its bounding rectangle, without its closing
    repetition, without one vertex (a candidate that is no longer simple is refused by
    the loader, so it is never kept)."""
    xs, ys = [p[0] for p in poly], [p[1] for p in poly]
    box = [[min(xs), min(ys)], [max(xs), min(ys)], [max(xs), max(ys)], [min(xs), max(ys)]]
    if sorted(map(tuple, poly)) != sorted(map(tuple, box)):
        yield "polygon -> its bounding rectangle", box
    if len(poly) > 3 and poly[0] == poly[-1]:
        yield "polygon not closed by a repetition", poly[:-1]
    elif len(poly) > 3:
        for k in range(len(poly)):
            yield f"polygon without vertex {k}", poly[:k] + poly[k + 1:]


def _anchor_keys(kind: str) -> tuple[str, ...]:
    return {"ellipsoid": ("center",), "cuboid": ("center",), "cylinder": ("base",),
            "pyramid": ("base",), "mesh": ("position",)}.get(kind, ())


def _cli(o: RunOptions) -> RunOptions:
    """Options with CLI arguments that say the same as the ``plan`` arguments."""
    return replace(o, cli_args=cli_args(o)) if o.cli else o


def shrink(
    ex: Example,
    kind: str,
    workdir: Path,
    *,
    max_runs: int = 60,
    max_seconds: float = 300.0,
    budget: Budget = DEFAULT_BUDGET,
    log: Callable[[str], None] | None = None,
) -> tuple[Example, Outcome | None, list[str]]:
    """The smallest example found that still fails with ``kind``, its outcome, the steps kept."""
    t0 = time.monotonic()
    best, best_out, steps, runs = ex, None, [], 0
    progress = True
    while progress:
        progress = False
        for label, doc, opts in candidates(best.doc, best.options, kind):
            if runs >= max_runs or time.monotonic() - t0 > max_seconds:
                return best, best_out, steps
            runs += 1
            cand = replace(best, doc=doc, options=opts)
            out = run_example(cand, Path(workdir) / f"shrink-{runs}", budget)
            if kind in out.kinds:
                best, best_out = cand, out
                steps.append(label)
                if log:
                    log(f"  kept: {label}")
                progress = True
                break
    return best, best_out, steps
