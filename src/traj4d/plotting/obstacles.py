"""Obstacles drawn into the figure: surfaces in the 3-D view, footprints in the top view.

How a fixed obstacle looks is decided in one place, :func:`look_of`: one that is
always there solid grey, one with a time window faded, hatched and in its own
colour (:mod:`.windows`). Moving obstacles are drawn at every snapshot time inside
their window, lighter and in the snapshot's colour, labelled with the time.

Each obstacle is drawn as its own collections (gid ``obstacle:NAME``), except in a
world of more than :data:`~.labels.MAX_NAMED` fixed obstacles (a city): there
those always there (and not asked to be drawn ``apart``) are one collection in
each view (gid ``obstacles``), since matplotlib's cost is per collection; its 3-D
view then draws by z-order, the paths over the buildings (one collection is
depth-sorted as a whole, which would hide the paths behind all of it). Faces
wholly on or under the ground (h = 0) are never drawn: nothing above the ground
sees them.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .labels import MAX_NAMED, draw_names, short_names
from .snapshots import fmt_t, snapshot_colors
from .surfaces import Surface, obstacle_surface
from .windows import (
    WINDOWED_ALPHA_3D,
    WINDOWED_ALPHA_TOP,
    WINDOWED_EDGE_STYLE,
    WINDOWED_HATCH,
    window_colors,
    windowed_label,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..geometry.motion import ObstacleSpec
    from ..scenario import Scenario
    from .layout import Bounds

OBSTACLE_COLOR = "#7f8c9a"
OBSTACLE_ALPHA_3D = 0.55
OBSTACLE_ALPHA_TOP = 0.45
SNAPSHOT_ALPHA_3D = 0.25
SNAPSHOT_ALPHA_TOP = 0.22
_LIGHT = np.array([-0.45, -0.55, 0.70]) / np.linalg.norm([-0.45, -0.55, 0.70])


@dataclass(frozen=True)
class Look:
    """How a fixed obstacle is drawn: its colour, its opacity in each view, the top
    view's hatch and edge line style, its place in the drawing order."""

    color: str
    alpha_3d: float
    alpha_top: float
    hatch: str | None = None
    linestyle: str = "-"
    zorder: float = 1.0


ALWAYS = Look(OBSTACLE_COLOR, OBSTACLE_ALPHA_3D, OBSTACLE_ALPHA_TOP)


def look_of(spec: ObstacleSpec, colors: dict[str, str]) -> Look:
    """The look of a fixed obstacle: :data:`ALWAYS` without a time window; faded,
    hatched and dashed in its window colour (``colors``, :func:`window_colors`) with one."""
    if spec.active is None:
        return ALWAYS
    return Look(colors[spec.name], WINDOWED_ALPHA_3D, WINDOWED_ALPHA_TOP,
                hatch=WINDOWED_HATCH, linestyle=WINDOWED_EDGE_STYLE, zorder=1.1)


def shaded(color, polys: list[np.ndarray], alpha: float) -> np.ndarray:
    """(n, 4) face colours lit from the south-west and above (outward normals)."""
    from matplotlib.colors import to_rgba

    first = np.array([p[:3] for p in polys], float).reshape(-1, 3, 3)
    normals = np.cross(first[:, 1] - first[:, 0], first[:, 2] - first[:, 1])
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    unit = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0)
    light = 0.55 + 0.45 * np.clip(unit @ _LIGHT, -1.0, 1.0)  # 0.1 .. 1.0
    rgba = np.tile(np.array(to_rgba(color)), (len(polys), 1))
    rgba[:, :3] = np.clip(rgba[:, :3] * light[:, None], 0.0, 1.0)
    rgba[:, 3] = alpha
    return rgba


def above_ground(polygons: list[np.ndarray]) -> list[np.ndarray]:
    """The faces not wholly on or under the ground, clipped to it (h >= 0)."""
    out = []
    for p in polygons:
        if np.all(p[:, 2] <= 0):
            continue
        q = p.copy()
        q[:, 2] = np.maximum(q[:, 2], 0.0)
        out.append(q)
    return out


def add_faces_3d(ax, polys: list[np.ndarray], colors: np.ndarray, gid: str, *,
                 linewidth: float = 0.2):
    """One Poly3DCollection of world faces ``polys`` in ``colors`` (None when empty)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if not polys:
        return None
    coll = Poly3DCollection(polys, facecolors=colors, edgecolors=colors, linewidths=linewidth)
    coll.set_gid(gid)
    ax.add_collection3d(coll)
    return coll


def draw_surface_3d(ax: Axes, surf: Surface, *, color, alpha: float, gid: str):
    """``surf`` in the 3-D view, lit, above the ground; its collection (None if none)."""
    polys = above_ground(surf.polygons)
    return add_faces_3d(ax, polys, shaded(color, polys, alpha) if polys else None, gid)


def footprint_polys(surf: Surface, look_color, alpha: float, *, edged: bool = False
                    ) -> tuple[list[np.ndarray], list[tuple], list[tuple], list[float]]:
    """A footprint as (polygons, face colours, edge colours, line widths): a convex
    solid's hull, translucent and edged; every face of another, blended toward white
    (overlapping faces would stack their transparency), unedged unless ``edged`` (its
    walls then draw its outline)."""
    from matplotlib.colors import to_rgba

    polys = surf.footprint()
    if surf.convex:
        return polys, [to_rgba(look_color, alpha)], [to_rgba(look_color, 0.9)], [0.8]
    rgba = np.array(to_rgba(look_color))
    face = tuple(rgba[:3] * alpha + (1 - alpha)) + (1.0,)
    n = len(polys)
    if edged:
        return polys, [face] * n, [to_rgba(look_color, 0.9)] * n, [0.8] * n
    return polys, [face] * n, [(0.0, 0.0, 0.0, 0.0)] * n, [0.0] * n


def draw_footprint(ax: Axes, surf: Surface, *, color, alpha: float, gid: str, zorder=1.0,
                   hatch: str | None = None, linestyle: str = "-"):
    """``surf``'s footprint in the top view as one PolyCollection (returned); a hatched
    one is edged whatever its solid."""
    from matplotlib.collections import PolyCollection

    polys, faces, edges, widths = footprint_polys(surf, color, alpha, edged=hatch is not None)
    coll = PolyCollection(polys, facecolors=faces, edgecolors=edges, linewidths=widths,
                          zorder=zorder, hatch=hatch, linestyles=linestyle)
    coll.set_gid(gid)
    ax.add_collection(coll)
    return coll


def draw_obstacles(ax3, axt, scenario: Scenario, times: np.ndarray, bounds: Bounds, *,
                   apart: Collection[str] = ()) -> None:
    """Fixed obstacles once (each as :func:`look_of` says, windowed ones named with
    their window in the legend), moving ones at the snapshot times inside their window,
    and the names. ``apart``: obstacles drawn in their own collections even in a
    crowd (callers restyle them). ``ax3`` ``None``: the top view only."""
    short = short_names(o.name for o in scenario.obstacles)
    colors = window_colors(scenario)
    horizon = float(scenario.grid.horizon)
    fixed = [o for o in scenario.obstacles if o.is_fixed]
    crowd = len(fixed) > MAX_NAMED
    merged = [o for o in fixed if crowd and o.active is None and o.name not in apart]
    if merged:
        _draw_merged(ax3, axt, merged, bounds)
    names: list[tuple[np.ndarray, str]] = []
    in_merged = {id(o) for o in merged}
    for spec in fixed:
        if id(spec) in in_merged:
            continue
        surf = obstacle_surface(spec, 0.0)
        bounds.add(surf.vertices)
        look = look_of(spec, colors)
        gid = f"obstacle:{spec.name}"
        if ax3 is not None:
            draw_surface_3d(ax3, surf, color=look.color, alpha=look.alpha_3d, gid=gid)
        coll = draw_footprint(axt, surf, color=look.color, alpha=look.alpha_top, gid=gid,
                              zorder=look.zorder, hatch=look.hatch, linestyle=look.linestyle)
        if spec.active is not None:
            coll.set_label(windowed_label(spec, short[spec.name], horizon))
        if spec.name:
            names.append((surf.vertices[:, :2].mean(axis=0), short[spec.name]))
    for spec in scenario.obstacles:
        if not spec.is_fixed:
            _draw_snapshots(ax3, axt, spec, short[spec.name], times, bounds, horizon)
    draw_names(axt, names)


def _draw_merged(ax3, axt, specs: list[ObstacleSpec], bounds: Bounds) -> None:
    """Obstacles that look alike (:data:`ALWAYS`) as one collection in each view."""
    from matplotlib.collections import PolyCollection

    faces_3d: list[np.ndarray] = []
    foot, face_c, edge_c, widths = [], [], [], []
    for spec in specs:
        surf = obstacle_surface(spec, 0.0)
        bounds.add(surf.vertices)
        faces_3d.extend(above_ground(surf.polygons))
        p, f, e, w = footprint_polys(surf, ALWAYS.color, ALWAYS.alpha_top)
        foot += p
        face_c += f
        edge_c += e
        widths += w
    if ax3 is not None and faces_3d:
        add_faces_3d(ax3, faces_3d, shaded(ALWAYS.color, faces_3d, ALWAYS.alpha_3d),
                     "obstacles")
        # one collection is depth-sorted as a whole, so the paths would sink behind the
        # whole city: the 3-D view draws by z-order instead, the obstacles under the paths
        ax3.computed_zorder = False
    coll = PolyCollection(foot, facecolors=face_c, edgecolors=edge_c, linewidths=widths,
                          zorder=ALWAYS.zorder)
    coll.set_gid("obstacles")
    coll.set_label(f"{len(specs):,} obstacles")
    axt.add_collection(coll)


def _draw_snapshots(ax3, axt, spec: ObstacleSpec, short: str, times: np.ndarray,
                    bounds: Bounds, horizon: float) -> None:
    """A moving obstacle at each snapshot time inside its window (at t = 0, in one
    colour, with no snapshot times), each labelled with its time (the first with its
    name); a windowed one's first snapshot carries its window in the legend."""
    colors = snapshot_colors(len(times))
    when = times if len(times) else np.zeros(1)
    cols = colors if len(times) else ["tab:purple"]
    shown = [(t, c) for t, c in zip(when, cols, strict=True) if spec.active_at(float(t))]
    for i, (t, col) in enumerate(shown):
        surf = obstacle_surface(spec, float(t))
        bounds.add(surf.vertices)
        gid = f"snapshot:{spec.name}:t={t:g}"
        if ax3 is not None:
            draw_surface_3d(ax3, surf, color=col, alpha=SNAPSHOT_ALPHA_3D, gid=gid)
        coll = draw_footprint(axt, surf, color=col, alpha=SNAPSHOT_ALPHA_TOP, gid=gid,
                              zorder=1.5)
        if i == 0 and spec.active is not None:
            coll.set_label(windowed_label(spec, short, horizon))
        c = surf.vertices[:, :2].mean(axis=0)
        text = f"{short}\nt = {fmt_t(t)}" if i == 0 else f"t = {fmt_t(t)}"
        axt.text(c[0], c[1], text, ha="center", va="center", fontsize=7, color="0.1",
                 zorder=2.6, gid=f"snapshot-label:{spec.name}:t={t:g}")
