"""Point tests (eq. 6, 7, 9, 11) against a plain per-point reading of the paper and
against the winding-number test on each primitive's mesh form (and trimesh's own
``contains`` where its optional rtree dependency is installed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traj4d.geometry.kernels import mesh_contains
from traj4d.geometry.primitives import Cuboid, Cylinder, Ellipsoid, MeshObstacle, Pyramid

from .conftest import grown, random_primitive, shrunk

KINDS = ["ellipsoid", "cuboid", "cylinder", "cone", "frustum", "pyramid"]


def _matrix(phi: float, theta: float, psi: float) -> list[list[float]]:
    c, s = math.cos, math.sin
    a = [[c(phi), 0, -s(phi)], [0, 1, 0], [s(phi), 0, c(phi)]]
    b = [[1, 0, 0], [0, c(theta), s(theta)], [0, -s(theta), c(theta)]]
    g = [[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]]

    def mul(x, y):
        return [[sum(x[i][k] * y[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    return mul(mul(a, b), g)


def _reference_inside(prim, p) -> bool:
    """The paper's outside conditions, negated, one point at a time."""
    anchor = getattr(prim, "center", None) or prim.base
    r = _matrix(prim.phi, prim.theta, getattr(prim, "psi", 0.0))
    d = [p[i] - anchor[i] for i in range(3)]
    X, Y, H = (sum(r[i][k] * d[k] for k in range(3)) for i in range(3))
    if isinstance(prim, Ellipsoid):
        a, b, c = prim.semi_axes
        return X**2 / a**2 + Y**2 / b**2 + H**2 / c**2 < 1
    if isinstance(prim, Cuboid):
        a, b, c = prim.size
        return abs(X) < a / 2 and abs(Y) < b / 2 and abs(H) < c / 2
    if isinstance(prim, Cylinder):
        L, rb, rt = prim.height, prim.radius_bottom, prim.radius_top
        return 0 < H < L and X**2 + Y**2 < (rb - (rb - rt) * H / L) ** 2
    if isinstance(prim, Pyramid):
        a, b = prim.base_size
        L = prim.height
        return H > 0 and abs(X) / (a / 2) + H / L < 1 and abs(Y) / (b / 2) + H / L < 1
    raise TypeError(type(prim))


@pytest.mark.parametrize("kind", KINDS)
def test_contains_matches_paper_reference(kind: str) -> None:
    rng = np.random.default_rng(len(kind))
    for _ in range(10):
        prim = random_primitive(kind, rng)
        box = prim.aabb()
        pts = rng.uniform(box[0] - 20, box[1] + 20, (300, 3))
        ours = prim.contains(pts)
        ref = np.array([_reference_inside(prim, p) for p in pts])
        assert np.array_equal(ours, ref)
        assert 0 < ours.sum() < len(pts)


@pytest.mark.parametrize("kind", KINDS)
def test_contains_matches_mesh_form(kind: str) -> None:
    rng = np.random.default_rng(7 + len(kind))
    for _ in range(5):
        prim = random_primitive(kind, rng)
        mesh = prim.to_trimesh()
        assert mesh.is_watertight
        box = prim.aabb()
        pts = rng.uniform(box[0], box[1], (500, 3))
        eps = 0.02 * prim.bounding_radius  # the mesh forms are polygonal, within 2 %
        sure_in = shrunk(prim, eps).contains(pts)
        sure_out = ~grown(prim, eps).contains(pts)
        wind = mesh_contains(pts, np.asarray(mesh.triangles))
        assert np.all(wind[sure_in]) and not np.any(wind[sure_out])
        assert np.all(prim.contains(pts)[sure_in]) and not np.any(prim.contains(pts)[sure_out])


def test_mesh_obstacle_contains_against_trimesh() -> None:
    pytest.importorskip("rtree")  # trimesh's ray tests need it; optional here
    rng = np.random.default_rng(3)
    prim = random_primitive("pyramid", rng)
    mesh = prim.to_trimesh()
    pts = rng.uniform(*prim.aabb(), (500, 3))
    assert np.array_equal(MeshObstacle(mesh).contains(pts), mesh.contains(pts))


def test_surface_points_are_outside() -> None:
    e = Ellipsoid((0, 0, 0), (100, 50, 25))
    assert not e.contains([[100, 0, 0], [0, 50, 0], [0, 0, -25]]).any()
    c = Cuboid((0, 0, 0), (10, 20, 30))
    assert not c.contains([[5, 0, 0], [0, -10, 0], [0, 0, 15], [5, 10, 15]]).any()
    y = Cylinder((0, 0, 0), 10, 5, 20)
    assert not y.contains([[0, 0, 0], [0, 0, 20], [10, 0, 0], [5, 0, 20], [7.5, 0, 10]]).any()
    assert y.contains([[0, 0, 10], [7.4, 0, 10]]).all()
    p = Pyramid((0, 0, 0), (10, 10), 10)
    assert not p.contains([[0, 0, 0], [0, 0, 10], [2.5, 0, 5], [5, 5, 0]]).any()
    assert p.contains([[0, 0, 5], [2.4, 0, 5]]).all()
