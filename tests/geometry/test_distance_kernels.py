"""The compiled exact distances (geometry/distance_kernels.py) against the numpy ones.

The public functions of geometry/distance.py run the compiled kernels; their numpy
twins in ``reference_distance.py`` (beside this file) are the reference. Both run
the same steps, so they agree up to the rounding of the local coordinates (numpy
rotates by a matrix product, the kernels by explicit sums): an absolute error of a
few ulps of the coordinates, so the tolerance is ``1e-12 max(distance, R)`` (``R`` the
obstacle's bounding radius; seen: under 1e-15 R, 1e-11 of the distance itself
near the surface). Which segments are at 0 must agree exactly.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from traj4d.geometry import distance as dist_mod
from traj4d.geometry import distance_kernels as dk
from traj4d.geometry.frames import rotation
from traj4d.geometry.kinds import KINDS
from traj4d.geometry.motion import ObstacleParams
from traj4d.geometry.primitives import Cylinder, Ellipsoid

from . import reference_distance as reference
from .conftest import random_angles, random_segments
from .test_distance import CONVEX, _kernel_args, _params_row, make_target

REFERENCE = {
    dist_mod.ellipsoid_segment_distance: reference.ellipsoid_segment_distance,
    dist_mod.ellipsoid_point_distance: reference.ellipsoid_point_distance,
    dist_mod.cone_segment_distance: reference.cone_segment_distance,
    dist_mod.cone_point_distance: reference.cone_point_distance,
    dist_mod.polytope_segment_distance: reference.polytope_segment_distance,
    dist_mod.polytope_point_distance: reference.polytope_point_distance,
}
WITHIN = {dist_mod.ellipsoid_segment_distance: (dist_mod.ellipsoid_segment_within,
                                                dist_mod.ellipsoid_point_within),
          dist_mod.cone_segment_distance: (dist_mod.cone_segment_within,
                                           dist_mod.cone_point_within),
          dist_mod.polytope_segment_distance: (dist_mod.polytope_segment_within,
                                               dist_mod.polytope_point_within)}
TOL = 1e-12
ALPHA_TOL = 1e-10  # alpha: a closest point's parameter, as conditioned as the minimum


def _agree(got, ref, size: float) -> None:
    assert got.shape == ref.shape
    assert np.all(np.isfinite(got)) and np.all(got >= 0)
    assert np.array_equal(got == 0, ref == 0)
    err = np.abs(got - ref)
    assert np.all(err <= TOL * np.maximum(ref, size)), float((err / size).max())


def _compare(fns, args, p0, p1, size: float, same_alpha: bool = True) -> None:
    """Segment and point distances, compiled and numpy, on the same rows; the
    ``alpha`` too, or (``same_alpha`` False: segments along faces and through
    edges, whose closest points are not unique) that the point there is at the
    distance."""
    seg, pt = fns
    d, a = seg(p0, p1, *args)
    dn, an = REFERENCE[seg](p0, p1, *args)
    _agree(d, dn, size)
    assert np.all((a >= 0) & (a <= 1))
    if same_alpha:
        assert np.all(np.abs(a - an) <= ALPHA_TOL), float(np.abs(a - an).max())
    at = REFERENCE[pt](p0 + a[:, None] * (p1 - p0), *args)
    assert np.all(np.abs(at - d) <= 1e-11 * np.maximum(d, size))
    for pts in (p0, p1):
        _agree(pt(pts, *args), REFERENCE[pt](pts, *args), size)


def test_iteration_counts_are_those_of_the_numpy_versions() -> None:
    assert (dk.BISECT_ROOT, dk.NEWTON_ROOT, dk.BISECT_CONE) == (
        reference.BISECT_ROOT, reference.NEWTON_ROOT, reference.BISECT_CONE)


@pytest.mark.parametrize("kind", CONVEX)
def test_compiled_and_numpy_agree_with_shared_parameters(kind: str) -> None:
    rng = np.random.default_rng(sum(map(ord, kind)) + 70)
    for _ in range(8):
        tgt = make_target(kind, rng)
        fns, args = _kernel_args(tgt.prim)
        p0, p1 = random_segments(tgt.prim, 500, rng)
        _compare(fns, args, p0, p1, tgt.size)


@pytest.mark.parametrize("kind", ["ellipsoid", "cuboid", "pyramid", "frustum", "cone"])
def test_compiled_and_numpy_agree_with_per_row_parameters(kind: str) -> None:
    """A different obstacle per row (every parameter per row), and the kinds' own
    arguments (cuboid: normals shared, offsets per row; cylinder: radii per row)."""
    rng = np.random.default_rng(len(kind) + 90)
    prims = [make_target(kind, rng).prim for _ in range(8)]
    segs = [random_segments(p, 60, rng) for p in prims]
    p0 = np.concatenate([s[0] for s in segs])
    p1 = np.concatenate([s[1] for s in segs])
    fns, _ = _kernel_args(prims[0])
    rows = [_kernel_args(p)[1] for p in prims]
    per_row = [np.concatenate([np.broadcast_to(np.asarray(r[j], float)[None],
                                               (60,) + np.shape(r[j])) for r in rows])
               for j in range(len(rows[0]))]
    size = max(p.bounding_radius for p in prims)
    _compare(fns, per_row, p0, p1, size)
    # mixed: per-row anchors, one shared rotation and shape
    mixed = (per_row[0],) + tuple(_kernel_args(prims[0])[1][1:])
    _compare(fns, mixed, p0, p1, size)
    # as the kinds pass them (KINDS[...].args of per-row parameters)
    name = {"frustum": "cylinder", "cone": "cylinder"}.get(kind, kind)
    cols = [np.repeat(np.stack([_params_row(p)[j] for p in prims]), 60, axis=0)
            for j in range(3)]
    kind_args = KINDS[name].args(ObstacleParams(*cols))
    _compare(fns, kind_args, p0, p1, size)


def test_degenerate_rows_agree() -> None:
    """Anchors, zero-length segments, segments along the local axes through the
    anchor, a sphere (round shadow ellipses), cones' apexes and axes, far points,
    a polytope with a padding plane, no rows."""
    rng = np.random.default_rng(17)
    prims = [make_target(k, rng).prim for k in CONVEX]
    phi, theta, psi = random_angles(rng)
    prims += [Ellipsoid((5.0, -3.0, 2.0), (80.0, 80.0, 80.0), phi, theta, psi),
              Cylinder((0.0, 0.0, 0.0), 60.0, 0.0, 120.0, 0.0, 0.0),
              Cylinder((1e5, -1e5, 3e4), 0.0, 50.0, 90.0, phi, theta)]
    for prim in prims:
        fns, args = _kernel_args(prim)
        anchor = np.asarray(args[0], float)
        rot = np.asarray(args[1], float)
        local = np.concatenate([np.zeros((1, 3)), np.eye(3) * 500, -np.eye(3) * 500,
                                [[0, 0, 1e-300], [0, 0, 150.0], [0, 0, 120.0], [0, 0, 90.0],
                                 [1e6, 0, 0], [0, -1e7, 2e7]]])
        ends = local @ rot + anchor
        starts = np.repeat(anchor[None], len(ends), 0)
        p0 = np.concatenate([starts, ends, ends, ends[1:]])
        p1 = np.concatenate([ends, starts, ends, ends[:-1]])  # out, in, zero length, across
        _compare(fns, args, p0, p1, prim.bounding_radius, same_alpha=False)
        z = np.zeros((0, 3))
        d, a = fns[0](z, z, *args)
        assert d.shape == a.shape == fns[1](z, *args).shape == (0,)
    # a cuboid's planes padded with a zero row (0 . x <= 1, as for mixed polytopes)
    cub = make_target("cuboid", rng).prim
    fns, (c, r, n, o) = _kernel_args(cub)
    padded = (c, r, np.concatenate([n, np.zeros((1, 3))]), np.concatenate([o, [7.0]]))
    p0, p1 = random_segments(cub, 300, rng)
    _compare(fns, padded, p0, p1, cub.bounding_radius)
    np.testing.assert_array_equal(fns[0](p0, p1, *padded)[0], fns[0](p0, p1, c, r, n, o)[0])


def test_each_kernel_has_one_specialization_the_search_prepares() -> None:
    """Whatever the callers pass (shared or per-row, read-only, int, lists), the
    wrappers hand the kernels one set of types: those of ``PREPARE``, which the
    search loads before its clock starts."""
    rng = np.random.default_rng(5)
    for kind in CONVEX:
        tgt = make_target(kind, rng)
        fns, args = _kernel_args(tgt.prim)
        p0, p1 = random_segments(tgt.prim, 20, rng)
        frozen = []
        for a in args:
            b = np.array(a, float)
            b.setflags(write=False)
            frozen.append(b)
        for call_args in (args, frozen, [np.asarray(a).tolist() for a in args]):
            fns[0](p0.tolist(), p1, *call_args)
            fns[1](np.asfortranarray(p0), *call_args)
            within = WITHIN.get(fns[0])  # and the margin tests
            for margin in (3, np.full(20, 3.0), [3.0] * 20) if within else ():
                within[0](p0.tolist(), p1, margin, *call_args)
                within[1](np.asfortranarray(p0), margin, *call_args)
    for kernel, types in dk.PREPARE:
        assert len(kernel.overloads) == 1, kernel
        (sig,) = kernel.overloads
        assert sig == tuple(numba.typeof(t) for t in types), kernel


def test_parameters_that_do_not_broadcast_are_refused() -> None:
    p = np.zeros((4, 3))
    rot = rotation(0.1, 0.2, 0.3)
    with pytest.raises(ValueError, match="center"):
        dist_mod.ellipsoid_point_distance(p, np.zeros((3, 3)), rot, np.ones(3))
    with pytest.raises(ValueError, match="rot"):
        dist_mod.ellipsoid_segment_distance(p, p, np.zeros(3), np.eye(3)[None, None], np.ones(3))
    with pytest.raises(ValueError, match="cone"):
        dist_mod.cone_point_distance(p, np.zeros(3), rot, np.ones(2), 1.0, 1.0)


def test_the_numpy_references_chunk_rows_without_changing_results(monkeypatch) -> None:
    """The numpy versions split batches over ``ROWS`` rows (per-row parameters
    sliced along); the public functions do not, so this holds them."""
    rng = np.random.default_rng(3)
    for kind in ("ellipsoid", "pyramid", "frustum"):
        prims = [make_target(kind, rng).prim for _ in range(3)]
        fns, _ = _kernel_args(prims[0])
        rows = [_kernel_args(p)[1] for p in prims]
        per_row = [np.repeat(np.stack([np.asarray(r[j], float) for r in rows]), 100, axis=0)
                   for j in range(len(rows[0]))]
        p0, p1 = random_segments(prims[0], 300, rng)
        seg, pt = REFERENCE[fns[0]], REFERENCE[fns[1]]
        whole = seg(p0, p1, *per_row), pt(p0, *per_row)
        with monkeypatch.context() as m:
            m.setattr(reference, "ROWS", 64)
            chunked = seg(p0, p1, *per_row), pt(p0, *per_row)
        for a, b in zip((*whole[0], whole[1]), (*chunked[0], chunked[1]), strict=True):
            assert np.array_equal(a, b)
