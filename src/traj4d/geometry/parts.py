"""A static obstacle made of convex parts: exact tests and distances of their union.

A non-convex static kind (the prism) is split at load into convex polytopes in
world coordinates, planes ``n . x < b`` with unit outward normals. The union of
the parts' *open* interiors is the obstacle's open interior, and the union of
the *solid* parts (closed) is its closure; the other parts (covers) lie inside
and only hold the faces two solid parts share (:mod:`.footprint`). So:

* a point is inside iff some part holds it strictly, and a segment hits iff it
  meets some part's open interior (the open-half-space clipping of eq. 22-25);
* the distance to the closed obstacle is the least distance to a solid part
  (each exact, :func:`.distance.polytope_segment_distance`).

Every part is one member of the world's ``polytope`` group (:mod:`.world`), with
its own box; the world names the obstacle, never a part. The stacked arrays
below serve the margins' tests and the clearance, which take one obstacle at a
time: parts are padded to the same plane count with ``0 . x < 1`` rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .distance import polytope_point_distance, polytope_segment_distance
from .kernels import clip_open

_ROWS = 4096  # rows per chunk of a (rows x parts x planes) evaluation
_EYE = np.eye(3)
_EYE.setflags(write=False)
_ORIGIN = np.zeros(3)
_ORIGIN.setflags(write=False)


def _stack(planes: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    k = max(n.shape[0] for n, _ in planes)
    normals = np.zeros((len(planes), k, 3))
    offsets = np.ones((len(planes), k))
    for p, (n, b) in enumerate(planes):
        normals[p, :n.shape[0]] = n
        offsets[p, :n.shape[0]] = b
    return normals, offsets


@dataclass(frozen=True, eq=False)
class ConvexParts:
    """Convex polytopes whose union is one static obstacle (see the module docstring).

    ``planes``: per part, unit outward normals ``(k, 3)`` and offsets ``(k,)``;
    ``vertices``: per part, its corners ``(v, 3)``; ``solid``: which parts tile the
    closure (the others are covers).
    """

    planes: tuple[tuple[np.ndarray, np.ndarray], ...]
    vertices: tuple[np.ndarray, ...]
    solid: np.ndarray
    normals: np.ndarray = field(init=False, repr=False)  # (P, K, 3), padded
    offsets: np.ndarray = field(init=False, repr=False)  # (P, K)

    def __post_init__(self) -> None:
        normals, offsets = _stack(list(self.planes))
        object.__setattr__(self, "normals", normals)
        object.__setattr__(self, "offsets", offsets)

    @property
    def count(self) -> int:
        return len(self.planes)

    def member(self, p: int) -> tuple:
        """Part ``p`` as polytope kernel arguments ``(anchor, rot, normals, offsets)``."""
        n, b = self.planes[p]
        return (_ORIGIN[None], _EYE[None], n, b[None])

    def boxes(self) -> np.ndarray:
        """``(P, 2, 3)`` each part's box."""
        return np.stack([np.stack([v.min(axis=0), v.max(axis=0)]) for v in self.vertices])

    def box(self) -> np.ndarray:
        """``(2, 3)`` the obstacle's box."""
        b = self.boxes()
        return np.stack([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    def grown(self, delta: float | np.ndarray) -> ConvexParts:
        """Every part's planes pushed out by ``delta``: their union holds every point
        within ``delta`` of the obstacle."""
        d = float(np.asarray(delta, float).reshape(-1)[0])
        return ConvexParts(tuple((n, b + d) for n, b in self.planes), self.vertices, self.solid)

    # -- tests ---------------------------------------------------------------------
    def segments_hit(self, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
        """``(n, 3), (n, 3) -> (n,) bool``: the closed segment meets the open interior."""
        p0, p1 = np.atleast_2d(p0), np.atleast_2d(p1)
        out = np.zeros(p0.shape[0], bool)
        with np.errstate(all="ignore"):
            for s in range(0, p0.shape[0], _ROWS):
                a, b = p0[s:s + _ROWS], p1[s:s + _ROWS]
                num = self.offsets[None] - np.einsum("pki,ni->npk", self.normals, a)
                den = np.einsum("pki,ni->npk", self.normals, b - a)
                out[s:s + _ROWS] = clip_open(num, den).any(axis=1)
        return out

    def contains(self, points: np.ndarray) -> np.ndarray:
        """``(n, 3) -> (n,) bool`` strictly inside."""
        pts = np.atleast_2d(points)
        out = np.zeros(pts.shape[0], bool)
        for s in range(0, pts.shape[0], _ROWS):
            x = pts[s:s + _ROWS]
            out[s:s + _ROWS] = (np.einsum("pki,ni->npk", self.normals, x)
                                < self.offsets[None]).all(axis=2).any(axis=1)
        return out

    # -- distances ---------------------------------------------------------------------
    def _solid_rows(self, n: int) -> tuple[np.ndarray, np.ndarray, int]:
        normals, offsets = self.normals[self.solid], self.offsets[self.solid]
        q = normals.shape[0]
        return np.tile(normals, (n, 1, 1)), np.tile(offsets, (n, 1)), q

    def segment_distance(self, p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact distance from each segment to the closed obstacle (0 where they meet)
        and the ``alpha`` of a closest point: the least over the solid parts."""
        p0, p1 = np.atleast_2d(p0), np.atleast_2d(p1)
        n = p0.shape[0]
        dist, alpha = np.empty(n), np.empty(n)
        for s in range(0, n, _ROWS):
            a, b = p0[s:s + _ROWS], p1[s:s + _ROWS]
            normals, offsets, q = self._solid_rows(a.shape[0])
            d, al = polytope_segment_distance(np.repeat(a, q, axis=0), np.repeat(b, q, axis=0),
                                              _ORIGIN, _EYE, normals, offsets)
            d, al = d.reshape(-1, q), al.reshape(-1, q)
            k = d.argmin(axis=1)
            rows = np.arange(d.shape[0])
            dist[s:s + _ROWS], alpha[s:s + _ROWS] = d[rows, k], al[rows, k]
        return dist, alpha

    def point_distance(self, points: np.ndarray) -> np.ndarray:
        """Exact distance from each point to the closed obstacle (0 inside)."""
        pts = np.atleast_2d(points)
        out = np.empty(pts.shape[0])
        for s in range(0, pts.shape[0], _ROWS):
            x = pts[s:s + _ROWS]
            normals, offsets, q = self._solid_rows(x.shape[0])
            d = polytope_point_distance(np.repeat(x, q, axis=0), _ORIGIN, _EYE, normals, offsets)
            out[s:s + _ROWS] = d.reshape(-1, q).min(axis=1)
        return out
