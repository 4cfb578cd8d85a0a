"""The interactive view as a plotly Figure: a 3-D scene and a time slider.

Left, the 3-D scene: the obstacles as surfaces, the trajectories as lines, start
and goal, and a marker per vehicle; right, speed and altitude against time.
The time slider (with play and pause) moves every vehicle marker along its
trajectory's time law, the time cursor in both panels, and every time-dependent
obstacle: a mover where it is at that instant, a windowed obstacle shown only
inside its window.

How the frames are built, and why:

* **Static obstacles** (fixed and always there) are drawn once, in the base data,
  merged into one ``Mesh3d`` trace: a browser draws one mesh of thousands of
  buildings fast, and thousands of traces slowly.
* **Frames update only the time-dependent traces**, named by their indices
  (``traces=[...]``): each time-dependent obstacle's mesh (its vertices, and
  whether it exists then), the vehicle markers (position and hover text: t, x,
  y, h, v and the clearance then), the time cursors and the current speed and
  altitude points. Nothing static is sent again with each frame.
* **Frame 0 is the base data**: the time-dependent traces start as frame 0 builds
  them, so the first slider step shows exactly what the page opened with.
* **3-D steps redraw** (``redraw: True``): a ``scene`` is not updated by plotly's
  transitions without it.
* **The axes are fixed** (ranges over everything drawn at every frame, and a
  manual aspect ratio), so the scene does not rescale and jump between frames.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..plotting.surfaces import obstacle_surface
from ..plotting.windows import windowed_label
from .meshes import TriangleMesh, lifted, merged, shared_corners, surface_mesh
from .scene import (
    DEFAULT_FRAMES,
    Scene,
    VehicleStates,
    build_scene,
    frame_times,
    time_dependent,
    vehicle_states,
)

if TYPE_CHECKING:
    import plotly.graph_objects as go

    from ..geometry.motion import ObstacleSpec

STATIC_COLOR = "#8c96a3"
MOVING_COLOR = "#8e44ad"
WINDOWED_COLOR = "#e67e22"
#: as the static plots draw them (plotting/figures.py): coarse blue, refined red
TRACK_COLORS = {"refined": "#d62728", "coarse": "#1f77b4", "flown": "#1f77b4",
                "plan": "rgba(120,120,120,0.6)"}
VEHICLE_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                   "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
#: the scene's height is drawn at least this share of its longest side, so a flat
#: world (10 km long, 300 m high) still shows its relief
MIN_HEIGHT_ASPECT = 0.25


def _track_color(scene: Scene, n: int) -> str:
    track = scene.tracks[n]
    if track.role == "vehicle":
        return VEHICLE_PALETTE[n % len(VEHICLE_PALETTE)]
    return TRACK_COLORS[track.role]


class _Obstacle:
    """One time-dependent obstacle's mesh at every frame: the same triangles, over
    vertices that move (shared between the polygons that meet there)."""

    def __init__(self, spec: ObstacleSpec, times: np.ndarray, horizon: float) -> None:
        self.spec = spec
        self.horizon = horizon
        self.visible = spec.active_at(times)
        first = surface_mesh(obstacle_surface(spec, float(times[0])), keep_underground=True)
        # each corner once, found at the first instant (the kind draws the same polygons
        # at every instant, so they meet alike)
        keep, inverse = shared_corners(first.vertices)
        self.triangles = inverse[first.triangles].astype(np.int32)
        if spec.is_fixed:
            self.vertices = [lifted(first.vertices[keep])] * len(times)
        else:
            # the same polygons in the same order: only their corners need computing
            self.vertices = [lifted(obstacle_surface(spec, float(t)).vertices[keep])
                             for t in times]
        self.color = WINDOWED_COLOR if spec.is_fixed else MOVING_COLOR

    def trace(self, n: int, *, base: bool) -> dict[str, Any]:
        """Its trace at frame ``n``: the whole trace (``base``) or what a frame changes
        (its vertices unless it is fixed, and whether it exists then)."""
        out: dict[str, Any] = {"type": "mesh3d", "visible": bool(self.visible[n])}
        if base or not self.spec.is_fixed:
            v = self.vertices[n].astype(np.float32)
            out.update(x=v[:, 0], y=v[:, 1], z=v[:, 2])
        if base:
            name = (self.spec.name if self.spec.active is None
                    else windowed_label(self.spec, self.spec.name, self.horizon))
            out.update(name=name, color=self.color, opacity=0.55,
                       i=self.triangles[:, 0], j=self.triangles[:, 1], k=self.triangles[:, 2],
                       flatshading=True, hovertemplate=f"{self.spec.name}<extra></extra>",
                       showlegend=True, scene="scene")
        return out


def _vehicle_text(name: str, times: np.ndarray, states: VehicleStates, units: str) -> list[str]:
    u = f" {units}" if units else ""
    out = []
    for t, p, v, c in zip(times, states.positions, states.speeds, states.clearance,
                          strict=True):
        clear = "no obstacle" if np.isnan(c) else f"{c:,.1f}{u}"
        out.append(f"<b>{name}</b><br>t = {t:.2f} s<br>x = {p[0]:,.1f}{u}<br>"
                   f"y = {p[1]:,.1f}{u}<br>h = {p[2]:,.1f}{u}<br>v = {v:.2f}{u}/s<br>"
                   f"clearance = {clear}")
    return out


def _ranges(points: list[np.ndarray]) -> tuple[list[float], list[float], list[float]]:
    allp = np.concatenate([p.reshape(-1, 3) for p in points if p.size])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = np.maximum(hi - lo, 1.0)
    pad = 0.03 * span
    return ([float(lo[0] - pad[0]), float(hi[0] + pad[0])],
            [float(lo[1] - pad[1]), float(hi[1] + pad[1])],
            [0.0, float(max(hi[2], 1.0) * 1.05)])


def view_figure(shown: Any, scenario: Any = None, *, frames: int = DEFAULT_FRAMES) -> go.Figure:
    """The interactive view (module docstring) of a plan's result, a flight or a fleet
    result, over ``scenario`` (a Scenario, a Fleet, a file or built-in name; None:
    no obstacles), with ``frames`` instants on the time slider."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    scene = build_scene(shown, scenario)
    times = frame_times(scene, frames)
    units = scene.units
    u = f" [{units}]" if units else ""

    static_specs = [o for o in scene.obstacles if o.is_static]
    static: TriangleMesh = merged(surface_mesh(obstacle_surface(o, 0.0), keep_underground=False)
                                  for o in static_specs)
    horizon = float(scene.scenario.grid.horizon) if scene.scenario is not None else np.inf
    moving = [_Obstacle(o, times, horizon) for o in time_dependent(scene)]
    followed = [n for n, t in enumerate(scene.tracks) if t.follows]
    states = {n: vehicle_states(scene.tracks[n].trajectory, times, scene.scenario)
              for n in followed}
    texts = {n: _vehicle_text(scene.tracks[n].name, times, states[n], units) for n in followed}

    fig = make_subplots(
        rows=2, cols=2, column_widths=[0.66, 0.34], horizontal_spacing=0.06,
        vertical_spacing=0.12,
        specs=[[{"type": "scene", "rowspan": 2}, {"type": "xy"}], [None, {"type": "xy"}]],
        subplot_titles=("", "speed", "altitude"),
    )
    data: list[dict[str, Any]] = []
    dynamic: list[int] = []

    if not static.is_empty:
        v = static.vertices.astype(np.float32)
        data.append({"type": "mesh3d", "name": f"obstacles ({len(static_specs):,})",
                     "x": v[:, 0], "y": v[:, 1], "z": v[:, 2],
                     "i": static.triangles[:, 0].astype(np.int32),
                     "j": static.triangles[:, 1].astype(np.int32),
                     "k": static.triangles[:, 2].astype(np.int32),
                     "text": list(static.names), "hovertemplate": "%{text}<extra></extra>",
                     "color": STATIC_COLOR, "opacity": 0.3 if len(static_specs) > 50 else 0.6,
                     "flatshading": True, "showlegend": True, "scene": "scene"})
    for ob in moving:
        dynamic.append(len(data))
        data.append(ob.trace(0, base=True))

    for n, track in enumerate(scene.tracks):
        traj = track.trajectory
        hover = [f"{track.name}<br>t = {t:.2f} s<br>x = {x:,.1f}, y = {y:,.1f}, h = {h:,.1f}"
                 f"<br>v = {s:.2f}" for t, x, y, h, s in zip(traj.t, traj.x, traj.y, traj.h,
                                                              traj.v, strict=True)]
        data.append({"type": "scatter3d", "mode": "lines", "name": track.name,
                     "x": traj.x, "y": traj.y, "z": traj.h, "text": hover,
                     "hovertemplate": "%{text}<extra></extra>",
                     "line": {"color": _track_color(scene, n),
                              "width": 3 if track.role == "plan" else 5,
                              "dash": "dash" if track.role in ("plan", "coarse") else "solid"},
                     "visible": "legendonly" if track.role == "plan" else True,
                     "legendgroup": track.name, "scene": "scene"})
    if scene.endpoints:
        e = np.stack([p.position for p in scene.endpoints])
        data.append({"type": "scatter3d", "mode": "markers", "name": "start and goal",
                     "x": e[:, 0], "y": e[:, 1], "z": e[:, 2],
                     "text": [p.label for p in scene.endpoints],
                     "hovertemplate": "%{text}<extra></extra>",
                     "marker": {"size": 5, "color": "#2c3e50", "symbol": "diamond"},
                     "scene": "scene"})

    def vehicle(n: int, k: int, *, base: bool) -> dict[str, Any]:
        p = states[n].positions[k]
        out: dict[str, Any] = {"type": "scatter3d", "x": [p[0]], "y": [p[1]], "z": [p[2]],
                               "text": [texts[n][k]]}
        if base:
            out.update(mode="markers", name=f"{scene.tracks[n].name}: vehicle",
                       hovertemplate="%{text}<extra></extra>", legendgroup=scene.tracks[n].name,
                       marker={"size": 7, "color": _track_color(scene, n),
                               "line": {"color": "black", "width": 1}}, scene="scene")
        return out

    for n in followed:
        dynamic.append(len(data))
        data.append(vehicle(n, 0, base=True))

    for row, (label, of) in enumerate((("speed", "v"), ("altitude", "h")), start=1):
        axis = "" if row == 1 else "2"
        for n in followed:
            traj = scene.tracks[n].trajectory
            data.append({"type": "scatter", "mode": "lines", "x": traj.t,
                         "y": getattr(traj, of), "name": f"{scene.tracks[n].name} {label}",
                         "line": {"color": _track_color(scene, n), "width": 2},
                         "legendgroup": scene.tracks[n].name, "showlegend": False,
                         "xaxis": f"x{axis}", "yaxis": f"y{axis}",
                         "hovertemplate": f"t = %{{x:.2f}} s<br>{of} = %{{y:.2f}}<extra></extra>"})

    panels = {1: ("v", [states[n].speeds for n in followed]),
              2: ("h", [states[n].positions[:, 2] for n in followed])}
    lows, highs = {}, {}
    for row, (of, now) in panels.items():
        values = np.concatenate([getattr(scene.tracks[n].trajectory, of) for n in followed]
                                + now)
        lo, hi = float(values.min()), float(values.max())
        pad = max(0.05 * (hi - lo), 1.0)
        lows[row], highs[row] = lo - pad, hi + pad

    def cursor(row: int, k: int, *, base: bool) -> list[dict[str, Any]]:
        axis = "" if row == 1 else "2"
        of, now = panels[row]
        t = float(times[k])
        line: dict[str, Any] = {"type": "scatter", "x": [t, t], "y": [lows[row], highs[row]]}
        points: dict[str, Any] = {"type": "scatter", "x": [t] * len(followed),
                                  "y": [float(a[k]) for a in now]}
        if base:
            line.update(mode="lines", line={"color": "#c0392b", "width": 1.5}, showlegend=False,
                        hoverinfo="skip", xaxis=f"x{axis}", yaxis=f"y{axis}", name="now")
            points.update(mode="markers", showlegend=False, xaxis=f"x{axis}", yaxis=f"y{axis}",
                          name=f"{of} now", hovertemplate=f"t = %{{x:.2f}} s<br>{of} = "
                                                          "%{y:.2f}<extra></extra>",
                          marker={"size": 8, "color": [_track_color(scene, n)
                                                       for n in followed]})
        return [line, points]

    for row in (1, 2):
        for trace in cursor(row, 0, base=True):
            dynamic.append(len(data))
            data.append(trace)

    fig.add_traces([_as_trace(go, d) for d in data])

    def frame_data(k: int) -> list[dict[str, Any]]:
        out = [ob.trace(k, base=False) for ob in moving]
        out += [vehicle(n, k, base=False) for n in followed]
        out += cursor(1, k, base=False) + cursor(2, k, base=False)
        return out

    fig.frames = [go.Frame(name=str(k), data=[_as_trace(go, d) for d in frame_data(k)],
                           traces=dynamic) for k in range(len(times))]

    points = [static.vertices, *(v for ob in moving
                                 for v, on in zip(ob.vertices, ob.visible, strict=True) if on)]
    points += [t.trajectory.points for t in scene.tracks]
    points += [p.position for p in scene.endpoints]
    xr, yr, zr = _ranges(points)
    spans = np.array([xr[1] - xr[0], yr[1] - yr[0], zr[1] - zr[0]])
    ratio = spans / spans.max()
    ratio[2] = max(ratio[2], MIN_HEIGHT_ASPECT)

    steps = [{"method": "animate", "label": f"{t:.1f}",
              "args": [[str(k)], {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                                  "transition": {"duration": 0}}]}
             for k, t in enumerate(times)]
    fig.update_layout(
        title=scene.title, uirevision="view", height=760, margin={"l": 10, "r": 10, "t": 60},
        legend={"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)"},
        scene={"xaxis": {"title": f"x{u}", "range": xr, "autorange": False},
               "yaxis": {"title": f"y{u}", "range": yr, "autorange": False},
               "zaxis": {"title": f"h{u}", "range": zr, "autorange": False},
               "aspectmode": "manual",
               "aspectratio": {"x": ratio[0], "y": ratio[1], "z": ratio[2]},
               "uirevision": "view"},
        xaxis={"range": [float(times[0]), float(times[-1])], "autorange": False,
               "title": "t [s]"},
        yaxis={"range": [lows[1], highs[1]], "autorange": False,
               "title": f"v [{units}/s]" if units else "v"},
        xaxis2={"range": [float(times[0]), float(times[-1])], "autorange": False,
                "title": "t [s]"},
        yaxis2={"range": [lows[2], highs[2]], "autorange": False, "title": f"h{u}"},
        sliders=[{"active": 0, "steps": steps, "x": 0.08, "len": 0.9, "y": 0.0,
                  "currentvalue": {"prefix": "t = ", "suffix": " s"},
                  "pad": {"t": 30}}],
        updatemenus=[{"type": "buttons", "direction": "left", "x": 0.0, "y": 0.0,
                      "xanchor": "left", "yanchor": "top", "pad": {"t": 40, "r": 10},
                      "showactive": False,
                      "buttons": [
                          {"label": "▶", "method": "animate",
                           "args": [None, {"frame": {"duration": 80, "redraw": True},
                                           "transition": {"duration": 0},
                                           "fromcurrent": True, "mode": "immediate"}]},
                          {"label": "❚❚", "method": "animate",
                           "args": [[None], {"frame": {"duration": 0, "redraw": False},
                                             "transition": {"duration": 0},
                                             "mode": "immediate"}]}]}],
    )
    fig.layout.meta = {"traj4d_times": [float(t) for t in times], "traj4d_dynamic": dynamic}
    return fig


def _as_trace(go: Any, d: dict[str, Any]) -> Any:
    kind = d["type"]
    rest = {k: v for k, v in d.items() if k != "type"}
    return {"mesh3d": go.Mesh3d, "scatter3d": go.Scatter3d, "scatter": go.Scatter}[kind](**rest)
