"""A simulated mission in one figure: what was flown, the plans it was made of, what was learned.

:func:`plot_flight` draws the four panels of :func:`~traj4d.plotting.plot_result`
(3-D view, top view, altitude and speed against time) for a flight record
(``traj4d fly``): the **flown** trajectory as the main solid line; every plan made
on the way with a trajectory, faded and dashed from its start on (a fallback
manoeuvre in its own colour), so the reader sees what each replan gave up; a
**splice** marker where each plan after the first took over; and a marker where
each obstacle was **learned** (sensed or revealed), at the vehicle's position then,
its colour saying whether the plan ahead was broken by it.

With the scenario, its obstacles are drawn as the truth, as ``plot_result`` draws
them, and those the planner did not know as they are (the scenario's beliefs) are
set apart: an obstacle unknown before it was learned hatched with an orange edge
and labelled ``(unknown)``, one known by a forecast with a purple edge and labelled
``(truth)``, its forecast drawn faded and dashed beside it, labelled ``(forecast)``
(those labels just below the footprints, where a larger obstacle around one cannot
hide them).

Labels of events and splices sit beside their markers without overprinting:
markers close together share one box, obstacles learned alike at one instant one
line, and each box takes the nearest place beside its marker (right or left, above
or below, further out step by step) free of the boxes placed before it, their
extents estimated from the panel's size before anything is drawn.

The function reads a flight by its shape (:class:`FlightRecord`), not the class:
this package sits below ``traj4d.flight``. Artists carry gids: ``"flown"``,
``"plan:I"`` (one line per panel), ``"splice:I"`` (the piece's index),
``"event:NAME"``, ``"forecast:NAME"``, ``"closest"``, the label boxes ``"label:..."``
(the gids of what they label joined by ``+``), ``"belief-label:NAME"`` and
``"forecast-label:NAME"``, and those of ``plot_result``
for obstacles, snapshots, start and goal; the axes are labelled ``"3d"``, ``"top"``,
``"altitude"`` and ``"speed"``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from .labels import short_names
from .layout import (
    Bounds,
    draw_endpoints,
    draw_space,
    finish_panels,
    new_figure,
)
from .obstacles import draw_footprint, draw_obstacles, draw_surface_3d
from .snapshots import N_SNAPSHOTS, draw_vehicle_snapshots, fmt_t
from .surfaces import obstacle_surface

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..scenario import Scenario
    from ..trajectory import Trajectory

__all__ = ["FlightRecord", "plot_flight"]

LABEL_FLOWN = "flown"

FLOWN_STYLE = dict(color="tab:red", ls="-", lw=2.2, label=LABEL_FLOWN)
#: a plan made in flight, faded: what the vehicle meant to fly when it was made
PLAN_ALPHA = 0.35
PLAN_STYLES = {
    "refined": dict(color="tab:blue", ls="--", lw=1.1, alpha=PLAN_ALPHA),
    "coarse": dict(color="tab:blue", ls="-.", lw=1.1, alpha=PLAN_ALPHA),
    "fallback": dict(color="darkorange", ls="--", lw=1.4, alpha=PLAN_ALPHA),
}
SPLICE_STYLE = dict(marker="D", ms=7, mfc="white", mec="black", mew=1.1, ls="none")
#: an event's marker by its kind; its colour by whether the plan ahead was broken
EVENT_MARKERS = {"sensed": "o", "revealed": "s"}
EVENT_COLORS = {False: "crimson", True: "gold"}
UNKNOWN_EDGE = "darkorange"
TRUTH_EDGE = "tab:purple"
FORECAST_COLOR = "tab:purple"
FORECAST_ALPHA_3D = 0.15
FORECAST_ALPHA_TOP = 0.12
#: markers closer than this fraction of the drawn world's extent share one label box
SHARED_LABEL = 0.03


class FlightRecord(Protocol):
    """What :func:`plot_flight` reads of a flight (:class:`traj4d.flight.Flight`'s shape):
    ``flown`` a Trajectory; ``plans`` records with ``kind`` and ``trajectory``;
    ``pieces`` with ``plan`` and ``t0``; ``events`` with ``t``, ``kind``, ``obstacle``,
    ``valid``; ``status`` with a ``value``; ``metrics`` a dict."""

    scenario: str
    status: Any
    message: str
    flown: Trajectory
    pieces: Sequence[Any]
    plans: Sequence[Any]
    events: Sequence[Any]
    metrics: Mapping[str, Any]


def plot_flight(flight: FlightRecord, scenario: Scenario | None = None, *,
                times: Sequence[float] | None = None) -> Figure:
    """One figure of a simulated mission: 3-D view, top view, altitude and speed vs time.

    ``scenario`` (the one flown) adds the obstacles as they truly are, what was not
    known of them, the search rectangle, the start and goal, and the speed limits;
    without it the flight alone is drawn. ``times``: snapshot times at which moving
    obstacles and the vehicle are drawn together (default: 4 over the flight when
    something moves); ``[]`` for none. Returns the Figure; never shows it.
    """
    flown = flight.flown
    units = scenario.units if scenario is not None else ""
    times_arr = (_snapshot_times(flown, scenario) if times is None
                 else np.asarray(times, float).ravel())
    fig = new_figure((13, 12.5))
    gs = fig.add_gridspec(3, 2, height_ratios=[5.2, 3.4, 2.6], left=0.07, right=0.80,
                          bottom=0.05, top=0.92, hspace=0.32, wspace=0.22)
    ax3 = fig.add_subplot(gs[0, :], projection="3d", label="3d")
    axt = fig.add_subplot(gs[1, :], label="top")
    axh = fig.add_subplot(gs[2, 0], label="altitude")
    axv = fig.add_subplot(gs[2, 1], label="speed", sharex=axh)
    axes = (ax3, axt, axh, axv)
    bounds = Bounds()

    if scenario is not None:
        draw_space(ax3, axt, scenario, bounds, box=False)
        draw_obstacles(ax3, axt, scenario, times_arr, bounds,
                       apart={b.name for b in scenario.beliefs})
        _mark_beliefs(ax3, axt, scenario, times_arr, bounds)

    _draw_plans(axes, flight.plans, bounds)
    if not flown.is_empty:
        bounds.add(flown.points)
        _draw_line(axes, flown, "flown", zorder=3.0, **FLOWN_STYLE)

    if scenario is not None:
        s, g = scenario.start, scenario.goal
        draw_endpoints(ax3, axt, (s.x, s.y, s.h), (g.x, g.y, g.h), goal_label="goal")
        bounds.add(np.array([[s.x, s.y, s.h], [g.x, g.y, g.h]]))
    elif not flown.is_empty:
        draw_endpoints(ax3, axt, flown.points[0], flown.points[-1], goal_label="end")

    draw_vehicle_snapshots(ax3, axt, axh, axv, flown, times_arr, bounds)
    if not flown.is_empty:
        labels = _mark_splices(axes, flight.pieces, flown)
        labels += _mark_events(axes, flight.events, flown)
        _place_labels(axt, labels, bounds)
        _mark_closest_approach(axes, flight.metrics, flown, units)

    finish_panels(fig, (ax3, axt, axh, axv), bounds, units, scenario, flown,
                  title=flight_title(flight, scenario),
                  top_title="top view (faded: the plans made; \u25c7 where a new plan took over)")
    return fig


def flight_title(flight: FlightRecord, scenario: Scenario | None) -> str:
    """``NAME flown (STATUS): N plans, K replans`` (and the fallbacks flown, the
    message when it did not arrive), then the flight's time, distance and cost."""
    name = scenario.name if scenario is not None else flight.scenario
    status = getattr(flight.status, "value", flight.status)
    plans, replans = len(flight.plans), max(len(flight.plans) - 1, 0)
    head = (f"{name} flown ({status}): {_count(plans, 'plan')},"
            f" {_count(replans, 'replan')}")
    fallbacks = flight.metrics.get("fallbacks") if isinstance(flight.metrics, Mapping) else None
    if fallbacks:
        head += f", {_count(int(fallbacks), 'fallback')} flown"
    if status != "arrived" and flight.message:
        msg = flight.message if len(flight.message) <= 80 else flight.message[:77] + "..."
        head += f" ({msg})"
    flown = flight.flown
    if flown.is_empty or len(flown) < 2:
        return head + "\nnothing flown"
    unit = f" {scenario.units}" if scenario is not None else ""
    text = f"flight {flown.duration:.1f} s, distance {flown.distance:,.0f}{unit}"
    cost = flight.metrics.get("cost") if isinstance(flight.metrics, Mapping) else None
    if cost is None and scenario is not None:
        cost = flown.cost(scenario.cost.kd, scenario.cost.kt)
    if cost is not None:
        text += f", cost {float(cost):,.1f}"
    return head + "\n" + text


def _count(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _snapshot_times(flown: Trajectory, scenario: Scenario | None) -> np.ndarray:
    """``N_SNAPSHOTS`` times over the flight when something in the scenario moves."""
    if scenario is None or all(o.is_fixed for o in scenario.obstacles) or len(flown) < 2:
        return np.zeros(0)
    return np.linspace(float(flown.t[0]), float(flown.t[-1]), N_SNAPSHOTS)


def _draw_line(axes, traj: Trajectory, gid: str, *, zorder: float, **style) -> None:
    """``traj`` in every panel: x-y-h, x-y, h and v against time."""
    ax3, axt, axh, axv = axes
    axt.plot(traj.x, traj.y, gid=gid, zorder=zorder, **style)
    style = {k: v for k, v in style.items() if k != "label"}
    ax3.plot(traj.x, traj.y, traj.h, gid=gid, **style)
    axh.plot(traj.t, traj.h, gid=gid, zorder=zorder, **style)
    axv.plot(traj.t, traj.v, gid=gid, zorder=zorder, **style)


def _draw_plans(axes, plans: Sequence[Any], bounds: Bounds) -> None:
    """Every plan with a trajectory, faded, the first of each kind in the legend."""
    named: set[str] = set()
    for i, plan in enumerate(plans):
        traj = plan.trajectory
        if traj.is_empty:
            continue
        kind = plan.kind if plan.kind in PLAN_STYLES else "refined"
        label = "_nolegend_"
        if kind not in named:
            named.add(kind)
            label = "fallback plan" if kind == "fallback" else f"plans made ({kind})"
        bounds.add(traj.points)
        _draw_line(axes, traj, f"plan:{i}", zorder=2.0, label=label, **PLAN_STYLES[kind])


@dataclass
class _Label:
    """Text to write beside the marker at ``anchor`` (x, y) in the top view."""

    anchor: np.ndarray
    text: str
    gid: str
    t: float


def _mark_splices(axes, pieces: Sequence[Any], flown: Trajectory) -> list[_Label]:
    """A diamond where each piece after the first starts (the flown position then)."""
    ax3, axt, axh, axv = axes
    out = []
    for i, piece in enumerate(pieces):
        if i == 0:
            continue
        t = float(piece.t0)
        (x, y, h), v = flown.position_at(np.array([t]))[0], float(flown.speed_at(np.array(t)))
        gid = f"splice:{i}"
        label = "a new plan flown from here" if i == 1 else "_nolegend_"
        axt.plot([x], [y], gid=gid, zorder=7, label=label, **SPLICE_STYLE)
        ax3.plot([x], [y], [h], gid=gid, **SPLICE_STYLE)
        axh.plot([t], [h], gid=gid, zorder=7, **SPLICE_STYLE)
        axv.plot([t], [v], gid=gid, zorder=7, **SPLICE_STYLE)
        out.append(_Label(np.array([x, y]), f"plan {piece.plan} from t {fmt_t(t)}",
                          f"splice-label:{i}", t))
    return out


def _mark_events(axes, events: Sequence[Any], flown: Trajectory) -> list[_Label]:
    """A marker where each obstacle was learned (the vehicle's position then), coloured by
    whether the plan ahead was broken, and a dotted line at its time in the time panels.
    Obstacles learned alike at one instant share one line of label."""
    ax3, axt, axh, axv = axes
    named: set[tuple[str, bool]] = set()
    alike: dict[tuple[float, str, bool], list[str]] = {}
    for ev in events:
        t, valid = float(ev.t), bool(ev.valid)
        (x, y, h), v = flown.position_at(np.array([t]))[0], float(flown.speed_at(np.array(t)))
        color = EVENT_COLORS[valid]
        style = dict(marker=EVENT_MARKERS.get(ev.kind, "o"), ms=8, mfc=color, mec="black",
                     mew=0.9, ls="none")
        label = "_nolegend_"
        if (ev.kind, valid) not in named:
            named.add((ev.kind, valid))
            label = f"{ev.kind}: the plan ahead {'still valid' if valid else 'broken'}"
        gid = f"event:{ev.obstacle}"
        axt.plot([x], [y], gid=gid, zorder=8, label=label, **style)
        ax3.plot([x], [y], [h], gid=gid, **style)
        for ax, value in ((axh, h), (axv, v)):
            ax.axvline(t, color=color, lw=0.9, ls=":", zorder=0.6,
                       gid=f"event-time:{ev.obstacle}")
            ax.plot([t], [value], gid=gid, zorder=8, **style)
        alike.setdefault((t, str(ev.kind), valid), []).append(str(ev.obstacle))
    out = []
    for (t, kind, valid), names in alike.items():
        text = f"{kind} {', '.join(names)}, t {fmt_t(t)}"
        if valid:
            text += " (plan still valid)"
        anchor = flown.position_at(np.array([t]))[0][:2]
        out.append(_Label(anchor, text, "event-label:" + "+".join(names), t))
    return out


#: the label font, and the estimate of its extent in points (DejaVu Sans, generous)
LABEL_FONTSIZE = 7.5
_CHAR_WIDTH = 0.6
_LINE_HEIGHT = 1.25
_BOX_PAD = 0.2


def _place_labels(axt, labels: list[_Label], bounds: Bounds) -> None:
    """The labels in the top view without overprinting: markers close together share one
    box (their texts in time order); each box goes to the first place beside its marker,
    right or left, above or below, stepping further out, where it overlaps no box placed
    before it (extents estimated from the panel's size and the drawn world's; a leader
    joins a box to its marker)."""
    if not labels:
        return
    scale = _points_per_unit(axt, bounds)
    span = max(float(bounds.hi[0] - bounds.lo[0]), float(bounds.hi[1] - bounds.lo[1]), 1.0)
    groups: list[list[_Label]] = []
    for lab in sorted(labels, key=lambda lab: (lab.t, lab.gid)):
        for group in groups:
            if np.linalg.norm(group[0].anchor - lab.anchor) <= SHARED_LABEL * span:
                group.append(lab)
                break
        else:
            groups.append([lab])
    placed: list[tuple[float, float, float, float]] = []
    for k, group in enumerate(groups):
        text = "\n".join(lab.text for lab in group)
        rows = text.split("\n")
        pad = 2 * _BOX_PAD * LABEL_FONTSIZE
        w = _CHAR_WIDTH * LABEL_FONTSIZE * max(len(r) for r in rows) + pad
        h = _LINE_HEIGHT * LABEL_FONTSIZE * len(rows) + pad
        ax_, ay_ = group[0].anchor * scale
        dx, dy = _free_place(ax_, ay_, w, h, placed, up_first=k % 2 == 0)
        x0 = ax_ + dx if dx > 0 else ax_ + dx - w
        y0 = ay_ + dy if dy > 0 else ay_ + dy - h
        placed.append((x0, y0, x0 + w, y0 + h))
        axt.annotate(
            text,
            (group[0].anchor[0], group[0].anchor[1]),
            xytext=(dx, dy),
            textcoords="offset points",
            ha="left" if dx > 0 else "right",
            va="bottom" if dy > 0 else "top",
            fontsize=LABEL_FONTSIZE,
            zorder=9,
            bbox=dict(boxstyle=f"round,pad={_BOX_PAD}", fc="white", ec="0.6", lw=0.5,
                      alpha=0.85),
            arrowprops=dict(arrowstyle="-", color="0.35", lw=0.6, shrinkA=0, shrinkB=4),
            gid="label:" + "+".join(lab.gid for lab in group),
        )


def _free_place(x: float, y: float, w: float, h: float,
                placed: list[tuple[float, float, float, float]], *, up_first: bool
                ) -> tuple[float, float]:
    """The offset (points) of a ``w`` x ``h`` box beside the point (``x``, ``y``) nearest
    to it that overlaps none of ``placed`` (the farthest tried when all do)."""
    sides = (1, -1) if up_first else (-1, 1)
    offset = (10.0, 12.0 * sides[0])
    for level in range(16):
        for side in sides:
            for across in (10.0, -10.0):
                offset = (across, side * (12.0 + 9.0 * level))
                x0 = x + offset[0] if across > 0 else x + offset[0] - w
                y0 = y + offset[1] if side > 0 else y + offset[1] - h
                if not any(x0 < b[2] and b[0] < x0 + w and y0 < b[3] and b[1] < y0 + h
                           for b in placed):
                    return offset
    return offset


def _points_per_unit(axt, bounds: Bounds) -> float:
    """Points per world unit in the top view (equal aspect) when its limits are the drawn
    world's with matplotlib's default margins: its panel's size over the world's."""
    fig_w, fig_h = axt.figure.get_size_inches()
    box = axt.get_position()
    width, height = box.width * fig_w * 72.0, box.height * fig_h * 72.0
    span = np.maximum(bounds.hi[:2] - bounds.lo[:2], 1.0) * 1.1
    return float(min(width / span[0], height / span[1]))


def _mark_closest_approach(axes, metrics: Mapping[str, Any], flown: Trajectory,
                           units: str) -> None:
    """A marker where the flown trajectory comes closest to the truth (its metrics)."""
    ax3, axt, axh, _ = axes
    if not isinstance(metrics, Mapping) or metrics.get("clearance") is None \
            or metrics.get("clearance_time") is None:
        return
    t = float(metrics["clearance_time"])
    x, y, h = flown.position_at(np.array([t]))[0]
    label = (f"closest approach: {float(metrics['clearance']):.1f}"
             f"{' ' + units if units else ''} from {metrics.get('clearance_obstacle')!r}"
             f" at t {t:.1f} s")
    style = dict(marker="X", color="crimson", markersize=9, markeredgecolor="black",
                 linestyle="none", zorder=6)
    axt.plot([x], [y], gid="closest", label=label, **style)
    ax3.plot([x], [y], [h], gid="closest", **style)
    axh.plot([t], [h], gid="closest", **style)


# -- what was not known ----------------------------------------------------------------

def _mark_beliefs(ax3, axt, scenario: Scenario, times: np.ndarray, bounds: Bounds) -> None:
    """Set apart the obstacles not known as they are: their true shapes (drawn already)
    hatched or edged and labelled, and each forecast drawn faded and dashed."""
    truth = {o.name for o in scenario.obstacles}
    short = short_names(o.name for o in scenario.obstacles)
    named: set[str] = set()

    def legend(coll, label: str) -> None:  # each kind of drawing once in the legend
        if coll is not None and label not in named:
            named.add(label)
            coll.set_label(label)

    for belief in scenario.beliefs:
        forecast = belief.believed
        if belief.name in truth:
            unknown = forecast is None
            edge = UNKNOWN_EDGE if unknown else TRUTH_EDGE
            coll = _restyle_truth(ax3, axt, belief.name, edge, hatch=unknown)
            legend(coll, "unknown until learned (truth)" if unknown
                   else "forecast until learned (truth)")
            _relabel_truth(axt, scenario, belief.name, short[belief.name],
                           "unknown" if unknown else "truth", edge)
        if forecast is not None:
            legend(_draw_forecast(ax3, axt, forecast, times, bounds,
                                  short.get(forecast.name, forecast.name)),
                   "forecast (believed until learned)")


def _is_drawing_of(gid: object, name: str) -> bool:
    """Whether an artist's gid is obstacle ``name``'s (static, or a snapshot of it)."""
    return isinstance(gid, str) and (gid == f"obstacle:{name}"
                                     or gid.startswith(f"snapshot:{name}:t="))


def _restyle_truth(ax3, axt, name: str, edge, *, hatch: bool):
    """The drawn true shape of obstacle ``name`` edged in ``edge`` (and hatched); its
    first footprint (None when it is not drawn)."""
    first = None
    for coll in axt.collections:
        if not _is_drawing_of(coll.get_gid(), name):
            continue
        coll.set_edgecolor(edge)
        coll.set_linewidth(1.4)
        if hatch:
            coll.set_hatch("///")
        first = coll if first is None else first
    for coll in ax3.collections:
        if _is_drawing_of(coll.get_gid(), name):
            coll.set_edgecolor(edge)
            coll.set_linewidth(0.5)
    return first


def _relabel_truth(axt, scenario: Scenario, name: str, short: str, note: str,
                   color) -> None:
    """Label the true shape of an obstacle not known as it is ``NAME (note)`` (``short``:
    its name as the map writes it): below its footprint in ``color`` when it is fixed
    (its line taken out of the names written at the footprints, where a larger obstacle
    around it would hide the note), appended to its name at its snapshots when it
    moves."""
    spec = next(o for o in scenario.obstacles if o.name == name)
    suffix = f" ({note})"
    for text in list(axt.texts):
        gid = text.get_gid()
        if not isinstance(gid, str):
            continue
        if spec.is_fixed and gid.startswith("name:"):
            lines = text.get_text().split("\n")
            kept = [line for line in lines if line != short]
            if len(kept) < len(lines):
                if kept:
                    text.set_text("\n".join(kept))
                else:
                    text.remove()
        elif not spec.is_fixed and gid.startswith(f"snapshot-label:{name}:"):
            lines = text.get_text().split("\n")
            if lines[0] == short:
                lines[0] += suffix
                text.set_text("\n".join(lines))
    if spec.is_fixed:
        _label_below(axt, obstacle_surface(spec, 0.0), short + suffix, color,
                     f"belief-label:{name}")


def _label_below(axt, surf, text: str, color, gid: str) -> None:
    """``text`` centred just below the footprint of ``surf`` in the top view."""
    xy = surf.vertices[:, :2]
    axt.annotate(text, (float(xy[:, 0].mean()), float(xy[:, 1].min())), xytext=(0, -2),
                 textcoords="offset points", ha="center", va="top", fontsize=7, color=color,
                 zorder=2.5, gid=gid)


def _draw_forecast(ax3, axt, spec, times: np.ndarray, bounds: Bounds, short: str):
    """The forecast of an obstacle, faded and dashed (as :func:`draw_obstacles` draws the
    truth: once when it is fixed, else at the snapshot times within its window, at t 0
    with none), labelled once; its first footprint (None when none is drawn)."""
    when = [0.0] if spec.is_fixed or not len(times) else [float(t) for t in times]
    if not spec.is_fixed:
        when = [t for t in when if spec.active_at(t)]
    first = None
    for t in when:
        surf = obstacle_surface(spec, t)
        bounds.add(surf.vertices)
        gid = f"forecast:{spec.name}"
        draw_surface_3d(ax3, surf, color=FORECAST_COLOR, alpha=FORECAST_ALPHA_3D, gid=gid)
        coll = draw_footprint(axt, surf, color=FORECAST_COLOR, alpha=FORECAST_ALPHA_TOP,
                              gid=gid, zorder=1.2)
        coll.set_edgecolor(FORECAST_COLOR)
        coll.set_linestyle("--")
        coll.set_linewidth(1.0)
        if first is None:
            first = coll
            note = "forecast" if spec.is_fixed else f"forecast, t = {fmt_t(t)}"
            _label_below(axt, surf, f"{short} ({note})", FORECAST_COLOR,
                         f"forecast-label:{spec.name}")
    return first
