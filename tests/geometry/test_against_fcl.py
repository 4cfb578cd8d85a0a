"""The analytic segment tests (eq. 13-25) against FCL on many random segments.

FCL's segment is a BVH of one degenerate triangle (p0, p1, p1). Segments within
``REL_TOL`` x bounding radius of tangency (their answer changes when the obstacle
shrinks or grows by that much, measured with the analytic tests themselves) are
skipped; the test asserts that few are. The truncated cone is compared with
FCL's circumscribed 64-sided convex frustum, so its band also spans the
polygon's radial error (1/cos(pi/64) - 1 = 0.12 %).
"""

from __future__ import annotations

import numpy as np
import pytest

from traj4d.geometry.primitives import Cylinder, Pyramid

from .conftest import REL_TOL, fcl_hits, grown, random_primitive, random_segments, shrunk

SEGMENTS_PER_KIND = 10_000
POSES = 50


@pytest.mark.parametrize("kind", ["ellipsoid", "cuboid", "cylinder", "cone", "inverted_cone",
                                  "frustum", "pyramid"])
def test_segments_agree_with_fcl(kind: str) -> None:
    rng = np.random.default_rng(sum(map(ord, kind)))
    per = SEGMENTS_PER_KIND // POSES
    total = skipped = hits = 0
    for _ in range(POSES):
        prim = random_primitive(kind, rng)
        p0, p1 = random_segments(prim, per, rng)
        eps = REL_TOL * prim.bounding_radius
        ours = prim.segments_hit(p0, p1)
        sure_hit = shrunk(prim, eps).segments_hit(p0, p1)
        sure_free = ~grown(prim, eps, fcl_form=True).segments_hit(p0, p1)
        # the bands are consistent with the exact answer
        assert not np.any(sure_hit & ~ours)
        assert not np.any(sure_free & ours)
        decided = sure_hit | sure_free
        theirs = fcl_hits(prim, p0[decided], p1[decided])
        bad = np.nonzero(theirs != sure_hit[decided])[0]
        assert bad.size == 0, (kind, prim, p0[decided][bad[:3]], p1[decided][bad[:3]])
        total += per
        skipped += int((~decided).sum())
        hits += int(sure_hit.sum())
    print(f"{kind}: {total} segments, {skipped} near tangency skipped, {hits} hits")
    assert skipped <= 0.01 * total, (kind, skipped)
    assert 0.1 * total < hits < 0.9 * total, (kind, hits)  # a fair mix of both answers


def _interior_point(prim) -> np.ndarray:
    if isinstance(prim, Cylinder):
        return np.array(prim.base) + 0.5 * prim.height * prim.axis
    if isinstance(prim, Pyramid):
        return np.array(prim.base) + 0.25 * prim.height * prim.rot[2]
    return np.array(prim.center)


@pytest.mark.parametrize("kind", ["ellipsoid", "cuboid", "cylinder", "cone", "frustum",
                                  "pyramid"])
def test_near_tangent_segments_agree_with_fcl(kind: str) -> None:
    """Lines pushed sideways to the tangency found by bisection on the analytic test,
    then offset by +-1e-5 .. 1e-3 of the bounding radius: decided, and FCL agrees;
    exactly at the bisected tangency: inside the tolerance band, skipped."""
    rng = np.random.default_rng(7 * len(kind))
    rels = np.array([-1e-3, -1e-4, -1e-5, 0.0, 1e-5, 1e-4, 1e-3])
    checked = skipped = 0
    for _ in range(20):
        prim = random_primitive(kind, rng)
        n = 50
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        u = rng.normal(size=(n, 3))
        u -= (u * d).sum(1, keepdims=True) * d
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        c = _interior_point(prim)
        half = 4 * prim.bounding_radius
        lo, hi = np.zeros(n), np.full(n, half)
        for _ in range(60):  # lo hits, hi misses
            mid = 0.5 * (lo + hi)
            q = c + mid[:, None] * u
            h = prim.segments_hit(q - half * d, q + half * d)
            lo, hi = np.where(h, mid, lo), np.where(h, hi, mid)
        size = prim.bounding_radius
        s = hi[:, None] + rels[None, :] * size  # (n, 7)
        q = c + s[..., None] * u[:, None, :]
        p0 = (q - half * d[:, None, :]).reshape(-1, 3)
        p1 = (q + half * d[:, None, :]).reshape(-1, 3)
        eps = REL_TOL * size
        sure_hit = shrunk(prim, eps).segments_hit(p0, p1)
        sure_free = ~grown(prim, eps, fcl_form=True).segments_hit(p0, p1)
        decided = sure_hit | sure_free
        theirs = fcl_hits(prim, p0[decided], p1[decided])
        assert np.array_equal(theirs, sure_hit[decided]), kind
        if kind != "frustum":  # the frustum's band also spans FCL's polygon (0.12 %)
            # (near a sharp vertex the band, measured in line offset, is wider than eps)
            assert decided.reshape(n, -1)[:, np.abs(rels) >= 1e-4].all()
        checked += int(decided.sum())
        skipped += int((~decided).sum())
    print(f"{kind}: {checked} near-tangent segments checked, {skipped} at tangency skipped")
    assert checked >= 20 * 50 * (3 if kind == "frustum" else 5)
