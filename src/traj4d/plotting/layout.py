"""The figure's frame: axes limits and labels, the search space, start and goal,
the speed limits and the title.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .labels import add_key, place_names
from .windows import shade_windows

if TYPE_CHECKING:
    from ..result import Result
    from ..scenario import Scenario
    from ..trajectory import Trajectory

ZOOM_3D = 1.7
SPACE_STYLE = dict(color="0.45", ls=":", lw=1.0)


class Bounds:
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


def setup_3d(ax, bounds: Bounds, units: str) -> None:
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
    ax.set_box_aspect(tuple(aspect), zoom=ZOOM_3D)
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


def setup_top(ax, units: str) -> None:
    u = f" [{units}]" if units else ""
    ax.set_xlabel(f"x east{u}")
    ax.set_ylabel(f"y north{u}")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.4, alpha=0.5)


def space_corners(scenario: Scenario) -> np.ndarray:
    """(4, 2) corners of the search rectangle (eq. 26-31), oriented start -> goal."""
    return scenario.search_grid.corners()


def draw_space(ax3, axt, scenario: Scenario, bounds: Bounds, *, box: bool) -> None:
    c = space_corners(scenario)
    ring = np.vstack([c, c[:1]])
    axt.plot(ring[:, 0], ring[:, 1], gid="space", label="search space", **SPACE_STYLE)
    h = scenario.space.height
    ax3.plot(ring[:, 0], ring[:, 1], np.zeros(len(ring)), gid="space", **SPACE_STYLE)
    bounds.add(np.column_stack([c, np.zeros(4)]))
    if box:
        ax3.plot(ring[:, 0], ring[:, 1], np.full(len(ring), h), **SPACE_STYLE)
        for p in c:
            ax3.plot([p[0], p[0]], [p[1], p[1]], [0.0, h], **SPACE_STYLE)
        bounds.add(np.column_stack([c, np.full(4, h)]))


def draw_endpoints(ax3, axt, start, goal, *, goal_label: str) -> None:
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


def draw_speed_limits(ax, scenario: Scenario, best: Trajectory) -> None:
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


def finish_panels(fig, axes, bounds: Bounds, units: str, scenario: Scenario | None,
                  flown: Trajectory, *, title: str, top_title: str = "top view") -> None:
    """The four panels' axes, labels, grids and legends, and the figure's title (the
    speed panel's limits along ``flown`` when there is a scenario)."""
    ax3, axt, axh, axv = axes
    setup_3d(ax3, bounds, units)
    ax3.set_title("3-D view", fontsize=10)
    setup_top(axt, units)
    axt.set_title(top_title, fontsize=10)
    if scenario is not None and not flown.is_empty:
        shade_windows((axh, axv), scenario, (float(flown.t[0]), float(flown.t[-1])))
    top_legend(axt)
    u = f" [{units}]" if units else ""
    axh.set_xlabel("time [s]")
    axh.set_ylabel(f"altitude{u}")
    axh.set_title("altitude", fontsize=10)
    # plain numbers: an offset ("1e-6+6e1") makes a level flight look like a climb
    axh.ticklabel_format(axis="y", useOffset=False, style="plain")
    axv.set_xlabel("time [s]")
    axv.set_ylabel(f"speed [{units}/s]" if units else "speed")
    axv.set_title("speed", fontsize=10)
    if scenario is not None:
        draw_speed_limits(axv, scenario, flown)
    for ax in (axh, axv):
        ax.grid(True, lw=0.4, alpha=0.5)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    fig.suptitle(title, fontsize=11)


def top_legend(axt) -> None:
    """The top view's legend beside it, the numbered key of the names that would have
    overprinted (:func:`~.labels.place_names`) at its end; call it once the limits are
    final (after :func:`setup_top` and everything drawn)."""
    add_key(axt, place_names(axt))
    axt.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.85)


def title_lines(result: Result, scenario: Scenario | None) -> str:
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


def new_figure(figsize):
    from matplotlib.figure import Figure

    # fixed margins rather than a layout engine: constrained layout costs about
    # a second per draw here (it measures every tick label twice)
    return Figure(figsize=figsize)
