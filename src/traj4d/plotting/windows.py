"""How an obstacle with a time window is drawn: the one place that decides it.

An obstacle that exists only over ``active = (t_on, t_off)`` must not look like
one that is always there. A *fixed* windowed obstacle (a zone with active times,
another operator's intent, a windowed prism) is drawn once, faded
(:data:`WINDOWED_ALPHA_3D`, :data:`WINDOWED_ALPHA_TOP`), in its own colour from
:data:`WINDOW_PALETTE`, with a dashed, hatched edge in the top view, and its
window in the legend (``crane-lift: until 150 s``). A *moving* windowed obstacle
is drawn only at the snapshot times inside its window (:mod:`.obstacles`). On the
panels with time on x (altitude, speed) every window is shaded in the same
colour, so the reader sees whether the vehicle passed while it was there.

Windows read from open-ended zone times lie a horizon beyond the flight
(:func:`traj4d.scenario.zones.window`): a window that begins before t = 0 is
written ``until T s``, one that ends after the horizon ``from T s``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .snapshots import fmt_t

if TYPE_CHECKING:
    from ..geometry.motion import ObstacleSpec
    from ..scenario import Scenario

WINDOWED_ALPHA_3D = 0.18
WINDOWED_ALPHA_TOP = 0.16
WINDOWED_HATCH = "\\\\\\"
WINDOWED_EDGE_STYLE = "--"
#: the time panels' shading of a window
SPAN_ALPHA = 0.13
#: colours of windowed obstacles, in scenario order (distinct from the paths' blue and
#: red, the start's green, the goal's gold and the snapshots' viridis)
WINDOW_PALETTE = ("#d95f02", "#7570b3", "#e7298a", "#1b9e77", "#a6761d", "#666666",
                  "#e6ab02", "#66a61e")


def window_text(active: tuple[float, float], horizon: float) -> str:
    """``40..90 s``; ``until 150 s`` for a window open before t = 0, ``from 200 s`` for one
    open past ``horizon`` (the planning horizon, s), ``always`` for both."""
    t_on, t_off = float(active[0]), float(active[1])
    before, after = t_on <= 0.0, t_off >= horizon
    if before and after:
        return "always"
    if before:
        return f"until {fmt_t(t_off)}"
    if after:
        return f"from {fmt_t(t_on)}"
    return f"{fmt_t(t_on)[:-2]}..{fmt_t(t_off)}"


def window_colors(scenario: Scenario) -> dict[str, str]:
    """Each windowed obstacle's colour by name, in scenario order (the palette cycles)."""
    names = [o.name for o in scenario.obstacles if o.active is not None]
    return {name: WINDOW_PALETTE[i % len(WINDOW_PALETTE)] for i, name in enumerate(names)}


def windowed_label(spec: ObstacleSpec, short: str, horizon: float) -> str:
    """The legend entry of a windowed obstacle: ``NAME: WINDOW``."""
    assert spec.active is not None
    return f"{short}: {window_text(spec.active, horizon)}"


def shade_windows(axes, scenario: Scenario, flight_times: tuple[float, float]) -> None:
    """Shade each obstacle's window on the time panels ``axes`` (the first gets the
    legend entries), clipped to ``flight_times`` (first, last) so the time axis keeps to
    the flight; a window wholly outside them is not drawn. Spans carry gid
    ``window:NAME``."""
    from .labels import short_names

    t0, t1 = flight_times
    short = short_names(o.name for o in scenario.obstacles)
    colors = window_colors(scenario)
    horizon = float(scenario.grid.horizon)
    for spec in scenario.obstacles:
        if spec.active is None:
            continue
        lo, hi = max(float(spec.active[0]), t0), min(float(spec.active[1]), t1)
        if lo > hi:
            continue
        for i, ax in enumerate(axes):
            ax.axvspan(lo, hi, facecolor=colors[spec.name], alpha=SPAN_ALPHA, lw=0,
                       zorder=0.2, gid=f"window:{spec.name}",
                       label=windowed_label(spec, short.get(spec.name, spec.name), horizon)
                       if i == 0 else "_nolegend_")
