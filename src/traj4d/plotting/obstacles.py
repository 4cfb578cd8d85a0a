"""Obstacles drawn into the figure: surfaces in the 3-D view, footprints in the top view.

Static obstacles once, with their names; moving ones at every snapshot time,
lighter and in the snapshot's colour, labelled with the time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .snapshots import fmt_t, snapshot_colors
from .surfaces import Surface, obstacle_surface

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..scenario import Scenario
    from .layout import Bounds

OBSTACLE_COLOR = "#7f8c9a"
OBSTACLE_ALPHA_3D = 0.55
OBSTACLE_ALPHA_TOP = 0.45
SNAPSHOT_ALPHA_3D = 0.25
SNAPSHOT_ALPHA_TOP = 0.22
_LIGHT = np.array([-0.45, -0.55, 0.70]) / np.linalg.norm([-0.45, -0.55, 0.70])


def shaded(color, polys: list[np.ndarray], alpha: float) -> np.ndarray:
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


def draw_surface_3d(ax: Axes, surf: Surface, *, color, alpha: float, gid: str) -> None:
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
    colors = shaded(color, polys, alpha)
    coll = Poly3DCollection(polys, facecolors=colors, edgecolors=colors, linewidths=0.2)
    coll.set_gid(gid)
    ax.add_collection3d(coll)


def draw_footprint(ax: Axes, surf: Surface, *, color, alpha: float, gid: str, zorder=1.0):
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


def draw_obstacles(ax3, axt, scenario: Scenario, times: np.ndarray, bounds: Bounds) -> None:
    """Static obstacles once, moving ones at every snapshot time; a fixed obstacle with a
    time window once too, its window beside its name, a moving one only at the
    snapshot times inside its window. ``ax3`` ``None``: the top view only."""
    colors = snapshot_colors(len(times))
    names: list[tuple[np.ndarray, str]] = []
    for spec in scenario.obstacles:
        if spec.is_fixed:
            surf = obstacle_surface(spec, 0.0)
            bounds.add(surf.vertices)
            if ax3 is not None:
                draw_surface_3d(ax3, surf, color=OBSTACLE_COLOR, alpha=OBSTACLE_ALPHA_3D,
                                gid=f"obstacle:{spec.name}")
            draw_footprint(
                axt,
                surf,
                color=OBSTACLE_COLOR,
                alpha=OBSTACLE_ALPHA_TOP,
                gid=f"obstacle:{spec.name}",
            )
            if spec.name:
                names.append((surf.vertices[:, :2].mean(axis=0), spec.name + window_note(spec)))
            continue
        when = times if len(times) else np.zeros(1)
        cols = colors if len(times) else ["tab:purple"]
        shown = [(t, c) for t, c in zip(when, cols, strict=True) if spec.active_at(float(t))]
        for i, (t, col) in enumerate(shown):
            surf = obstacle_surface(spec, float(t))
            bounds.add(surf.vertices)
            gid = f"snapshot:{spec.name}:t={t:g}"
            if ax3 is not None:
                draw_surface_3d(ax3, surf, color=col, alpha=SNAPSHOT_ALPHA_3D, gid=gid)
            draw_footprint(axt, surf, color=col, alpha=SNAPSHOT_ALPHA_TOP, gid=gid, zorder=1.5)
            c = surf.vertices[:, :2].mean(axis=0)
            text = (f"{spec.name}{window_note(spec)}\nt = {fmt_t(t)}" if i == 0
                    else f"t = {fmt_t(t)}")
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
    draw_names(axt, names)


def window_note(spec) -> str:
    """`` (t_on..t_off s)`` for an obstacle with a time window, else ``""``."""
    if spec.active is None:
        return ""
    return f" ({fmt_t(spec.active[0])[:-2]}..{fmt_t(spec.active[1])})"


#: beyond this many static obstacles (a city) their names would only hide the map
MAX_NAMED = 40


def draw_names(ax, names: list[tuple[np.ndarray, str]]) -> None:
    """Static obstacles' names at their footprints; names of coincident ones stacked
    (none for a world of more than ``MAX_NAMED`` obstacles)."""
    if not names or len(names) > MAX_NAMED:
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
