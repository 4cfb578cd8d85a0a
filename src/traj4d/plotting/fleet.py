"""A planned fleet in one figure: every vehicle's flight over the world, and the closest pair.

:func:`plot_fleet` draws a top view (x east, y north, equal aspect) of every
planned vehicle's flown trajectory (``Result.best``), each in its own colour,
with a small triangle at its start and a square at its end, over the world's
obstacles (drawn as :func:`~traj4d.plotting.plot_result` draws them); below it,
altitude against time (the world's clock) for every vehicle. Names are in one
legend beside the top view, never written on the map, so twenty vehicles stay
readable. The closest pair (the least ``ratio`` of the fleet result's pairs) is
marked in both panels at its instant: both vehicles' positions joined by a
line, a circle of the lateral separation around the first, and its time and
distances in the legend.

The function takes plain objects (results by name, the world, the pairs), not
a fleet: this package sits below ``traj4d.fleet``. Artists carry gids:
``"vehicle:NAME"`` (one line per vehicle in each panel), ``"start:NAME"``,
``"end:NAME"``, ``"closest-pair"``, ``"separation"``, ``"obstacle:NAME"``; the
axes are labelled ``"top"`` and ``"altitude"``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .labels import add_key, place_names
from .layout import Bounds, new_figure, setup_top
from .obstacles import draw_obstacles
from .snapshots import N_SNAPSHOTS
from .windows import shade_windows

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..result import Result
    from ..scenario import Scenario

_PLANNED = ("ok", "refine_failed")
#: legend entries per column before a second column is opened
LEGEND_ROWS = 16


def vehicle_styles(n: int) -> list[dict[str, Any]]:
    """``n`` line styles as distinct as practical: the ten tab10 hues, then their light
    tab20 twins dashed, then evenly spread hues of a perceptual map, dotted."""
    from matplotlib import colormaps

    tab20 = colormaps["tab20"]
    styles = []
    for i in range(n):
        if i < 20:
            color, ls = tab20((2 * i) % 20 + i // 10), "-" if i < 10 else "--"
        else:
            color, ls = colormaps["turbo"](0.05 + 0.9 * ((i - 20) * 0.618034 % 1.0)), ":"
        styles.append({"color": color, "ls": ls})
    return styles


def plot_fleet(results: Mapping[str, Result], world: Scenario | None = None, *,
               pairs: Sequence[Mapping[str, Any]] = (),
               separation: tuple[float, float] | None = None, title: str = "fleet") -> Figure:
    """The fleet's figure: top view and altitude against time of every planned vehicle.

    ``results``: each vehicle's result by name (those not planned, ``ok`` or
    ``refine_failed``, are named in the title, not drawn); ``world``: the scenario
    whose obstacles and units are drawn (none without it); ``pairs``: the fleet
    result's pair table (``a``, ``b``, ``time``, ``horizontal``, ``vertical``,
    ``ratio``), whose least ``ratio`` is marked; ``separation``: (lateral,
    vertical), for the circle and the legend. Returns the Figure; never shows it."""
    units = world.units if world is not None else ""
    u = f" {units}" if units else ""
    flown = {n: r.best for n, r in results.items()
             if r.status.value in _PLANNED and not r.best.is_empty}
    fig = new_figure((13, 11))
    gs = fig.add_gridspec(2, 1, height_ratios=[6.0, 2.8], left=0.07, right=0.78, bottom=0.06,
                          top=0.92, hspace=0.22)
    axt = fig.add_subplot(gs[0], label="top")
    axh = fig.add_subplot(gs[1], label="altitude")

    if world is not None:
        moving = any(not o.is_fixed for o in world.obstacles)
        times = np.zeros(0)
        if moving and flown:
            t0 = min(float(tr.t[0]) for tr in flown.values())
            t1 = max(float(tr.t[-1]) for tr in flown.values())
            times = np.linspace(t0, t1, N_SNAPSHOTS)
        draw_obstacles(None, axt, world, times, Bounds())

    for (name, traj), style in zip(flown.items(), vehicle_styles(len(flown)), strict=True):
        axt.plot(traj.x, traj.y, lw=1.8, label=name, gid=f"vehicle:{name}", zorder=3, **style)
        axh.plot(traj.t, traj.h, lw=1.5, gid=f"vehicle:{name}", zorder=3, **style)
        mark = dict(color=style["color"], mec="k", mew=0.6, ls="none", zorder=4)
        axt.plot([traj.x[0]], [traj.y[0]], marker="^", ms=7, gid=f"start:{name}", **mark)
        axt.plot([traj.x[-1]], [traj.y[-1]], marker="s", ms=5, gid=f"end:{name}", **mark)

    pair = _closest(pairs, flown)
    if pair is not None:
        _mark_pair(axt, axh, pair, flown, separation, u)

    setup_top(axt, units)
    axt.set_title("top view (\u25b2 start, \u25a0 end)", fontsize=10)
    add_key(axt, place_names(axt))
    if world is not None and flown:
        shade_windows((axh,), world, (min(float(tr.t[0]) for tr in flown.values()),
                                      max(float(tr.t[-1]) for tr in flown.values())))
    entries = len(axt.get_legend_handles_labels()[0])
    axt.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, framealpha=0.85,
               ncol=1 if entries <= LEGEND_ROWS else 2, title="vehicles", title_fontsize=8)
    axh.set_xlabel("time [s]")
    axh.set_ylabel(f"altitude [{units}]" if units else "altitude")
    axh.set_title("altitude", fontsize=10)
    axh.ticklabel_format(axis="y", useOffset=False, style="plain")
    axh.grid(True, lw=0.4, alpha=0.5)

    head = f"{title}: {len(flown)} of {len(results)} vehicles planned"
    missing = [f"{n} ({r.status.value})" for n, r in results.items() if n not in flown]
    if missing:
        shown = ", ".join(missing[:6]) + (f" and {len(missing) - 6} more" if len(missing) > 6
                                          else "")
        head += f"; not planned: {shown}"
    fig.suptitle(head, fontsize=11)
    return fig


def _closest(pairs: Sequence[Mapping[str, Any]], flown: Mapping[str, Any]
             ) -> Mapping[str, Any] | None:
    """The pair of drawn vehicles with the least ratio (the first of equals), or None."""
    drawn = [p for p in pairs if p.get("a") in flown and p.get("b") in flown]
    return min(drawn, key=lambda p: float(p["ratio"])) if drawn else None


def _mark_pair(axt, axh, pair: Mapping[str, Any], flown: Mapping[str, Any],
               separation: tuple[float, float] | None, u: str) -> None:
    from matplotlib.patches import Circle

    a, b, t = pair["a"], pair["b"], float(pair["time"])
    pa = flown[a].position_at(np.array([t]))[0]
    pb = flown[b].position_at(np.array([t]))[0]
    label = (f"closest pair: {a} and {b} at t {t:.1f} s,\n{float(pair['horizontal']):.1f}{u}"
             f" apart horizontally, {float(pair['vertical']):.1f}{u} vertically\n"
             f"({float(pair['ratio']):.2f} x the separation")
    label += (f" {separation[0]:g}/{separation[1]:g}{u})" if separation is not None else ")")
    style = dict(color="black", marker="X", ms=9, mfc="white", mec="black", lw=1.0, ls=":",
                 zorder=6)
    axt.plot([pa[0], pb[0]], [pa[1], pb[1]], gid="closest-pair", label=label, **style)
    axh.plot([t, t], [pa[2], pb[2]], gid="closest-pair", **style)
    if separation is not None:
        axt.add_patch(Circle((pa[0], pa[1]), separation[0], fill=False, ec="black", lw=0.8,
                             ls="--", zorder=5, gid="separation"))
