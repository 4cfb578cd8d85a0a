"""The search grid (paper section V.C, eq. 26-35): its one definition.

Scenario validation, the search, the verifier, the refinement and the plots all
read the grid from here, so that they agree on every grid point, on the goal's
grid point and on which grid points exist.

**The search frame** (eq. 26-31, docs/scenario-format.md "The search frame", PAPER-NOTES 1):
X runs horizontally from the start toward the goal, starting at the start; Y is
horizontal, 90 degrees counter-clockwise from X seen from above; H is altitude.
When start and goal coincide horizontally, X is east.

**Spacings.** dL = L / nx, dD = D / ny, dt = T / nt (eq. 30, 34). The altitude
rule (PAPER-NOTES 2): with dH = H / nh and a start altitude h0 > 0,
dH' = h0 / max(1, R(h0 / dH)), so the start altitude is a grid level, and the
levels are k dH' for k = 0 .. floor(H / dH' + 1e-9) (the 1e-9 keeps a top level
that lies on H up to rounding). With h0 = 0, dH' = dH. A low start altitude can
make dH' much finer than dH and lay many more levels than nh + 1:
:func:`point_counts` counts the levels the rule lays, for the memory guard.

**The tie rule.** R(q) = floor(q + 0.5), "round half up": a value exactly halfway
between two grid indices goes to the higher one (Python's ``round`` would send
it to the even one). Every rounding to the grid uses it: R(h0 / dH) of the
altitude rule, and the grid point nearest a position (:func:`nearest_index`,
:meth:`SearchGrid.nearest`), which is R of the position over the spacing on each
axis, clipped to the grid. A position beyond the grid's span (a goal above the
top level, or beyond the last Y column of an odd ``ny``) gets the last grid
point on that axis.

**Which grid points exist.** Grid point (i, j, k) sits at X = i dL,
Y = (j - j0) dD, H = k dH' with 0 <= i <= nx, 0 <= k <= floor(H / dH'), and
j0 = ny // 2 so the start (0, j0, k0) is a grid point. With an even ``ny`` that
is eq. 30 exactly (j0 = ny / 2, j = 0 .. ny). With an odd ``ny`` the start line
Y = 0 is not a grid line of eq. 30 (it would lie between two), so the Y lines are
laid from Y = 0 in steps of dD and the last one, which would fall outside
|Y| <= D / 2, is dropped: j = 0 .. ny - 1, |Y| <= (ny - 1) / 2 dD.

**Exact arithmetic.** Lengths and coordinates are at most :data:`MAX_COORDINATE`
in magnitude (float64 resolves about 1e-7 there, far inside the verifier's
position tolerance, and no product of two lengths overflows), the horizon at
most :data:`MAX_HORIZON`, each spacing at least :data:`MIN_RELATIVE_SPACING`
times the largest length (so that a position's grid index is exact to about
2^-22 of a cell), and every flat state index fits in an int64. A grid that
breaks one of these is refused with a :class:`GridError` naming the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Self

import numpy as np

from .errors import FieldRuleError

__all__ = [
    "MAX_COORDINATE",
    "MAX_HORIZON",
    "MIN_RELATIVE_SPACING",
    "GridError",
    "SearchFrame",
    "SearchGrid",
    "altitude_spacing",
    "check_extents",
    "nearest_index",
    "point_counts",
    "round_half_up",
    "search_frame",
    "y_points",
]

#: Largest magnitude of a length or coordinate (length units).
MAX_COORDINATE = 1e9
#: Largest horizon (seconds).
MAX_HORIZON = 1e9
#: Smallest spacing dL, dD, dH' relative to the largest length or coordinate (2^-30).
MIN_RELATIVE_SPACING = 2.0**-30
#: Largest number of 4-D states (grid points times time indices): flat ids stay int64.
MAX_INDEX = 2**62
#: Slack of the level count floor(H / dH' + LEVEL_SLACK) (PAPER-NOTES 2).
LEVEL_SLACK = 1e-9


class GridError(FieldRuleError):
    """A grid whose arithmetic would not be exact: ``field`` and ``rule`` as in
    :class:`traj4d.errors.InputError` (the scenario loader adds the file)."""


class Position(Protocol):
    """Anything with ``x, y, h`` (a scenario's start or goal)."""

    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def h(self) -> float: ...


class Extent(Protocol):
    """Anything with ``length, width, height`` (a scenario's space)."""

    @property
    def length(self) -> float: ...
    @property
    def width(self) -> float: ...
    @property
    def height(self) -> float: ...


class Counts(Protocol):
    """Anything with ``nx, ny, nh, nt, horizon`` (a scenario's grid)."""

    @property
    def nx(self) -> int: ...
    @property
    def ny(self) -> int: ...
    @property
    def nh(self) -> int: ...
    @property
    def nt(self) -> int: ...
    @property
    def horizon(self) -> float: ...


# -- the tie rule -------------------------------------------------------------------------


def round_half_up(q: float | np.ndarray) -> np.ndarray:
    """R(q) = floor(q + 0.5): the nearest integer, halves to the higher one (float array)."""
    return np.floor(np.asarray(q, dtype=float) + 0.5)


def nearest_index(q: float | np.ndarray, lo: int, hi: int) -> np.ndarray:
    """The grid index nearest to the fractional index ``q`` within [lo, hi] (int64 array).

    ``clip(R(q), lo, hi)`` with the tie rule R of the module docstring; on a range of
    integers this is the nearest one, so a ``q`` beyond the range gets its end.
    """
    return np.clip(round_half_up(q), lo, hi).astype(np.int64)


# -- the frame ----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SearchFrame:
    """The search rectangle's frame (eq. 26-31): ``X = rotation @ (p - origin)``.

    ``origin`` is the start's (x, y) at h = 0; ``rotation``'s first two rows are the
    world unit vectors of X and Y (padded to 3-D), its third row H.
    """

    rotation: np.ndarray  # (3, 3)
    origin: np.ndarray  # (3,)

    @property
    def axis_x(self) -> np.ndarray:
        """(2,) world unit vector of X."""
        return self.rotation[0, :2]

    @property
    def axis_y(self) -> np.ndarray:
        """(2,) world unit vector of Y."""
        return self.rotation[1, :2]

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """``(n, 3)`` world points -> ``(n, 3)`` search-frame (X, Y, H)."""
        return (np.asarray(points, float) - self.origin) @ self.rotation.T

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """``(n, 3)`` search-frame (X, Y, H) -> ``(n, 3)`` world (x, y, h)."""
        return np.asarray(local, float) @ self.rotation + self.origin

    def xy_to_frame(self, x: float | np.ndarray,
                    y: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) -> search-frame (X, Y), elementwise."""
        rx = np.asarray(x, float) - self.origin[0]
        ry = np.asarray(y, float) - self.origin[1]
        ux, uy = self.axis_x
        nx, ny = self.axis_y
        return rx * ux + ry * uy, rx * nx + ry * ny

    def xy_to_world(self, X: float | np.ndarray,
                    Y: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Search-frame (X, Y) -> world (x, y), elementwise."""
        X, Y = np.asarray(X, float), np.asarray(Y, float)
        ux, uy = self.axis_x
        nx, ny = self.axis_y
        return self.origin[0] + X * ux + Y * nx, self.origin[1] + X * uy + Y * ny


def search_frame(start_xy: np.ndarray | tuple[float, float],
                 goal_xy: np.ndarray | tuple[float, float]) -> SearchFrame:
    """The search frame for a start and goal (only their x, y are used); X east when
    they coincide horizontally."""
    s = np.asarray(start_xy, float)[:2]
    g = np.asarray(goal_xy, float)[:2]
    d = g - s
    n = float(np.hypot(d[0], d[1]))
    ex = np.array([1.0, 0.0]) if n == 0.0 else d / n
    ey = np.array([-ex[1], ex[0]])  # 90 deg counter-clockwise
    rot = np.array([[ex[0], ex[1], 0.0], [ey[0], ey[1], 0.0], [0.0, 0.0, 1.0]])
    rot.setflags(write=False)
    origin = np.array([s[0], s[1], 0.0])
    origin.setflags(write=False)
    return SearchFrame(rotation=rot, origin=origin)


# -- spacings and counts ------------------------------------------------------------------


def altitude_spacing(h0: float, height: float, nh: int) -> tuple[float, float]:
    """The altitude rule (PAPER-NOTES 2): (dH', top level index floor(H / dH')).

    The top index is returned as a float: a very low start altitude can make it
    astronomically large (even inf), and the caller refuses it before any int.
    """
    dh = height / nh
    if h0 > 0:
        dh = h0 / max(1.0, float(round_half_up(h0 / dh)))
    levels = height / dh + LEVEL_SLACK
    return dh, float(math.floor(levels)) if math.isfinite(levels) else math.inf


def y_points(ny: int) -> int:
    """Number of Y grid lines: ny + 1 for an even ny, ny for an odd one (module docstring)."""
    return ny + 1 if ny % 2 == 0 else ny


def point_counts(nx: int, ny: int, nh: int, h0: float, height: float) -> tuple[int, int, float]:
    """Grid points along X, Y and H, the last as the altitude rule lays them (a float,
    possibly huge or inf: see :func:`altitude_spacing`)."""
    _, top = altitude_spacing(h0, height, nh)
    return nx + 1, y_points(ny), top + 1


def check_extents(start: Position, goal: Position, space: Extent, horizon: float) -> None:
    """Every length, coordinate and the horizon small enough for exact float64 grid
    arithmetic (module docstring); :class:`GridError` naming the first that is not."""
    values = [
        ("start.x", start.x), ("start.y", start.y), ("start.h", start.h),
        ("goal.x", goal.x), ("goal.y", goal.y), ("goal.h", goal.h),
        ("space.length", space.length), ("space.width", space.width),
        ("space.height", space.height),
    ]
    for name, value in values:
        if not (abs(value) <= MAX_COORDINATE):
            raise GridError(
                name,
                f"must be at most {MAX_COORDINATE:g} in magnitude: grid arithmetic in"
                f" float64 is not exact beyond (got {value:g})",
            )
    if not (abs(horizon) <= MAX_HORIZON):
        raise GridError(
            "grid.horizon",
            f"must be at most {MAX_HORIZON:g} s: grid time arithmetic in float64 is not"
            f" exact beyond (got {horizon:g})",
        )


def _largest_length(start: Position, goal: Position, space: Extent) -> float:
    return max(abs(start.x), abs(start.y), abs(goal.x), abs(goal.y), abs(start.h),
               abs(goal.h), space.length, space.width, space.height)


# -- the grid -----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SearchGrid:
    """The discretized search space: frame, spacings, grid points (module docstring).

    Build it with :meth:`build`. Index arrays broadcast in every method.
    """

    frame: SearchFrame
    origin: np.ndarray  # (3,) world position of grid point (0, j0, 0): the start at h = 0
    axis_x: np.ndarray  # (2,) world unit vector of X
    axis_y: np.ndarray  # (2,) world unit vector of Y
    dl: float  # dL = L / nx
    dd: float  # dD = D / ny
    dh: float  # dH' of the altitude rule
    dh_nominal: float  # dH = H / nh
    dt: float  # T / nt
    length: float  # L
    width: float  # D
    height: float  # H
    shape: tuple[int, int, int]  # number of points along i, j, k
    j0: int  # ny // 2: Y = (j - j0) dD
    nt: int
    horizon: float
    start_index: tuple[int, int, int]
    goal_index: tuple[int, int, int]

    @classmethod
    def build(cls, start: Position, goal: Position, space: Extent, grid: Counts) -> Self:
        """The grid for a start, goal, space and grid counts (a scenario's fields, or any
        objects with the same attributes); :class:`GridError` if it cannot be exact."""
        check_extents(start, goal, space, grid.horizon)
        ni, nj, nk_f = point_counts(grid.nx, grid.ny, grid.nh, start.h, space.height)
        states = ni * nj * nk_f * (grid.nt + 1)
        if not states < MAX_INDEX:
            raise GridError(
                "grid",
                f"{ni:,} x {nj:,} x {nk_f:g} grid points (the altitude rule"
                f" dH' = h0 / R(h0 / dH) lays {nk_f:g} levels) times {grid.nt + 1:,} time"
                f" indices do not fit a 64-bit index",
            )
        nk = int(nk_f)
        dh, _ = altitude_spacing(start.h, space.height, grid.nh)
        dl, dd = space.length / grid.nx, space.width / grid.ny
        smallest = MIN_RELATIVE_SPACING * _largest_length(start, goal, space)
        for name, spacing, what in (("grid.nx", dl, "dL = L / nx"), ("grid.ny", dd, "dD = D / ny"),
                                    ("grid.nh", dh, "dH' (the altitude rule)")):
            if not spacing >= smallest:
                raise GridError(
                    name,
                    f"the spacing {what} = {spacing:g} is below 2^-30 of the largest length"
                    f" or coordinate ({smallest / MIN_RELATIVE_SPACING:g}): grid indices would"
                    f" not be exact in float64",
                )
        frame = search_frame((start.x, start.y), (goal.x, goal.y))
        j0 = grid.ny // 2
        shape = (ni, nj, nk)
        k0 = int(nearest_index(start.h / dh, 0, nk - 1))
        gx, gy = frame.xy_to_frame(goal.x, goal.y)
        goal_index = (
            int(nearest_index(gx / dl, 0, ni - 1)),
            int(nearest_index(gy / dd, -j0, nj - 1 - j0)) + j0,
            int(nearest_index(goal.h / dh, 0, nk - 1)),
        )
        return cls(
            frame=frame,
            origin=frame.origin,
            axis_x=frame.axis_x,
            axis_y=frame.axis_y,
            dl=dl,
            dd=dd,
            dh=dh,
            dh_nominal=space.height / grid.nh,
            dt=grid.horizon / grid.nt,
            length=float(space.length),
            width=float(space.width),
            height=float(space.height),
            shape=shape,
            j0=j0,
            nt=grid.nt,
            horizon=float(grid.horizon),
            start_index=(0, j0, k0),
            goal_index=goal_index,
        )

    # -- counts and indices -----------------------------------------------------------

    @property
    def n_cells(self) -> int:
        """Number of grid points."""
        return self.shape[0] * self.shape[1] * self.shape[2]

    @property
    def top_level(self) -> int:
        """The highest level index, floor(H / dH')."""
        return self.shape[2] - 1

    def exists(self, i: int | np.ndarray, j: int | np.ndarray,
               k: int | np.ndarray) -> np.ndarray:
        """Whether grid point (i, j, k) exists (bool array): 0 <= i <= nx, 0 <= j <
        (ny + 1 for an even ny, ny for an odd one), 0 <= k <= floor(H / dH')."""
        i, j, k = (np.asarray(a) for a in (i, j, k))
        return ((i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
                & (k >= 0) & (k < self.shape[2]))

    def cell_id(self, i, j, k):
        """Flat index of grid point (i, j, k) (arrays allowed)."""
        return (np.asarray(i) * self.shape[1] + np.asarray(j)) * self.shape[2] + np.asarray(k)

    def unravel(self, cell):
        """(i, j, k) of flat indices."""
        return np.unravel_index(cell, self.shape)

    # -- index <-> world --------------------------------------------------------------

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

    def points_on(self, i: np.ndarray, j: np.ndarray, k: np.ndarray) -> np.ndarray:
        """(len(i) len(j) len(k), 3) world coordinates of the grid points i x j x k
        (1-D index arrays), in cell-id order."""
        ii, jj, kk = np.meshgrid(i, j, k, indexing="ij")
        return self.to_world(ii.ravel(), jj.ravel(), kk.ravel())

    def all_points(self) -> np.ndarray:
        """(n_cells, 3) world coordinates of every grid point, in cell-id order: the
        numbers of :meth:`to_world`, computed once per (i, j) column and per level
        (x and y do not depend on k, nor the altitude on i and j), not per point."""
        ni, nj, nk = self.shape
        X = np.arange(ni, dtype=float) * self.dl
        Y = (np.arange(nj, dtype=float) - self.j0) * self.dd
        x = self.origin[0] + X[:, None] * self.axis_x[0] + Y[None, :] * self.axis_y[0]
        y = self.origin[1] + X[:, None] * self.axis_x[1] + Y[None, :] * self.axis_y[1]
        out = np.empty((ni, nj, nk, 3))
        out[..., 0] = x[:, :, None]
        out[..., 1] = y[:, :, None]
        out[..., 2] = np.arange(nk, dtype=float) * self.dh
        return out.reshape(-1, 3)

    def nearest(self, x: float | np.ndarray, y: float | np.ndarray,
                h: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(i, j, k) of the grid point nearest to world (x, y, h) on each axis
        (PAPER-NOTES 2), with the tie rule R and clipped to the grid (module docstring)."""
        X, Y = self.frame.xy_to_frame(x, y)
        return (
            nearest_index(X / self.dl, 0, self.shape[0] - 1),
            nearest_index(Y / self.dd, -self.j0, self.shape[1] - 1 - self.j0) + self.j0,
            nearest_index(np.asarray(h, float) / self.dh, 0, self.shape[2] - 1),
        )

    @property
    def start_point(self) -> np.ndarray:
        """(3,) world coordinates of the start's grid point."""
        return self.to_world(*self.start_index)

    @property
    def goal_point(self) -> np.ndarray:
        """(3,) world coordinates of the goal's grid point (the grid point nearest the goal)."""
        return self.to_world(*self.goal_index)

    def corners(self) -> np.ndarray:
        """(4, 2) world (x, y) corners of the search rectangle (0 <= X <= L, |Y| <= D / 2),
        counter-clockwise from (X, Y) = (0, -D / 2)."""
        L, half = self.length, self.width / 2
        X = np.array([0.0, L, L, 0.0])
        Y = np.array([-half, -half, half, half])
        x, y = self.frame.xy_to_world(X, Y)
        return np.stack([x, y], axis=-1)
