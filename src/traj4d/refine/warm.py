"""The initial guess: the coarse path (or an earlier solution) resampled at the nodes.

A* paths are polylines on a grid; the NLP's nodes are uniform in time. The warm
start samples the path at ``N + 1`` uniform times, moves its end onto the
scenario's goal and derives the controls (heading, path angle, acceleration)
from the node differences; :func:`set_initial_guess` hands them to IPOPT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..scenario import Scenario
from ..trajectory import Trajectory

if TYPE_CHECKING:
    from .nlp import RefineNLP


@dataclass(frozen=True)
class WarmStart:
    """The coarse path resampled at ``N + 1`` uniform node times."""

    t_f: float
    points: np.ndarray  # (N+1, 3)
    speeds: np.ndarray  # (N+1,)
    headings: np.ndarray  # (N,)
    path_angles: np.ndarray  # (N,)
    accelerations: np.ndarray  # (N,)


def warm_start(scenario: Scenario, coarse: Trajectory, nodes: int) -> WarmStart:
    """Resample ``coarse`` at ``t[0] + k t_f / N`` (``Trajectory.position_at``), speeds
    linear in time; the end is moved onto the scenario goal (the coarse one ends at a
    grid point) by a shift growing linearly along the path. ``t_f`` is its duration:
    the node times count from its start."""
    t_f = max(coarse.duration, 1e-6)
    times = np.linspace(0.0, t_f, nodes + 1) + (coarse.t[0] if len(coarse) else 0.0)
    p = coarse.position_at(times)
    v = np.interp(times, coarse.t, coarse.v)
    g = scenario.goal
    shift = np.array([g.x, g.y, g.h]) - p[-1]
    p = p + np.linspace(0.0, 1.0, nodes + 1)[:, None] * shift[None, :]
    d = np.diff(p, axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    psi = np.arctan2(d[:, 0], d[:, 1])
    # a segment with no horizontal motion: keep the neighbour's heading
    for k in range(len(psi)):
        if horiz[k] <= 1e-9 * max(1.0, coarse.distance):
            psi[k] = psi[k - 1] if k > 0 else 0.0
    psi = np.unwrap(psi)
    gam = np.arctan2(d[:, 2], horiz)
    acc = np.diff(v) / (t_f / nodes)
    return WarmStart(t_f, p, v, psi, gam, acc)



def set_initial_guess(nlp: RefineNLP) -> None:
    """The warm start as ``nlp``'s initial point (controls clipped to their limits)."""
    w, opti = nlp.warm, nlp.opti
    opti.set_initial(nlp.P, ((w.points - nlp.start) / nlp.L).T)
    opti.set_initial(nlp.Vn, (w.speeds / nlp.V).reshape(1, -1))
    opti.set_initial(nlp.psi, w.headings.reshape(1, -1))
    gmax = min(nlp.scenario.vehicle.max_path_angle, math.radians(89.0))
    opti.set_initial(nlp.gam, np.clip(w.path_angles, -gmax, gmax).reshape(1, -1))
    veh = nlp.scenario.vehicle
    opti.set_initial(nlp.acc, np.clip(w.accelerations, veh.a_min, veh.a_max).reshape(1, -1)
                     / nlp.A)
    opti.set_initial(nlp.Tf, w.t_f / nlp.T)
