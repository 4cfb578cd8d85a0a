"""The two figures: :func:`plot_result` (four panels) and :func:`plot_scenario`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .layout import (
    Bounds,
    draw_endpoints,
    draw_space,
    finish_panels,
    new_figure,
    setup_3d,
    setup_top,
    title_lines,
    top_legend,
)
from .obstacles import draw_obstacles
from .snapshots import N_SNAPSHOTS, draw_vehicle_snapshots, snapshot_times

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..result import Result
    from ..scenario import Scenario

LABEL_COARSE = "coarse (A*)"
LABEL_REFINED = "refined"

COARSE_STYLE = dict(color="tab:blue", ls="--", lw=1.3, marker="o", ms=3.5, label=LABEL_COARSE)
REFINED_STYLE = dict(color="tab:red", ls="-", lw=2.2, label=LABEL_REFINED)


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
    fig = new_figure((13, 12.5))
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
    bounds = Bounds()

    if scenario is not None:
        draw_space(ax3, axt, scenario, bounds, box=False)
        draw_obstacles(ax3, axt, scenario, times_arr, bounds)

    for traj, style, gid in (
        (result.coarse, COARSE_STYLE, "coarse"),
        (result.refined, REFINED_STYLE, "refined"),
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
        draw_endpoints(ax3, axt, (s.x, s.y, s.h), (g.x, g.y, g.h), goal_label="goal")
        bounds.add(np.array([[s.x, s.y, s.h], [g.x, g.y, g.h]]))
    elif not best.is_empty:
        draw_endpoints(ax3, axt, best.points[0], best.points[-1], goal_label="end")

    # the vehicle at the snapshot times, beside the moving obstacles at those times
    draw_vehicle_snapshots(ax3, axt, axh, axv, best, times_arr, bounds)
    _mark_closest_approach(ax3, axt, axh, result, units)

    finish_panels(fig, (ax3, axt, axh, axv), bounds, units, scenario, best,
                  title=title_lines(result, scenario))
    return fig


def _mark_closest_approach(ax3, axt, axh, result: Result, units: str) -> None:
    """A marker where the flown trajectory comes closest to an obstacle (its metrics)."""
    best = result.best
    kind = "coarse" if best is result.coarse else "refined"
    m = result.metrics.get(kind, {}) if isinstance(result.metrics, dict) else {}
    if best.is_empty or m.get("clearance") is None or m.get("clearance_time") is None:
        return
    t = float(m["clearance_time"])
    x, y, h = best.position_at(np.array([t]))[0]
    label = (f"closest approach: {m['clearance']:.1f}{' ' + units if units else ''}"
             f" from {m['clearance_obstacle']!r} at t {t:.1f} s")
    style = dict(marker="X", color="crimson", markersize=9, markeredgecolor="black",
                 linestyle="none", zorder=6)
    axt.plot([x], [y], gid="closest", label=label, **style)
    ax3.plot([x], [y], [h], gid="closest", **style)
    axh.plot([t], [h], gid="closest", **style)


def plot_scenario(scenario: Scenario, *, times: Sequence[float] | None = None) -> Figure:
    """The problem alone: obstacles, start, goal and the search space (3-D and top view).

    Moving obstacles are drawn at ``times`` (default: 4 times over the horizon).
    Axes labelled ``"3d"`` and ``"top"``.
    """
    if times is None:
        moving = any(not o.is_fixed for o in scenario.obstacles)
        times_arr = (
            np.linspace(0.0, float(scenario.grid.horizon), N_SNAPSHOTS) if moving else np.zeros(0)
        )
    else:
        times_arr = np.asarray(times, float).ravel()
    fig = new_figure((13, 9))
    gs = fig.add_gridspec(
        2, 1, height_ratios=[5.2, 3.4], left=0.07, right=0.84, bottom=0.07, top=0.93, hspace=0.2
    )
    ax3 = fig.add_subplot(gs[0], projection="3d", label="3d")
    axt = fig.add_subplot(gs[1], label="top")
    bounds = Bounds()
    draw_space(ax3, axt, scenario, bounds, box=True)
    draw_obstacles(ax3, axt, scenario, times_arr, bounds)
    s, g = scenario.start, scenario.goal
    draw_endpoints(ax3, axt, (s.x, s.y, s.h), (g.x, g.y, g.h), goal_label="goal")
    bounds.add(np.array([[s.x, s.y, s.h], [g.x, g.y, g.h]]))
    setup_3d(ax3, bounds, scenario.units)
    setup_top(axt, scenario.units)
    top_legend(axt)
    fig.suptitle(
        f"{scenario.name}: {len(scenario.obstacles)} obstacles, "
        f"space {scenario.space.length:g} x {scenario.space.width:g} x "
        f"{scenario.space.height:g} {scenario.units}",
        fontsize=11,
    )
    return fig
