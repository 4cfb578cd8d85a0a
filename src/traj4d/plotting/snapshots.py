"""Snapshots of a flight past moving obstacles: when, in which colour, labelled how.

Moving obstacles are drawn at a few snapshot times (:mod:`.obstacles`), each
beside the vehicle's position at the same time (:func:`draw_vehicle_snapshots`,
:meth:`Trajectory.position_at`), all in one colour per time.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..result import Result
    from ..scenario import Scenario
    from ..trajectory import Trajectory
    from .layout import Bounds

N_SNAPSHOTS = 4


def snapshot_times(
    result: Result | None, scenario: Scenario | None, n: int = N_SNAPSHOTS
) -> np.ndarray:
    """Default snapshot times: ``n`` times spread over the flight (0 to its end).

    Empty when nothing moves (no scenario, or only fixed obstacles: a fixed one with a
    time window is drawn once, its window shaded on the time panels). Without a
    trajectory the scenario's horizon is spread instead.
    """
    if scenario is None or all(o.is_fixed for o in scenario.obstacles):
        return np.zeros(0)
    end = result.best.duration if result is not None else 0.0
    if end <= 0:
        end = float(scenario.grid.horizon)
    return np.linspace(0.0, end, n)


def snapshot_colors(k: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(0.1 + 0.75 * (i / (k - 1) if k > 1 else 0.0)) for i in range(k)]


def fmt_t(t: float) -> str:
    return f"{t:.0f} s" if abs(t - round(t)) < 0.05 or abs(t) >= 100 else f"{t:.1f} s"


def draw_vehicle_snapshots(ax3, axt, axh, axv, best: Trajectory, times: np.ndarray,
                           bounds: Bounds) -> None:
    """The vehicle at each snapshot time (3-D and top view, labelled with the time),
    and a dotted line at that time on the altitude and speed panels."""
    if not len(times):
        return
    colors = snapshot_colors(len(times))
    pos = best.position_at(times) if not best.is_empty else None
    for i, (t, col) in enumerate(zip(times, colors, strict=True)):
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
            f"t = {fmt_t(t)}",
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
            fmt_t(t),
            fontsize=7,
            gid=f"vehicle-label:t={t:g}",
        )
