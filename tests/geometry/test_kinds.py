"""Each obstacle kind's module holds its answers together: the parts used by different
layers (static groups, moving kernels, refinement support terms, drawing, schema)
agree with one another on random poses and sizes."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from traj4d.geometry.frames import rotation
from traj4d.geometry.kinds import KINDS, kind_of
from traj4d.geometry.motion import ObstacleParams
from traj4d.scenario.document import _OBSTACLE_MODELS

CONVEX = sorted(k for k, kind in KINDS.items() if kind.convex)
SIZES = {"ellipsoid": [300.0, 120.0, 40.0], "cuboid": [300.0, 120.0, 40.0],
         "cylinder": [150.0, 0.0, 250.0], "pyramid": [300.0, 200.0, 250.0]}


def _params(kind: str, rng: np.random.Generator) -> ObstacleParams:
    dims = np.array(SIZES[kind]) * rng.uniform(0.5, 1.5, len(SIZES[kind]))
    angles = rng.uniform(-np.pi, np.pi, 3)
    if "psi" not in kind_of(kind).angles:
        angles[2] = 0.0
    return ObstacleParams(rng.uniform(-100, 100, (1, 3)), dims[None], angles[None])


def test_every_kind_has_its_scenario_fields() -> None:
    for name, kind in KINDS.items():
        fields = set(_OBSTACLE_MODELS[name].model_fields)
        own = {kind.anchor, kind.file, kind.polygon} - {None}
        assert {"type", *own, *(p.name for p in kind.sizes)} <= fields
        assert ("psi" in fields) == ("psi" in kind.angles)
        assert ("track" in fields) == (kind.anchor is not None)  # a kind without one is static


@pytest.mark.parametrize("name", CONVEX)
def test_static_group_rows_agree_with_the_moving_kernel(name: str) -> None:
    # the dense static group (group_rows + family) and the per-row kernel (args + hit)
    # are two forms of the same exact test
    kind = kind_of(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(20):
        p = _params(name, rng)
        p0 = rng.uniform(-500, 500, (400, 3))
        p1 = p.anchor[0] + rng.normal(0, 150, (400, 3))  # toward the obstacle
        g, off, extra = kind.group_rows(kind.args(p))
        a = (g @ p0.T - off[:, None])[None]
        d = (g @ (p1 - p0).T)[None]
        with np.errstate(all="ignore"):
            grouped = kind.family.hit(a, d, None if extra is None else extra[None])[0]
            direct = kind.hit(p0, p1, *kind.args(p))
            inside = kind.family.contains(a, None if extra is None else extra[None])[0]
        assert grouped.tolist() == direct.tolist()
        assert inside.tolist() == kind.contains(p0, *kind.args(p)).tolist()
        assert 0 < direct.sum() < direct.size  # the cases test both answers


@pytest.mark.parametrize("name", CONVEX)
def test_refinement_support_terms_equal_the_support_function(name: str) -> None:
    kind = kind_of(name)
    rng = np.random.default_rng(5)
    dims = np.array(SIZES[name])
    u = rng.normal(size=(200, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    terms = kind.support_terms(0.0, [u[:, 0], u[:, 1], u[:, 2]], list(dims), np.sqrt)
    refine = np.max(np.stack(terms), axis=0)
    moving = kind.support(dims[None], u[None])[0]
    assert np.allclose(refine, moving, rtol=0, atol=1e-6)


@pytest.mark.parametrize("name", CONVEX)
def test_drawing_and_radii_bound_the_shape(name: str) -> None:
    kind = kind_of(name)
    dims = np.array(SIZES[name])
    verts = np.concatenate(kind.local_polygons(list(dims)))
    reach = np.linalg.norm(verts, axis=1).max()
    assert reach <= kind.radius(dims[None])[0] + 1e-9
    assert reach <= kind.keepout_radius(list(dims)) + 1e-9
    # every drawn vertex is on the surface: inside when pulled toward an interior point
    centre = verts.mean(axis=0)
    p = ObstacleParams(np.zeros((1, 3)), dims[None], np.zeros((1, 3)))
    pulled = centre + 0.98 * (verts - centre)
    pushed = centre + 1.02 * (verts - centre)
    assert kind.contains(pulled, *kind.args(p)).all()
    assert not kind.contains(pushed, *kind.args(p)).any()


def test_mesh_outer_hull_holds_the_mesh() -> None:
    kind = kind_of("mesh")
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=50.0)  # 642 vertices: the box path
    hull = kind.outer_hull(mesh)
    rng = np.random.default_rng(2)
    u = rng.normal(size=(300, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    terms = kind.support_terms(0.0, [u[:, 0], u[:, 1], u[:, 2]], [2.0], np.sqrt, hull=hull)
    assert np.all(np.max(np.stack(terms), axis=0) >= 2.0 * (mesh.vertices @ u.T).max(0) - 1e-9)
    placed = kind.primitive(np.array([10.0, 0, 0]), np.array([2.0]), np.zeros(3), mesh)
    assert placed.contains(np.array([[10.0, 0, 0]])).tolist() == [True]
    rot = rotation(0.0, 0.0, 0.0)
    assert np.allclose(placed.triangles.reshape(-1, 3).mean(0), [10.0, 0, 0] @ rot, atol=1e-6)
