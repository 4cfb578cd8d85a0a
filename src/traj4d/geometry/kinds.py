"""Per-kind parameter adapters: how each primitive kind feeds its kernels.

One :class:`Kind` per primitive (ellipsoid, cuboid, pyramid, cylinder) maps rows
of :class:`ObstacleParams` to the arguments of its exact kernels (segment hit,
containment), and supplies what the conservative moving test needs: growing the
shape by a distance, a bounding radius, a dims envelope over a parameter box,
the support function and (pyramid) the side normals. Used by the static kind
groups of :mod:`.world` and by :mod:`.moving`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .frames import rotation
from .kernels import (
    CUBOID_NORMALS,
    cone_contains,
    cone_inflate,
    cone_segments_hit,
    cone_support,
    cuboid_support,
    ellipsoid_contains,
    ellipsoid_inflate,
    ellipsoid_segments_hit,
    ellipsoid_support,
    polytope_contains,
    polytope_segments_hit,
    pyramid_planes,
    pyramid_support,
)
from .motion import ObstacleParams


@dataclass(frozen=True)
class Kind:
    """How one obstacle kind maps parameter rows to kernel arguments."""

    args: Callable[..., tuple]  # (params, rot=None) -> kernel arguments
    hit: Callable[..., np.ndarray]
    contains: Callable[..., np.ndarray]
    inflate: Callable[[tuple, np.ndarray], tuple]
    radius: Callable[[np.ndarray], np.ndarray]  # bounding radius about the anchor, per dims row
    envelope: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (dims lo, dims hi) -> dims
    support: Callable[[np.ndarray, np.ndarray], np.ndarray]  # (dims (n, k), u (n, K, 3)) -> (n, K)
    faces: Callable[[np.ndarray], np.ndarray] | None = None  # dims -> local face normals (n, m, 3)


def rot_rows(p: ObstacleParams, rot: np.ndarray | None = None) -> np.ndarray:
    """The rotation of every parameter row, ``(n, 3, 3)`` (``rot`` when already known)."""
    if rot is not None:
        return rot
    return rotation(p.angles[:, 0], p.angles[:, 1], p.angles[:, 2])


def _ell_args(p, rot=None):
    return (p.anchor, rot_rows(p, rot), p.dims)


def _ell_inflate(a, delta):
    return (a[0], a[1], ellipsoid_inflate(a[2], delta))


def _cub_args(p, rot=None):
    return (p.anchor, rot_rows(p, rot), CUBOID_NORMALS, np.repeat(0.5 * p.dims, 2, axis=-1))


def _pyr_args(p, rot=None):
    n, o = pyramid_planes(p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])
    return (p.anchor, rot_rows(p, rot), n, o)


def _poly_inflate(a, delta):
    return (a[0], a[1], a[2], a[3] + np.asarray(delta)[:, None])


def _cone_args(p, rot=None):
    return (p.anchor, rot_rows(p, rot), p.dims[:, 0], p.dims[:, 1], p.dims[:, 2])


def _cone_inflate(a, delta):
    base, rb, rt, L = cone_inflate(a[0], a[1][..., 2, :], a[2], a[3], a[4], delta)
    return (base, a[1], rb, rt, L)


def _cone_envelope(lo, hi):
    """A truncated cone holding every member of the parameter box.

    For ``0 < H < L``, ``r(H) = rb (1 - u) + rt u`` with ``u = H / L`` in
    ``[H / L_hi, min(1, H / L_lo)]``: largest at ``rb_hi, rt_hi`` and, when the cone
    widens upward (``rt_hi > rb_hi``), at the largest ``u``, which the cone with
    top radius ``rb_hi + (rt_hi - rb_hi) L_hi / L_lo`` bounds. Converges to the
    member's own cone as the box shrinks.
    """
    rb, rt, L_hi, L_lo = hi[:, 0], hi[:, 1], hi[:, 2], lo[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        widen_top = rb + (rt - rb) * (L_hi / L_lo)
    top = np.where(rt <= rb, rt, np.where(L_lo > 0, widen_top, np.inf))
    return np.stack([rb, top, L_hi], -1)


def _pyr_faces(dims):
    return pyramid_planes(dims[:, 0], dims[:, 1], dims[:, 2])[0][:, 1:]  # the four sides


def _hi(lo, hi):
    return hi


def _abs_hi(lo, hi):
    # an ellipsoid depends on its semi-axes' magnitudes only
    return np.maximum(np.abs(lo), np.abs(hi))


KINDS: dict[str, Kind] = {
    "ellipsoid": Kind(_ell_args, ellipsoid_segments_hit, ellipsoid_contains, _ell_inflate,
                       lambda d: np.abs(d).max(-1), _abs_hi, ellipsoid_support),
    "cuboid": Kind(_cub_args, polytope_segments_hit, polytope_contains, _poly_inflate,
                    lambda d: 0.5 * np.linalg.norm(d, axis=-1), _hi, cuboid_support),
    "pyramid": Kind(_pyr_args, polytope_segments_hit, polytope_contains, _poly_inflate,
                     lambda d: np.maximum(0.5 * np.hypot(d[:, 0], d[:, 1]), d[:, 2]), _hi,
                     pyramid_support, _pyr_faces),
    "cylinder": Kind(_cone_args, cone_segments_hit, cone_contains, _cone_inflate,
                      lambda d: np.maximum(d[:, 0], np.hypot(d[:, 1], d[:, 2])), _cone_envelope,
                      cone_support),
}

