"""Random, valid, small scenarios for the fuzzer: plain documents (docs/scenario-format.md).

Example ``index`` of run ``seed`` is drawn from ``numpy.random.default_rng([seed, index])``
alone, so any example is reproduced from the two numbers, whatever ran before it.
Obstacles are laid out in the search frame (X from the start toward the goal, Y to
its left) and converted to world coordinates, so rotated start-goal lines are
covered too. Every number is rounded to a few digits to keep the YAML readable.
Later additions draw from streams of their own (``[seed, index, 11]`` the margins,
``[seed, index, 13]`` the prisms, ``[seed, index, 13, 3]`` the time windows,
``[seed, index, 13, 5]`` windowed obstacles around the start or the goal,
``[seed, index, 17]`` pairs of obstacles that abut or overlap), so an example
without them is what it was before they existed.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FT_PER_M = 1 / 0.3048

MESH_DIR = Path(__file__).resolve().parents[2] / "src" / "traj4d" / "scenarios" / "meshes"
BUILTIN_MESHES = ("tower.stl", "octagon_tower.stl", "l_block.stl", "stepped.stl")
KINDS = ("ellipsoid", "cuboid", "cylinder", "pyramid", "mesh")
PRISM_SHAPES = ("star", "convex", "L", "U", "sliver", "collinear")
WINDOW_FORMS = ("opens", "closes", "inside", "before", "after", "short", "negative")
#: the kinds of a contact pair (a cone is a cylinder of top radius 0)
PAIR_KINDS = ("ellipsoid", "cuboid", "cylinder", "cone", "pyramid", "mesh", "prism")
#: how a pair meets: one on the other, side by side across the corridor (a wall), or
#: one sunk into the other
PAIR_FORMS = ("stack", "wall", "overlap")


@dataclass
class RunOptions:
    """How one example is planned: ``traj4d.plan`` arguments and whether the CLI runs too."""

    refine: bool = False
    weight: float | None = None
    time_limit: float = 5.0
    max_expansions: int | None = None
    cli: bool = False
    cli_args: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunOptions:
        return cls(**d)


@dataclass
class Example:
    """One generated example: the scenario document, its run options and where it came from."""

    doc: dict[str, Any]
    options: RunOptions
    seed: int
    index: int
    mesh_files: dict[str, str] = field(default_factory=dict)  # generated STL name -> path
    base_dir: str | None = None  # where relative mesh files are found (None: absolute paths)


def cli_args(o: RunOptions) -> list[str]:
    """``traj4d plan`` arguments that say what the ``plan`` arguments of ``o`` say."""
    args = ["--time-limit", str(o.time_limit), "--quiet"]
    if not o.refine:
        args.append("--no-refine")
    if o.weight is not None:
        args += ["--weight", str(o.weight)]
    if o.max_expansions is not None:
        args += ["--max-expansions", str(o.max_expansions)]
    return args


def _r(x: float, digits: int = 1) -> float:
    return float(round(float(x), digits))


class _Gen:
    def __init__(self, seed: int, index: int, workdir: Path) -> None:
        self.rng = np.random.default_rng([seed, index])
        self.workdir = workdir
        self.mesh_files: dict[str, str] = {}

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def uniform(self, lo: float, hi: float, digits: int = 1) -> float:
        return _r(self.rng.uniform(lo, hi), digits)

    def integer(self, lo: int, hi: int) -> int:
        """Uniform in [lo, hi], both included."""
        return int(self.rng.integers(lo, hi + 1))

    def pick(self, seq):
        return seq[int(self.rng.integers(len(seq)))]

    # -- the scenario --------------------------------------------------------------

    def example(self, seed: int, index: int) -> Example:
        rng = self.rng
        metric = self.chance(0.3)
        unit = 1 / FT_PER_M if metric else 1.0  # lengths are drawn in ft, then converted
        self.unit = unit
        g = 9.80665 if metric else 32.174

        v_max = self.uniform(60, 130) * unit
        v_min = 0.0
        if self.chance(0.3):
            v_min = self.uniform(0.1, 0.4, 2) * v_max
        L = self.uniform(1500, 4000, 0) * unit
        D = self.uniform(800, 2500, 0) * unit
        H = self.uniform(500, 1500, 0) * unit
        nx, ny, nh = self.integer(3, 8), self.integer(3, 8), self.integer(3, 8)
        nt = self.integer(10, 40)

        # start and goal: the goal within L of the start, in any direction
        x0, y0 = (0.0, 0.0) if self.chance(0.5) else (self.uniform(-3000, 3000) * unit,
                                                        self.uniform(-3000, 3000) * unit)
        bearing = 0.0 if self.chance(0.4) else float(rng.uniform(-math.pi, math.pi))
        dist = L if self.chance(0.6) else self.uniform(0.3, 1.0, 3) * L
        if self.chance(0.03):  # the goal in the start's cell (issue 10, item 1)
            dist = self.uniform(0.005, 0.05, 3) * L
        self.frame = (x0, y0, math.cos(bearing), math.sin(bearing))
        self.L, self.D, self.H = L, D, H
        dh = H / nh
        if self.chance(0.6):  # on a level of the plain grid
            h0 = dh * self.integer(1, nh - 1)
        else:
            h0 = self.uniform(0.1, 0.9, 3) * H
        hg = h0 if self.chance(0.5) else dh * self.integer(0, nh)
        gx, gy = self.to_world(dist, 0.0)  # the frame runs from the start to the goal

        vehicle: dict[str, Any] = {
            "v_min": _r(v_min, 2),
            "v_max": _r(v_max, 2),
            "a_min": -_r(self.uniform(0.05, 0.2, 3) * g, 4),
            "a_max": _r(self.uniform(0.05, 0.2, 3) * g, 4),
            "yaw_rate_max": self.uniform(15, 60, 0),
            "climb_rate_max": _r(self.uniform(10, 30) * unit, 2),
            "max_path_angle": self.uniform(20, 60, 0),
            "max_heading_change": self.pick([30, 45, 60, 90, 180]),
        }
        # the start speed: anywhere in [v_min, v_max], sometimes exactly at a bound
        pick = rng.random()
        if pick < 0.15:
            v0 = v_max
        elif pick < 0.25:
            v0 = v_min
        else:
            v0 = self.uniform(max(v_min, 0.3 * v_max), v_max)
        v_field_lo = v_max
        if self.chance(0.25):  # a speed field (eq. 44-45), never below its constant part
            vehicle["v_max"], v_field_lo = self.speed_field(v_max)
        if v_min > 0 and self.chance(0.2):
            vehicle["v_min"] = f"{_r(v_min, 2)} + {_r(0.1 * v_min, 2)} * abs(sin(x / {_r(L, 0)}))"
            v_min = 1.1 * v_min  # the largest it gets
        v0 = min(max(v0, v_min), v_field_lo)
        goal: dict[str, Any] = {"x": _r(gx, 2), "y": _r(gy, 2), "h": _r(hg, 2)}
        if self.chance(0.3):
            goal["v"] = v_min if self.chance(0.2) else self.uniform(v_min, v_field_lo)
            goal["v"] = _r(min(max(goal["v"], v_min), v_field_lo), 2)

        # rounding moved the goal: the length covers it (eq. 28), whatever the digits did
        L = max(L, math.ceil(math.hypot(goal["x"] - _r(x0, 2), goal["y"] - _r(y0, 2)) * 100
                             + 1) / 100)
        # time to fly there: the distance, the climb (a short hop takes a turn or two)
        span = max(dist / max(v0, 0.3 * v_max), abs(hg - h0) / vehicle["climb_rate_max"],
                   0.3 * L / v_max)
        doc: dict[str, Any] = {
            "format": 1,
            "name": f"fuzz-{seed}-{index}",
            "units": "m" if metric else "ft",
            "vehicle": vehicle,
            "start": {"x": _r(x0, 2), "y": _r(y0, 2), "h": _r(h0, 3), "v": _r(v0, 2)},
            "goal": goal,
            "space": {"length": _r(L, 2), "width": _r(D, 2), "height": _r(H, 2)},
            "grid": {
                "nx": nx, "ny": ny, "nh": nh, "nt": nt,
                "horizon": _r(span * self.uniform(1.2, 3.0, 2), 1),
                "depth": self.integer(1, 3),
            },
            "cost": {"kd": self.pick([0.5, 1.0, 0.0, 0.2]), "kt": self.pick([0.5, 1.0, 0.3])},
        }
        if self.chance(0.3):
            doc["search"] = {"dynamic_weight": {"far": self.pick([10, 100]), "near": 1,
                                                "radius": _r(0.4 * L, 1)}}
        else:
            doc["search"] = {"weight": self.pick([1, 1, 1, 2, 10, 100])}
        doc["obstacles"] = [self.obstacle(q) for q in range(self.integer(0, 4))]
        self.margins(doc, seed, index, L / 3000)
        self.prisms(doc, seed, index)
        self.windows(doc, seed, index, span)
        self.at_the_ends(doc, seed, index, span)
        self.contact_pairs(doc, seed, index, span)
        options = RunOptions(
            refine=self.chance(0.3),
            weight=self.pick([None, None, None, 1.0, 5.0]),
            time_limit=self.pick([2.0, 5.0, 5.0, 10.0]),
            max_expansions=self.pick([None] * 9 + [50]),
            cli=self.chance(0.15),
        )
        if options.cli:
            options.cli_args = cli_args(options)
        return Example(doc, options, seed, index, dict(self.mesh_files))

    @staticmethod
    def margins(doc: dict[str, Any], seed: int, index: int, s: float) -> None:
        """Safety margins (issue 11), drawn from their own stream so that the rest of
        an example is what it was before margins existed."""
        rng = np.random.default_rng([seed, index, 11])
        if rng.random() < 0.3:
            doc["safety"] = {"margin": _r(float(rng.uniform(0, 80)) * s, 2)}
        for ob in doc["obstacles"]:
            if rng.random() < 0.2:
                ob["margin"] = _r(float(rng.uniform(0, 120)) * s, 2)

    def prisms(self, doc: dict[str, Any], seed: int, index: int) -> None:
        """Prisms (issue 13), from their own stream, appended after the other obstacles
        (so the rest of an example, margins included, is what it was before them)."""
        rng = np.random.default_rng([seed, index, 13])
        if rng.random() >= 0.4:
            return
        for q in range(1 + int(rng.random() < 0.3)):
            doc["obstacles"].append(self.prism(rng, q))

    def prism(self, rng: np.random.Generator, q: int) -> dict[str, Any]:
        """One prism: a simple polygon (convex or concave) from floor to ceiling."""
        s = self.L / 3000
        shape = PRISM_SHAPES[int(rng.integers(len(PRISM_SHAPES)))]
        X = float(rng.uniform(0.2, 0.8)) * self.L
        Y = float(rng.uniform(-0.4, 0.4)) * self.D
        R = float(rng.uniform(100, 600)) * s
        local = prism_outline(rng, shape, R)
        turn = float(rng.uniform(-math.pi, math.pi))  # in the search frame
        c, n = math.cos(turn), math.sin(turn)
        poly = [[_r(w, 2) for w in self.to_world(X + a * c - b * n, Y + a * n + b * c)]
                for a, b in local]
        if rng.random() < 0.5:
            poly.reverse()  # either way round
        if rng.random() < 0.15:
            poly.append(list(poly[0]))  # closed as GeoJSON writes rings
        pick = rng.random()
        if pick < 0.4:
            floor = 0.0
        elif pick < 0.6:
            floor = -_r(float(rng.uniform(1, 200)) * s, 2)  # into the ground
        else:
            floor = _r(float(rng.uniform(0, 0.6)) * self.H, 2)
        ceiling = _r(floor + float(rng.uniform(50, 900)) * s, 2)
        if rng.random() < 0.15:
            ceiling = _r(self.H * float(rng.uniform(1.0, 1.3)), 2)  # no way over it
        ob: dict[str, Any] = {"name": f"prism-{shape}{q}", "type": "prism", "polygon": poly,
                              "floor": floor, "ceiling": max(ceiling, _r(floor + 1, 2))}
        if rng.random() < 0.2:
            ob["margin"] = _r(float(rng.uniform(0, 120)) * s, 2)
        return ob

    def windows(self, doc: dict[str, Any], seed: int, index: int, span: float) -> None:
        """``active`` windows on any obstacle (issue 13), from their own stream: windows
        that open or close mid-flight, lie wholly in it, before the start, past the
        horizon, last a moment, or start before t = 0."""
        rng = np.random.default_rng([seed, index, 13, 3])
        horizon = float(doc["grid"]["horizon"])
        for ob in doc["obstacles"]:
            if rng.random() >= 0.3:
                continue
            form = WINDOW_FORMS[int(rng.integers(len(WINDOW_FORMS)))]
            ob["active"] = window(rng, form, span, horizon)

    def at_the_ends(self, doc: dict[str, Any], seed: int, index: int, span: float) -> None:
        """Windowed obstacles around the start (there from a moment after t = 0: the
        vehicle must be clear of it by then) or the goal (gone after a while: it may
        be reached only then), from their own stream. Both are valid input: neither
        exists where and when the loader looks (the start at t = 0)."""
        rng = np.random.default_rng([seed, index, 13, 5])
        s = self.L / 3000
        for end in ("start", "goal"):
            if rng.random() >= 0.08:
                continue
            p = doc[end]
            half = [float(rng.uniform(40, 300)) * s for _ in range(3)]
            a, b = doc["start"], doc["goal"]
            if end == "goal" and math.hypot(b["x"] - a["x"], b["y"] - a["y"]) < 3 * max(half):
                continue  # it would hold the start at t = 0 too (bad input)
            if end == "start":
                window_ = [_r(float(rng.uniform(0.3, 0.5)) * span, 2), _r(3 * span, 2)]
            else:
                window_ = [_r(-float(rng.uniform(0, 20)), 2),
                           _r(float(rng.uniform(0.3, 1.2)) * span, 2)]
            ob: dict[str, Any] = {"name": f"{end}-trap", "active": window_}
            if rng.random() < 0.5:
                ob.update(type="cuboid", center=[p["x"], p["y"], p["h"]],
                          size=[_r(2 * h, 2) for h in half])
            else:
                x, y = p["x"], p["y"]
                ob.update(type="prism", floor=_r(p["h"] - half[2], 2),
                          ceiling=_r(p["h"] + half[2], 2),
                          polygon=[[_r(x - half[0], 2), _r(y - half[1], 2)],
                                   [_r(x + half[0], 2), _r(y - half[1], 2)],
                                   [_r(x, 2), _r(y + half[1], 2)]])
            doc["obstacles"].append(ob)

    def contact_pairs(self, doc: dict[str, Any], seed: int, index: int, span: float) -> None:
        """Pairs of obstacles that abut or overlap (a seam is no passage), from their own
        stream, appended last: any kind with any kind, stacked, side by side across the
        corridor from the ground up, or sunk into each other; sometimes one slides
        along the contact, sometimes both have time windows (sharing an instant or
        not)."""
        rng = np.random.default_rng([seed, index, 17])
        if rng.random() >= 0.35:
            return
        s = self.L / 3000
        form = PAIR_FORMS[int(rng.integers(len(PAIR_FORMS)))]
        kinds = [PAIR_KINDS[int(rng.integers(len(PAIR_KINDS)))] for _ in range(2)]
        X = float(rng.uniform(0.25, 0.75)) * self.L
        half = float(rng.uniform(60, 300)) * s  # half the footprint's side
        if form == "wall":  # side by side across the whole corridor, from the ground up
            top = float(rng.uniform(0.3, 1.0)) * self.H
            w = 0.5 * self.D + 10 * s
            boxes = [(X, -0.5 * w, half, 0.5 * w, 0.0, top), (X, 0.5 * w, half, 0.5 * w, 0.0, top)]
            kinds = ["cuboid" if k not in ("cuboid", "prism") else k for k in kinds]
        else:
            Y = float(rng.uniform(-0.3, 0.3)) * self.D
            low = 0.0 if rng.random() < 0.4 else float(rng.uniform(0, 0.4)) * self.H
            mid = low + float(rng.uniform(80, 500)) * s
            sunk = float(rng.uniform(5, 60)) * s if form == "overlap" else 0.0
            high = mid + float(rng.uniform(80, 500)) * s
            boxes = [(X, Y, half, half, low, mid), (X, Y, half, half, mid - sunk, high)]
        moving = rng.random() < 0.25
        windows = rng.random() < 0.25
        shared = rng.random() < 0.5
        horizon = float(doc["grid"]["horizon"])
        windows_end = 0.0
        _, _, c, n = self.frame
        for q, (kind, box) in enumerate(zip(kinds, boxes, strict=True)):
            ob = self.pair_member(kind, box, q)
            if moving and q == 1 and kind != "prism":  # slides along the frame's X
                anchor = next(k for k in ("center", "base", "position") if k in ob)
                speed = float(rng.uniform(-3, 3)) * s
                ob[anchor][0] = f"{ob[anchor][0]!r} + {speed * c!r} * t"
                ob[anchor][1] = f"{ob[anchor][1]!r} + {speed * n!r} * t"
            if windows:
                on = _r(float(rng.uniform(0, 0.5)) * span, 2)
                if q == 1 and not shared:  # opens after the other closes
                    on = _r(windows_end + float(rng.uniform(0.01, 0.2)) * span, 2)
                off = _r(on + float(rng.uniform(0.2, 1.5)) * span, 2)
                windows_end = off
                ob["active"] = [on, off if off <= horizon * 3 else _r(horizon * 3, 2)]
            doc["obstacles"].append(ob)

    def pair_member(self, kind: str, box: tuple[float, ...], q: int) -> dict[str, Any]:
        """One obstacle of a contact pair filling the frame box ``(X, Y, half_x, half_y,
        floor, top)`` (its footprint about (X, Y), aligned with the frame). Its numbers
        are not rounded: two members must meet exactly, whatever the frame's turn."""
        X, Y, hx, hy, lo, hi = box
        x, y = self.to_world(X, Y)
        mid, tall = 0.5 * (lo + hi), hi - lo
        _, _, c, n = self.frame
        psi = -math.degrees(math.atan2(n, c))  # the frame's turn, as a heading
        ob: dict[str, Any] = {"name": f"pair-{kind}{q}", "type": "cylinder" if kind == "cone"
                              else kind}
        if kind == "ellipsoid":
            ob.update(center=[x, y, mid], semi_axes=[hx, hy, tall / 2],
                      psi=psi)
        elif kind == "cuboid":
            ob.update(center=[x, y, mid], size=[2 * hx, 2 * hy, tall], psi=psi)
        elif kind in ("cylinder", "cone"):
            r = min(hx, hy)
            ob.update(base=[x, y, lo], radius_bottom=r,
                      radius_top=0.0 if kind == "cone" else r, height=tall)
        elif kind == "pyramid":
            ob.update(base=[x, y, lo], base_size=[2 * hx, 2 * hy],
                      height=tall, psi=psi)
        elif kind == "mesh":
            import trimesh

            mesh = trimesh.creation.box(extents=[2 * hx, 2 * hy, hi - lo])
            name = f"pair-{len(self.mesh_files)}.stl"
            path = self.workdir / name
            path.parent.mkdir(parents=True, exist_ok=True)
            mesh.export(path)
            self.mesh_files[name] = str(path)
            ob.update(file=str(path), position=[x, y, mid], scale=1.0, psi=psi)
        else:
            corners = [(X - hx, Y - hy), (X + hx, Y - hy), (X + hx, Y + hy), (X - hx, Y + hy)]
            ob.update(polygon=[list(self.to_world(a, b)) for a, b in corners],
                      floor=lo, ceiling=hi)
        return ob

    def speed_field(self, v_max: float) -> tuple[str, float]:
        """A v_max expression in x, y, h and its smallest value over the space."""
        L, D, H = self.L, self.D, self.H
        form = self.integer(0, 3)
        if form == 0:  # the paper's example 4: faster toward the sides
            return f"{_r(v_max, 2)} + {_r(v_max, 2)} * abs(2 * y / {_r(D, 1)})", v_max
        if form == 1:  # slower higher up, never below half
            return f"max({_r(0.5 * v_max, 2)}, {_r(v_max, 2)} - {_r(0.5 * v_max / H, 5)} * h)", (
                0.5 * v_max
            )
        if form == 2:  # a wave along x
            return f"{_r(v_max, 2)} + {_r(0.3 * v_max, 2)} * sin(x / {_r(L / 3, 1)})", 0.7 * v_max
        return f"min({_r(1.5 * v_max, 2)}, {_r(v_max, 2)} + abs(x - y) / 50)", v_max

    def to_world(self, X: float, Y: float) -> tuple[float, float]:
        x0, y0, c, s = self.frame
        return x0 + X * c - Y * s, y0 + X * s + Y * c

    def moving(self, value: float, scale: float, axis_speed: float) -> Any:
        """``value``, or an expression in t around it (drift or oscillation)."""
        if self.chance(0.5):
            return f"{_r(value, 2)} + {_r(axis_speed, 3)} * t"
        return f"{_r(value, 2)} + {_r(scale, 2)} * sin({self.uniform(0.02, 0.3, 3)} * t)"

    def size(self, value: float) -> Any:
        """A positive size, or one that changes with time and stays positive."""
        if not self.chance(0.15):
            return _r(value, 2)
        if self.chance(0.5):
            amp, w = self.uniform(0.1, 0.6, 2), self.uniform(0.05, 0.3, 3)
            return f"{_r(value, 2)} * (1 + {amp} * sin({w} * t))"
        return f"{_r(0.5 * value, 2)} + {_r(value / 60, 4)} * t"

    def angle(self) -> Any:
        if self.chance(0.5):
            return 0.0
        if self.chance(0.15):
            return f"{self.uniform(-30, 30, 0)} + {self.uniform(-5, 5, 2)} * t"
        return self.uniform(-90, 90, 0)

    def obstacle(self, q: int) -> dict[str, Any]:
        u = self.unit
        kind = self.pick(KINDS)
        X = self.uniform(0.2, 0.8, 3) * self.L
        Y = self.uniform(-0.4, 0.4, 3) * self.D
        wx, wy = self.to_world(X, Y)
        base_h = 0.0 if self.chance(0.5) else self.uniform(0, 0.6, 3) * self.H
        ob: dict[str, Any] = {"name": f"{kind}{q}", "type": kind}
        s = self.L / 3000  # obstacle sizes scale with the space
        if kind == "ellipsoid":
            ob["center"] = [wx, wy, base_h]
            ob["semi_axes"] = [self.size(self.uniform(80, 500) * s) for _ in range(3)]
            for k in ("phi", "theta", "psi"):
                ob[k] = self.angle()
        elif kind == "cuboid":
            ob["center"] = [wx, wy, base_h]
            ob["size"] = [self.size(self.uniform(100, 900) * s) for _ in range(3)]
            for k in ("phi", "theta", "psi"):
                ob[k] = self.angle()
        elif kind == "cylinder":
            ob["base"] = [wx, wy, base_h]
            r = self.uniform(60, 400) * s
            ob["radius_bottom"] = self.size(r)
            ob["radius_top"] = 0.0 if self.chance(0.3) else self.size(self.uniform(0.3, 1.5, 2) * r)
            ob["height"] = self.size(self.uniform(100, 900) * s)
            for k in ("phi", "theta"):
                ob[k] = self.angle()
        elif kind == "pyramid":
            ob["base"] = [wx, wy, base_h]
            ob["base_size"] = [self.size(self.uniform(100, 800) * s) for _ in range(2)]
            ob["height"] = self.size(self.uniform(100, 900) * s)
            for k in ("phi", "theta", "psi"):
                ob[k] = self.angle()
        else:
            ob["file"], scale = self.mesh_file()
            ob["position"] = [wx, wy, base_h]
            ob["scale"] = _r(scale * s, 4)  # s carries the unit
            for k in ("phi", "theta", "psi"):
                ob[k] = self.angle() if self.chance(0.4) else 0.0
        anchor = next(k for k in ("center", "base", "position") if k in ob)
        ob[anchor] = [_r(c, 2) for c in ob[anchor]]
        if self.chance(0.35):  # a mover: expressions in t or a timed track
            T = 60.0
            speed = self.uniform(-25, 25) * u
            if self.chance(0.35):
                p = ob.pop(anchor)
                rows = [[0.0, *p]]
                for k in range(self.integer(1, 3)):
                    t = (k + 1) * self.uniform(15, 50, 0)
                    rows.append([
                        _r(rows[-1][0] + t, 1),
                        _r(p[0] + self.uniform(-600, 600) * s, 2),
                        _r(p[1] + self.uniform(-600, 600) * s, 2),
                        _r(max(0.0, p[2] + self.uniform(-100, 100) * s), 2),
                    ])
                ob["track"] = rows
            else:
                axis = self.integer(0, 2)
                amp = self.uniform(100, 600) * s if axis < 2 else self.uniform(20, 150) * s
                ob[anchor][axis] = self.moving(ob[anchor][axis], amp, speed if axis < 2 else
                                               speed / 5)
                if self.chance(0.3):
                    other = 1 - axis if axis < 2 else 0
                    ob[anchor][other] = self.moving(ob[anchor][other], amp, speed * T / 100)
        return {k: (_r(v, 3) if isinstance(v, float) else v) for k, v in ob.items()}

    def mesh_file(self) -> tuple[str, float]:
        """A built-in mesh, or a trimesh-made closed mesh written to the work folder."""
        if self.chance(0.6):
            return str(MESH_DIR / self.pick(BUILTIN_MESHES)), self.uniform(0.5, 1.5, 2)
        import trimesh

        shape = self.integer(0, 2)
        if shape == 0:
            mesh = trimesh.creation.box(extents=[self.uniform(100, 500) for _ in range(3)])
        elif shape == 1:
            mesh = trimesh.creation.cylinder(radius=self.uniform(60, 300),
                                             height=self.uniform(100, 600), sections=12)
        else:
            mesh = trimesh.creation.icosphere(subdivisions=1, radius=self.uniform(80, 300))
        mesh.apply_translation([0.0, 0.0, -float(mesh.bounds[0][2])])  # rests on its base
        name = f"gen-{len(self.mesh_files)}-{shape}.stl"
        path = self.workdir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        mesh.export(path)
        self.mesh_files[name] = str(path)
        return str(path), 1.0


def prism_outline(rng: np.random.Generator, shape: str, R: float) -> list[tuple[float, float]]:
    """A simple polygon of about radius ``R`` about the origin (ccw), of ``shape``."""
    if shape in ("star", "convex"):
        k = int(rng.integers(3, 11))
        while True:  # sorted angles whose gaps stay below a half turn: star-shaped
            ang = np.sort(rng.uniform(0, 2 * math.pi, k))
            gaps = np.diff(np.append(ang, ang[0] + 2 * math.pi))
            if gaps.max() < 0.9 * math.pi and gaps.min() > 0.05:
                break
        rad = np.full(k, R) if shape == "convex" else R * rng.uniform(0.2, 1.0, k)
        return [(float(r * math.cos(a)), float(r * math.sin(a)))
                for a, r in zip(ang, rad, strict=True)]
    if shape == "sliver":  # a wall thinner than any grid cell, or a needle
        w = R * float(rng.uniform(0.002, 0.05))
        if rng.random() < 0.5:
            return [(-R, -w), (R, -w), (R, w), (-R, w)]
        return [(-R, 0.0), (R, -w), (R, w)]
    a, b = R * float(rng.uniform(0.2, 0.8)), R * float(rng.uniform(0.2, 0.8))
    if shape == "L":
        return [(-R, -R), (R, -R), (R, -R + b), (-R + a, -R + b), (-R + a, R), (-R, R)]
    if shape == "U":
        return [(-R, -R), (R, -R), (R, R), (R - a / 2, R), (R - a / 2, -R + b),
                (-R + a / 2, -R + b), (-R + a / 2, R), (-R, R)]
    # collinear: a rectangle with extra vertices on its sides
    f = float(rng.uniform(0.3, 1.0))
    return [(-R, -f * R), (0.0, -f * R), (R, -f * R), (R, 0.0), (R, f * R),
            (R / 3, f * R), (-R, f * R)]


def window(rng: np.random.Generator, form: str, span: float, horizon: float) -> list[float]:
    """``[t_on, t_off]`` of ``form`` (:data:`WINDOW_FORMS`) for a flight of about ``span``."""
    def u(lo: float, hi: float) -> float:
        return _r(float(rng.uniform(lo, hi)), 2)

    if form == "opens":
        on = u(0.05, 0.9) * span
        return [_r(on, 2), _r(on + u(1.0, 3.0) * horizon, 2)]
    if form == "closes":
        return [u(-20, 0), _r(u(0.05, 0.9) * span, 2)]
    if form == "inside":
        on = u(0.05, 0.7) * span
        return [_r(on, 2), _r(on + u(0.05, 0.5) * span, 2)]
    if form == "before":
        on = u(-100, -5)
        return [on, _r(on + u(0.5, 4.9), 2)]
    if form == "after":
        on = _r(horizon + u(0.01, 50), 2)
        return [on, _r(on + u(1, 100), 2)]
    if form == "short":
        on = u(-1, 1.2 * span)
        return [on, _r(on + u(0.01, 0.5), 2)]
    on = u(-50, -0.01)  # negative t_on, open at the start
    return [on, _r(u(0.1, 2.0) * span, 2)]


def generate(seed: int, index: int, workdir: Path) -> Example:
    """Example ``index`` of the run with ``seed`` (generated meshes go to ``workdir``)."""
    sub = Path(workdir) / f"meshes-{seed}-{index}"
    return _Gen(seed, index, sub).example(seed, index)
