"""The trust region, and the obstacles that can bind inside it.

In a crowded world (a city of thousands of buildings) the NLP cannot carry a
separating plane for every (segment, obstacle) pair, and a pairing by a
heuristic neighbourhood leaves the verifier to find what it missed. Instead the
NLP keeps each inner node ``P_k`` within ``R`` of its warm-start node ``w_k``
(``|P_k - w_k| <= R``, one convex constraint per node; the end nodes are the
start and the goal, fixed). Every point of the solution's segment ``k``,
``(1 - s) P_k + s P_{k+1}``, then lies within ``R`` of the warm segment's point
``(1 - s) w_k + s w_{k+1}``, so the solution's segment keeps at least
``dist(warm segment k, obstacle) - R`` from the obstacle. An obstacle farther
than ``R + margin`` from the warm segment ``k`` is therefore kept out by that
segment whatever the NLP does, and its plane is left out without changing the
problem: the rule is exact (no plane that could bind is dropped).

Distances are lower bounds, so the rule stays sound: the obstacle is replaced
by the box of the convex shape the NLP keeps out of (its support function in
the six axis directions), and the segment by points at most ``h`` apart on it,
the least distance from them to the box less ``h / 2``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .shapes import Shape

if TYPE_CHECKING:
    from .nlp import RefineNLP

#: points per warm segment at which its distance to a box is measured (the bound
#: loses half their spacing, 1/126 of the segment)
SEGMENT_POINTS = 64

_AXES = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]).T


def shape_box(shape: Shape) -> np.ndarray:
    """``(2, 3)`` the box of a fixed shape in the NLP's scaled coordinates: the support
    function of the convex body the planes keep out of, in the six axis directions (so
    the box holds that body, outward approximations included)."""
    terms = shape.support_terms(_AXES.copy(), 0.0)  # numbers in, numbers out
    sup = np.max(np.stack([np.asarray(t, float).ravel() for t in terms]), axis=0)
    return np.stack([-sup[1::2], sup[0::2]])


def trust_centres(nlp: RefineNLP) -> np.ndarray:
    """``(N+1, 3)`` the scaled warm-start nodes with the ends on the start and the goal
    (where the NLP fixes them): the centres of the trust region."""
    c = (np.asarray(nlp.warm.points, float) - nlp.start) / nlp.L
    c[0] = 0.0
    c[-1] = (nlp.goal - nlp.start) / nlp.L
    return c


def segment_box_distances(a: np.ndarray, b: np.ndarray, box: np.ndarray,
                          points: int = SEGMENT_POINTS) -> np.ndarray:
    """``(n,)`` lower bounds of the distance from the segments ``a[i] b[i]`` (``(n, 3)``
    each) to ``box (2, 3)`` (0 where they may meet)."""
    s = np.linspace(0.0, 1.0, points)
    d = b - a
    p = a[:, None, :] + s[None, :, None] * d[:, None, :]  # (n, M, 3)
    gap = np.maximum(np.maximum(box[0] - p, p - box[1]), 0.0)
    nearest = np.sqrt(np.einsum("nmi,nmi->nm", gap, gap)).min(axis=1)
    half_step = 0.5 * np.linalg.norm(d, axis=1) / (points - 1)
    return np.maximum(nearest - half_step, 0.0)


def point_segment_distances(points: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """``(P, N)`` the distance from each of ``points (P, 3)`` to each segment of
    ``nodes (N+1, 3)``."""
    a, d = nodes[:-1], np.diff(nodes, axis=0)
    dd = np.einsum("ij,ij->i", d, d)
    rel = points[:, None, :] - a[None, :, :]
    s = np.clip(np.einsum("pni,ni->pn", rel, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return np.linalg.norm(rel - s[:, :, None] * d[None, :, :], axis=2)


def add_trust_region(nlp: RefineNLP, centres: np.ndarray, radius: float) -> None:
    """``|P_k - centres_k| <= radius`` (scaled) for the inner nodes ``k = 1 .. N-1``."""
    N = nlp.N
    if N < 2:
        return
    c = ca.DM(centres[1:N].T)
    nlp.opti.subject_to(ca.sum1((nlp.P[:, 1:N] - c) ** 2) <= radius**2)
