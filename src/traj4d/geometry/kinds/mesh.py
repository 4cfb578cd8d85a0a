"""A closed triangle mesh loaded from a file: its position (the translation), a
``scale`` factor and three angles, placed as ``p = position + R.T (scale v)``."""

from __future__ import annotations

import numpy as np

from .. import primitives as P
from ..frames import rotation
from .base import ObstacleKind, Param

_MAX_HULL_VERTICES = 48  # the refinement's keep-out: one support term per hull vertex


class MeshKind(ObstacleKind):
    """Non-convex: tested through its triangles (exactly when static, conservatively
    when moving); the refinement keeps out of a convex outer bound."""

    name = "mesh"
    anchor = "position"
    anchor_means = "the translation of the file's coordinates"
    sizes = (Param("scale", varies=False, default=1.0),)
    file = "file"
    dims_are_lengths = False
    convex = False

    def primitive(self, anchor, dims, angles, mesh=None):
        import trimesh

        if mesh is None:
            raise ValueError("a mesh obstacle needs its mesh")
        v = np.asarray(mesh.vertices, float) * dims[0] @ rotation(*angles) + anchor
        return P.MeshObstacle(trimesh.Trimesh(v, np.asarray(mesh.faces), process=False))

    def support_terms(self, nc, w, dims, sqrt, radial=None, hull=None):
        k, q = dims[0], hull
        return [nc + k * (q[v, 0] * w[0] + q[v, 1] * w[1] + q[v, 2] * w[2])
                for v in range(q.shape[0])]

    def keepout_radius(self, dims, hull=None):
        return dims[0] * float(np.max(np.linalg.norm(hull, axis=1)))

    def outer_hull(self, mesh):
        """The convex hull when it has at most ``_MAX_HULL_VERTICES`` vertices, else the
        8 corners of a box on the principal axes of the vertices (it holds them all,
        hence the hull)."""
        verts = np.asarray(mesh.vertices, float)
        try:
            hull = np.asarray(mesh.convex_hull.vertices, float)
        except Exception:  # noqa: BLE001 - any failure of the hull: fall back to the box
            hull = verts
        if hull.shape[0] <= _MAX_HULL_VERTICES:
            return hull
        mean = verts.mean(axis=0)
        _, _, axes = np.linalg.svd(verts - mean, full_matrices=False)
        local = (verts - mean) @ axes.T
        lo, hi = local.min(axis=0), local.max(axis=0)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        return corners @ axes + mean

    def local_polygons(self, dims, mesh=None):
        if mesh is None:
            raise ValueError("a mesh obstacle needs its mesh")
        verts = np.asarray(mesh.vertices, float) * dims[0]
        return list(verts[np.asarray(mesh.faces, int)])
