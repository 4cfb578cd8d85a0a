"""The vehicle's limits (eq. 37) on the verifier's discrete quantities, and the space.

Each limit is imposed on exactly what :func:`traj4d.verification.verify` measures
on the output samples (:mod:`.pieces`), tightened by ``shrink = 1 - limit_margin``:

* speed ``v_min <= V <= v_max`` at the nodes (constant limits; the speed is linear
  in time) or at every output sample (speed fields, via :class:`.FieldSmoother`:
  their kinks rounded off on the safe side), except at the start node and the goal
  node with a goal speed: the scenario fixes those speeds, within the limits;
* acceleration ``a_min <= a_k <= a_max``;
* yaw rate ``|psi_k - psi_{k-1}| <= yaw_rate_max * tau_1`` with ``tau_1`` the first
  output piece after node ``k`` (the verifier divides the heading change by the
  time of the leaving sample interval);
* climb rate ``|sin gamma_k| * vbar <= climb_rate_max`` for the fastest output
  piece of the segment (the first or the last: speed is monotone in time);
* ``|gamma_k| <= max_path_angle``, except for a start's own path angle, which the
  scenario holds within it and the NLP keeps; inside the search rectangle and above ground
  (convex, so nodes suffice); ``t_f <= horizon``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .field import FieldSmoother

if TYPE_CHECKING:
    from .nlp import RefineNLP


def add_limits(nlp: RefineNLP, shrink: float) -> None:
    """Every limit of the list above, on ``nlp``'s variables."""
    opti, N, pc = nlp.opti, nlp.N, nlp.pieces
    veh = nlp.scenario.vehicle
    Vn, psi, gam, acc, Tf = nlp.Vn, nlp.psi, nlp.gam, nlp.acc, nlp.Tf
    dt, vbar = nlp.dt, nlp.vbar
    # time: the sampling scheme's interval lengths and the horizon
    horizon = nlp.scenario.grid.horizon
    first = pc.first / nlp.T  # the first output piece, in time units
    if pc.long:  # first <= dt <= count * first
        t_lo = N * pc.first * (1 + 1e-6)
        t_max = min(horizon * shrink, N * pc.count * pc.first * (1 - 1e-6))
    else:  # dt <= first
        t_lo = 1e-6 * nlp.warm.t_f
        t_max = min(horizon * shrink, N * pc.first * (1 - 1e-6))
    opti.subject_to(opti.bounded(t_lo / nlp.T, Tf, t_max / nlp.T))
    opti.subject_to(opti.bounded(veh.a_min * shrink / nlp.A, acc, veh.a_max * shrink / nlp.A))
    # yaw rate: heading change at node k over the leaving sample interval
    yaw = veh.yaw_rate_max * shrink * ((first if pc.long else dt) * nlp.T)
    opti.subject_to(opti.bounded(-yaw, psi[1:] - psi[:-1], yaw))  # N >= 2 (NlpOptions)
    gmax = min(veh.max_path_angle, math.radians(89.0)) * shrink
    free = gam if nlp.scenario.start.path_angle is None else gam[1:]  # N >= 2 (NlpOptions)
    opti.subject_to(opti.bounded(-gmax, free, gmax))
    # climb rate on the fastest sample interval of each segment: speed is monotone
    # in time, so the first or the last piece (the shortest last piece if not fixed)
    climb = veh.climb_rate_max * shrink / nlp.V
    if pc.long:
        last = (dt - first) / (pc.count - 1)
        fastest = (Vn[:-1] + acc * first / 2, Vn[1:] - acc * last / 2)
    else:
        fastest = (vbar,)
    for vb in fastest:
        opti.subject_to(opti.bounded(-climb, ca.sin(gam) * vb, climb))
    # speed: nonnegative and not stalled on a segment
    opti.subject_to(Vn >= 0)
    opti.subject_to(Vn[:-1] + Vn[1:] >= 1e-3)
    _speed_limits(nlp, shrink)
    # the search rectangle (eq. 26-31) and the ground, at the inner nodes (convex)
    _space(nlp)


def _speed_limits(nlp: RefineNLP, shrink: float) -> None:
    """``v_min <= V <= v_max``, tightened by ``shrink``, wherever the NLP chooses the
    speed: not at the start node, nor at the goal node with a goal speed. The scenario
    fixes those speeds (and its validation holds them within the limits); a tightened
    bound there would make a start at ``v_max`` (or ``v_min``) infeasible."""
    opti, P, Vn, N = nlp.opti, nlp.P, nlp.Vn, nlp.N
    veh = nlp.scenario.vehicle
    vmin, vmax = veh.v_min, veh.v_max
    end = N if nlp.scenario.goal.v is not None else N + 1  # past the last free node
    if vmin.is_constant and vmax.is_constant:
        free = Vn[1:end]
        if vmin.constant > 0:
            opti.subject_to(free >= vmin.constant / shrink / nlp.V)
        opti.subject_to(free <= vmax.constant * shrink / nlp.V)
        return
    # a field: at every output sample of every segment, where the verifier reads it;
    # its kinks rounded off on the safe side (FieldSmoother)
    smooth = FieldSmoother(nlp.options.field_smoothing, space_box(nlp), nlp.warm.points,
                           nlp.options.field_shape)
    pc, dt, acc = nlp.pieces, nlp.Tf / N, nlp.acc
    dp = P[:, 1:] - P[:, :-1]
    v0, v1 = Vn[:-1], Vn[1:]
    first = pc.first / nlp.T
    if pc.long:
        taus = [first + (dt - first) * j / (pc.count - 1) for j in range(pc.count - 1)]
    else:
        taus = []
    # the nodes, each once and the fixed ones left out, then the inner samples
    points = [(P[:, 1:end], Vn[1:end])]
    for tau in taus:
        frac = (v0 * tau + acc * tau * tau / 2) / (dt * (v0 + v1) / 2)
        points.append((P[:, :-1] + ca.repmat(frac, 3, 1) * dp, v0 + acc * tau))
    for pos, v in points:
        world = [nlp.start[j] + nlp.L * pos[j, :] for j in range(3)]
        if vmax.is_constant:
            opti.subject_to(v <= vmax.constant * shrink / nlp.V)
        else:
            opti.subject_to(v * nlp.V <= shrink * smooth.to_casadi(vmax.expression, world, +1))
        if vmin.is_constant:
            if vmin.constant > 0:
                opti.subject_to(v >= vmin.constant / shrink / nlp.V)
        else:
            opti.subject_to(v * nlp.V * shrink >= smooth.to_casadi(vmin.expression, world, -1))


def space_box(nlp: RefineNLP) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned box around the search rectangle (and the start and goal)."""
    grid = nlp.scenario.search_grid
    xy = grid.corners()
    corners = np.vstack([np.column_stack([xy, np.zeros(4)]),
                         np.column_stack([xy, np.full(4, grid.height)]), nlp.start, nlp.goal])
    return corners.min(axis=0), corners.max(axis=0)


def _space(nlp: RefineNLP) -> None:
    """The inner nodes (N >= 2) inside the search rectangle and above ground, by 1e-9 L."""
    sc, sp = nlp.scenario, nlp.scenario.space
    frame = sc.search_grid.frame
    rot = frame.rotation
    inner = nlp.P[:, 1:-1]
    off = (nlp.start - frame.origin)  # world offset of the scaled origin
    L = nlp.L
    e = 1e-9 * L
    local = [
        (float(rot[i] @ off) + L * (rot[i, 0] * inner[0, :] + rot[i, 1] * inner[1, :]
                                    + rot[i, 2] * inner[2, :])) / L
        for i in range(3)
    ]
    opti = nlp.opti
    opti.subject_to(opti.bounded(e / L, local[0], (sp.length - e) / L))
    opti.subject_to(opti.bounded(-(sp.width / 2 - e) / L, local[1], (sp.width / 2 - e) / L))
    opti.subject_to(opti.bounded(e / L, local[2], (sp.height - e) / L))
