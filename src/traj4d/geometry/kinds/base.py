"""The contract every obstacle kind fulfils: one module per kind owns all of it.

An :class:`ObstacleKind` says, for one kind of obstacle (ellipsoid, cuboid, ...):

* **schema**: the scenario fields of its anchor point and its sizes
  (:class:`Param`), the angles it takes, a file it loads (meshes); the
  scenario layer builds its validation model and its ``ObstacleSpec`` from them;
* **exact static tests and distances**: its row form for the dense static groups of
  :mod:`..world` (a :class:`Family` evaluates every member of a group at once)
  and its primitive (FCL form, bounding box) from :mod:`..primitives`;
* **moving tests**: its kernel arguments per parameter row, containment,
  growth by a distance, a bounding radius, a dims envelope over a parameter
  box, its support function and side normals (:mod:`..moving`);
* **refinement**: the support terms of its CasADi keep-out (:mod:`traj4d.refine.keepout`),
  written with plain arithmetic and a ``sqrt`` passed in, so they serve CasADi
  symbols and numbers alike and this layer never imports CasADi;
* **drawing**: its surface as local polygons (:mod:`traj4d.plotting.surfaces`).

Kinds are registered in :mod:`traj4d.geometry.kinds` (``KINDS``); adding one is a
new module here and one line there.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..frames import rotation
from ..motion import ObstacleParams
from ..parts import ConvexParts


@dataclass(frozen=True)
class Param:
    """One scenario field giving (part of) an obstacle's sizes, ``dims``.

    ``count``: 0 for a number, ``n`` for a list of ``n`` numbers (each one dim, in
    order). ``rule``: every value ``> 0`` or ``>= 0``. ``varies``: the value may be
    an expression in ``t``. ``default``: the value when the field is left out
    (``None``: required).
    """

    name: str
    count: int = 0
    rule: str = ">"
    varies: bool = True
    default: float | None = None

    def keys(self) -> list[str]:
        """The dims this field fills, as they are named in messages."""
        if self.count == 0:
            return [self.name]
        return [f"{self.name}[{i}]" for i in range(self.count)]


class Family:
    """How a static group of kinds sharing one kernel is evaluated densely.

    Every member contributes ``k`` rows ``g`` (``(k, 3)``) and offsets ``o`` so that
    ``a = g @ p - o`` is the point ``p`` in the member's own test coordinates;
    ``extra`` holds per-member numbers the test needs (``(m, e)`` or ``None``).
    Reductions run over axis 1 of ``(m, k, rows)`` arrays.
    """

    name: ClassVar[str]
    pad_offset: ClassVar[float] = 0.0  # offset of a padding row (rows are padded to the group's k)

    def hit(self, a: np.ndarray, d: np.ndarray, extra: np.ndarray | None) -> np.ndarray:
        """``(m, k, r)`` start and direction in test coordinates -> ``(m, r)`` hit."""
        raise NotImplementedError

    def contains(self, a: np.ndarray, extra: np.ndarray | None) -> np.ndarray:
        """``(m, k, r)`` points in test coordinates -> ``(m, r)`` strictly inside."""
        raise NotImplementedError


Sqrt = Callable[[Any], Any]


class ObstacleKind:
    """Everything about one obstacle kind (see the module docstring)."""

    # -- schema ---------------------------------------------------------------------
    name: ClassVar[str]
    anchor: ClassVar[str | None]  # the scenario key of the anchor point (None: not placed)
    anchor_means: ClassVar[str]  # what the anchor is, for the docs and messages
    sizes: ClassVar[tuple[Param, ...]]
    angles: ClassVar[tuple[str, ...]] = ("phi", "theta", "psi")
    file: ClassVar[str | None] = None  # a scenario key naming a file to load (meshes)
    polygon: ClassVar[str | None] = None  # a scenario key holding a footprint polygon (prisms)
    dims_are_lengths: ClassVar[bool] = True  # False: dims are factors (a mesh's scale)
    convex: ClassVar[bool] = True  # False: tested through its triangles (meshes)
    family: ClassVar[Family | None] = None  # the static group kernel (None: tested alone)
    needs_radial: ClassVar[bool] = False  # its keep-out takes an auxiliary radial variable
    parted: ClassVar[bool] = False  # static, split at load into convex parts (:meth:`parts`)

    # -- static geometry ------------------------------------------------------------
    def primitive(self, anchor: np.ndarray, dims: np.ndarray, angles: np.ndarray,
                  mesh: Any = None) -> Any:
        """The exact static shape (:mod:`..primitives`: tests, FCL form, bounding box)."""
        raise NotImplementedError

    def parts(self, spec: Any) -> ConvexParts:
        """A :attr:`parted` kind's static obstacle as convex parts (:mod:`..parts`): its
        kernel arguments are ``(parts,)``, and each part is a member of the group."""
        raise NotImplementedError

    def check(self, polygon: tuple[tuple[float, float], ...]) -> None:
        """Raise ``ValueError`` (the rule broken) unless ``polygon`` suits this kind."""
        raise NotImplementedError

    def boxes(self, p: ObstacleParams, args: tuple) -> np.ndarray:
        """``(n, 2, 3)`` the exact axis-aligned box of each row's shape (its parameter
        rows ``p`` and their kernel arguments ``args``)."""
        raise NotImplementedError

    def group_rows(self, args: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """One member's rows ``g (k, 3)``, offsets ``(k,)`` and extra ``(e,)`` (see
        :class:`Family`), from its kernel arguments (:meth:`args` of one parameter
        row, possibly grown by :meth:`inflate`)."""
        raise NotImplementedError

    # -- moving geometry (parameter rows, one per time) ---------------------------------
    def args(self, p: ObstacleParams, rot: np.ndarray | None = None) -> tuple:
        """The arguments of :meth:`hit` and :meth:`contains` for the rows ``p``."""
        raise NotImplementedError

    def hit(self, p0: np.ndarray, p1: np.ndarray, *args: Any) -> np.ndarray:
        raise NotImplementedError

    def contains(self, points: np.ndarray, *args: Any) -> np.ndarray:
        raise NotImplementedError

    def segment_distance(self, p0: np.ndarray, p1: np.ndarray, *args: Any
                         ) -> tuple[np.ndarray, np.ndarray]:
        """Exact distance from each segment to the closed shape (0 when they meet) and
        the segment parameter ``alpha`` in [0, 1] of a closest point (:mod:`..distance`)."""
        raise NotImplementedError

    def point_distance(self, points: np.ndarray, *args: Any) -> np.ndarray:
        """Exact distance from each point to the closed shape (0 inside)."""
        raise NotImplementedError

    #: :meth:`segments_within` and :meth:`points_within` decide most rows by cheap
    #: bounds in compiled code (the world builds no :meth:`margin_bounds` screen for
    #: such a kind)
    bounds_within: ClassVar[bool] = False

    def segments_within(self, p0: np.ndarray, p1: np.ndarray, margin: np.ndarray,
                        *args: Any) -> np.ndarray:
        """``(n,) bool``: the segment comes closer than ``margin`` (``(1,)`` or ``(n,)``)
        to the shape: its exact distance is below the margin."""
        return self.segment_distance(p0, p1, *args)[0] < margin

    def points_within(self, points: np.ndarray, margin: np.ndarray, *args: Any
                      ) -> np.ndarray:
        """``(n,) bool``: the point is closer than ``margin`` to the shape."""
        return self.point_distance(points, *args) < margin

    def inflate(self, args: tuple, delta: np.ndarray) -> tuple:
        """Arguments of a shape holding every point within ``delta`` of this one."""
        raise NotImplementedError

    def margin_bounds(self, args: tuple, margin: float
                      ) -> tuple[list[tuple[Callable, tuple]], tuple[Callable, tuple] | None]:
        """Cheap tests around the exact distance for a margin ``m``: ``outer`` (segment
        tests whose shapes all hold every point within ``m``: a segment missing one is
        clear) and ``inner`` (a segment test whose open shape holds only points closer
        than ``m``: a segment meeting it breaches), or None. ``args``: one row."""
        return [(self.hit, self.inflate(args, np.array([margin])))], None

    def radius(self, dims: np.ndarray) -> np.ndarray:
        """A bounding radius about the anchor, per dims row."""
        raise NotImplementedError

    def envelope(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Dims of one shape holding every member of the box ``[lo, hi]`` of dims."""
        return hi

    def support(self, dims: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``max over the shape (local frame) of u . x``: dims ``(n, k)``, u ``(n, K, 3)``."""
        raise NotImplementedError

    def faces(self, dims: np.ndarray) -> np.ndarray | None:
        """Local side normals ``(n, m, 3)`` the swept box also tests (None: none)."""
        return None

    # -- refinement -----------------------------------------------------------------
    def support_terms(self, nc: Any, w: Sequence[Any], dims: Sequence[Any], sqrt: Sqrt,
                      radial: Any = None, hull: np.ndarray | None = None) -> list[Any]:
        """Terms whose maximum is ``max over the shape of n . x``.

        ``nc = n . anchor``, ``w = R n`` (the direction in the local frame), ``dims``
        scaled like the coordinates (unless :attr:`dims_are_lengths` is False).
        ``radial`` (:attr:`needs_radial`): a quantity ``>= |w_XY|``; ``hull``: the
        convex outer bound's vertices of a non-convex kind.
        """
        raise NotImplementedError

    def keepout_radius(self, dims: Sequence[float], hull: np.ndarray | None = None) -> float:
        """A bounding radius about the anchor for the refinement's neighbourhoods."""
        return float(self.radius(np.asarray([dims], float))[0])

    def outer_hull(self, mesh: Any) -> np.ndarray | None:
        """Vertices of a convex outer bound in file coordinates (non-convex kinds)."""
        return None

    # -- drawing -----------------------------------------------------------------------
    def local_polygons(self, dims: Sequence[float], mesh: Any = None) -> list[np.ndarray]:
        """The surface in the local frame, outward polygons ``(k, 3)``."""
        raise NotImplementedError


def rot_rows(p: ObstacleParams, rot: np.ndarray | None = None) -> np.ndarray:
    """The rotation of every parameter row, ``(n, 3, 3)`` (``rot`` when already known)."""
    if rot is not None:
        return rot
    return rotation(p.angles[:, 0], p.angles[:, 1], p.angles[:, 2])
