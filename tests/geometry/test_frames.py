"""Rotation convention of eq. 2-5 and the search frame, with hand-computed values."""

from __future__ import annotations

import numpy as np

from traj4d.geometry.frames import rotation, rotation_product, to_local
from traj4d.grid import search_frame

D = np.pi / 180
NORTH, EAST, UP = np.array([0.0, 1, 0]), np.array([1.0, 0, 0]), np.array([0.0, 0, 1])


def test_identity() -> None:
    assert np.allclose(rotation(0, 0, 0), np.eye(3))


def test_psi_90_eq5() -> None:
    # eq. 5 with psi = 90 deg: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    r = rotation(psi=90 * D)
    assert np.allclose(r, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert np.allclose(r @ NORTH, [-1, 0, 0])  # north lies along -X
    assert np.allclose(r @ EAST, [0, 1, 0])  # east lies along +Y
    # the principal X axis (row 0) points south: the body turned clockwise by psi
    assert np.allclose(r[0], [0, -1, 0])


def test_theta_90_eq4() -> None:
    r = rotation(theta=90 * D)
    assert np.allclose(r, [[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    assert np.allclose(r @ UP, [0, 1, 0])
    assert np.allclose(r @ NORTH, [0, 0, -1])


def test_phi_90_eq3() -> None:
    r = rotation(phi=90 * D)
    assert np.allclose(r, [[0, 0, -1], [0, 1, 0], [1, 0, 0]])
    assert np.allclose(r @ EAST, [0, 0, 1])
    assert np.allclose(r @ UP, [-1, 0, 0])


def test_order_is_phi_theta_psi() -> None:
    phi, theta, psi = 30 * D, 45 * D, 60 * D
    c, s = np.cos, np.sin
    t_phi = np.array([[c(phi), 0, -s(phi)], [0, 1, 0], [s(phi), 0, c(phi)]])
    t_theta = np.array([[1, 0, 0], [0, c(theta), s(theta)], [0, -s(theta), c(theta)]])
    t_psi = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    assert np.allclose(rotation(phi, theta, psi), t_phi @ t_theta @ t_psi)
    # hand value of one entry: R[0, 0] = cos(phi) cos(psi) + sin(phi) sin(theta) sin(psi)
    # (the (0, 2) entry of T(phi) times row 2 of T(theta) T(psi))
    r00 = c(phi) * c(psi) - s(phi) * (-s(theta) * s(psi))
    assert np.isclose(rotation(phi, theta, psi)[0, 0], r00)


def test_closed_form_equals_product() -> None:
    a = np.random.default_rng(4).uniform(-4, 4, (3, 500))
    assert np.allclose(rotation(*a), rotation_product(*a), atol=1e-14)


def test_vectorized_orthonormal() -> None:
    rng = np.random.default_rng(0)
    a = rng.uniform(-np.pi, np.pi, (3, 4, 5))
    r = rotation(a[0], a[1], a[2])
    assert r.shape == (4, 5, 3, 3)
    eye = np.einsum("...ij,...kj->...ik", r, r)
    assert np.allclose(eye, np.eye(3))
    assert np.allclose(np.linalg.det(r), 1.0)
    assert np.allclose(r[2, 3], rotation(a[0, 2, 3], a[1, 2, 3], a[2, 2, 3]))


def test_to_local() -> None:
    r = rotation(psi=90 * D)
    c = np.array([10.0, 20, 30])
    p = np.array([[10.0, 21, 30]])
    assert np.allclose(to_local(p, c, r), [[-1, 0, 0]])


def test_search_frame_east_is_world() -> None:
    f = search_frame([0, 0], [10000, 0])
    assert np.allclose(f.rotation, np.eye(3))
    assert np.allclose(f.to_local([[5000, 100, 250]]), [[5000, 100, 250]])


def test_search_frame_north() -> None:
    f = search_frame([100, 200], [100, 1200])  # goal due north
    # X north, Y west (90 deg counter-clockwise from X), H altitude unchanged
    assert np.allclose(f.to_local([[100, 700, 50]]), [[500, 0, 50]])
    assert np.allclose(f.to_local([[90, 200, 0]]), [[0, 10, 0]])


def test_search_frame_diagonal_round_trip() -> None:
    f = search_frame([100, 100], [200, 200])
    assert np.allclose(f.to_local([[200, 200, 7]]), [[np.sqrt(2) * 100, 0, 7]])
    p = np.random.default_rng(1).uniform(-1000, 1000, (20, 3))
    assert np.allclose(f.to_world(f.to_local(p)), p)


def test_search_frame_degenerate() -> None:
    f = search_frame([5, 5], [5, 5])
    assert np.allclose(f.rotation, np.eye(3))
