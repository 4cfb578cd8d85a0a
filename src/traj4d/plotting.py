"""Pictures of scenarios and results, in the style of the paper's Fig. 10-14.

:func:`plot_result` draws one figure with four panels: a 3-D view, a top view
(x east, y north, equal aspect), altitude against time and speed against time.
Obstacles are drawn as surfaces (3-D) and filled footprints (top view); the
coarse A* path with markers and a dashed line, the refined one as a solid line.
Moving obstacles are drawn at a few *snapshot* times, lighter, each beside the
vehicle's position at the same time (:meth:`Trajectory.position_at`) and
labelled with that time. :func:`plot_scenario` draws the problem alone.

matplotlib is imported inside the functions only (never at module import), no
function calls ``show()``, and the figures are plain
:class:`matplotlib.figure.Figure` objects not registered with pyplot: save them
with ``fig.savefig(...)`` or display them in a notebook.

The obstacle surfaces are built here from the :class:`ObstacleSpec` at a time
``t`` (pure numpy, coarse enough to draw fast), with the paper's rotation
``R = T(phi) T(theta) T(psi)`` (eq. 2-5) mapping world offsets to the principal
frame, so ``world = anchor + R.T @ local``. Artists carry gids so tests and
callers can find them: ``"coarse"``, ``"refined"``, ``"start"``, ``"goal"``,
``"obstacle:NAME"``, ``"snapshot:NAME:t=T"``, ``"vehicle:t=T"``, and the axes
labels ``"3d"``, ``"top"``, ``"altitude"``, ``"speed"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .geometry.motion import ObstacleSpec
    from .result import Result
    from .scenario import Scenario
    from .trajectory import Trajectory

__all__ = [
    "LABEL_COARSE",
    "LABEL_REFINED",
    "obstacle_surface",
    "plot_result",
    "plot_scenario",
    "rotation_matrix",
    "snapshot_times",
]

LABEL_COARSE = "coarse (A*)"
LABEL_REFINED = "refined"
N_SNAPSHOTS = 4

_COARSE_STYLE = dict(color="tab:blue", ls="--", lw=1.3, marker="o", ms=3.5, label=LABEL_COARSE)
_REFINED_STYLE = dict(color="tab:red", ls="-", lw=2.2, label=LABEL_REFINED)
_OBSTACLE_COLOR = "#7f8c9a"
_OBSTACLE_ALPHA_3D = 0.55
_OBSTACLE_ALPHA_TOP = 0.45
_SNAPSHOT_ALPHA_3D = 0.25
_SNAPSHOT_ALPHA_TOP = 0.22
_ZOOM_3D = 1.7
_SPACE_STYLE = dict(color="0.45", ls=":", lw=1.0)


# --------------------------------------------------------------------------- geometry


def rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """``R = T(phi) T(theta) T(psi)`` (eq. 2-5): world offsets -> principal frame, the
    geometry's own rotation, so drawings and collision checks agree by construction.

    ``[X, Y, H] = R @ [x - xc, y - yc, h - hc]``; hence ``world = anchor + R.T @ local``.
    """
    from .geometry.frames import rotation

    return np.asarray(rotation(phi, theta, psi), dtype=float)


@dataclass(frozen=True)
class Surface:
    """An obstacle's surface at one time, for drawing.

    ``polygons``: list of (k, 3) world vertex arrays, outward (counter-clockwise
    seen from outside). ``convex``: the solid is convex, so its top-view
    footprint is the convex hull of the projected vertices.
    """

    name: str
    polygons: list[np.ndarray]
    convex: bool

    @property
    def vertices(self) -> np.ndarray:
        """(n, 3) all polygon vertices."""
        return np.concatenate(self.polygons, axis=0)

    def footprint(self) -> list[np.ndarray]:
        """Top-view polygons ((k, 2) arrays): one hull if convex, else every face."""
        if self.convex:
            return [_convex_hull_2d(self.vertices[:, :2])]
        return [p[:, :2] for p in self.polygons]


def _at(f: Any, t: float) -> float:
    return float(np.broadcast_to(np.asarray(f.value(np.array([float(t)])), float), (1,))[0])


def _ellipsoid_local(a: float, b: float, c: float, n_lat: int = 10, n_lon: int = 20):
    u = np.linspace(0.0, math.pi, n_lat + 1)[1:-1]  # polar angle, poles excluded
    w = np.linspace(0.0, 2 * math.pi, n_lon, endpoint=False)
    su, cu = np.sin(u)[:, None], np.cos(u)[:, None]
    rings = np.stack(
        [a * su * np.cos(w), b * su * np.sin(w), c * cu * np.ones_like(w)], axis=-1
    )  # (n_lat-1, n_lon, 3)
    top, bottom = np.array([0.0, 0.0, c]), np.array([0.0, 0.0, -c])
    polys: list[np.ndarray] = []
    nxt = np.roll(np.arange(n_lon), -1)
    for j in range(n_lon):
        polys.append(np.stack([top, rings[0, j], rings[0, nxt[j]]]))
    for i in range(rings.shape[0] - 1):
        for j in range(n_lon):
            k = nxt[j]
            polys.append(np.stack([rings[i, j], rings[i + 1, j], rings[i + 1, k], rings[i, k]]))
    for j in range(n_lon):
        polys.append(np.stack([rings[-1, j], bottom, rings[-1, nxt[j]]]))
    return polys


def _cuboid_local(a: float, b: float, c: float):
    x, y, z = a / 2, b / 2, c / 2
    v = np.array(
        [[-x, -y, -z], [x, -y, -z], [x, y, -z], [-x, y, -z],
         [-x, -y, z], [x, -y, z], [x, y, z], [-x, y, z]]
    )  # fmt: skip
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return [v[list(f)] for f in faces]


def _frustum_local(r_bottom: float, r_top: float, height: float, n: int = 28):
    w = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    ring = np.stack([np.cos(w), np.sin(w), np.zeros_like(w)], axis=-1)
    bot = ring * [r_bottom, r_bottom, 0.0]
    top = ring * [r_top, r_top, 0.0] + [0.0, 0.0, height]
    polys = []
    for j in range(n):
        k = (j + 1) % n
        if r_top > 0:
            polys.append(np.stack([bot[j], bot[k], top[k], top[j]]))
        else:
            polys.append(np.stack([bot[j], bot[k], top[j]]))
    if r_top > 0:
        polys.append(top.copy())
    if r_bottom > 0:
        polys.append(bot[::-1].copy())
    return polys


def _pyramid_local(a: float, b: float, height: float):
    x, y = a / 2, b / 2
    base = np.array([[-x, -y, 0.0], [x, -y, 0.0], [x, y, 0.0], [-x, y, 0.0]])
    apex = np.array([0.0, 0.0, height])
    polys = [base[::-1].copy()]
    for k in range(4):
        polys.append(np.stack([base[k], base[(k + 1) % 4], apex]))
    return polys


def obstacle_surface(spec: ObstacleSpec, t: float = 0.0) -> Surface:
    """The surface of ``spec`` at time ``t`` as world-frame polygons."""
    anchor = np.array([_at(f, t) for f in spec.anchor])
    dims = [_at(f, t) for f in spec.dims]
    phi, theta, psi = (_at(f, t) for f in spec.angles)
    if spec.kind == "cylinder":
        psi = 0.0  # eq. 8: cylinders take phi and theta only
    rot = rotation_matrix(phi, theta, psi)
    convex = True
    if spec.kind == "ellipsoid":
        local = _ellipsoid_local(*dims[:3])
    elif spec.kind == "cuboid":
        local = _cuboid_local(*dims[:3])
    elif spec.kind == "cylinder":
        local = _frustum_local(*dims[:3])
    elif spec.kind == "pyramid":
        local = _pyramid_local(*dims[:3])
    elif spec.kind == "mesh":
        if spec.mesh is None:
            raise ValueError(f"mesh obstacle {spec.name!r} carries no mesh")
        scale = dims[0] if dims else 1.0
        verts = np.asarray(spec.mesh.vertices, float) * scale
        faces = np.asarray(spec.mesh.faces, int)
        world = anchor + verts @ rot  # row form of anchor + R.T @ v
        return Surface(spec.name, list(world[faces]), convex=False)
    else:
        raise ValueError(f"unknown obstacle kind {spec.kind!r}")
    return Surface(spec.name, [anchor + p @ rot for p in local], convex=convex)


def _convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """(k, 2) hull vertices, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(np.round(np.asarray(points, float), 9), axis=0)
    if len(pts) <= 2:
        return pts

    def half(seq):
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2:
                o, a = out[-2], out[-1]
                if (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0]) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _space_corners(scenario: Scenario) -> np.ndarray:
    """(4, 2) corners of the search rectangle (eq. 26-31), oriented start -> goal."""
    return scenario.search_grid.corners()


def snapshot_times(
    result: Result | None, scenario: Scenario | None, n: int = N_SNAPSHOTS
) -> np.ndarray:
    """Default snapshot times: ``n`` times spread over the flight (0 to its end).

    Empty when nothing moves (no scenario, or only static obstacles). Without a
    trajectory the scenario's horizon is spread instead.
    """
    if scenario is None or all(o.is_static for o in scenario.obstacles):
        return np.zeros(0)
    end = result.best.duration if result is not None else 0.0
    if end <= 0:
        end = float(scenario.grid.horizon)
    return np.linspace(0.0, end, n)


# --------------------------------------------------------------------------- drawing


def _snapshot_colors(k: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(0.1 + 0.75 * (i / (k - 1) if k > 1 else 0.0)) for i in range(k)]


_LIGHT = np.array([-0.45, -0.55, 0.70]) / np.linalg.norm([-0.45, -0.55, 0.70])


def _shaded(color, polys: list[np.ndarray], alpha: float) -> np.ndarray:
    """(n, 4) face colours lit from the south-west and above (outward normals)."""
    from matplotlib.colors import to_rgba

    normals = np.array([np.cross(p[1] - p[0], p[2] - p[1]) for p in polys])
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    unit = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0)
    light = 0.55 + 0.45 * np.clip(unit @ _LIGHT, -1.0, 1.0)  # 0.1 .. 1.0
    rgba = np.tile(np.array(to_rgba(color)), (len(polys), 1))
    rgba[:, :3] = np.clip(rgba[:, :3] * light[:, None], 0.0, 1.0)
    rgba[:, 3] = alpha
    return rgba


def _draw_surface_3d(ax: Axes, surf: Surface, *, color, alpha: float, gid: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    polys = []
    for p in surf.polygons:
        if np.all(p[:, 2] <= 0):
            continue  # wholly under the ground (h = 0)
        q = p.copy()
        q[:, 2] = np.maximum(q[:, 2], 0.0)
        polys.append(q)
    if not polys:
        return
    colors = _shaded(color, polys, alpha)
    coll = Poly3DCollection(polys, facecolors=colors, edgecolors=colors, linewidths=0.2)
    coll.set_gid(gid)
    ax.add_collection3d(coll)


def _draw_footprint(ax: Axes, surf: Surface, *, color, alpha: float, gid: str, zorder=1.0):
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgba

    polys = surf.footprint()
    if surf.convex:
        coll = PolyCollection(
            polys,
            facecolors=[to_rgba(color, alpha)],
            edgecolors=[to_rgba(color, 0.9)],
            linewidths=0.8,
            zorder=zorder,
        )
    else:
        # overlapping faces: blend toward white instead of stacking transparency
        rgba = np.array(to_rgba(color))
        face = tuple(rgba[:3] * alpha + (1 - alpha)) + (1.0,)
        coll = PolyCollection(polys, facecolors=[face], edgecolors="none", zorder=zorder)
    coll.set_gid(gid)
    ax.add_collection(coll)
    return coll


def _fmt_t(t: float) -> str:
    return f"{t:.0f} s" if abs(t - round(t)) < 0.05 or abs(t) >= 100 else f"{t:.1f} s"


class _Bounds:
    """Running (min, max) of the drawn world points, for the axes limits."""

    def __init__(self) -> None:
        self.lo = np.full(3, np.inf)
        self.hi = np.full(3, -np.inf)

    def add(self, pts: np.ndarray) -> None:
        pts = np.asarray(pts, float).reshape(-1, 3)
        if len(pts):
            self.lo = np.minimum(self.lo, pts.min(axis=0))
            self.hi = np.maximum(self.hi, pts.max(axis=0))

    @property
    def empty(self) -> bool:
        return not np.all(np.isfinite(self.lo))


def _setup_3d(ax, bounds: _Bounds, units: str) -> None:
    lo, hi = bounds.lo.copy(), bounds.hi.copy()
    if bounds.empty:
        lo, hi = np.zeros(3), np.ones(3)
    lo[2] = 0.0  # the ground is h = 0; surfaces are clipped there
    span = np.maximum(hi - lo, 1e-9)
    pad = 0.03 * span
    pad[2] = 0.0
    hi[2] = hi[2] + 0.12 * span[2]
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_zlim(lo[2], hi[2])
    span = np.array([hi[0] - lo[0] + 2 * pad[0], hi[1] - lo[1] + 2 * pad[1], hi[2] - lo[2]])
    aspect = np.maximum(span / span.max(), 0.22)  # altitude exaggerated when flat
    ax.set_box_aspect(tuple(aspect), zoom=_ZOOM_3D)
    ax.view_init(elev=28, azim=-62)
    # a 3-D axes is a square in its panel; a long, flat space drawn zoomed spills
    # out of that square into the panel's free width, so do not clip to it
    for art in (*ax.lines, *ax.collections, *ax.texts):
        art.set_clip_on(False)
        art.set_in_layout(False)
    u = f" [{units}]" if units else ""
    ax.set_xlabel(f"x east{u}")
    ax.set_ylabel(f"y north{u}")
    ax.set_zlabel(f"altitude{u}")


def _setup_top(ax, units: str) -> None:
    u = f" [{units}]" if units else ""
    ax.set_xlabel(f"x east{u}")
    ax.set_ylabel(f"y north{u}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.4, alpha=0.5)


def _draw_obstacles(ax3, axt, scenario: Scenario, times: np.ndarray, bounds: _Bounds) -> int:
    """Static obstacles once, moving ones at every snapshot time. Returns the moving count."""
    colors = _snapshot_colors(len(times))
    moving = 0
    names: list[tuple[np.ndarray, str]] = []
    for spec in scenario.obstacles:
        if spec.is_static:
            surf = obstacle_surface(spec, 0.0)
            bounds.add(surf.vertices)
            _draw_surface_3d(
                ax3,
                surf,
                color=_OBSTACLE_COLOR,
                alpha=_OBSTACLE_ALPHA_3D,
                gid=f"obstacle:{spec.name}",
            )
            _draw_footprint(
                axt,
                surf,
                color=_OBSTACLE_COLOR,
                alpha=_OBSTACLE_ALPHA_TOP,
                gid=f"obstacle:{spec.name}",
            )
            if spec.name:
                names.append((surf.vertices[:, :2].mean(axis=0), spec.name))
            continue
        moving += 1
        when = times if len(times) else np.zeros(1)
        cols = colors if len(times) else ["tab:purple"]
        for i, (t, col) in enumerate(zip(when, cols, strict=True)):
            surf = obstacle_surface(spec, float(t))
            bounds.add(surf.vertices)
            gid = f"snapshot:{spec.name}:t={t:g}"
            _draw_surface_3d(ax3, surf, color=col, alpha=_SNAPSHOT_ALPHA_3D, gid=gid)
            _draw_footprint(axt, surf, color=col, alpha=_SNAPSHOT_ALPHA_TOP, gid=gid, zorder=1.5)
            c = surf.vertices[:, :2].mean(axis=0)
            text = f"{spec.name}\nt = {_fmt_t(t)}" if i == 0 else f"t = {_fmt_t(t)}"
            axt.text(
                c[0],
                c[1],
                text,
                ha="center",
                va="center",
                fontsize=7,
                color="0.1",
                zorder=2.6,
                gid=f"snapshot-label:{spec.name}:t={t:g}",
            )
    _draw_names(axt, names)
    return moving


def _draw_names(ax, names: list[tuple[np.ndarray, str]]) -> None:
    """Static obstacles' names at their footprints; names of coincident ones stacked."""
    if not names:
        return
    pts = np.array([c for c, _ in names])
    close = 0.02 * max(float(np.ptp(pts[:, 0])), float(np.ptp(pts[:, 1])), 1.0)
    groups: list[tuple[np.ndarray, list[str]]] = []
    for c, name in names:
        for gc, members in groups:
            if np.linalg.norm(gc - c) <= close:
                members.append(name)
                break
        else:
            groups.append((c, [name]))
    for c, members in groups:
        ax.text(
            c[0],
            c[1],
            "\n".join(members),
            ha="center",
            va="center",
            fontsize=7,
            color="0.15",
            zorder=2.5,
            gid="name:" + "+".join(members),
        )


def _draw_space(ax3, axt, scenario: Scenario, bounds: _Bounds, *, box: bool) -> None:
    c = _space_corners(scenario)
    ring = np.vstack([c, c[:1]])
    axt.plot(ring[:, 0], ring[:, 1], gid="space", label="search space", **_SPACE_STYLE)
    h = scenario.space.height
    ax3.plot(ring[:, 0], ring[:, 1], np.zeros(len(ring)), gid="space", **_SPACE_STYLE)
    bounds.add(np.column_stack([c, np.zeros(4)]))
    if box:
        ax3.plot(ring[:, 0], ring[:, 1], np.full(len(ring), h), **_SPACE_STYLE)
        for p in c:
            ax3.plot([p[0], p[0]], [p[1], p[1]], [0.0, h], **_SPACE_STYLE)
        bounds.add(np.column_stack([c, np.full(4, h)]))


def _draw_endpoints(ax3, axt, start, goal, *, goal_label: str) -> None:
    for p, label, style in (
        (start, "start", dict(marker="^", color="tab:green", ms=10)),
        (goal, goal_label, dict(marker="*", color="gold", ms=15)),
    ):
        if p is None:
            continue
        axt.plot(
            [p[0]], [p[1]], ls="none", mec="k", mew=0.8, zorder=5, label=label, gid=label, **style
        )
        ax3.plot(
            [p[0]],
            [p[1]],
            [p[2]],
            ls="none",
            mec="k",
            mew=0.8,
            zorder=5,
            label=label,
            gid=label,
            **style,
        )


def _draw_speed_limits(ax, scenario: Scenario, best: Trajectory) -> None:
    """v_max / v_min: a level line when constant, else the field along the flown path."""
    style = dict(color="0.4", ls="-.", lw=0.9)
    for field, name in ((scenario.vehicle.v_max, "v max"), (scenario.vehicle.v_min, "v min")):
        if field.is_constant:
            if name == "v max" or field.constant > 0:
                ax.axhline(field.constant, label=name, gid=name, **style)
        elif not best.is_empty:
            values = np.broadcast_to(field.value(best.x, best.y, best.h), best.t.shape)
            if name == "v max" or np.any(values > 0):
                ax.plot(best.t, values, label=f"{name} along path", gid=name, **style)


def _title_lines(result: Result, scenario: Scenario | None) -> str:
    name = scenario.name if scenario is not None else result.scenario
    units = scenario.units if scenario is not None else ""
    head = f"{name}   status: {result.status}"
    if result.status != "ok" and result.message:
        msg = result.message if len(result.message) <= 80 else result.message[:77] + "..."
        head += f" ({msg})"
    parts = []
    for key, traj in (("coarse", result.coarse), ("refined", result.refined)):
        if traj.is_empty:
            continue
        m = result.metrics.get(key) if isinstance(result.metrics, dict) else None
        m = dict(m) if isinstance(m, dict) else {}
        m.setdefault("time", traj.duration)
        m.setdefault("distance", traj.distance)
        if "cost" not in m and scenario is not None:
            m["cost"] = traj.cost(scenario.cost.kd, scenario.cost.kt)
        unit = f" {units}" if units else ""
        text = f"{key}: flight {m['time']:.1f} s, distance {m['distance']:,.0f}{unit}"
        if "cost" in m:
            text += f", cost {m['cost']:,.1f}"
        parts.append(text)
    if not parts:
        parts.append("no trajectory")
    return head + "\n" + "    |    ".join(parts)


def _new_figure(figsize):
    from matplotlib.figure import Figure

    # fixed margins rather than a layout engine: constrained layout costs about
    # a second per draw here (it measures every tick label twice)
    return Figure(figsize=figsize)


def plot_result(
    result: Result, scenario: Scenario | None = None, *, times: Sequence[float] | None = None
) -> Figure:
    """One figure of a planning result: 3-D view, top view, altitude and speed vs time.

    ``scenario`` adds the obstacles, the search rectangle, the scenario's start
    and goal, and the cost for the title; without it only the paths are drawn.
    ``times``: snapshot times at which moving obstacles and the vehicle are
    drawn together (default: :func:`snapshot_times`, 4 times over the flight when
    something moves, none otherwise); pass ``[]`` for none. Returns the Figure
    (axes labelled ``"3d"``, ``"top"``, ``"altitude"``, ``"speed"``); never shows it.
    """
    times_arr = (
        snapshot_times(result, scenario) if times is None else np.asarray(times, float).ravel()
    )
    units = scenario.units if scenario is not None else ""
    fig = _new_figure((13, 12.5))
    gs = fig.add_gridspec(
        3,
        2,
        height_ratios=[5.2, 3.4, 2.6],
        left=0.07,
        right=0.84,
        bottom=0.05,
        top=0.92,
        hspace=0.32,
        wspace=0.22,
    )
    ax3 = fig.add_subplot(gs[0, :], projection="3d", label="3d")
    axt = fig.add_subplot(gs[1, :], label="top")
    axh = fig.add_subplot(gs[2, 0], label="altitude")
    axv = fig.add_subplot(gs[2, 1], label="speed", sharex=axh)
    bounds = _Bounds()

    if scenario is not None:
        _draw_space(ax3, axt, scenario, bounds, box=False)
        _draw_obstacles(ax3, axt, scenario, times_arr, bounds)

    for traj, style, gid in (
        (result.coarse, _COARSE_STYLE, "coarse"),
        (result.refined, _REFINED_STYLE, "refined"),
    ):
        if traj.is_empty:
            continue
        bounds.add(traj.points)
        z = 4.0 if gid == "coarse" else 3.0
        axt.plot(traj.x, traj.y, gid=gid, zorder=z, **style)
        ax3.plot(traj.x, traj.y, traj.h, gid=gid, **style)
        axh.plot(traj.t, traj.h, gid=gid, zorder=z, **style)
        axv.plot(traj.t, traj.v, gid=gid, zorder=z, **style)

    best = result.best
    if scenario is not None:
        s, g = scenario.start, scenario.goal
        _draw_endpoints(ax3, axt, (s.x, s.y, s.h), (g.x, g.y, g.h), goal_label="goal")
        bounds.add(np.array([[s.x, s.y, s.h], [g.x, g.y, g.h]]))
    elif not best.is_empty:
        _draw_endpoints(ax3, axt, best.points[0], best.points[-1], goal_label="end")

    # the vehicle at the snapshot times, beside the moving obstacles at those times
    if len(times_arr):
        colors = _snapshot_colors(len(times_arr))
        pos = best.position_at(times_arr) if not best.is_empty else None
        for i, (t, col) in enumerate(zip(times_arr, colors, strict=True)):
            axh.axvline(t, color=col, lw=1.0, ls=":", zorder=0.5)
            axv.axvline(t, color=col, lw=1.0, ls=":", zorder=0.5)
            if pos is None:
                continue
            p = pos[i]
            kw = dict(ls="none", marker="o", ms=8, mfc=col, mec="k", mew=0.8)
            axt.plot(
                [p[0]],
                [p[1]],
                zorder=6,
                gid=f"vehicle:t={t:g}",
                label="vehicle at snapshot times" if i == 0 else "_nolegend_",
                **kw,
            )
            axt.annotate(
                f"t = {_fmt_t(t)}",
                (p[0], p[1]),
                xytext=(6, 7),
                textcoords="offset points",
                fontsize=8,
                color="k",
                zorder=6,
                bbox=dict(boxstyle="round,pad=0.15", fc=col, alpha=0.35, lw=0),
                gid=f"vehicle-label:t={t:g}",
            )
            ax3.plot([p[0]], [p[1]], [p[2]], gid=f"vehicle:t={t:g}", **kw)
            ax3.text(
                p[0],
                p[1],
                p[2] + 0.04 * max(bounds.hi[2] - bounds.lo[2], 1.0),
                _fmt_t(t),
                fontsize=7,
                gid=f"vehicle-label:t={t:g}",
            )

    _setup_3d(ax3, bounds, units)
    ax3.set_title("3-D view", fontsize=10)
    _setup_top(axt, units)
    axt.set_title("top view", fontsize=10)
    axt.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.85)

    u = f" [{units}]" if units else ""
    axh.set_xlabel("time [s]")
    axh.set_ylabel(f"altitude{u}")
    axh.set_title("altitude", fontsize=10)
    axv.set_xlabel("time [s]")
    axv.set_ylabel(f"speed [{units}/s]" if units else "speed")
    axv.set_title("speed", fontsize=10)
    if scenario is not None:
        _draw_speed_limits(axv, scenario, best)
    for ax in (axh, axv):
        ax.grid(True, lw=0.4, alpha=0.5)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    fig.suptitle(_title_lines(result, scenario), fontsize=11)
    return fig


def plot_scenario(scenario: Scenario, *, times: Sequence[float] | None = None) -> Figure:
    """The problem alone: obstacles, start, goal and the search space (3-D and top view).

    Moving obstacles are drawn at ``times`` (default: 4 times over the horizon).
    Axes labelled ``"3d"`` and ``"top"``.
    """
    if times is None:
        moving = any(not o.is_static for o in scenario.obstacles)
        times_arr = (
            np.linspace(0.0, float(scenario.grid.horizon), N_SNAPSHOTS) if moving else np.zeros(0)
        )
    else:
        times_arr = np.asarray(times, float).ravel()
    fig = _new_figure((13, 9))
    gs = fig.add_gridspec(
        2, 1, height_ratios=[5.2, 3.4], left=0.07, right=0.84, bottom=0.07, top=0.93, hspace=0.2
    )
    ax3 = fig.add_subplot(gs[0], projection="3d", label="3d")
    axt = fig.add_subplot(gs[1], label="top")
    bounds = _Bounds()
    _draw_space(ax3, axt, scenario, bounds, box=True)
    _draw_obstacles(ax3, axt, scenario, times_arr, bounds)
    s, g = scenario.start, scenario.goal
    _draw_endpoints(ax3, axt, (s.x, s.y, s.h), (g.x, g.y, g.h), goal_label="goal")
    bounds.add(np.array([[s.x, s.y, s.h], [g.x, g.y, g.h]]))
    _setup_3d(ax3, bounds, scenario.units)
    _setup_top(axt, scenario.units)
    axt.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.85)
    fig.suptitle(
        f"{scenario.name}: {len(scenario.obstacles)} obstacles, "
        f"space {scenario.space.length:g} x {scenario.space.width:g} x "
        f"{scenario.space.height:g} {scenario.units}",
        fontsize=11,
    )
    return fig
