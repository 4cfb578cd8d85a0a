"""Mesh obstacles: the building meshes, the conservative segment test, and meshes in
the world (static, placed by position/rotation/scale, and moving)."""

from __future__ import annotations

from pathlib import Path

import fcl
import numpy as np
import pytest
import trimesh

from traj4d.expressions import parse_expression
from traj4d.geometry.frames import rotation
from traj4d.geometry.kernels import segments_cross_triangles
from traj4d.geometry.kinds import obstacle_at
from traj4d.geometry.motion import (
    Constant,
    ObstacleSpec,
    TimeExpression,
    constant_spec,
    load_mesh,
    params_at,
)
from traj4d.geometry.primitives import Cuboid, MeshObstacle, fcl_segment
from traj4d.geometry.world import World
from traj4d.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[2]
MESHES = ROOT / "meshes"
PACKAGE = ROOT / "src" / "traj4d" / "scenarios" / "meshes"
NAMES = ["tower", "octagon_tower", "l_block", "stepped"]

# the buildings as unions of cuboids (ground truth for the box-made ones)
UNIONS = {
    "tower": [Cuboid((0, 0, 400), (200, 200, 800))],
    "l_block": [Cuboid((0, -125, 150), (500, 150, 300)), Cuboid((-175, 0, 150), (150, 400, 300))],
    "stepped": [Cuboid((0, 0, 100), (500, 400, 200)), Cuboid((0, 0, 300), (360, 280, 200)),
                Cuboid((0, 0, 500), (200, 160, 200))],
}


@pytest.mark.parametrize("name", NAMES)
def test_meshes_are_closed_and_packaged(name: str) -> None:
    mesh = load_mesh(str(MESHES / f"{name}.stl"))
    assert mesh.is_watertight and mesh.volume > 0
    # one copy: the package's folder is a link to meshes/
    assert PACKAGE.is_symlink() and (PACKAGE / f"{name}.stl").resolve() == (
        MESHES / f"{name}.stl").resolve()
    assert mesh.bounds[0][2] == pytest.approx(0.0)


def test_load_mesh_refuses_open_mesh(tmp_path) -> None:
    box = trimesh.creation.box(extents=(1, 1, 1))
    open_mesh = trimesh.Trimesh(box.vertices, box.faces[:-2])
    path = tmp_path / "open.stl"
    open_mesh.export(path)
    with pytest.raises(ValueError, match="not closed"):
        load_mesh(str(path))


@pytest.mark.parametrize("name", sorted(UNIONS))
def test_mesh_tests_against_cuboid_unions(name: str) -> None:
    mesh = MeshObstacle(load_mesh(str(MESHES / f"{name}.stl")))
    parts = UNIONS[name]
    rng = np.random.default_rng(len(name))
    box = mesh.aabb()
    p0 = rng.uniform(box[0] - 50, box[1] + 50, (5000, 3))
    p1 = p0 + rng.normal(0, 250, (5000, 3))
    p1[:100] = p0[:100]  # zero-length
    eps = 1e-6 * mesh.bounding_radius
    sure_hit = np.zeros(len(p0), bool)
    maybe_hit = np.zeros(len(p0), bool)
    for c in parts:
        sure_hit |= Cuboid(c.center, np.array(c.size) - 2 * eps).segments_hit(p0, p1)
        maybe_hit |= c.inflated(eps).segments_hit(p0, p1)
    ours = mesh.segments_hit(p0, p1)
    assert np.all(ours[sure_hit])  # never misses
    assert not np.any(ours[~maybe_hit])  # and only touching counts beyond the exact answer
    assert 0.1 < sure_hit.mean() < 0.9
    pts = p0
    inside = np.zeros(len(pts), bool)
    for c in parts:
        inside |= Cuboid(c.center, np.array(c.size) - 2 * eps).contains(pts)
    outside = np.ones(len(pts), bool)
    for c in parts:
        outside &= ~c.inflated(eps).contains(pts)
    got = mesh.contains(pts)
    assert np.all(got[inside]) and not np.any(got[outside])


@pytest.mark.parametrize("name", NAMES)
def test_surface_crossing_agrees_with_fcl(name: str) -> None:
    mesh = MeshObstacle(load_mesh(str(MESHES / f"{name}.stl")))
    obj = mesh.to_fcl()
    rng = np.random.default_rng(3 + len(name))
    box = mesh.aabb()
    p0 = rng.uniform(box[0] - 50, box[1] + 50, (1500, 3))
    p1 = p0 + rng.normal(0, 200, (1500, 3))
    theirs = np.array([fcl.collide(obj, fcl_segment(a, b), fcl.CollisionRequest(),
                                   fcl.CollisionResult()) > 0 for a, b in zip(p0, p1, strict=True)])
    ours = segments_cross_triangles(p0, p1, mesh.triangles)
    assert np.array_equal(ours, theirs)


def test_inflated_mesh_is_a_superset() -> None:
    mesh = MeshObstacle(load_mesh(str(MESHES / "tower.stl")))
    grown = mesh.inflated(10.0)
    p0 = np.array([[105.0, -300, 400], [115.0, -300, 400], [0, 0, 805], [0, 0, 400]])
    p1 = np.array([[105.0, 300, 400], [115.0, 300, 400], [10, 10, 805], [0, 0, 400]])
    assert mesh.segments_hit(p0, p1).tolist() == [False, False, False, True]
    assert grown.segments_hit(p0, p1).tolist() == [True, False, True, True]
    assert grown.contains(np.array([[105.0, 0, 400], [115.0, 0, 400]])).tolist() == [True, False]


def test_placed_mesh_in_world() -> None:
    raw = load_mesh(str(MESHES / "tower.stl"))
    psi = 30 * np.pi / 180
    sp = constant_spec("mesh", "tower", (1000, 200, 50), (1.5,), (0, 0, psi), mesh=raw)
    world = World([sp])
    placed = obstacle_at(sp)
    same = Cuboid((1000, 200, 50 + 600), (300, 300, 1200), psi=psi)  # the scaled, turned box
    rng = np.random.default_rng(9)
    p0 = rng.uniform([500, -300, 0], [1500, 700, 1400], (4000, 3))
    p1 = p0 + rng.normal(0, 300, (4000, 3))
    eps = 1e-6
    sure = Cuboid(same.center, np.array(same.size) - eps, psi=psi).segments_hit(p0, p1)
    maybe = same.inflated(eps).segments_hit(p0, p1)
    free = world.segments_free_static(p0, p1)
    assert not np.any(free & sure) and np.all(free[~maybe])
    assert np.array_equal(free, ~placed.segments_hit(p0, p1))
    pts_free = world.points_free(p0)
    inside = Cuboid(same.center, np.array(same.size) - eps, psi=psi).contains(p0)
    assert not np.any(pts_free & inside)
    assert world.segment_collisions(np.array([[0.0, 200, 100]]), np.array([[2000.0, 200, 100]]),
                                    0, 20, 100, 100) == [(0, "tower")]


def test_moving_mesh_conservative() -> None:
    raw = load_mesh(str(MESHES / "l_block.stl"))

    def te(s):
        return TimeExpression(parse_expression(s, ("t",)))

    sp = ObstacleSpec("mesh", "barge", (te("-800 + 20*t"), Constant(0.0), Constant(-100.0)),
                      (te("1 + 0.002*t"),), (Constant(0.0), Constant(0.0), te("0.02*t")),
                      mesh=raw)
    world = World([sp])
    rng = np.random.default_rng(21)
    n = 40
    p0 = rng.uniform(-500, 500, (n, 3))
    p1 = rng.uniform(-500, 500, (n, 3))
    v0, v1 = rng.uniform(20, 100, n), rng.uniform(20, 100, n)
    t0 = rng.uniform(0, 60, n)
    t1 = t0 + 2 * np.linalg.norm(p1 - p0, axis=1) / (v0 + v1)
    free = world.segments_free(p0, p1, t0, t1, v0, v1)
    truth = np.zeros(n, bool)
    for i in range(n):
        traj = Trajectory(np.array([t0[i], t1[i]]), *(np.array([p0[i, k], p1[i, k]])
                                                      for k in range(3)), np.array([v0[i], v1[i]]))
        ts = np.linspace(t0[i], t1[i], 400)
        pts = traj.position_at(ts)
        truth[i] = (~world.points_free(pts, ts)).any()
    assert not np.any(free & truth)
    assert truth.sum() >= 3 and free.sum() >= 10
    # moving points use the mesh at each time
    p = params_at(sp, 40.0)
    assert np.allclose(p.anchor[0], [0, 0, -100])
    inner = np.array([0.0, -125, 150]) * 1.08 @ rotation(0, 0, 0.8) + p.anchor[0]  # p = c + R.T X
    assert obstacle_at(sp, 40.0).contains(inner[None]).tolist() == [True]
    assert world.points_free(inner[None], 40.0).tolist() == [False]
    assert world.points_free(inner[None], 0.0).tolist() == [True]
