"""The discretized 4-D search space (paper section V.C, eq. 26-35).

The rectangle is oriented from start to goal (eq. 26-27, frame as in
SCENARIO-FORMAT.md "The search frame"): X runs horizontally from the start
toward the goal, Y is 90 degrees counter-clockwise from X, H is altitude.
Grid point (i, j, k) sits at X = i dL, Y = (j - j0) dD, H = k dH' (eq. 30) with
the altitude spacing adjusted so the start altitude is a grid level
(PAPER-NOTES 2): dH' = h0 / round(h0 / dH) and floor(H / dH') levels above 0.

The start lies at (0, j0, k0). With an even ``ny`` this is eq. 30 exactly
(j0 = ny/2); with an odd ``ny`` the start line Y = 0 is not a grid line of
eq. 30, so the Y grid is laid from j0 = ny // 2 and the last column, which would
fall outside |Y| <= D/2, is dropped. The goal is the nearest grid point.
Time is discretized by dt = T / nt (eq. 34); indices l = 0 .. nt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scenario import Scenario


@dataclass(frozen=True, slots=True)
class SearchSpace:
    origin: np.ndarray  # (3,) world position of grid point (0, j0, 0) at h = 0
    axis_x: np.ndarray  # (2,) world unit vector of X
    axis_y: np.ndarray  # (2,) world unit vector of Y
    dl: float
    dd: float
    dh: float
    dt: float
    shape: tuple[int, int, int]  # number of points along i, j, k
    j0: int
    nt: int
    horizon: float
    start_index: tuple[int, int, int]
    goal_index: tuple[int, int, int]

    @classmethod
    def from_scenario(cls, s: Scenario) -> SearchSpace:
        g, sp = s.grid, s.space
        start = np.array([s.start.x, s.start.y])
        goal = np.array([s.goal.x, s.goal.y])
        delta = goal - start
        dist = float(np.hypot(*delta))
        # eq. 26: orientation from start to goal; due east when they coincide horizontally
        ax = delta / dist if dist > 0 else np.array([1.0, 0.0])
        ay = np.array([-ax[1], ax[0]])
        dl = sp.length / g.nx
        dd = sp.width / g.ny
        dh_nominal = sp.height / g.nh
        h0 = s.start.h
        if h0 > 0:
            dh = h0 / max(1, round(h0 / dh_nominal))
        else:
            dh = dh_nominal
        n_levels = int(math.floor(sp.height / dh + 1e-9))
        j0 = g.ny // 2
        n_j = g.ny + 1 if g.ny % 2 == 0 else g.ny
        shape = (g.nx + 1, n_j, n_levels + 1)
        k0 = int(round(h0 / dh))
        # goal: the nearest grid point on each axis (PAPER-NOTES 2)
        gx = float(delta @ ax)
        gy = float(delta @ ay)
        gi = int(np.clip(round(gx / dl), 0, shape[0] - 1))
        gj = int(np.clip(round(gy / dd) + j0, 0, shape[1] - 1))
        gk = int(np.clip(round(s.goal.h / dh), 0, shape[2] - 1))
        return cls(
            origin=np.array([start[0], start[1], 0.0]),
            axis_x=ax,
            axis_y=ay,
            dl=dl,
            dd=dd,
            dh=dh,
            dt=g.horizon / g.nt,
            shape=shape,
            j0=j0,
            nt=g.nt,
            horizon=float(g.horizon),
            start_index=(0, j0, k0),
            goal_index=(gi, gj, gk),
        )

    @property
    def n_cells(self) -> int:
        return self.shape[0] * self.shape[1] * self.shape[2]

    def cell_id(self, i, j, k):
        """Flat index of grid point (i, j, k) (arrays allowed)."""
        return (np.asarray(i) * self.shape[1] + np.asarray(j)) * self.shape[2] + np.asarray(k)

    def unravel(self, cell):
        """(i, j, k) of flat indices."""
        return np.unravel_index(cell, self.shape)

    def to_world(self, i, j, k) -> np.ndarray:
        """(n, 3) world coordinates of grid points (eq. 31)."""
        i, j, k = (np.asarray(a, float) for a in (i, j, k))
        X = i * self.dl
        Y = (j - self.j0) * self.dd
        x = self.origin[0] + X * self.axis_x[0] + Y * self.axis_y[0]
        y = self.origin[1] + X * self.axis_x[1] + Y * self.axis_y[1]
        return np.stack(np.broadcast_arrays(x, y, k * self.dh), axis=-1)

    def offset_to_world(self, di, dj, dk) -> np.ndarray:
        """(n, 3) world displacement of index offsets."""
        dX = np.asarray(di, float) * self.dl
        dY = np.asarray(dj, float) * self.dd
        return np.stack(
            np.broadcast_arrays(
                dX * self.axis_x[0] + dY * self.axis_y[0],
                dX * self.axis_x[1] + dY * self.axis_y[1],
                np.asarray(dk, float) * self.dh,
            ),
            axis=-1,
        )

    def all_points(self) -> np.ndarray:
        """(n_cells, 3) world coordinates of every grid point, in cell-id order."""
        i, j, k = np.meshgrid(*(np.arange(n) for n in self.shape), indexing="ij")
        return self.to_world(i.ravel(), j.ravel(), k.ravel())

    @property
    def start_point(self) -> np.ndarray:
        return self.to_world(*self.start_index)

    @property
    def goal_point(self) -> np.ndarray:
        return self.to_world(*self.goal_index)

    def world_box(self) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned box holding every grid point."""
        corners = self.to_world(
            np.array([0, 0, self.shape[0] - 1, self.shape[0] - 1] * 2),
            np.array([0, self.shape[1] - 1] * 4),
            np.array([0] * 4 + [self.shape[2] - 1] * 4),
        )
        return corners.min(axis=0), corners.max(axis=0)
