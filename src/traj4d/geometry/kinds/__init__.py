"""The obstacle kinds: one module each (:mod:`.base` says what a kind owns).

``KINDS`` maps a scenario's ``type`` to its kind. To add a kind, write its module
here (a subclass of :class:`ObstacleKind`) and register it in ``_ALL``.
"""

from __future__ import annotations

from ..motion import ObstacleSpec, params_at
from .base import Family, ObstacleKind, Param, rot_rows
from .cuboid import CuboidKind
from .cylinder import CylinderKind
from .ellipsoid import EllipsoidKind
from .mesh import MeshKind
from .prism import PrismKind
from .pyramid import PyramidKind

_ALL: tuple[ObstacleKind, ...] = (EllipsoidKind(), CuboidKind(), CylinderKind(), PyramidKind(),
                                  MeshKind(), PrismKind())

KINDS: dict[str, ObstacleKind] = {k.name: k for k in _ALL}


def kind_of(name: str) -> ObstacleKind:
    """The kind called ``name`` (a scenario's obstacle ``type``)."""
    try:
        return KINDS[name]
    except KeyError:
        raise ValueError(f"unknown obstacle kind {name!r}") from None


def obstacle_at(spec: ObstacleSpec, t: float = 0.0):
    """The static primitive (``primitives.Ellipsoid`` ... ``MeshObstacle``) of ``spec`` at
    time ``t``, as its kind places it."""
    p = params_at(spec, t)
    return kind_of(spec.kind).primitive(p.anchor[0], p.dims[0], p.angles[0], spec.shape_data)


__all__ = ["KINDS", "Family", "ObstacleKind", "Param", "kind_of", "obstacle_at", "rot_rows"]
