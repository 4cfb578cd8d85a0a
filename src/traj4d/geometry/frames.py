"""Coordinate frames: the obstacle principal frames (eq. 2-5, 8).

The search frame (eq. 26-31) lives with the rest of the grid in :mod:`traj4d.grid`.

World coordinates: x east, y north, h up. An obstacle's principal coordinates are
``X = R @ (p - c)`` with ``R = T(phi) @ T(theta) @ T(psi)`` (eq. 2); the inverse is
``p = c + R.T @ X``. Angles are in radians.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rotation", "rotation_product", "to_local"]


def _t_phi(phi: np.ndarray) -> np.ndarray:
    """Eq. 3: a positive rotation about the second axis."""
    c, s = np.cos(phi), np.sin(phi)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack(
        [np.stack([c, z, -s], -1), np.stack([z, o, z], -1), np.stack([s, z, c], -1)], -2
    )


def _t_theta(theta: np.ndarray) -> np.ndarray:
    """Eq. 4: a positive rotation about the first axis."""
    c, s = np.cos(theta), np.sin(theta)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack(
        [np.stack([o, z, z], -1), np.stack([z, c, s], -1), np.stack([z, -s, c], -1)], -2
    )


def _t_psi(psi: np.ndarray) -> np.ndarray:
    """Eq. 5: a negative rotation about the third (up) axis; psi clockwise from north."""
    c, s = np.cos(psi), np.sin(psi)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack(
        [np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2
    )


def rotation(phi: float | np.ndarray = 0.0, theta: float | np.ndarray = 0.0,
             psi: float | np.ndarray = 0.0) -> np.ndarray:
    """``T(phi) T(theta) T(psi)`` of eq. 2-5, mapping world offsets to principal axes.

    Vectorized: the angles broadcast together; the result has shape ``(..., 3, 3)``
    (``(3, 3)`` for scalars). ``X = R @ (p - c)``; a cylinder (eq. 8) uses ``psi = 0``.
    """
    phi, theta, psi = np.broadcast_arrays(
        np.asarray(phi, float), np.asarray(theta, float), np.asarray(psi, float)
    )
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    r = np.empty(phi.shape + (3, 3))
    # the product T(phi) T(theta) T(psi) written out
    r[..., 0, 0] = cf * cp + sf * st * sp
    r[..., 0, 1] = sf * st * cp - cf * sp
    r[..., 0, 2] = -sf * ct
    r[..., 1, 0] = ct * sp
    r[..., 1, 1] = ct * cp
    r[..., 1, 2] = st
    r[..., 2, 0] = sf * cp - cf * st * sp
    r[..., 2, 1] = -sf * sp - cf * st * cp
    r[..., 2, 2] = cf * ct
    return r


def rotation_product(phi: float | np.ndarray = 0.0, theta: float | np.ndarray = 0.0,
                     psi: float | np.ndarray = 0.0) -> np.ndarray:
    """:func:`rotation` as the literal product of the eq. 3-5 matrices (for checks)."""
    phi, theta, psi = np.broadcast_arrays(
        np.asarray(phi, float), np.asarray(theta, float), np.asarray(psi, float)
    )
    return _t_phi(phi) @ _t_theta(theta) @ _t_psi(psi)


def to_local(points: np.ndarray, center: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Principal coordinates ``R @ (p - c)`` of points ``(n, 3)``; ``rot`` ``(3, 3)`` or
    ``(n, 3, 3)``, ``center`` ``(3,)`` or ``(n, 3)``."""
    d = np.asarray(points, float) - center
    return np.einsum("...ij,...j->...i", rot, d)
