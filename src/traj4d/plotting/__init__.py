"""Pictures of scenarios and results, in the style of the paper's Fig. 10-14.

:func:`plot_result` draws one figure with four panels: a 3-D view, a top view
(x east, y north, equal aspect), altitude against time and speed against time.
Obstacles are drawn as surfaces (3-D) and filled footprints (top view); the
coarse A* path with markers and a dashed line, the refined one as a solid line.
A fixed obstacle with a time window is faded, hatched and in its own colour, its
window in the legend and shaded on the time panels (:mod:`.windows`); names are
abbreviated and never overprint (:mod:`.labels`).
Moving obstacles are drawn at a few *snapshot* times, lighter, each beside the
vehicle's position at the same time (:meth:`Trajectory.position_at`) and
labelled with that time. :func:`plot_scenario` draws the problem alone,
:func:`plot_fleet` a planned fleet (:mod:`.fleet`: every vehicle's flight over the
world, altitude against time, the closest pair) and :func:`plot_flight` a simulated
mission (:mod:`.flight`: the flown trajectory, the plans made on the way faded, the
splices, where each obstacle was learned, what was not known of the world).

matplotlib is imported inside the functions only (never at module import), no
function but :func:`show_in_window` (:mod:`.screen`) calls ``show()``, and the
figures are plain :class:`matplotlib.figure.Figure` objects not registered with
pyplot: save them with ``fig.savefig(...)``, display them in a notebook, or show
them in a window with :func:`show_in_window`.

The obstacle surfaces are built here from the :class:`ObstacleSpec` at a time
``t`` (pure numpy, coarse enough to draw fast), with the paper's rotation
``R = T(phi) T(theta) T(psi)`` (eq. 2-5) mapping world offsets to the principal
frame, so ``world = anchor + R.T @ local``. Artists carry gids so tests and
callers can find them: ``"coarse"``, ``"refined"``, ``"start"``, ``"goal"``,
``"obstacle:NAME"`` (``"obstacles"`` for the merged always-there obstacles of a
large world), ``"snapshot:NAME:t=T"``, ``"vehicle:t=T"``, ``"window:NAME"`` (a
window shaded on a time panel), ``"name:A+B"`` and ``"name-number:A+B"`` (names
written, or numbered) with the key's ``"key:N"``, and the axes labels ``"3d"``,
``"top"``, ``"altitude"``, ``"speed"``.

The package, one idea a module: :mod:`.surfaces` (obstacle surfaces as world
polygons, pure numpy), :mod:`.obstacles` (drawing them, static once and moving at
each snapshot), :mod:`.windows` (how a windowed obstacle is drawn), :mod:`.labels`
(names that do not overprint), :mod:`.screen` (showing a figure in a window),
:mod:`.snapshots` (when snapshots are taken, their colours and labels, the vehicle
at them), :mod:`.layout` (axes, limits, search space, endpoints, speed limits,
title), :mod:`.figures` (the two figures), :mod:`.fleet` (the fleet's figure) and
:mod:`.flight` (the flight's figure).
"""

from __future__ import annotations

from .figures import LABEL_COARSE, LABEL_REFINED, plot_result, plot_scenario
from .fleet import plot_fleet
from .flight import plot_flight
from .screen import no_display, show_in_window
from .snapshots import snapshot_times
from .surfaces import obstacle_surface, rotation_matrix

__all__ = [
    "LABEL_COARSE",
    "LABEL_REFINED",
    "obstacle_surface",
    "plot_fleet",
    "plot_flight",
    "plot_result",
    "plot_scenario",
    "no_display",
    "rotation_matrix",
    "show_in_window",
    "snapshot_times",
]
